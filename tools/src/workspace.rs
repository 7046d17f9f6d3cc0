//! The feasible workspace (paper §5.2, figs. 9–10, docs/model.md §6): the angles at which the plate can
//! be held at rest with a given mean muscle force, within the pressure range, the fitted
//! contraction range and above a force floor. Nothing in here knows about FMI.

use pneumatic_robot::control::allocation::allocate;
use pneumatic_robot::physics::dynamics::gravity_torque;
use pneumatic_robot::physics::kinematics::{muscles, Rotation};
use pneumatic_robot::physics::PlantParameters;

/// Limits a static pose must respect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkspaceLimits {
    /// Mean muscle force of the allocation, N.
    pub mean_force: f64,
    /// Lowest admissible single-muscle force, N.
    pub force_floor: f64,
    /// Admissible absolute pressure range, Pa.
    pub p_min: f64,
    pub p_max: f64,
    /// Largest relative contraction of the force-law fit (0.21 for the DMSP-10-250 map).
    pub max_relative_contraction: f64,
}

impl WorkspaceLimits {
    pub fn new(params: &PlantParameters, mean_force: f64) -> Self {
        Self {
            mean_force,
            force_floor: 0.0,
            p_min: params.valve.p_min,
            p_max: params.valve.p_max,
            max_relative_contraction: 0.21,
        }
    }
}

/// Why a pose cannot be held (the first limit violated, with the muscle's number 1..3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    Reachable,
    ForceBelowFloor {
        muscle: usize,
    },
    /// Stretched beyond its nominal length (negative contraction), where the fit has no data.
    Overstretched {
        muscle: usize,
    },
    /// Contracted beyond the largest contraction of the fit.
    ContractionOutsideFit {
        muscle: usize,
    },
    PressureAboveMax {
        muscle: usize,
    },
    PressureBelowMin {
        muscle: usize,
    },
    Singular,
}

impl Verdict {
    pub fn is_reachable(self) -> bool {
        self == Self::Reachable
    }

    /// Short text for tables and plots.
    pub fn reason(self) -> String {
        match self {
            Self::Reachable => "reachable".into(),
            Self::ForceBelowFloor { muscle } => format!("muscle {muscle}: force below the floor"),
            Self::Overstretched { muscle } => format!("muscle {muscle}: stretched beyond its nominal length"),
            Self::ContractionOutsideFit { muscle } => format!("muscle {muscle}: contracted beyond the fitted range"),
            Self::PressureAboveMax { muscle } => format!("muscle {muscle}: needs more than p_max"),
            Self::PressureBelowMin { muscle } => format!("muscle {muscle}: needs less than p_min"),
            Self::Singular => "allocation matrix singular".into(),
        }
    }
}

/// The static analysis of one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub phi: [f64; 2],
    pub forces: [f64; 3],
    pub pressures: [f64; 3],
    pub contractions: [f64; 3],
    pub verdict: Verdict,
}

/// Forces that hold `phi` at rest (the muscle torques cancel gravity) with the mean force of
/// `limits`, the pressures they need, and the verdict.
pub fn analyse(params: &PlantParameters, limits: &WorkspaceLimits, phi: [f64; 2]) -> Pose {
    let rot = Rotation::new(phi);
    let k = muscles(&params.geometry, &rot);
    let gravity = gravity_torque(&params.body, &rot);
    let mut pose = Pose {
        phi,
        forces: [f64::NAN; 3],
        pressures: [f64::NAN; 3],
        contractions: k.contraction,
        verdict: Verdict::Singular,
    };
    // No floor in the allocation itself: the question is whether the plain allocation works.
    let Some(a) = allocate(&k, [-gravity[0], -gravity[1]], limits.mean_force, f64::NEG_INFINITY) else {
        return pose;
    };
    pose.forces = a.forces;
    pose.pressures = std::array::from_fn(|i| params.force.pressure_for_force(k.contraction[i], a.forces[i]));
    let max_dl = limits.max_relative_contraction * params.geometry.nominal_length;
    pose.verdict = (0..3)
        .find_map(|i| {
            let muscle = i + 1;
            if a.forces[i] < limits.force_floor {
                Some(Verdict::ForceBelowFloor { muscle })
            } else if k.contraction[i] < 0.0 {
                Some(Verdict::Overstretched { muscle })
            } else if k.contraction[i] > max_dl {
                Some(Verdict::ContractionOutsideFit { muscle })
            } else if pose.pressures[i].is_nan() || pose.pressures[i] > limits.p_max {
                // A NaN pressure (no finite solution) counts as above the maximum.
                Some(Verdict::PressureAboveMax { muscle })
            } else if pose.pressures[i] < limits.p_min {
                Some(Verdict::PressureBelowMin { muscle })
            } else {
                None
            }
        })
        .unwrap_or(Verdict::Reachable);
    pose
}

