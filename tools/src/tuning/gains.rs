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

/// The flatness law's gains (docs/model.md §4 steps 3 and 6). Bounds: a decade either side of the
/// paper's poles 225 and 1100 1/s, cut at what the 1e-4 s sample period allows
/// (`lambda · Ts` well below 1).
pub const FLATNESS_GAINS: [Gain; 2] = [
    Gain {
        name: "ctrl.lambda_phi",
        lower: 20.0,
        upper: 2000.0,
        get: |s| s.lambda_phi,
        set: |s, v| s.lambda_phi = v,
    },
    Gain {
        name: "ctrl.lambda_F",
        lower: 100.0,
        upper: 5000.0,
        get: |s| s.lambda_f,
        set: |s, v| s.lambda_f = v,
    },
];

/// The sliding-mode law's gains (docs/model.md §4.1, `ctrl.smc.*`). Inside the boundary layers the
/// laws are linear with the poles `c` and `k/Φ` (angle) and `k_F/Φ_F` (force), so the bounds
/// span the flatness law's range of poles; the layers' lower bounds lie above the noise the
/// surfaces carry (rate estimate noise of order 0.01 rad/s, force estimate noise of order
/// 0.05 N from the 500 Pa pressure noise), below which the `sat` would switch on noise and
/// the valves chatter.
pub const SLIDING_MODE_GAINS: [Gain; 5] = [
    Gain {
        name: "ctrl.smc.c",
        lower: 20.0,
        upper: 2000.0,
        get: |s| s.smc.c,
        set: |s, v| s.smc.c = v,
    },
    Gain {
        name: "ctrl.smc.k",
        lower: 10.0,
        upper: 1e5,
        get: |s| s.smc.k,
        set: |s, v| s.smc.k = v,
    },
    Gain {
        name: "ctrl.smc.boundary",
        lower: 0.05,
        upper: 50.0,
        get: |s| s.smc.boundary,
        set: |s, v| s.smc.boundary = v,
    },
    Gain {
        name: "ctrl.smc.k_F",
        lower: 100.0,
        upper: 1e6,
        get: |s| s.smc.k_f,
        set: |s, v| s.smc.k_f = v,
    },
    Gain {
        name: "ctrl.smc.boundary_F",
        lower: 0.1,
        upper: 50.0,
        get: |s| s.smc.boundary_f,
        set: |s, v| s.smc.boundary_f = v,
    },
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
    Gain {
        name: "ctrl.bs.k1",
        lower: 20.0,
        upper: 1000.0,
        get: |s| s.bs.k1,
        set: |s, v| s.bs.k1 = v,
    },
    Gain {
        name: "ctrl.bs.k2",
        lower: 20.0,
        upper: 500.0,
        get: |s| s.bs.k2,
        set: |s, v| s.bs.k2 = v,
    },
    Gain {
        name: "ctrl.bs.k3",
        lower: 100.0,
        upper: 5000.0,
        get: |s| s.bs.k3,
        set: |s, v| s.bs.k3 = v,
    },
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
