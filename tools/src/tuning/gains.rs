//! The tunable gains of each control law, with their search bounds, and the controller
//! settings that run a law.

use pneumatic_robot::control::controller::{ControlLaw, ControllerSettings};
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::models::closed_loop::ClosedLoopModel;

/// One tunable gain: its FMI parameter name, where it lives in [`ControllerSettings`], and its
/// search bounds (its unit is the FMU's declaration of that parameter: [`Gain::unit`]).
#[derive(Clone, Copy)]
pub struct Gain {
    pub name: &'static str,
    pub lower: f64,
    pub upper: f64,
    pub get: fn(&ControllerSettings) -> f64,
    pub set: fn(&mut ControllerSettings, f64),
}

impl Gain {
    /// The unit the closed-loop FMU declares for this parameter ("" if it declares none).
    pub fn unit(&self) -> &'static str {
        ClosedLoopModel::declaration()
            .by_name(self.name)
            .and_then(|v| v.unit)
            .unwrap_or("")
    }
}

impl std::fmt::Debug for Gain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} in [{}, {}] {}", self.name, self.lower, self.upper, self.unit())
    }
}

/// A [`Gain`] named `$name` with the bounds `[$lower, $upper]` that reads and writes the
/// [`ControllerSettings`] field `$field` (a path such as `smc.k_f`).
macro_rules! gain {
    ($name:literal, $lower:expr, $upper:expr, $($field:ident).+) => {
        Gain {
            name: $name,
            lower: $lower,
            upper: $upper,
            get: |s| s.$($field).+,
            set: |s, v| s.$($field).+ = v,
        }
    };
}

/// The flatness law's gains (docs/model.md §4 steps 3 and 6). Bounds: a decade either side of the
/// paper's poles 225 and 1100 1/s, cut at what the 1e-4 s sample period allows
/// (`lambda · Ts` well below 1).
pub const FLATNESS_GAINS: [Gain; 2] = [
    gain!("ctrl.lambda_phi", 20.0, 2000.0, lambda_phi),
    gain!("ctrl.lambda_F", 100.0, 5000.0, lambda_f),
];

/// The sliding-mode law's gains (docs/model.md §4.1, `ctrl.smc.*`). Inside the boundary layers the
/// laws are linear with the poles `c` and `k/Φ` (angle) and `k_F/Φ_F` (force), so the bounds
/// span the flatness law's range of poles; the layers' lower bounds lie above the noise the
/// surfaces carry (rate estimate noise of order 0.01 rad/s, force estimate noise of order
/// 0.05 N from the 500 Pa pressure noise), below which the `sat` would switch on noise and
/// the valves chatter.
pub const SLIDING_MODE_GAINS: [Gain; 5] = [
    gain!("ctrl.smc.c", 20.0, 2000.0, smc.c),
    gain!("ctrl.smc.k", 10.0, 1e5, smc.k),
    gain!("ctrl.smc.boundary", 0.05, 50.0, smc.boundary),
    gain!("ctrl.smc.k_F", 100.0, 1e6, smc.k_f),
    gain!("ctrl.smc.boundary_F", 0.1, 50.0, smc.boundary_f),
];

/// The backstepping law's gains (docs/model.md §4.1, `ctrl.bs.*`): the range of the flatness law's
/// poles, which they generalise, with `k1 ≤ 1000 1/s` and `k2 ≤ 500 1/s`. The noisy S1 cost
/// keeps falling (slightly) towards larger `k1`, `k2`, but there the loop has no margin left:
/// searches with the bounds at 2000 1/s found (1558, 402, 1544) and (1000, 2000, 503) 1/s,
/// which hold the plate on S1 with the cost's +10 % model, yet let a frictionless plate (no
/// joint damping) diverge on clean S1 (0.08–0.12 rad, 8.7–9.4 bar), and (1000, 2000, 503) and
/// (1000, 1000, 1500) also S1 with +10 % inertia alone; (1000, 400, 1000) and (700, 400, 1500)
/// track both to 8e-8 and 1.15e-4 rad.
pub const BACKSTEPPING_GAINS: [Gain; 3] = [
    gain!("ctrl.bs.k1", 20.0, 1000.0, bs.k1),
    gain!("ctrl.bs.k2", 20.0, 500.0, bs.k2),
    gain!("ctrl.bs.k3", 100.0, 5000.0, bs.k3),
];

/// Every control law, in the order of their `ctrl.law` codes.
pub const LAWS: [ControlLaw; 3] = [ControlLaw::Flatness, ControlLaw::SlidingMode, ControlLaw::Backstepping];

/// The gains `cargo xtask tune --law <law>` searches over.
pub fn law_gains(law: ControlLaw) -> &'static [Gain] {
    match law {
        ControlLaw::Flatness => &FLATNESS_GAINS,
        ControlLaw::SlidingMode => &SLIDING_MODE_GAINS,
        ControlLaw::Backstepping => &BACKSTEPPING_GAINS,
    }
}

/// The law's name in tables and messages.
pub fn law_name(law: ControlLaw) -> &'static str {
    match law {
        ControlLaw::Flatness => "flatness",
        ControlLaw::SlidingMode => "sliding mode",
        ControlLaw::Backstepping => "backstepping",
    }
}

/// `base` switched to `law` with `ctrl.model.full_dynamics = full_dynamics`.
pub fn configured(base: &ControllerSettings, law: ControlLaw, full_dynamics: bool) -> ControllerSettings {
    ControllerSettings {
        law,
        full_dynamics,
        ..base.clone()
    }
}

/// The controller settings that run `law` with the paper's fixed inertia model.
pub fn settings_for_law(base: &ControllerSettings, law: ControlLaw) -> ControllerSettings {
    configured(base, law, false)
}

/// `settings` with the gains set to `exp(position)` (the search runs in the logarithms).
pub fn settings_at(base: &ControllerSettings, gains: &[Gain], log_position: &[f64]) -> ControllerSettings {
    let mut settings = base.clone();
    for (gain, x) in gains.iter().zip(log_position) {
        (gain.set)(&mut settings, x.exp());
    }
    settings
}
