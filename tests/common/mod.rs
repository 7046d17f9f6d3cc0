//! Helpers for driving the FMUs through their exported C functions from Rust tests.
#![allow(dead_code)]

use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::model_description::guid;
use pneumatic_robot::models::variables::{ModelDeclaration, VarType};
use std::ffi::{c_char, CStr, CString};
use std::sync::Mutex;

/// Messages the logger received, with their status and category.
#[derive(Default)]
pub struct LogSink {
    pub messages: Mutex<Vec<(i32, String, String)>>,
    /// The instance name passed with each message.
    pub names: Mutex<Vec<String>>,
}

/// Logger with the five fixed arguments. The FMU calls it through the variadic
/// `fmi2CallbackLogger` type with no variadic arguments, which on the C ABIs we build for
/// passes exactly these five (Rust cannot define a variadic function on stable).
extern "C" fn record(
    env: fmi2ComponentEnvironment,
    name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    let sink = unsafe { &*(env as *const LogSink) };
    let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    sink.messages
        .lock()
        .unwrap()
        .push((status as i32, text(category), text(message)));
    sink.names.lock().unwrap().push(text(name));
}

pub fn callbacks(sink: &LogSink) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: see `record`.
        logger: unsafe { std::mem::transmute::<*const (), fmi2CallbackLogger>(record as *const ()) },
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: sink as *const LogSink as *mut _,
    }
}

/// An instance with its log, freed on drop.
pub struct Fmu {
    pub c: fmi2Component,
    pub decl: &'static ModelDeclaration,
    pub sink: Box<LogSink>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl Fmu {
    pub fn try_new(decl: &'static ModelDeclaration, guid_text: &str, resource: &str) -> (Option<Fmu>, Vec<String>) {
        let sink = Box::new(LogSink::default());
        let cb = Box::new(callbacks(&sink));
        let name = CString::new("test").unwrap();
        let g = CString::new(guid_text).unwrap();
        let r = CString::new(resource).unwrap();
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, g.as_ptr(), r.as_ptr(), &*cb, 0, 1);
        let messages = sink.messages.lock().unwrap().iter().map(|m| m.2.clone()).collect();
        if c.is_null() {
            (None, messages)
        } else {
            (
                Some(Fmu {
                    c,
                    decl,
                    sink,
                    _callbacks: cb,
                }),
                messages,
            )
        }
    }

    pub fn new(decl: &'static ModelDeclaration) -> Fmu {
        Self::try_new(decl, &guid(decl), "file:///tmp/resources")
            .0
            .expect("instantiate")
    }

