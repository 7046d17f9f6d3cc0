//! Helpers for driving the FMUs through their exported C functions from Rust tests.
//!
//! The exported functions are `unsafe`: they dereference the importer's pointers. [`Fmu`] owns
//! a live instance and offers a safe API over it, each call passing that instance and buffers
//! of the announced length. Tests that pass NULL, stale or foreign pointers on purpose call the
//! raw functions themselves, through [`Fmu::c`], in `unsafe` blocks.
#![allow(dead_code)]

pub use fmi_test_support::LogSink;
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variable};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::model_description::guid;
use pneumatic_robot::fmi2::testing;
use pneumatic_robot::fmi2::types::*;
use std::ffi::{c_char, c_void, CString};

pub mod me;

extern "C" {
    /// The variadic logger of tests/c/test_logger.c (linked from `fmi_test_support`): formats
    /// the message with vsnprintf, as an importer does, and hands the text to the
    /// [`LogSink`] the componentEnvironment points to.
    fn fmi_test_logger(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

/// Callbacks that log into `sink` through the C logger. The struct holds a pointer to `sink`:
/// an instance created with it must be freed (or its logging switched off) before `sink` goes.
pub fn callbacks(sink: &LogSink) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(fmi_test_logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: sink as *const LogSink as *mut c_void,
    }
}

/// A C string argument of fmi2Instantiate: None is NULL.
fn optional_c_string(s: Option<&str>) -> Option<CString> {
    s.map(|s| CString::new(s).expect("no NUL inside"))
}

fn c_ptr(s: &Option<CString>) -> *const c_char {
    s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr())
}

