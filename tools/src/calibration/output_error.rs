//! Output-error refinement: the project's plant simulated with the recorded flows (held from
//! each row to the next, as an importer holds an FMU input over a communication step), its
//! noise-free sensor outputs compared with the recording, and the parameters moved by
//! Levenberg–Marquardt (Marquardt 1963) to minimise the sum of squared residuals, each divided
//! by the noise level of its signal (the maximum-likelihood fit under white Gaussian sensor
//! noise). The Jacobian is taken by forward differences, one simulation per parameter in
//! parallel (rayon). The three initial pressures are fitted too: the pressures integrate the
//! flows, so a start off by the pressure noise would shift the plate's pose for the whole run.

use super::equation_error::{estimate, excitation, smooth, Smoothed};
use super::recording::Recording;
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
    /// Standard error from the Jacobian at the optimum (white-noise assumption).
    pub std_error: f64,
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

/// Simulated sensor outputs at the recording's rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Simulated {
    /// The first row simulated (the recording's rows before it start the smoothing filters).
    pub first_row: usize,
    pub dx: Vec<[f64; 2]>,
    pub p: Vec<[f64; 3]>,
}

/// The result of a calibration.
#[derive(Clone, Debug)]
pub struct Calibration {
    pub groups: Vec<Group>,
    /// Groups left out because the recording does not excite them, with the reason.
    pub skipped: Vec<(Group, String)>,
    pub estimates: Vec<ParameterEstimate>,
    /// Correlation matrix of the estimates (same order).
    pub correlations: Vec<Vec<f64>>,
    /// Pairs whose correlation exceeds [`CORRELATION_LIMIT`], and equation-error notes.
    pub warnings: Vec<String>,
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
    base: PlantParameters,
    parameters: Vec<Parameter>,
    reference: Vec<f64>,
    initial: InitialState,
    sigma_x: f64,
    sigma_p: f64,
}

impl Problem<'_> {
    fn unknowns(&self) -> usize {
        self.parameters.len() + 3
    }

    fn at(&self, theta: &[f64]) -> (PlantParameters, InitialState) {
        let mut params = self.base.clone();
        for (q, (p, r)) in self.parameters.iter().zip(&self.reference).enumerate() {
            p.set(&mut params, r * (1.0 + theta[q]));
        }
        let mut initial = self.initial;
        let n = self.parameters.len();
        for i in 0..3 {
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
        let sim = simulate(&params, self.sensors, self.timing, self.rec, &initial).ok()?;
        Some(weighted(&sim, self.rec, self.sigma_x, self.sigma_p))
    }
}

