//! `PneumaticRobotController`: the paper's controller and Kalman observer for someone else's
//! plant (docs/model.md §2, §4). Inputs are the measured sensor signals and the external reference;
//! a communication step runs the controller samples of the grid `k·ctrl.Ts` that fall in it, on
//! the inputs held from the step's start, so with a communication step of `ctrl.Ts` it is
//! exactly the sampled controller, and any other step (a master's own period, the remainder of
//! a sum of steps) is legal too.

use super::parameters::{controller_model_parameters, real, Access, DeclaredParameters, ParamSpec};
use crate::control::controller::{ControlLaw, Controller, ControllerOutputs, ControllerSettings, Measurements};
use crate::control::trajectory::{TrajectoryMode, TrajectorySettings};
use crate::declaration::variables::{DeclarationBuilder, ModelDeclaration, ModelInfo, ValueReference, Values};
use crate::fmi::model::{EventUpdate, FmuModel, ModelError, ModelLog};
use crate::numerics::sample_grid::SampleGrid;
use crate::physics::PlantParameters;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

static CONTROLLER_PARAMETERS: &[ParamSpec<ControllerSettings>] = &[
    real!(
        "Ts",
        "s",
        "Controller sample period: the controller samples at k*Ts; a communication step runs the samples that fall in it",
        |c| c.ts
    ),
    real!(
        "lambda_phi",
        "1/s",
        "Double pole of the angle error dynamics (eq. 43: a0 = lambda^2, a1 = 2 lambda)",
        tunable,
        |c| c.lambda_phi
    ),
    real!(
        "lambda_F",
        "1/s",
        "Pole of the muscle force error dynamics (eq. 37: a0F)",
        tunable,
        |c| c.lambda_f
    ),
    real!(
        "F_mean",
        "N",
        "Mean muscle force of the force allocation (eqs. 27-30)",
        tunable,
        |c| c.f_mean
    ),
    real!(
        "F_min",
        "N",
        "Lowest admissible mean force (paper 5.1): F_mean is raised to it",
        tunable,
        |c| c.f_min
    ),
    real!(
        "F_floor",
        "N",
        "Lowest force any single muscle is asked for; the mean force is raised while needed",
        tunable,
        |c| c.f_floor
    ),
    ParamSpec {
        name: "kf.enabled",
        unit: "",
        description: "Use the Kalman filter (false: phi_IK with a filtered derivative, no friction compensation)",
        tunable: false,
        access: Access::Boolean(|c| &mut c.kf_enabled),
    },
    real!(
        "kf.q[1]",
        "rad2/s",
        "Kalman filter: continuous process-noise intensity of the angle",
        |c| c.kf_q[0]
    ),
    real!(
        "kf.q[2]",
        "rad2/s3",
        "Kalman filter: continuous process-noise intensity of the angular velocity",
        |c| c.kf_q[1]
    ),
    real!(
        "kf.q[3]",
        "N2.m2/s",
        "Kalman filter: intensity of the friction torque's random walk",
        |c| c.kf_q[2]
    ),
    real!(
        "kf.r",
        "rad2",
        "Kalman filter: variance of the angle measurement (sigma_X / 0.035 m)^2",
        |c| c.kf_r
    ),
    real!(
        "kf.P0[1]",
        "rad2",
        "Kalman filter: initial variance of the angle",
        |c| c.kf_p0[0]
    ),
    real!(
        "kf.P0[2]",
        "rad2/s2",
        "Kalman filter: initial variance of the angular velocity",
        |c| c.kf_p0[1]
    ),
    real!(
        "kf.P0[3]",
        "N2.m2",
        "Kalman filter: initial variance of the friction torque",
        |c| c.kf_p0[2]
    ),
    real!(
        "kf.off_tau",
        "s",
        "Time constant of the rate filter used when the Kalman filter is off",
        |c| c.kf_off_tau
    ),
    ParamSpec {
        name: "law",
        unit: "",
        description: "Control law: 0 = the paper's flatness-based cascade, 1 = sliding mode with boundary layers (ctrl.smc.*), 2 = backstepping through the actuator dynamics (ctrl.bs.*)",
        tunable: false,
        access: Access::Integer {
            get: |c| c.law as i32,
            // The declared range refuses other codes when they are set.
            set: |c, v| c.law = ControlLaw::try_from(v).unwrap_or_default(),
            range: (0, 2),
        },
    },
    ParamSpec {
        name: "model.full_dynamics",
        unit: "",
        description: "Angle laws and Kalman filter with the controller model's pose-dependent mass matrix, Coriolis and gravity terms (I1, I2, I3) instead of J = diag(I1, I2)",
        tunable: false,
        access: Access::Boolean(|c| &mut c.full_dynamics),
    },
    real!(
        "smc.c",
        "1/s",
        "Sliding mode: slope c of the angle surface s = (omega - phi_d') + c (phi - phi_d)",
        tunable,
        |c| c.smc.c
    ),
    real!(
        "smc.k",
        "rad/s2",
        "Sliding mode: switching gain k of the angle loop, v = phi_d'' - c (omega - phi_d') - k sat(s / boundary)",
        tunable,
        |c| c.smc.k
    ),
    real!(
        "smc.boundary",
        "rad/s",
        "Sliding mode: boundary layer of the angle surface (0: the discontinuous sign)",
        tunable,
        |c| c.smc.boundary
    ),
    real!(
        "smc.k_F",
        "N/s",
        "Sliding mode: switching gain of the force loop, v_F = F_des' - k_F sat((F_est - F_des) / boundary_F)",
        tunable,
        |c| c.smc.k_f
    ),
    real!(
        "smc.boundary_F",
        "N",
        "Sliding mode: boundary layer of the force surface (0: the discontinuous sign)",
        tunable,
        |c| c.smc.boundary_f
    ),
    real!(
        "bs.k1",
        "1/s",
        "Backstepping: gain of the angle error (virtual rate phi_d' - k1 (phi - phi_d))",
        tunable,
        |c| c.bs.k1
    ),
    real!(
        "bs.k2",
        "1/s",
        "Backstepping: gain of the rate error against the virtual rate",
        tunable,
        |c| c.bs.k2
    ),
    real!(
        "bs.k3",
        "1/s",
        "Backstepping: gain of the torque (muscle force) error against the virtual torque",
        tunable,
        |c| c.bs.k3
    ),
];

