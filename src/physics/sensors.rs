//! Sampled sensors with seeded Gaussian noise and a transport delay (SPEC §3.5).

use rand_core::SeedableRng;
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
        if !(self.sample_period.is_finite() && self.sample_period > 0.0) {
            return Err(format!("sensor Ts = {} must be positive", self.sample_period));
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

/// The sampler, noise generator and delay line. Its whole state serialises, so an FMU state
/// restores the noise sequence and the samples in flight exactly.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SensorChain {
    params: SensorParameters,
    rng: Pcg64,
    next_index: u64,
    line: VecDeque<Sample>,
}

impl SensorChain {
    /// A chain whose first sample is the first `t_k = k·Ts ≥ t_start` (within rounding).
    pub fn new(params: SensorParameters, t_start: f64) -> Self {
        let first = (t_start / params.sample_period - 1e-9).ceil().max(0.0) as u64;
        let capacity = (params.delay / params.sample_period).ceil() as usize + 3;
        Self {
            rng: Pcg64::seed_from_u64(params.seed),
            next_index: first,
            line: VecDeque::with_capacity(capacity),
            params,
        }
    }

    /// Time of the next sample to be taken.
    #[inline]
    pub fn next_sample_time(&self) -> f64 {
        self.next_index as f64 * self.params.sample_period
    }

    /// Takes the next sample from the true values at [`Self::next_sample_time`], drawing noise
    /// in the order X10, X11, p1, p2, p3.
    pub fn take_sample(&mut self, dx: [f64; 2], p: [f64; 3]) {
        let mut sample = Sample {
            time: self.next_sample_time(),
            dx,
            p,
        };
        if self.params.noise_enabled {
            for v in sample.dx.iter_mut() {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                *v += self.params.sigma_x * z;
            }
            for v in sample.p.iter_mut() {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                *v += self.params.sigma_p * z;
            }
        }
        self.next_index += 1;
        // Keep only what a later query can still need: the newest sample at or before
        // `now − delay`, and everything after it.
        let horizon = sample.time - self.params.delay + self.tolerance();
        while self.line.len() >= 2 && self.line[1].time <= horizon {
            self.line.pop_front();
        }
        self.line.push_back(sample);
    }

    fn tolerance(&self) -> f64 {
        1e-6 * self.params.sample_period
    }

    /// The measured values at time `t`: the sample of the latest `t_k ≤ t − delay`; before the
    /// first such sample exists, the first sample taken (the sensor's initial reading).
    pub fn measured(&self, t: f64) -> Sample {
        let horizon = t - self.params.delay + self.tolerance();
        let mut chosen = self.line.front().copied().unwrap_or_default();
        for s in &self.line {
            if s.time <= horizon {
                chosen = *s;
            } else {
                break;
            }
        }
        chosen
    }

    /// Puts a noise-free reading of the true values at `t` into the delay line, for a start
    /// time between two sample instants (the sensor's initial reading).
    pub fn seed_initial_reading(&mut self, t: f64, dx: [f64; 2], p: [f64; 3]) {
        self.line.push_back(Sample { time: t, dx, p });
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
    fn noise_has_the_requested_spread_and_is_reproducible() {
        let mut a = chain(0.0, true, 7);
        let mut b = chain(0.0, true, 7);
        let n = 20000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            a.take_sample([0.0; 2], [0.0; 3]);
            b.take_sample([0.0; 2], [0.0; 3]);
            let sa = a.measured(a.next_sample_time());
            assert_eq!(sa, b.measured(b.next_sample_time()));
            sum += sa.p[0];
            sum2 += sa.p[0] * sa.p[0];
        }
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        assert!((sd - 500.0).abs() < 15.0, "{sd}");
        assert!(mean.abs() < 15.0, "{mean}");
    }
}
