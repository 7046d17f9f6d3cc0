//! `PneumaticRobotPlant`: inputs the three muscle mass flows, outputs the plate's motion, the
//! muscles' forces and pressures, and the sensor signals (docs/model.md §2, §3).

use super::parameters::{real, Access, DeclaredParameters, ParamSpec, PHYSICAL_PARAMETERS};
use crate::declaration::variables::{DeclarationBuilder, ModelDeclaration, ModelInfo, ValueReference, Values};
use crate::fmi::model::{EventUpdate, FmuModel, ModelError, ModelLog};
use crate::physics::plant::STATE_DIM;
use crate::physics::sensors::SensorParameters;
use crate::physics::switches::{switching_functions, SWITCH_COUNT};
use crate::physics::tangent::{PlantTangent, DERIVATIVE_DEPENDS_ON_INPUT, DERIVATIVE_DEPENDS_ON_STATE};
use crate::physics::PlantParameters;
use crate::simulation::plant::{PlantSetup, PlantSimulation, STATE_NOMINAL};
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

static SENSOR_PARAMETERS: &[ParamSpec<SensorParameters>] = &[
    real!(
        "noise.sigma_X",
        "m",
        "Standard deviation of the white Gaussian potentiometer noise",
        |s| s.sigma_x
    ),
    real!(
        "noise.sigma_p",
        "Pa",
        "Standard deviation of the white Gaussian pressure-sensor noise",
        |s| s.sigma_p
    ),
    ParamSpec {
        name: "noise.seed",
        unit: "",
        description: "Seed of the sensor-noise generator (same seed, same noise sequence)",
        tunable: false,
        access: Access::Integer {
            get: |s| s.seed as i32,
            set: |s, v| s.seed = v as u32 as u64,
            range: (i32::MIN, i32::MAX),
        },
    },
    ParamSpec {
        name: "noise.enabled",
        unit: "",
        description: "Add sensor noise (false: the *_meas outputs are the exact delayed samples)",
        tunable: false,
        access: Access::Boolean(|s| &mut s.noise_enabled),
    },
    real!(
        "sensor.Ts",
        "s",
        "Sensor sampling period: samples at t_k = k Ts, independent of the communication step",
        |s| s.sample_period
    ),
    real!(
        "sensor.delay",
        "s",
        "Transport delay of the measured outputs (0 allowed): *_meas at t is the sample of the latest t_k <= t - delay",
        |s| s.delay
    ),
    ParamSpec {
        name: "sensor.continuous",
        unit: "",
        description: "Continuous sensors: the *_meas outputs are the true values at every instant, without sampling, noise or delay (a Model Exchange plant then has no time events)",
        tunable: false,
        access: Access::Boolean(|s| &mut s.continuous),
    },
];

static SETUP_PARAMETERS: &[ParamSpec<PlantSetup>] = &[
    real!("phi_start[1]", "rad", "Initial angle phi1 (rotation about the base x axis)", |s| s.phi_start[0]),
    real!("phi_start[2]", "rad", "Initial angle phi2 (rotation about the rotated y axis)", |s| s.phi_start[1]),
    ParamSpec {
        name: "init.equilibrium",
        unit: "",
        description: "Start at the pressures that hold phi_start at rest with mean force init.F_mean (false: start at p_start)",
        tunable: false,
        access: Access::Boolean(|s| &mut s.equilibrium_start),
    },
    real!("init.F_mean", "N", "Mean muscle force of the equilibrium start", |s| s.equilibrium_mean_force),
    real!("p_start[1]", "Pa", "Initial absolute pressure of muscle 1 when init.equilibrium = false", |s| s.p_start[0]),
    real!("p_start[2]", "Pa", "Initial absolute pressure of muscle 2 when init.equilibrium = false", |s| s.p_start[1]),
    real!("p_start[3]", "Pa", "Initial absolute pressure of muscle 3 when init.equilibrium = false", |s| s.p_start[2]),
    real!("solver.rtol", "", "Relative error tolerance of the Dormand-Prince 5(4) integrator inside each communication step (absolute tolerances: rtol x 0.01 rad, 1 rad/s, 1e5 Pa)", |s| s.rtol),
];

/// Setup parameters only the closed loop has: its plant input changes at every controller
/// sample, so a fixed step per sample is an option there (its cost and accuracy:
/// docs/performance.md).
static CLOSED_LOOP_SETUP_PARAMETERS: &[ParamSpec<PlantSetup>] = &[ParamSpec {
    name: "solver.fixed_step",
    unit: "",
    description: "Integrate the plant with one step of Ralston's third-order method per controller sample (error below 1e-7 rad on S1); false: the Dormand-Prince 5(4) integrator with solver.rtol",
    tunable: false,
    access: Access::Boolean(|s| &mut s.integrator.fixed_step),
}];

