//! The FMI 2.0 co-simulation state machine (standard §4.2.4), table-driven: every function that
//! takes an instance (41 of the 44; fmi2GetTypesPlatform, fmi2GetVersion and fmi2Instantiate do
//! not) is called in every reachable state of all three FMUs, on a fresh co-simulation
//! instance per pair. The 10 Model Exchange functions are refused in every state of a
//! co-simulation instance (fmi_me_state_table.rs has the table of Model Exchange instances).
//!
//! Reachable states: instantiated, initializationMode, stepComplete, terminated, error, fatal.
//! Unreachable, by design: stepInProgress (fmi2DoStep is synchronous and never returns
//! fmi2Pending), stepFailed (fmi2DoStep never returns fmi2Discard) and stepCanceled (needs
//! stepInProgress). A failing step answers fmi2Error and enters the error state; so
//! fmi2CancelStep is refused everywhere.
//!
//! Expected: the call is either allowed by the standard and gives its documented status, or it
//! is answered with fmi2Error and a logged message containing "illegal call sequence", after
//! which the instance is in the error state (a fatal instance stays fatal). After fmi2Fatal only
//! fmi2FreeInstance is accepted, and it frees the instance.
//!
//! The allowed-state table is written out here from the standard (and the masks of the FMI
//! reference FMUs), independently of `src/fmi2/state_machine.rs`.

mod common;

use common::Fmu;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::testing;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot::models::variables::{Causality, ModelDeclaration, VarType};
use std::ffi::CString;

/// The communication step used everywhere (a whole multiple of the controller's ctrl.Ts).
const H: f64 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
    Fatal,
}

const STATES: [S; 6] = [
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::Terminated,
    S::Error,
    S::Fatal,
];

impl S {
    fn fmi(self) -> FmiState {
        match self {
            S::Instantiated => FmiState::Instantiated,
            S::InitializationMode => FmiState::InitializationMode,
            S::StepComplete => FmiState::StepMode,
            S::Terminated => FmiState::Terminated,
            S::Error => FmiState::Error,
            S::Fatal => FmiState::Fatal,
        }
    }
}

use S::*;

/// An instance in a given state, with what the calls need: a state saved while instantiated
/// and its serialization, the instance's time and the value references to use.
struct Setup {
    fmu: Fmu,
    saved: fmi2FMUstate,
    bytes: Vec<u8>,
    time: f64,
    real_vr: u32,
    /// An output (an unknown of fmi2GetDirectionalDerivative; the input is its known).
    output_vr: u32,
    input_vr: u32,
    input_start: f64,
    int_vr: u32,
    bool_vr: u32,
}

fn first(decl: &ModelDeclaration, f: impl Fn(&pneumatic_robot::models::variables::Variable) -> bool) -> u32 {
    decl.variables.iter().find(|v| f(v)).expect("variable").value_reference
}

fn reach(decl: &'static ModelDeclaration, state: S) -> Setup {
    common::quiet_injected_panics();
    let fmu = Fmu::new(decl);
    let saved = fmu.get_state();
    let bytes = fmu.serialize(saved);
    let input = decl
        .variables
        .iter()
        .find(|v| v.causality == Causality::Input)
        .expect("every FMU has an input");
    let mut time = 0.0;
    match state {
        Instantiated => {}
        InitializationMode => {
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        }
        StepComplete | Terminated | Error | Fatal => {
            fmu.init_default();
            time = fmu.run(0.0, H, 1);
            match state {
                Terminated => assert_eq!(fmu.terminate(), fmi2OK),
                // A real failure (the communication point does not match), not an illegal call.
                Error => assert_eq!(fmu.step(time + 0.5, H), fmi2Error),
                Fatal => {
                    assert!(fmu.panic_on_next_call());
                    assert_eq!(fmu.get_reals(&[0], &mut [0.0]), fmi2Fatal);
                }
                _ => {}
            }
        }
    }
    assert_eq!(fmu.fmi_state(), Some(state.fmi()), "reaching {state:?}");
    fmu.clear_log();
    Setup {
        saved,
        bytes,
        time,
        real_vr: first(decl, |v| v.var_type == VarType::Real),
        output_vr: first(decl, |v| {
            v.var_type == VarType::Real && v.causality == Causality::Output
        }),
        input_vr: input.value_reference,
        input_start: input.start.unwrap_or(0.0),
        int_vr: first(decl, |v| v.var_type == VarType::Integer),
        bool_vr: first(decl, |v| v.var_type == VarType::Boolean),
        fmu,
    }
}

