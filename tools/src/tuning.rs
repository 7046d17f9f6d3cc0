//! Tuning the controller's gains (docs/model.md §4.1; the paper chose its poles "through multiple rounds
//! of trial and error"): the docs/model.md §5 scenarios run natively (no FMI), their metrics, a
//! documented cost, and a particle-swarm search over one control law's gains.
//!
//! Used by `cargo xtask tune` and `cargo xtask compare`, by `examples/scenario_metrics.rs` and
//! by the tests, so every number the README quotes comes from this one runner.
//!
//! # Metrics (docs/model.md §5)
//! Outputs sampled every 1 ms; on the window `[0.5 s, end]`: the angle error `phi − phi_des`
//! pooled over both axes, the force error `F − F_des` pooled over the three muscles and the
//! friction ratio `RMS(tau_f_est − tau_f) / RMS(tau_f)`. Over the whole run: the pressure range.
//! From the start (S3: after its 0.1 s start-up, docs/model.md §5): the fraction of 1 ms samples with a
//! muscle slack or nearly so (`F < 5 N`, [`SLACK_MARGIN`]; `F < 0`: the characteristic asks for
//! a push). On the controller's own samples in the window: the fraction at the valve
//! limit (`|mdot| = mdot_max` for some muscle) and the chattering measure, the RMS of
//! `mdot_k − mdot_{k−1}` pooled over the three muscles.
//!
//! # Cost
//! For each case (scenario × controller model) `c`:
//! `J_c = e_rms / 2e-4 rad + 10 · (bar outside [1, 8] bar) + 100 · slack fraction
//!        + 10 · valve-limit fraction`,
//! so 1.0 is the S1 target on the angle alone, 0.1 bar outside the range, 1 % of the time with
//! a slack muscle or 10 % of the window at the valve limit each cost as much as that target.
//! A run that fails (the simulation stops, a value is not finite) costs [`FAILED_COST`]. The
//! cost is the mean of `J_c` over the cases. The noise seed is fixed (the S1 default), so the
//! cost is a deterministic function of the gains. With a chattering limit `r` (`cargo xtask
//! tune --chattering-limit r`) each case also pays `10 · max(0, χ − r·χ_0) / χ_0`, `χ` the
//! chattering measure and `χ_0` that of the paper's law (flatness, 225 and 1100 1/s) on the
//! same case: a budget for the valves' activity, which the angle error alone would spend.
//! With the stability check (`--stability-check`) the cost also adds, without counting it as a
//! case, `J_c` of clean S1 over 2 s on a frictionless plate: the angle error alone rewards
//! gains up to the edge of instability, and an undamped plate is where that edge shows.

use argmin::core::{CostFunction, Executor, PopulationState, State};
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use pneumatic_robot::control::controller::{ControlLaw, ControllerSettings};
use pneumatic_robot::control::trajectory::{TrajectoryMode, TrajectorySettings};
use pneumatic_robot::models::closed_loop::ClosedLoopModel;
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::PlantSetup;
use rand_core::{RngCore, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use rayon::prelude::*;

/// Start of the evaluation window of docs/model.md §5, s.
pub const WINDOW_START: f64 = 0.5;
/// After the start-up of S3 no muscle may go slack (docs/model.md §5), s; in S1 and S2 from the start.
pub const S3_START_UP: f64 = 0.1;
/// A muscle counts as (nearly) slack below this force, N: docs/model.md §5 asks for `F > 0`; the margin
/// of a fifth of the paper law's lowest force on S1 (24.9 N, in S1's start-up step) keeps the
/// tuned gains off the `F = 0` edge, where the search would otherwise settle (backstepping
/// did, at 0.01 N).
pub const SLACK_MARGIN: f64 = 5.0;
/// Output grid of the metrics, s.
pub const OUTPUT_INTERVAL: f64 = 1e-3;
/// The S1 target of the angle error RMS with noise and delay on (docs/model.md §5), rad: the unit of
/// the cost.
pub const ANGLE_TARGET: f64 = 2e-4;
/// Admissible pressure range (docs/model.md §5), Pa.
pub const PRESSURE_RANGE: (f64, f64) = (1e5, 8e5);
/// Cost weight per bar outside [`PRESSURE_RANGE`].
pub const PRESSURE_WEIGHT: f64 = 10.0;
/// Cost weight per unit fraction of 1 ms samples with a slack muscle (S3: after 0.1 s).
pub const SLACK_WEIGHT: f64 = 100.0;
/// Cost weight per unit fraction of the window's controller samples at the valve limit.
pub const VALVE_LIMIT_WEIGHT: f64 = 10.0;
/// Cost of a run that failed or produced non-finite values.
pub const FAILED_COST: f64 = 1e3;
/// The model error of the robustness cases: inertia and force coefficients +10 %.
pub const MODEL_ERROR: f64 = 1.1;

/// The reference scenarios of docs/model.md §5.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scenario {
    /// Sine, the closed-loop defaults, 5 s.
    S1,
    /// Waypoint moves, 4.5 s.
    S2,
    /// Start-up from empty muscles at `phi = 0`, 2 s.
    S3,
}

