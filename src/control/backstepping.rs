//! Backstepping through the actuator dynamics (docs/model.md §4.1, `ctrl.law = 2`). The chain
//! `phi' = omega`, `M omega' + C = tau_M + tau_g − tau_f`, `tau_M = A_tau(phi) F`, `F' = v_F`
//! (the last by the mass-flow law, eq. 36) is stabilised step by step:
//!
//! - angle error `e1 = phi − phi_d`, virtual rate `alpha = phi_d' − k1 e1`;
//! - rate error `e2 = omega − alpha`, virtual torque
//!   `tau_v = M (alpha' − e1 − k2 e2) + C + tau_f − tau_g` with `alpha' = phi_d'' − k1 (omega − phi_d')`;
//! - torque error `e3 = M⁻¹ (tau_M − tau_v)` (as an acceleration) and the mean-force error `e4`,
//!   together `ε = D A_f (F − F_d)` with `D = diag(M⁻¹, 1)` and `F_d = A_f⁻¹ [tau_v; F_m]`
//!   (the allocation, eqs. 27–30); the force loop
//!   `v_F = F_d' − k3 (F − F_d) − A_f⁻¹ ([M e2; 0] + D⁻¹ (D A_f)' (F − F_d))`
//!   gives `e3' = −k3 e3 − e2` (the cross-coupling that makes this backstepping rather than a
//!   cascade) and `e4' = −k3 e4`.
//!
//! With `V = ½|e1|² + ½|e2|² + ½|e3|² + ½ e4²`, `V' = −k1|e1|² − k2|e2|² − k3(|e3|² + e4²)`.
//! The derivatives of the virtual controls (`tau_v'`, hence `F_d'`) are analytic: `phi_d'''`
//! from the trajectory, `omega'` from the model, `M'`, `C'`, `tau_g'` and `A_f'` by forward-mode
//! differentiation of the model's own functions. Derivation: `docs/control_laws.md`.

use super::allocation::allocation_matrix;
use super::body_model::BodyTerms;
use super::flatness::AxisReference;
use crate::physics::kinematics::MuscleKinematics;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The gains `ctrl.bs.*`, 1/s each.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BacksteppingGains {
    /// Angle error gain `k1`.
    pub k1: f64,
    /// Rate error gain `k2`.
    pub k2: f64,
    /// Torque (force) error gain `k3`.
    pub k3: f64,
}

impl Default for BacksteppingGains {
    /// `e1' = −k1 e1 + e2`, `e2' = −e1 − k2 e2` has the poles of `s² + (k1 + k2) s + k1 k2 + 1`;
    /// the tuner (README, "Control laws, their tuning and comparison") puts `k1` and `k2` at
    /// their bounds 1000 and 500 1/s (the paper's double pole is 225 1/s, eq. 43) and the
    /// torque gain `k3` at 697 1/s, with the chattering measure within 1.15 times the paper's
    /// law's, no muscle within 5 N of slack in S1's start-up step beyond a few samples, and the
    /// loop stable on a frictionless plate (the bounds and that check keep the margin the
    /// noisy-S1 cost alone would spend; see `BACKSTEPPING_GAINS` in tools/src/tuning/gains.rs).
    fn default() -> Self {
        // tuned by cargo xtask tune --law 2 --model-error --chattering-limit 1.15
        // --stability-check --particles 16 --iterations 25 (noisy S1, 5 s, exact and +10 %
        // model; cost 0.699 -> 0.592)
        Self {
            k1: 1000.0,
            k2: 500.0,
            k3: 696.8,
        }
    }
}

impl BacksteppingGains {
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("ctrl.bs.k1", self.k1),
            ("ctrl.bs.k2", self.k2),
            ("ctrl.bs.k3", self.k3),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be positive"));
            }
        }
        Ok(())
    }
}

/// The angle stage's result: the virtual torque, its time derivative and the rate error.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VirtualTorque {
    /// `tau_v`, N m: the desired torque handed to the allocation.
    pub torque: [f64; 2],
    /// `tau_v'`, N m/s, analytic.
    pub rate: [f64; 2],
    /// `e2 = omega − alpha`, rad/s: what reaches the force loop.
    pub rate_error: [f64; 2],
}

