//! The FMI 3.0 boundary (SPEC §10): the `fmi3*` functions beside the `fmi2*` ones in the same
//! binary, over the same instances ([`crate::fmi2::instance`]) and models. What differs from
//! FMI 2 is here: the types and callbacks, the state-machine masks, array variables (the FMI 3
//! view of a declaration) and the model description.

pub mod exports;
pub mod state_machine;
pub mod types;