impl Scenario {
    pub fn name(self) -> &'static str {
        match self {
            Scenario::S1 => "S1",
            Scenario::S2 => "S2",
            Scenario::S3 => "S3",
        }
    }

    /// The scenario's full length, s.
    pub fn duration(self) -> f64 {
        match self {
            Scenario::S1 => 5.0,
            Scenario::S2 => 4.5,
            Scenario::S3 => 2.0,
        }
    }

    pub fn trajectory(self) -> TrajectorySettings {
        match self {
            Scenario::S1 => TrajectorySettings::default(),
            Scenario::S2 => TrajectorySettings {
                mode: TrajectoryMode::Waypoints,
                ..Default::default()
            },
            Scenario::S3 => TrajectorySettings {
                amplitude: [0.0; 2],
                ..Default::default()
            },
        }
    }

    /// From when no muscle may go slack (docs/model.md §5): S3 after its start-up, the others from the
    /// start.
    pub fn slack_free_after(self) -> f64 {
        match self {
            Scenario::S3 => S3_START_UP,
            _ => 0.0,
        }
    }

    pub fn setup(self) -> PlantSetup {
        match self {
            // The closed-loop FMU's defaults: one fixed step per controller sample.
            Scenario::S3 => PlantSetup {
                equilibrium_start: false,
                ..PlantSetup::closed_loop()
            },
            _ => PlantSetup::closed_loop(),
        }
    }
}

/// One closed-loop run: a scenario, its length, the sensors, the true plant and the
/// controller's model of it.
#[derive(Clone, Debug)]
pub struct Case {
    pub scenario: Scenario,
    pub stop_time: f64,
    pub sensors: SensorParameters,
    pub plant: PlantParameters,
    pub controller_model: PlantParameters,
}

impl Case {
    /// `scenario` over its full length with the nominal plant and model; `noise`: sensor noise
    /// and delay on (the defaults, seed 1) or both off (docs/model.md §5's "noise and delay off").
    pub fn nominal(scenario: Scenario, noise: bool) -> Self {
        Self {
            scenario,
            stop_time: scenario.duration(),
            sensors: sensors(noise),
            plant: PlantParameters::default(),
            controller_model: PlantParameters::default(),
        }
    }

    /// The same case with the controller's model off by [`MODEL_ERROR`] in inertia and force
    /// coefficients (as `ctrl.model.I1/I2` and `ctrl.model.muscle.a*/b*` at 1.1× their defaults).
    pub fn with_model_error(mut self) -> Self {
        self.controller_model = model_with_error(&self.controller_model, MODEL_ERROR);
        self
    }

    pub fn with_stop_time(mut self, stop_time: f64) -> Self {
        self.stop_time = stop_time;
        self
    }
}

/// The default sensors with noise and delay on, or both off.
pub fn sensors(noise: bool) -> SensorParameters {
    SensorParameters::noise_and_delay(noise)
}

/// `model` with the axis inertias `I1, I2` and the force coefficients `a_m, b_n` scaled by
/// `factor` (the robustness case of docs/model.md §4.1 and tests/python/test_closed_loop.py).
pub fn model_with_error(model: &PlantParameters, factor: f64) -> PlantParameters {
    let mut wrong = model.clone();
    for j in 0..2 {
        wrong.body.inertia[j] *= factor;
    }
    for k in 0..4 {
        wrong.force.a[k] *= factor;
        wrong.force.b[k] *= factor;
    }
    wrong
}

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
    /// Fraction of 1 ms samples with a muscle below [`SLACK_MARGIN`] (S3: after its 0.1 s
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

    /// The case cost `J_c` of the module documentation.
    pub fn cost(&self) -> f64 {
        if !self.is_finite() {
            return FAILED_COST;
        }
        let outside_bar = ((PRESSURE_RANGE.0 - self.p_min).max(0.0) + (self.p_max - PRESSURE_RANGE.1).max(0.0)) / 1e5;
        let cost = self.angle_rms / ANGLE_TARGET
            + PRESSURE_WEIGHT * outside_bar
            + SLACK_WEIGHT * self.slack_fraction
            + VALVE_LIMIT_WEIGHT * self.valve_limit_fraction;
        cost.min(FAILED_COST)
    }
}

