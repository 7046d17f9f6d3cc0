//! FMI 3.0 and FMI 2.0 give bit-identical results (docs/model.md §10): the same models behind both
//! standards' functions, driven with the same inputs and start values, co-simulation and model
//! exchange; array variables get and set in the FMI 3 flattening order; what FMI 3 adds is
//! refused with messages.

mod fmi2_common;
mod fmi3_common;

use fmi2_common::Fmu;
use fmi3_common::{Fmu3, Kind};
use pneumatic_robot::fmi2::types::fmi2Status;
use pneumatic_robot::fmi3::exports::*;
use pneumatic_robot::fmi3::model_description::instantiation_token;
use pneumatic_robot::fmi3::types::fmi3Status::*;
use pneumatic_robot::fmi3::variables::view;
use pneumatic_robot::models::all_declarations;
use std::ffi::CString;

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
        let fmi3 = Fmu3::new(decl, Kind::CoSimulation);
        fmi3.init();
        let fmi2 = Fmu::new(decl);
        fmi2.init_default();
        let h = 1e-3;
        for k in 0..100 {
            let t = k as f64 * h;
            if decl.info.model_identifier == "PneumaticRobotPlant" {
                let flows = [2e-3 * (t * 20.0).sin(), -1e-3, 1e-3 * (t * 7.0).cos()];
                assert_eq!(fmi3.set_f64(&[fmi3.vr("mdot")], &flows), fmi3OK);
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
        assert_eq!(Fmu3::set_time(self, t), fmi3OK);
    }
    fn set_states(&self, x: &[f64]) {
        assert_eq!(Fmu3::set_states(self, x), fmi3OK);
    }
    fn derivatives(&self, n: usize) -> Vec<f64> {
        let mut dx = vec![f64::NAN; n];
        assert_eq!(Fmu3::derivatives(self, &mut dx), fmi3OK);
        dx
    }
    fn indicators(&self, n: usize) -> Vec<f64> {
        let mut z = vec![f64::NAN; n];
        assert_eq!(self.event_indicators(&mut z), fmi3OK);
        z
    }
    fn event(&self, first: bool) -> (Option<f64>, bool) {
        if !first {
            assert_eq!(self.enter_event_mode(), fmi3OK);
        }
        let (status, u) = self.update_discrete_states_raw();
        assert_eq!(status, fmi3OK);
        assert_eq!((u.need_update, u.terminate, u.nominals_changed), (0, 0, 0));
        assert_eq!(self.enter_continuous_time_mode(), fmi3OK);
        (
            (u.next_event_defined != 0).then_some(u.next_event),
            u.values_changed != 0,
        )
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
        let fmi3 = Fmu3::new(decl, Kind::ModelExchange);
        fmi3.init();
        let fmi2 = Fmu::new_me(decl);
        fmi2.init_default();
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
    let fmu = Fmu3::new(decl, Kind::CoSimulation);
    fmu.init();
    // Two arrays in one call: mdot (3 values) then phi_start? (a parameter, not settable now);
    // set mdot and read back mdot and p in one get.
    assert_eq!(fmu.set_f64(&[fmu.vr("mdot")], &[1e-3, 2e-3, 3e-3]), fmi3OK);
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
    let fmu = Fmu3::new(decl, Kind::CoSimulation);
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
    let fresh = Fmu3::new(decl, Kind::CoSimulation);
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
    let wrong = "{00000000-0000-0000-0000-000000000000}";
    let Err(messages) = Fmu3::try_new(decl, Kind::ModelExchange, wrong, false) else {
        panic!("instantiated with a wrong token");
    };
    assert!(messages[0].1.contains("matches no model"), "{messages:?}");
}

#[test]
fn the_fmi3_state_machine_refuses_calls_out_of_order() {
    let decl = all_declarations()[0];
    let fmu = Fmu3::new(decl, Kind::CoSimulation);
    // DoStep before initialisation; an ME function on a CS instance.
    assert_eq!(fmu.do_step(0.0, 1e-3).0, fmi3Error);
    assert!(fmu.errors().last().unwrap().contains("illegal call sequence"));
    let fmu = Fmu3::new(decl, Kind::CoSimulation);
    fmu.init();
    assert_eq!(fmu.set_time(0.0), fmi3Error);
    assert!(fmu.errors().last().unwrap().contains("ModelExchange function"));
    let fmu = Fmu3::new(decl, Kind::ModelExchange);
    fmu.init();
    assert_eq!(fmu.do_step(0.0, 1e-3).0, fmi3Error);
    assert!(fmu.errors().last().unwrap().contains("CoSimulation function"));
}

#[test]
fn fmu_states_round_trip_through_fmi3() {
    let decl = all_declarations()[2];
    let fmu = Fmu3::new(decl, Kind::CoSimulation);
    fmu.init();
    fmu.step(0.0, 1e-3);
    let mut state = fmu.get_state();
    let bytes = fmu.serialize(state);
    fmu.step(1e-3, 1e-3);
    let (after, _) = fmu.all_float64();
    let other = Fmu3::new(decl, Kind::CoSimulation);
    let (status, restored) = other.deserialize(&bytes);
    assert_eq!(status, fmi3OK, "{:?}", other.errors());
    assert_eq!(other.set_state(restored), fmi3OK, "{:?}", other.errors());
    other.step(1e-3, 1e-3);
    assert_bits_equal(&other.all_float64().0, &after, "restored continuation");
    assert_eq!(fmu.free_state(&mut state), fmi3OK);
}
