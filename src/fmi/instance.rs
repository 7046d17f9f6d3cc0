//! One FMU instance, of either interface and either standard, between the exported
//! functions and a model.
//!
//! [`Instance<M>`] is everything an instance of model `M` has: the importer's logger, the
//! call-sequence state, the variable values and the model, and the FMU states it handed out.
//! The exported functions reach it through the object-safe [`FmuInstance`] trait (one set of
//! C functions serves every model), which each standard's own instance type holds
//! (`fmi2::Fmi2Instance`, `fmi3::Fmi3Instance`). The work is split by job: `setting` (get/set rules), `initialization` (building the
//! model and naming the culprit when it fails), [`super::stepping`] (communication-step
//! checks), `model_exchange` (the importer's solver), [`super::state_pool`] (FMU states).

use super::logging::Logger;
use super::model::{EventUpdate, FmuModel};
use super::state_machine::{CallRule, FmiState, Interface};
use super::state_pool::StatePool;
use crate::declaration::variables::{ModelDeclaration, ValueReference, Values, VarType, Variable};
use serde::{Deserialize, Serialize};
use std::ffi::c_void;

/// What the exported functions of both standards ask of an instance, whatever its model.
/// Errors are messages without the function name, which the call frame
/// ([`super::c_boundary::guarded`]) puts in front.
pub trait FmuInstance: Send {
    fn logger(&self) -> &Logger;
    fn logger_mut(&mut self) -> &mut Logger;
    fn fmi_state(&self) -> FmiState;
    fn set_fmi_state(&mut self, state: FmiState);
    /// Test hook (`fmi2::testing`, `fmi3::testing`): whether the next call should panic (and
    /// clear it).
    fn take_injected_panic(&mut self) -> bool;
    fn inject_panic_on_next_call(&mut self);
    fn interface(&self) -> Interface;
    /// The declaration of the instance's model.
    fn declaration(&self) -> &'static ModelDeclaration;

    /// Checks that a function with the call rule `rule` may be called now; if not, enters the
    /// error state (a fatal instance stays fatal). Serves the FMI 2 and FMI 3 tables alike.
    fn check_allowed(&mut self, rule: CallRule) -> Result<(), String> {
        let state = self.fmi_state();
        if let Some(other) = rule.interface.filter(|&i| i != self.interface()) {
            if state != FmiState::Fatal {
                self.set_fmi_state(FmiState::Error);
            }
            return Err(format!(
                "illegal call: a {other:?} function, but this instance was instantiated for {:?}",
                self.interface()
            ));
        }
        if rule.allows(state) {
            Ok(())
        } else {
            if state != FmiState::Fatal {
                self.set_fmi_state(FmiState::Error);
            }
            Err(format!("illegal call sequence: not allowed in state {state:?}"))
        }
    }

    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<(), String>;
    fn enter_initialization_mode(&mut self) -> Result<(), String>;
    fn exit_initialization_mode(&mut self) -> Result<(), String>;
    fn reset(&mut self);
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String>;
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), String>;
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), String>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), String>;
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String>;
    fn time(&self) -> f64;
    /// Saves the current state into `existing` (one of ours) or, for NULL, a new state.
    fn get_fmu_state(&mut self, existing: *mut c_void) -> Result<*mut c_void, String>;
    fn set_fmu_state(&mut self, state: *mut c_void) -> Result<(), String>;
    fn free_fmu_state(&mut self, state: *mut c_void) -> Result<(), String>;
    fn serialize_fmu_state(&self, state: *mut c_void) -> Result<Vec<u8>, String>;
    /// Decodes `bytes` into a new state of this instance.
    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<*mut c_void, String>;

    // Model Exchange (FMI 2.0 §3.2, FMI 3.0 §3.2). Array lengths are checked against the
    // model's counts.
    /// Number of continuous states and of event indicators.
    fn me_counts(&self) -> (usize, usize);
    fn enter_event_mode(&mut self) -> Result<(), String>;
    /// CompletedIntegratorStep: the time before the one just completed can no longer be set.
    fn completed_integrator_step(&mut self);
    fn update_discrete_states(&mut self) -> Result<EventUpdate, String>;
    fn enter_continuous_time_mode(&mut self) -> Result<(), String>;
    fn set_time(&mut self, t: f64) -> Result<(), String>;
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String>;
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), String>;
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), String>;
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), String>;
    fn get_nominals(&mut self, nominal: &mut [f64]) -> Result<(), String>;
    /// `out[k]` = directional derivative of `unknown[k]` along `seed` of `known`.
    fn get_directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), String>;
}

