//! Kalman filter per joint axis with the friction torque as augmented random-walk state
//! (docs/model.md §4 step 2, paper eqs. 40–42), discretised exactly for a zero-order-hold input.

use nalgebra::{Matrix3, RowVector3, Vector3};
use serde::{Deserialize, Serialize};

/// Filter settings for one axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KalmanSettings {
    /// Inertia of the axis in the model `J omega' = tau_M + tau_g − tau_f`, kg m².
    pub inertia: f64,
    /// Sample period, s.
    pub ts: f64,
    /// Continuous process-noise intensities of (phi, omega, tau_f).
    pub q: [f64; 3],
    /// Measurement-noise variance of the angle, rad².
    pub r: f64,
    /// Initial covariance diagonal.
    pub p0: [f64; 3],
}

/// State estimate `[phi, omega, tau_f]` and covariance of one axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisKalman {
    phi: Matrix3<f64>,
    gamma: Vector3<f64>,
    q: Matrix3<f64>,
    r: f64,
    pub x: Vector3<f64>,
    pub p: Matrix3<f64>,
    /// The gain, once the covariance has reached its fixed point: from then on the Riccati
    /// recursion would reproduce the same covariance and gain bit for bit, so it is skipped.
    steady_gain: Option<Vector3<f64>>,
}

impl AxisKalman {
    pub fn new(s: &KalmanSettings, phi0: f64) -> Self {
        let (ts, j) = (s.ts, s.inertia);
        // Exact discretisation of x' = A x + B u with A = [[0,1,0],[0,0,−1/J],[0,0,0]],
        // B = [0, 1/J, 0]: A is nilpotent, so e^{A Ts} = I + A Ts + A² Ts²/2.
        #[rustfmt::skip]
        let phi = Matrix3::new(
            1.0, ts,  -ts * ts / (2.0 * j),
            0.0, 1.0, -ts / j,
            0.0, 0.0, 1.0,
        );
        let gamma = Vector3::new(ts * ts / (2.0 * j), ts / j, 0.0);
        Self {
            phi,
            gamma,
            q: Matrix3::from_diagonal(&Vector3::from(s.q)) * ts,
            r: s.r,
            x: Vector3::new(phi0, 0.0, 0.0),
            p: Matrix3::from_diagonal(&Vector3::from(s.p0)),
            steady_gain: None,
        }
    }

    /// Takes a new inertia for the next predictions (`ctrl.model.full_dynamics`, docs/model.md §4.1: the
    /// axis' entry of the pose-dependent mass matrix): the same exact discretisation as
    /// [`Self::new`] with `J` replaced; the state and covariance stay (so does nothing else:
    /// a gain or covariance fixed point found for another inertia no longer applies).
    pub fn set_inertia(&mut self, inertia: f64, ts: f64) {
        let j = inertia;
        let (phi, gamma) = (self.phi, self.gamma);
        self.phi[(0, 2)] = -ts * ts / (2.0 * j);
        self.phi[(1, 2)] = -ts / j;
        self.gamma = Vector3::new(ts * ts / (2.0 * j), ts / j, 0.0);
        // A steady gain belongs to the model it was reached with.
        if self.phi != phi || self.gamma != gamma {
            self.steady_gain = None;
        }
    }

    /// One sample: predict with the input torque `u = tau_M + tau_g` of this sample, then
    /// correct with the measured angle.
    #[inline(always)]
    pub fn step(&mut self, u: f64, measured_phi: f64) {
        self.x = self.phi * self.x + self.gamma * u;
        if let Some(k) = self.steady_gain {
            self.x += k * (measured_phi - self.x[0]);
            return;
        }
        let previous = self.p;
        self.p = self.phi * self.p * self.phi.transpose() + self.q;
        let h = RowVector3::new(1.0, 0.0, 0.0);
        let s = self.p[(0, 0)] + self.r;
        let k = self.p.column(0) / s;
        self.x += k * (measured_phi - self.x[0]);
        let i_kh = Matrix3::identity() - k * h;
        self.p = i_kh * self.p * i_kh.transpose() + k * self.r * k.transpose();
        // A covariance that maps onto itself bit for bit stays there (the recursion does not
        // depend on the data): the steady state, reached after about 600 samples with the
        // defaults of docs/model.md §4. The estimates are unchanged by skipping it.
        if self.p == previous {
            self.steady_gain = Some(k.into_owned());
        }
    }

    /// Whether the covariance has reached its fixed point (the gain is constant from now on).
    pub fn is_steady(&self) -> bool {
        self.steady_gain.is_some()
    }

