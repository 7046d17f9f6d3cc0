//! The sensors' parameters and noise model (docs/model.md §3.5): what a sample of the potentiometers
//! and pressure sensors is, and the seeded Gaussian noise added to sample `k`. The sampler and
//! delay line that hold samples over time are in `crate::simulation::sensors`.

use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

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
    /// Continuous sensors: the measured outputs are the true values at every instant (no
    /// sampling, noise or delay), so a Model Exchange plant has no time events (docs/model.md §9).
    pub continuous: bool,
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
            continuous: false,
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

/// SplitMix64 finaliser: a bijective mixer of 64-bit words.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl SensorParameters {
    /// The default sensors with noise and delay on (docs/model.md §5, "noise and delay on"), or with
    /// both off (`plant.noise.enabled = false`, `plant.sensor.delay = 0`).
    pub fn noise_and_delay(on: bool) -> Self {
        if on {
            Self::default()
        } else {
            Self {
                noise_enabled: false,
                delay: 0.0,
                ..Self::default()
            }
        }
    }

    /// `values` (the true sample number `index`) with the sensor noise of that sample added:
    /// five draws in the order X10, X11, p1, p2, p3 from a generator seeded by `(seed, index)`
    /// alone, so the noise of a sample does not depend on which other samples were taken.
    #[inline(always)]
    pub fn with_noise(&self, index: u64, values: Sample) -> Sample {
        let mut out = values;
        if self.noise_enabled {
            let stream = (u128::from(mix(self.seed ^ 0x6a09_e667_f3bc_c909)) << 64) | u128::from(mix(index));
            let mut rng = Pcg64::new(stream, 0xa02b_db6a_8f3e_4c5d_2fe9_77fe_1ad3_3b47);
            for v in out.dx.iter_mut() {
                let z: f64 = StandardNormal.sample(&mut rng);
                *v += self.sigma_x * z;
            }
            for v in out.p.iter_mut() {
                let z: f64 = StandardNormal.sample(&mut rng);
                *v += self.sigma_p * z;
            }
        }
        out
    }
}
