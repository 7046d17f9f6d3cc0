//! The FMI 2.0 Model Exchange state machine (standard §3.2.3), table-driven as
//! fmi_state_table.rs does for co-simulation: every function that takes an instance (41 of the
//! 44) is called in every reachable state of a Model Exchange instance of all three FMUs, on a
//! fresh instance per pair.
//!
//! Reachable states: instantiated, initializationMode, eventMode, continuousTimeMode,
//! terminated, error, fatal. The co-simulation functions (fmi2DoStep, fmi2CancelStep, the
//! fmi2Get*Status family, fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives) are refused
//! in every state of a Model Exchange instance with fmi2Error and a message naming the
//! interface mismatch.
//!
//! Expected: the call is either allowed by the standard and gives its documented status, or it
//! is answered with fmi2Error and a logged message, after which the instance is in the error
//! state (a fatal instance stays fatal).
//!
//! The allowed-state table is written out here from the standard (FMI 2.0 §3.2.3 and the
//! masks of the FMI reference FMUs), independently of `src/fmi2/state_machine.rs`:
//!
//! | function | allowed in |
//! |---|---|
//! | fmi2SetDebugLogging, fmi2Reset, FMU-state functions | all but fatal |
//! | fmi2FreeInstance | all |
//! | fmi2SetupExperiment, fmi2EnterInitializationMode | instantiated |
//! | fmi2ExitInitializationMode | initializationMode (then eventMode) |
//! | fmi2Terminate | eventMode, continuousTimeMode |
//! | fmi2Get{Real,Integer,Boolean,String}, fmi2GetDirectionalDerivative | initializationMode, eventMode, continuousTimeMode, terminated, error |
//! | fmi2Set{Real,Integer,Boolean,String} | instantiated, initializationMode, eventMode, continuousTimeMode |
//! | fmi2EnterEventMode | eventMode, continuousTimeMode |
//! | fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode | eventMode |
//! | fmi2CompletedIntegratorStep, fmi2SetContinuousStates | continuousTimeMode |
//! | fmi2SetTime | eventMode, continuousTimeMode |
//! | fmi2GetEventIndicators, fmi2GetContinuousStates | initializationMode, eventMode, continuousTimeMode, terminated, error |
//! | fmi2GetDerivatives | eventMode, continuousTimeMode, terminated, error |
//! | fmi2GetNominalsOfContinuousStates | instantiated, eventMode, continuousTimeMode, terminated, error |
//! | co-simulation functions | none (refused: wrong interface) |

mod common;

use common::Fmu;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot::models::variables::{Causality, ModelDeclaration, VarType, Variable};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
    Fatal,
}

const STATES: [S; 7] = [
    S::Instantiated,
    S::InitializationMode,
    S::EventMode,
    S::ContinuousTimeMode,
    S::Terminated,
    S::Error,
    S::Fatal,
];

impl S {
    fn fmi(self) -> FmiState {
        match self {
            S::Instantiated => FmiState::Instantiated,
            S::InitializationMode => FmiState::InitializationMode,
            S::EventMode => FmiState::EventMode,
            S::ContinuousTimeMode => FmiState::ContinuousTimeMode,
            S::Terminated => FmiState::Terminated,
            S::Error => FmiState::Error,
            S::Fatal => FmiState::Fatal,
        }
    }
}

use S::*;

/// An instance in a given state, with what the calls need (as in fmi_state_table.rs), and the
/// continuous states after initialisation (to pass to fmi2SetContinuousStates).
struct Setup {
    fmu: Fmu,
    saved: fmi2FMUstate,
    bytes: Vec<u8>,
    x0: Vec<f64>,
    real_vr: u32,
    input_vr: u32,
    input_start: f64,
    int_vr: u32,
    bool_vr: u32,
    /// A (derivative or output, state or input) pair for fmi2GetDirectionalDerivative.
    unknown_vr: u32,
    known_vr: u32,
}

fn first(decl: &ModelDeclaration, f: impl Fn(&Variable) -> bool) -> u32 {
    decl.variables.iter().find(|v| f(v)).expect("variable").value_reference
}

/// The continuous states of a freshly initialised ME instance.
fn initial_states(decl: &'static ModelDeclaration) -> Vec<f64> {
    let fmu = Fmu::new_me(decl);
    fmu.init_default();
    fmu.states()
}