/// The getter and the setter of one value type, as methods of [`Fmu`]: they pass the instance
/// (live or NULL by the invariant; the FMU answers NULL with fmi2Error) and two slices whose
/// common length is the announced count.
macro_rules! values {
    ($get:ident, $set:ident, $get_fn:ident, $set_fn:ident, $t:ty) => {
        pub fn $get(&self, vrs: &[u32], out: &mut [$t]) -> fmi2Status {
            assert_eq!(vrs.len(), out.len());
            // SAFETY: as said above.
            unsafe { $get_fn(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
        }

        pub fn $set(&self, vrs: &[u32], values: &[$t]) -> fmi2Status {
            assert_eq!(vrs.len(), values.len());
            // SAFETY: as said above.
            unsafe { $set_fn(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
        }
    };
}

/// An ME array getter, as two methods of [`Fmu`]: `$get(out)` announces `out.len()` values
/// (nx or ni; a test announces a wrong count by passing a slice of that length), and `$read()`
/// gives the `$n()` values, asserting fmi2OK.
macro_rules! array_getter {
    ($get:ident, $read:ident, $get_fn:ident, $n:ident) => {
        pub fn $get(&self, out: &mut [f64]) -> fmi2Status {
            // SAFETY: a live (or NULL) instance and `out.len()` writable values.
            unsafe { $get_fn(self.c, out.as_mut_ptr(), out.len()) }
        }

        pub fn $read(&self) -> Vec<f64> {
            let mut values = vec![f64::NAN; self.$n()];
            assert_eq!(self.$get(&mut values), fmi2Status::fmi2OK, "{:?}", self.errors());
            values
        }
    };
}

/// An instance with its log, freed on drop.
///
/// Invariant: `c` is NULL (after [`Fmu::free`]) or a live instance from fmi2Instantiate whose
/// callbacks point to `sink` and `callbacks`, both owned here. Every safe method relies on it.
pub struct Fmu {
    c: fmi2Component,
    pub decl: &'static ModelDeclaration,
    pub sink: Box<LogSink>,
    callbacks: Box<fmi2CallbackFunctions>,
}

/// The arguments of fmi2Instantiate a test may vary (None: NULL).
pub struct Instantiation<'a> {
    pub name: Option<&'a str>,
    pub fmu_type: fmi2TypeRaw,
    pub guid: Option<&'a str>,
    pub resource: Option<&'a str>,
    pub logging_on: bool,
}

impl Fmu {
    /// fmi2Instantiate with the given arguments: the instance, or None, and the messages of
    /// the call.
    pub fn instantiate(decl: &'static ModelDeclaration, args: &Instantiation) -> (Option<Fmu>, Vec<String>) {
        let sink = Box::new(LogSink::default());
        let callbacks = Box::new(callbacks(&sink));
        let name = optional_c_string(args.name);
        let guid_text = optional_c_string(args.guid);
        let resource = optional_c_string(args.resource);
        // SAFETY: the strings are NUL-terminated or NULL and live through the call; the
        // callbacks and their sink are boxed and moved into the Fmu, which frees the instance
        // before dropping them.
        let c = unsafe {
            fmi2Instantiate(
                c_ptr(&name),
                args.fmu_type,
                c_ptr(&guid_text),
                c_ptr(&resource),
                &*callbacks,
                fmi2False,
                args.logging_on as fmi2Boolean,
            )
        };
        let messages = sink.messages.lock().unwrap().iter().map(|m| m.2.clone()).collect();
        let fmu = (!c.is_null()).then_some(Fmu {
            c,
            decl,
            sink,
            callbacks,
        });
        (fmu, messages)
    }

    pub fn try_new(decl: &'static ModelDeclaration, guid_text: &str, resource: &str) -> (Option<Fmu>, Vec<String>) {
        let args = Instantiation {
            name: Some("test"),
            fmu_type: fmi2CoSimulation,
            guid: Some(guid_text),
            resource: Some(resource),
            logging_on: true,
        };
        Self::instantiate(decl, &args)
    }

    pub fn new(decl: &'static ModelDeclaration) -> Fmu {
        Self::with_logging(decl, true)
    }

    /// An instance created with `loggingOn` as given.
    pub fn with_logging(decl: &'static ModelDeclaration, logging_on: bool) -> Fmu {
        Self::of_type(decl, fmi2CoSimulation, logging_on)
    }

    /// A Model Exchange instance (logging on).
    pub fn new_me(decl: &'static ModelDeclaration) -> Fmu {
        Self::of_type(decl, fmi2ModelExchange, true)
    }

    /// An instance of the given fmuType (fmi2ModelExchange or fmi2CoSimulation).
    pub fn of_type(decl: &'static ModelDeclaration, fmu_type: fmi2TypeRaw, logging_on: bool) -> Fmu {
        let g = guid(decl);
        let args = Instantiation {
            name: Some("test"),
            fmu_type,
            guid: Some(&g),
            resource: Some("file:///tmp/resources"),
            logging_on,
        };
        let (fmu, messages) = Self::instantiate(decl, &args);
        fmu.unwrap_or_else(|| panic!("instantiate: {messages:?}"))
    }

    /// The instance, for calling the raw FMI functions (NULL after [`Fmu::free`]).
    pub fn c(&self) -> fmi2Component {
        self.c
    }

    /// The state-machine state (None after [`Fmu::free`]).
    pub fn fmi_state(&self) -> Option<FmiState> {
        // SAFETY: c is live or NULL (the invariant) and not in use elsewhere: the Fmu is used
        // by one thread at a time and no FMI call is running.
        unsafe { testing::state(self.c) }
    }

    /// Makes the next FMI call panic inside the FMU (the test hook); false after free.
    pub fn panic_on_next_call(&self) -> bool {
        // SAFETY: as for `fmi_state`.
        unsafe { testing::panic_on_next_call(self.c) }
    }

    /// Every message logged so far: (status, category, message as formatted).
    pub fn messages(&self) -> Vec<(i32, String, String)> {
        self.sink.messages.lock().unwrap().clone()
    }

    /// Every message logged so far as the FMU passed it (printf formats, `%` escaped).
    pub fn formats(&self) -> Vec<String> {
        self.sink.formats.lock().unwrap().clone()
    }

    pub fn clear_log(&self) {
        self.sink.messages.lock().unwrap().clear();
        self.sink.formats.lock().unwrap().clear();
        self.sink.names.lock().unwrap().clear();
    }

    /// Frees the instance now (Drop then does nothing).
    pub fn free(&mut self) {
        // SAFETY: by the invariant c is live or NULL (a no-op); it is set to NULL right after,
        // so it is freed once.
        unsafe { fmi2FreeInstance(self.c) };
        self.c = std::ptr::null_mut();
    }

    /// Value references of all variables of a type.
    pub fn vrs_of(&self, ty: VarType) -> Vec<u32> {
        self.vrs_where(|v| v.var_type == ty)
    }

    /// Value references of the variables `keep` accepts, in declaration order.
    pub fn vrs_where(&self, keep: impl Fn(&Variable) -> bool) -> Vec<u32> {
        self.decl
            .variables
            .iter()
            .filter(|v| keep(v))
            .map(|v| v.value_reference)
            .collect()
    }

    // fmi2Get{Real,Integer,Boolean} and fmi2Set{Real,Integer,Boolean}: `get_reals(vrs, out)`,
    // `set_reals(vrs, values)` and so on.
    values!(get_reals, set_reals, fmi2GetReal, fmi2SetReal, f64);
    values!(get_integers, set_integers, fmi2GetInteger, fmi2SetInteger, i32);
    values!(get_booleans, set_booleans, fmi2GetBoolean, fmi2SetBoolean, fmi2Boolean);

    /// All Real, Integer and Boolean values (as f64), or None if a getter refuses.
    pub fn try_all_values(&self) -> Option<Vec<f64>> {
        let reals = self.vrs_of(VarType::Real);
        let ints = self.vrs_of(VarType::Integer);
        let bools = self.vrs_of(VarType::Boolean);
        let mut r = vec![0.0; reals.len()];
        let mut i = vec![0i32; ints.len()];
        let mut b = vec![0i32; bools.len()];
        let ok = self.get_reals(&reals, &mut r) == fmi2Status::fmi2OK
            && self.get_integers(&ints, &mut i) == fmi2Status::fmi2OK
            && self.get_booleans(&bools, &mut b) == fmi2Status::fmi2OK;
        ok.then(|| {
            r.into_iter()
                .chain(i.into_iter().map(f64::from))
                .chain(b.into_iter().map(f64::from))
                .collect()
        })
    }

    // The life-cycle functions take only the instance (live or NULL by the invariant) and
    // plain values.

    /// fmi2SetupExperiment; None leaves the tolerance or the stop time undefined.
    pub fn setup_experiment(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: see above.
        unsafe {
            fmi2SetupExperiment(
                self.c,
                tolerance.is_some() as fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_initialization_mode(&self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2EnterInitializationMode(self.c) }
    }

    pub fn exit_initialization_mode(&self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2ExitInitializationMode(self.c) }
    }

    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2Terminate(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2Reset(self.c) }
    }

    pub fn cancel_step(&self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2CancelStep(self.c) }
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }

    /// fmi2SetDebugLogging with these category names (none: all categories).
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let names: Vec<CString> = categories.iter().map(|n| CString::new(*n).unwrap()).collect();
        let pointers: Vec<fmi2String> = names.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: a live (or NULL) instance and `pointers.len()` NUL-terminated names that
        // outlive the call (NULL for none, which announces 0).
        unsafe {
            fmi2SetDebugLogging(
                self.c,
                on as fmi2Boolean,
                pointers.len(),
                if pointers.is_empty() {
                    std::ptr::null()
                } else {
                    pointers.as_ptr()
                },
            )
        }
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime): the instance's time, if it answers fmi2OK.
    pub fn last_successful_time(&self) -> Option<f64> {
        let mut t = f64::NAN;
        // SAFETY: a live (or NULL) instance and a pointer to a local f64.
        let status = unsafe { fmi2GetRealStatus(self.c, fmi2LastSuccessfulTime, &mut t) };
        (status == fmi2Status::fmi2OK).then_some(t)
    }

    // FMU states are opaque handles: the FMU only uses one after finding it among the live
    // states of this instance (a NULL, foreign, freed or made-up handle is refused with
    // fmi2Error; fmi2_bad_inputs.rs and fmi2_state_roundtrip.rs check that). So passing any
    // handle value is sound; only the pointers *to* handles and buffers need care.

    /// Saves the current FMU state.
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live instance and a pointer to a local handle (NULL: make a new state).
        let status = unsafe { fmi2GetFMUstate(self.c, &mut s) };
        assert_eq!(status, fmi2Status::fmi2OK, "{:?}", self.errors());
        s
    }

    /// fmi2GetFMUstate into an existing handle (overwritten in place if it is one of ours).
    pub fn get_state_into(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: a live instance and a pointer to the caller's handle.
        unsafe { fmi2GetFMUstate(self.c, s) }
    }

    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        // SAFETY: a live instance and a handle, which the FMU checks (see above).
        unsafe { fmi2SetFMUstate(self.c, s) }
    }

    /// fmi2FreeFMUstate: on success `*s` becomes NULL.
    pub fn free_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: a live instance and a pointer to the caller's handle.
        unsafe { fmi2FreeFMUstate(self.c, s) }
    }

    /// fmi2SerializedFMUstateSize: the status and the size.
    pub fn serialized_size(&self, s: fmi2FMUstate) -> (fmi2Status, usize) {
        let mut size = 0usize;
        // SAFETY: a live instance, a handle, and a pointer to a local usize.
        let status = unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut size) };
        (status, size)
    }

    /// fmi2SerializeFMUstate into `buffer`, announcing its length.
    pub fn serialize_into(&self, s: fmi2FMUstate, buffer: &mut [u8]) -> fmi2Status {
        // SAFETY: a live instance, a handle, and a buffer of exactly the announced length
        // (fmi2Byte is a C char, u8 has its size and alignment).
        unsafe { fmi2SerializeFMUstate(self.c, s, buffer.as_mut_ptr() as *mut fmi2Byte, buffer.len()) }
    }

    /// Serializes a state of this instance.
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let (status, size) = self.serialized_size(s);
        assert_eq!(status, fmi2Status::fmi2OK, "{:?}", self.errors());
        let mut bytes = vec![0u8; size];
        assert_eq!(
            self.serialize_into(s, &mut bytes),
            fmi2Status::fmi2OK,
            "{:?}",
            self.errors()
        );
        bytes
    }

    /// Deserializes into a new state of this instance (status and state).
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let status = self.deserialize_into(bytes, &mut s);
        (status, s)
    }

    /// Deserializes `bytes` into a new state and sets it (asserting fmi2OK); returns the state.
    pub fn restore(&self, bytes: &[u8]) -> fmi2FMUstate {
        let (status, s) = self.deserialize(bytes);
        assert_eq!(status, fmi2Status::fmi2OK, "{:?}", self.errors());
        assert_eq!(self.set_state(s), fmi2Status::fmi2OK, "{:?}", self.errors());
        s
    }

    /// fmi2DeSerializeFMUstate into `*s`: always a new state (`*s` is only written).
    pub fn deserialize_into(&self, bytes: &[u8], s: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: a live instance, `bytes.len()` readable bytes, a pointer to the caller's handle.
        unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), s) }
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.decl
            .by_name(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    }

    /// setupExperiment(start 0, no stop time), enter and exit initialisation mode.
    pub fn init_default(&self) {
        self.init(&[]);
    }

    pub fn init(&self, start_values: &[(&str, f64)]) {
        assert_eq!(self.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
        for (name, v) in start_values {
            self.set_any(name, *v);
        }
        assert_eq!(
            self.enter_initialization_mode(),
            fmi2Status::fmi2OK,
            "{:?}",
            self.errors()
        );
        assert_eq!(
            self.exit_initialization_mode(),
            fmi2Status::fmi2OK,
            "{:?}",
            self.errors()
        );
    }

    /// Steps `n` times by `h` from `t`, asserting fmi2OK; returns the end time.
    pub fn run(&self, mut t: f64, h: f64, n: usize) -> f64 {
        for _ in 0..n {
            assert_eq!(self.step(t, h), fmi2Status::fmi2OK, "step at {t}: {:?}", self.errors());
            t += h;
        }
        t
    }

    /// Sets a variable by name whatever its type (Booleans and Integers from the real value).
    pub fn set_any(&self, name: &str, v: f64) {
        let var = self.decl.by_name(name).unwrap_or_else(|| panic!("no variable {name}"));
        let vr = [var.value_reference];
        let status = match var.var_type {
            VarType::Real => self.set_reals(&vr, &[v]),
            VarType::Integer => self.set_integers(&vr, &[v as i32]),
            VarType::Boolean => self.set_booleans(&vr, &[(v != 0.0) as fmi2Boolean]),
        };
        assert_eq!(status, fmi2Status::fmi2OK, "set {name}: {:?}", self.errors());
    }

    pub fn set(&self, name: &str, v: f64) -> fmi2Status {
        self.set_reals(&[self.vr(name)], &[v])
    }

    pub fn get(&self, name: &str) -> f64 {
        let mut v = [f64::NAN];
        assert_eq!(
            self.get_reals(&[self.vr(name)], &mut v),
            fmi2Status::fmi2OK,
            "get {name}: {:?}",
            self.errors()
        );
        v[0]
    }

    pub fn get_all_reals(&self) -> Vec<f64> {
        let vrs = self.vrs_of(VarType::Real);
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(self.get_reals(&vrs, &mut out), fmi2Status::fmi2OK);
        out
    }

    // Model Exchange (FMI 2.0 §3.2). The array functions pass the instance (live or NULL by
    // the invariant) and a slice whose length is the announced nx or ni, so a test announces a
    // wrong count by passing a slice of that length; NULL arrays are passed by raw calls.

    /// Number of continuous states of the model.
    pub fn nx(&self) -> usize {
        self.decl.states.len()
    }

    /// Number of event indicators of the model.
    pub fn ni(&self) -> usize {
        self.decl.event_indicators
    }

    pub fn enter_event_mode(&self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2EnterEventMode(self.c) }
    }

    /// fmi2NewDiscreteStates: the status and the event info it wrote.
    pub fn new_discrete_states(&self) -> (fmi2Status, fmi2EventInfo) {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: -1,
            terminateSimulation: -1,
            nominalsOfContinuousStatesChanged: -1,
            valuesOfContinuousStatesChanged: -1,
            nextEventTimeDefined: -1,
            nextEventTime: f64::NAN,
        };
        // SAFETY: a live (or NULL) instance and a pointer to a local event info.
        let status = unsafe { fmi2NewDiscreteStates(self.c, &mut info) };
        (status, info)
    }

    pub fn enter_continuous_time_mode(&self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2EnterContinuousTimeMode(self.c) }
    }

    /// fmi2CompletedIntegratorStep: the status, enterEventMode and terminateSimulation.
    pub fn completed_integrator_step(&self) -> (fmi2Status, fmi2Boolean, fmi2Boolean) {
        let (mut enter, mut terminate) = (-1, -1);
        // SAFETY: a live (or NULL) instance and pointers to two local booleans.
        let status = unsafe { fmi2CompletedIntegratorStep(self.c, fmi2True, &mut enter, &mut terminate) };
        (status, enter, terminate)
    }

    pub fn set_time(&self, t: f64) -> fmi2Status {
        // SAFETY: see above.
        unsafe { fmi2SetTime(self.c, t) }
    }

    /// fmi2SetContinuousStates with nx = `x.len()`.
    pub fn set_continuous_states(&self, x: &[f64]) -> fmi2Status {
        // SAFETY: a live (or NULL) instance and `x.len()` readable values.
        unsafe { fmi2SetContinuousStates(self.c, x.as_ptr(), x.len()) }
    }

    // fmi2GetContinuousStates, fmi2GetDerivatives, fmi2GetEventIndicators and
    // fmi2GetNominalsOfContinuousStates: `get_continuous_states(out)` and so on, and the
    // asserting `states()` and so on.
    array_getter!(get_continuous_states, states, fmi2GetContinuousStates, nx);
    array_getter!(get_derivatives, derivatives, fmi2GetDerivatives, nx);
    array_getter!(get_event_indicators, indicators, fmi2GetEventIndicators, ni);
    array_getter!(get_nominals, nominals, fmi2GetNominalsOfContinuousStates, nx);

    /// The messages logged with fmi2Error or fmi2Fatal, formatted.
    pub fn errors(&self) -> Vec<String> {
        self.sink
            .messages
            .lock()
            .unwrap()
            .iter()
            .filter(|m| m.0 >= fmi2Status::fmi2Error as i32)
            .map(|m| m.2.clone())
            .collect()
    }

    pub fn last_error(&self) -> String {
        self.errors().last().cloned().unwrap_or_default()
    }

    /// A refusal: `status` is fmi2Error, and the last message was logged as an error that
    /// starts with the function's name and contains `text` (what was wrong).
    pub fn assert_refused(&self, status: fmi2Status, function: &str, text: &str) {
        assert_eq!(status, fmi2Status::fmi2Error, "{function}: {text}");
        assert_eq!(
            self.last_status(),
            Some(fmi2Status::fmi2Error as i32),
            "{function}: {text}"
        );
        let m = self.last_error();
        assert!(
            m.starts_with(&format!("{function}: ")) && m.contains(text),
            "{text}: {m}"
        );
    }

    /// The status of the last message logged (None if nothing was).
    pub fn last_status(&self) -> Option<i32> {
        self.sink.messages.lock().unwrap().last().map(|m| m.0)
    }
}