/// Value references of the plant's variables.
pub struct PlantVariables {
    pub time: ValueReference,
    pub mdot: [ValueReference; 3],
    /// `der(phi[1])` … `der(p[3])`, in the order of the state vector.
    pub derivatives: [ValueReference; STATE_DIM],
    /// `eventIndicator[1..]`: the switching functions of `crate::physics::switches`.
    pub event_indicators: [ValueReference; SWITCH_COUNT],
    pub phi: [ValueReference; 2],
    pub omega: [ValueReference; 2],
    pub force: [ValueReference; 3],
    pub pressure: [ValueReference; 3],
    pub contraction: [ValueReference; 3],
    pub dx10: ValueReference,
    pub dx11: ValueReference,
    pub dx10_meas: ValueReference,
    pub dx11_meas: ValueReference,
    pub p_meas: [ValueReference; 3],
    pub tau: [ValueReference; 2],
    pub tau_f: [ValueReference; 2],
    pub mdot_eff: [ValueReference; 3],
    pub joint_height: ValueReference,
    pub physical: DeclaredParameters<PlantParameters>,
    pub sensors: DeclaredParameters<SensorParameters>,
    pub setup: DeclaredParameters<PlantSetup>,
}

/// Where the plant's mass flows come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlowSource {
    /// Inputs of the FMU (the plant FMU).
    Inputs,
    /// Computed inside the FMU by the controller and shown as outputs (the closed loop).
    Controller,
}

