//! The sensors over time (docs/model.md §3.5): sampling at `t_k = k·plant.sensor.Ts`, the transport
//! delay line, and the readings a query at time `t` sees. The noise model itself is
//! `crate::physics::sensors`.

use crate::numerics::sample_grid::SampleGrid;
use crate::physics::sensors::{Sample, SensorParameters};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The index of the noise-free initial reading (no sample instant has it).
const INITIAL_READING: u64 = u64::MAX;

/// A sample of the true values, before noise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct TrueSample {
    index: u64,
    values: Sample,
}

/// The sampler, noise generator and delay line.
///
/// The noise of sample `k` is drawn from a generator seeded by `(seed, k)` alone, five draws
/// in the order X10, X11, p1, p2, p3. So the noise sequence does not depend on which samples
/// were looked at, and the chain only has to keep the true values of the samples a later
/// query can still ask for; samples no communication point can observe are skipped. The whole
/// state serialises, so an FMU state restores the samples in flight exactly.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SensorChain {
    params: SensorParameters,
    next_index: u64,
    line: VecDeque<TrueSample>,
}

impl SensorChain {
    /// A chain whose first sample is the first `t_k = k·Ts ≥ t_start` (within rounding).
    pub fn new(params: SensorParameters, t_start: f64) -> Self {
        let capacity = (params.delay / params.sample_period).ceil() as usize + 3;
        Self {
            next_index: SampleGrid::new(params.sample_period).first_at_or_after(t_start),
            line: VecDeque::with_capacity(capacity),
            params,
        }
    }

    /// Time of the next sample to be taken.
    #[inline]
    pub fn next_sample_time(&self) -> f64 {
        self.grid().time(self.next_index)
    }

    /// Whether the sensors are continuous (no sampling: see [`SensorParameters::continuous`]).
    #[inline]
    pub fn is_continuous(&self) -> bool {
        self.params.continuous
    }

    /// After `t`, the first instant at which a sample already taken becomes visible through
    /// the delay (`t_k + delay`), if any.
    pub fn next_visible_after(&self, t: f64) -> Option<f64> {
        let horizon = self.horizon(t);
        self.line
            .iter()
            .find(|s| s.values.time > horizon)
            .map(|s| s.values.time + self.params.delay)
    }

    /// The next instant after `t` at which the measured values change or a sample is due:
    /// the next sample instant, or an earlier one at which a delayed sample becomes visible.
    /// Instants within the grid's rounding of the next sample instant are that instant.
    pub fn next_event_after(&self, t: f64) -> f64 {
        let next_sample = self.next_sample_time();
        match self.next_visible_after(t) {
            Some(visible) if self.grid().before(visible, next_sample) => visible,
            _ => next_sample,
        }
    }

    /// The sampling instants.
    #[inline]
    pub fn grid(&self) -> SampleGrid {
        SampleGrid::new(self.params.sample_period)
    }

    /// Skips the samples before the first one a query at or after `t` can observe (the latest
    /// `t_k ≤ t − delay`), so an integration up to `t` need not evaluate them.
    pub fn skip_unobservable(&mut self, t: f64) {
        if let Some(observable) = self.grid().last_at_or_before(t - self.params.delay) {
            self.next_index = self.next_index.max(observable);
        }
    }

    /// Records the true values at [`Self::next_sample_time`].
    #[inline(always)]
    pub fn take_sample(&mut self, dx: [f64; 2], p: [f64; 3]) {
        let sample = TrueSample {
            index: self.next_index,
            values: Sample {
                time: self.next_sample_time(),
                dx,
                p,
            },
        };
        self.next_index += 1;
        // Keep only what a later query can still need: the newest sample at or before
        // `now − delay`, and everything after it.
        let horizon = self.horizon(sample.values.time);
        while self.line.len() >= 2 && self.line[1].values.time <= horizon {
            self.line.pop_front();
        }
        self.line.push_back(sample);
    }

