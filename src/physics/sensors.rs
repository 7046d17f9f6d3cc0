//! Sampled sensors with seeded Gaussian noise and a transport delay (SPEC §3.5).

use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Sensor settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorParameters {
    /// Standard deviation of the potentiometer noise, m.
    pub sigma_x: f64,
    /// Standard deviation of the pressure-sensor noise, Pa.
    pub sigma_p: f64,
    /// Seed of the noise generator.
    pub seed: u64,
    /// Whether noise is added at all.
    pub noise_enabled: bool,
    /// Sampling period, s: samples are taken at `t_k = k·Ts`.
    pub sample_period: f64,
    /// Transport delay, s (0 allowed).
    pub delay: f64,
}

impl Default for SensorParameters {
    fn default() -> Self {
        Self {
            sigma_x: 1e-5,
            sigma_p: 500.0,
            seed: 1,
            noise_enabled: true,
            sample_period: 1e-4,
            delay: 1e-4,
        }
    }
}

impl SensorParameters {
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("sigma_X", self.sigma_x),
            ("sigma_p", self.sigma_p),
            ("delay", self.delay),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("sensor {name} = {v} must be finite and not negative"));
            }
        }
        if !(self.sample_period.is_finite() && (1e-6..=1.0).contains(&self.sample_period)) {
            return Err(format!("sensor Ts = {} s must lie in [1e-6, 1] s", self.sample_period));
        }
        if self.delay / self.sample_period > 1e5 {
            return Err(format!(
                "sensor delay {} s is more than 1e5 sample periods of {} s",
                self.delay, self.sample_period
            ));
        }
        Ok(())
    }
}

/// One sensor sample: potentiometer length changes `dX10, dX11` and the three pressures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub time: f64,
    pub dx: [f64; 2],
    pub p: [f64; 3],
}

/// A sample of the true values, before noise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct TrueSample {
    index: u64,
    values: Sample,
}

/// SplitMix64 finaliser: a bijective mixer of 64-bit words.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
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
        let first = (t_start / params.sample_period - 1e-9).ceil().max(0.0) as u64;
        let capacity = (params.delay / params.sample_period).ceil() as usize + 3;
        Self {
            next_index: first,
            line: VecDeque::with_capacity(capacity),
            params,
        }
    }

    /// Time of the next sample to be taken.
    #[inline]
    pub fn next_sample_time(&self) -> f64 {
        self.sample_time(self.next_index)
    }

    #[inline]
    fn sample_time(&self, k: u64) -> f64 {
        k as f64 * self.params.sample_period
    }

    /// Skips the samples before the first one a query at or after `t` can observe (the latest
    /// `t_k ≤ t − delay`), so an integration up to `t` need not evaluate them.
    pub fn skip_unobservable(&mut self, t: f64) {
        let observable = ((t - self.params.delay) / self.params.sample_period + 1e-6).floor();
        if observable > self.next_index as f64 {
            self.next_index = observable as u64;
        }
    }

    /// Records the true values at [`Self::next_sample_time`].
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
        let horizon = sample.values.time - self.params.delay + self.tolerance();
        while self.line.len() >= 2 && self.line[1].values.time <= horizon {
            self.line.pop_front();
        }
        self.line.push_back(sample);
    }

    fn tolerance(&self) -> f64 {
        1e-6 * self.params.sample_period
    }

    fn with_noise(&self, s: &TrueSample) -> Sample {
        let mut out = s.values;
        // The initial reading between two sample instants carries no noise.
        if self.params.noise_enabled && s.index != u64::MAX {
            let stream = (u128::from(mix(self.params.seed ^ 0x6a09_e667_f3bc_c909)) << 64) | u128::from(mix(s.index));
            let mut rng = Pcg64::new(stream, 0xa02b_db6a_8f3e_4c5d_2fe9_77fe_1ad3_3b47);
            for v in out.dx.iter_mut() {
                let z: f64 = StandardNormal.sample(&mut rng);
                *v += self.params.sigma_x * z;
            }
            for v in out.p.iter_mut() {
                let z: f64 = StandardNormal.sample(&mut rng);
                *v += self.params.sigma_p * z;
            }
        }
        out
    }

    /// The measured values at time `t`: the sample of the latest `t_k ≤ t − delay`; before the
    /// first such sample exists, the first sample taken (the sensor's initial reading).
    pub fn measured(&self, t: f64) -> Sample {
        let horizon = t - self.params.delay + self.tolerance();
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
            index: u64::MAX,
            values: reading,
        });
    }

    /// Tolerance used when deciding whether a sample instant falls inside an interval.
    pub fn time_tolerance(&self) -> f64 {
        self.tolerance()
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