/// Declares the plant's variables and `plant.*` parameters into `b`. The closed-loop FMU
/// reuses this with the controller's variables added.
pub fn declare_plant(b: &mut DeclarationBuilder, flows: FlowSource) -> PlantVariables {
    let time = b.time();
    let mdot = match flows {
        FlowSource::Inputs => b.real_inputs::<3>(
            "mdot",
            0.0,
            "kg/s",
            "Commanded mass flow into muscle {i} (positive: filling); limited by the valve and supply, see mdot_eff",
        ),
        FlowSource::Controller => b.real_outputs::<3>(
            "mdot",
            "kg/s",
            "Mass flow into muscle {i} commanded by the controller (held between samples, saturated at the valve limit)",
        ),
    };
    let phi = b.real_outputs::<2>("phi", "rad", "Joint angle phi{i} of the top plate (true plant state)");
    let omega = b.real_outputs::<2>("omega", "rad/s", "Joint angular velocity dphi{i}/dt (true plant state)");
    let force = b.real_outputs::<3>("F", "N", "Force of muscle {i} by its characteristic f1(dl)(p - p_atm) - f2(dl); negative means slack (the plate then feels 0)");
    let pressure = b.real_outputs::<3>("p", "Pa", "Absolute air pressure in muscle {i}");
    let contraction = b.real_outputs::<3>(
        "dl",
        "m",
        "Contraction of muscle {i}: nominal length L0 minus current muscle length",
    );
    let dx10 = b.real_output(
        "dX10",
        "m",
        "True length change of potentiometer X10 from its length at phi = 0 (mostly phi1)",
    );
    let dx11 = b.real_output(
        "dX11",
        "m",
        "True length change of potentiometer X11 from its length at phi = 0 (mostly phi2)",
    );
    let dx10_meas = b.real_output(
        "dX10_meas",
        "m",
        "Measured dX10: sampled every sensor.Ts, with noise and transport delay",
    );
    let dx11_meas = b.real_output(
        "dX11_meas",
        "m",
        "Measured dX11: sampled every sensor.Ts, with noise and transport delay",
    );
    let p_meas = b.real_outputs::<3>(
        "p_meas",
        "Pa",
        "Measured absolute pressure of muscle {i}: sampled, with noise and delay",
    );
    let tau = b.real_outputs::<2>(
        "tau",
        "N.m",
        "Generalised muscle torque on joint axis {i} (virtual work of the muscle tensions)",
    );
    let tau_f = b.real_outputs::<2>(
        "tau_f",
        "N.m",
        "True friction torque on joint axis {i}, b omega + tau_R tanh(omega/eps)",
    );
    let mdot_eff = b.real_outputs::<3>(
        "mdot_eff",
        "kg/s",
        "Mass flow actually entering muscle {i} after the valve and supply-pressure limits",
    );
    // Model Exchange: the continuous states phi, omega, p (docs/model.md §9), in the order of the
    // physics' state vector, with their derivatives and nominals.
    let states = [
        phi[0],
        phi[1],
        omega[0],
        omega[1],
        pressure[0],
        pressure[1],
        pressure[2],
    ];
    let derivative_units = ["rad/s", "rad/s", "rad/s2", "rad/s2", "Pa/s", "Pa/s", "Pa/s"];
    let derivatives: [ValueReference; STATE_DIM] =
        std::array::from_fn(|k| b.continuous_state(states[k], derivative_units[k], STATE_NOMINAL[k]));
    let event_indicators: [ValueReference; SWITCH_COUNT] = b
        .event_indicator_variables(SWITCH_COUNT)
        .try_into()
        .expect("SWITCH_COUNT indicators");
    // What each derivative and output depends on at the same instant (ModelStructure):
    // the pattern of the physics' Jacobian.
    for (k, &der) in derivatives.iter().enumerate() {
        for (j, &state) in states.iter().enumerate() {
            if DERIVATIVE_DEPENDS_ON_STATE[k][j] {
                b.depends_on(der, state);
            }
        }
        if flows == FlowSource::Inputs {
            for (i, &input) in mdot.iter().enumerate() {
                if DERIVATIVE_DEPENDS_ON_INPUT[k][i] {
                    b.depends_on(der, input);
                }
            }
        }
    }
    let pose = [phi[0], phi[1]];
    for j in 0..2 {
        b.depends_on(phi[j], phi[j]);
        b.depends_on(omega[j], omega[j]);
        b.depends_on(tau_f[j], omega[j]);
        for &known in pose.iter().chain(&pressure) {
            b.depends_on(tau[j], known);
        }
    }
    for &output in [dx10, dx11, dx10_meas, dx11_meas].iter().chain(&contraction) {
        for &known in &pose {
            b.depends_on(output, known);
        }
    }
    for i in 0..3 {
        b.depends_on(pressure[i], pressure[i]);
        // The measured pressure is the true one for continuous sensors (sampled: no instant
        // dependency, which the superset covers).
        b.depends_on(p_meas[i], pressure[i]);
        b.depends_on(mdot_eff[i], pressure[i]);
        for &known in pose.iter().chain([&pressure[i]]) {
            b.depends_on(force[i], known);
        }
        if flows == FlowSource::Inputs {
            b.depends_on(mdot_eff[i], mdot[i]);
        }
    }
    let physical = DeclaredParameters::declare(b, "plant.", PHYSICAL_PARAMETERS, &PlantParameters::default());
    physical.declare_ranges(b);
    let joint_height = b.calculated_parameter(
        "plant.h",
        "m",
        "Height of the joint centre above the base, L0 (1 - kappa0) + l_c",
    );
    let sensors = DeclaredParameters::declare(b, "plant.", SENSOR_PARAMETERS, &SensorParameters::default());
    let setup = match flows {
        FlowSource::Inputs => DeclaredParameters::declare(b, "plant.", SETUP_PARAMETERS, &PlantSetup::default()),
        // The closed loop integrates one fixed step per controller sample by default.
        FlowSource::Controller => DeclaredParameters::declare(
            b,
            "plant.",
            SETUP_PARAMETERS.iter().chain(CLOSED_LOOP_SETUP_PARAMETERS),
            &PlantSetup::closed_loop(),
        ),
    };
    PlantVariables {
        time,
        mdot,
        derivatives,
        event_indicators,
        phi,
        omega,
        force,
        pressure,
        contraction,
        dx10,
        dx11,
        dx10_meas,
        dx11_meas,
        p_meas,
        tau,
        tau_f,
        mdot_eff,
        joint_height,
        physical,
        sensors,
        setup,
    }
}

fn plant_declaration() -> &'static (ModelDeclaration, PlantVariables) {
    static DECLARATION: OnceLock<(ModelDeclaration, PlantVariables)> = OnceLock::new();
    DECLARATION.get_or_init(|| {
        let mut b = DeclarationBuilder::new(&super::units::UNITS);
        let vars = declare_plant(&mut b, FlowSource::Inputs);
        let info = ModelInfo {
            model_identifier: "PneumaticRobotPlant",
            model_name: "PneumaticRobotPlant",
            description: "Hand axis of a pneumatic robot: a top plate on a universal joint driven by three pneumatic muscles (inputs: muscle mass flows), with two potentiometers and three pressure sensors",
            stop_time: 5.0,
            step_size: 1e-3,
            tolerance: 1e-6,
            provides_directional_derivative: true,
        };
        (b.finish(info), vars)
    })
}