/// Sums of squares and counts that become [`Metrics`].
#[derive(Default)]
struct Accumulator {
    angle: f64,
    angle_max: f64,
    force: f64,
    friction_error: f64,
    friction: f64,
    window_outputs: usize,
    slack_outputs: usize,
    late_outputs: usize,
    valve_samples: usize,
    mdot_change: f64,
    mdot_changes: usize,
    window_samples: usize,
    p_min: f64,
    p_max: f64,
    force_min: f64,
}

/// Runs `case` with the controller `settings` and measures it. `Err` when the simulation
/// cannot be set up or stops.
// Axis and muscle indices run over several parallel arrays at once.
#[allow(clippy::needless_range_loop)]
pub fn run_case(settings: &ControllerSettings, case: &Case) -> Result<Metrics, String> {
    if case.stop_time.is_nan() || case.stop_time <= WINDOW_START {
        return Err(format!(
            "the run must last longer than the window start {WINDOW_START} s, not {} s",
            case.stop_time
        ));
    }
    let mut sim = ClosedLoopSimulation::from_settings(
        (case.plant.clone(), case.sensors.clone(), case.scenario.setup()),
        (
            case.controller_model.clone(),
            settings.clone(),
            case.scenario.trajectory(),
        ),
        0.0,
    )?;
    let mdot_max = case.plant.valve.mdot_max;
    let mut acc = Accumulator {
        p_min: f64::INFINITY,
        p_max: f64::NEG_INFINITY,
        force_min: f64::INFINITY,
        ..Default::default()
    };
    let mut previous_mdot: Option<[f64; 3]> = None;
    let steps = (case.stop_time / OUTPUT_INTERVAL).round() as usize;
    for k in 1..=steps {
        let t = k as f64 * OUTPUT_INTERVAL;
        sim.advance(t, [0.0; 2], |t_sample, out| {
            if t_sample < WINDOW_START - 1e-12 {
                previous_mdot = Some(out.mdot);
                return;
            }
            acc.window_samples += 1;
            // The valve limit counts where the commanded flow is saturated at ±mdot_max.
            if out.mdot.iter().any(|m| m.abs() >= mdot_max * (1.0 - 1e-12)) {
                acc.valve_samples += 1;
            }
            if let Some(previous) = previous_mdot {
                for i in 0..3 {
                    acc.mdot_change += (out.mdot[i] - previous[i]).powi(2);
                }
                acc.mdot_changes += 1;
            }
            previous_mdot = Some(out.mdot);
        })?;
        let x = sim.plant.state;
        let outputs = sim.plant.model.outputs(&x, &sim.mdot);
        for i in 0..3 {
            acc.p_min = acc.p_min.min(x[4 + i]);
            acc.p_max = acc.p_max.max(x[4 + i]);
        }
        if t >= case.scenario.slack_free_after() - 1e-12 {
            acc.late_outputs += 1;
            acc.force_min = outputs.force.iter().fold(acc.force_min, |m, &f| m.min(f));
            if outputs.force.iter().any(|&f| f < SLACK_MARGIN) {
                acc.slack_outputs += 1;
            }
        }
        if t >= WINDOW_START - 1e-12 {
            let c = &sim.controller.last;
            // The desired angle at the output time, as the FMU's `phi_des` output (the last
            // sample's reference lags it by up to one period: 1.3e-4 rad on S1).
            let desired = sim.controller.desired_angles(t);
            for j in 0..2 {
                let error = x[j] - desired[j];
                acc.angle += error * error;
                acc.angle_max = acc.angle_max.max(error.abs());
                acc.friction_error += (c.tau_f_est[j] - outputs.friction_torque[j]).powi(2);
                acc.friction += outputs.friction_torque[j].powi(2);
            }
            for i in 0..3 {
                acc.force += (outputs.force[i] - c.f_des[i]).powi(2);
            }
            acc.window_outputs += 1;
        }
    }
    let n = acc.window_outputs.max(1) as f64;
    Ok(Metrics {
        angle_rms: (acc.angle / (2.0 * n)).sqrt(),
        angle_max: acc.angle_max,
        force_rms: (acc.force / (3.0 * n)).sqrt(),
        friction_ratio: (acc.friction_error / acc.friction).sqrt(),
        p_min: acc.p_min,
        p_max: acc.p_max,
        force_min: acc.force_min,
        slack_fraction: acc.slack_outputs as f64 / acc.late_outputs.max(1) as f64,
        valve_limit_fraction: acc.valve_samples as f64 / acc.window_samples.max(1) as f64,
        chattering: (acc.mdot_change / (3.0 * acc.mdot_changes.max(1) as f64)).sqrt(),
    })
}

