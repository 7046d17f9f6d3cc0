//! The engineer's tools beside the FMUs, used by `cargo xtask` and kept out of the FMU binary
//! (which carries only what an importer calls):
//!
//! * [`animation`] — the 3D animation page of a result CSV (`cargo xtask animate`), its points
//!   computed by the model's kinematics.
//! * [`calibration`] — calibrating the plant from a recorded run (output-error
//!   identification, `cargo xtask calibrate`).
//! * [`commands`] — the engineer's `cargo xtask` commands (identify, workspace, linearize,
//!   tune, compare): their arguments and what they print and write.
//! * [`identification`] — fitting a muscle's force and volume laws to bench data (paper §2.2,
//!   docs/model.md §6): recursive least squares, the bench CSV reader, a synthetic bench.
//! * [`workspace`] — the static workspace (paper §5.2, docs/model.md §6).
//! * [`comparison`] — the README's comparison table of the control laws (`cargo xtask compare`).
//! * [`tuning`] — the docs/model.md §5 scenarios run natively with their metrics, the tuning cost and
//!   the particle-swarm search of `cargo xtask tune` (docs/model.md §4.1), the native Monte Carlo study.
//! * [`documentation`] — the variable tables of README.md and docs/variables.md, and each
//!   FMU's `documentation/index.html`, generated from the declarations.
//!
//! Physics, control and the declarations come from [`pneumatic_robot`], so the tools compute
//! with the same code the FMUs run.

pub mod animation;
pub mod calibration;
pub mod commands;
pub mod comparison;
pub mod documentation;
pub mod identification;
pub mod tuning;
pub mod workspace;