macro_rules! waypoint {
    ($k:literal, $axis:literal, $name:literal, $desc:literal) => {
        real!($name, "rad", $desc, |t| t.waypoints[$k][$axis])
    };
}

static TRAJECTORY_PARAMETERS: &[ParamSpec<TrajectorySettings>] = &[
    ParamSpec {
        name: "traj.mode",
        unit: "",
        description: "Trajectory: 0 = external phi_ref through the prefilter, 1 = sine, 2 = multi-sine, 3 = polynomial moves through the waypoints",
        tunable: false,
        access: Access::Integer {
            get: |t| t.mode as i32,
            set: |t, v| t.mode = TrajectoryMode::from_code(v).unwrap_or(TrajectoryMode::Sine),
            range: (0, 3),
        },
    },
    real!("traj.prefilter_pole", "1/s", "Pole of the third-order critically damped prefilter of the external reference", |t| t.prefilter_pole),
    real!("traj.amplitude[1]", "rad", "Sine: amplitude of phi1_d = A sin(2 pi f t + phase) + offset", tunable, |t| t.amplitude[0]),
    real!("traj.amplitude[2]", "rad", "Sine: amplitude of phi2_d", tunable, |t| t.amplitude[1]),
    real!("traj.frequency[1]", "Hz", "Sine: frequency of phi1_d", tunable, |t| t.frequency[0]),
    real!("traj.frequency[2]", "Hz", "Sine: frequency of phi2_d", tunable, |t| t.frequency[1]),
    real!("traj.phase[1]", "rad", "Sine: phase of phi1_d", tunable, |t| t.phase[0]),
    real!("traj.phase[2]", "rad", "Sine: phase of phi2_d (pi/2: a cosine, scenario S1)", tunable, |t| t.phase[1]),
    real!("traj.offset[1]", "rad", "Sine and multi-sine: offset of phi1_d", tunable, |t| t.offset[0]),
    real!("traj.offset[2]", "rad", "Sine and multi-sine: offset of phi2_d", tunable, |t| t.offset[1]),
    real!("traj.ms1.A[1]", "rad", "Multi-sine, axis 1: amplitude of component 1", tunable, |t| t.ms_amplitude[0][0]),
    real!("traj.ms1.A[2]", "rad", "Multi-sine, axis 1: amplitude of component 2", tunable, |t| t.ms_amplitude[0][1]),
    real!("traj.ms1.A[3]", "rad", "Multi-sine, axis 1: amplitude of component 3", tunable, |t| t.ms_amplitude[0][2]),
    real!("traj.ms1.f[1]", "Hz", "Multi-sine, axis 1: frequency of component 1", tunable, |t| t.ms_frequency[0][0]),
    real!("traj.ms1.f[2]", "Hz", "Multi-sine, axis 1: frequency of component 2", tunable, |t| t.ms_frequency[0][1]),
    real!("traj.ms1.f[3]", "Hz", "Multi-sine, axis 1: frequency of component 3", tunable, |t| t.ms_frequency[0][2]),
    real!("traj.ms2.A[1]", "rad", "Multi-sine, axis 2: amplitude of component 1", tunable, |t| t.ms_amplitude[1][0]),
    real!("traj.ms2.A[2]", "rad", "Multi-sine, axis 2: amplitude of component 2", tunable, |t| t.ms_amplitude[1][1]),
    real!("traj.ms2.A[3]", "rad", "Multi-sine, axis 2: amplitude of component 3", tunable, |t| t.ms_amplitude[1][2]),
    real!("traj.ms2.f[1]", "Hz", "Multi-sine, axis 2: frequency of component 1", tunable, |t| t.ms_frequency[1][0]),
    real!("traj.ms2.f[2]", "Hz", "Multi-sine, axis 2: frequency of component 2", tunable, |t| t.ms_frequency[1][1]),
    real!("traj.ms2.f[3]", "Hz", "Multi-sine, axis 2: frequency of component 3", tunable, |t| t.ms_frequency[1][2]),
    ParamSpec {
        name: "traj.wp.count",
        unit: "",
        description: "Waypoints: how many of wp.phi1/phi2[1..8] are visited (0..8), in order, then held",
        tunable: false,
        access: Access::Integer {
            get: |t| t.waypoint_count as i32,
            set: |t, v| t.waypoint_count = v.clamp(0, 8) as usize,
            range: (0, 8),
        },
    },
    real!("traj.wp.start", "s", "Waypoints: time of the first move (the plate holds its start angles before)", |t| t.waypoint_start),
    real!("traj.wp.move_time", "s", "Waypoints: duration of each 7th-order polynomial move", |t| t.move_time),
    real!("traj.wp.hold_time", "s", "Waypoints: hold after each move", |t| t.hold_time),
    waypoint!(0, 0, "traj.wp.phi1[1]", "Waypoint 1: phi1"),
    waypoint!(1, 0, "traj.wp.phi1[2]", "Waypoint 2: phi1"),
    waypoint!(2, 0, "traj.wp.phi1[3]", "Waypoint 3: phi1"),
    waypoint!(3, 0, "traj.wp.phi1[4]", "Waypoint 4: phi1"),
    waypoint!(4, 0, "traj.wp.phi1[5]", "Waypoint 5: phi1"),
    waypoint!(5, 0, "traj.wp.phi1[6]", "Waypoint 6: phi1"),
    waypoint!(6, 0, "traj.wp.phi1[7]", "Waypoint 7: phi1"),
    waypoint!(7, 0, "traj.wp.phi1[8]", "Waypoint 8: phi1"),
    waypoint!(0, 1, "traj.wp.phi2[1]", "Waypoint 1: phi2"),
    waypoint!(1, 1, "traj.wp.phi2[2]", "Waypoint 2: phi2"),
    waypoint!(2, 1, "traj.wp.phi2[3]", "Waypoint 3: phi2"),
    waypoint!(3, 1, "traj.wp.phi2[4]", "Waypoint 4: phi2"),
    waypoint!(4, 1, "traj.wp.phi2[5]", "Waypoint 5: phi2"),
    waypoint!(5, 1, "traj.wp.phi2[6]", "Waypoint 6: phi2"),
    waypoint!(6, 1, "traj.wp.phi2[7]", "Waypoint 7: phi2"),
    waypoint!(7, 1, "traj.wp.phi2[8]", "Waypoint 8: phi2"),
    real!("traj.phi_limit", "rad", "References beyond +-phi_limit are clamped (with a warning)", |t| t.phi_limit),
];

