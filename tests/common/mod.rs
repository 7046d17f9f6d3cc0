//! Helpers for driving the FMUs through their exported C functions from Rust tests.
#![allow(dead_code)]

use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::model_description::guid;
use pneumatic_robot::models::variables::ModelDeclaration;
use std::ffi::{c_char, CStr, CString};
use std::sync::Mutex;

/// Messages the logger received, with their status and category.
#[derive(Default)]
pub struct LogSink {
    pub messages: Mutex<Vec<(i32, String, String)>>,
}

/// Logger with the five fixed arguments. The FMU calls it through the variadic
/// `fmi2CallbackLogger` type with no variadic arguments, which on the C ABIs we build for
/// passes exactly these five (Rust cannot define a variadic function on stable).
extern "C" fn record(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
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