/// What an allowed call gives.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Outcome {
    /// This status, and then this state (None: unchanged).
    Status(fmi2Status, Option<S>),
    /// fmi2Error with a message containing the text (an unsupported optional function), then
    /// the error state.
    Unsupported(&'static str),
    /// fmi2GetDirectionalDerivative: fmi2OK (state unchanged) if the model description says
    /// providesDirectionalDerivative, otherwise fmi2Error naming it, then the error state.
    Directional,
    /// The instance is gone.
    Freed,
}

struct Func {
    name: &'static str,
    allowed: &'static [S],
    outcome: Outcome,
    call: fn(&mut Setup) -> Option<fmi2Status>,
}

const ALIVE: &[S] = &[Instantiated, InitializationMode, StepComplete, Terminated, Error];
const ALL: &[S] = &[Instantiated, InitializationMode, StepComplete, Terminated, Error, Fatal];
const AFTER_INIT: &[S] = &[InitializationMode, StepComplete, Terminated, Error];
const SETTABLE: &[S] = &[Instantiated, InitializationMode, StepComplete];
const STATUS: &[S] = &[StepComplete, Terminated];

fn functions() -> Vec<Func> {
    use Outcome::*;
    let ok = Status(fmi2OK, None);
    // The calls go through the safe Fmu methods where there is one. The `unsafe` blocks pass
    // s.fmu.c(), a live instance (each pair gets a fresh one; fmi2FreeInstance is the last call
    // made on it), and pointers to locals or fields of `s`, each valid for the count announced.
    vec![
        Func {
            name: "fmi2SetDebugLogging",
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(s.fmu.set_debug_logging(true, &[])),
        },
        Func {
            name: "fmi2FreeInstance",
            allowed: ALL,
            outcome: Freed,
            call: |s| {
                s.fmu.free();
                None
            },
        },
        Func {
            name: "fmi2SetupExperiment",
            allowed: &[Instantiated],
            outcome: ok,
            call: |s| Some(s.fmu.setup_experiment(Some(1e-6), 0.0, Some(1.0))),
        },
        Func {
            name: "fmi2EnterInitializationMode",
            allowed: &[Instantiated],
            outcome: Status(fmi2OK, Some(InitializationMode)),
            call: |s| Some(s.fmu.enter_initialization_mode()),
        },
        Func {
            name: "fmi2ExitInitializationMode",
            allowed: &[InitializationMode],
            outcome: Status(fmi2OK, Some(StepComplete)),
            call: |s| Some(s.fmu.exit_initialization_mode()),
        },
        Func {
            name: "fmi2Terminate",
            allowed: &[StepComplete],
            outcome: Status(fmi2OK, Some(Terminated)),
            call: |s| Some(s.fmu.terminate()),
        },
        Func {
            name: "fmi2Reset",
            allowed: ALIVE,
            outcome: Status(fmi2OK, Some(Instantiated)),
            call: |s| Some(s.fmu.reset()),
        },
        Func {
            name: "fmi2GetReal",
            allowed: AFTER_INIT,
            outcome: ok,
            call: |s| Some(s.fmu.get_reals(&[s.real_vr], &mut [f64::NAN])),
        },
        Func {
            name: "fmi2GetInteger",
            allowed: AFTER_INIT,
            outcome: ok,
            call: |s| Some(s.fmu.get_integers(&[s.int_vr], &mut [0])),
        },
        Func {
            name: "fmi2GetBoolean",
            allowed: AFTER_INIT,
            outcome: ok,
            call: |s| Some(s.fmu.get_booleans(&[s.bool_vr], &mut [0])),
        },
        Func {
            name: "fmi2GetString",
            allowed: AFTER_INIT,
            outcome: ok,
            call: |s| {
                let mut v: fmi2String = std::ptr::null();
                Some(unsafe { fmi2GetString(s.fmu.c(), &s.real_vr, 0, &mut v) })
            },
        },
        Func {
            name: "fmi2SetReal",
            allowed: SETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.set_reals(&[s.input_vr], &[s.input_start])),
        },
        Func {
            name: "fmi2SetInteger",
            allowed: SETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.set_integers(&[], &[])),
        },
        Func {
            name: "fmi2SetBoolean",
            allowed: SETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.set_booleans(&[], &[])),
        },
        Func {
            name: "fmi2SetString",
            allowed: SETTABLE,
            outcome: ok,
            call: |s| {
                let v: fmi2String = std::ptr::null();
                Some(unsafe { fmi2SetString(s.fmu.c(), &s.real_vr, 0, &v) })
            },
        },
        Func {
            name: "fmi2GetFMUstate",
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut st: fmi2FMUstate = std::ptr::null_mut();
                Some(s.fmu.get_state_into(&mut st))
            },
        },
        Func {
            name: "fmi2SetFMUstate",
            allowed: ALIVE,
            // the saved state was taken while instantiated
            outcome: Status(fmi2OK, Some(Instantiated)),
            call: |s| Some(s.fmu.set_state(s.saved)),
        },
        Func {
            name: "fmi2FreeFMUstate",
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(s.fmu.free_state(&mut s.saved)),
        },
        Func {
            name: "fmi2SerializedFMUstateSize",
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(s.fmu.serialized_size(s.saved).0),
        },
        Func {
            name: "fmi2SerializeFMUstate",
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut buffer = vec![0u8; s.bytes.len()];
                Some(s.fmu.serialize_into(s.saved, &mut buffer))
            },
        },
        Func {
            name: "fmi2DeSerializeFMUstate",
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(s.fmu.deserialize(&s.bytes).0),
        },
        Func {
            name: "fmi2GetDirectionalDerivative",
            allowed: AFTER_INIT,
            outcome: Directional,
            call: |s| {
                let mut dv = 0.0;
                Some(unsafe { fmi2GetDirectionalDerivative(s.fmu.c(), &s.output_vr, 1, &s.input_vr, 1, &1.0, &mut dv) })
            },
        },
        Func {
            name: "fmi2SetRealInputDerivatives",
            allowed: SETTABLE,
            outcome: Unsupported("canInterpolateInputs = false"),
            call: |s| Some(unsafe { fmi2SetRealInputDerivatives(s.fmu.c(), &s.input_vr, 1, &1, &0.0) }),
        },
        Func {
            name: "fmi2GetRealOutputDerivatives",
            allowed: &[StepComplete, Terminated, Error],
            outcome: Unsupported("maxOutputDerivativeOrder = 0"),
            call: |s| {
                let mut v = 0.0;
                Some(unsafe { fmi2GetRealOutputDerivatives(s.fmu.c(), &s.real_vr, 1, &1, &mut v) })
            },
        },
        Func {
            name: "fmi2DoStep",
            allowed: &[StepComplete],
            outcome: ok,
            call: |s| Some(s.fmu.step(s.time, H)),
        },
        Func {
            name: "fmi2CancelStep",
            allowed: &[], // stepInProgress only, which is unreachable
            outcome: ok,
            call: |s| Some(s.fmu.cancel_step()),
        },
        Func {
            name: "fmi2GetStatus",
            allowed: STATUS,
            outcome: ok,
            call: |s| {
                let mut v = fmi2Fatal;
                let status = unsafe { fmi2GetStatus(s.fmu.c(), fmi2DoStepStatus, &mut v) };
                if status == fmi2OK {
                    assert_eq!(v, fmi2OK);
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2GetRealStatus",
            allowed: STATUS,
            outcome: ok,
            call: |s| {
                let mut v = f64::NAN;
                let status = unsafe { fmi2GetRealStatus(s.fmu.c(), fmi2LastSuccessfulTime, &mut v) };
                if status == fmi2OK {
                    assert_eq!(v, s.time);
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2GetIntegerStatus",
            allowed: STATUS,
            // no Integer status kind exists for co-simulation: "not available"
            outcome: Status(fmi2Discard, None),
            call: |s| {
                let mut v = 0;
                Some(unsafe { fmi2GetIntegerStatus(s.fmu.c(), fmi2DoStepStatus, &mut v) })
            },
        },
        Func {
            name: "fmi2GetBooleanStatus",
            allowed: STATUS,
            outcome: ok,
            call: |s| {
                let mut v = fmi2True;
                let status = unsafe { fmi2GetBooleanStatus(s.fmu.c(), fmi2Terminated, &mut v) };
                if status == fmi2OK {
                    assert_eq!(v, fmi2False, "the FMU never asks to terminate");
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2GetStringStatus",
            allowed: STATUS,
            outcome: Status(fmi2Discard, None),
            call: |s| {
                let mut v: fmi2String = std::ptr::null();
                Some(unsafe { fmi2GetStringStatus(s.fmu.c(), fmi2PendingStatus, &mut v) })
            },
        },
        // The 10 Model Exchange functions: refused in a co-simulation instance in every
        // state, with a message naming the interface mismatch.
        Func {
            name: "fmi2EnterEventMode",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.enter_event_mode()),
        },
        Func {
            name: "fmi2NewDiscreteStates",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.new_discrete_states().0),
        },
        Func {
            name: "fmi2EnterContinuousTimeMode",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.enter_continuous_time_mode()),
        },
        Func {
            name: "fmi2CompletedIntegratorStep",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.completed_integrator_step().0),
        },
        Func {
            name: "fmi2SetTime",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.set_time(s.time)),
        },
        Func {
            name: "fmi2SetContinuousStates",
            allowed: &[],
            outcome: ok,
            call: |s| {
                let x = vec![1.0; s.fmu.nx()];
                Some(s.fmu.set_continuous_states(&x))
            },
        },
        Func {
            name: "fmi2GetContinuousStates",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.get_continuous_states(&mut vec![0.0; s.fmu.nx()])),
        },
        Func {
            name: "fmi2GetDerivatives",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.get_derivatives(&mut vec![0.0; s.fmu.nx()])),
        },
        Func {
            name: "fmi2GetEventIndicators",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.get_event_indicators(&mut vec![0.0; s.fmu.ni()])),
        },
        Func {
            name: "fmi2GetNominalsOfContinuousStates",
            allowed: &[],
            outcome: ok,
            call: |s| Some(s.fmu.get_nominals(&mut vec![0.0; s.fmu.nx()])),
        },
    ]
}

