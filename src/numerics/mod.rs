//! Numerical integration, independent of the model and of FMI.

pub mod embedded_rk;
pub mod fixed_step;
pub mod isa;
pub mod sample_grid;
