//! What a run measures (the definitions are in the documentation of the tuning module) and the
//! sums it is measured from.

/// What a run measures (see the module documentation for the definitions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Metrics {
    /// Angle error RMS on the window, both axes pooled, rad.
    pub angle_rms: f64,
    /// Largest |angle error| on the window, rad.
    pub angle_max: f64,
    /// Force error RMS `F − F_des` on the window, three muscles pooled, N.
    pub force_rms: f64,
    /// `RMS(tau_f_est − tau_f) / RMS(tau_f)` on the window.
    pub friction_ratio: f64,
    /// Lowest and highest absolute pressure of the run, Pa.
    pub p_min: f64,
    pub p_max: f64,
    /// Lowest characteristic force (S3: after its 0.1 s start-up), N (negative: a slack muscle).
    pub force_min: f64,
    /// Fraction of 1 ms samples with a muscle below [`SLACK_MARGIN`](super::runner::SLACK_MARGIN) (S3: after its 0.1 s
    /// start-up).
    pub slack_fraction: f64,
    /// Fraction of the window's controller samples with a flow at the valve limit.
    pub valve_limit_fraction: f64,
    /// RMS of the sample-to-sample change of `mdot` on the window, three muscles pooled, kg/s.
    pub chattering: f64,
}

impl Metrics {
    /// Whether every metric of the cost is a finite number (the friction ratio is not one: it
    /// is undefined where the plate hardly moves, as in S3).
    pub fn is_finite(&self) -> bool {
        [
            self.angle_rms,
            self.angle_max,
            self.force_rms,
            self.p_min,
            self.p_max,
            self.force_min,
            self.slack_fraction,
            self.valve_limit_fraction,
            self.chattering,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// Sums of squares and counts that become [`Metrics`].
#[derive(Default)]
pub(super) struct Accumulator {
    pub angle: f64,
    pub angle_max: f64,
    pub force: f64,
    pub friction_error: f64,
    pub friction: f64,
    pub window_outputs: usize,
    pub slack_outputs: usize,
    pub late_outputs: usize,
    pub valve_samples: usize,
    pub mdot_change: f64,
    pub mdot_changes: usize,
    pub window_samples: usize,
    pub p_min: f64,
    pub p_max: f64,
    pub force_min: f64,
}

impl Accumulator {
    /// Nothing summed yet; the extremes start where any sample replaces them.
    pub fn new() -> Self {
        Self {
            p_min: f64::INFINITY,
            p_max: f64::NEG_INFINITY,
            force_min: f64::INFINITY,
            ..Default::default()
        }
    }

    /// The metrics of the sums.
    pub fn metrics(&self) -> Metrics {
        let n = self.window_outputs.max(1) as f64;
        Metrics {
            angle_rms: (self.angle / (2.0 * n)).sqrt(),
            angle_max: self.angle_max,
            force_rms: (self.force / (3.0 * n)).sqrt(),
            friction_ratio: (self.friction_error / self.friction).sqrt(),
            p_min: self.p_min,
            p_max: self.p_max,
            force_min: self.force_min,
            slack_fraction: self.slack_outputs as f64 / self.late_outputs.max(1) as f64,
            valve_limit_fraction: self.valve_samples as f64 / self.window_samples.max(1) as f64,
            chattering: (self.mdot_change / (3.0 * self.mdot_changes.max(1) as f64)).sqrt(),
        }
    }
}
