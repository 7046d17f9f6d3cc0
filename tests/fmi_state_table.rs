//! The FMI 2.0 state machines (standard §3.2.3 Model Exchange, §4.2.4 Co-Simulation),
//! table-driven: every function that takes an instance (41 of the 44; fmi2GetTypesPlatform,
//! fmi2GetVersion and fmi2Instantiate do not) is called in every reachable state of all three
//! FMUs, on a fresh instance per pair, for both kinds of instance: Model Exchange and
//! Co-Simulation (as tests/fmi3_state_table.rs does for FMI 3.0).
//!
//! Reachable states: instantiated, initializationMode, terminated, error, fatal; stepComplete
//! (CS); eventMode and continuousTimeMode (ME). Unreachable, by design: stepInProgress
//! (fmi2DoStep is synchronous and never returns fmi2Pending), stepFailed (fmi2DoStep never
//! returns fmi2Discard) and stepCanceled (needs stepInProgress). A failing step answers
//! fmi2Error and enters the error state; so fmi2CancelStep is refused everywhere.
//!
//! Expected: the call is either allowed by the standard and gives its documented status, or it
//! is answered with fmi2Error and a logged message, after which the instance is in the error
//! state (a fatal instance stays fatal): "illegal call sequence", or, for a function of the
//! other interface (the 10 Model Exchange functions on a CS instance, the 9 co-simulation
//! functions on an ME instance), a message naming the interface mismatch. After fmi2Fatal only
//! fmi2FreeInstance is accepted, and it frees the instance.
//!
//! The allowed-state table is written out here from the standard (and the masks of the FMI
//! reference FMUs), independently of `src/fmi2/state_table.rs` (I instantiated, Init
//! initializationMode, SC stepComplete, EM eventMode, CT continuousTimeMode, T terminated,
//! E error; "alive" = all but fatal):
//!
//! | function | allowed in |
//! |---|---|
//! | fmi2SetDebugLogging, fmi2Reset, FMU-state functions | alive |
//! | fmi2FreeInstance | all |
//! | fmi2SetupExperiment, fmi2EnterInitializationMode | I |
//! | fmi2ExitInitializationMode | Init (then SC for CS, EM for ME) |
//! | fmi2Terminate | SC (CS); EM, CT (ME) |
//! | fmi2Get{Real,Integer,Boolean,String}, fmi2GetDirectionalDerivative | Init, SC, EM, CT, T, E |
//! | fmi2Set{Real,Integer,Boolean,String} | I, Init, SC, EM, CT |
//! | fmi2SetRealInputDerivatives (CS) | I, Init, SC (not provided: canInterpolateInputs = false) |
//! | fmi2GetRealOutputDerivatives (CS) | SC, T, E (not provided: maxOutputDerivativeOrder = 0) |
//! | fmi2DoStep (CS) | SC |
//! | fmi2CancelStep (CS) | stepInProgress only: nowhere |
//! | fmi2Get{,Real,Integer,Boolean,String}Status (CS) | SC, T |
//! | fmi2EnterEventMode, fmi2SetTime (ME) | EM, CT |
//! | fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode (ME) | EM |
//! | fmi2CompletedIntegratorStep, fmi2SetContinuousStates (ME) | CT |
//! | fmi2GetEventIndicators, fmi2GetContinuousStates (ME) | Init, EM, CT, T, E |
//! | fmi2GetDerivatives (ME) | EM, CT, T, E |
//! | fmi2GetNominalsOfContinuousStates (ME) | I, EM, CT, T, E |
//! | ME functions on a CS instance, CS functions on an ME instance | none (wrong interface) |

mod common;

use common::Fmu;
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::model_description::guid;
use pneumatic_robot::fmi2::testing;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot::models::variables::{Causality, ModelDeclaration, VarType, Variable};
use std::ffi::CString;

/// The communication step used everywhere (a whole multiple of the controller's ctrl.Ts).
const H: f64 = 1e-3;

/// The interface an instance was created for (`fmuType` of fmi2Instantiate).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    ModelExchange,
    CoSimulation,
}

const KINDS: [Kind; 2] = [Kind::CoSimulation, Kind::ModelExchange];