/// The case cost of a run result: [`Metrics::cost`], or [`FAILED_COST`] for a failed run.
pub fn case_cost(result: &Result<Metrics, String>) -> f64 {
    match result {
        Ok(m) => m.cost(),
        Err(_) => FAILED_COST,
    }
}

/// Which cases the tuning cost averages over.
#[derive(Clone, Debug, PartialEq)]
pub struct CostOptions {
    /// Scenarios with noise and delay on: S1 (over `horizon`), S2 (full length) or both.
    pub scenarios: Vec<Scenario>,
    /// Also run every scenario with the controller's model off by +10 % (see [`Case::with_model_error`]).
    pub model_error: bool,
    /// Length of S1, s.
    pub horizon: f64,
    /// With `Some(r)`: penalise a chattering measure above `r` times that of the paper's law
    /// (flatness at 225 and 1100 1/s) on the same case (see [`CostCase::cost`]).
    pub chattering_limit: Option<f64>,
    /// Add the stability check: clean S1 over 2 s on a frictionless plate (no joint damping),
    /// whose `J_c` is added to the cost without counting as a case (a stable loop tracks it to
    /// about 1e-7 rad, so it costs next to nothing; a loop without margin diverges there).
    pub stability_check: bool,
}

impl Default for CostOptions {
    fn default() -> Self {
        Self {
            scenarios: vec![Scenario::S1],
            model_error: false,
            horizon: Scenario::S1.duration(),
            chattering_limit: None,
            stability_check: false,
        }
    }
}

impl CostOptions {
    /// The cases of the cost.
    pub fn cases(&self) -> Vec<Case> {
        let mut cases = Vec::new();
        for &scenario in &self.scenarios {
            let mut case = Case::nominal(scenario, true);
            if scenario == Scenario::S1 {
                case = case.with_stop_time(self.horizon);
            }
            if self.model_error {
                cases.push(case.clone().with_model_error());
            }
            cases.push(case);
        }
        cases
    }

    /// The cases with what the cost compares their chattering with: the paper's law on each
    /// case, run once here (in parallel) when a chattering limit is set.
    pub fn cost_cases(&self) -> Vec<CostCase> {
        let mut cases = self.cases();
        let counted = cases.len();
        if self.stability_check {
            let mut undamped = Case::nominal(Scenario::S1, false).with_stop_time(2.0);
            undamped.plant.friction.viscous = 0.0;
            undamped.plant.friction.coulomb = 0.0;
            cases.push(undamped);
        }
        cases
            .into_par_iter()
            .enumerate()
            .map(|(k, case)| {
                let counts = k < counted;
                let reference = self.chattering_limit.filter(|_| counts).map(|limit| {
                    let paper = run_case(&ControllerSettings::default(), &case).map_or(f64::NAN, |m| m.chattering);
                    (paper, limit)
                });
                CostCase {
                    case,
                    reference,
                    counts,
                }
            })
            .collect()
    }
}

/// Cost weight per unit of the paper law's chattering measure above the limit.
pub const CHATTERING_WEIGHT: f64 = 10.0;

/// A case of the cost and, with a chattering limit, the paper law's chattering measure on it
/// and the limit as a multiple of that.
#[derive(Clone, Debug)]
pub struct CostCase {
    pub case: Case,
    pub reference: Option<(f64, f64)>,
    /// Whether the case counts in the mean (the stability check does not).
    pub counts: bool,
}

/// The cost of `results` on `cases`: the sum of the case costs over the number of cases that
/// count.
pub fn total_cost(cases: &[CostCase], results: &[Result<Metrics, String>]) -> f64 {
    let counted = cases.iter().filter(|c| c.counts).count().max(1) as f64;
    cases.iter().zip(results).map(|(c, r)| c.cost(r)).sum::<f64>() / counted
}

