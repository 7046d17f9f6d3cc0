//! The FMU instance: the generic co-simulation machinery between the C functions and a model.
//! It checks every request against the variable declaration and the state machine, keeps the
//! variable values, and saves and restores FMU states.

use super::logging::{Logger, ModelLogAdapter};
use super::serialization;
use super::state_machine::{FmiState, Function};
use crate::models::variables::{Causality, ModelDeclaration, ValueReference, Values, VarType, Variability};
use crate::models::CoSimModel;
use serde::{Deserialize, Serialize};
use std::ffi::c_void;

/// What every instance has regardless of its model.
pub struct Common {
    pub logger: Logger,
    pub state: FmiState,
    /// Directory the resource location points to, if it was given as a `file:` URI.
    pub resource_dir: Option<std::path::PathBuf>,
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
    fn set_boolean(&mut self, common: &mut Common, vrs: &[u32], values: &[bool]) -> Result<(), String>;
    fn do_step(&mut self, common: &mut Common, t: f64, h: f64) -> Result<(), String>;
    fn time(&self) -> f64;
    /// Saves the current state into `existing` (one of ours) or a new state.
    fn get_fmu_state(&mut self, common: &Common, existing: *mut c_void) -> Result<*mut c_void, String>;
    fn set_fmu_state(&mut self, common: &mut Common, state: *mut c_void) -> Result<(), String>;
    fn free_fmu_state(&mut self, state: *mut c_void) -> Result<(), String>;
    fn serialize_fmu_state(&self, state: *mut c_void) -> Result<Vec<u8>, String>;
    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<*mut c_void, String>;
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
    /// A tunable parameter was set since the last step.
    tunables_changed: bool,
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
                tunables_changed: false,
            },
            saved: Vec::new(),
        }
    }

    fn initialize(&mut self, common: &mut Common) -> Result<(), String> {
        let sim = &mut self.simulation;
        let mut log = ModelLogAdapter(&common.logger);
        sim.model = Some(M::initialize(&mut sim.values, sim.start_time, &mut log)?);
        sim.time = sim.start_time;
        sim.needs_initialization = false;
        sim.inputs_changed = false;
        sim.tunables_changed = false;
        Ok(())
    }

    /// Brings outputs up to date before they are read.
    fn refresh(&mut self, common: &mut Common) -> Result<(), String> {
        if self.simulation.needs_initialization {
            self.initialize(common)?;
        }
        let sim = &mut self.simulation;
        if sim.tunables_changed {
            if let Some(model) = sim.model.as_mut() {
                model.tunable_parameters_changed(&mut sim.values, &mut ModelLogAdapter(&common.logger))?;
            }
            sim.tunables_changed = false;
        }
        if sim.inputs_changed {
            if let Some(model) = sim.model.as_mut() {
                model.inputs_changed(&mut sim.values);
            }
            sim.inputs_changed = false;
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
        self.refresh(common)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = read(&self.simulation.values, vr);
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
                    "{} = {x} lies outside [{:?}, {:?}]; nothing was set",
                    v.name, v.min, v.max
                ));
            }
        }
        let sim = &mut self.simulation;
        for (&vr, &value) in vrs.iter().zip(values) {
            sim.values.set_real(vr, as_real(value));
        }
        if matches!(state, FmiState::Instantiated | FmiState::InitializationMode) {
            sim.needs_initialization = true;
        } else {
            sim.tunables_changed |= any_tunable;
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

    fn set_boolean(&mut self, common: &mut Common, vrs: &[u32], values: &[bool]) -> Result<(), String> {
        self.set(common, vrs, values, VarType::Boolean, |x| if x { 1.0 } else { 0.0 })
    }

    fn do_step(&mut self, common: &mut Common, t: f64, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "fmi2DoStep: communication step size {h} must be positive and finite"
            ));
        }
        let now = self.simulation.time;
        if !t.is_finite() || (t - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
            return Err(format!(
                "fmi2DoStep: communication point {t} does not match the instance's time {now} (the FMU cannot go back or skip time without fmi2SetFMUstate)"
            ));
        }
        self.refresh(common)?;
        let sim = &mut self.simulation;
        let model = sim.model.as_mut().ok_or("fmi2DoStep: the model is not initialised")?;
        model.do_step(&mut sim.values, t, h, &mut ModelLogAdapter(&common.logger))?;
        sim.time = t + h;
        let decl = M::declaration();
        if let Some(v) = decl
            .variables
            .iter()
            .find(|v| v.causality == Causality::Output && !sim.values.real(v.value_reference).is_finite())
        {
            return Err(format!(
                "fmi2DoStep: output {} became non-finite at t = {}",
                v.name, sim.time
            ));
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

    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<*mut c_void, String> {
        let snapshot: Snapshot<M> = serialization::deserialize(M::declaration(), bytes)?;
        if snapshot.simulation.values.len() != M::declaration().variables.len() {
            return Err("fmi2DeSerializeFMUstate: the state holds the wrong number of variables".into());
        }
        let boxed = Box::new(snapshot);
        let ptr = &*boxed as *const Snapshot<M> as *mut c_void;
        self.saved.push(boxed);
        Ok(ptr)
    }
}
