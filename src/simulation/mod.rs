//! The simulations behind the FMUs, independent of FMI: the plant integrated between
//! communication points or controller samples, and the sampled closed loop.

pub mod closed_loop;
pub mod equilibrium;
pub mod linearization;
pub mod plant;
pub mod sensors;
