//! The FMU instance: the generic co-simulation machinery between the C functions and a model.
//! It checks every request against the variable declaration and the state machine, keeps the
//! variable values, and saves and restores FMU states.

use super::logging::{Logger, ModelLogAdapter};
use super::serialization;
use super::state_machine::{FmiState, Function};
use crate::models::variables::{Causality, ModelDeclaration, ValueReference, Values, VarType, Variability, Variable};
use crate::models::{CoSimModel, ModelLog, NoLog};
use serde::{Deserialize, Serialize};
use std::ffi::c_void;

/// What every instance has regardless of its model.
pub struct Common {
    pub logger: Logger,
    pub state: FmiState,
    /// Directory the resource location points to, if it was given as a `file:` URI.
    pub resource_dir: Option<std::path::PathBuf>,
    /// Test hook ([`super::testing::panic_on_next_call`]): the next call panics inside its
    /// `catch_unwind` frame. Never set by anything an importer can reach.
    pub(crate) panic_on_next_call: bool,
}

impl Common {
    /// Checks that `function` may be called now; if not, logs and enters the error state
    /// (after `fmi2Fatal`, stays fatal).
    pub fn check_state(&mut self, function: Function, name: &str) -> Result<(), String> {
        if function.allowed_in(self.state) {
            Ok(())
        } else {
            let message = format!("{name}: illegal call sequence: not allowed in state {:?}", self.state);
            if self.state != FmiState::Fatal {
                self.state = FmiState::Error;
            }
            Err(message)
        }
    }
}

/// The model-specific half of an instance, behind a trait object so one set of C functions
/// serves every model.
pub trait Slave: Send {
    fn declaration(&self) -> &'static ModelDeclaration;
    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<(), String>;
    fn enter_initialization_mode(&mut self, common: &mut Common) -> Result<(), String>;
    fn exit_initialization_mode(&mut self, common: &mut Common) -> Result<(), String>;
    fn reset(&mut self);
    fn get_real(&mut self, common: &mut Common, vrs: &[u32], out: &mut [f64]) -> Result<(), String>;
    fn get_integer(&mut self, common: &mut Common, vrs: &[u32], out: &mut [i32]) -> Result<(), String>;
    fn get_boolean(&mut self, common: &mut Common, vrs: &[u32], out: &mut [bool]) -> Result<(), String>;
    fn set_real(&mut self, common: &mut Common, vrs: &[u32], values: &[f64]) -> Result<(), String>;
    fn set_integer(&mut self, common: &mut Common, vrs: &[u32], values: &[i32]) -> Result<(), String>;
    /// `values` are fmi2Boolean (`int`: 0 false, anything else true).
    fn set_boolean(&mut self, common: &mut Common, vrs: &[u32], values: &[i32]) -> Result<(), String>;
    fn do_step(&mut self, common: &mut Common, t: f64, h: f64) -> Result<(), String>;
    fn time(&self) -> f64;
    /// Saves the current state into `existing` (one of ours) or a new state.
    fn get_fmu_state(&mut self, common: &Common, existing: *mut c_void) -> Result<*mut c_void, String>;
    fn set_fmu_state(&mut self, common: &mut Common, state: *mut c_void) -> Result<(), String>;
    fn free_fmu_state(&mut self, state: *mut c_void) -> Result<(), String>;
    fn serialize_fmu_state(&self, state: *mut c_void) -> Result<Vec<u8>, String>;
    /// Decodes `bytes` into `existing` if that is one of our states (reusing it), otherwise
    /// into a new state.
    fn deserialize_fmu_state(&mut self, bytes: &[u8], existing: *mut c_void) -> Result<*mut c_void, String>;
}

/// The simulation data of an instance: what an FMU state captures.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "M: CoSimModel")]
pub struct Simulation<M: CoSimModel> {
    values: Values,
    model: Option<M>,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    /// Parameters or inputs were set in initialisation mode: rebuild before reading outputs.
    needs_initialization: bool,
    /// An input was set since the outputs were computed.
    inputs_changed: bool,
}

/// A saved FMU state.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "M: CoSimModel")]
pub struct Snapshot<M: CoSimModel> {
    fmi_state: FmiState,
    simulation: Simulation<M>,
}

/// An instance of model `M`, with the FMU states it handed out.
pub struct ModelInstance<M: CoSimModel> {
    simulation: Simulation<M>,
    saved: Vec<Box<Snapshot<M>>>,
}

