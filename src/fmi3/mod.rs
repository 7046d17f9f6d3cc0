//! The FMI 3.0 boundary, Model Exchange and Co-Simulation: the standard's types, its table of
//! allowed states per function, the 75 exported functions split by job, the FMI 3.0 view of
//! the declarations (vectors as arrays) and the FMI 3.0 `modelDescription.xml`. Everything
//! behind the functions is the FMI core ([`crate::fmi`]), shared with FMI 2.0.
//!
//! The exported functions are `unsafe`: the importer's pointers must be what the FMI 3.0
//! standard says; NULL pointers are checked; output arrays are written element by element with
//! raw writes, never borrowed as `&mut [T]`; `fmi3Boolean` is read as a byte (0 false). See
//! [`crate::fmi::c_boundary`].

mod call;
pub mod co_simulation;
pub mod fmu_state;
pub mod lifecycle;
pub mod model_description;
pub mod model_exchange;
pub mod refusals;
pub mod state_table;
pub mod terminals_and_icons;
pub mod testing;
pub mod types;
pub mod values;
pub mod variables;

pub use call::Fmi3Instance;

/// Every exported function of FMI 3.0, in one namespace (for Rust callers: tests, benchmarks).
pub mod exports {
    pub use super::co_simulation::*;
    pub use super::fmu_state::*;
    pub use super::lifecycle::*;
    pub use super::model_exchange::*;
    pub use super::refusals::*;
    pub use super::values::*;
}