fn reach(decl: &'static ModelDeclaration, state: S, x0: &[f64]) -> Setup {
    common::quiet_injected_panics();
    let fmu = Fmu::new_me(decl);
    let saved = fmu.get_state();
    let bytes = fmu.serialize(saved);
    let input = decl
        .variables
        .iter()
        .find(|v| v.causality == Causality::Input)
        .expect("every FMU has an input");
    match state {
        Instantiated => {}
        InitializationMode => {
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        }
        _ => {
            fmu.init_default();
            assert_eq!(fmu.fmi_state(), Some(FmiState::EventMode));
            match state {
                EventMode => {}
                ContinuousTimeMode => {
                    assert_eq!(fmu.new_discrete_states().0, fmi2OK);
                    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
                }
                Terminated => assert_eq!(fmu.terminate(), fmi2OK),
                // A real failure (a non-finite time), not an illegal call.
                Error => assert_eq!(fmu.set_time(f64::NAN), fmi2Error),
                Fatal => {
                    assert!(fmu.panic_on_next_call());
                    assert_eq!(fmu.get_reals(&[0], &mut [0.0]), fmi2Fatal);
                }
                _ => unreachable!(),
            }
        }
    }
    assert_eq!(fmu.fmi_state(), Some(state.fmi()), "reaching {state:?}");
    fmu.clear_log();
    let (unknown_vr, known_vr) = match decl.states.first() {
        Some(s) => (s.derivative, s.state),
        None => (first(decl, |v| v.causality == Causality::Output), input.value_reference),
    };
    Setup {
        saved,
        bytes,
        x0: x0.to_vec(),
        real_vr: first(decl, |v| v.var_type == VarType::Real),
        input_vr: input.value_reference,
        input_start: input.start.unwrap_or(0.0),
        int_vr: first(decl, |v| v.var_type == VarType::Integer),
        bool_vr: first(decl, |v| v.var_type == VarType::Boolean),
        unknown_vr,
        known_vr,
        fmu,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Outcome {
    /// This status, and then this state (None: unchanged).
    Status(fmi2Status, Option<S>),
    /// fmi2GetDirectionalDerivative: fmi2OK if the model description says it is provided;
    /// otherwise fmi2Error naming `providesDirectionalDerivative = false`, then the error state.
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

const ALIVE: &[S] = &[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];
const ALL: &[S] = &[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
    Fatal,
];
const GETTABLE: &[S] = &[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error];
const SETTABLE: &[S] = &[Instantiated, InitializationMode, EventMode, ContinuousTimeMode];
const EVENT_OR_CONT: &[S] = &[EventMode, ContinuousTimeMode];
/// The co-simulation functions: nowhere in a Model Exchange instance.
const CS_ONLY: &[S] = &[];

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
            outcome: Status(fmi2OK, Some(EventMode)),
            call: |s| Some(s.fmu.exit_initialization_mode()),
        },
        Func {
            name: "fmi2Terminate",
            allowed: EVENT_OR_CONT,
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
            allowed: GETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.get_reals(&[s.real_vr], &mut [f64::NAN])),
        },
        Func {
            name: "fmi2GetInteger",
            allowed: GETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.get_integers(&[s.int_vr], &mut [0])),
        },
        Func {
            name: "fmi2GetBoolean",
            allowed: GETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.get_booleans(&[s.bool_vr], &mut [0])),
        },
        Func {
            name: "fmi2GetString",
            allowed: GETTABLE,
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
            allowed: GETTABLE,
            outcome: Directional,
            call: |s| {
                let mut dv = f64::NAN;
                Some(unsafe {
                    fmi2GetDirectionalDerivative(s.fmu.c(), &s.unknown_vr, 1, &s.known_vr, 1, &1.0, &mut dv)
                })
            },
        },
        // Co-simulation functions.
        Func {
            name: "fmi2SetRealInputDerivatives",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| Some(unsafe { fmi2SetRealInputDerivatives(s.fmu.c(), &s.input_vr, 1, &1, &0.0) }),
        },
        Func {
            name: "fmi2GetRealOutputDerivatives",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| {
                let mut v = 0.0;
                Some(unsafe { fmi2GetRealOutputDerivatives(s.fmu.c(), &s.real_vr, 1, &1, &mut v) })
            },
        },
        Func {
            name: "fmi2DoStep",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| Some(s.fmu.step(0.0, 1e-3)),
        },
        Func {
            name: "fmi2CancelStep",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| Some(s.fmu.cancel_step()),
        },
        Func {
            name: "fmi2GetStatus",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| {
                let mut v = fmi2Fatal;
                Some(unsafe { fmi2GetStatus(s.fmu.c(), fmi2DoStepStatus, &mut v) })
            },
        },
        Func {
            name: "fmi2GetRealStatus",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| {
                let mut v = f64::NAN;
                Some(unsafe { fmi2GetRealStatus(s.fmu.c(), fmi2LastSuccessfulTime, &mut v) })
            },
        },
        Func {
            name: "fmi2GetIntegerStatus",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| {
                let mut v = 0;
                Some(unsafe { fmi2GetIntegerStatus(s.fmu.c(), fmi2DoStepStatus, &mut v) })
            },
        },
        Func {
            name: "fmi2GetBooleanStatus",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| {
                let mut v = fmi2True;
                Some(unsafe { fmi2GetBooleanStatus(s.fmu.c(), fmi2Terminated, &mut v) })
            },
        },
        Func {
            name: "fmi2GetStringStatus",
            allowed: CS_ONLY,
            outcome: ok,
            call: |s| {
                let mut v: fmi2String = std::ptr::null();
                Some(unsafe { fmi2GetStringStatus(s.fmu.c(), fmi2PendingStatus, &mut v) })
            },
        },
        // Model Exchange functions.
        Func {
            name: "fmi2EnterEventMode",
            allowed: EVENT_OR_CONT,
            outcome: Status(fmi2OK, Some(EventMode)),
            call: |s| Some(s.fmu.enter_event_mode()),
        },
        Func {
            name: "fmi2NewDiscreteStates",
            allowed: &[EventMode],
            outcome: ok,
            call: |s| {
                let (status, info) = s.fmu.new_discrete_states();
                if status == fmi2OK {
                    assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
                    assert_eq!(info.terminateSimulation, fmi2False);
                    // True at the closed loop's controller samples (tests/fmi_me_driver.rs).
                    assert!([fmi2False, fmi2True].contains(&info.valuesOfContinuousStatesChanged), "written");
                    assert_eq!(info.nominalsOfContinuousStatesChanged, fmi2False);
                    assert_ne!(info.nextEventTimeDefined, -1, "written");
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2EnterContinuousTimeMode",
            allowed: &[EventMode],
            outcome: Status(fmi2OK, Some(ContinuousTimeMode)),
            call: |s| Some(s.fmu.enter_continuous_time_mode()),
        },
        Func {
            name: "fmi2CompletedIntegratorStep",
            allowed: &[ContinuousTimeMode],
            outcome: ok,
            call: |s| {
                let (status, enter, terminate) = s.fmu.completed_integrator_step();
                if status == fmi2OK {
                    assert_eq!((enter, terminate), (fmi2False, fmi2False));
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2SetTime",
            allowed: EVENT_OR_CONT,
            outcome: ok,
            call: |s| Some(s.fmu.set_time(0.0)),
        },
        Func {
            name: "fmi2SetContinuousStates",
            allowed: &[ContinuousTimeMode],
            outcome: ok,
            call: |s| Some(s.fmu.set_continuous_states(&s.x0)),
        },
        Func {
            name: "fmi2GetContinuousStates",
            allowed: GETTABLE,
            outcome: ok,
            call: |s| {
                let mut x = vec![f64::NAN; s.fmu.nx()];
                let status = s.fmu.get_continuous_states(&mut x);
                if status == fmi2OK {
                    assert_eq!(x, s.x0, "the initial states");
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2GetDerivatives",
            allowed: &[EventMode, ContinuousTimeMode, Terminated, Error],
            outcome: ok,
            call: |s| {
                let mut dx = vec![f64::NAN; s.fmu.nx()];
                let status = s.fmu.get_derivatives(&mut dx);
                if status == fmi2OK {
                    assert!(dx.iter().all(|v| v.is_finite()), "{dx:?}");
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2GetEventIndicators",
            allowed: GETTABLE,
            outcome: ok,
            call: |s| {
                let mut z = vec![f64::NAN; s.fmu.ni()];
                let status = s.fmu.get_event_indicators(&mut z);
                if status == fmi2OK {
                    assert!(z.iter().all(|v| v.is_finite()), "{z:?}");
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2GetNominalsOfContinuousStates",
            allowed: &[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error],
            outcome: ok,
            call: |s| {
                let mut n = vec![f64::NAN; s.fmu.nx()];
                let status = s.fmu.get_nominals(&mut n);
                if status == fmi2OK {
                    assert!(n.iter().all(|v| v.is_finite() && *v > 0.0), "{n:?}");
                }
                Some(status)
            },
        },
    ]
}

/// The co-simulation functions (refused with an interface message, not a sequence message).
fn is_cs_only(f: &Func) -> bool {
    f.allowed.is_empty()
}

#[test]
fn every_function_in_every_reachable_model_exchange_state() {
    let funcs = functions();
    assert_eq!(funcs.len() + 3, 44, "41 functions take an instance");
    assert_eq!(funcs.iter().filter(|f| is_cs_only(f)).count(), 9);
    let mut pairs = 0;
    let mut allowed_pairs = 0;
    for decl in all_declarations() {
        let x0 = initial_states(decl);
        assert_eq!(x0.len(), decl.states.len());
        for f in &funcs {
            for state in STATES {
                let mut s = reach(decl, state, &x0);
                let status = (f.call)(&mut s);
                let ctx = format!("{} (ME) {} in {state:?}", decl.info.model_identifier, f.name);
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
                        Outcome::Directional => {
                            if decl.info.provides_directional_derivative {
                                assert_eq!(status, Some(fmi2OK), "{ctx}: {:?}", s.fmu.errors());
                                assert_eq!(s.fmu.fmi_state(), Some(state.fmi()), "{ctx}");
                            } else {
                                assert_eq!(status, Some(fmi2Error), "{ctx}");
                                let last = s.fmu.last_error();
                                assert!(last.contains("providesDirectionalDerivative = false"), "{ctx}: {last}");
                                assert_eq!(s.fmu.fmi_state(), Some(FmiState::Error), "{ctx}");
                            }
                        }
                    }
                } else {
                    assert_eq!(status, Some(fmi2Error), "{ctx} must be refused");
                    let last = s.fmu.last_error();
                    let why = if is_cs_only(f) {
                        "illegal call: a CoSimulation function, but this instance was instantiated for ModelExchange"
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
        "ME state table: {pairs} function x state pairs tested ({} functions x {} states x {} FMUs), {allowed_pairs} allowed, {} refused",
        funcs.len(),
        STATES.len(),
        all_declarations().len(),
        pairs - allowed_pairs
    );
    assert_eq!(pairs, 41 * 7 * 3);
}

/// The event iteration and continuous-time mode alternate as often as the importer likes;
/// an illegal call in continuous-time mode leads to the error state and fmi2Reset recovers.
#[test]
fn event_and_continuous_time_mode_alternate_and_reset_recovers() {
    for decl in all_declarations() {
        let x0 = initial_states(decl);
        let s = reach(decl, ContinuousTimeMode, &x0);
        for k in 1..=3 {
            assert_eq!(s.fmu.set_time(k as f64 * 1e-5), fmi2OK);
            assert_eq!(s.fmu.enter_event_mode(), fmi2OK);
            assert_eq!(s.fmu.enter_event_mode(), fmi2OK, "again: allowed in event mode");
            assert_eq!(s.fmu.new_discrete_states().0, fmi2OK);
            assert_eq!(s.fmu.new_discrete_states().0, fmi2OK, "a second iteration");
            assert_eq!(s.fmu.enter_continuous_time_mode(), fmi2OK);
        }
        assert_eq!(s.fmu.new_discrete_states().0, fmi2Error, "not in continuous-time mode");
        assert!(s.fmu.last_error().contains("illegal call sequence"));
        assert_eq!(s.fmu.fmi_state(), Some(FmiState::Error));
        assert_eq!(s.fmu.reset(), fmi2OK);
        s.fmu.init_default();
        assert_eq!(s.fmu.fmi_state(), Some(FmiState::EventMode));
        assert_eq!(s.fmu.states(), x0);
    }
}

/// Every function answers fmi2Fatal when a panic happens inside it, in a Model Exchange
/// instance too (the panic comes before the state machine, so the CS functions also answer
/// fmi2Fatal); afterwards only fmi2FreeInstance is accepted.
#[test]
fn a_panic_inside_any_function_of_an_me_instance_is_answered_with_fatal() {
    let funcs = functions();
    for decl in all_declarations() {
        let x0 = initial_states(decl);
        for f in &funcs {
            let state = f.allowed.iter().copied().find(|s| *s != Fatal).unwrap_or(EventMode);
            let mut s = reach(decl, state, &x0);
            assert!(s.fmu.panic_on_next_call());
            let status = (f.call)(&mut s);
            let ctx = format!("{} (ME) {} in {state:?}", decl.info.model_identifier, f.name);
            if f.name == "fmi2FreeInstance" {
                assert!(status.is_none() && s.fmu.c().is_null(), "{ctx}");
                continue;
            }
            assert_eq!(status, Some(fmi2Fatal), "{ctx}");
            assert_eq!(s.fmu.fmi_state(), Some(FmiState::Fatal), "{ctx}");
            assert_eq!(s.fmu.enter_event_mode(), fmi2Error, "{ctx}");
            assert_eq!(s.fmu.reset(), fmi2Error, "{ctx}");
            s.fmu.free();
        }
    }
}
