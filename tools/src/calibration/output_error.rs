//! Output-error refinement: the project's plant simulated with the recorded flows (held from
//! each row to the next, as an importer holds an FMU input over a communication step), its
//! noise-free sensor outputs compared with the recording, and the parameters moved by
//! Levenberg–Marquardt (Marquardt 1963) to minimise the sum of squared residuals, each divided
//! by the noise level of its signal (the maximum-likelihood fit under white Gaussian sensor
//! noise). The Jacobian is taken by forward differences, one simulation per parameter in
//! parallel (rayon). The three initial pressures are fitted too: the pressures integrate the
//! flows, so a start off by the pressure noise would shift the plate's pose for the whole run.

use super::decimation::{flow_sampling, FlowSampling};
use super::equation_error::{
    estimate, excitation, smooth, volume_from_pressure_equation, Smoothed, SMOOTHING_DEGREE, SMOOTHING_WINDOW,
};
use super::pressure_driven::{dynamic_excitation, simulate_plate, MIN_DYNAMIC_EXCITATION};
use super::recording::Recording;
use super::smoothing::SavitzkyGolay;
use super::{CalibrationError, Group, Parameter};
use nalgebra::{DMatrix, DVector};
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::plant::{PlantSetup, PlantSimulation};
use rayon::prelude::*;
use std::time::Instant;

/// Scale of the initial-pressure unknowns, Pa per unit of the internal coordinate.
const PRESSURE_SCALE: f64 = 1e4;
/// Forward-difference step in the internal coordinates (relative for the parameters): large
/// against the adaptive integrator's tolerance, small against the parameters' uncertainty.
const DIFFERENCE_STEP: f64 = 1e-3;
/// Correlation above which two parameters count as not separable by the recording, when one
/// of them is also loosely determined (relative standard error above
/// [`RELATIVE_ERROR_LIMIT`]): a strong correlation alone is harmless when the recording
/// determines both well anyway.
pub const CORRELATION_LIMIT: f64 = 0.95;
pub const RELATIVE_ERROR_LIMIT: f64 = 0.05;

/// Which row of a recording holds the flow commanded over the interval between two rows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FlowTiming {
    /// Row `k` holds the flow that acted from row `k − 1` to row `k`: fmpy's result CSV
    /// (it records after each step, with the input set at the step's start) and an FMU's
    /// own held output (the closed-loop FMU's `mdot` at a communication point is the command
    /// of the sample before).
    #[default]
    ActedBefore,
    /// Row `k` holds the flow that acts from row `k` to row `k + 1`: a controller log that
    /// writes each command with the measurement it was computed from.
    ActsAfter,
}

impl FlowTiming {
    /// The recording's row holding the flow over `[t_k, t_{k+1}]`.
    pub fn row_for_interval(self, k: usize) -> usize {
        match self {
            FlowTiming::ActedBefore => k + 1,
            FlowTiming::ActsAfter => k,
        }
    }
}

/// What drives the simulation the parameters are fitted to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// The whole plant with the recorded flows, each row's flow held over its interval: every
    /// group, from a recording whose flows are the flows that acted.
    Flows,
    /// The plate alone with the recorded pressures (the muscle forces from pressure and
    /// contraction): the mechanical groups, from a recording without flows or with flows
    /// sampled slower than they change.
    Pressures,
}

/// Settings of a calibration.
#[derive(Clone, Debug)]
pub struct CalibrationOptions {
    /// Which row holds the flow of an interval.
    pub flow_timing: FlowTiming,
    /// The groups to fit; `None`: those of [`Group::DEFAULT`] the recording excites.
    pub groups: Option<Vec<Group>>,
    /// Start values (and the values of everything not fitted).
    pub start: PlantParameters,
    /// The recording's sensors: sampling period and delay (noise is not simulated).
    pub sensors: SensorParameters,
    pub max_iterations: usize,
    /// Print each iteration to stderr.
    pub verbose: bool,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            groups: None,
            flow_timing: FlowTiming::default(),
            start: PlantParameters::default(),
            sensors: SensorParameters::default(),
            max_iterations: 25,
            verbose: false,
        }
    }
}

