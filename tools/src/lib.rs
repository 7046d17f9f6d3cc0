//! The engineer's tools beside the FMUs, used by `cargo xtask` and kept out of the FMU binary
//! (which carries only what an importer calls):
//!
//! * [`commands`] — the engineer's `cargo xtask` commands (identify, workspace, linearize,
//!   tune, compare): their arguments and what they print and write.
//! * [`identification`] — fitting a muscle's force and volume laws to bench data (paper §2.2,
//!   SPEC §6): recursive least squares, the bench CSV reader, a synthetic bench.
//! * [`workspace`] — the static workspace (paper §5.2, SPEC §6).
//! * [`comparison`] — the README's comparison table of the control laws (`cargo xtask compare`).
//! * [`tuning`] — the SPEC §5 scenarios run natively with their metrics, the tuning cost and
//!   the particle-swarm search of `cargo xtask tune` (SPEC §4.1), the native Monte Carlo study.
//! * [`documentation`] — the variable tables of README.md and docs/variables.md, and each
//!   FMU's `documentation/index.html`, generated from the declarations.
//!
//! Physics, control and the declarations come from [`pneumatic_robot`], so the tools compute
//! with the same code the FMUs run.

pub mod commands;
pub mod comparison;
pub mod documentation;
pub mod identification;
pub mod tuning;
pub mod workspace;
