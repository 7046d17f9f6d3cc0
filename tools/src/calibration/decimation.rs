//! Whether each row's flow is the flow that acted over the row: a closed-loop FMU recorded at
//! 1 ms while its controller commands a new flow every 0.1 ms holds, in each row, one sample
//! of a command that took ten values over the row. Integrating that sample over the whole row
//! (the output-error simulation with the recorded flows) moves the pressures by the wrong
//! amount at every row, and the calibration drifts far from the truth.
//!
//! The test: the pressure equation (eq. 34) says that the part of each row's pressure change
//! that varies from row to row follows the part of the row's flow that varies from row to row,
//! `Δp_k ≈ gain · R T · Δt · mdot_eff,k` (the plate's motion is smooth over a few rows and
//! drops out with the slow parts). The slope of that regression is about 1 when each row's flow
//! acted over the row, and about `1/m` when the flow is one of `m` independent samples of the
//! row. Flows whose row-to-row part is too small to move the pressures measurably are as good
//! as held: it does not matter which sample was recorded.

use super::output_error::FlowTiming;
use super::recording::Recording;
use pneumatic_robot::physics::pneumatics::{effective_flow, pressure_gain};
use pneumatic_robot::physics::PlantParameters;

/// Rows of the moving average whose difference is the row-to-row part of a signal: short
/// against the plate's motion at 1–5 ms rows (9 to 45 ms).
const SMOOTHING_ROWS: usize = 9;
/// Slope below which the flows count as sampled slower than they change: held flows give
/// slopes of order 1 (below it: the gain is taken at the start values, and a saturating valve
/// breaks the proportion), a 10 kHz closed-loop command recorded at 1 or 5 ms about 0.
pub const DECIMATION_SLOPE: f64 = 0.25;
/// The slope must be this many standard errors below [`DECIMATION_SLOPE`] to count: with flows
/// whose row-to-row part is lost in the pressure noise, the recording cannot tell, and it
/// does not matter.
const SIGNIFICANCE: f64 = 3.0;

/// The outcome of [`flow_sampling`].
#[derive(Clone, Debug, PartialEq)]
pub struct FlowSampling {
    /// Slope of the row-to-row pressure changes on the row-to-row flows, per muscle (1: each
    /// row's flow acted over the row).
    pub slope: [f64; 3],
    pub std_error: [f64; 3],
    /// Whether the flows are sampled slower than they change (the slope of some muscle is
    /// significantly below [`DECIMATION_SLOPE`]).
    pub decimated: bool,
}

impl FlowSampling {
    /// One line for the report: the slopes and what they mean.
    pub fn describe(&self) -> String {
        let slopes = (0..3)
            .map(|i| format!("{:.2} ± {:.2}", self.slope[i], self.std_error[i]))
            .collect::<Vec<_>>()
            .join(", ");
        format!(
            "the pressures' row-to-row changes follow the recorded flows with slopes {slopes} (muscles 1, 2, 3; of order 1 when each row's flow acted over the row, near 0 when the flows changed within the rows; the threshold is {DECIMATION_SLOPE})"
        )
    }
}

/// `x` minus its centred moving average over [`SMOOTHING_ROWS`] (the ends: none).
fn row_to_row_part(x: &[f64]) -> Vec<Option<f64>> {
    let half = SMOOTHING_ROWS / 2;
    (0..x.len())
        .map(|k| {
            (k >= half && k + half < x.len()).then(|| {
                let mean = x[k - half..=k + half].iter().sum::<f64>() / SMOOTHING_ROWS as f64;
                x[k] - mean
            })
        })
        .collect()
}

/// The regression of the module documentation; `None` for a recording without flows.
pub fn flow_sampling(rec: &Recording, params: &PlantParameters, timing: FlowTiming) -> Option<FlowSampling> {
    if !rec.has_flows() || rec.len() < 4 * SMOOTHING_ROWS {
        return None;
    }
    let rt = params.gas.r * params.gas.temperature;
    let intervals = rec.len() - 1;
    let mut slope = [0.0; 3];
    let mut std_error = [f64::INFINITY; 3];
    for i in 0..3 {
        let change: Vec<f64> = (0..intervals).map(|k| rec.p[k + 1][i] - rec.p[k][i]).collect();
        let predicted: Vec<f64> = (0..intervals)
            .map(|k| {
                let p = rec.p[k][i];
                // The muscle's volume at its middle contraction: the gain is needed to a few
                // per cent only, against a slope of 1 or 0.1.
                let vol = params.volume.evaluate(0.0, p, params.force.p_atm);
                let flow = effective_flow(&params.valve, &params.gas, p, rec.mdot[timing.row_for_interval(k)][i]);
                pressure_gain(&params.gas, &vol, p) * rt * flow * (rec.time[k + 1] - rec.time[k])
            })
            .collect();
        let (y, u) = (row_to_row_part(&change), row_to_row_part(&predicted));
        let pairs: Vec<(f64, f64)> = y.iter().zip(&u).filter_map(|(a, b)| Some(((*a)?, (*b)?))).collect();
        let suu: f64 = pairs.iter().map(|(_, u)| u * u).sum();
        if pairs.len() < 10 || suu <= 0.0 {
            continue;
        }
        let b = pairs.iter().map(|(y, u)| y * u).sum::<f64>() / suu;
        let residual: f64 = pairs.iter().map(|(y, u)| (y - b * u).powi(2)).sum();
        slope[i] = b;
        std_error[i] = (residual / (pairs.len() - 1) as f64 / suu).sqrt();
    }
    let decimated = (0..3).any(|i| slope[i] + SIGNIFICANCE * std_error[i] < DECIMATION_SLOPE);
    Some(FlowSampling {
        slope,
        std_error,
        decimated,
    })
}