/// An instance's data (values, model, times, what must be recomputed): what an FMU state
/// captures. Not the plant's `crate::simulation`: this is the FMI instance's side.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "M: FmuModel")]
pub struct InstanceData<M: FmuModel> {
    pub(super) values: Values,
    pub(super) model: Option<M>,
    pub(super) start_time: f64,
    pub(super) stop_time: Option<f64>,
    pub(super) time: f64,
    /// Parameters or inputs were set in initialisation mode: rebuild before reading outputs.
    pub(super) needs_initialization: bool,
    /// An input was set since the outputs were computed.
    pub(super) inputs_changed: bool,
    /// Model Exchange: the time or the continuous states were set since the outputs were
    /// computed.
    pub(super) states_changed: bool,
    /// Model Exchange: the earliest time the importer may set (FMI 3.0 §3.2.1, and FMI 2.0
    /// §3.2.3 "as soon as an event occurred, going back in time is forbidden"): the start time,
    /// the time of the last event, the time of the second last completed integrator step.
    pub(super) earliest_settable_time: f64,
    /// Model Exchange: the time at the last completed integrator step (or the last event); the
    /// solver may still interpolate back to it until the next step completes.
    pub(super) last_completed_step_time: f64,
}

impl<M: FmuModel> InstanceData<M> {
    fn new() -> Self {
        Self {
            values: Values::from_declaration(M::declaration()),
            model: None,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            needs_initialization: true,
            inputs_changed: false,
            states_changed: false,
            earliest_settable_time: 0.0,
            last_completed_step_time: 0.0,
        }
    }
}

/// An instance of model `M`.
pub struct Instance<M: FmuModel> {
    pub(super) logger: Logger,
    pub(super) interface: Interface,
    pub(super) state: FmiState,
    pub(super) data: InstanceData<M>,
    pub(super) saved_states: StatePool<M>,
    /// Test hook ([`super::testing::panic_on_next_call`]): the next call panics inside its
    /// `catch_unwind` frame. Never set by anything an importer can reach.
    panic_on_next_call: bool,
}

