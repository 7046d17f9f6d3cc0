//! FMI 2.0 co-simulation FMUs of a pneumatic-muscle robot wrist.
//!
//! The crate is layered like the FMI reference FMUs, and data flows one way:
//!
//! * [`fmi2`] — the C boundary: exported functions, the instance and its state machine,
//!   logging, FMU-state serialisation. It knows variables only by value reference.
//! * [`fmi3`] — the FMI 3.0 view of the same declarations (vectors as arrays) and its model
//!   description.
//! * [`models`] — one thin description per FMU (variable declaration + the step that wires
//!   physics to variables), and the generator of `modelDescription.xml`.
//! * [`simulation`] — the plant integrated between communication points or samples, and the
//!   sampled closed loop. No FMI.
//! * [`physics`], [`control`] and [`numerics`] — kinematics, muscle, pneumatics, rigid-body
//!   dynamics, sensors; the controller and observer; the integrator. Pure Rust, no FMI.
//!
//! This crate is the FMU binary and holds only what the FMUs run. The engineer's tools —
//! muscle identification, the workspace analysis and the generator of the README tables and
//! of each FMU's `documentation/index.html` — are the workspace crate `pneumatic_robot_tools`
//! (`tools/`), which `cargo xtask` uses and which computes with this crate's physics.
//!
//! Equation numbers "SPEC §x" refer to the project specification (summarised in the README and
//! in each FMU's documentation); "eq. N" refers to the paper the model comes from.

pub mod control;
pub mod fmi2;
pub mod fmi3;
pub mod models;
pub mod numerics;
pub mod physics;
pub mod simulation;