/// The functions of Model Exchange only: a co-simulation instance refuses them in every state
/// ("a ModelExchange function, but this instance was instantiated for CoSimulation").
const ME_FUNCTIONS: [&str; 10] = [
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetNominalsOfContinuousStates",
];

#[test]
fn every_function_in_every_reachable_state() {
    let funcs = functions();
    assert_eq!(funcs.len() + 3, 44, "41 functions take an instance");
    let mut pairs = 0;
    let mut allowed_pairs = 0;
    for decl in all_declarations() {
        for f in &funcs {
            for state in STATES {
                let mut s = reach(decl, state);
                let status = (f.call)(&mut s);
                let ctx = format!("{} {} in {state:?}", decl.info.model_identifier, f.name);
                pairs += 1;
                if f.allowed.contains(&state) {
                    allowed_pairs += 1;
                    match f.outcome {
                        Outcome::Freed => assert!(status.is_none() && s.fmu.c().is_null(), "{ctx}"),
                        Outcome::Status(expected, next) => {
                            assert_eq!(status, Some(expected), "{ctx}: {:?}", s.fmu.messages());
                            let next = next.unwrap_or(state);
                            assert_eq!(s.fmu.fmi_state(), Some(next.fmi()), "{ctx}");
                            assert!(s.fmu.errors().is_empty(), "{ctx}: {:?}", s.fmu.errors());
                        }
                        Outcome::Directional if decl.info.provides_directional_derivative => {
                            assert_eq!(status, Some(fmi2OK), "{ctx}: {:?}", s.fmu.errors());
                            assert_eq!(s.fmu.fmi_state(), Some(state.fmi()), "{ctx}");
                        }
                        Outcome::Directional => {
                            assert_eq!(status, Some(fmi2Error), "{ctx}");
                            let last = s.fmu.last_error();
                            assert!(last.contains("providesDirectionalDerivative = false"), "{ctx}: {last}");
                            assert_eq!(s.fmu.fmi_state(), Some(FmiState::Error), "{ctx}");
                        }
                        Outcome::Unsupported(text) => {
                            assert_eq!(status, Some(fmi2Error), "{ctx}");
                            assert!(s.fmu.last_error().contains(text), "{ctx}: {}", s.fmu.last_error());
                            assert_eq!(s.fmu.fmi_state(), Some(FmiState::Error), "{ctx}");
                        }
                    }
                } else {
                    assert_eq!(status, Some(fmi2Error), "{ctx} must be refused");
                    let last = s.fmu.last_error();
                    let why = if ME_FUNCTIONS.contains(&f.name) {
                        "illegal call: a ModelExchange function, but this instance was instantiated for CoSimulation"
                    } else {
                        "illegal call sequence"
                    };
                    assert!(
                        last.starts_with(&format!("{}: ", f.name)) && last.contains(why),
                        "{ctx}: {last}"
                    );
                    let after = if state == Fatal {
                        FmiState::Fatal
                    } else {
                        FmiState::Error
                    };
                    assert_eq!(s.fmu.fmi_state(), Some(after), "{ctx}");
                }
            }
        }
    }
    println!(
        "state table: {pairs} function x state pairs tested ({} functions x {} states x {} FMUs), {allowed_pairs} allowed, {} refused",
        funcs.len(),
        STATES.len(),
        all_declarations().len(),
        pairs - allowed_pairs
    );
    assert_eq!(pairs, 41 * 6 * 3);
}

