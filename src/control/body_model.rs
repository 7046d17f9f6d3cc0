//! The controller's model of the plate's rigid-body dynamics, `M omega' + C = tau_M + tau_g − tau_f`:
//! with `J` fixed (the paper, docs/model.md §4 steps 2 and 4) `M = J = diag(I1, I2)` and `C = 0`; with
//! `ctrl.model.full_dynamics` (docs/model.md §4.1) the pose-dependent mass matrix and the Coriolis and
//! centrifugal terms of docs/model.md §3.4, evaluated by the plant's own functions
//! ([`crate::physics::dynamics`]). The gravity torque is pose-dependent in both.

use crate::physics::dynamics::{gravity_torque, mass_matrix, velocity_terms};
use crate::physics::kinematics::Rotation;
use crate::physics::params::Body;
use crate::physics::scalar::Scalar;
use num_dual::Dual64;

/// The terms of `M omega' + C = tau_M + tau_g − tau_f` at one state (per axis; `M` is diagonal
/// for this joint, docs/model.md §3.4).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyTerms<T = f64> {
    /// Diagonal of the mass matrix, kg m².
    pub mass: [T; 2],
    /// Coriolis and centrifugal terms `C(phi, omega)`, N m (0 with `J` fixed).
    pub velocity: [T; 2],
    /// Gravity torque `tau_g(phi)`, N m.
    pub gravity: [T; 2],
}

/// The terms at the pose `rot` and rate `omega`; `full` selects the model of docs/model.md §4.1.
#[inline]
pub fn body_terms<T: Scalar>(body: &Body, full: bool, rot: &Rotation<T>, omega: [T; 2]) -> BodyTerms<T> {
    let gravity = gravity_torque(body, rot);
    if full {
        BodyTerms {
            mass: mass_matrix(body, rot),
            velocity: velocity_terms(body, rot, omega),
            gravity,
        }
    } else {
        BodyTerms {
            mass: [T::from(body.inertia[0]), T::from(body.inertia[1])],
            velocity: [T::zero(); 2],
            gravity,
        }
    }
}

impl BodyTerms {
    /// The paper's model (`J` fixed) with the gravity torque already evaluated.
    #[inline]
    pub fn fixed(body: &Body, gravity: [f64; 2]) -> Self {
        Self {
            mass: [body.inertia[0], body.inertia[1]],
            velocity: [0.0; 2],
            gravity,
        }
    }

    /// The angular acceleration the model predicts, `omega' = M⁻¹(tau_M + tau_g − tau_f − C)`.
    pub fn acceleration(&self, muscle_torque: [f64; 2], friction: [f64; 2]) -> [f64; 2] {
        std::array::from_fn(|j| (muscle_torque[j] + self.gravity[j] - friction[j] - self.velocity[j]) / self.mass[j])
    }
}

/// The time derivatives of the terms along a motion with rate `omega` and acceleration
/// `omega_dot` at `phi`: exact, by forward-mode differentiation of the same functions
/// (`phi = phi + omega ε`, `omega = omega + omega_dot ε`).
pub fn body_terms_rate(body: &Body, full: bool, phi: [f64; 2], omega: [f64; 2], omega_dot: [f64; 2]) -> BodyTerms {
    let rot = Rotation::new([Dual64::new(phi[0], omega[0]), Dual64::new(phi[1], omega[1])]);
    let rate = [Dual64::new(omega[0], omega_dot[0]), Dual64::new(omega[1], omega_dot[1])];
    let t = body_terms(body, full, &rot, rate);
    BodyTerms {
        mass: t.mass.map(|x| x.eps),
        velocity: t.velocity.map(|x| x.eps),
        gravity: t.gravity.map(|x| x.eps),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_inertia_is_the_papers_j_and_full_dynamics_the_plants_mass_matrix() {
        let body = Body::default();
        let rot = Rotation::new([0.1, 0.15]);
        let fixed = body_terms(&body, false, &rot, [1.0, -2.0]);
        assert_eq!(fixed.mass, [body.inertia[0], body.inertia[1]]);
        assert_eq!(fixed.velocity, [0.0; 2]);
        let full = body_terms(&body, true, &rot, [1.0, -2.0]);
        // I1 cos²(0.15) + I3 sin²(0.15): 1.68 % above I1 with the defaults (the 1.7 % quoted in docs/control_laws.md).
        let [i1, i2, i3] = body.inertia;
        let expected = i1 * 0.15f64.cos().powi(2) + i3 * 0.15f64.sin().powi(2);
        assert!((full.mass[0] - expected).abs() < 1e-15, "{}", full.mass[0]);
        assert!((full.mass[0] / i1 - 1.0168).abs() < 5e-4, "{}", full.mass[0] / i1);
        assert_eq!(full.mass[1], i2);
        assert_eq!(full.gravity, fixed.gravity);
        // The model's acceleration is the plant's (physics::dynamics::accelerations) for the
        // same generalised forces.
        let q = [0.02, -0.01];
        let a = full.acceleration(q, [0.0; 2]);
        let plant = crate::physics::dynamics::accelerations(
            &body,
            &rot,
            [1.0, -2.0],
            [q[0] + full.gravity[0], q[1] + full.gravity[1]],
        );
        for j in 0..2 {
            assert!((a[j] - plant[j]).abs() < 1e-12 * plant[j].abs(), "{a:?} vs {plant:?}");
        }
    }

    #[test]
    fn time_derivatives_match_central_differences_along_a_motion() {
        let body = Body::default();
        let (phi, omega, omega_dot) = ([0.12, -0.2], [1.3, 0.9], [-20.0, 35.0]);
        for full in [false, true] {
            let rate = body_terms_rate(&body, full, phi, omega, omega_dot);
            let at = |t: f64| {
                let p = [0, 1].map(|j| phi[j] + omega[j] * t + 0.5 * omega_dot[j] * t * t);
                let w = [0, 1].map(|j| omega[j] + omega_dot[j] * t);
                body_terms(&body, full, &Rotation::new(p), w)
            };
            let h = 1e-6;
            let (plus, minus) = (at(h), at(-h));
            for j in 0..2 {
                let fd = |a: f64, b: f64| (a - b) / (2.0 * h);
                assert!((rate.mass[j] - fd(plus.mass[j], minus.mass[j])).abs() < 1e-12);
                assert!((rate.velocity[j] - fd(plus.velocity[j], minus.velocity[j])).abs() < 1e-9);
                assert!((rate.gravity[j] - fd(plus.gravity[j], minus.gravity[j])).abs() < 1e-9);
            }
        }
    }
}
