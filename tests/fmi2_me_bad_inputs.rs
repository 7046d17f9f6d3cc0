//! Bad inputs to the Model Exchange functions (all three FMUs, ME instances), as
//! fmi2_bad_inputs.rs does for co-simulation. Each gets fmi2Error and a logged message that
//! starts with the function's name and names the problem; the instance's values (every Real,
//! Integer and Boolean, and the continuous states) are unchanged, and output arrays are not
//! written.
//!
//! | bad input | answer |
//! |---|---|
//! | fmi2SetTime(NaN, ±inf) | Error "time ... is not finite" |
//! | fmi2SetContinuousStates with a NaN or ±inf in any position | Error "x[k] (<state>) = ... is not finite; no state was set"; the states read back unchanged |
//! | nx / ni too small, too big, or 0 for a model with states, to each array function | Error "nx = .., but this model has .." (ni likewise) |
//! | NULL array with nx / ni > 0 | Error "... is NULL but n elements were announced"; NULL with 0 for the controller (no states, no indicators) is fmi2OK |
//! | fmi2NewDiscreteStates(NULL) | Error "eventInfo is NULL" |
//! | fmi2CompletedIntegratorStep with NULL enterEventMode or terminateSimulation | Error naming them |
//! | a tunable parameter set in continuousTimeMode | Error "... is a tunable parameter: in Continuous-Time Mode only inputs can be set"; in eventMode accepted |
//! | a fixed parameter set after initialisation (eventMode, continuousTimeMode) | Error "... is a fixed parameter" |
//! | fmi2Instantiate with fmuType 2 or -1 | NULL + message (fmi2_bad_inputs.rs) |

mod fmi2_common;

use fmi2_common::Fmu;
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variability, Variable};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;

/// An ME instance in continuous-time mode a little after the start (t = 1e-5, states moved
/// by one Euler step, so they differ from the start values), or in event mode.
fn me_instance(decl: &'static ModelDeclaration, continuous: bool) -> Fmu {
    let fmu = Fmu::new_me(decl);
    fmu.init_default();
    assert_eq!(fmu.new_discrete_states().0, fmi2OK);
    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
    let x = fmu.states();
    let dx = fmu.derivatives();
    let h = 1e-5;
    assert_eq!(fmu.set_time(h), fmi2OK);
    let moved: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
    assert_eq!(fmu.set_continuous_states(&moved), fmi2OK);
    if !continuous {
        assert_eq!(fmu.enter_event_mode(), fmi2OK);
    }
    fmu.clear_log();
    fmu
}

/// Everything an importer can read: all values and the continuous states.
fn everything(fmu: &Fmu) -> Vec<u64> {
    let mut v = fmu.try_all_values().expect("getters answer");
    v.extend(fmu.states());
    v.iter().map(|x| x.to_bits()).collect()
}

/// An instance of [`me_instance`] with what a refusal is checked against: its state and
/// everything it let read, both from before the refused call.
struct Prepared {
    fmu: Fmu,
    saved: fmi2FMUstate,
    before: Vec<u64>,
}

fn prepared(decl: &'static ModelDeclaration, continuous: bool) -> Prepared {
    let fmu = me_instance(decl, continuous);
    let saved = fmu.get_state();
    let before = everything(&fmu);
    Prepared { fmu, saved, before }
}

impl Prepared {
    /// A refusal: fmi2Error, an error message `<function>: ...<text>...`, nothing changed;
    /// then the instance is put back into `saved` (which restores its mode).
    fn refused(&self, status: fmi2Status, function: &str, text: &str) {
        let fmu = &self.fmu;
        fmu.assert_refused(status, function, text);
        assert_eq!(fmu.fmi_state(), Some(FmiState::Error));
        assert_eq!(everything(fmu), self.before, "{function}: {text}: values changed");
        assert_eq!(fmu.set_state(self.saved), fmi2OK);
        fmu.clear_log();
    }
}

#[test]
fn non_finite_time_is_refused() {
    for decl in all_declarations() {
        for continuous in [false, true] {
            let p = prepared(decl, continuous);
            let fmu = &p.fmu;
            for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let status = fmu.set_time(t);
                p.refused(status, "fmi2SetTime", &format!("time {t} is not finite"));
            }
            assert_eq!(fmu.set_time(2e-5), fmi2OK, "a finite time is taken");
            assert_eq!(fmu.get("time"), 2e-5);
        }
    }
}

