//! Tuning the controller's gains (docs/model.md §4.1; the paper chose its poles "through multiple rounds
//! of trial and error"): the docs/model.md §5 scenarios run natively (no FMI), their metrics, a
//! documented cost, and a particle-swarm search over one control law's gains.
//!
//! Used by `cargo xtask tune` and `cargo xtask compare`, by `examples/scenario_metrics.rs` and
//! by the tests, so every number the README quotes comes from this one runner.
//!
//! # Metrics (docs/model.md §5)
//! Outputs sampled every 1 ms; on the window `[0.5 s, end]`: the angle error `phi − phi_des`
//! pooled over both axes, the force error `F − F_des` pooled over the three muscles and the
//! friction ratio `RMS(tau_f_est − tau_f) / RMS(tau_f)`. Over the whole run: the pressure range.
//! From the start (S3: after its 0.1 s start-up, docs/model.md §5): the fraction of 1 ms samples with a
//! muscle slack or nearly so (`F < 5 N`, [`SLACK_MARGIN`]; `F < 0`: the characteristic asks for
//! a push). On the controller's own samples in the window: the fraction at the valve
//! limit (`|mdot| = mdot_max` for some muscle) and the chattering measure, the RMS of
//! `mdot_k − mdot_{k−1}` pooled over the three muscles.
//!
//! # Cost
//! For each case (scenario × controller model) `c`:
//! `J_c = e_rms / 2e-4 rad + 10 · (bar outside [1, 8] bar) + 100 · slack fraction
//!        + 10 · valve-limit fraction`,
//! so 1.0 is the S1 target on the angle alone, 0.1 bar outside the range, 1 % of the time with
//! a slack muscle or 10 % of the window at the valve limit each cost as much as that target.
//! A run that fails (the simulation stops, a value is not finite) costs [`FAILED_COST`]. The
//! cost is the mean of `J_c` over the cases. The noise seed is fixed (the S1 default), so the
//! cost is a deterministic function of the gains. With a chattering limit `r` (`cargo xtask
//! tune --chattering-limit r`) each case also pays `10 · max(0, χ − r·χ_0) / χ_0`, `χ` the
//! chattering measure and `χ_0` that of the paper's law (flatness, 225 and 1100 1/s) on the
//! same case: a budget for the valves' activity, which the angle error alone would spend.
//! With the stability check (`--stability-check`) the cost also adds, without counting it as a
//! case, `J_c` of clean S1 over 2 s on a frictionless plate: the angle error alone rewards
//! gains up to the edge of instability, and an undamped plate is where that edge shows.

mod cost;
mod gains;
mod metrics;
mod monte_carlo;
mod runner;
mod swarm;

pub use cost::*;
pub use gains::*;
pub use metrics::Metrics;
pub use monte_carlo::monte_carlo;
pub use runner::*;
pub use swarm::*;