/// One calibrated parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterEstimate {
    pub parameter: Parameter,
    pub start: f64,
    /// The equation-error estimate the refinement started from (`None`: started at `start`).
    pub equation_error: Option<f64>,
    pub value: f64,
    /// Standard error from the Jacobian at the optimum (white-noise assumption); NaN when the
    /// recording does not determine it (a singular or non-finite covariance), never 0.
    pub std_error: f64,
    /// Whether the value is the equation-error estimate of the pressure equation alone (the
    /// volume law when the flows are sampled slower than they change), not an output-error fit.
    pub from_pressure_equation: bool,
    /// Fitted (the others need it) but not written to the start values, and why.
    pub withheld: Option<String>,
}

impl ParameterEstimate {
    /// The standard error when the recording determines it.
    pub fn determined_std_error(&self) -> Option<f64> {
        (self.std_error.is_finite() && self.std_error > 0.0).then_some(self.std_error)
    }
}

/// RMS residual of one signal against its noise level.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalFit {
    pub name: &'static str,
    pub unit: &'static str,
    pub rms_start: f64,
    pub rms_calibrated: f64,
    /// Noise level estimated from the recording (third differences).
    pub noise: f64,
}

impl SignalFit {
    /// Calibrated RMS residual over the noise level (1 at the noise level).
    pub fn ratio(&self) -> f64 {
        self.rms_calibrated / self.noise
    }
}

/// Simulated sensor outputs at the recording's rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Simulated {
    /// The first row simulated (the recording's rows before it start the smoothing filters).
    pub first_row: usize,
    pub dx: Vec<[f64; 2]>,
    /// Empty when the pressures were the input ([`Drive::Pressures`]).
    pub p: Vec<[f64; 3]>,
}

/// The result of a calibration.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// What drove the simulation, and why (the report says it).
    pub drive: Drive,
    pub drive_reason: String,
    /// The test of the flows' sampling ([`super::decimation`]); `None` without flows.
    pub flow_sampling: Option<FlowSampling>,
    pub groups: Vec<Group>,
    /// Groups left out because the recording does not excite them, with the reason.
    pub skipped: Vec<(Group, String)>,
    pub estimates: Vec<ParameterEstimate>,
    /// Correlation matrix of the estimates (same order).
    pub correlations: Vec<Vec<f64>>,
    /// Pairs whose correlation exceeds [`CORRELATION_LIMIT`], and equation-error notes.
    pub warnings: Vec<String>,
    /// The fitted initial pressures (driven by flows), or the recorded ones.
    pub initial_pressures: [f64; 3],
    pub fits: Vec<SignalFit>,
    pub calibrated: PlantParameters,
    pub before: Simulated,
    pub after: Simulated,
    pub iterations: usize,
    pub simulations: usize,
    pub seconds: f64,
}

impl Calibration {
    pub fn estimate(&self, p: Parameter) -> Option<&ParameterEstimate> {
        self.estimates.iter().find(|e| e.parameter == p)
    }
}

/// The start of a simulation: the state at the recording's row `row`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialState {
    pub row: usize,
    pub phi: [f64; 2],
    pub omega: [f64; 2],
    pub p: [f64; 3],
}

impl InitialState {
    /// From the smoothed signals at their first interior sample.
    pub fn from_smoothed(s: &Smoothed) -> Self {
        Self {
            row: s.index[0],
            phi: s.phi[0],
            omega: s.omega[0],
            p: s.p[0],
        }
    }
}

/// Simulates the recording's flows (held over each interval, `timing` says from which row)
/// from `initial` with `params`; the sensors as in `sensors` without noise.
pub fn simulate(
    params: &PlantParameters,
    sensors: &SensorParameters,
    timing: FlowTiming,
    rec: &Recording,
    initial: &InitialState,
) -> Result<Simulated, String> {
    let clean = SensorParameters {
        noise_enabled: false,
        ..sensors.clone()
    };
    let stop = params.stop.phi_stop;
    let setup = PlantSetup {
        phi_start: initial.phi.map(|v| v.clamp(-stop, stop)),
        equilibrium_start: false,
        p_start: initial.p,
        ..PlantSetup::default()
    };
    let t0 = rec.time[initial.row];
    let mut sim = PlantSimulation::new(params.clone(), clean, setup, t0)?;
    sim.state[2] = initial.omega[0];
    sim.state[3] = initial.omega[1];
    let mut out = Simulated {
        first_row: initial.row,
        dx: Vec::with_capacity(rec.len() - initial.row),
        p: Vec::with_capacity(rec.len() - initial.row),
    };
    for k in initial.row..rec.len() {
        let m = sim.measured_at(rec.time[k]);
        out.dx.push(m.dx);
        out.p.push(m.p);
        if k + 1 < rec.len() {
            sim.advance(rec.time[k + 1], rec.mdot[timing.row_for_interval(k)])?;
        }
    }
    Ok(out)
}