#[test]
fn non_finite_states_are_refused_and_nothing_is_set() {
    let mut n = 0;
    for decl in all_declarations() {
        let p = prepared(decl, true);
        let fmu = &p.fmu;
        let x = fmu.states();
        for k in 0..x.len() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                // every other state changed too: none of them may be taken
                let mut y: Vec<f64> = x.iter().map(|v| v * 1.001 + 1e-3).collect();
                y[k] = bad;
                let status = fmu.set_continuous_states(&y);
                let name = &decl.variables[decl.states[k].state as usize].name;
                p.refused(
                    status,
                    "fmi2SetContinuousStates",
                    &format!("x[{k}] ({name}) = {bad} is not finite; no state was set"),
                );
                assert_eq!(fmu.states(), x);
                n += 1;
            }
        }
    }
    assert!(n >= 2 * 7 * 3);
}

/// The ME array functions, each with an array of the given length announced as its length.
const ARRAY_FUNCTIONS: [&str; 5] = [
    "fmi2SetContinuousStates",
    "fmi2GetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetNominalsOfContinuousStates",
];

/// Calls an array function with `values` (input) or into `values` (output).
fn call_array(fmu: &Fmu, function: &str, values: &mut [f64]) -> fmi2Status {
    match function {
        "fmi2SetContinuousStates" => fmu.set_continuous_states(values),
        "fmi2GetContinuousStates" => fmu.get_continuous_states(values),
        "fmi2GetDerivatives" => fmu.get_derivatives(values),
        "fmi2GetEventIndicators" => fmu.get_event_indicators(values),
        "fmi2GetNominalsOfContinuousStates" => fmu.get_nominals(values),
        _ => unreachable!(),
    }
}

#[test]
fn wrong_array_lengths_are_refused() {
    let mut n = 0;
    for decl in all_declarations() {
        let p = prepared(decl, true);
        let fmu = &p.fmu;
        let x = fmu.states();
        for function in ARRAY_FUNCTIONS {
            let (what, expected) = if function == "fmi2GetEventIndicators" {
                ("ni", fmu.ni())
            } else {
                ("nx", fmu.nx())
            };
            let mut wrong = vec![expected + 1, expected + 7];
            if expected > 0 {
                wrong.extend([expected - 1, 1, 0]);
            }
            wrong.dedup();
            for len in wrong.into_iter().filter(|&l| l != expected) {
                // An output array must not be written; an input array holds valid states.
                let mut values: Vec<f64> = (0..len).map(|k| x.get(k).copied().unwrap_or(0.5)).collect();
                let sentinel = values.clone();
                let status = call_array(fmu, function, &mut values);
                assert_eq!(values, sentinel, "{function} wrote into a refused array");
                p.refused(
                    status,
                    function,
                    &format!("{what} = {len}, but this model has {expected}"),
                );
                n += 1;
            }
            // the right length is accepted
            let mut values: Vec<f64> = if function == "fmi2SetContinuousStates" {
                x.clone()
            } else {
                vec![f64::NAN; expected]
            };
            assert_eq!(
                call_array(fmu, function, &mut values),
                fmi2OK,
                "{function}: {:?}",
                fmu.errors()
            );
            assert!(values.iter().all(|v| v.is_finite()));
        }
    }
    println!("ME array lengths: {n} wrong nx/ni refused");
}

#[test]
fn null_arrays_are_refused_unless_empty() {
    for decl in all_declarations() {
        let p = prepared(decl, true);
        let fmu = &p.fmu;
        let (nx, ni) = (fmu.nx(), fmu.ni());
        let null = std::ptr::null_mut::<f64>();
        let replay = |function: &str| -> fmi2Status {
            // SAFETY: a live instance; the NULL arrays are what is tested (checked before use).
            unsafe {
                match function {
                    "fmi2SetContinuousStates" => fmi2SetContinuousStates(fmu.c(), null, nx),
                    "fmi2GetContinuousStates" => fmi2GetContinuousStates(fmu.c(), null, nx),
                    "fmi2GetDerivatives" => fmi2GetDerivatives(fmu.c(), null, nx),
                    "fmi2GetEventIndicators" => fmi2GetEventIndicators(fmu.c(), null, ni),
                    _ => fmi2GetNominalsOfContinuousStates(fmu.c(), null, nx),
                }
            }
        };
        for function in ARRAY_FUNCTIONS {
            let n = if function == "fmi2GetEventIndicators" { ni } else { nx };
            let what = if function == "fmi2SetContinuousStates" {
                "x"
            } else {
                "the array"
            };
            let status = replay(function);
            if n == 0 {
                assert_eq!(status, fmi2OK, "{function}(NULL, 0): {:?}", fmu.errors());
            } else {
                p.refused(
                    status,
                    function,
                    &format!("{what} is NULL but {n} elements were announced"),
                );
            }
        }
    }
}