impl CostCase {
    /// [`case_cost`], plus with a chattering limit `r` and the paper law's measure `χ_0`:
    /// `10 · max(0, χ − r·χ_0) / χ_0` (exceeding the limit by a tenth of `χ_0` costs as much
    /// as the S1 target).
    pub fn cost(&self, result: &Result<Metrics, String>) -> f64 {
        let base = case_cost(result);
        match (self.reference, result) {
            (Some((paper, limit)), Ok(m)) if base < FAILED_COST => {
                if !(paper.is_finite() && paper > 0.0) {
                    return FAILED_COST;
                }
                (base + CHATTERING_WEIGHT * (m.chattering - limit * paper).max(0.0) / paper).min(FAILED_COST)
            }
            _ => base,
        }
    }
}

/// One tunable gain: its FMI parameter name, where it lives in [`ControllerSettings`], and its
/// search bounds (its unit is the FMU's declaration of that parameter: [`Gain::unit`]).
#[derive(Clone, Copy)]
pub struct Gain {
    pub name: &'static str,
    pub lower: f64,
    pub upper: f64,
    pub get: fn(&ControllerSettings) -> f64,
    pub set: fn(&mut ControllerSettings, f64),
}

impl Gain {
    /// The unit the closed-loop FMU declares for this parameter ("" if it declares none).
    pub fn unit(&self) -> &'static str {
        ClosedLoopModel::declaration()
            .by_name(self.name)
            .and_then(|v| v.unit)
            .unwrap_or("")
    }
}

impl std::fmt::Debug for Gain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} in [{}, {}] {}", self.name, self.lower, self.upper, self.unit())
    }
}

/// The flatness law's gains (docs/model.md §4 steps 3 and 6). Bounds: a decade either side of the
/// paper's poles 225 and 1100 1/s, cut at what the 1e-4 s sample period allows
/// (`lambda · Ts` well below 1).
pub const FLATNESS_GAINS: [Gain; 2] = [
    Gain {
        name: "ctrl.lambda_phi",
        lower: 20.0,
        upper: 2000.0,
        get: |s| s.lambda_phi,
        set: |s, v| s.lambda_phi = v,
    },
    Gain {
        name: "ctrl.lambda_F",
        lower: 100.0,
        upper: 5000.0,
        get: |s| s.lambda_f,
        set: |s, v| s.lambda_f = v,
    },
];

/// The sliding-mode law's gains (docs/model.md §4.1, `ctrl.smc.*`). Inside the boundary layers the
/// laws are linear with the poles `c` and `k/Φ` (angle) and `k_F/Φ_F` (force), so the bounds
/// span the flatness law's range of poles; the layers' lower bounds lie above the noise the
/// surfaces carry (rate estimate noise of order 0.01 rad/s, force estimate noise of order
/// 0.05 N from the 500 Pa pressure noise), below which the `sat` would switch on noise and
/// the valves chatter.
pub const SLIDING_MODE_GAINS: [Gain; 5] = [
    Gain {
        name: "ctrl.smc.c",
        lower: 20.0,
        upper: 2000.0,
        get: |s| s.smc.c,
        set: |s, v| s.smc.c = v,
    },
    Gain {
        name: "ctrl.smc.k",
        lower: 10.0,
        upper: 1e5,
        get: |s| s.smc.k,
        set: |s, v| s.smc.k = v,
    },
    Gain {
        name: "ctrl.smc.boundary",
        lower: 0.05,
        upper: 50.0,
        get: |s| s.smc.boundary,
        set: |s, v| s.smc.boundary = v,
    },
    Gain {
        name: "ctrl.smc.k_F",
        lower: 100.0,
        upper: 1e6,
        get: |s| s.smc.k_f,
        set: |s, v| s.smc.k_f = v,
    },
    Gain {
        name: "ctrl.smc.boundary_F",
        lower: 0.1,
        upper: 50.0,
        get: |s| s.smc.boundary_f,
        set: |s, v| s.smc.boundary_f = v,
    },
];