/// Noise level of a signal from its third differences: for white Gaussian noise of deviation
/// σ on a signal smooth at the sampling rate, `Δ³x` is Gaussian with deviation `√20 σ`; the
/// median of `|Δ³x|` (0.6745 deviations) is not moved by the few steps of a saturating valve.
pub fn noise_level(values: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.collect();
    if v.len() < 10 {
        return 0.0;
    }
    let mut d: Vec<f64> = v
        .windows(4)
        .map(|w| (w[3] - 3.0 * w[2] + 3.0 * w[1] - w[0]).abs())
        .collect();
    let mid = d.len() / 2;
    let (_, median, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    *median / (0.674_49 * 20f64.sqrt())
}

/// What the refinement varies: the physical parameters relative to their start
/// (`value = start·(1 + θ)`) and the initial pressures (`p0 + PRESSURE_SCALE·θ`).
struct Problem<'a> {
    rec: &'a Recording,
    sensors: &'a SensorParameters,
    timing: FlowTiming,
    drive: Drive,
    base: PlantParameters,
    parameters: Vec<Parameter>,
    reference: Vec<f64>,
    initial: InitialState,
    sigma_x: f64,
    sigma_p: f64,
}

impl Problem<'_> {
    /// The parameters, and the three initial pressures when the flows drive the pressures.
    fn unknowns(&self) -> usize {
        self.parameters.len() + self.initial_pressure_unknowns()
    }

    fn initial_pressure_unknowns(&self) -> usize {
        match self.drive {
            Drive::Flows => 3,
            Drive::Pressures => 0,
        }
    }

    fn at(&self, theta: &[f64]) -> (PlantParameters, InitialState) {
        let mut params = self.base.clone();
        for (q, (p, r)) in self.parameters.iter().zip(&self.reference).enumerate() {
            p.set(&mut params, r * (1.0 + theta[q]));
        }
        let mut initial = self.initial;
        let n = self.parameters.len();
        for i in 0..self.initial_pressure_unknowns() {
            initial.p[i] += PRESSURE_SCALE * theta[n + i];
        }
        (params, initial)
    }

    /// Weighted residuals `(simulated − recorded)/σ`, or `None` when the simulation fails.
    fn residuals(&self, theta: &[f64]) -> Option<Vec<f64>> {
        if theta[..self.parameters.len()].iter().any(|t| *t <= -0.95) {
            return None;
        }
        let (params, initial) = self.at(theta);
        if params.validate().is_err() {
            return None;
        }
        let sim = simulate_driven(self.drive, &params, self.sensors, self.timing, self.rec, &initial).ok()?;
        Some(weighted(&sim, self.rec, self.sigma_x, self.sigma_p))
    }
}

/// `simulate` with the flows, or [`simulate_plate`] with the pressures.
pub fn simulate_driven(
    drive: Drive,
    params: &PlantParameters,
    sensors: &SensorParameters,
    timing: FlowTiming,
    rec: &Recording,
    initial: &InitialState,
) -> Result<Simulated, String> {
    match drive {
        Drive::Flows => simulate(params, sensors, timing, rec, initial),
        Drive::Pressures => simulate_plate(params, rec, initial),
    }
}

fn weighted(sim: &Simulated, rec: &Recording, sigma_x: f64, sigma_p: f64) -> Vec<f64> {
    let mut r = Vec::with_capacity(5 * sim.dx.len());
    for (k, dx) in sim.dx.iter().enumerate() {
        let row = sim.first_row + k;
        for (simulated, recorded) in dx.iter().zip(&rec.dx[row]) {
            r.push((simulated - recorded) / sigma_x);
        }
        for (simulated, recorded) in sim.p.get(k).into_iter().flatten().zip(&rec.p[row]) {
            r.push((simulated - recorded) / sigma_p);
        }
    }
    r
}