    /// The latest sample instant a query at `t` may see: `t − delay`, on the grid's tolerance.
    fn horizon(&self, t: f64) -> f64 {
        let seen = t - self.params.delay;
        seen + self.grid().tolerance(seen)
    }

    #[inline(always)]
    fn with_noise(&self, s: &TrueSample) -> Sample {
        if s.index == INITIAL_READING {
            // The initial reading between two sample instants carries no noise.
            s.values
        } else {
            self.params.with_noise(s.index, s.values)
        }
    }

    /// The measured values at time `t`: the sample of the latest `t_k ≤ t − delay`; before the
    /// first such sample exists, the first sample taken (the sensor's initial reading).
    #[inline(always)]
    pub fn measured(&self, t: f64) -> Sample {
        let horizon = self.horizon(t);
        let mut chosen = match self.line.front() {
            Some(s) => s,
            None => return Sample::default(),
        };
        for s in &self.line {
            if s.values.time <= horizon {
                chosen = s;
            } else {
                break;
            }
        }
        self.with_noise(chosen)
    }

    /// Puts a noise-free reading of the true values at `t` into the delay line, for a start
    /// time between two sample instants (the sensor's initial reading).
    pub fn seed_initial_reading(&mut self, t: f64, dx: [f64; 2], p: [f64; 3]) {
        let reading = Sample { time: t, dx, p };
        self.line.push_back(TrueSample {
            index: INITIAL_READING,
            values: reading,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(delay: f64, noise: bool, seed: u64) -> SensorChain {
        SensorChain::new(
            SensorParameters {
                delay,
                noise_enabled: noise,
                seed,
                ..Default::default()
            },
            0.0,
        )
    }

    #[test]
    fn delay_returns_the_sample_one_period_back() {
        let mut c = chain(1e-4, false, 1);
        for k in 0..5 {
            c.take_sample([k as f64, 0.0], [0.0; 3]);
        }
        // At t = 4e-4 the latest sample with t_k ≤ t − 1e-4 is k = 3.
        assert_eq!(c.measured(4e-4).dx[0], 3.0);
        let mut c = chain(0.0, false, 1);
        for k in 0..5 {
            c.take_sample([k as f64, 0.0], [0.0; 3]);
        }
        assert_eq!(c.measured(4e-4).dx[0], 4.0);
    }

    #[test]
    fn noise_of_a_sample_does_not_depend_on_which_samples_were_read() {
        let mut all = chain(0.0, true, 3);
        let mut sparse = chain(0.0, true, 3);
        for k in 0..100 {
            all.take_sample([0.0; 2], [0.0; 3]);
            let _ = all.measured(k as f64 * 1e-4);
        }
        sparse.skip_unobservable(99e-4);
        sparse.take_sample([0.0; 2], [0.0; 3]);
        assert_eq!(all.measured(99e-4), sparse.measured(99e-4));
        // Neighbouring samples differ, and so does the same sample under another seed.
        assert_ne!(all.measured(99e-4).p, all.measured(98e-4).p);
        let mut other = chain(0.0, true, 4);
        other.skip_unobservable(99e-4);
        other.take_sample([0.0; 2], [0.0; 3]);
        assert_ne!(other.measured(99e-4).p, sparse.measured(99e-4).p);
    }

    #[test]
    fn noise_has_the_requested_spread_and_is_reproducible() {
        let mut a = chain(0.0, true, 7);
        let mut b = chain(0.0, true, 7);
        let n = 20000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            a.take_sample([0.0; 2], [0.0; 3]);
            b.take_sample([0.0; 2], [0.0; 3]);
            let t = a.next_sample_time() - 1e-4;
            let sa = a.measured(t);
            assert_eq!(sa, b.measured(t));
            sum += sa.p[0];
            sum2 += sa.p[0] * sa.p[0];
        }
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        assert!((sd - 500.0).abs() < 15.0, "{sd}");
        assert!(mean.abs() < 15.0, "{mean}");
    }
}