/// A real number for messages: `{}` writes 1e300 with 301 digits.
pub fn fmt_real(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A stored value in the variable's own type.
pub(super) fn format_value(v: &Variable, x: f64) -> String {
    match v.var_type {
        VarType::Real => fmt_real(x),
        VarType::Integer => format!("{}", x as i32),
        VarType::Boolean => format!("{}", x != 0.0),
    }
}

/// The message for a value reference that names no variable of a model with `count` of them
/// (numbered from 0 in both standards' value references).
pub fn unknown_value_reference(vr: u32, count: usize) -> String {
    format!(
        "unknown value reference {vr} (this model has value references 0 to {})",
        count.saturating_sub(1)
    )
}

/// The first variable the FMU computes (output, calculated parameter, local, time) whose value
/// is not finite.
pub(super) fn first_non_finite(decl: &'static ModelDeclaration, values: &Values) -> Option<&'static Variable> {
    // Fast path, run after every step; the search only when it finds something.
    if !values.any_non_finite(&decl.computed_real_runs) {
        return None;
    }
    decl.computed_reals
        .iter()
        .find(|&&vr| !values.real(vr).is_finite())
        .map(|&vr| &decl.variables[vr as usize])
}

impl<M: FmuModel> Instance<M> {
    pub fn new(logger: Logger, interface: Interface) -> Self {
        Self {
            logger,
            interface,
            state: FmiState::Instantiated,
            data: InstanceData::new(),
            saved_states: StatePool::default(),
            panic_on_next_call: false,
        }
    }

    /// Looks up `vr` and checks it has type `ty`.
    pub(super) fn variable(vr: u32, ty: VarType) -> Result<&'static Variable, String> {
        let decl = M::declaration();
        let v = decl
            .variable(vr as ValueReference)
            .ok_or_else(|| unknown_value_reference(vr, decl.variables.len()))?;
        if v.var_type != ty {
            return Err(format!(
                "value reference {vr} ({}) is of type {}, not {}",
                v.name,
                v.var_type.as_str(),
                ty.as_str()
            ));
        }
        Ok(v)
    }
}

impl<M: FmuModel> FmuInstance for Instance<M> {
    fn logger(&self) -> &Logger {
        &self.logger
    }

    fn logger_mut(&mut self) -> &mut Logger {
        &mut self.logger
    }

    fn fmi_state(&self) -> FmiState {
        self.state
    }

    fn set_fmi_state(&mut self, state: FmiState) {
        self.state = state;
    }

    fn take_injected_panic(&mut self) -> bool {
        std::mem::take(&mut self.panic_on_next_call)
    }

    fn inject_panic_on_next_call(&mut self) {
        self.panic_on_next_call = true;
    }

    fn interface(&self) -> Interface {
        self.interface
    }

    fn declaration(&self) -> &'static ModelDeclaration {
        M::declaration()
    }

    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<(), String> {
        self.setup(start_time, stop_time)
    }

    fn enter_initialization_mode(&mut self) -> Result<(), String> {
        self.initialize()?;
        self.state = FmiState::InitializationMode;
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), String> {
        self.refresh()?;
        self.state = match self.interface {
            Interface::CoSimulation => FmiState::StepMode,
            // FMI 2.0 §3.2.3: the first event iteration follows initialisation.
            Interface::ModelExchange => {
                self.mark_event();
                FmiState::EventMode
            }
        };
        Ok(())
    }

    fn reset(&mut self) {
        self.data = InstanceData::new();
        self.state = FmiState::Instantiated;
    }

    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.get(vrs, out, VarType::Real, |v, vr| v.real(vr))
    }

    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), String> {
        self.get(vrs, out, VarType::Integer, |v, vr| v.integer(vr))
    }

    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), String> {
        self.get(vrs, out, VarType::Boolean, |v, vr| v.boolean(vr))
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        self.set(vrs, values, VarType::Real, |x| x)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String> {
        self.set(vrs, values, VarType::Integer, |x| x as f64)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), String> {
        self.set(vrs, values, VarType::Boolean, |x| if x { 1.0 } else { 0.0 })
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.step(t, h)
    }

    fn time(&self) -> f64 {
        self.data.time
    }

    fn get_fmu_state(&mut self, existing: *mut c_void) -> Result<*mut c_void, String> {
        let snapshot = self.snapshot();
        self.saved_states.save(snapshot, existing)
    }

    fn set_fmu_state(&mut self, state: *mut c_void) -> Result<(), String> {
        let snapshot = self.saved_states.get_for(state, self.interface)?.clone();
        self.restore(snapshot);
        Ok(())
    }

    fn free_fmu_state(&mut self, state: *mut c_void) -> Result<(), String> {
        self.saved_states.free(state)
    }

    fn serialize_fmu_state(&self, state: *mut c_void) -> Result<Vec<u8>, String> {
        self.saved_states.serialize(state)
    }

    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<*mut c_void, String> {
        self.saved_states.deserialize(bytes, self.interface)
    }

    fn me_counts(&self) -> (usize, usize) {
        let decl = M::declaration();
        (decl.states.len(), decl.event_indicators)
    }

    fn enter_event_mode(&mut self) -> Result<(), String> {
        self.mark_event();
        self.state = FmiState::EventMode;
        Ok(())
    }

    fn completed_integrator_step(&mut self) {
        let sim = &mut self.data;
        sim.earliest_settable_time = sim.earliest_settable_time.max(sim.last_completed_step_time);
        sim.last_completed_step_time = sim.time;
    }

    fn update_discrete_states(&mut self) -> Result<EventUpdate, String> {
        self.update_discrete_states()
    }

    fn enter_continuous_time_mode(&mut self) -> Result<(), String> {
        self.state = FmiState::ContinuousTimeMode;
        Ok(())
    }

    fn set_time(&mut self, t: f64) -> Result<(), String> {
        self.set_model_time(t)
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        self.set_states(x)
    }

    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), String> {
        self.states(x)
    }

    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        self.derivatives(dx)
    }

    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), String> {
        self.event_indicators(z)
    }

    fn get_nominals(&mut self, nominal: &mut [f64]) -> Result<(), String> {
        for (n, s) in nominal.iter_mut().zip(&M::declaration().states) {
            *n = s.nominal;
        }
        Ok(())
    }

    fn get_directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        self.directional_derivative(unknown, known, seed, out)
    }
}