/// An illegal call is not only refused: the instance is then in the error state, where only
/// the error row of the table is accepted, and fmi2Reset recovers it completely.
#[test]
fn an_illegal_call_leads_to_the_error_state_and_reset_recovers() {
    for decl in all_declarations() {
        let s = reach(decl, StepComplete);
        assert_eq!(s.fmu.enter_initialization_mode(), fmi2Error);
        assert_eq!(s.fmu.step(s.time, H), fmi2Error, "no step after an error");
        assert!(s.fmu.last_error().contains("illegal call sequence"));
        assert_eq!(
            s.fmu.get_reals(&[s.real_vr], &mut [0.0]),
            fmi2OK,
            "getters for diagnosis"
        );
        assert_eq!(s.fmu.reset(), fmi2OK);
        s.fmu.init_default();
        assert_eq!(s.fmu.run(0.0, H, 2), 2.0 * H);
    }
}

/// Every function that takes an instance answers fmi2Fatal when a panic happens inside it (the
/// test hook makes the next call panic in its `catch_unwind` frame); nothing unwinds into the
/// caller, the panic is logged, every later call is refused, and fmi2FreeInstance still frees.
#[test]
fn a_panic_inside_any_function_is_answered_with_fatal() {
    let funcs = functions();
    let mut n = 0;
    for decl in all_declarations() {
        for f in &funcs {
            // a state where the call would be allowed (stepComplete for fmi2CancelStep)
            let state = f.allowed.iter().copied().find(|s| *s != Fatal).unwrap_or(StepComplete);
            let mut s = reach(decl, state);
            assert!(s.fmu.panic_on_next_call());
            let status = (f.call)(&mut s);
            let ctx = format!("{} {} in {state:?}", decl.info.model_identifier, f.name);
            n += 1;
            if f.name == "fmi2FreeInstance" {
                // returns nothing; the unwinding dropped (freed) the instance
                assert!(status.is_none() && s.fmu.c().is_null(), "{ctx}");
                continue;
            }
            assert_eq!(status, Some(fmi2Fatal), "{ctx}");
            assert_eq!(s.fmu.fmi_state(), Some(FmiState::Fatal), "{ctx}");
            let fatal = s.fmu.messages();
            assert!(
                fatal
                    .iter()
                    .any(|m| m.0 == fmi2Fatal as i32 && m.2.contains("internal error (panic")),
                "{ctx}: {fatal:?}"
            );
            // Nothing else is accepted afterwards, not even fmi2Reset.
            assert_eq!(s.fmu.reset(), fmi2Error, "{ctx}");
            assert_eq!(s.fmu.set_debug_logging(true, &[]), fmi2Error, "{ctx}");
            assert!(s.fmu.last_error().contains("illegal call sequence"));
            s.fmu.free();
        }
    }
    println!("panic hook: {n} functions x FMUs answered fmi2Fatal (fmi2FreeInstance: freed)");
}

