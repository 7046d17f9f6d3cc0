//! FMI 3.0 and FMI 2.0 give bit-identical results (docs/model.md §10): the same models behind both
//! standards' functions, driven with the same inputs and start values, co-simulation and model
//! exchange; array variables get and set in the FMI 3 flattening order; what FMI 3 adds is
//! refused with messages.

mod common;

use common::Fmu;
use pneumatic_robot::fmi2::types::fmi2Status;
use pneumatic_robot::fmi3::exports::*;
use pneumatic_robot::fmi3::model_description::instantiation_token;
use pneumatic_robot::fmi3::types::fmi3Status::{self, *};
use pneumatic_robot::fmi3::types::*;
use pneumatic_robot::fmi3::variables::view;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot::models::variables::{ModelDeclaration, VarType};
use std::ffi::{CStr, CString};
use std::sync::Mutex;

/// The messages an FMI 3 instance logged (the environment pointer points at one of these).
struct Sink(Mutex<Vec<(fmi3Status, String)>>);

unsafe extern "C" fn log_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    _category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: env is the address of a live Sink (set by `Fmu3::new`); message is a C string.
    let sink = &*(env as *const Sink);
    let text = CStr::from_ptr(message).to_string_lossy().into_owned();
    if let Ok(mut m) = sink.0.lock() {
        m.push((status, text));
    }
}

/// An FMI 3 instance through the exported functions.
struct Fmu3 {
    c: fmi3Instance,
    decl: &'static ModelDeclaration,
    sink: Box<Sink>,
}

impl Fmu3 {
    fn new(decl: &'static ModelDeclaration, model_exchange: bool) -> Self {
        let sink = Box::new(Sink(Mutex::new(Vec::new())));
        let name = CString::new("fmi3 test").unwrap();
        let token = CString::new(instantiation_token(decl)).unwrap();
        let env = &*sink as *const Sink as fmi3InstanceEnvironment;
        // SAFETY: valid C strings; the sink outlives the instance (freed in Drop first).
        let c = unsafe {
            if model_exchange {
                fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    std::ptr::null(),
                    fmi3False,
                    fmi3False,
                    env,
                    Some(log_message),
                )
            } else {
                fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    std::ptr::null(),
                    fmi3False,
                    fmi3False,
                    fmi3False,
                    fmi3False,
                    std::ptr::null(),
                    0,
                    env,
                    Some(log_message),
                    None,
                )
            }
        };
        assert!(!c.is_null(), "instantiate: {:?}", sink.0.lock().unwrap());
        Self { c, decl, sink }
    }

    fn errors(&self) -> Vec<String> {
        self.sink.0.lock().unwrap().iter().map(|(_, m)| m.clone()).collect()
    }

    fn init(&self) {
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(self.c, fmi3False, 0.0, 0.0, fmi3False, 0.0),
                fmi3OK
            );
            assert_eq!(fmi3ExitInitializationMode(self.c), fmi3OK, "{:?}", self.errors());
        }
    }

    fn vr(&self, name: &str) -> u32 {
        view(self.decl)
            .by_name(name)
            .unwrap_or_else(|| panic!("no FMI 3 variable {name}"))
            .value_reference
    }

    /// Every Float64 variable, flattened, and the declaration scalars they hold (same order).
    fn all_float64(&self) -> (Vec<f64>, Vec<u32>) {
        let v = view(self.decl);
        let vrs: Vec<u32> = v
            .variables
            .iter()
            .filter(|a| a.var_type == VarType::Real)
            .map(|a| a.value_reference)
            .collect();
        let scalars: Vec<u32> = v
            .variables
            .iter()
            .filter(|a| a.var_type == VarType::Real)
            .flat_map(|a| a.elements.clone())
            .collect();
        let mut values = vec![f64::NAN; scalars.len()];
        // SAFETY: arrays of the announced lengths.
        let status = unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len()) };
        assert_eq!(status, fmi3OK, "{:?}", self.errors());
        (values, scalars)
    }

    fn set_float64(&self, name: &str, values: &[f64]) -> fmi3Status {
        let vr = self.vr(name);
        // SAFETY: arrays of the announced lengths.
        unsafe { fmi3SetFloat64(self.c, &vr, 1, values.as_ptr(), values.len()) }
    }

    fn step(&self, t: f64, h: f64) {
        let (mut event, mut terminate, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
        // SAFETY: a live instance and pointers to locals.
        let status = unsafe {
            fmi3DoStep(
                self.c,
                t,
                h,
                fmi3True,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        assert_eq!(status, fmi3OK, "{:?}", self.errors());
        assert_eq!((event, terminate, early), (fmi3False, fmi3False, fmi3False));
        assert_eq!(last, t + h);
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        // SAFETY: freed once, before the sink.
        unsafe { fmi3FreeInstance(self.c) };
    }
}

fn fmi2_all_reals(fmu: &Fmu, scalars: &[u32]) -> Vec<f64> {
    let mut out = vec![f64::NAN; scalars.len()];
    assert_eq!(fmu.get_reals(scalars, &mut out), fmi2Status::fmi2OK);
    out
}

fn assert_bits_equal(a: &[f64], b: &[f64], what: &str) {
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "{what}: value {k} differs: {x} vs {y}");
    }
}

