//! Instants `t_k = k·T` of a sampled part (sensors, controller) and the one rule for deciding
//! whether a time computed elsewhere (a master's sum of steps, an integrator's step end) is the
//! same instant as a grid point. Sums of steps and products `k·T` round apart by a few ulps of
//! `t` (and a master's sum drifts further, step by step), so an exact comparison would miss
//! samples or take them twice; the tolerance, a millionth of a period plus the rounding of `t`
//! itself, is far below anything physical and far above that rounding.

use serde::{Deserialize, Serialize};

/// The grid `t_k = k·period`, `k = 0, 1, …`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleGrid {
    period: f64,
}

/// Fraction of a period within which two instants count as the same.
const RELATIVE_TOLERANCE: f64 = 1e-6;

impl SampleGrid {
    /// A grid of the given (positive, finite) period.
    pub fn new(period: f64) -> Self {
        Self { period }
    }

    pub fn period(&self) -> f64 {
        self.period
    }

    /// The instant `t_k`.
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        k as f64 * self.period
    }

    /// Half-width of "the same instant" near `t`: a millionth of a period plus the rounding of
    /// `t` itself (which grows with `t`, so late communication points still meet the grid).
    #[inline]
    pub fn tolerance(&self, t: f64) -> f64 {
        RELATIVE_TOLERANCE * self.period + 8.0 * f64::EPSILON * t.abs()
    }

    /// Whether `a` and `b` are the same instant on this grid's time scale.
    #[inline]
    pub fn same_instant(&self, a: f64, b: f64) -> bool {
        (a - b).abs() <= self.tolerance(a.abs().max(b.abs()))
    }

    /// Whether `a` comes before `b` by more than the tolerance.
    #[inline]
    pub fn before(&self, a: f64, b: f64) -> bool {
        a < b - self.tolerance(a.abs().max(b.abs()))
    }

    /// Index of the first grid point at or after `t` (a point within the tolerance before `t`
    /// counts as at `t`). Never negative.
    pub fn first_at_or_after(&self, t: f64) -> u64 {
        ((t - self.tolerance(t)) / self.period).ceil().max(0.0) as u64
    }

    /// Index of the last grid point at or before `t` (within the tolerance after `t` counts),
    /// or None before the first point.
    pub fn last_at_or_before(&self, t: f64) -> Option<u64> {
        let k = ((t + self.tolerance(t)) / self.period).floor();
        (k >= 0.0).then_some(k as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_of_steps_meet_the_grid_and_real_offsets_do_not() {
        let grid = SampleGrid::new(1e-4);
        // 10,000 steps of 1e-4 s summed by a master: 0.9999999999999062 or so, not 1.0.
        let summed: f64 = (0..10_000).map(|_| 1e-4).sum();
        assert_ne!(summed, 1.0);
        assert!(grid.same_instant(summed, grid.time(10_000)));
        assert_eq!(grid.first_at_or_after(summed), 10_000);
        assert_eq!(grid.last_at_or_before(summed), Some(10_000));
        // A hundredth of a period is a different instant, and so is a millionth.
        assert!(!grid.same_instant(1.0 + 1e-6, 1.0));
        assert_eq!(grid.first_at_or_after(1.0 + 1e-6), 10_001);
        assert_eq!(grid.last_at_or_before(1.0 - 1e-6), Some(9_999));
        assert_eq!(grid.last_at_or_before(-1e-6), None);
        assert!(grid.before(1.0 - 1e-6, 1.0) && !grid.before(summed, 1.0));
        assert!(!grid.same_instant(1.0 + 1e-9, 1.0));
    }

    #[test]
    fn late_instants_keep_meeting_the_grid() {
        // At t = 512 s the ulp is 1.1e-13 s; k·T and a sum of steps may differ by many ulps.
        let grid = SampleGrid::new(1e-4);
        let k = 5_120_000;
        let t = grid.time(k);
        assert!(grid.same_instant(t + 50.0 * f64::EPSILON * t, t));
        assert_eq!(grid.first_at_or_after(t - 4.0 * f64::EPSILON * t), k);
    }

    #[test]
    fn a_step_holds_the_points_from_its_start_to_before_its_end() {
        // The samples a step [t, t + h) runs are first_at_or_after(t) .. first_at_or_after(t + h):
        // steps that tile the time run every point once, whatever their lengths.
        let grid = SampleGrid::new(1e-4);
        let mut t = 0.0;
        let mut next = grid.first_at_or_after(t);
        for h in [0.3e-4, 1.7e-4, 1e-14, 4.55e-5, 1e-4, 1e-4, 1e-14, 0.3e-4] {
            let after = grid.first_at_or_after(t + h);
            for k in next..after {
                assert!(grid.time(k) >= t - grid.tolerance(t) && grid.before(grid.time(k), t + h));
            }
            next = after;
            t += h;
        }
        assert_eq!(next, 5, "points 0..=4 lie in [0, {t})");
    }
}