/// The estimated motion the angle and rate steps work on, per axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub phi: [f64; 2],
    pub omega: [f64; 2],
    /// The model's acceleration `M⁻¹(tau_M + tau_g − tau_f − C)`, rad/s².
    pub omega_dot: [f64; 2],
    /// Friction torque estimate, N m.
    pub friction: [f64; 2],
    /// Its rate of change, N m/s: the observer's own dynamics (the Kalman filter's update of
    /// the friction state over one sample), since the friction itself has no model here.
    pub friction_rate: [f64; 2],
}

/// Angle and rate steps: `tau_v` and its analytic derivative along the model's motion.
/// `terms` are the model's `M`, `C`, `tau_g` at this state, `terms_rate` their time
/// derivatives along `m`.
// The axis index runs over the reference, the motion and the model terms at once.
#[allow(clippy::needless_range_loop)]
pub fn virtual_torque(
    g: &BacksteppingGains,
    reference: &[AxisReference; 2],
    m: &Motion,
    terms: &BodyTerms,
    terms_rate: &BodyTerms,
) -> VirtualTorque {
    let mut out = VirtualTorque::default();
    for j in 0..2 {
        let r = &reference[j];
        let e1 = m.phi[j] - r.phi;
        let alpha = r.rate - g.k1 * e1;
        let e2 = m.omega[j] - alpha;
        let alpha_rate = r.acceleration - g.k1 * (m.omega[j] - r.rate);
        // The −e1 term cancels V1's cross term e1 e2 (its weight, 1 1/s², is the textbook one;
        // it is small beside k1 k2).
        let acceleration = alpha_rate - e1 - g.k2 * e2;
        out.torque[j] = terms.mass[j] * acceleration + terms.velocity[j] + m.friction[j] - terms.gravity[j];
        // d/dt of the same expressions.
        let e1_rate = m.omega[j] - r.rate;
        let alpha_second = r.jerk - g.k1 * (m.omega_dot[j] - r.acceleration);
        let e2_rate = m.omega_dot[j] - alpha_rate;
        let acceleration_rate = alpha_second - e1_rate - g.k2 * e2_rate;
        out.rate[j] = terms_rate.mass[j] * acceleration
            + terms.mass[j] * acceleration_rate
            + terms_rate.velocity[j]
            + m.friction_rate[j]
            - terms_rate.gravity[j];
        out.rate_error[j] = e2;
    }
    out
}