/// Value references of the controller's outputs and parameters.
pub struct ControllerVariables {
    pub mdot: [ValueReference; 3],
    pub phi_ik: [ValueReference; 2],
    pub phi_est: [ValueReference; 2],
    pub omega_est: [ValueReference; 2],
    pub tau_f_est: [ValueReference; 2],
    pub phi_des: [ValueReference; 2],
    pub f_des: [ValueReference; 3],
    pub f_est: [ValueReference; 3],
    pub settings: DeclaredParameters<ControllerSettings>,
    pub trajectory: DeclaredParameters<TrajectorySettings>,
    pub model: DeclaredParameters<PlantParameters>,
}

/// Declares the controller's outputs and `ctrl.*`, `ctrl.model.*` parameters. `mdot` are the
/// flow outputs if another part already declared them (the closed loop).
pub fn declare_controller(b: &mut DeclarationBuilder, mdot: Option<[ValueReference; 3]>) -> ControllerVariables {
    let mdot = mdot.unwrap_or_else(|| {
        b.real_outputs::<3>("mdot", "kg/s", "Mass flow into muscle {i} commanded by the controller (eq. 36), held between samples, saturated at ctrl.model.valve.mdot_max")
    });
    let phi_ik = b.real_outputs::<2>(
        "phi_IK",
        "rad",
        "Angle phi{i} from the measured sensor lengths by inverse kinematics",
    );
    let phi_est = b.real_outputs::<2>("phi_est", "rad", "Kalman filter estimate of the angle phi{i}");
    let omega_est = b.real_outputs::<2>(
        "omega_est",
        "rad/s",
        "Kalman filter estimate of the angular velocity of axis {i}",
    );
    let tau_f_est = b.real_outputs::<2>(
        "tau_f_est",
        "N.m",
        "Kalman filter estimate of the friction torque on axis {i}",
    );
    let phi_des = b.real_outputs::<2>(
        "phi_des",
        "rad",
        "Desired angle phi{i} at the output time (trajectory after clamping)",
    );
    let f_des = b.real_outputs::<3>("F_des", "N", "Desired force of muscle {i} from the force allocation");
    let f_est = b.real_outputs::<3>(
        "F_est",
        "N",
        "Force of muscle {i} estimated from its measured pressure and the contraction at phi_IK",
    );
    let settings = DeclaredParameters::declare(b, "ctrl.", CONTROLLER_PARAMETERS, &ControllerSettings::default());
    let trajectory = DeclaredParameters::declare(b, "ctrl.", TRAJECTORY_PARAMETERS, &TrajectorySettings::default());
    let model = DeclaredParameters::declare(
        b,
        "ctrl.model.",
        controller_model_parameters(),
        &PlantParameters::default(),
    );
    settings.declare_ranges(b);
    model.declare_ranges(b);
    trajectory.declare_ranges(b);
    ControllerVariables {
        mdot,
        phi_ik,
        phi_est,
        omega_est,
        tau_f_est,
        phi_des,
        f_des,
        f_est,
        settings,
        trajectory,
        model,
    }
}

