//! The FMI 3.0 boundary (SPEC §10): the FMI 3 view of the declarations (vectors as arrays) and
//! the generator of the FMI 3.0 `modelDescription.xml`.

pub mod model_description;
pub mod variables;