/// The plant's value references.
pub fn plant_variables() -> &'static PlantVariables {
    &plant_declaration().1
}

/// The plant FMU's model.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlantModel {
    pub plant: PlantSimulation,
}

impl PlantModel {
    fn write_outputs(&mut self, values: &mut Values) {
        write_plant_outputs(&mut self.plant, plant_variables(), values);
    }
}

/// Writes every plant output of `plant` and the state derivatives into `values` (the flows
/// `mdot` are read from there).
pub fn write_plant_outputs(plant: &mut PlantSimulation, v: &PlantVariables, values: &mut Values) {
    let mdot = values.reals(&v.mdot);
    let x = plant.state;
    values.set_real(v.time, plant.time);
    values.set_reals(&v.phi, &[x[0], x[1]]);
    values.set_reals(&v.omega, &[x[2], x[3]]);
    values.set_reals(&v.pressure, &[x[4], x[5], x[6]]);
    let measured = plant.measured_at(plant.time);
    values.set_real(v.dx10_meas, measured.dx[0]);
    values.set_real(v.dx11_meas, measured.dx[1]);
    values.set_reals(&v.p_meas, &measured.p);
    values.set_real(v.joint_height, plant.params().geometry.joint_height());
    let evaluation = plant.evaluation(&mdot);
    let out = &evaluation.outputs;
    values.set_reals(&v.force, &out.force);
    values.set_reals(&v.contraction, &out.kinematics.contraction);
    values.set_reals(&v.tau, &out.muscle_torque);
    values.set_reals(&v.tau_f, &out.friction_torque);
    values.set_reals(&v.mdot_eff, &out.mdot_effective);
    values.set_reals(&v.derivatives, &evaluation.derivative);
    let force = out.force;
    // After the evaluation: it leaves the rotation at the current state for the sensors.
    let dx = plant.current_sensor_values();
    values.set_real(v.dx10, dx[0]);
    values.set_real(v.dx11, dx[1]);
    let indicators = switching_functions(plant.params(), &plant.state, &mdot, &force);
    values.set_reals(&v.event_indicators, &indicators);
}

/// The plant's event indicators at its current state for the flows `mdot`.
pub fn plant_event_indicators(plant: &mut PlantSimulation, mdot: &[f64; 3], z: &mut [f64]) {
    let force = plant.evaluation(mdot).outputs.force;
    z.copy_from_slice(&switching_functions(plant.params(), &plant.state, mdot, &force));
}

/// Reads the plant's parameter values into their structs.
pub fn read_plant_parameters(values: &Values, v: &PlantVariables) -> (PlantParameters, SensorParameters, PlantSetup) {
    let mut params = PlantParameters::default();
    v.physical.read_into(values, &mut params);
    let mut sensors = SensorParameters::default();
    v.sensors.read_into(values, &mut sensors);
    let mut setup = PlantSetup::default();
    v.setup.read_into(values, &mut setup);
    (params, sensors, setup)
}