impl ControllerVariables {
    pub fn read(&self, values: &Values) -> (PlantParameters, ControllerSettings, TrajectorySettings) {
        let mut model = PlantParameters::default();
        self.model.read_into(values, &mut model);
        let mut settings = ControllerSettings::default();
        self.settings.read_into(values, &mut settings);
        let mut trajectory = TrajectorySettings::default();
        self.trajectory.read_into(values, &mut trajectory);
        (model, settings, trajectory)
    }

    /// Writes the outputs of the last sample `o`, and the desired angles at the output time
    /// `phi_des` (the trajectory at that instant, not held from the last sample).
    pub fn write(&self, values: &mut Values, o: &ControllerOutputs, phi_des: [f64; 2]) {
        values.set_reals(&self.mdot, &o.mdot);
        values.set_reals(&self.phi_ik, &o.phi_ik);
        values.set_reals(&self.phi_est, &o.phi_est);
        values.set_reals(&self.omega_est, &o.omega_est);
        values.set_reals(&self.tau_f_est, &o.tau_f_est);
        values.set_reals(&self.phi_des, &phi_des);
        values.set_reals(&self.f_des, &o.f_des);
        values.set_reals(&self.f_est, &o.f_est);
    }
}

/// Remembers which conditions were reported, so the log gets one message when a condition
/// starts and one when it ends, not one per sample.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ConditionLog {
    floor: bool,
    ik: bool,
    clamp: bool,
}