/// The backstepping law's gains (docs/model.md §4.1, `ctrl.bs.*`): the range of the flatness law's
/// poles, which they generalise, with `k1 ≤ 1000 1/s` and `k2 ≤ 500 1/s`. The noisy S1 cost
/// keeps falling (slightly) towards larger `k1`, `k2`, but there the loop has no margin left:
/// searches with the bounds at 2000 1/s found (1558, 402, 1544) and (1000, 2000, 503) 1/s,
/// which hold the plate on S1 with the cost's +10 % model, yet let a frictionless plate (no
/// joint damping) diverge on clean S1 (0.08–0.12 rad, 8.7–9.4 bar), and (1000, 2000, 503) and
/// (1000, 1000, 1500) also S1 with +10 % inertia alone; (1000, 400, 1000) and (700, 400, 1500)
/// track both to 8e-8 and 1.15e-4 rad.
pub const BACKSTEPPING_GAINS: [Gain; 3] = [
    Gain {
        name: "ctrl.bs.k1",
        lower: 20.0,
        upper: 1000.0,
        get: |s| s.bs.k1,
        set: |s, v| s.bs.k1 = v,
    },
    Gain {
        name: "ctrl.bs.k2",
        lower: 20.0,
        upper: 500.0,
        get: |s| s.bs.k2,
        set: |s, v| s.bs.k2 = v,
    },
    Gain {
        name: "ctrl.bs.k3",
        lower: 100.0,
        upper: 5000.0,
        get: |s| s.bs.k3,
        set: |s, v| s.bs.k3 = v,
    },
];

/// The gains `cargo xtask tune --law <law>` searches over; the law codes of `ctrl.law`.
pub fn law_gains(law: i32) -> Result<&'static [Gain], String> {
    match ControlLaw::try_from(law)? {
        ControlLaw::Flatness => Ok(&FLATNESS_GAINS),
        ControlLaw::SlidingMode => Ok(&SLIDING_MODE_GAINS),
        ControlLaw::Backstepping => Ok(&BACKSTEPPING_GAINS),
    }
}

/// The names of the `ctrl.law` codes.
pub fn law_name(law: i32) -> &'static str {
    match law {
        0 => "flatness",
        1 => "sliding mode",
        2 => "backstepping",
        _ => "unknown law",
    }
}

/// `base` switched to `law` (`ctrl.law`) with `ctrl.model.full_dynamics = full_dynamics`.
pub fn configured(base: &ControllerSettings, law: i32, full_dynamics: bool) -> Result<ControllerSettings, String> {
    Ok(ControllerSettings {
        law: ControlLaw::try_from(law)?,
        full_dynamics,
        ..base.clone()
    })
}

/// The controller settings that run `law` (`ctrl.law`) with the paper's fixed inertia model.
pub fn settings_for_law(base: &ControllerSettings, law: i32) -> Result<ControllerSettings, String> {
    configured(base, law, false)
}

/// The evaluation of one set of gains: per case its result and cost, and the mean cost.
#[derive(Clone, Debug)]
pub struct Evaluation {
    pub cost: f64,
    pub cases: Vec<(Case, Result<Metrics, String>)>,
}

/// Runs every case with `settings` (the cases in parallel) and returns the cost.
pub fn evaluate(settings: &ControllerSettings, cases: &[CostCase]) -> Evaluation {
    let results: Vec<_> = cases.par_iter().map(|c| run_case(settings, &c.case)).collect();
    let cost = total_cost(cases, &results);
    Evaluation {
        cost,
        cases: cases.iter().map(|c| c.case.clone()).zip(results).collect(),
    }
}

/// `settings` with the gains set to `exp(position)` (the search runs in the logarithms).
pub fn settings_at(base: &ControllerSettings, gains: &[Gain], log_position: &[f64]) -> ControllerSettings {
    let mut settings = base.clone();
    for (gain, x) in gains.iter().zip(log_position) {
        (gain.set)(&mut settings, x.exp());
    }
    settings
}

/// The cost as argmin sees it: parameters are the logarithms of the gains.
struct TuningProblem<'a> {
    base: &'a ControllerSettings,
    gains: &'a [Gain],
    cases: &'a [CostCase],
    on_evaluation: &'a (dyn Fn() + Sync),
}

impl CostFunction for TuningProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, log_position: &Self::Param) -> Result<f64, argmin::core::Error> {
        let settings = settings_at(self.base, self.gains, log_position);
        // The cases of one candidate run one after the other: argmin's bulk_cost (the rayon
        // feature) already spreads the swarm's candidates over the cores.
        let results: Vec<_> = self.cases.iter().map(|c| run_case(&settings, &c.case)).collect();
        let cost = total_cost(self.cases, &results);
        (self.on_evaluation)();
        Ok(cost)
    }
}