/// Analyses a square grid `phi1, phi2 ∈ [−half_width, half_width]` with `n × n` points.
pub fn map(params: &PlantParameters, limits: &WorkspaceLimits, half_width: f64, n: usize) -> Vec<Pose> {
    let at = |k: usize| -half_width + 2.0 * half_width * k as f64 / (n.max(2) - 1) as f64;
    (0..n)
        .flat_map(|a| (0..n).map(move |b| (at(a), at(b))))
        .map(|(p1, p2)| analyse(params, limits, [p1, p2]))
        .collect()
}

/// Largest angle reachable from the centre along the direction `(cos θ, sin θ)` in the
/// `(phi1, phi2)` plane, scanning outward in steps of `resolution` up to the end stops.
pub fn reach_along(params: &PlantParameters, limits: &WorkspaceLimits, direction: f64, resolution: f64) -> f64 {
    let (s, c) = direction.sin_cos();
    let mut reached = 0.0;
    let mut r = resolution;
    while r <= params.stop.phi_stop + 1e-12 {
        if !analyse(params, limits, [r * c, r * s]).verdict.is_reachable() {
            break;
        }
        reached = r;
        r += resolution;
    }
    reached
}

/// The reachable interval of each axis with the other at zero: `[[min1, max1], [min2, max2]]`.
pub fn axis_ranges(params: &PlantParameters, limits: &WorkspaceLimits, resolution: f64) -> [[f64; 2]; 2] {
    use std::f64::consts::PI;
    [
        [
            -reach_along(params, limits, PI, resolution),
            reach_along(params, limits, 0.0, resolution),
        ],
        [
            -reach_along(params, limits, -PI / 2.0, resolution),
            reach_along(params, limits, PI / 2.0, resolution),
        ],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_is_reachable_at_50_newton() {
        let params = PlantParameters::default();
        let pose = analyse(&params, &WorkspaceLimits::new(&params, 50.0), [0.0, 0.0]);
        assert!(pose.verdict.is_reachable());
        assert!((pose.pressures[0] - 4.45e5).abs() < 0.01e5);
    }

    #[test]
    fn the_map_has_the_three_fold_symmetry_of_the_muscles() {
        // Small angles: the tilt direction of the plate is (phi2, −phi1), and rotating it by
        // 120° maps the muscle arrangement onto itself, so the reachable radius repeats.
        let params = PlantParameters::default();
        let limits = WorkspaceLimits::new(&params, 100.0);
        let third = 2.0 * std::f64::consts::PI / 3.0;
        for k in 0..12 {
            let theta = k as f64 * third / 12.0;
            let r: Vec<f64> = (0..3)
                .map(|m| reach_along(&params, &limits, theta + m as f64 * third, 1e-3))
                .collect();
            let spread =
                r.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - r.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(spread <= 0.05 * r[0] + 2e-3, "θ = {theta}: {r:?}");
        }
    }

    #[test]
    fn a_pose_that_needs_more_than_8_bar_is_reported() {
        let params = PlantParameters::default();
        // At 200 N mean force, tilting to phi1 = −0.3 rad contracts muscle 1 so far that it
        // needs more than the 8 bar supply to carry its share.
        let limits = WorkspaceLimits::new(&params, 200.0);
        let pose = analyse(&params, &limits, [-0.3, 0.0]);
        assert!(matches!(pose.verdict, Verdict::PressureAboveMax { .. }), "{pose:?}");
        let muscle = match pose.verdict {
            Verdict::PressureAboveMax { muscle } => muscle,
            _ => unreachable!(),
        };
        assert!(pose.pressures[muscle - 1] > 8e5);
    }
}