impl ConditionLog {
    pub fn report(&mut self, t: f64, o: &ControllerOutputs, log: &mut dyn ModelLog) {
        if o.floor_active != self.floor {
            self.floor = o.floor_active;
            let what = if o.floor_active {
                "active: the mean force is raised so no muscle drops below ctrl.F_floor"
            } else {
                "inactive again"
            };
            log.event(&format!("t = {t:.4} s: force floor {what}"));
        }
        if o.ik_failed != self.ik {
            self.ik = o.ik_failed;
            if o.ik_failed {
                log.warning(&format!("t = {t:.4} s: inverse kinematics failed (no convergence in 8 iterations or outside |phi| <= phi_stop); keeping the previous angle"));
            }
        }
        if o.reference_clamped != self.clamp {
            self.clamp = o.reference_clamped;
            if o.reference_clamped {
                log.warning(&format!(
                    "t = {t:.4} s: the reference lies outside +-ctrl.traj.phi_limit and is clamped"
                ));
            }
        }
    }
}

/// Most controller samples one `fmi2DoStep` runs (1e7: 1000 s at the default 0.1 ms), so that
/// no single call can run for hours.
pub const MAX_SAMPLES_PER_STEP: f64 = 1e7;

/// The controller FMU's inputs.
pub struct ControllerInputs {
    pub dx_meas: [ValueReference; 2],
    pub p_meas: [ValueReference; 3],
    pub phi_ref: [ValueReference; 2],
}

/// Declares the external reference input `phi_ref[1..2]`.
pub fn declare_reference_input(b: &mut DeclarationBuilder) -> [ValueReference; 2] {
    b.real_inputs::<2>(
        "phi_ref",
        0.0,
        "rad",
        "External angle reference phi{i}, used when ctrl.traj.mode = 0 (smoothed by the prefilter)",
    )
}

struct ControllerFmuVariables {
    time: ValueReference,
    inputs: ControllerInputs,
    ctrl: ControllerVariables,
}

fn controller_declaration() -> &'static (ModelDeclaration, ControllerFmuVariables) {
    static DECLARATION: OnceLock<(ModelDeclaration, ControllerFmuVariables)> = OnceLock::new();
    DECLARATION.get_or_init(|| {
        let mut b = DeclarationBuilder::new(&super::units::UNITS);
        let time = b.time();
        let dx_meas = [
            b.real_input("dX10_meas", 0.0, "m", "Measured length change of potentiometer X10 from its length at phi = 0"),
            b.real_input("dX11_meas", 0.0, "m", "Measured length change of potentiometer X11 from its length at phi = 0"),
        ];
        let p_meas = b.real_inputs::<3>("p_meas", 1e5, "Pa", "Measured absolute pressure of muscle {i}");
        let phi_ref = declare_reference_input(&mut b);
        let ctrl = declare_controller(&mut b, None);
        let info = ModelInfo {
            model_identifier: "PneumaticRobotController",
            model_name: "PneumaticRobotController",
            description: "Flatness-based cascade controller (or sliding mode or backstepping, ctrl.law) with Kalman friction observer for the pneumatic robot hand axis: inputs the measured sensor lengths and pressures, outputs the muscle mass flows",
            stop_time: 5.0,
            // A master that takes the default step then runs one sample per step, as designed
            // (docs/model.md §7): the step is the default of ctrl.Ts itself, not a copy of its value.
            step_size: ControllerSettings::default().ts,
            tolerance: 1e-6,
            provides_directional_derivative: false,
        };
        (b.finish(info), ControllerFmuVariables { time, inputs: ControllerInputs { dx_meas, p_meas, phi_ref }, ctrl })
    })
}

fn measurements(values: &Values, inputs: &ControllerInputs) -> Measurements {
    Measurements {
        dx: values.reals(&inputs.dx_meas),
        p: values.reals(&inputs.p_meas),
        phi_ref: values.reals(&inputs.phi_ref),
    }
}

/// The controller FMU's model.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ControllerModel {
    controller: Controller,
    conditions: ConditionLog,
    time: f64,
    /// Model Exchange: index k of the next sample at `k·ctrl.Ts` (a time event).
    next_sample: u64,
}

