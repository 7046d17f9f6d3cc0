//! Static force characteristic of a pneumatic muscle (docs/model.md §3.2, paper eqs. 3–6).

use super::params::ForceCharacteristic;
use super::polynomial::{eval, eval_with_derivative};
use super::scalar::Scalar;

impl ForceCharacteristic {
    /// `f1(dl) = Σ a_m dl^m`, m², and its derivative.
    #[inline]
    pub fn f1(&self, dl: f64) -> (f64, f64) {
        eval_with_derivative(&self.a, dl)
    }

    /// `f2(dl) = Σ b_n dl^n`, N, and its derivative.
    #[inline]
    pub fn f2(&self, dl: f64) -> (f64, f64) {
        eval_with_derivative(&self.b, dl)
    }

    /// Force of the characteristic, `F = f1(dl)(p − p_atm) − f2(dl)`, N; negative where the
    /// muscle would have to push (eq. 4, hysteresis neglected). `p` is absolute.
    #[inline]
    pub fn force<T: Scalar>(&self, dl: T, p: T) -> T {
        eval(&self.a, dl) * (p - self.p_atm) - eval(&self.b, dl)
    }

    /// Force acting on the plate: a muscle cannot push, so a slack muscle gives 0 (docs/model.md §3.2).
    #[inline]
    pub fn tension<T: Scalar>(&self, dl: T, p: T) -> T {
        self.force(dl, p).max(T::zero())
    }

    /// Absolute pressure at which the muscle produces `force` at contraction `dl` (the inverse of
    /// [`Self::force`] in `p`).
    pub fn pressure_for_force(&self, dl: f64, force: f64) -> f64 {
        self.p_atm + (force + eval(&self.b, dl)) / eval(&self.a, dl)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocked_force_at_6_bar_gauge_is_497_newton() {
        let f = ForceCharacteristic::default();
        // Independent: a0 · 6e5 − b0 = 8.8348e-4 · 6e5 − 32.773.
        let blocked = f.force(0.0, f.p_atm + 6e5);
        assert!((blocked - (8.8348e-4 * 6e5 - 32.773)).abs() < 1e-9);
        assert!((blocked - 497.0).abs() < 0.5, "{blocked}");
    }

    #[test]
    fn zero_force_pressure_rises_monotonically_over_fit_range() {
        let f = ForceCharacteristic::default();
        let mut previous = f64::NEG_INFINITY;
        let n = 200;
        for k in 0..=n {
            let dl = 0.21 * 0.25 * k as f64 / n as f64;
            let p0 = f.f2(dl).0 / f.f1(dl).0;
            assert!(p0 > previous, "not monotone at dl = {dl}");
            previous = p0;
        }
        let first = f.f2(0.0).0 / f.f1(0.0).0;
        assert!((first - 0.37e5).abs() < 0.01e5, "{first}");
        assert!((previous - 7.3e5).abs() < 0.1e5, "{previous}");
    }

    #[test]
    fn slack_muscle_does_not_push_and_inverse_pressure_round_trips() {
        let f = ForceCharacteristic::default();
        assert_eq!(f.tension(0.03, f.p_atm), 0.0);
        let p = f.pressure_for_force(0.0175, 50.0);
        assert!((f.force(0.0175, p) - 50.0).abs() < 1e-9);
        // docs/model.md §3.5: about 4.45 bar absolute holds 50 N at phi = 0.
        assert!((p - 4.45e5).abs() < 0.01e5, "{p}");
    }
}
