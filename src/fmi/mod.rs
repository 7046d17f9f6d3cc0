//! The FMI core that neither standard owns: an instance over a model ([`instance`]), the
//! call-sequence states and the rule type of both standards' tables ([`state_machine`]),
//! initialisation, the setting rules, stepping, Model Exchange, FMU states and their
//! serialisation, the registry of models, logging with a status of its own, the guarded
//! C-boundary helpers ([`c_boundary`]) and the XML helpers of the model descriptions.
//!
//! `src/fmi2` and `src/fmi3` are thin boundaries over this: their types, their per-function
//! tables of allowed states, the exported functions and their model descriptions. Neither
//! imports the other; both import this. A model is reached only through [`model::FmuModel`]
//! and value references. See docs/architecture.md for the call flow of one step.

pub mod c_boundary;
pub mod fmu_state_calls;
mod initialization;
pub mod instance;
pub mod logging;
pub mod model;
mod model_exchange;
pub mod registry;
pub mod serialization;
mod setting;
pub mod state_machine;
pub mod state_pool;
pub mod stepping;
pub mod xml;

pub use model::FmuModel;
pub use state_machine::{FmiState, Interface};