    pub fn angle(&self) -> f64 {
        self.x[0]
    }
    pub fn rate(&self) -> f64 {
        self.x[1]
    }
    pub fn friction(&self) -> f64 {
        self.x[2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defaults of docs/model.md §4 step 2.
    fn spec_settings() -> KalmanSettings {
        KalmanSettings {
            inertia: 5.63e-4,
            ts: 1e-4,
            q: [0.0, 1e-4, 1e-1],
            r: 8.16e-8,
            p0: [1e-6, 1e-2, 1e-2],
        }
    }

    #[test]
    fn transition_matrix_is_the_exact_discretisation() {
        // Compare with the matrix exponential of the continuous system.
        let s = spec_settings();
        let kf = AxisKalman::new(&s, 0.0);
        let mut a = nalgebra::Matrix4::<f64>::zeros();
        a[(0, 1)] = 1.0;
        a[(1, 2)] = -1.0 / s.inertia;
        a[(1, 3)] = 1.0 / s.inertia;
        let e = (a * s.ts).exp();
        for r in 0..3 {
            for c in 0..3 {
                assert!((e[(r, c)] - kf.phi[(r, c)]).abs() < 1e-15 * (1.0 + e[(r, c)].abs()));
            }
            assert!((e[(r, 3)] - kf.gamma[r]).abs() < 1e-12 * (1.0 + e[(r, 3)].abs()));
        }
    }

    #[test]
    fn a_new_inertia_gives_the_discretisation_of_a_filter_built_with_it() {
        let s = spec_settings();
        let mut kf = AxisKalman::new(&s, 0.01);
        kf.step(0.02, 0.011);
        let heavier = KalmanSettings {
            inertia: 1.0168 * s.inertia,
            ..s.clone()
        };
        let reference = AxisKalman::new(&heavier, 0.0);
        let (x, p) = (kf.x, kf.p);
        kf.set_inertia(heavier.inertia, s.ts);
        assert_eq!(kf.phi, reference.phi);
        assert_eq!(kf.gamma, reference.gamma);
        assert_eq!((kf.x, kf.p), (x, p), "the estimate and its covariance stay");
    }

    #[test]
    fn constant_disturbance_is_estimated_exactly_in_steady_state() {
        // A plate held by a known input against an unknown constant friction-like torque:
        // simulate the exact discrete model and check the estimate converges to the truth.
        let s = spec_settings();
        let mut kf = AxisKalman::new(&s, 0.0);
        let tau_d = 0.0123;
        let mut truth = Vector3::new(0.0, 0.0, tau_d);
        for k in 0..20000 {
            // Input that keeps the true plate oscillating gently.
            let u = tau_d + 0.01 * (k as f64 * 1e-4 * 2.0 * std::f64::consts::PI).sin();
            truth = kf.phi * truth + kf.gamma * u;
            kf.step(u, truth[0]);
        }
        assert!(
            (kf.friction() - tau_d).abs() < 1e-9 * tau_d.max(1.0),
            "{} vs {tau_d}",
            kf.friction()
        );
        assert!((kf.angle() - truth[0]).abs() < 1e-12);
    }

    #[test]
    fn steady_state_gain_changes_the_estimates_by_less_than_1e_12() {
        // An independent scalar implementation of eqs. 40–42 (covariance recursion in
        // Joseph form, written out entry by entry) runs beside the filter on noisy data for
        // 1 s; the filter switches to its steady gain on the way and must not drift from it.
        let s = spec_settings();
        let mut kf = AxisKalman::new(&s, 0.0);
        let (ts, j) = (s.ts, s.inertia);
        let a = [[1.0, ts, -ts * ts / (2.0 * j)], [0.0, 1.0, -ts / j], [0.0, 0.0, 1.0]];
        let g = [ts * ts / (2.0 * j), ts / j, 0.0];
        let mut x = [0.0; 3];
        let mut p = [[0.0; 3]; 3];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = s.p0[i];
        }
        let mut worst: f64 = 0.0;
        let mut noise = 0.37_f64;
        for k in 0..10_000 {
            let u = 0.02 * (k as f64 * 1e-4 * 6.0).sin();
            noise = (noise * 997.0 + 0.123).fract();
            let y = 0.1 * (k as f64 * 1e-4 * 5.0).sin() + 3e-4 * (noise - 0.5);
            kf.step(u, y);
            // Reference: predict, P = A P Aᵀ + Q, K = P e1 / (P11 + r), Joseph update.
            let xp: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| a[r][c] * x[c]).sum::<f64>() + g[r] * u);
            let mut pp = [[0.0; 3]; 3];
            for r in 0..3 {
                for c in 0..3 {
                    pp[r][c] = (0..3)
                        .map(|m| (0..3).map(|n| a[r][m] * p[m][n] * a[c][n]).sum::<f64>())
                        .sum::<f64>()
                        + if r == c { s.q[r] * ts } else { 0.0 };
                }
            }
            let gain: [f64; 3] = std::array::from_fn(|r| pp[r][0] / (pp[0][0] + s.r));
            x = std::array::from_fn(|r| xp[r] + gain[r] * (y - xp[0]));
            let ikh = |r: usize, c: usize| (if r == c { 1.0 } else { 0.0 }) - if c == 0 { gain[r] } else { 0.0 };
            for r in 0..3 {
                for c in 0..3 {
                    p[r][c] = (0..3)
                        .map(|m| (0..3).map(|n| ikh(r, m) * pp[m][n] * ikh(c, n)).sum::<f64>())
                        .sum::<f64>()
                        + gain[r] * s.r * gain[c];
                }
            }
            let scale = [1.0, 10.0, 1.0];
            for i in 0..3 {
                worst = worst.max((kf.x[i] - x[i]).abs() / scale[i]);
            }
        }
        assert!(kf.is_steady(), "the covariance should reach its fixed point within 1 s");
        assert!(worst < 1e-12, "estimates differ by up to {worst:e}");
    }

    #[test]
    fn a_new_inertia_ends_the_steady_state() {
        let s = spec_settings();
        let mut kf = AxisKalman::new(&s, 0.0);
        for _ in 0..2000 {
            kf.step(0.0, 0.0);
        }
        assert!(kf.is_steady());
        kf.set_inertia(s.inertia, s.ts);
        assert!(kf.is_steady(), "the same inertia keeps the steady gain");
        kf.set_inertia(1.1 * s.inertia, s.ts);
        assert!(!kf.is_steady(), "another inertia must recompute the covariance");
    }
}
