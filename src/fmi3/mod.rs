//! The FMI 3.0 boundary (SPEC §10): the `fmi3*` functions beside the `fmi2*` ones in the same
//! binary, over the same instances ([`crate::fmi2::instance`]) and models. What differs from
//! FMI 2 is here: the types and callbacks, the state-machine masks, the FMI 3 view of the
//! declarations (vectors as arrays) and the FMI 3.0 `modelDescription.xml`.

pub mod exports;
pub mod model_description;
pub mod state_machine;
pub mod testing;
pub mod types;
pub mod variables;
