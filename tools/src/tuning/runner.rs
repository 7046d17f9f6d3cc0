//! The closed-loop runner: the reference scenarios of docs/model.md §5, the cases (scenario, sensors,
//! plant, the controller's model) and one run measured.

use super::metrics::{Accumulator, Metrics};
use pneumatic_robot::control::controller::ControllerSettings;
use pneumatic_robot::control::trajectory::{TrajectoryMode, TrajectorySettings};
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::PlantSetup;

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
    let mut acc = Accumulator::new();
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
    Ok(acc.metrics())
}