#[test]
fn null_event_info_and_step_flags_are_refused() {
    for decl in all_declarations() {
        let p = prepared(decl, false);
        let fmu = &p.fmu;
        // SAFETY: a live instance; the NULL event info is what is tested.
        let status = unsafe { fmi2NewDiscreteStates(fmu.c(), std::ptr::null_mut()) };
        p.refused(status, "fmi2NewDiscreteStates", ": eventInfo is NULL");

        let p = prepared(decl, true);
        let fmu = &p.fmu;
        let mut flag = -1;
        for (enter, terminate) in [
            (std::ptr::null_mut(), &mut flag as *mut fmi2Boolean),
            (&mut flag as *mut fmi2Boolean, std::ptr::null_mut()),
            (std::ptr::null_mut(), std::ptr::null_mut()),
        ] {
            // SAFETY: a live instance, NULL or a pointer to a local boolean.
            let status = unsafe { fmi2CompletedIntegratorStep(fmu.c(), fmi2True, enter, terminate) };
            p.refused(
                status,
                "fmi2CompletedIntegratorStep",
                "enterEventMode or terminateSimulation is NULL",
            );
            assert_eq!(flag, -1, "nothing written");
        }
    }
}

fn parameters(decl: &'static ModelDeclaration, variability: Variability) -> Vec<&'static Variable> {
    decl.variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter && v.variability == variability && v.var_type == VarType::Real)
        .collect()
}

/// A value near `v`'s start that its range allows.
fn nearby(v: &Variable) -> f64 {
    let start = v.start.unwrap_or(0.0);
    let x = if start == 0.0 { 1e-3 } else { start * 1.01 };
    if v.max.is_some_and(|m| x > m) {
        start * 0.99
    } else {
        x
    }
}

#[test]
fn tunable_parameters_wait_for_event_mode() {
    let mut n = 0;
    for decl in all_declarations() {
        let tunables = parameters(decl, Variability::Tunable);
        for v in tunables.iter().take(5) {
            let p = prepared(decl, true);
            let fmu = &p.fmu;
            let x = nearby(v);
            let status = fmu.set_reals(&[v.value_reference], &[x]);
            p.refused(
                status,
                "fmi2SetReal",
                &format!(
                    "{} is a tunable parameter: in Continuous-Time Mode only inputs can be set",
                    v.name
                ),
            );
            // In event mode it is taken.
            assert_eq!(fmu.enter_event_mode(), fmi2OK);
            assert_eq!(
                fmu.set_reals(&[v.value_reference], &[x]),
                fmi2OK,
                "{}: {:?}",
                v.name,
                fmu.errors()
            );
            assert_eq!(fmu.get(&v.name), x);
            assert_eq!(fmu.new_discrete_states().0, fmi2OK);
            assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
            n += 1;
        }
        // Inputs are set in continuous-time mode.
        let fmu = me_instance(decl, true);
        let input = decl.variables.iter().find(|v| v.causality == Causality::Input).unwrap();
        assert_eq!(
            fmu.set_reals(&[input.value_reference], &[input.start.unwrap_or(0.0)]),
            fmi2OK
        );
    }
    assert!(n >= 5, "tunable parameters tried: {n}");
}

#[test]
fn fixed_parameters_are_refused_after_initialisation() {
    for decl in all_declarations() {
        let fixed = parameters(decl, Variability::Fixed);
        assert!(!fixed.is_empty(), "{}", decl.info.model_identifier);
        for continuous in [false, true] {
            let p = prepared(decl, continuous);
            let fmu = &p.fmu;
            for v in fixed.iter().take(5) {
                let status = fmu.set_reals(&[v.value_reference], &[nearby(v)]);
                p.refused(
                    status,
                    "fmi2SetReal",
                    &format!(
                        "{} is a fixed parameter: it can only be set before initialisation mode is left",
                        v.name
                    ),
                );
            }
        }
    }
}

/// After a refused call the values are those at the time of the error: in continuous-time
/// mode those of the time and states the solver set last, so fmi2GetReal of a state variable
/// agrees with fmi2GetContinuousStates (the outputs follow the states lazily, and the error
/// state must not freeze them at an older point).
#[test]
fn after_an_error_the_outputs_follow_the_states_set_last() {
    for decl in all_declarations().into_iter().filter(|d| !d.states.is_empty()) {
        let fmu = me_instance(decl, true); // states set, outputs not yet read
        assert_eq!(fmu.set_time(f64::NAN), fmi2Error);
        assert_eq!(fmu.fmi_state(), Some(FmiState::Error));
        let x = fmu.states();
        for (k, s) in decl.states.iter().enumerate() {
            let name = &decl.variables[s.state as usize].name;
            assert_eq!(fmu.get(name).to_bits(), x[k].to_bits(), "{name}");
        }
        assert_eq!(fmu.get("time"), 1e-5);
    }
}
