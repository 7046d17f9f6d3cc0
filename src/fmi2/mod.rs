//! The FMI 2.0 boundary, Co-Simulation and Model Exchange: the standard's types, its table of
//! allowed states per function, the 44 exported functions split by job, and the FMI 2.0
//! `modelDescription.xml`. Everything behind the functions is the FMI core ([`crate::fmi`]).
//!
//! The exported functions are `unsafe`: they dereference the importer's pointers, which must
//! be what the FMI 2.0 standard says they are (an `fmi2Component` returned by
//! `fmi2Instantiate` and not yet freed, used by one thread at a time; arrays of the announced
//! length; NUL-terminated strings); see [`crate::fmi::c_boundary`] for how they are read.

mod call;
pub mod co_simulation;
pub mod fmu_state;
pub mod lifecycle;
pub mod model_description;
pub mod model_exchange;
pub mod state_table;
#[doc(hidden)]
pub mod testing;
pub mod types;
pub mod values;

pub use call::{escape_percent, Fmi2Instance};

/// Every exported function of FMI 2.0, in one namespace (for Rust callers: tests, benchmarks).
pub mod exports {
    pub use super::co_simulation::*;
    pub use super::fmu_state::*;
    pub use super::lifecycle::*;
    pub use super::model_exchange::*;
    pub use super::values::*;
}
