//! Sliding-mode control with boundary layers (docs/model.md §4.1, `ctrl.law = 1`): the angle loop's
//! `v` and the force loop's `v_F`, in place of the flatness law's eqs. 32 and 37. Everything
//! else (inverse kinematics, Kalman filter, the desired torques of eq. 33, allocation and the
//! mass-flow law of eq. 36) is shared. Derivation and stability argument: `docs/control_laws.md`.

use super::flatness::AxisReference;
use serde::{Deserialize, Serialize};

/// The gains `ctrl.smc.*`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlidingModeGains {
    /// Slope `c` of the angle surface `s = (omega − phi_d') + c (phi − phi_d)`, 1/s.
    pub c: f64,
    /// Switching gain `k` of the angle loop, rad/s².
    pub k: f64,
    /// Boundary layer `Φ` of the angle surface, rad/s (0: the discontinuous `sign`).
    pub boundary: f64,
    /// Switching gain `k_F` of the force loop, N/s.
    pub k_f: f64,
    /// Boundary layer `Φ_F` of the force surface, N (0: `sign`).
    pub boundary_f: f64,
}

impl Default for SlidingModeGains {
    /// Inside the boundary layers the laws are linear with the poles `c` and `k/Φ` (angle)
    /// and `k_F/Φ_F` (force). These come from the tuner (README, "Control laws, their tuning
    /// and comparison"): `c` stays at the paper's 225 1/s (eq. 43), the layer pole `k/Φ` = 349
    /// 1/s is faster, the force pole `k_F/Φ_F` = 104 1/s slower than the paper's 1100 1/s
    /// (less pressure noise reaches the valves), with the chattering measure held within 1.15
    /// times the paper's law's.
    fn default() -> Self {
        // tuned by cargo xtask tune --law 1 --model-error --chattering-limit 1.15 --particles 20
        // --iterations 25 (noisy S1, 5 s, exact and +10 % model; cost 0.692 -> 0.527)
        Self {
            c: 222.2,
            k: 786.5,
            boundary: 2.251,
            k_f: 2536.0,
            boundary_f: 24.47,
        }
    }
}

impl SlidingModeGains {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.c.is_finite() && self.c > 0.0) {
            return Err(format!("ctrl.smc.c = {} must be positive", self.c));
        }
        for (name, v) in [
            ("ctrl.smc.k", self.k),
            ("ctrl.smc.boundary", self.boundary),
            ("ctrl.smc.k_F", self.k_f),
            ("ctrl.smc.boundary_F", self.boundary_f),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v} must be finite and not negative"));
            }
        }
        Ok(())
    }
}

/// `sat(x / width)`: linear inside the boundary layer `|x| ≤ width`, ±1 outside; a layer of
/// zero width is the discontinuous `sign(x)` of ideal sliding mode (0 at 0).
#[inline]
pub fn saturation(x: f64, width: f64) -> f64 {
    if width > 0.0 {
        (x / width).clamp(-1.0, 1.0)
    } else if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Angle loop: `s = (omega − phi_d') + c (phi − phi_d)`,
/// `v = phi_d'' − c (omega − phi_d') − k sat(s/Φ)`; with `J phi'' = J v` (eq. 33's torque) the
/// surface obeys `s' = −k sat(s/Φ)` plus the lumped model error.
#[inline]
pub fn angle_control(g: &SlidingModeGains, reference: &AxisReference, phi: f64, omega: f64) -> f64 {
    let rate_error = omega - reference.rate;
    let s = rate_error + g.c * (phi - reference.phi);
    reference.acceleration - g.c * rate_error - g.k * saturation(s, g.boundary)
}

/// Force loop: `s_F = F_est − F_d`, `v_F = F_d' − k_F sat(s_F/Φ_F)` (the mass-flow law makes
/// `F' = v_F`, so `s_F' = −k_F sat(s_F/Φ_F)` plus the force model's error).
#[inline]
pub fn force_control(g: &SlidingModeGains, desired: f64, desired_rate: f64, estimate: f64) -> f64 {
    desired_rate - g.k_f * saturation(estimate - desired, g.boundary_f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_surface_is_reached_in_the_time_the_switching_gain_allows_then_the_error_decays_with_c() {
        // Ideal double integrator phi'' = v, zero reference, start at rest 0.05 rad off: far
        // outside the layer s' = −k, so s reaches the layer after (s0 − Φ)/k; on the surface
        // the error decays as e^{−c t}.
        let g = SlidingModeGains {
            c: 20.0,
            k: 50.0,
            boundary: 0.05,
            ..Default::default()
        };
        let r = AxisReference::default();
        let (mut phi, mut omega) = (0.05, 0.0);
        let s0 = g.c * phi;
        let h = 1e-6;
        let mut t = 0.0;
        let reach = (s0 - g.boundary) / g.k;
        while t < reach - 1e-3 {
            let v = angle_control(&g, &r, phi, omega);
            omega += h * v;
            phi += h * omega;
            t += h;
        }
        let s = omega + g.c * phi;
        assert!(s > g.boundary, "not yet in the layer: s = {s}");
        assert!((s - (s0 - g.k * t)).abs() < 1e-3, "s = {s}, expected {}", s0 - g.k * t);
        for _ in 0..(0.5 / h) as usize {
            let v = angle_control(&g, &r, phi, omega);
            omega += h * v;
            phi += h * omega;
        }
        assert!((omega + g.c * phi).abs() < 1e-6, "on the surface");
    }

    #[test]
    fn saturation_is_linear_inside_the_layer_and_sign_without_one() {
        assert_eq!(saturation(0.5, 2.0), 0.25);
        assert_eq!(saturation(-5.0, 2.0), -1.0);
        assert_eq!(saturation(1e-12, 0.0), 1.0);
        assert_eq!(saturation(-1e-12, 0.0), -1.0);
        assert_eq!(saturation(0.0, 0.0), 0.0);
    }
}