/// The force step: `v_F` per muscle (the rate the mass-flow law is asked to give each force).
/// `k` is the kinematics at this pose and `arm_rate` the time derivative of its `∂l_i/∂phi_j`;
/// `f_des` the allocation of `tau_v`, with `floor_muscle` the muscle held at `ctrl.F_floor` when
/// the floor is active (the allocation's mean-force row is then that muscle's constraint).
/// `None` if the allocation matrix is singular.
#[allow(clippy::too_many_arguments)]
pub fn force_rates(
    g: &BacksteppingGains,
    k: &MuscleKinematics,
    arm_rate: &[[f64; 2]; 3],
    f_des: [f64; 3],
    f_est: [f64; 3],
    floor_muscle: Option<usize>,
    virtual_torque: &VirtualTorque,
    terms: &BodyTerms,
    terms_rate: &BodyTerms,
) -> Option<[f64; 3]> {
    let a = allocation_matrix(k);
    // A_f' F for the torque rows (the mean-force row is constant).
    let arm_rate_times = |f: [f64; 3]| -> [f64; 2] {
        std::array::from_fn(|j| -(arm_rate[0][j] * f[0] + arm_rate[1][j] * f[1] + arm_rate[2][j] * f[2]))
    };
    // F_d' from A_f F_d = [tau_v; F_m]: A_f F_d' = [tau_v' − A_tau' F_d; F_m' = 0]; with the
    // floor active the third row is F_d,i = F_floor instead, whose rate is 0 as well.
    let moved = arm_rate_times(f_des);
    let mut constraint = a;
    if let Some(i) = floor_muscle {
        for c in 0..3 {
            constraint[(2, c)] = if c == i { 1.0 } else { 0.0 };
        }
    }
    let f_des_rate = constraint.lu().solve(&Vector3::new(
        virtual_torque.rate[0] - moved[0],
        virtual_torque.rate[1] - moved[1],
        0.0,
    ))?;
    let error: [f64; 3] = std::array::from_fn(|i| f_est[i] - f_des[i]);
    let torque_error = k.torques(error);
    let error_moved = arm_rate_times(error);
    // A_f⁻¹ ([M e2; 0] + D⁻¹(D A_f)' e_F) with D⁻¹ D' = diag(−M'/M, 0).
    let cross = a.lu().solve(&Vector3::new(
        terms.mass[0] * virtual_torque.rate_error[0] + error_moved[0]
            - terms_rate.mass[0] / terms.mass[0] * torque_error[0],
        terms.mass[1] * virtual_torque.rate_error[1] + error_moved[1]
            - terms_rate.mass[1] / terms.mass[1] * torque_error[1],
        0.0,
    ))?;
    Some(std::array::from_fn(|i| f_des_rate[i] - g.k3 * error[i] - cross[i]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::allocation::allocate;
    use crate::control::body_model::{body_terms, body_terms_rate};
    use crate::physics::kinematics::{muscles, Rotation};
    use crate::physics::params::{Body, Geometry};
    use num_dual::Dual64;

    /// The errors `(e1, e2, e3, e4)` of the derivation at one instant.
    #[derive(Clone, Copy, Debug)]
    struct Errors {
        e1: [f64; 2],
        e2: [f64; 2],
        e3: [f64; 2],
        e4: f64,
    }

    impl Errors {
        fn lyapunov(&self) -> f64 {
            let sq = |x: [f64; 2]| x[0] * x[0] + x[1] * x[1];
            0.5 * (sq(self.e1) + sq(self.e2) + sq(self.e3) + self.e4 * self.e4)
        }
    }

    const GAINS: BacksteppingGains = BacksteppingGains {
        k1: 30.0,
        k2: 40.0,
        k3: 60.0,
    };
    /// Integration step: RK4, so the central differences below are exact to O(H²).
    const H: f64 = 1e-5;
    const STEPS: usize = 20_000;

    /// The closed loop of the law with the model it assumes: the plate
    /// `M omega' + C = A_tau F + tau_g − tau_f` with the forces obeying `F' = v_F` exactly.
    /// State `x = (phi1, phi2, omega1, omega2, F1, F2, F3)`; returns `x'` and the errors.
    fn closed_loop(full: bool, t: f64, x: &[f64; 7]) -> ([f64; 7], Errors, [f64; 3]) {
        let body = Body::default();
        let geometry = Geometry::default();
        let g = GAINS;
        let friction = [0.01, -0.005];
        let reference: [AxisReference; 2] = std::array::from_fn(|j| {
            let (a, w) = ([0.1, 0.08][j], [3.0, 4.0][j]);
            let (s, c) = (w * t).sin_cos();
            AxisReference {
                phi: a * s,
                rate: a * w * c,
                acceleration: -a * w * w * s,
                jerk: -a * w * w * w * c,
            }
        });
        let (phi, omega, f) = ([x[0], x[1]], [x[2], x[3]], [x[4], x[5], x[6]]);
        let rot = Rotation::new(phi);
        let kin = muscles(&geometry, &rot);
        let terms = body_terms(&body, full, &rot, omega);
        let omega_dot = terms.acceleration(kin.torques(f), friction);
        let terms_rate = body_terms_rate(&body, full, phi, omega, omega_dot);
        let motion = Motion {
            phi,
            omega,
            omega_dot,
            friction,
            friction_rate: [0.0; 2],
        };
        let vt = virtual_torque(&g, &reference, &motion, &terms, &terms_rate);
        let desired = allocate(&kin, vt.torque, 50.0, 0.0).unwrap().forces;
        let dual = Rotation::new([Dual64::new(phi[0], omega[0]), Dual64::new(phi[1], omega[1])]);
        let arm_rate = muscles(&geometry, &dual).dlength_dphi.map(|r| r.map(|x| x.eps));
        let v_f = force_rates(&g, &kin, &arm_rate, desired, f, None, &vt, &terms, &terms_rate).unwrap();
        let e_f: [f64; 3] = std::array::from_fn(|i| f[i] - desired[i]);
        let tau_e = kin.torques(e_f);
        let errors = Errors {
            e1: std::array::from_fn(|j| phi[j] - reference[j].phi),
            e2: vt.rate_error,
            e3: [tau_e[0] / terms.mass[0], tau_e[1] / terms.mass[1]],
            e4: (e_f[0] + e_f[1] + e_f[2]) / 3.0,
        };
        let dx = [omega[0], omega[1], omega_dot[0], omega_dot[1], v_f[0], v_f[1], v_f[2]];
        (dx, errors, desired)
    }

    /// 0.2 s of the closed loop from 0.05 rad and 0.3 rad/s off a sine reference with the
    /// forces at their desired values (the torque error starts at 0, so what it does first is
    /// the cross-coupling's). Returns the errors at every step.
    fn errors_along_closed_loop(full: bool) -> Vec<Errors> {
        let mut x = [0.05, -0.05, 0.3, 0.0, 50.0, 50.0, 50.0];
        // The desired forces do not depend on the forces (tau_v does not involve omega'):
        // evaluate them once at any forces, then start there.
        let desired = closed_loop(full, 0.0, &x).2;
        x[4..].copy_from_slice(&desired);
        let mut history = Vec::with_capacity(STEPS + 1);
        for n in 0..=STEPS {
            let t = n as f64 * H;
            let (k1, errors, _) = closed_loop(full, t, &x);
            history.push(errors);
            let along = |k: &[f64; 7], c: f64| -> [f64; 7] { std::array::from_fn(|i| x[i] + c * H * k[i]) };
            let k2 = closed_loop(full, t + 0.5 * H, &along(&k1, 0.5)).0;
            let k3 = closed_loop(full, t + 0.5 * H, &along(&k2, 0.5)).0;
            let k4 = closed_loop(full, t + H, &along(&k3, 1.0)).0;
            x = std::array::from_fn(|i| x[i] + H / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        history
    }
    #[test]
    fn the_errors_obey_the_backstepping_chain_with_its_cross_coupling() {
        // The derivation's closed loop: e1' = −k1 e1 + e2, e2' = −e1 − k2 e2 + e3,
        // e3' = −e2 − k3 e3, e4' = −k3 e4, checked by central differences of the simulated
        // errors (J fixed and full dynamics). Without the cross-coupling e3' would miss −e2,
        // which at the start is all of it.
        let g = GAINS;
        for full in [false, true] {
            let h = errors_along_closed_loop(full);
            for n in [1, 10, 100, 1000, 5000, 15_000] {
                let (p, e, m) = (&h[n + 1], &h[n], &h[n - 1]);
                let fd = |a: f64, b: f64| (a - b) / (2.0 * H);
                for j in 0..2 {
                    let checks = [
                        (fd(p.e1[j], m.e1[j]), -g.k1 * e.e1[j] + e.e2[j], e.e2[j]),
                        (fd(p.e2[j], m.e2[j]), -e.e1[j] - g.k2 * e.e2[j] + e.e3[j], e.e3[j]),
                        (fd(p.e3[j], m.e3[j]), -e.e2[j] - g.k3 * e.e3[j], e.e2[j]),
                    ];
                    for (k, (measured, expected, coupling)) in checks.into_iter().enumerate() {
                        let scale = expected.abs().max(coupling.abs());
                        assert!(
                            // 1e-6: the rounding of e3 (forces of 50 N over M ≈ 6e-4 kg m²)
                            // through a difference over 2H.
                            (measured - expected).abs() <= 1e-5 * scale + 1e-6,
                            "full = {full}, step {n}, axis {j}, error {}: {measured} vs {expected}",
                            k + 1
                        );
                    }
                }
                // The mean force starts at its desired value and stays there (to rounding).
                assert!((fd(p.e4, m.e4) + g.k3 * e.e4).abs() <= 1e-8, "e4' = {}", fd(p.e4, m.e4));
            }
        }
    }

    #[test]
    fn the_lyapunov_function_decreases_at_the_rate_the_gains_promise() {
        // V = ½(|e1|² + |e2|² + |e3|² + e4²) has V' = −k1|e1|² − k2|e2|² − k3(|e3|² + e4²)
        // ≤ −2·min(k)·V: V falls at least as e^{−2·30 t}, with J fixed and with full dynamics.
        for full in [false, true] {
            let v: Vec<f64> = errors_along_closed_loop(full)
                .iter()
                .step_by(1000)
                .map(Errors::lyapunov)
                .collect();
            let dt: f64 = 1000.0 * H;
            for (n, pair) in v.windows(2).enumerate() {
                let bound = pair[0] * (-2.0 * GAINS.k1 * dt).exp();
                assert!(
                    pair[1] <= bound * (1.0 + 1e-3),
                    "step {n}: {} > {bound} (full = {full})",
                    pair[1]
                );
            }
            assert!(v[20] < 1e-4 * v[0], "V(0.2 s) / V(0) = {}", v[20] / v[0]);
        }
    }
}

#[cfg(test)]
mod allocation_rate_tests {
    use super::*;
    use crate::control::allocation::allocate;
    use crate::control::body_model::{body_terms, body_terms_rate};
    use crate::physics::kinematics::{muscles, Rotation};
    use crate::physics::params::{Body, Geometry};
    use num_dual::Dual64;

    /// `F_d'` as the force loop computes it (no force or rate error: `v_F = F_d'`), against
    /// central differences of the allocation along a prescribed motion, with the mean-force
    /// row and with the floor holding the weakest muscle.
    #[test]
    fn the_desired_force_rate_is_the_derivative_of_the_allocation_with_and_without_the_floor() {
        let (body, geometry) = (Body::default(), Geometry::default());
        // Gains of their own, not the tuned defaults: at this motion the defaults' larger
        // virtual torque already puts a muscle on the 0 N floor, and the test needs one case
        // without the floor.
        let g = BacksteppingGains {
            k1: 300.0,
            k2: 300.0,
            k3: 1500.0,
        };
        let (phi0, omega, omega_dot) = ([0.1, -0.12], [0.8, -0.6], [-5.0, 7.0]);
        let reference = [0, 1].map(|j| AxisReference {
            phi: [0.12, -0.1][j],
            rate: [0.5, -0.4][j],
            acceleration: [-3.0, 2.0][j],
            jerk: [10.0, -20.0][j],
        });
        let friction = [0.02, -0.01];
        // The desired forces at time t along phi0 + omega t + ½ omega_dot t², the reference
        // moving with its own derivatives.
        let at = |t: f64, floor: f64| {
            let phi = [0, 1].map(|j| phi0[j] + omega[j] * t + 0.5 * omega_dot[j] * t * t);
            let w = [0, 1].map(|j| omega[j] + omega_dot[j] * t);
            let r = [0, 1].map(|j| {
                let q = reference[j];
                AxisReference {
                    phi: q.phi + q.rate * t + 0.5 * q.acceleration * t * t + q.jerk * t * t * t / 6.0,
                    rate: q.rate + q.acceleration * t + 0.5 * q.jerk * t * t,
                    acceleration: q.acceleration + q.jerk * t,
                    jerk: q.jerk,
                }
            });
            let rot = Rotation::new(phi);
            let kin = muscles(&geometry, &rot);
            let terms = body_terms(&body, true, &rot, w);
            let rate = body_terms_rate(&body, true, phi, w, omega_dot);
            let motion = Motion {
                phi,
                omega: w,
                omega_dot,
                friction,
                friction_rate: [0.0; 2],
            };
            let vt = virtual_torque(&g, &r, &motion, &terms, &rate);
            let alloc = allocate(&kin, vt.torque, 50.0, floor).unwrap();
            (kin, vt, terms, rate, alloc)
        };
        let h = 1e-6;
        for floor in [0.0, 49.0] {
            let (kin, mut vt, terms, rate, alloc) = at(0.0, floor);
            assert_eq!(alloc.floor_active, floor > 0.0, "floor {floor}: {:?}", alloc.forces);
            let weakest = (0..3).fold(0, |m, i| if alloc.forces[i] < alloc.forces[m] { i } else { m });
            let dual = Rotation::new([Dual64::new(phi0[0], omega[0]), Dual64::new(phi0[1], omega[1])]);
            let arm_rate = muscles(&geometry, &dual).dlength_dphi.map(|r| r.map(|x| x.eps));
            vt.rate_error = [0.0; 2];
            let floor_muscle = alloc.floor_active.then_some(weakest);
            let analytic = force_rates(
                &g,
                &kin,
                &arm_rate,
                alloc.forces,
                alloc.forces,
                floor_muscle,
                &vt,
                &terms,
                &rate,
            )
            .unwrap();
            let (plus, minus) = (at(h, floor).4.forces, at(-h, floor).4.forces);
            for i in 0..3 {
                let fd = (plus[i] - minus[i]) / (2.0 * h);
                assert!(
                    (analytic[i] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "floor {floor}, muscle {i}: {} vs {fd}",
                    analytic[i]
                );
            }
        }
    }
}
