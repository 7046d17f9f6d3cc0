//! Identification of muscle characteristics from bench data (paper §2.2, docs/model.md §6): recursive
//! least squares with forgetting for the force law `F = f1(dl)(p − p_atm) − f2(dl)` and the
//! volume law `V = aV(dl)(p − p_atm) + bV(dl)`, bench-data reading, and a synthetic bench.
//! Nothing in here knows about FMI.

pub mod bench;
pub mod fit;
pub mod rls;
