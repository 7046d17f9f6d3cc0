//! Rigid-body dynamics of the top plate on the universal joint (docs/model.md §3.4).

use super::kinematics::Rotation;
use super::params::{Body, EndStop, Friction};
use super::scalar::Scalar;

/// Friction torque per axis, `tau_f = b omega + tau_R tanh(omega/eps)` (eq. 39).
#[inline]
pub fn friction_torque<T: Scalar>(f: &Friction, omega: T) -> T {
    omega * f.viscous + (omega / f.eps).tanh() * f.coulomb
}

/// Generalised gravity torques of the centre of mass above the joint: it tips the plate away
/// from upright, `(m g d_c sin phi1 cos phi2, m g d_c cos phi1 sin phi2)`.
#[inline]
pub fn gravity_torque<T: Scalar>(body: &Body, rot: &Rotation<T>) -> [T; 2] {
    let ([s1, s2], [c1, c2]) = (rot.sin, rot.cos);
    let w = body.mass * body.g * body.com_height;
    [s1 * w * c2, c1 * w * s2]
}

/// End-stop torque: a spring–damper acting on the excess beyond `±phi_stop`, zero inside
/// (and at `±phi_stop` itself, where a dual gets the inside derivative 0).
#[inline]
pub fn end_stop_torque<T: Scalar>(stop: &EndStop, phi: T, omega: T) -> T {
    let excess = if phi.re() > stop.phi_stop {
        phi - stop.phi_stop
    } else if phi.re() < -stop.phi_stop {
        phi + stop.phi_stop
    } else {
        return T::zero();
    };
    excess * -stop.stiffness - omega * stop.damping
}

/// The diagonal of the mass matrix of the Lagrange equations of docs/model.md §3.4,
/// `M(phi) = diag(I1 cos²phi2 + I3 sin²phi2, I2)` (the plate's inertia seen by each axis).
#[inline]
pub fn mass_matrix<T: Scalar>(body: &Body, rot: &Rotation<T>) -> [T; 2] {
    let [i1, i2, i3] = body.inertia;
    let (s2, c2) = (rot.sin[1], rot.cos[1]);
    [c2 * i1 * c2 + s2 * i3 * s2, T::from(i2)]
}

/// The velocity terms of the Lagrange equations of docs/model.md §3.4 (Coriolis and centrifugal),
/// `C(phi, omega) = (2 (I3 − I1) sin phi2 cos phi2 phi1' phi2', −(I3 − I1) sin phi2 cos phi2 phi1'²)`,
/// so that `M(phi) omega' + C(phi, omega) = Q`.
#[inline]
pub fn velocity_terms<T: Scalar>(body: &Body, rot: &Rotation<T>, omega: [T; 2]) -> [T; 2] {
    let [i1, _, i3] = body.inertia;
    let (s2, c2) = (rot.sin[1], rot.cos[1]);
    let coupling = s2 * (i3 - i1) * c2;
    [coupling * 2.0 * omega[0] * omega[1], -(coupling * omega[0] * omega[0])]
}

/// Angular accelerations from the generalised forces `q` (muscle torque minus friction plus
/// gravity and end stops) by the Lagrange equations of docs/model.md §3.4,
/// `omega' = M(phi)⁻¹ (Q − C(phi, omega))`:
/// `(I1 cos²phi2 + I3 sin²phi2) phi1'' + 2 (I3 − I1) sin phi2 cos phi2 phi1' phi2' = Q1`,
/// `I2 phi2'' − (I3 − I1) sin phi2 cos phi2 phi1'² = Q2`.
#[inline]
pub fn accelerations<T: Scalar>(body: &Body, rot: &Rotation<T>, omega: [T; 2], q: [T; 2]) -> [T; 2] {
    let m11 = mass_matrix(body, rot)[0];
    let c = velocity_terms(body, rot, omega);
    // q − (−x) is q + x exactly in IEEE arithmetic, and M22 = I2 divides as the parameter
    // itself (for duals too): the same numbers as the equations written out.
    [(q[0] - c[0]) / m11, (q[1] - c[1]) / body.inertia[1]]
}

/// Kinetic energy `½(I1 phi1'² cos²phi2 + I2 phi2'² + I3 phi1'² sin²phi2)` from the body-frame
/// angular velocity `(phi1' cos phi2, phi2', phi1' sin phi2)`; used to check the equations.
pub fn kinetic_energy(body: &Body, phi: [f64; 2], omega: [f64; 2]) -> f64 {
    let [i1, i2, i3] = body.inertia;
    let (s2, c2) = phi[1].sin_cos();
    0.5 * (i1 * (omega[0] * c2).powi(2) + i2 * omega[1].powi(2) + i3 * (omega[0] * s2).powi(2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::embedded_rk::{AcceptedStep, EmbeddedRk, Tolerances};

    #[test]
    fn free_rotation_conserves_kinetic_energy() {
        // No torques: the Lagrange equations must conserve ½ωᵀIω (an independent invariant).
        let body = Body {
            inertia: [5e-4, 6e-4, 9e-4],
            ..Default::default()
        };
        let mut x = [0.1, -0.2, 3.0, -2.0];
        let e0 = kinetic_energy(&body, [x[0], x[1]], [x[2], x[3]]);
        let mut solver = EmbeddedRk::new(Tolerances {
            rtol: 1e-10,
            atol: [1e-12; 4],
        });
        solver
            .integrate(
                0.0,
                0.5,
                &mut x,
                |_: f64, x: &[f64; 4]| {
                    let a = accelerations(&body, &Rotation::new([x[0], x[1]]), [x[2], x[3]], [0.0, 0.0]);
                    [x[2], x[3], a[0], a[1]]
                },
                |_: &AcceptedStep<'_, 4>| {},
            )
            .unwrap();
        let e1 = kinetic_energy(&body, [x[0], x[1]], [x[2], x[3]]);
        assert!(((e1 - e0) / e0).abs() < 1e-8, "{e0} -> {e1}");
    }

    #[test]
    fn small_angles_reduce_to_j_phi_ddot_equals_tau() {
        let body = Body::default();
        let q = [0.01, -0.02];
        let a = accelerations(&body, &Rotation::new([1e-9, -1e-9]), [0.0, 0.0], q);
        assert!((a[0] - q[0] / body.inertia[0]).abs() < 1e-9 * a[0].abs());
        assert!((a[1] - q[1] / body.inertia[1]).abs() < 1e-9 * a[1].abs());
    }

    #[test]
    fn friction_and_stops() {
        let f = Friction::default();
        assert_eq!(friction_torque(&f, 0.0), 0.0);
        // Far above eps the Coulomb part saturates at tau_R.
        assert!((friction_torque(&f, 1.0) - (0.1 + 0.0015)).abs() < 1e-12);
        let stop = EndStop::default();
        assert_eq!(end_stop_torque(&stop, 0.3, 1.0), 0.0);
        assert!((end_stop_torque(&stop, 0.36, 0.5) - (-1000.0 * 0.01 - 0.5)).abs() < 1e-9);
        assert!((end_stop_torque(&stop, -0.36, 0.0) - 10.0).abs() < 1e-9);
    }
}
