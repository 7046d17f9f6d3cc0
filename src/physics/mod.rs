//! Physics of the robot hand axis (docs/model.md §3). Nothing in here knows about FMI: every function
//! is a pure function of parameters and state.

pub mod dynamics;
pub mod kinematics;
pub mod muscle;
pub mod params;
pub mod plant;
pub mod pneumatics;
pub mod polynomial;
pub mod scalar;
pub mod sensors;
pub mod switches;
pub mod tangent;

pub use params::PlantParameters;