/// Settings of the particle swarm.
#[derive(Clone, Debug, PartialEq)]
pub struct SwarmOptions {
    pub particles: usize,
    pub iterations: u64,
    /// Seed of the swarm's initial positions and its random pulls.
    pub seed: u64,
}

impl Default for SwarmOptions {
    fn default() -> Self {
        Self {
            particles: 12,
            iterations: 15,
            seed: 1,
        }
    }
}

impl SwarmOptions {
    /// Cost evaluations of a search: the initial swarm and one per particle and iteration.
    pub fn evaluations(&self) -> u64 {
        self.particles as u64 * (self.iterations + 1)
    }
}

/// The result of a search.
#[derive(Clone, Debug)]
pub struct Tuned {
    pub settings: ControllerSettings,
    pub cost: f64,
    pub start_cost: f64,
    pub evaluations: u64,
}

/// Searches `gains` of `start` for the least cost of `options` with argmin's particle swarm
/// in the logarithms of the gains within their bounds. The swarm's first particle sits at
/// `start` (clamped to the bounds), so the result is never worse than the starting point;
/// the others are spread uniformly (in the logarithms) from `swarm.seed`. `on_evaluation` is
/// called after each cost evaluation (a progress bar).
pub fn tune(
    start: &ControllerSettings,
    gains: &[Gain],
    options: &CostOptions,
    swarm: &SwarmOptions,
    on_evaluation: &(dyn Fn() + Sync),
) -> Result<Tuned, String> {
    if swarm.particles < 2 {
        return Err(format!("a swarm needs at least 2 particles, not {}", swarm.particles));
    }
    for g in gains {
        if !(g.lower > 0.0 && g.upper > g.lower) {
            return Err(format!("{g:?}: bounds must be positive and increasing"));
        }
    }
    let lower: Vec<f64> = gains.iter().map(|g| g.lower.ln()).collect();
    let upper: Vec<f64> = gains.iter().map(|g| g.upper.ln()).collect();
    let cases = options.cost_cases();
    let problem = TuningProblem {
        base: start,
        gains,
        cases: &cases,
        on_evaluation,
    };
    // Initial swarm: the starting point, then uniform draws in the box; velocities uniform
    // in ±1/4 of the box (SPSO 2011 draws them within the box's extent; a quarter keeps the
    // first moves local enough for a swarm this small).
    let mut rng = Pcg64::seed_from_u64(swarm.seed);
    let mut uniform = |a: f64, b: f64| a + (b - a) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let start_position: Vec<f64> = gains
        .iter()
        .zip(lower.iter().zip(&upper))
        .map(|(g, (&lo, &hi))| (g.get)(start).ln().clamp(lo, hi))
        .collect();
    let mut positions = vec![start_position];
    let mut velocities = Vec::new();
    for k in 0..swarm.particles {
        if k > 0 {
            positions.push(lower.iter().zip(&upper).map(|(&lo, &hi)| uniform(lo, hi)).collect());
        }
        velocities.push(
            lower
                .iter()
                .zip(&upper)
                .map(|(&lo, &hi)| uniform(-(hi - lo) / 4.0, (hi - lo) / 4.0))
                .collect::<Vec<f64>>(),
        );
    }
    let costs: Vec<f64> = positions
        .par_iter()
        .map(|p| problem.cost(p).unwrap_or(FAILED_COST))
        .collect();
    let start_cost = costs[0];
    let population: Vec<Particle<Vec<f64>, f64>> = positions
        .into_iter()
        .zip(velocities)
        .zip(costs)
        .map(|((p, v), c)| Particle::new(p, c, v))
        .collect();
    let solver = ParticleSwarm::new((lower, upper), swarm.particles)
        .with_rng_generator(Pcg64::seed_from_u64(swarm.seed.wrapping_add(1)));
    let result = Executor::new(problem, solver)
        .configure(|state: PopulationState<Particle<Vec<f64>, f64>, f64>| {
            state.population(population).max_iters(swarm.iterations)
        })
        .run()
        .map_err(|e| format!("particle swarm: {e}"))?;
    let state = result.state();
    let best = state.get_best_param().ok_or("particle swarm: no best particle")?;
    Ok(Tuned {
        settings: settings_at(start, gains, &best.position),
        cost: state.get_best_cost(),
        start_cost,
        evaluations: swarm.evaluations(),
    })
}