fn weighted(sim: &Simulated, rec: &Recording, sigma_x: f64, sigma_p: f64) -> Vec<f64> {
    let mut r = Vec::with_capacity(5 * sim.dx.len());
    for (k, (dx, p)) in sim.dx.iter().zip(&sim.p).enumerate() {
        let row = sim.first_row + k;
        for (simulated, recorded) in dx.iter().zip(&rec.dx[row]) {
            r.push((simulated - recorded) / sigma_x);
        }
        for (simulated, recorded) in p.iter().zip(&rec.p[row]) {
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

/// Calibrates the plant from `rec` (see the module documentation).
pub fn calibrate(rec: &Recording, options: &CalibrationOptions) -> Result<Calibration, CalibrationError> {
    let started = Instant::now();
    rec.check().map_err(CalibrationError::Recording)?;
    let start = &options.start;
    start
        .validate()
        .map_err(|e| CalibrationError::Fit(format!("start values: {e}")))?;
    let smoothed = smooth(rec, start).map_err(CalibrationError::Recording)?;
    // Which groups: those asked for must be excited; by default those that are.
    let mut groups = Vec::new();
    let mut skipped = Vec::new();
    match &options.groups {
        Some(asked) => {
            for g in asked {
                excitation(*g, rec, &smoothed, start)
                    .map_err(|reason| CalibrationError::NotExcited { group: *g, reason })?;
                groups.push(*g);
            }
        }
        None => {
            for g in Group::DEFAULT {
                match excitation(g, rec, &smoothed, start) {
                    Ok(()) => groups.push(g),
                    Err(reason) => skipped.push((g, reason)),
                }
            }
        }
    }
    if groups.is_empty() {
        return Err(CalibrationError::Fit(format!(
            "the recording excites no group: {}",
            skipped
                .iter()
                .map(|(g, r)| format!("{}: {r}", g.name()))
                .collect::<Vec<_>>()
                .join("; ")
        )));
    }
    let parameters: Vec<Parameter> = groups.iter().flat_map(|g| g.parameters().iter().copied()).collect();
    let (ee, mut warnings) = estimate(&smoothed, start, &parameters);
    let mut base = start.clone();
    for p in &parameters {
        if let Some(v) = ee.get(p.name()) {
            p.set(&mut base, *v);
        }
    }
    let initial = InitialState::from_smoothed(&smoothed);
    let rows = initial.row..rec.len();
    let sigma_x = noise_level(rows.clone().map(|k| rec.dx[k][0]))
        .max(noise_level(rows.clone().map(|k| rec.dx[k][1])))
        .max(1e-8);
    let sigma_p = (0..3)
        .map(|i| noise_level(rows.clone().map(|k| rec.p[k][i])))
        .fold(0.0, f64::max)
        .max(1.0);
    let before = simulate(start, &options.sensors, options.flow_timing, rec, &initial)
        .map_err(|e| CalibrationError::Fit(format!("the simulation at the start values failed: {e}")))?;
    let from_equation_error = refine(rec, options, base, &parameters, initial, sigma_x, sigma_p)?;
    // Output error is not convex: should the start from equation error end well above the
    // noise (a local minimum), the start values themselves are tried, and the better kept.
    let (problem, theta, r, cost, iterations, mut simulations) = if (2.0 * from_equation_error.3
        / from_equation_error.2.len() as f64)
        .sqrt()
        > RESTART_ABOVE
    {
        let again = refine(rec, options, start.clone(), &parameters, initial, sigma_x, sigma_p)?;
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
    };
    let n = problem.unknowns();
    let fit_err = CalibrationError::Fit;
    // Covariance from the Jacobian at the optimum: s² (JᵀJ)⁻¹ with s² the weighted residual
    // variance (1 when the noise levels are right and the model fits).
    let j = jacobian(&problem, &theta, &r).map_err(fit_err)?;
    simulations += n;
    let a = j.transpose() * &j;
    let dof = (r.len().saturating_sub(n)).max(1) as f64;
    let s2 = 2.0 * cost / dof;
    let covariance = a
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(n, n, f64::NAN))
        * s2;
    let (calibrated, initial_final) = problem.at(&theta);
    let np = parameters.len();
    let estimates: Vec<ParameterEstimate> = parameters
        .iter()
        .enumerate()
        .map(|(q, p)| ParameterEstimate {
            parameter: *p,
            start: p.get(start),
            equation_error: ee.get(p.name()).copied(),
            value: p.get(&calibrated),
            std_error: problem.reference[q].abs() * covariance[(q, q)].max(0.0).sqrt(),
        })
        .collect();
    let correlations: Vec<Vec<f64>> = (0..np)
        .map(|a| {
            (0..np)
                .map(|b| covariance[(a, b)] / (covariance[(a, a)] * covariance[(b, b)]).sqrt())
                .collect()
        })
        .collect();
    for a in 0..np {
        for b in a + 1..np {
            let c = correlations[a][b];
            let loose = |q: usize| estimates[q].std_error > RELATIVE_ERROR_LIMIT * estimates[q].value.abs();
            if !c.is_finite() || (c.abs() > CORRELATION_LIMIT && (loose(a) || loose(b))) {
                warnings.push(format!(
                    "{} and {} are correlated {c:+.3}: this recording does not separate them (their standard errors say how far each is determined)",
                    parameters[a].name(),
                    parameters[b].name()
                ));
            }
        }
    }
    let after = simulate(&calibrated, &options.sensors, options.flow_timing, rec, &initial_final)
        .map_err(|e| CalibrationError::Fit(format!("the simulation at the calibrated values failed: {e}")))?;
    let fits = signal_fits(rec, &before, &after);
    Ok(Calibration {
        groups,
        skipped,
        estimates,
        correlations,
        warnings,
        initial_pressures: initial_final.p,
        fits,
        calibrated,
        before,
        after,
        iterations,
        simulations,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Weighted RMS residual above which the fit from the equation-error start is repeated from
/// the start values (1 at the noise level).
const RESTART_ABOVE: f64 = 1.5;

/// What one Levenberg–Marquardt run ends with: the problem, the internal coordinates, the
/// weighted residuals, the cost, iterations and simulations.
type Refined<'a> = (Problem<'a>, Vec<f64>, Vec<f64>, f64, usize, usize);

/// Levenberg–Marquardt from `base` (the parameters' values at θ = 0).
fn refine<'a>(
    rec: &'a Recording,
    options: &'a CalibrationOptions,
    base: PlantParameters,
    parameters: &[Parameter],
    initial: InitialState,
    sigma_x: f64,
    sigma_p: f64,
) -> Result<Refined<'a>, CalibrationError> {
    let reference: Vec<f64> = parameters.iter().map(|p| p.get(&base)).collect();
    let problem = Problem {
        rec,
        sensors: &options.sensors,
        timing: options.flow_timing,
        base,
        parameters: parameters.to_vec(),
        reference,
        initial,
        sigma_x,
        sigma_p,
    };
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
    for (i, name) in ["p_meas[1]", "p_meas[2]", "p_meas[3]"].into_iter().enumerate() {
        fits.push(fit(name, "Pa", &|s, k| s.p[k][i], &|k| rec.p[k][i]));
    }
    fits
}
