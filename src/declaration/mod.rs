//! The declaration vocabulary: what an FMU's variables are (causality, variability, type,
//! units, start values), how a declaration is built, and how an instance's values are stored.
//! It is the standards' vocabulary, not the wrist's: the FMI core (`crate::fmi`), the models
//! (`crate::models`), xtask and the tools all speak it, and it imports none of them.

pub mod units;
pub mod variables;
