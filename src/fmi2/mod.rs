//! The FMI 2.0 boundary, co-simulation and model exchange: the exported C functions, the
//! instance and its state machines, logging, FMU-state serialisation. Models are reached only through
//! [`crate::models::CoSimModel`] and value references.

pub mod exports;
mod initialization;
pub mod instance;
pub mod logging;
pub mod model_description;
mod model_exchange;
pub mod registry;
pub mod serialization;
mod setting;
pub mod state_machine;
pub mod state_pool;
pub mod stepping;
#[doc(hidden)]
pub mod testing;
pub mod types;
