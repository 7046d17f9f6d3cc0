//! The FMI 2.0 co-simulation boundary: the exported C functions, the instance and its state
//! machine, logging, FMU-state serialisation. Models are reached only through
//! [`crate::models::CoSimModel`] and value references.

pub mod exports;
pub mod instance;
pub mod logging;
pub mod registry;
pub mod resources;
pub mod serialization;
pub mod state_machine;
#[doc(hidden)]
pub mod testing;
pub mod types;
