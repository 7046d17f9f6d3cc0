//! `PneumaticRobot`: the closed loop of plant and controller in one FMU (docs/model.md §2). The
//! controller samples at `t_k = k·ctrl.Ts` with the plant's delayed, noisy measurements and
//! holds its mass flows until the next sample; the plant is integrated between samples. The
//! communication step is free: the loop runs every sample inside it.

use super::controller::{
    declare_controller, declare_reference_input, ConditionLog, ControllerVariables, MAX_SAMPLES_PER_STEP,
};
use super::plant::{
    declare_plant, plant_event_indicators, read_plant_parameters, write_plant_outputs, FlowSource, PlantVariables,
};
use crate::control::controller::{Controller, Measurements};
use crate::declaration::variables::{DeclarationBuilder, ModelDeclaration, ModelInfo, ValueReference, Values};
use crate::fmi::model::{EventUpdate, FmuModel, ModelError, ModelLog};
use crate::simulation::closed_loop::ClosedLoopSimulation;
use crate::simulation::plant::PlantSimulation;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

struct ClosedLoopVariables {
    plant: PlantVariables,
    phi_ref: [ValueReference; 2],
    ctrl: ControllerVariables,
}

fn closed_loop_declaration() -> &'static (ModelDeclaration, ClosedLoopVariables) {
    static DECLARATION: OnceLock<(ModelDeclaration, ClosedLoopVariables)> = OnceLock::new();
    DECLARATION.get_or_init(|| {
        let mut b = DeclarationBuilder::new(&super::units::UNITS);
        let phi_ref = declare_reference_input(&mut b);
        let plant = declare_plant(&mut b, FlowSource::Controller);
        let ctrl = declare_controller(&mut b, Some(plant.mdot));
        let info = ModelInfo {
            model_identifier: "PneumaticRobot",
            model_name: "PneumaticRobot",
            description: "Closed loop of the pneumatic robot hand axis: the three-muscle plant with sensor noise and delay, controlled by the flatness-based cascade with Kalman friction observer (or sliding mode or backstepping, ctrl.law) (defaults: scenario S1, a 1 Hz sine on both axes)",
            stop_time: 5.0,
            step_size: 1e-3,
            tolerance: 1e-6,
            provides_directional_derivative: false,
        };
        (b.finish(info), ClosedLoopVariables { plant, phi_ref, ctrl })
    })
}

/// The closed-loop FMU's model.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ClosedLoopModel {
    sim: ClosedLoopSimulation,
    conditions: ConditionLog,
}

impl ClosedLoopModel {
    fn write_outputs(&mut self, values: &mut Values) {
        let v = &closed_loop_declaration().1;
        let controller = &self.sim.controller;
        v.ctrl
            .write(values, &controller.last, controller.desired_angles(self.sim.plant.time));
        values.set_reals(&v.plant.mdot, &self.sim.mdot);
        write_plant_outputs(&mut self.sim.plant, &v.plant, values);
    }
}

impl FmuModel for ClosedLoopModel {
    fn declaration() -> &'static ModelDeclaration {
        &closed_loop_declaration().0
    }

    fn initialize(values: &mut Values, start_time: f64, _log: &mut dyn ModelLog) -> Result<Self, ModelError> {
        let v = &closed_loop_declaration().1;
        let (params, sensors, mut setup) = read_plant_parameters(values, &v.plant);
        let (model, settings, trajectory) = v.ctrl.read(values);
        // One fixed step per controller sample (the samples are the step ends).
        setup.integrator.max_step = settings.ts;
        let plant = PlantSimulation::new(params, sensors, setup, start_time).map_err(ModelError::InvalidParameters)?;
        let phi_ref = values.reals(&v.phi_ref);
        let first = plant.measured_at(start_time);
        let controller = Controller::new(
            model,
            settings,
            trajectory,
            &Measurements {
                dx: first.dx,
                p: first.p,
                phi_ref,
            },
        )
        .map_err(ModelError::InvalidParameters)?;
        let mut sim = ClosedLoopSimulation::new(plant, controller);
        // Show at the start what the first sample commands (on a copy; it runs in the first step).
        let mut preview = sim.controller.clone();
        let out = preview.sample(start_time, &sim.measurements(start_time, phi_ref));
        sim.mdot = out.mdot;
        sim.controller.last = out;
        let mut model = Self {
            sim,
            conditions: ConditionLog::default(),
        };
        model.write_outputs(values);
        Ok(model)
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, log: &mut dyn ModelLog) -> Result<(), ModelError> {
        let v = &closed_loop_declaration().1;
        let ts = self.sim.controller.settings.ts;
        if h / ts > MAX_SAMPLES_PER_STEP {
            return Err(ModelError::UnsupportedStep(format!(
                "the communication step {h} s holds {:e} samples of ctrl.Ts = {ts} s, more than {MAX_SAMPLES_PER_STEP:e} per call",
                h / ts
            )));
        }
        let phi_ref = values.reals(&v.phi_ref);
        self.sim.plant.time = t;
        let conditions = &mut self.conditions;
        self.sim
            .advance(t + h, phi_ref, |t_k, out| conditions.report(t_k, out, log))
            .map_err(ModelError::SimulationFailed)?;
        self.write_outputs(values);
        Ok(())
    }

    fn inputs_changed(&mut self, _values: &mut Values) {
        // phi_ref acts at the next controller sample: no direct feedthrough.
    }

    fn tunable_parameters_changed(&mut self, values: &mut Values, _log: &mut dyn ModelLog) -> Result<(), ModelError> {
        let v = &closed_loop_declaration().1;
        let (params, _, _) = read_plant_parameters(values, &v.plant);
        params.validate().map_err(ModelError::InvalidParameters)?;
        self.sim.plant.set_params(params);
        let (model, settings, trajectory) = v.ctrl.read(values);
        self.sim
            .controller
            .retune(model, settings, trajectory)
            .map_err(ModelError::InvalidParameters)?;
        self.write_outputs(values);
        Ok(())
    }

    fn continuous_states(&self) -> &[f64] {
        &self.sim.plant.state
    }

    fn set_time(&mut self, t: f64) {
        self.sim.plant.time = t;
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.sim.plant.state.copy_from_slice(x);
    }

    fn derivatives(&mut self, _values: &Values, dx: &mut [f64]) {
        let mdot = self.sim.mdot;
        dx.copy_from_slice(&self.sim.plant.evaluation(&mdot).derivative);
    }

    fn event_indicators(&mut self, _values: &Values, z: &mut [f64]) {
        let mdot = self.sim.mdot;
        plant_event_indicators(&mut self.sim.plant, &mdot, z);
    }

    /// The sensor samples and controller samples due now. A controller sample holds new flows,
    /// so the pressure derivatives jump there: the importer's solver must restart.
    fn update_discrete_states(
        &mut self,
        values: &mut Values,
        log: &mut dyn ModelLog,
    ) -> Result<EventUpdate, ModelError> {
        let v = &closed_loop_declaration().1;
        let phi_ref = values.reals(&v.phi_ref);
        let conditions = &mut self.conditions;
        let mut controller_sampled = false;
        self.sim.update_discrete_states(phi_ref, |t_k, out| {
            controller_sampled = true;
            conditions.report(t_k, out, log)
        });
        self.write_outputs(values);
        Ok(EventUpdate {
            next_event_time: Some(self.sim.next_event_time()),
            dynamics_changed: controller_sampled,
        })
    }

    fn update_outputs(&mut self, values: &mut Values) {
        self.write_outputs(values);
    }
}