/// fmi2Instantiate with a panic after the instance was built: NULL, and the panic is reported
/// through the logger.
#[test]
fn a_panic_inside_instantiate_gives_null() {
    common::quiet_injected_panics();
    for decl in all_declarations() {
        let sink = common::LogSink::default();
        let cb = common::callbacks(&sink);
        let name = CString::new("panicking").unwrap();
        let guid = CString::new(pneumatic_robot::fmi2::model_description::guid(decl)).unwrap();
        let uri = CString::new("file:///tmp").unwrap();
        // SAFETY: the strings and callbacks live through the call; no instance outlives it (the
        // panic frees it), so the sink is not used afterwards.
        let c = unsafe {
            testing::instantiate_with_panic(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), uri.as_ptr(), &cb, 1)
        };
        assert!(c.is_null());
        let messages = sink.messages.lock().unwrap();
        assert!(
            messages
                .iter()
                .any(|m| m.0 == fmi2Fatal as i32 && m.2.contains("fmi2Instantiate: internal error (panic")),
            "{messages:?}"
        );
    }
    // The same arguments without the hook give an instance: the NULL came from the panic.
    let decl = all_declarations()[0];
    let fmu = Fmu::new(decl);
    assert!(!fmu.c().is_null());
}

/// The unreachable states stay unreachable: no call in this file ever got fmi2Pending, and a
/// step that fails gives fmi2Error (the error state), never fmi2Discard (stepFailed).
#[test]
fn steps_never_pend_and_failures_are_errors_not_discards() {
    for decl in all_declarations() {
        let s = reach(decl, StepComplete);
        let status = s.fmu.step(s.time, -1.0);
        assert_eq!(status, fmi2Error);
        assert_eq!(s.fmu.fmi_state(), Some(FmiState::Error));
        let mut v = fmi2OK;
        // fmi2GetStatus is not allowed in the error state (stepFailed is where it would be).
        // SAFETY: a live instance and a pointer to a local status.
        let status = unsafe { fmi2GetStatus(s.fmu.c(), fmi2DoStepStatus, &mut v) };
        assert_eq!(status, fmi2Error);
    }
}