fn half_sum_of_squares(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// Forward-difference Jacobian, a column per unknown, the columns in parallel.
fn jacobian(problem: &Problem, theta: &[f64], r0: &[f64]) -> Result<DMatrix<f64>, String> {
    let n = problem.unknowns();
    let columns: Vec<Result<Vec<f64>, String>> = (0..n)
        .into_par_iter()
        .map(|q| {
            let mut shifted = theta.to_vec();
            shifted[q] += DIFFERENCE_STEP;
            let r = problem
                .residuals(&shifted)
                .ok_or_else(|| "the simulation failed for a difference step".to_string())?;
            Ok(r.iter().zip(r0).map(|(a, b)| (a - b) / DIFFERENCE_STEP).collect())
        })
        .collect();
    let mut j = DMatrix::zeros(r0.len(), n);
    for (q, c) in columns.into_iter().enumerate() {
        j.set_column(q, &DVector::from_vec(c?));
    }
    Ok(j)
}

/// Chooses what drives the simulation: the flows when each row's flow acted over its row, the
/// pressures otherwise; with the reason for the report.
fn choose_drive(rec: &Recording, options: &CalibrationOptions) -> (Drive, String, Option<FlowSampling>) {
    let Some(sampling) = flow_sampling(rec, &options.start, options.flow_timing) else {
        return (
            Drive::Pressures,
            "the plate driven by the recorded pressures, because the recording has no flow columns (the mechanics follow from the positions and the pressures; the volume law and the valve need the flows)".into(),
            None,
        );
    };
    if sampling.decimated {
        let reason = format!(
            "the plate driven by the recorded pressures, because the flows are sampled slower than they change: {} (the recording was made at {} ms; a closed-loop controller commands every 0.1 ms). The volume law comes from the pressure equation with the flows averaged over {} ms windows, the valve's limit is not calibrated",
            sampling.describe(),
            1e3 * rec.step(),
            1e3 * SMOOTHING_WINDOW
        );
        (Drive::Pressures, reason, Some(sampling))
    } else {
        let reason = format!(
            "the whole plant driven by the recorded flows, because each row's flow is the flow that acted over the row: {}",
            sampling.describe()
        );
        (Drive::Flows, reason, Some(sampling))
    }
}

/// Calibrates the plant from `rec` (see the module documentation).
pub fn calibrate(rec: &Recording, options: &CalibrationOptions) -> Result<Calibration, CalibrationError> {
    let started = Instant::now();
    rec.check().map_err(CalibrationError::Recording)?;
    let start = &options.start;
    start
        .validate()
        .map_err(|e| CalibrationError::Fit(format!("start values: {e}")))?;
    let smoothed = smooth(rec, start).map_err(CalibrationError::Recording)?;
    let (drive, drive_reason, sampling) = choose_drive(rec, options);
    let first = smoothed.index.first().copied().unwrap_or(0);
    let rows = first..rec.len();
    let sigma_x = noise_level(rows.clone().map(|k| rec.dx[k][0]))
        .max(noise_level(rows.clone().map(|k| rec.dx[k][1])))
        .max(1e-8);
    let sigma_p = (0..3)
        .map(|i| noise_level(rows.clone().map(|k| rec.p[k][i])))
        .fold(0.0, f64::max)
        .max(1.0);
    // With the pressures as the input: the volume law from the pressure equation, kept only
    // when that determines it.
    let window = 2 * SavitzkyGolay::with_window(SMOOTHING_WINDOW, SMOOTHING_DEGREE, rec.step()).half_width + 1;
    let volume_by_pressure_equation = (drive == Drive::Pressures && rec.has_flows())
        .then(|| volume_from_pressure_equation(&smoothed, start, Group::Volume.parameters(), window));
    let (excitation_by_pressures, _) = dynamic_excitation(&smoothed, start, sigma_p);
    // What the drive cannot determine: without flows neither the volume law nor the valve
    // (the excitation check says so); with flows sampled slower than they change not the
    // valve (the limit acts sample by sample), and the volume law only if the pressure
    // equation determines it; the mechanics only with a plate moved hard enough.
    let unavailable = |g: Group| -> Option<String> {
        match (drive, g) {
            (Drive::Pressures, Group::Valve) if rec.has_flows() => Some(
                "needs flows recorded at every command (the valve's limit acts on single samples), and this recording's flows are sampled slower than they change".into(),
            ),
            (Drive::Pressures, Group::Volume) => match &volume_by_pressure_equation {
                Some(Ok((values, errors))) => {
                    let relative = errors[0] / values[0].abs();
                    (relative.is_nan() || relative > VOLUME_RELATIVE_ERROR_LIMIT).then(|| format!(
                        "with the flows sampled slower than they change, the volume law comes from the pressure equation alone, and that determines volume.bV0 only to {:.1} % (standard error; at most {:.1} % accepted): record the flows at every controller sample",
                        100.0 * relative,
                        100.0 * VOLUME_RELATIVE_ERROR_LIMIT
                    ))
                }
                Some(Err(e)) => Some(format!("the pressure equation gives no volume law: {e}")),
                None => None,
            },
            (Drive::Pressures, Group::Inertia | Group::Friction | Group::Muscle) => {
                let weakest = excitation_by_pressures.iter().copied().fold(f64::INFINITY, f64::min);
                (weakest.is_nan() || weakest < MIN_DYNAMIC_EXCITATION).then(|| format!(
                    "driven by the measured pressures, the plate's inertial torque is only {weakest:.2} times the torque the pressure sensors' noise ({sigma_p:.0} Pa) stands for (at least {MIN_DYNAMIC_EXCITATION} needed): the plate moves too gently for its mechanics to stand out of that noise (in a closed loop the controller also feeds the noise back into the real pressures), and the estimates would be far off (docs/calibration.md, section 4). Record the flows at every controller sample (0.1 ms), or run the open-loop flows of --experiment"
                ))
            }
            _ => None,
        }
    };
    // Which groups: those asked for must be excited; by default those that are.
    let mut groups = Vec::new();
    let mut skipped = Vec::new();
    match &options.groups {
        Some(asked) => {
            for g in asked {
                excitation(*g, rec, &smoothed, start)
                    .map_err(|reason| CalibrationError::NotExcited { group: *g, reason })?;
                if let Some(reason) = unavailable(*g) {
                    return Err(CalibrationError::NotExcited { group: *g, reason });
                }
                groups.push(*g);
            }
        }
        None => {
            for g in Group::DEFAULT {
                match excitation(g, rec, &smoothed, start).and_then(|()| unavailable(g).map_or(Ok(()), Err)) {
                    Ok(()) => groups.push(g),
                    Err(reason) => skipped.push((g, reason)),
                }
            }
        }
    }
    if groups.is_empty() {
        return Err(CalibrationError::Fit(format!(
            "no group can be calibrated from this recording ({drive_reason}): {}",
            skipped
                .iter()
                .map(|(g, r)| format!("{}: {r}", g.name()))
                .collect::<Vec<_>>()
                .join("; ")
        )));
    }
    let all_parameters: Vec<Parameter> = groups.iter().flat_map(|g| g.parameters().iter().copied()).collect();
    // With the pressures as the input, the volume law is the pressure equation's estimate; the
    // output-error fit is the plate's.
    let (parameters, by_pressure_equation): (Vec<Parameter>, Vec<Parameter>) = all_parameters
        .iter()
        .partition(|p| drive == Drive::Flows || p.group() != Group::Volume);
    let (ee, mut warnings) = estimate(&smoothed, start, &all_parameters);
    let mut base = start.clone();
    for p in &all_parameters {
        if let Some(v) = ee.get(p.name()) {
            p.set(&mut base, *v);
        }
    }
    let mut pressure_equation_estimates = Vec::new();
    if let (false, Some(Ok((values, errors)))) = (by_pressure_equation.is_empty(), &volume_by_pressure_equation) {
        for ((p, v), e) in by_pressure_equation
            .iter()
            .zip(values.iter().copied())
            .zip(errors.iter().copied())
        {
            p.set(&mut base, v);
            pressure_equation_estimates.push(ParameterEstimate {
                parameter: *p,
                start: p.get(start),
                equation_error: Some(v),
                value: v,
                std_error: if e.is_finite() && e > 0.0 { e } else { f64::NAN },
                from_pressure_equation: true,
                withheld: None,
            });
        }
    }
    let start_for_refinement = {
        // The start values with the pressure equation's volume law: the output-error fit of the
        // plate does not see the volume.
        let mut s = start.clone();
        for e in &pressure_equation_estimates {
            e.parameter.set(&mut s, e.value);
        }
        s
    };
    let initial = InitialState::from_smoothed(&smoothed);
    let before = simulate_driven(drive, start, &options.sensors, options.flow_timing, rec, &initial)
        .map_err(|e| CalibrationError::Fit(format!("the simulation at the start values failed: {e}")))?;
    let setting = Setting {
        rec,
        options,
        drive,
        parameters: &parameters,
        initial,
        sigma_x,
        sigma_p,
    };
    let (problem, theta, r, cost, iterations, mut simulations) = if parameters.is_empty() {
        let problem = setting.problem(base.clone());
        let r = problem
            .residuals(&[])
            .ok_or_else(|| CalibrationError::Fit("the simulation failed".into()))?;
        let cost = half_sum_of_squares(&r);
        (problem, Vec::new(), r, cost, 0, 1)
    } else {
        let from_equation_error = refine(&setting, base)?;
        // Output error is not convex: should the start from equation error end well above the
        // noise (a local minimum), the start values themselves are tried, and the better kept.
        if (2.0 * from_equation_error.3 / from_equation_error.2.len() as f64).sqrt() > RESTART_ABOVE {
            let again = refine(&setting, start_for_refinement)?;
            let (i, s) = (from_equation_error.4 + again.4, from_equation_error.5 + again.5);
            let best = if again.3 < from_equation_error.3 {
                warnings.push("the start from equation error ended in a worse minimum than the start values; kept the fit from the start values".into());
                again
            } else {
                from_equation_error
            };
            (best.0, best.1, best.2, best.3, i, s)
        } else {
            from_equation_error
        }
    };
    let n = problem.unknowns();
    let fit_err = CalibrationError::Fit;
    // Covariance from the Jacobian at the optimum: s² (JᵀJ)⁻¹ with s² the weighted residual
    // variance (1 when the noise levels are right and the model fits). A singular JᵀJ leaves
    // it NaN: the recording does not determine those parameters, which the report says.
    let j = jacobian(&problem, &theta, &r).map_err(fit_err)?;
    simulations += n;
    let a = j.transpose() * &j;
    let dof = (r.len().saturating_sub(n)).max(1) as f64;
    let s2 = 2.0 * cost / dof;
    let covariance = a
        .clone()
        .try_inverse()
        .filter(|inverse| inverse.iter().all(|v| v.is_finite()))
        .unwrap_or_else(|| DMatrix::from_element(n, n, f64::NAN))
        * s2;
    let (mut calibrated, initial_final) = problem.at(&theta);
    for e in &pressure_equation_estimates {
        e.parameter.set(&mut calibrated, e.value);
    }
    let np = parameters.len();
    let mut estimates: Vec<ParameterEstimate> = parameters
        .iter()
        .enumerate()
        .map(|(q, p)| {
            let variance = covariance[(q, q)];
            ParameterEstimate {
                parameter: *p,
                start: p.get(start),
                equation_error: ee.get(p.name()).copied(),
                value: p.get(&calibrated),
                // A variance that is not positive is no certainty: undetermined.
                std_error: if variance > 0.0 {
                    problem.reference[q].abs() * variance.sqrt()
                } else {
                    f64::NAN
                },
                from_pressure_equation: false,
                withheld: (drive == Drive::Pressures && matches!(p, Parameter::GravityMoment | Parameter::Coulomb))
                    .then(|| WITHHELD_WHEN_PRESSURE_DRIVEN.to_string()),
            }
        })
        .collect();
    let mut correlations: Vec<Vec<f64>> = (0..np)
        .map(|a| {
            (0..np)
                .map(|b| {
                    let c = covariance[(a, b)] / (covariance[(a, a)] * covariance[(b, b)]).sqrt();
                    if c.is_finite() {
                        c
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect();
    for a in 0..np {
        for b in a + 1..np {
            let c = correlations[a][b];
            let loose = |q: usize| {
                estimates[q]
                    .determined_std_error()
                    .is_none_or(|e| e > RELATIVE_ERROR_LIMIT * estimates[q].value.abs())
            };
            if !c.is_finite() || (c.abs() > CORRELATION_LIMIT && (loose(a) || loose(b))) {
                warnings.push(if c.is_finite() {
                    format!(
                        "{} and {} are correlated {c:+.3}: this recording does not separate them (their standard errors say how far each is determined)",
                        parameters[a].name(),
                        parameters[b].name()
                    )
                } else {
                    format!(
                        "the correlation of {} and {} is undetermined: this recording does not determine them",
                        parameters[a].name(),
                        parameters[b].name()
                    )
                });
            }
        }
    }
    // The pressure equation's estimates are independent of the plate's fit: no correlation
    // is computed between them (NaN, printed as not computed).
    for e in pressure_equation_estimates {
        estimates.push(e);
    }
    let total = estimates.len();
    for row in &mut correlations {
        row.resize(total, f64::NAN);
    }
    for q in np..total {
        let mut row = vec![f64::NAN; total];
        row[q] = 1.0;
        correlations.push(row);
    }
    let after = simulate_driven(
        drive,
        &calibrated,
        &options.sensors,
        options.flow_timing,
        rec,
        &initial_final,
    )
    .map_err(|e| CalibrationError::Fit(format!("the simulation at the calibrated values failed: {e}")))?;
    let fits = signal_fits(rec, &before, &after);
    Ok(Calibration {
        drive,
        drive_reason,
        flow_sampling: sampling,
        groups,
        skipped,
        estimates,
        correlations,
        warnings,
        initial_pressures: match drive {
            Drive::Flows => initial_final.p,
            Drive::Pressures => rec.p[initial.row],
        },
        fits,
        calibrated,
        before,
        after,
        iterations,
        simulations,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Why `m·d_c` and `tau_R` are fitted but not written when the pressures drive the plate.
pub const WITHHELD_WHEN_PRESSURE_DRIVEN: &str = "driven by the measured pressures, the small torques (gravity, Coulomb friction; a tenth of the torque the pressure sensors' noise stands for) come out several times their standard errors off: fitted so that the others are right, not written to start_values.json (record the commanded flows to calibrate them)";

/// Relative standard error of `bV0` from the pressure equation beyond which the volume group
/// is refused (the study's tolerance is 2 %).
pub const VOLUME_RELATIVE_ERROR_LIMIT: f64 = 0.01;

/// Weighted RMS residual above which the fit from the equation-error start is repeated from
/// the start values (1 at the noise level).
const RESTART_ABOVE: f64 = 1.5;

/// What every Levenberg–Marquardt run of a calibration shares.
struct Setting<'a> {
    rec: &'a Recording,
    options: &'a CalibrationOptions,
    drive: Drive,
    parameters: &'a [Parameter],
    initial: InitialState,
    sigma_x: f64,
    sigma_p: f64,
}

impl<'a> Setting<'a> {
    /// The problem with the parameters' reference values (θ = 0) from `base`.
    fn problem(&self, base: PlantParameters) -> Problem<'a> {
        Problem {
            rec: self.rec,
            sensors: &self.options.sensors,
            timing: self.options.flow_timing,
            drive: self.drive,
            reference: self.parameters.iter().map(|p| p.get(&base)).collect(),
            base,
            parameters: self.parameters.to_vec(),
            initial: self.initial,
            sigma_x: self.sigma_x,
            sigma_p: self.sigma_p,
        }
    }
}

/// What one Levenberg–Marquardt run ends with: the problem, the internal coordinates, the
/// weighted residuals, the cost, iterations and simulations.
type Refined<'a> = (Problem<'a>, Vec<f64>, Vec<f64>, f64, usize, usize);

/// Levenberg–Marquardt from `base` (the parameters' values at θ = 0).
fn refine<'a>(setting: &Setting<'a>, base: PlantParameters) -> Result<Refined<'a>, CalibrationError> {
    let options = setting.options;
    let problem = setting.problem(base);
    let n = problem.unknowns();
    let mut theta = vec![0.0; n];
    let mut r = problem
        .residuals(&theta)
        .ok_or_else(|| CalibrationError::Fit("the simulation at the equation-error start failed".into()))?;
    let mut cost = half_sum_of_squares(&r);
    let mut lambda = 1e-3;
    let mut simulations = 2;
    let mut iterations = 0;
    let fit_err = CalibrationError::Fit;
    for it in 0..options.max_iterations {
        iterations = it + 1;
        let j = jacobian(&problem, &theta, &r).map_err(fit_err)?;
        simulations += n;
        let jt = j.transpose();
        let a = &jt * &j;
        let g = &jt * DVector::from_column_slice(&r);
        let mut improved = None;
        while lambda < 1e12 {
            let mut damped = a.clone();
            for q in 0..n {
                damped[(q, q)] += lambda * a[(q, q)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-&g))) else {
                lambda *= 10.0;
                continue;
            };
            let trial: Vec<f64> = theta.iter().zip(step.iter()).map(|(t, d)| t + d).collect();
            simulations += 1;
            if let Some(rt) = problem.residuals(&trial) {
                let ct = half_sum_of_squares(&rt);
                if ct < cost {
                    improved = Some((trial, rt, ct, step.amax()));
                    lambda = (lambda / 3.0).max(1e-9);
                    break;
                }
            }
            lambda *= 4.0;
        }
        let Some((trial, rt, ct, largest_step)) = improved else {
            break;
        };
        let gain = (cost - ct) / cost;
        theta = trial;
        r = rt;
        cost = ct;
        if options.verbose {
            eprintln!(
                "  iteration {iterations}: cost {:.6e} (RMS weighted residual {:.4}), largest step {largest_step:.2e}, lambda {lambda:.1e}",
                cost,
                (2.0 * cost / r.len() as f64).sqrt()
            );
        }
        if gain < 1e-7 || largest_step < 1e-6 {
            break;
        }
    }
    Ok((problem, theta, r, cost, iterations, simulations))
}

/// RMS residual of each signal before and after, with its noise level.
pub fn signal_fits(rec: &Recording, before: &Simulated, after: &Simulated) -> Vec<SignalFit> {
    let rms = |sim: &Simulated, value: &dyn Fn(&Simulated, usize) -> f64, recorded: &dyn Fn(usize) -> f64| {
        let n = sim.dx.len();
        let sum: f64 = (0..n)
            .map(|k| (value(sim, k) - recorded(sim.first_row + k)).powi(2))
            .sum();
        (sum / n.max(1) as f64).sqrt()
    };
    let rows = after.first_row..rec.len();
    let fit = |name, unit, value: &dyn Fn(&Simulated, usize) -> f64, recorded: &dyn Fn(usize) -> f64| SignalFit {
        name,
        unit,
        rms_start: rms(before, value, recorded),
        rms_calibrated: rms(after, value, recorded),
        noise: noise_level(rows.clone().map(recorded)),
    };
    let mut fits = Vec::new();
    for (j, name) in ["dX10_meas", "dX11_meas"].into_iter().enumerate() {
        fits.push(fit(name, "m", &|s, k| s.dx[k][j], &|k| rec.dx[k][j]));
    }
    // Pressures that were the input have no residual of their own.
    if !after.p.is_empty() && !before.p.is_empty() {
        for (i, name) in ["p_meas[1]", "p_meas[2]", "p_meas[3]"].into_iter().enumerate() {
            fits.push(fit(name, "Pa", &|s, k| s.p[k][i], &|k| rec.p[k][i]));
        }
    }
    fits
}

/// Calibrated residual over the noise level beyond which a fit is poor: at the noise level
/// the ratio is 1, and the recordings of the study end within 1.1.
pub const POOR_FIT_RATIO: f64 = 2.0;
/// "Worse than the start values" needs this much more residual than at the start, and a
/// residual above this ratio to the noise: two fits at the noise level differ by chance.
const WORSE_MARGIN: f64 = 1.01;
const WORSE_ABOVE_RATIO: f64 = 1.2;

/// The signals the calibrated simulation does not reproduce: each with what is wrong; empty
/// for a good fit.
pub fn poor_fits(cal: &Calibration) -> Vec<String> {
    let mut poor = Vec::new();
    for f in &cal.fits {
        let ratio = f.ratio();
        // A NaN ratio (no noise estimate) is no good fit either.
        if ratio.is_nan() || ratio > POOR_FIT_RATIO {
            poor.push(format!(
                "{}: the calibrated residual is {ratio:.3} times the noise level ({:.3e} {} against {:.3e} {}; at most {POOR_FIT_RATIO} allowed)",
                f.name, f.rms_calibrated, f.unit, f.noise, f.unit
            ));
        } else if f.rms_calibrated > WORSE_MARGIN * f.rms_start && ratio > WORSE_ABOVE_RATIO {
            poor.push(format!(
                "{}: the calibrated residual {:.3e} {} is worse than at the start values ({:.3e} {}; {ratio:.3} times the noise level)",
                f.name, f.rms_calibrated, f.unit, f.rms_start, f.unit
            ));
        }
    }
    poor
}

/// What to tell the user about a poor fit: the likely causes and what to try.
pub const POOR_FIT_ADVICE: &str = "Likely causes: flows sampled slower than the controller changes them (record at every controller sample), wrong units (declare them: --column NAME=QUANTITY:UNIT, --time t:ms), gauge instead of absolute pressures (declare :bar_gauge or --gauge), a delay between the flows and the pressures (try --flows-lead), or dynamics the model does not have (hoses, a different valve, end stops hit). Try: check the units and the mapping the report echoes, look at traces.png and residuals.png, calibrate fewer groups (--fit inertia,friction), or start from values nearer the robot (--start-values). --accept-poor-fit writes the start values anyway, marked as a poor fit.";