    /// An instance created with `loggingOn` as given.
    pub fn with_logging(decl: &'static ModelDeclaration, logging_on: bool) -> Fmu {
        let sink = Box::new(LogSink::default());
        let cb = Box::new(callbacks(&sink));
        let name = CString::new("test").unwrap();
        let g = CString::new(guid(decl)).unwrap();
        let r = CString::new("file:///tmp/resources").unwrap();
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            r.as_ptr(),
            &*cb,
            0,
            logging_on as i32,
        );
        assert!(!c.is_null());
        Fmu {
            c,
            decl,
            sink,
            _callbacks: cb,
        }
    }

    /// Every message logged so far: (status, category, message).
    pub fn messages(&self) -> Vec<(i32, String, String)> {
        self.sink.messages.lock().unwrap().clone()
    }

    pub fn clear_log(&self) {
        self.sink.messages.lock().unwrap().clear();
        self.sink.names.lock().unwrap().clear();
    }

    /// Frees the instance now (Drop then does nothing).
    pub fn free(&mut self) {
        fmi2FreeInstance(self.c);
        self.c = std::ptr::null_mut();
    }

    /// Value references of all variables of a type.
    pub fn vrs_of(&self, ty: VarType) -> Vec<u32> {
        self.decl
            .variables
            .iter()
            .filter(|v| v.var_type == ty)
            .map(|v| v.value_reference)
            .collect()
    }

    /// All Real, Integer and Boolean values (as f64), or None if a getter refuses.
    pub fn try_all_values(&self) -> Option<Vec<f64>> {
        let reals = self.vrs_of(VarType::Real);
        let ints = self.vrs_of(VarType::Integer);
        let bools = self.vrs_of(VarType::Boolean);
        let mut r = vec![0.0; reals.len()];
        let mut i = vec![0i32; ints.len()];
        let mut b = vec![0i32; bools.len()];
        let ok = fmi2GetReal(self.c, reals.as_ptr(), reals.len(), r.as_mut_ptr()) == fmi2Status::fmi2OK
            && fmi2GetInteger(self.c, ints.as_ptr(), ints.len(), i.as_mut_ptr()) == fmi2Status::fmi2OK
            && fmi2GetBoolean(self.c, bools.as_ptr(), bools.len(), b.as_mut_ptr()) == fmi2Status::fmi2OK;
        ok.then(|| {
            r.into_iter()
                .chain(i.into_iter().map(f64::from))
                .chain(b.into_iter().map(f64::from))
                .collect()
        })
    }

    /// setupExperiment(start 0, no stop time), enter and exit initialisation mode.
    pub fn init_default(&self) {
        self.init(&[]);
    }

    /// Steps `n` times by `h` from `t`, asserting fmi2OK; returns the end time.
    pub fn run(&self, mut t: f64, h: f64, n: usize) -> f64 {
        for _ in 0..n {
            assert_eq!(self.step(t, h), fmi2Status::fmi2OK, "step at {t}: {:?}", self.errors());
            t += h;
        }
        t
    }

    /// Saves the current FMU state.
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2GetFMUstate(self.c, &mut s),
            fmi2Status::fmi2OK,
            "{:?}",
            self.errors()
        );
        s
    }

    /// Serializes a state of this instance.
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(self.c, s, &mut size), fmi2Status::fmi2OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size),
            fmi2Status::fmi2OK
        );
        bytes
    }

    /// Deserializes into a new state of this instance (status and state).
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let status = fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut s);
        (status, s)
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.decl
            .by_name(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    }

    pub fn init(&self, start_values: &[(&str, f64)]) {
        assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), fmi2Status::fmi2OK);
        for (name, v) in start_values {
            self.set_any(name, *v);
        }
        assert_eq!(
            fmi2EnterInitializationMode(self.c),
            fmi2Status::fmi2OK,
            "{:?}",
            self.errors()
        );
        assert_eq!(
            fmi2ExitInitializationMode(self.c),
            fmi2Status::fmi2OK,
            "{:?}",
            self.errors()
        );
    }

    /// Sets a variable by name whatever its type (Booleans and Integers from the real value).
    pub fn set_any(&self, name: &str, v: f64) {
        use pneumatic_robot::models::variables::VarType;
        let var = self.decl.by_name(name).unwrap_or_else(|| panic!("no variable {name}"));
        let vr = [var.value_reference];
        let status = match var.var_type {
            VarType::Real => fmi2SetReal(self.c, vr.as_ptr(), 1, &v),
            VarType::Integer => fmi2SetInteger(self.c, vr.as_ptr(), 1, &(v as i32)),
            VarType::Boolean => fmi2SetBoolean(self.c, vr.as_ptr(), 1, &((v != 0.0) as i32)),
        };
        assert_eq!(status, fmi2Status::fmi2OK, "set {name}: {:?}", self.errors());
    }

    pub fn set(&self, name: &str, v: f64) -> fmi2Status {
        let vr = [self.vr(name)];
        fmi2SetReal(self.c, vr.as_ptr(), 1, &v)
    }

    pub fn get(&self, name: &str) -> f64 {
        let vr = [self.vr(name)];
        let mut v = f64::NAN;
        assert_eq!(
            fmi2GetReal(self.c, vr.as_ptr(), 1, &mut v),
            fmi2Status::fmi2OK,
            "get {name}: {:?}",
            self.errors()
        );
        v
    }

    pub fn get_all_reals(&self) -> Vec<f64> {
        use pneumatic_robot::models::variables::VarType;
        let vrs: Vec<u32> = self
            .decl
            .variables
            .iter()
            .filter(|v| v.var_type == VarType::Real)
            .map(|v| v.value_reference)
            .collect();
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(
            fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
            fmi2Status::fmi2OK
        );
        out
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        fmi2DoStep(self.c, t, h, 1)
    }

    pub fn errors(&self) -> Vec<String> {
        self.sink
            .messages
            .lock()
            .unwrap()
            .iter()
            .filter(|m| m.0 >= 3)
            .map(|m| m.2.clone())
            .collect()
    }

    pub fn last_error(&self) -> String {
        self.errors().last().cloned().unwrap_or_default()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        fmi2FreeInstance(self.c);
    }
}

// The instance and its log are owned by the Fmu and used by one thread at a time.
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

/// Keeps the panics injected by `pneumatic_robot::fmi2::testing` out of the test output (with
/// RUST_BACKTRACE set each would print a backtrace); every other panic is reported as usual.
pub fn quiet_injected_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let text = info
                .payload()
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| info.payload().downcast_ref::<&str>().copied())
                .unwrap_or("");
            if !text.contains("panic injected by pneumatic_robot::fmi2::testing") {
                default(info);
            }
        }));
    });
}