#[test]
fn co_simulation_is_bit_identical_to_fmi2_for_every_model() {
    for decl in all_declarations() {
        let fmi3 = Fmu3::new(decl, false);
        fmi3.init();
        let fmi2 = Fmu::new(decl);
        assert_eq!(fmi2.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
        assert_eq!(fmi2.enter_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(fmi2.exit_initialization_mode(), fmi2Status::fmi2OK);
        let h = 1e-3;
        for k in 0..100 {
            let t = k as f64 * h;
            if decl.info.model_identifier == "PneumaticRobotPlant" {
                let flows = [2e-3 * (t * 20.0).sin(), -1e-3, 1e-3 * (t * 7.0).cos()];
                assert_eq!(fmi3.set_float64("mdot", &flows), fmi3OK);
                let mdot: Vec<u32> = view(decl).by_name("mdot").unwrap().elements.clone();
                assert_eq!(fmi2.set_reals(&mdot, &flows), fmi2Status::fmi2OK);
            }
            fmi3.step(t, h);
            assert_eq!(fmi2.step(t, h), fmi2Status::fmi2OK);
        }
        let (values3, scalars) = fmi3.all_float64();
        assert_bits_equal(&values3, &fmi2_all_reals(&fmi2, &scalars), decl.info.model_identifier);
    }
}

/// One model-exchange sequence of calls, the same for both standards: explicit Euler steps of
/// 2e-5 s over SetTime/SetContinuousStates/GetDerivatives, with the time events handled.
trait MeCalls {
    fn set_time(&self, t: f64);
    fn set_states(&self, x: &[f64]);
    fn derivatives(&self, n: usize) -> Vec<f64>;
    fn indicators(&self, n: usize) -> Vec<f64>;
    /// Enters event mode (if not in it), updates, enters continuous-time mode; the next event
    /// and whether the continuous states' values changed (the solver must restart).
    fn event(&self, first: bool) -> (Option<f64>, bool);
}

impl MeCalls for Fmu {
    fn set_time(&self, t: f64) {
        assert_eq!(Fmu::set_time(self, t), fmi2Status::fmi2OK);
    }
    fn set_states(&self, x: &[f64]) {
        assert_eq!(self.set_continuous_states(x), fmi2Status::fmi2OK);
    }
    fn derivatives(&self, _n: usize) -> Vec<f64> {
        Fmu::derivatives(self)
    }
    fn indicators(&self, _n: usize) -> Vec<f64> {
        Fmu::indicators(self)
    }
    fn event(&self, first: bool) -> (Option<f64>, bool) {
        if !first {
            assert_eq!(self.enter_event_mode(), fmi2Status::fmi2OK);
        }
        let (status, info) = self.new_discrete_states();
        assert_eq!(status, fmi2Status::fmi2OK);
        assert_eq!(self.enter_continuous_time_mode(), fmi2Status::fmi2OK);
        (
            (info.nextEventTimeDefined != 0).then_some(info.nextEventTime),
            info.valuesOfContinuousStatesChanged != 0,
        )
    }
}

impl MeCalls for Fmu3 {
    fn set_time(&self, t: f64) {
        // SAFETY: a live instance.
        assert_eq!(unsafe { fmi3SetTime(self.c, t) }, fmi3OK);
    }
    fn set_states(&self, x: &[f64]) {
        // SAFETY: x.len() values.
        assert_eq!(unsafe { fmi3SetContinuousStates(self.c, x.as_ptr(), x.len()) }, fmi3OK);
    }
    fn derivatives(&self, n: usize) -> Vec<f64> {
        let mut dx = vec![f64::NAN; n];
        // SAFETY: n values.
        assert_eq!(
            unsafe { fmi3GetContinuousStateDerivatives(self.c, dx.as_mut_ptr(), n) },
            fmi3OK
        );
        dx
    }
    fn indicators(&self, n: usize) -> Vec<f64> {
        let mut z = vec![f64::NAN; n];
        // SAFETY: n values.
        assert_eq!(unsafe { fmi3GetEventIndicators(self.c, z.as_mut_ptr(), n) }, fmi3OK);
        z
    }
    fn event(&self, first: bool) -> (Option<f64>, bool) {
        // SAFETY: a live instance and pointers to locals.
        unsafe {
            if !first {
                assert_eq!(fmi3EnterEventMode(self.c), fmi3OK);
            }
            let (mut a, mut b, mut c, mut d, mut defined, mut next) = (9u8, 9u8, 9u8, 9u8, 9u8, f64::NAN);
            assert_eq!(
                fmi3UpdateDiscreteStates(self.c, &mut a, &mut b, &mut c, &mut d, &mut defined, &mut next),
                fmi3OK
            );
            assert_eq!((a, b, c), (0, 0, 0));
            assert_eq!(fmi3EnterContinuousTimeMode(self.c), fmi3OK);
            ((defined != 0).then_some(next), d != 0)
        }
    }
}

/// Runs the sequence for `t_end` seconds; returns every derivative and indicator it read.
fn run_me(fmu: &dyn MeCalls, x0: Vec<f64>, ni: usize, t_end: f64) -> Vec<f64> {
    let h: f64 = 2e-5;
    let mut x = x0;
    let mut t = 0.0;
    let mut trace = Vec::new();
    let (mut next, mut restart) = fmu.event(true);
    let mut restarts = usize::from(restart);
    while t < t_end {
        let mut step = h;
        if let Some(te) = next {
            step = step.min(te - t);
        }
        fmu.set_time(t);
        fmu.set_states(&x);
        let dx = fmu.derivatives(x.len());
        trace.extend(&dx);
        trace.extend(fmu.indicators(ni));
        for (xi, d) in x.iter_mut().zip(&dx) {
            *xi += step * d;
        }
        t += step;
        if next.is_some_and(|te| t >= te - 1e-15) {
            fmu.set_time(t);
            fmu.set_states(&x);
            (next, restart) = fmu.event(false);
            restarts += usize::from(restart);
        }
    }
    trace.extend(&x);
    // Both standards ask the solver to restart at the same events (the closed loop's samples).
    trace.push(restarts as f64);
    trace
}

#[test]
fn model_exchange_is_bit_identical_to_fmi2_for_plant_and_closed_loop() {
    for decl in [all_declarations()[0], all_declarations()[2]] {
        let fmi3 = Fmu3::new(decl, true);
        fmi3.init();
        let fmi2 = Fmu::new_me(decl);
        assert_eq!(fmi2.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
        assert_eq!(fmi2.enter_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(fmi2.exit_initialization_mode(), fmi2Status::fmi2OK);
        let x0 = fmi2.states();
        let ni = decl.event_indicators;
        let a = run_me(&fmi3, x0.clone(), ni, 0.003);
        let b = run_me(&fmi2, x0, ni, 0.003);
        assert!(a.len() > 1000);
        assert_bits_equal(&a, &b, decl.info.model_identifier);
        let (values3, scalars) = fmi3.all_float64();
        assert_bits_equal(&values3, &fmi2_all_reals(&fmi2, &scalars), decl.info.model_identifier);
    }
}

#[test]
fn arrays_flatten_in_order_and_wrong_counts_types_and_missing_features_are_errors() {
    let decl = all_declarations()[0];
    let fmu = Fmu3::new(decl, false);
    fmu.init();
    // Two arrays in one call: mdot (3 values) then phi_start? (a parameter, not settable now);
    // set mdot and read back mdot and p in one get.
    assert_eq!(fmu.set_float64("mdot", &[1e-3, 2e-3, 3e-3]), fmi3OK);
    let vrs = [fmu.vr("mdot"), fmu.vr("p")];
    let mut out = [f64::NAN; 6];
    // SAFETY: arrays of the announced lengths.
    assert_eq!(
        unsafe { fmi3GetFloat64(fmu.c, vrs.as_ptr(), 2, out.as_mut_ptr(), 6) },
        fmi3OK
    );
    assert_eq!(&out[..3], &[1e-3, 2e-3, 3e-3]);
    assert!(out[3..].iter().all(|p| *p > 1e5 && *p < 8e5), "{out:?}");
    // nValues must be the number of values the references hold.
    // SAFETY: as above (the array holds 6; 5 are announced).
    assert_eq!(
        unsafe { fmi3GetFloat64(fmu.c, vrs.as_ptr(), 2, out.as_mut_ptr(), 5) },
        fmi3Error
    );
    assert!(
        fmu.errors().last().unwrap().contains("hold 6 values, but nValues = 5"),
        "{:?}",
        fmu.errors()
    );
    let fmu = Fmu3::new(decl, false);
    fmu.init();
    // A Float64 variable through the Int32 getter.
    let mut i = [0i32; 3];
    let vr = fmu.vr("mdot");
    // SAFETY: as above.
    assert_eq!(unsafe { fmi3GetInt32(fmu.c, &vr, 1, i.as_mut_ptr(), 3) }, fmi3Error);
    assert!(
        fmu.errors().last().unwrap().contains("is not a Int32 variable"),
        "{:?}",
        fmu.errors()
    );
    // No structural parameters: configuration mode is refused.
    let fresh = Fmu3::new(decl, false);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3EnterConfigurationMode(fresh.c) }, fmi3Error);
    assert!(
        fresh.errors().last().unwrap().contains("no structural parameters"),
        "{:?}",
        fresh.errors()
    );
    // Scheduled execution is not offered.
    let token = CString::new(instantiation_token(decl)).unwrap();
    let name = CString::new("x").unwrap();
    // SAFETY: valid strings; NULL callbacks are allowed.
    let c = unsafe {
        fmi3InstantiateScheduledExecution(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            0,
            0,
            std::ptr::null_mut(),
            None,
            None,
            None,
            None,
        )
    };
    assert!(c.is_null());
    // A wrong token is refused with a message.
    let sink = Sink(Mutex::new(Vec::new()));
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    // SAFETY: as above; the sink outlives the call.
    let c = unsafe {
        fmi3InstantiateModelExchange(
            name.as_ptr(),
            wrong.as_ptr(),
            std::ptr::null(),
            0,
            0,
            &sink as *const Sink as *mut _,
            Some(log_message),
        )
    };
    assert!(c.is_null());
    assert!(sink.0.lock().unwrap()[0].1.contains("matches no model"));
}

#[test]
fn the_fmi3_state_machine_refuses_calls_out_of_order() {
    let decl = all_declarations()[0];
    let fmu = Fmu3::new(decl, false);
    // DoStep before initialisation; an ME function on a CS instance.
    let (mut a, mut b, mut c, mut t) = (0u8, 0u8, 0u8, 0.0);
    // SAFETY: a live instance, pointers to locals.
    assert_eq!(
        unsafe { fmi3DoStep(fmu.c, 0.0, 1e-3, 0, &mut a, &mut b, &mut c, &mut t) },
        fmi3Error
    );
    assert!(fmu.errors().last().unwrap().contains("illegal call sequence"));
    let fmu = Fmu3::new(decl, false);
    fmu.init();
    // SAFETY: as above.
    assert_eq!(unsafe { fmi3SetTime(fmu.c, 0.0) }, fmi3Error);
    assert!(fmu.errors().last().unwrap().contains("ModelExchange function"));
    let fmu = Fmu3::new(decl, true);
    fmu.init();
    // SAFETY: as above.
    assert_eq!(
        unsafe { fmi3DoStep(fmu.c, 0.0, 1e-3, 0, &mut a, &mut b, &mut c, &mut t) },
        fmi3Error
    );
    assert!(fmu.errors().last().unwrap().contains("CoSimulation function"));
}

#[test]
fn fmu_states_round_trip_through_fmi3() {
    let decl = all_declarations()[2];
    let fmu = Fmu3::new(decl, false);
    fmu.init();
    fmu.step(0.0, 1e-3);
    let mut state: fmi3FMUState = std::ptr::null_mut();
    // SAFETY: a live instance, pointer to a local.
    assert_eq!(unsafe { fmi3GetFMUState(fmu.c, &mut state) }, fmi3OK);
    let mut size = 0;
    assert_eq!(unsafe { fmi3SerializedFMUStateSize(fmu.c, state, &mut size) }, fmi3OK);
    let mut bytes = vec![0u8; size];
    assert_eq!(
        unsafe { fmi3SerializeFMUState(fmu.c, state, bytes.as_mut_ptr(), size) },
        fmi3OK
    );
    fmu.step(1e-3, 1e-3);
    let (after, _) = fmu.all_float64();
    let other = Fmu3::new(decl, false);
    let mut restored: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi3DeserializeFMUState(other.c, bytes.as_ptr(), size, &mut restored) },
        fmi3OK
    );
    assert_eq!(
        unsafe { fmi3SetFMUState(other.c, restored) },
        fmi3OK,
        "{:?}",
        other.errors()
    );
    other.step(1e-3, 1e-3);
    assert_bits_equal(&other.all_float64().0, &after, "restored continuation");
    assert_eq!(unsafe { fmi3FreeFMUState(fmu.c, &mut state) }, fmi3OK);
    let _: fmi3Status = fmi3OK;
}
