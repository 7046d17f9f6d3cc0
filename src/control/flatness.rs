//! Flatness-based control laws (paper §4): the angle controller (eq. 32) and desired torques
//! (eq. 33), and the muscle force controller (eq. 37).

/// Reference of one axis: angle and its first three derivatives (the jerk is what the
/// backstepping law's analytic virtual-control derivatives need, docs/model.md §4.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AxisReference {
    pub phi: f64,
    pub rate: f64,
    pub acceleration: f64,
    pub jerk: f64,
}

/// Angle controller, eq. 32: `v = phi_d'' + a1 (phi_d' − omega) + a0 (phi_d − phi)` with the
/// double pole `lambda`: `a0 = lambda²`, `a1 = 2 lambda` (eq. 43).
#[inline]
pub fn angle_control(reference: &AxisReference, phi: f64, omega: f64, lambda: f64) -> f64 {
    reference.acceleration + 2.0 * lambda * (reference.rate - omega) + lambda * lambda * (reference.phi - phi)
}

/// Desired torque, eq. 33: `tau_d = J v + tau_f_est − tau_g`.
#[inline]
pub fn desired_torque(inertia: f64, v: f64, friction_estimate: f64, gravity: f64) -> f64 {
    inertia * v + friction_estimate - gravity
}

/// Force controller, eq. 37: `v_F = F_d' + a0F (F_d − F_est)`.
#[inline]
pub fn force_control(desired: f64, desired_rate: f64, estimate: f64, lambda_f: f64) -> f64 {
    desired_rate + lambda_f * (desired - estimate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_error_dynamics_have_the_double_pole() {
        // With phi'' = v exactly, e = phi_d − phi obeys e'' + 2λ e' + λ² e = 0: integrate it and
        // compare with the analytic solution e(t) = (1 + λ t) e^{−λ t} e0.
        let lambda = 225.0;
        let (mut phi, mut omega) = (0.01, 0.0);
        let r = AxisReference::default();
        let h = 1e-7;
        for _ in 0..(0.01 / h) as usize {
            let v = angle_control(&r, phi, omega, lambda);
            omega += h * v;
            phi += h * omega;
        }
        let expected = -(1.0 + lambda * 0.01) * (-lambda * 0.01f64).exp() * -0.01;
        assert!((phi - expected).abs() < 1e-6, "{phi} vs {expected}");
    }
}