impl Kind {
    fn fmu_type(self) -> fmi2TypeRaw {
        match self {
            Kind::ModelExchange => fmi2ModelExchange,
            Kind::CoSimulation => fmi2CoSimulation,
        }
    }
}

/// The reachable states, named as in the table above (F fatal).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    I,
    Init,
    SC,
    EM,
    CT,
    T,
    E,
    F,
}
use S::*;

impl S {
    fn fmi(self) -> FmiState {
        match self {
            I => FmiState::Instantiated,
            Init => FmiState::InitializationMode,
            SC => FmiState::StepMode,
            EM => FmiState::EventMode,
            CT => FmiState::ContinuousTimeMode,
            T => FmiState::Terminated,
            E => FmiState::Error,
            F => FmiState::Fatal,
        }
    }
}

/// The reachable states of an instance of `kind`.
fn states(kind: Kind) -> &'static [S] {
    match kind {
        Kind::CoSimulation => &[I, Init, SC, T, E, F],
        Kind::ModelExchange => &[I, Init, EM, CT, T, E, F],
    }
}

/// An instance in a given state, with what the calls need: a state saved while instantiated
/// and its serialization, the instance's time, the continuous states after initialisation (to
/// pass to fmi2SetContinuousStates) and the value references to use.
struct Setup {
    fmu: Fmu,
    saved: fmi2FMUstate,
    bytes: Vec<u8>,
    time: f64,
    x0: Vec<f64>,
    real_vr: u32,
    input_vr: u32,
    input_start: f64,
    int_vr: u32,
    bool_vr: u32,
    /// An (unknown, known) pair for fmi2GetDirectionalDerivative: CS (an output, an input); ME
    /// (a state derivative, its state), or (an output, an input) for a model without states.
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

fn reach(decl: &'static ModelDeclaration, kind: Kind, state: S, x0: &[f64]) -> Setup {
    common::quiet_injected_panics();
    let fmu = Fmu::of_type(decl, kind.fmu_type(), true);
    let saved = fmu.get_state();
    let bytes = fmu.serialize(saved);
    let input = decl
        .variables
        .iter()
        .find(|v| v.causality == Causality::Input)
        .expect("every FMU has an input");
    let mut time = 0.0;
    match state {
        I => {}
        Init => {
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        }
        _ => {
            fmu.init_default();
            match kind {
                Kind::CoSimulation => time = fmu.run(0.0, H, 1),
                Kind::ModelExchange => assert_eq!(fmu.fmi_state(), Some(FmiState::EventMode)),
            }
            match state {
                SC | EM => {}
                CT => {
                    assert_eq!(fmu.new_discrete_states().0, fmi2OK);
                    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
                }
                T => assert_eq!(fmu.terminate(), fmi2OK),
                // A real failure, not an illegal call: CS a communication point that does not
                // match, ME a non-finite time.
                E if kind == Kind::CoSimulation => assert_eq!(fmu.step(time + 0.5, H), fmi2Error),
                E => assert_eq!(fmu.set_time(f64::NAN), fmi2Error),
                F => {
                    assert!(fmu.panic_on_next_call());
                    assert_eq!(fmu.get_reals(&[0], &mut [0.0]), fmi2Fatal);
                }
                I | Init => unreachable!(),
            }
        }
    }
    assert_eq!(fmu.fmi_state(), Some(state.fmi()), "reaching {state:?} ({kind:?})");
    fmu.clear_log();
    let output_vr = first(decl, |v| {
        v.var_type == VarType::Real && v.causality == Causality::Output
    });
    let (unknown_vr, known_vr) = match (kind, decl.states.first()) {
        (Kind::ModelExchange, Some(s)) => (s.derivative, s.state),
        _ => (output_vr, input.value_reference),
    };
    Setup {
        saved,
        bytes,
        time,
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

/// What an allowed call gives.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Outcome {
    /// This status, and then this state (None: unchanged).
    Status(fmi2Status, Option<S>),
    /// fmi2OK and then, by kind: CS, ME.
    ByKind(S, S),
    /// fmi2Error with a message containing the text (an unsupported optional function), then
    /// the error state.
    Unsupported(&'static str),
    /// fmi2GetDirectionalDerivative: fmi2OK (state unchanged) if the model description says
    /// providesDirectionalDerivative, otherwise fmi2Error naming it, then the error state.
    Directional,
    /// The instance is gone.
    Freed,
}

/// Which instances a function belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Iface {
    Both,
    Me,
    Cs,
}

struct Func {
    name: &'static str,
    iface: Iface,
    allowed: &'static [S],
    outcome: Outcome,
    call: fn(&mut Setup) -> Option<fmi2Status>,
}

const ALIVE: &[S] = &[I, Init, SC, EM, CT, T, E];
const ALL: &[S] = &[I, Init, SC, EM, CT, T, E, F];
const GETTABLE: &[S] = &[Init, SC, EM, CT, T, E];
const SETTABLE: &[S] = &[I, Init, SC, EM, CT];
const STATUS: &[S] = &[SC, T];
const EVENT_OR_CONT: &[S] = &[EM, CT];
const ME_GETTABLE: &[S] = &[Init, EM, CT, T, E];

/// Whether `f` is allowed in `state` of an instance of `kind`.
fn allowed(f: &Func, kind: Kind, state: S) -> bool {
    let iface_ok = match f.iface {
        Iface::Both => true,
        Iface::Me => kind == Kind::ModelExchange,
        Iface::Cs => kind == Kind::CoSimulation,
    };
    iface_ok && f.allowed.contains(&state)
}

/// The message of a refused call: the interface mismatch, or the call sequence.
fn refusal(f: &Func, kind: Kind) -> &'static str {
    match (f.iface, kind) {
        (Iface::Me, Kind::CoSimulation) => {
            "illegal call: a ModelExchange function, but this instance was instantiated for CoSimulation"
        }
        (Iface::Cs, Kind::ModelExchange) => {
            "illegal call: a CoSimulation function, but this instance was instantiated for ModelExchange"
        }
        _ => "illegal call sequence",
    }
}

fn functions() -> Vec<Func> {
    use Outcome::*;
    let ok = Status(fmi2OK, None);
    // The calls go through the safe Fmu methods where there is one. The `unsafe` blocks pass
    // s.fmu.c(), a live instance (each pair gets a fresh one; fmi2FreeInstance is the last call
    // made on it), and pointers to locals or fields of `s`, each valid for the count announced.
    vec![
        Func {
            name: "fmi2SetDebugLogging",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(s.fmu.set_debug_logging(true, &[])),
        },
        Func {
            name: "fmi2FreeInstance",
            iface: Iface::Both,
            allowed: ALL,
            outcome: Freed,
            call: |s| {
                s.fmu.free();
                None
            },
        },
        Func {
            name: "fmi2SetupExperiment",
            iface: Iface::Both,
            allowed: &[I],
            outcome: ok,
            call: |s| Some(s.fmu.setup_experiment(Some(1e-6), 0.0, Some(1.0))),
        },
        Func {
            name: "fmi2EnterInitializationMode",
            iface: Iface::Both,
            allowed: &[I],
            outcome: Status(fmi2OK, Some(Init)),
            call: |s| Some(s.fmu.enter_initialization_mode()),
        },
        Func {
            name: "fmi2ExitInitializationMode",
            iface: Iface::Both,
            allowed: &[Init],
            outcome: ByKind(SC, EM),
            call: |s| Some(s.fmu.exit_initialization_mode()),
        },
        Func {
            name: "fmi2Terminate",
            iface: Iface::Both,
            // SC is reachable by CS instances only, EM and CT by ME instances only
            allowed: &[SC, EM, CT],
            outcome: Status(fmi2OK, Some(T)),
            call: |s| Some(s.fmu.terminate()),
        },
        Func {
            name: "fmi2Reset",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Status(fmi2OK, Some(I)),
            call: |s| Some(s.fmu.reset()),
        },
        Func {
            name: "fmi2GetReal",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.get_reals(&[s.real_vr], &mut [f64::NAN])),
        },
        Func {
            name: "fmi2GetInteger",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.get_integers(&[s.int_vr], &mut [0])),
        },
        Func {
            name: "fmi2GetBoolean",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.get_booleans(&[s.bool_vr], &mut [0])),
        },
        Func {
            name: "fmi2GetString",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: ok,
            call: |s| {
                let mut v: fmi2String = std::ptr::null();
                Some(unsafe { fmi2GetString(s.fmu.c(), &s.real_vr, 0, &mut v) })
            },
        },
        Func {
            name: "fmi2SetReal",
            iface: Iface::Both,
            allowed: SETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.set_reals(&[s.input_vr], &[s.input_start])),
        },
        Func {
            name: "fmi2SetInteger",
            iface: Iface::Both,
            allowed: SETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.set_integers(&[], &[])),
        },
        Func {
            name: "fmi2SetBoolean",
            iface: Iface::Both,
            allowed: SETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.set_booleans(&[], &[])),
        },
        Func {
            name: "fmi2SetString",
            iface: Iface::Both,
            allowed: SETTABLE,
            outcome: ok,
            call: |s| {
                let v: fmi2String = std::ptr::null();
                Some(unsafe { fmi2SetString(s.fmu.c(), &s.real_vr, 0, &v) })
            },
        },
        Func {
            name: "fmi2GetFMUstate",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut st: fmi2FMUstate = std::ptr::null_mut();
                Some(s.fmu.get_state_into(&mut st))
            },
        },
        Func {
            name: "fmi2SetFMUstate",
            iface: Iface::Both,
            allowed: ALIVE,
            // the saved state was taken while instantiated
            outcome: Status(fmi2OK, Some(I)),
            call: |s| Some(s.fmu.set_state(s.saved)),
        },
        Func {
            name: "fmi2FreeFMUstate",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(s.fmu.free_state(&mut s.saved)),
        },
        Func {
            name: "fmi2SerializedFMUstateSize",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(s.fmu.serialized_size(s.saved).0),
        },
        Func {
            name: "fmi2SerializeFMUstate",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut buffer = vec![0u8; s.bytes.len()];
                Some(s.fmu.serialize_into(s.saved, &mut buffer))
            },
        },
        Func {
            name: "fmi2DeSerializeFMUstate",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(s.fmu.deserialize(&s.bytes).0),
        },
        Func {
            name: "fmi2GetDirectionalDerivative",
            iface: Iface::Both,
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
            iface: Iface::Cs,
            allowed: SETTABLE,
            outcome: Unsupported("canInterpolateInputs = false"),
            call: |s| Some(unsafe { fmi2SetRealInputDerivatives(s.fmu.c(), &s.input_vr, 1, &1, &0.0) }),
        },
        Func {
            name: "fmi2GetRealOutputDerivatives",
            iface: Iface::Cs,
            allowed: &[SC, T, E],
            outcome: Unsupported("maxOutputDerivativeOrder = 0"),
            call: |s| {
                let mut v = 0.0;
                Some(unsafe { fmi2GetRealOutputDerivatives(s.fmu.c(), &s.real_vr, 1, &1, &mut v) })
            },
        },
        Func {
            name: "fmi2DoStep",
            iface: Iface::Cs,
            allowed: &[SC],
            outcome: ok,
            call: |s| Some(s.fmu.step(s.time, H)),
        },
        Func {
            name: "fmi2CancelStep",
            iface: Iface::Cs,
            allowed: &[], // stepInProgress only, which is unreachable
            outcome: ok,
            call: |s| Some(s.fmu.cancel_step()),
        },
        Func {
            name: "fmi2GetStatus",
            iface: Iface::Cs,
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
            iface: Iface::Cs,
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
            iface: Iface::Cs,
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
            iface: Iface::Cs,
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
            iface: Iface::Cs,
            allowed: STATUS,
            outcome: Status(fmi2Discard, None),
            call: |s| {
                let mut v: fmi2String = std::ptr::null();
                Some(unsafe { fmi2GetStringStatus(s.fmu.c(), fmi2PendingStatus, &mut v) })
            },
        },
        // Model Exchange functions.
        Func {
            name: "fmi2EnterEventMode",
            iface: Iface::Me,
            allowed: EVENT_OR_CONT,
            outcome: Status(fmi2OK, Some(EM)),
            call: |s| Some(s.fmu.enter_event_mode()),
        },
        Func {
            name: "fmi2NewDiscreteStates",
            iface: Iface::Me,
            allowed: &[EM],
            outcome: ok,
            call: |s| {
                let (status, info) = s.fmu.new_discrete_states();
                if status == fmi2OK {
                    assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
                    assert_eq!(info.terminateSimulation, fmi2False);
                    // True at the closed loop's controller samples (tests/fmi_me_driver.rs).
                    assert!(
                        [fmi2False, fmi2True].contains(&info.valuesOfContinuousStatesChanged),
                        "written"
                    );
                    assert_eq!(info.nominalsOfContinuousStatesChanged, fmi2False);
                    assert_ne!(info.nextEventTimeDefined, -1, "written");
                }
                Some(status)
            },
        },
        Func {
            name: "fmi2EnterContinuousTimeMode",
            iface: Iface::Me,
            allowed: &[EM],
            outcome: Status(fmi2OK, Some(CT)),
            call: |s| Some(s.fmu.enter_continuous_time_mode()),
        },
        Func {
            name: "fmi2CompletedIntegratorStep",
            iface: Iface::Me,
            allowed: &[CT],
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
            iface: Iface::Me,
            allowed: EVENT_OR_CONT,
            outcome: ok,
            call: |s| Some(s.fmu.set_time(s.time)),
        },
        Func {
            name: "fmi2SetContinuousStates",
            iface: Iface::Me,
            allowed: &[CT],
            outcome: ok,
            call: |s| Some(s.fmu.set_continuous_states(&s.x0)),
        },
        Func {
            name: "fmi2GetContinuousStates",
            iface: Iface::Me,
            allowed: ME_GETTABLE,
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
            iface: Iface::Me,
            allowed: &[EM, CT, T, E],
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
            iface: Iface::Me,
            allowed: ME_GETTABLE,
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
            iface: Iface::Me,
            allowed: &[I, EM, CT, T, E],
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

#[test]
fn every_function_in_every_reachable_state() {
    let funcs = functions();
    assert_eq!(funcs.len() + 3, 44, "41 functions take an instance");
    let mut names: Vec<&str> = funcs.iter().map(|f| f.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), 41, "no function twice");
    assert_eq!(funcs.iter().filter(|f| f.iface == Iface::Me).count(), 10);
    assert_eq!(funcs.iter().filter(|f| f.iface == Iface::Cs).count(), 9);
    let mut pairs = 0;
    let mut allowed_pairs = 0;
    for decl in all_declarations() {
        let x0 = initial_states(decl);
        assert_eq!(x0.len(), decl.states.len());
        for kind in KINDS {
            for f in &funcs {
                for &state in states(kind) {
                    let mut s = reach(decl, kind, state, &x0);
                    let status = (f.call)(&mut s);
                    let ctx = format!("{} {kind:?} {} in {state:?}", decl.info.model_identifier, f.name);
                    pairs += 1;
                    if allowed(f, kind, state) {
                        allowed_pairs += 1;
                        let expect_ok_then = |next: S| {
                            assert_eq!(status, Some(fmi2OK), "{ctx}: {:?}", s.fmu.messages());
                            assert_eq!(s.fmu.fmi_state(), Some(next.fmi()), "{ctx}");
                            assert!(s.fmu.errors().is_empty(), "{ctx}: {:?}", s.fmu.errors());
                        };
                        match f.outcome {
                            Outcome::Freed => assert!(status.is_none() && s.fmu.c().is_null(), "{ctx}"),
                            Outcome::Status(expected, next) => {
                                assert_eq!(status, Some(expected), "{ctx}: {:?}", s.fmu.messages());
                                let next = next.unwrap_or(state);
                                assert_eq!(s.fmu.fmi_state(), Some(next.fmi()), "{ctx}");
                                assert!(s.fmu.errors().is_empty(), "{ctx}: {:?}", s.fmu.errors());
                            }
                            Outcome::ByKind(cs, _) if kind == Kind::CoSimulation => expect_ok_then(cs),
                            Outcome::ByKind(_, me) => expect_ok_then(me),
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
                        assert!(
                            last.starts_with(&format!("{}: ", f.name)) && last.contains(refusal(f, kind)),
                            "{ctx}: {last}"
                        );
                        let after = if state == F { FmiState::Fatal } else { FmiState::Error };
                        assert_eq!(s.fmu.fmi_state(), Some(after), "{ctx}");
                    }
                }
            }
        }
    }
    println!(
        "state table: {pairs} function x state pairs tested ({} functions x (6 CS + 7 ME) states x {} FMUs), {allowed_pairs} allowed, {} refused",
        funcs.len(),
        all_declarations().len(),
        pairs - allowed_pairs
    );
    assert_eq!(pairs, 41 * (6 + 7) * 3);
}

/// An illegal call is not only refused: the instance is then in the error state, where only
/// the error row of the table is accepted, and fmi2Reset recovers it completely.
#[test]
fn an_illegal_call_leads_to_the_error_state_and_reset_recovers() {
    for decl in all_declarations() {
        let s = reach(decl, Kind::CoSimulation, SC, &[]);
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

/// The event iteration and continuous-time mode alternate as often as the importer likes;
/// an illegal call in continuous-time mode leads to the error state and fmi2Reset recovers.
#[test]
fn event_and_continuous_time_mode_alternate_and_reset_recovers() {
    for decl in all_declarations() {
        let x0 = initial_states(decl);
        let s = reach(decl, Kind::ModelExchange, CT, &x0);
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

/// Every function that takes an instance answers fmi2Fatal when a panic happens inside it (the
/// test hook makes the next call panic in its `catch_unwind` frame, before the state machine,
/// so the functions of the other interface answer fmi2Fatal too); nothing unwinds into the
/// caller, the panic is logged, every later call is refused, and fmi2FreeInstance still frees.
#[test]
fn a_panic_inside_any_function_is_answered_with_fatal() {
    let funcs = functions();
    let mut n = 0;
    for decl in all_declarations() {
        let x0 = initial_states(decl);
        for kind in KINDS {
            for f in &funcs {
                // a state where the call would be allowed, else (a function of the other
                // interface, fmi2CancelStep) one after initialisation
                let state = states(kind)
                    .iter()
                    .copied()
                    .find(|&st| st != F && allowed(f, kind, st))
                    .unwrap_or(match kind {
                        Kind::CoSimulation => SC,
                        Kind::ModelExchange => EM,
                    });
                let mut s = reach(decl, kind, state, &x0);
                assert!(s.fmu.panic_on_next_call());
                let status = (f.call)(&mut s);
                let ctx = format!("{} {kind:?} {} in {state:?}", decl.info.model_identifier, f.name);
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
                assert!(s.fmu.last_error().contains("illegal call sequence"), "{ctx}");
                assert_eq!(s.fmu.enter_event_mode(), fmi2Error, "{ctx}");
                s.fmu.free();
            }
        }
    }
    assert_eq!(n, 41 * 2 * 3);
    println!("panic hook: {n} (function, kind, FMU) triples answered fmi2Fatal (fmi2FreeInstance: freed)");
}

/// fmi2Instantiate with a panic after the instance was built: NULL, and the panic is reported
/// through the logger.
#[test]
fn a_panic_inside_instantiate_gives_null() {
    common::quiet_injected_panics();
    for decl in all_declarations() {
        for kind in KINDS {
            let sink = common::LogSink::default();
            let cb = common::callbacks(&sink);
            let name = CString::new("panicking").unwrap();
            let guid = CString::new(guid(decl)).unwrap();
            let uri = CString::new("file:///tmp").unwrap();
            // SAFETY: the strings and callbacks live through the call; no instance outlives it
            // (the panic frees it), so the sink is not used afterwards.
            let c = unsafe {
                testing::instantiate_with_panic(name.as_ptr(), kind.fmu_type(), guid.as_ptr(), uri.as_ptr(), &cb, 1)
            };
            assert!(c.is_null(), "{kind:?}");
            let messages = sink.messages.lock().unwrap();
            assert!(
                messages
                    .iter()
                    .any(|m| m.0 == fmi2Fatal as i32 && m.2.contains("fmi2Instantiate: internal error (panic")),
                "{kind:?}: {messages:?}"
            );
        }
    }
    // The same arguments without the hook give an instance: the NULL came from the panic.
    let decl = all_declarations()[0];
    for kind in KINDS {
        let fmu = Fmu::of_type(decl, kind.fmu_type(), true);
        assert!(!fmu.c().is_null());
    }
}

/// The unreachable states stay unreachable: no call in this file ever got fmi2Pending, and a
/// step that fails gives fmi2Error (the error state), never fmi2Discard (stepFailed).
#[test]
fn steps_never_pend_and_failures_are_errors_not_discards() {
    for decl in all_declarations() {
        let s = reach(decl, Kind::CoSimulation, SC, &[]);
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