/// The Monte Carlo study of `examples/monte_carlo.py`, natively: S1 (noise on) `runs` times with
/// the plant's inertia (`I1..I3`), force coefficients `a_m`, `b_n` and friction (`b`, `tau_R`)
/// scaled by four independent factors `~ Normal(1, sigma)` (clipped at 0.05) and a distinct
/// noise seed per run, the controller keeping its nominal model. Runs in parallel; the results
/// are in run order.
pub fn monte_carlo(
    settings: &ControllerSettings,
    runs: usize,
    sigma: f64,
    seed: u64,
    stop_time: f64,
) -> Vec<Result<Metrics, String>> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let cases: Vec<Case> = (0..runs)
        .map(|k| {
            let mut scale = || {
                let z: f64 = StandardNormal.sample(&mut rng);
                (1.0 + sigma * z).max(0.05)
            };
            let (inertia, a, b, friction) = (scale(), scale(), scale(), scale());
            let mut plant = PlantParameters::default();
            plant.body.inertia = plant.body.inertia.map(|i| i * inertia);
            plant.force.a = plant.force.a.map(|c| c * a);
            plant.force.b = plant.force.b.map(|c| c * b);
            plant.friction.viscous *= friction;
            plant.friction.coulomb *= friction;
            let mut case = Case::nominal(Scenario::S1, true).with_stop_time(stop_time);
            case.plant = plant;
            // Distinct seeds: the run index in the high bits, a draw in the low ones.
            case.sensors.seed = ((k as u64) << 32) | (rng.next_u64() & 0xffff_ffff);
            case
        })
        .collect();
    cases.par_iter().map(|case| run_case(settings, case)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clean_metrics() -> Metrics {
        Metrics {
            angle_rms: 2e-4,
            angle_max: 5e-4,
            force_rms: 0.1,
            friction_ratio: 0.08,
            p_min: 3e5,
            p_max: 5e5,
            force_min: 40.0,
            slack_fraction: 0.0,
            valve_limit_fraction: 0.0,
            chattering: 1e-3,
        }
    }

    #[test]
    fn the_cost_adds_the_documented_penalties() {
        // On the S1 target alone the cost is 1.
        assert!((clean_metrics().cost() - 1.0).abs() < 1e-12);
        // 0.1 bar above 8 bar, 1 % of the time slack, 10 % at the valve limit: each as much as
        // the target, so 1 + 1 + 1 + 1.
        let m = Metrics {
            p_max: 8.1e5,
            slack_fraction: 0.01,
            valve_limit_fraction: 0.1,
            ..clean_metrics()
        };
        assert!((m.cost() - 4.0).abs() < 1e-9, "{}", m.cost());
        // 0.1 bar below 1 bar costs the same as above 8.
        let low = Metrics {
            p_min: 0.9e5,
            ..clean_metrics()
        };
        assert!((low.cost() - 2.0).abs() < 1e-9, "{}", low.cost());
        // A non-finite metric is a failed run.
        let broken = Metrics {
            angle_rms: f64::NAN,
            ..clean_metrics()
        };
        assert_eq!(broken.cost(), FAILED_COST);
        assert_eq!(case_cost(&Err("stopped".into())), FAILED_COST);
    }

    #[test]
    fn the_chattering_limit_charges_ten_per_paper_measure_above_it() {
        let case = CostCase {
            case: Case::nominal(Scenario::S1, true),
            reference: Some((1e-3, 1.15)),
            counts: true,
        };
        // 1.3 times the paper's measure against a limit of 1.15: 10 · 0.15 on top of the 1.0.
        let over = Ok(Metrics {
            chattering: 1.3e-3,
            ..clean_metrics()
        });
        assert!((case.cost(&over) - 2.5).abs() < 1e-9, "{}", case.cost(&over));
        // Below the limit nothing is added.
        let under = Ok(Metrics {
            chattering: 1.1e-3,
            ..clean_metrics()
        });
        assert!((case.cost(&under) - 1.0).abs() < 1e-12);
        // A check case adds its cost without counting in the mean: (1 + 1 + 0.5) / 2.
        let check = CostCase {
            counts: false,
            reference: None,
            ..case.clone()
        };
        let plain = CostCase {
            reference: None,
            ..case.clone()
        };
        let half = Ok(Metrics {
            angle_rms: 1e-4,
            ..clean_metrics()
        });
        let total = total_cost(&[plain.clone(), plain, check], &[under.clone(), under, half]);
        assert!((total - 1.25).abs() < 1e-9, "{total}");
    }
}