impl FmuModel for PlantModel {
    fn declaration() -> &'static ModelDeclaration {
        &plant_declaration().0
    }

    fn initialize(values: &mut Values, start_time: f64, _log: &mut dyn ModelLog) -> Result<Self, ModelError> {
        let (params, sensors, setup) = read_plant_parameters(values, plant_variables());
        let mut model = Self {
            plant: PlantSimulation::new(params, sensors, setup, start_time).map_err(ModelError::InvalidParameters)?,
        };
        model.write_outputs(values);
        Ok(model)
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, _log: &mut dyn ModelLog) -> Result<(), ModelError> {
        // The FMI layer has checked that `t` agrees with the instance's time up to rounding;
        // adopting the master's value keeps the two from drifting apart.
        self.plant.time = t;
        let mdot = values.reals(&plant_variables().mdot);
        self.plant.advance(t + h, mdot).map_err(ModelError::SimulationFailed)?;
        self.write_outputs(values);
        Ok(())
    }

    fn inputs_changed(&mut self, values: &mut Values) {
        self.write_outputs(values);
    }

    fn tunable_parameters_changed(&mut self, values: &mut Values, _log: &mut dyn ModelLog) -> Result<(), ModelError> {
        let (params, _, _) = read_plant_parameters(values, plant_variables());
        params.validate().map_err(ModelError::InvalidParameters)?;
        self.plant.set_params(params);
        self.write_outputs(values);
        Ok(())
    }

    fn continuous_states(&self) -> &[f64] {
        &self.plant.state
    }

    fn set_time(&mut self, t: f64) {
        self.plant.time = t;
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.plant.state.copy_from_slice(x);
    }

    fn derivatives(&mut self, values: &Values, dx: &mut [f64]) {
        let mdot = values.reals(&plant_variables().mdot);
        dx.copy_from_slice(&self.plant.evaluation(&mdot).derivative);
    }

    fn event_indicators(&mut self, values: &Values, z: &mut [f64]) {
        let mdot = values.reals(&plant_variables().mdot);
        plant_event_indicators(&mut self.plant, &mdot, z);
    }

    /// The sensor samples due now: they change outputs only, never the state derivatives.
    fn update_discrete_states(
        &mut self,
        values: &mut Values,
        _log: &mut dyn ModelLog,
    ) -> Result<EventUpdate, ModelError> {
        self.plant.take_due_samples();
        self.write_outputs(values);
        Ok(EventUpdate {
            next_event_time: self.plant.next_sensor_event(),
            dynamics_changed: false,
        })
    }

    fn update_outputs(&mut self, values: &mut Values) {
        self.write_outputs(values);
    }

    /// Exact partial derivatives (forward-mode AD through the same equations, docs/model.md §9) of the
    /// state derivatives and outputs with respect to the continuous states and the inputs.
    fn directional_derivative(
        &self,
        values: &Values,
        known: &[ValueReference],
        seed: &[f64],
        unknown: &[ValueReference],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        let v = plant_variables();
        let decl = Self::declaration();
        let states = state_references(v);
        let mut dx = [0.0; STATE_DIM];
        let mut dmdot = [0.0; 3];
        for (&vr, &s) in known.iter().zip(seed) {
            if let Some(k) = states.iter().position(|&r| r == vr) {
                dx[k] += s;
            } else if let Some(i) = v.mdot.iter().position(|&r| r == vr) {
                dmdot[i] += s;
            } else {
                return Err(ModelError::Unsupported(format!(
                    "{} is not a known of the directional derivative (the continuous states phi, omega, p and the inputs mdot are)",
                    decl.variables[vr as usize].name
                )));
            }
        }
        let mdot = values.reals(&v.mdot);
        let tangent = self
            .plant
            .model
            .directional_derivative(&self.plant.state, &mdot, &dx, &dmdot);
        for (o, &vr) in out.iter_mut().zip(unknown) {
            *o = plant_tangent_of(v, &tangent, &dx, self.plant.sensors.is_continuous(), vr).ok_or_else(|| {
                ModelError::Unsupported(format!(
                    "{} is not an unknown of the directional derivative (state derivatives and Real outputs are)",
                    decl.variables[vr as usize].name
                ))
            })?;
        }
        Ok(())
    }
}

/// The continuous states' value references in the order of the state vector.
fn state_references(v: &PlantVariables) -> [ValueReference; STATE_DIM] {
    [
        v.phi[0],
        v.phi[1],
        v.omega[0],
        v.omega[1],
        v.pressure[0],
        v.pressure[1],
        v.pressure[2],
    ]
}

/// The directional derivative of the plant variable `vr` (a state derivative or an output),
/// from the tangent of the physics along the seeds (`dx` those of the states). Sampled sensor outputs
/// change only at sample instants: their derivative is 0 (for continuous sensors, that of the
/// true values).
fn plant_tangent_of(
    v: &PlantVariables,
    t: &PlantTangent,
    dx: &[f64; STATE_DIM],
    continuous_sensors: bool,
    vr: ValueReference,
) -> Option<f64> {
    let find = |refs: &[ValueReference], values: &[f64]| refs.iter().position(|&r| r == vr).map(|k| values[k]);
    let measured = |value: f64| if continuous_sensors { value } else { 0.0 };
    find(&v.derivatives, &t.derivative)
        .or_else(|| find(&state_references(v), dx))
        .or_else(|| find(&v.force, &t.force))
        .or_else(|| find(&v.contraction, &t.contraction))
        .or_else(|| find(&[v.dx10, v.dx11], &t.sensor_change))
        .or_else(|| find(&[v.dx10_meas, v.dx11_meas], &t.sensor_change).map(measured))
        .or_else(|| find(&v.p_meas, &dx[4..]).map(measured))
        .or_else(|| find(&v.tau, &t.muscle_torque))
        .or_else(|| find(&v.tau_f, &t.friction_torque))
        .or_else(|| find(&v.mdot_eff, &t.mdot_effective))
}