/// Sets every input from the step (or output point) index `k`, the same on every rerun: mass
/// flows and pressures that differ by input, a displacement and a reference angle.
pub fn drive_inputs(fmu: &Fmu, k: usize) {
    let x = k as f64 * 0.1;
    for v in fmu.decl.variables.iter().filter(|v| v.causality == Causality::Input) {
        let value = match v.name.as_str() {
            n if n.starts_with("mdot") => 0.002 * (x + v.value_reference as f64).sin(),
            n if n.starts_with("p_meas") => 3e5 + 2e4 * (x + v.value_reference as f64).sin(),
            n if n.starts_with("dX1") => 1e-4 * x.sin(),
            _ => 0.05 * x.cos(), // phi_ref
        };
        assert_eq!(fmu.set(&v.name, value), fmi2Status::fmi2OK);
    }
}

/// The models with a plant start with the sensor noise on, so that FMU states must carry the
/// noise generator.
pub fn assert_noise_on_by_default(decl: &ModelDeclaration) {
    if let Some(v) = decl.by_name("plant.noise.enabled") {
        assert_eq!(v.start, Some(1.0), "noise is on by default");
    }
}

/// The plant benchmarks' inputs (B2, B4 and the callgrind count of `cargo xtask bench`): three
/// sinusoidal mass flows, kg/s, at time t, so that every step sees new inputs.
pub fn sinusoidal_flows(t: f64) -> [f64; 3] {
    let w = 2.0 * std::f64::consts::PI;
    [
        2e-4 * (w * t).sin(),
        2e-4 * (w * 1.3 * t + 1.0).sin(),
        2e-4 * (w * 0.7 * t + 2.0).sin(),
    ]
}

impl Drop for Fmu {
    fn drop(&mut self) {
        self.free();
    }
}

// SAFETY: the instance shares nothing with other instances (docs/model.md §7, checked by
// fmi2_threads.rs) and the Fmu is used by one thread at a time; the log is behind mutexes.
unsafe impl Send for Fmu {}

/// A small seeded generator (PCG, from the library's own dependency) with the helpers the
/// randomised tests need.
pub struct Rng(pub rand_pcg::Pcg64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        use rand_core::SeedableRng;
        Rng(rand_pcg::Pcg64::seed_from_u64(seed))
    }
    pub fn next_u64(&mut self) -> u64 {
        rand_core::RngCore::next_u64(&mut self.0)
    }
    /// Uniform in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}