impl FmuModel for ControllerModel {
    fn declaration() -> &'static ModelDeclaration {
        &controller_declaration().0
    }

    fn initialize(values: &mut Values, start_time: f64, _log: &mut dyn ModelLog) -> Result<Self, ModelError> {
        let v = &controller_declaration().1;
        let (model, settings, trajectory) = v.ctrl.read(values);
        let first = measurements(values, &v.inputs);
        let mut controller =
            Controller::new(model, settings, trajectory, &first).map_err(ModelError::InvalidParameters)?;
        // The outputs at the start show what the first sample will command from the current
        // inputs (computed on a copy: the sample itself runs in the first step that holds it),
        // and stay so until that sample runs (a step with no sample in it changes no output).
        controller.last = controller.clone().sample(start_time, &first);
        v.ctrl
            .write(values, &controller.last, controller.desired_angles(start_time));
        values.set_real(v.time, start_time);
        Ok(Self {
            next_sample: SampleGrid::new(controller.settings.ts).first_at_or_after(start_time),
            controller,
            conditions: ConditionLog::default(),
            time: start_time,
        })
    }

    /// Any communication step is legal: the samples of the grid `k·ctrl.Ts` in `[t, t + h)`
    /// run, in order, on the inputs held from the step's start (a grid point within rounding of
    /// `t + h` belongs to the next step, as in the closed loop and in Model Exchange); a step
    /// with no sample in it changes nothing but the time (and `phi_des`, the trajectory at the
    /// output time).
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, log: &mut dyn ModelLog) -> Result<(), ModelError> {
        let v = &controller_declaration().1;
        let ts = self.controller.settings.ts;
        let grid = SampleGrid::new(ts);
        let end = t + h;
        let first_after_step = grid.first_at_or_after(end);
        let samples = first_after_step.saturating_sub(self.next_sample);
        if samples as f64 > MAX_SAMPLES_PER_STEP {
            return Err(ModelError::UnsupportedStep(format!(
                "the communication step {h} s holds {samples:e} samples of ctrl.Ts = {ts} s, more than {MAX_SAMPLES_PER_STEP:e} per call"
            )));
        }
        let m = measurements(values, &v.inputs);
        while self.next_sample < first_after_step {
            let t_k = grid.time(self.next_sample);
            let out = self.controller.sample(t_k, &m);
            self.conditions.report(t_k, &out, log);
            self.next_sample += 1;
        }
        self.time = end;
        v.ctrl
            .write(values, &self.controller.last, self.controller.desired_angles(self.time));
        values.set_real(v.time, self.time);
        Ok(())
    }

    fn inputs_changed(&mut self, _values: &mut Values) {
        // Outputs are those of the last sample, held until the next one: no direct feedthrough.
    }

    fn tunable_parameters_changed(&mut self, values: &mut Values, _log: &mut dyn ModelLog) -> Result<(), ModelError> {
        let v = &controller_declaration().1;
        let (model, settings, trajectory) = v.ctrl.read(values);
        self.controller
            .retune(model, settings, trajectory)
            .map_err(ModelError::InvalidParameters)
    }

    fn continuous_states(&self) -> &[f64] {
        &[]
    }

    fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    fn set_continuous_states(&mut self, _x: &[f64]) {}

    fn derivatives(&mut self, _values: &Values, _dx: &mut [f64]) {}

    fn event_indicators(&mut self, _values: &Values, _z: &mut [f64]) {}

    /// Every sample due at the current time runs on the inputs as they are now (docs/model.md §9: a
    /// time event at each `k·ctrl.Ts`).
    fn update_discrete_states(
        &mut self,
        values: &mut Values,
        log: &mut dyn ModelLog,
    ) -> Result<EventUpdate, ModelError> {
        let v = &controller_declaration().1;
        let grid = SampleGrid::new(self.controller.settings.ts);
        let m = measurements(values, &v.inputs);
        while !grid.before(self.time, grid.time(self.next_sample)) {
            let t_k = grid.time(self.next_sample);
            let out = self.controller.sample(t_k, &m);
            self.conditions.report(t_k, &out, log);
            self.next_sample += 1;
        }
        self.update_outputs(values);
        // No continuous states: nothing for a solver to restart.
        Ok(EventUpdate {
            next_event_time: Some(grid.time(self.next_sample)),
            dynamics_changed: false,
        })
    }

    fn update_outputs(&mut self, values: &mut Values) {
        let v = &controller_declaration().1;
        v.ctrl
            .write(values, &self.controller.last, self.controller.desired_angles(self.time));
        values.set_real(v.time, self.time);
    }
}
