//! Numerical integration, independent of the model and of FMI.

pub mod dopri5;
pub mod fixed_step;
pub mod isa;
pub mod sample_grid;