/// Relative tolerance on the communication point: masters that add up step sizes carry
/// rounding error, which is accepted; a real mismatch is refused.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Largest communication step accepted (s). The controller and the closed loop run every
/// `ctrl.Ts` sample inside a step, so an absurd step (1e300 s) would never return; 1000 s are
/// 1e7 samples, a few seconds of the controller and about 20 s of the closed loop, which is the
/// most one call should cost.
pub const MAX_COMMUNICATION_STEP: f64 = 1e3;

/// At most this many single-parameter trials explain a failed initialisation.
const MAX_BLAME_TRIALS: usize = 64;

/// The first variable the FMU computes (output, calculated parameter, local, time) whose value
/// is not finite.
fn first_non_finite(decl: &'static ModelDeclaration, values: &Values) -> Option<&'static Variable> {
    decl.computed_reals
        .iter()
        .find(|&&vr| !values.real(vr).is_finite())
        .map(|&vr| &decl.variables[vr as usize])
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
fn format_value(v: &Variable, x: f64) -> String {
    match v.var_type {
        VarType::Real => fmt_real(x),
        VarType::Integer => format!("{}", x as i32),
        VarType::Boolean => format!("{}", x != 0.0),
    }
}

impl<M: CoSimModel> ModelInstance<M> {
    pub fn new() -> Self {
        let decl = M::declaration();
        Self {
            simulation: Simulation {
                values: Values::from_declaration(decl),
                model: None,
                start_time: 0.0,
                stop_time: None,
                time: 0.0,
                needs_initialization: true,
                inputs_changed: false,
            },
            saved: Vec::new(),
        }
    }

    /// Builds the model from `values` (written with the initial outputs) and checks that every
    /// computed value is finite.
    fn build(values: &mut Values, start_time: f64, log: &mut dyn ModelLog) -> Result<M, String> {
        let model = M::initialize(values, start_time, log)?;
        if let Some(v) = first_non_finite(M::declaration(), values) {
            return Err(format!(
                "{} is not finite at the start ({}); the parameters are outside the model's range",
                v.name,
                fmt_real(values.real(v.value_reference))
            ));
        }
        Ok(model)
    }

    /// Initialises on a copy of the values, so a failure leaves the instance as it was; the
    /// error names the parameters (or inputs) that cause it.
    fn initialize(&mut self, common: &mut Common) -> Result<(), String> {
        let sim = &mut self.simulation;
        let mut values = sim.values.clone();
        match Self::build(&mut values, sim.start_time, &mut ModelLogAdapter(&common.logger)) {
            Ok(model) => {
                sim.values = values;
                sim.model = Some(model);
                sim.time = sim.start_time;
                sim.needs_initialization = false;
                sim.inputs_changed = false;
                common.logger.event(&format!(
                    "{} initialised at t = {}",
                    M::declaration().info.model_identifier,
                    sim.start_time
                ));
                Ok(())
            }
            Err(e) => Err(self.explain_initialization_failure(e)),
        }
    }

    /// Finds which of the parameters and inputs set away from their start values make the
    /// initialisation fail: each one alone is put back to its start value, and if the model
    /// then initialises, it is named. (The model's own message may use a short name, such as
    /// `I1`, which is ambiguous in the closed loop with `plant.I1` and `ctrl.model.I1`.)
    fn explain_initialization_failure(&self, error: String) -> String {
        let decl = M::declaration();
        let sim = &self.simulation;
        let changed: Vec<(&Variable, f64)> = decl
            .variables
            .iter()
            .filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input))
            .filter_map(|v| {
                let start = v.start?;
                let x = sim.values.real(v.value_reference);
                (x.to_bits() != start.to_bits()).then_some((v, start))
            })
            .collect();
        if changed.is_empty() {
            return error;
        }
        let culprits: Vec<String> = changed
            .iter()
            .take(MAX_BLAME_TRIALS)
            .filter(|(v, start)| {
                let mut trial = sim.values.clone();
                trial.set_real(v.value_reference, *start);
                Self::build(&mut trial, sim.start_time, &mut NoLog).is_ok()
            })
            .map(|(v, start)| {
                format!(
                    "{} = {} (start value {})",
                    v.name,
                    format_value(v, sim.values.real(v.value_reference)),
                    format_value(v, *start)
                )
            })
            .collect();
        if culprits.is_empty() {
            let list: Vec<String> = changed
                .iter()
                .take(16)
                .map(|(v, _)| format!("{} = {}", v.name, format_value(v, sim.values.real(v.value_reference))))
                .collect();
            format!(
                "{error} (set away from their start values: {}{})",
                list.join(", "),
                if changed.len() > list.len() { ", ..." } else { "" }
            )
        } else {
            format!("{error}: caused by {}", culprits.join(", "))
        }
    }

    /// Brings outputs up to date before they are read.
    fn refresh(&mut self, common: &mut Common) -> Result<(), String> {
        if self.simulation.needs_initialization {
            self.initialize(common)?;
        }
        let sim = &mut self.simulation;
        if sim.inputs_changed {
            if let Some(model) = sim.model.as_mut() {
                model.inputs_changed(&mut sim.values);
            }
            sim.inputs_changed = false;
            if let Some(v) = first_non_finite(M::declaration(), &sim.values) {
                return Err(format!("{} became non-finite after an input was set", v.name));
            }
        }
        Ok(())
    }

    /// Looks up `vr` and checks it has type `ty`.
    fn variable(&self, vr: u32, ty: VarType) -> Result<&'static crate::models::variables::Variable, String> {
        let decl = M::declaration();
        let v = decl.variable(vr as ValueReference).ok_or_else(|| {
            format!(
                "unknown value reference {vr} (this model has value references 0 to {})",
                decl.variables.len() - 1
            )
        })?;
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

    /// Reads values. In the error state nothing is recomputed: the values are those at the
    /// time of the error (for diagnosis). A value that is not finite is never handed out.
    fn get<T>(
        &mut self,
        common: &mut Common,
        vrs: &[u32],
        out: &mut [T],
        ty: VarType,
        read: impl Fn(&Values, u32) -> T,
    ) -> Result<(), String> {
        for &vr in vrs {
            self.variable(vr, ty)?;
        }
        if common.state != FmiState::Error {
            self.refresh(common)?;
        }
        let values = &self.simulation.values;
        if let Some(&vr) = vrs.iter().find(|&&vr| !values.real(vr).is_finite()) {
            return Err(format!(
                "{} has no finite value (the last computation failed)",
                M::declaration().variables[vr as usize].name
            ));
        }
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = read(values, vr);
        }
        Ok(())
    }

    /// Checks every requested assignment before applying any, so a refused call changes nothing.
    fn set<T: Copy>(
        &mut self,
        common: &mut Common,
        vrs: &[u32],
        values: &[T],
        ty: VarType,
        as_real: impl Fn(T) -> f64,
    ) -> Result<(), String> {
        let state = common.state;
        let mut any_tunable = false;
        let mut any_input = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.variable(vr, ty)?;
            let x = as_real(value);
            match (v.causality, v.variability) {
                (Causality::Input, _) => any_input = true,
                (Causality::Parameter, Variability::Tunable) => any_tunable = true,
                (Causality::Parameter, _) => {
                    if !matches!(state, FmiState::Instantiated | FmiState::InitializationMode) {
                        return Err(format!(
                            "{} is a fixed parameter: it can only be set before fmi2ExitInitializationMode",
                            v.name
                        ));
                    }
                }
                (c, _) => {
                    return Err(format!(
                        "{} is a variable of causality {} and cannot be set",
                        v.name,
                        c.as_str()
                    ))
                }
            }
            if !x.is_finite() {
                return Err(format!("{} = {x} is not a finite number; nothing was set", v.name));
            }
            if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
                return Err(format!(
                    "{} = {} lies outside [{:?}, {:?}]; nothing was set",
                    v.name,
                    fmt_real(x),
                    v.min,
                    v.max
                ));
            }
        }
        let sim = &mut self.simulation;
        if matches!(state, FmiState::Instantiated | FmiState::InitializationMode) {
            // Checked together at fmi2Enter/ExitInitializationMode (a consistent set of
            // parameters may pass through inconsistent combinations while being set).
            for (&vr, &value) in vrs.iter().zip(values) {
                sim.values.set_real(vr, as_real(value));
            }
            sim.needs_initialization = true;
        } else if any_tunable {
            // Tunable parameters between steps take effect now, on copies, so that a value the
            // model refuses changes nothing and the error comes from this call.
            let mut new_values = sim.values.clone();
            for (&vr, &value) in vrs.iter().zip(values) {
                new_values.set_real(vr, as_real(value));
            }
            let decl = M::declaration();
            let setting = || {
                vrs.iter()
                    .zip(values)
                    .map(|(&vr, &x)| {
                        let v = &decl.variables[vr as usize];
                        format!("{} = {}", v.name, format_value(v, as_real(x)))
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let mut model = sim.model.clone();
            if let Some(m) = model.as_mut() {
                if let Err(e) = m.tunable_parameters_changed(&mut new_values, &mut ModelLogAdapter(&common.logger)) {
                    return Err(format!("{e}; nothing was set ({})", setting()));
                }
            }
            if let Some(v) = first_non_finite(decl, &new_values) {
                return Err(format!(
                    "{} would become non-finite with these parameter values; nothing was set ({})",
                    v.name,
                    setting()
                ));
            }
            for &vr in vrs
                .iter()
                .filter(|&&vr| decl.variables[vr as usize].causality == Causality::Parameter)
            {
                let (old, new) = (sim.values.real(vr), new_values.real(vr));
                if old.to_bits() != new.to_bits() {
                    common.logger.event(&format!(
                        "t = {}: {} changed from {} to {}",
                        sim.time,
                        decl.variables[vr as usize].name,
                        fmt_real(old),
                        fmt_real(new)
                    ));
                }
            }
            sim.values = new_values;
            sim.model = model;
            sim.inputs_changed |= any_input;
        } else {
            for (&vr, &value) in vrs.iter().zip(values) {
                sim.values.set_real(vr, as_real(value));
            }
            sim.inputs_changed |= any_input;
        }
        Ok(())
    }

    fn snapshot(&self, common: &Common) -> Snapshot<M> {
        Snapshot {
            fmi_state: common.state,
            simulation: self.simulation.clone(),
        }
    }

    fn find_saved(&self, state: *mut c_void) -> Option<usize> {
        self.saved
            .iter()
            .position(|s| std::ptr::eq(&**s as *const Snapshot<M> as *const c_void, state))
    }
}

impl<M: CoSimModel> Default for ModelInstance<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: CoSimModel> Slave for ModelInstance<M> {
    fn declaration(&self) -> &'static ModelDeclaration {
        M::declaration()
    }

    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<(), String> {
        if !start_time.is_finite() {
            return Err(format!("fmi2SetupExperiment: start time {start_time} is not finite"));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return Err(format!(
                    "fmi2SetupExperiment: stop time {stop} must be finite and not before the start time {start_time}"
                ));
            }
        }
        self.simulation.start_time = start_time;
        self.simulation.stop_time = stop_time;
        self.simulation.time = start_time;
        self.simulation.needs_initialization = true;
        Ok(())
    }

    fn enter_initialization_mode(&mut self, common: &mut Common) -> Result<(), String> {
        self.initialize(common)
    }

    fn exit_initialization_mode(&mut self, common: &mut Common) -> Result<(), String> {
        self.refresh(common)
    }

    fn reset(&mut self) {
        self.simulation = ModelInstance::<M>::new().simulation;
    }

    fn get_real(&mut self, common: &mut Common, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.get(common, vrs, out, VarType::Real, |v, vr| v.real(vr))
    }

    fn get_integer(&mut self, common: &mut Common, vrs: &[u32], out: &mut [i32]) -> Result<(), String> {
        self.get(common, vrs, out, VarType::Integer, |v, vr| v.integer(vr))
    }

    fn get_boolean(&mut self, common: &mut Common, vrs: &[u32], out: &mut [bool]) -> Result<(), String> {
        self.get(common, vrs, out, VarType::Boolean, |v, vr| v.boolean(vr))
    }

    fn set_real(&mut self, common: &mut Common, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        self.set(common, vrs, values, VarType::Real, |x| x)
    }

    fn set_integer(&mut self, common: &mut Common, vrs: &[u32], values: &[i32]) -> Result<(), String> {
        self.set(common, vrs, values, VarType::Integer, |x| x as f64)
    }

    fn set_boolean(&mut self, common: &mut Common, vrs: &[u32], values: &[i32]) -> Result<(), String> {
        self.set(
            common,
            vrs,
            values,
            VarType::Boolean,
            |x| if x != 0 { 1.0 } else { 0.0 },
        )
    }

    fn do_step(&mut self, common: &mut Common, t: f64, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "fmi2DoStep: communication step size {} must be positive and finite",
                fmt_real(h)
            ));
        }
        if h > MAX_COMMUNICATION_STEP {
            return Err(format!(
                "fmi2DoStep: communication step size {} s exceeds the largest supported step of {MAX_COMMUNICATION_STEP} s",
                fmt_real(h)
            ));
        }
        let now = self.simulation.time;
        if !t.is_finite() || (t - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
            return Err(format!(
                "fmi2DoStep: communication point {} does not match the instance's time {} (the FMU cannot go back or skip time without fmi2SetFMUstate)",
                fmt_real(t),
                fmt_real(now)
            ));
        }
        let end = t + h;
        if end <= t {
            return Err(format!(
                "fmi2DoStep: communication step size {} is too small to advance the time {}",
                fmt_real(h),
                fmt_real(t)
            ));
        }
        if let Some(stop) = self.simulation.stop_time {
            if end > stop + TIME_TOLERANCE * stop.abs().max(end.abs()).max(1.0) {
                return Err(format!(
                    "fmi2DoStep: the step to t = {end} goes past the stop time {stop} given to fmi2SetupExperiment"
                ));
            }
        }
        if self.simulation.needs_initialization {
            self.initialize(common)?;
        }
        let sim = &mut self.simulation;
        // Outputs that depend on inputs set since the last step are rewritten by the step
        // itself: nothing to bring up to date first.
        sim.inputs_changed = false;
        let model = sim.model.as_mut().ok_or("fmi2DoStep: the model is not initialised")?;
        model.do_step(&mut sim.values, t, h, &mut ModelLogAdapter(&common.logger))?;
        sim.time = end;
        if let Some(v) = first_non_finite(M::declaration(), &sim.values) {
            return Err(format!("fmi2DoStep: {} became non-finite at t = {}", v.name, sim.time));
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.simulation.time
    }

    fn get_fmu_state(&mut self, common: &Common, existing: *mut c_void) -> Result<*mut c_void, String> {
        let snapshot = self.snapshot(common);
        if !existing.is_null() {
            let k = self
                .find_saved(existing)
                .ok_or("fmi2GetFMUstate: *FMUstate is not NULL and is not a state of this instance")?;
            *self.saved[k] = snapshot;
            return Ok(existing);
        }
        let boxed = Box::new(snapshot);
        let ptr = &*boxed as *const Snapshot<M> as *mut c_void;
        self.saved.push(boxed);
        Ok(ptr)
    }

    fn set_fmu_state(&mut self, common: &mut Common, state: *mut c_void) -> Result<(), String> {
        let k = self
            .find_saved(state)
            .ok_or("fmi2SetFMUstate: not a state of this instance")?;
        let snapshot = (*self.saved[k]).clone();
        self.simulation = snapshot.simulation;
        common.state = snapshot.fmi_state;
        Ok(())
    }

    fn free_fmu_state(&mut self, state: *mut c_void) -> Result<(), String> {
        let k = self
            .find_saved(state)
            .ok_or("fmi2FreeFMUstate: not a state of this instance")?;
        self.saved.swap_remove(k);
        Ok(())
    }

    fn serialize_fmu_state(&self, state: *mut c_void) -> Result<Vec<u8>, String> {
        let k = self
            .find_saved(state)
            .ok_or("fmi2SerializeFMUstate: not a state of this instance")?;
        serialization::serialize(M::declaration(), &*self.saved[k])
    }

    fn deserialize_fmu_state(&mut self, bytes: &[u8], existing: *mut c_void) -> Result<*mut c_void, String> {
        let snapshot: Snapshot<M> = serialization::deserialize(M::declaration(), bytes)?;
        if snapshot.simulation.values.len() != M::declaration().variables.len() {
            return Err("fmi2DeSerializeFMUstate: the state holds the wrong number of variables".into());
        }
        // Only the reachable states in which fmi2GetFMUstate can be called can have been saved.
        if !matches!(
            snapshot.fmi_state,
            FmiState::Instantiated
                | FmiState::InitializationMode
                | FmiState::StepComplete
                | FmiState::Terminated
                | FmiState::Error
        ) {
            return Err(format!(
                "fmi2DeSerializeFMUstate: the state claims the instance state {:?}, which no saved state can have",
                snapshot.fmi_state
            ));
        }
        // An existing state of ours is reused (no state accumulates when an importer
        // deserializes into the same variable repeatedly); anything else is not read.
        if let Some(k) = self.find_saved(existing) {
            *self.saved[k] = snapshot;
            return Ok(existing);
        }
        let boxed = Box::new(snapshot);
        let ptr = &*boxed as *const Snapshot<M> as *mut c_void;
        self.saved.push(boxed);
        Ok(ptr)
    }
}
