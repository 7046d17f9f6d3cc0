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
//! initializationMode, SM stepComplete, EM eventMode, CT continuousTimeMode, T terminated,
//! E error; "alive" = all but fatal):
//!
//! | function | allowed in |
//! |---|---|
//! | fmi2SetDebugLogging, fmi2Reset, FMU-state functions | alive |
//! | fmi2FreeInstance | all |
//! | fmi2SetupExperiment, fmi2EnterInitializationMode | I |
//! | fmi2ExitInitializationMode | Init (then SM for CS, EM for ME) |
//! | fmi2Terminate | SM (CS); EM, CT (ME) |
//! | fmi2Get{Real,Integer,Boolean,String}, fmi2GetDirectionalDerivative | Init, SM, EM, CT, T, E |
//! | fmi2Set{Real,Integer,Boolean,String} | I, Init, SM, EM, CT |
//! | fmi2SetRealInputDerivatives (CS) | I, Init, SM (not provided: canInterpolateInputs = false) |
//! | fmi2GetRealOutputDerivatives (CS) | SM, T, E (not provided: maxOutputDerivativeOrder = 0) |
//! | fmi2DoStep (CS) | SM |
//! | fmi2CancelStep (CS) | stepInProgress only: nowhere |
//! | fmi2Get{,Real,Integer,Boolean,String}Status (CS) | SM, T |
//! | fmi2EnterEventMode, fmi2SetTime (ME) | EM, CT |
//! | fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode (ME) | EM |
//! | fmi2CompletedIntegratorStep, fmi2SetContinuousStates (ME) | CT |
//! | fmi2GetEventIndicators, fmi2GetContinuousStates (ME) | Init, EM, CT, T, E |
//! | fmi2GetDerivatives (ME) | EM, CT, T, E |
//! | fmi2GetNominalsOfContinuousStates (ME) | I, EM, CT, T, E |
//! | ME functions on a CS instance, CS functions on an ME instance | none (wrong interface) |

mod fmi2_common;
mod shared;

use fmi2_common::Fmu;
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variable};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::model_description::guid;
use pneumatic_robot::fmi2::testing;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;
use shared::state_table::{self, ok_then, Func, Iface, Iface::*, Instance, Outcome::*, Seen, S, S::*};
use std::ffi::CString;

/// The communication step used everywhere (a whole multiple of the controller's ctrl.Ts).
const H: f64 = 1e-3;

/// The interface an instance was created for (`fmuType` of fmi2Instantiate).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    ModelExchange,
    CoSimulation,
}

impl Kind {
    fn fmu_type(self) -> fmi2TypeRaw {
        match self {
            Kind::ModelExchange => fmi2ModelExchange,
            Kind::CoSimulation => fmi2CoSimulation,
        }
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

impl Instance for Setup {
    type Kind = Kind;
    type Status = fmi2Status;

    const KINDS: &'static [Kind] = &[Kind::CoSimulation, Kind::ModelExchange];

    fn interface(kind: Kind) -> Iface {
        match kind {
            Kind::ModelExchange => Me,
            Kind::CoSimulation => Cs,
        }
    }

    /// The reachable states of an instance of `kind`.
    fn states(kind: Kind) -> &'static [S] {
        match kind {
            Kind::CoSimulation => &[I, Init, SM, T, E, F],
            Kind::ModelExchange => &[I, Init, EM, CT, T, E, F],
        }
    }

    /// The continuous states of a freshly initialised ME instance.
    fn initial_states(decl: &'static ModelDeclaration) -> Vec<f64> {
        let fmu = Fmu::new_me(decl);
        fmu.init_default();
        fmu.states()
    }

    fn reach(decl: &'static ModelDeclaration, kind: Kind, state: S, x0: &[f64]) -> Setup {
        shared::quiet_injected_panics();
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
                    SM | EM => {}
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

    fn seen(&self) -> Seen {
        Seen {
            state: self.fmu.fmi_state(),
            errors: self.fmu.errors(),
            fatal: self
                .fmu
                .messages()
                .into_iter()
                .filter(|m| m.0 == fmi2Fatal as i32)
                .map(|m| m.2)
                .collect(),
            freed: self.fmu.c().is_null(),
        }
    }

    /// The interface mismatch, or the call sequence.
    fn refusals(f: &Func<Self>, kind: Kind) -> &'static [&'static str] {
        match (f.iface, kind) {
            (Me, Kind::CoSimulation) => {
                &["illegal call: a ModelExchange function, but this instance was instantiated for CoSimulation"]
            }
            (Cs, Kind::ModelExchange) => {
                &["illegal call: a CoSimulation function, but this instance was instantiated for ModelExchange"]
            }
            _ => &["illegal call sequence"],
        }
    }

    fn panic_on_next_call(&self) -> bool {
        self.fmu.panic_on_next_call()
    }

    /// Nothing else is accepted afterwards, not even fmi2Reset; fmi2FreeInstance still frees.
    fn after_fatal(&mut self, ctx: &str) {
        assert_eq!(self.fmu.reset(), fmi2Error, "{ctx}");
        assert_eq!(self.fmu.set_debug_logging(true, &[]), fmi2Error, "{ctx}");
        assert!(self.fmu.last_error().contains("illegal call sequence"), "{ctx}");
        assert_eq!(self.fmu.enter_event_mode(), fmi2Error, "{ctx}");
        self.fmu.free();
    }

    /// The panic hook answers before the state machine, so the functions of the other interface
    /// and fmi2CancelStep (allowed nowhere) are called after initialisation.
    fn panic_state_of_unallowed(kind: Kind) -> Option<S> {
        Some(match kind {
            Kind::CoSimulation => SM,
            Kind::ModelExchange => EM,
        })
    }
}

const ALIVE: &[S] = &[I, Init, SM, EM, CT, T, E];
const ALL: &[S] = &[I, Init, SM, EM, CT, T, E, F];
const GETTABLE: &[S] = &[Init, SM, EM, CT, T, E];
const SETTABLE: &[S] = &[I, Init, SM, EM, CT];
const STATUS: &[S] = &[SM, T];
const EVENT_OR_CONT: &[S] = &[EM, CT];
const ME_GETTABLE: &[S] = &[Init, EM, CT, T, E];

/// The table: function, interface, allowed in, outcome there, and the call.
fn functions() -> Vec<Func<Setup>> {
    let ok = Status(fmi2OK, None);
    let f = Func::<Setup>::new;
    // The calls go through the safe Fmu methods where there is one. The `unsafe` blocks pass
    // s.fmu.c(), a live instance (each pair gets a fresh one; fmi2FreeInstance is the last call
    // made on it), and pointers to locals or fields of `s`, each valid for the count announced.
    vec![
        f("fmi2SetDebugLogging", Both, ALIVE, ok, |s| {
            Some(s.fmu.set_debug_logging(true, &[]))
        }),
        f("fmi2FreeInstance", Both, ALL, Freed, |s| {
            s.fmu.free();
            None
        }),
        f("fmi2SetupExperiment", Both, &[I], ok, |s| {
            Some(s.fmu.setup_experiment(Some(1e-6), 0.0, Some(1.0)))
        }),
        f("fmi2EnterInitializationMode", Both, &[I], ok_then(Init), |s| {
            Some(s.fmu.enter_initialization_mode())
        }),
        // then SM for CS, EM for ME
        f("fmi2ExitInitializationMode", Both, &[Init], ByKind(&[SM, EM]), |s| {
            Some(s.fmu.exit_initialization_mode())
        }),
        // SM is reachable by CS instances only, EM and CT by ME instances only
        f("fmi2Terminate", Both, &[SM, EM, CT], ok_then(T), |s| {
            Some(s.fmu.terminate())
        }),
        f("fmi2Reset", Both, ALIVE, ok_then(I), |s| Some(s.fmu.reset())),
        f("fmi2GetReal", Both, GETTABLE, ok, |s| {
            Some(s.fmu.get_reals(&[s.real_vr], &mut [f64::NAN]))
        }),
        f("fmi2GetInteger", Both, GETTABLE, ok, |s| {
            Some(s.fmu.get_integers(&[s.int_vr], &mut [0]))
        }),
        f("fmi2GetBoolean", Both, GETTABLE, ok, |s| {
            Some(s.fmu.get_booleans(&[s.bool_vr], &mut [0]))
        }),
        f("fmi2GetString", Both, GETTABLE, ok, |s| {
            let mut v: fmi2String = std::ptr::null();
            Some(unsafe { fmi2GetString(s.fmu.c(), &s.real_vr, 0, &mut v) })
        }),
        f("fmi2SetReal", Both, SETTABLE, ok, |s| {
            Some(s.fmu.set_reals(&[s.input_vr], &[s.input_start]))
        }),
        f("fmi2SetInteger", Both, SETTABLE, ok, |s| {
            Some(s.fmu.set_integers(&[], &[]))
        }),
        f("fmi2SetBoolean", Both, SETTABLE, ok, |s| {
            Some(s.fmu.set_booleans(&[], &[]))
        }),
        f("fmi2SetString", Both, SETTABLE, ok, |s| {
            let v: fmi2String = std::ptr::null();
            Some(unsafe { fmi2SetString(s.fmu.c(), &s.real_vr, 0, &v) })
        }),
        f("fmi2GetFMUstate", Both, ALIVE, ok, |s| {
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            Some(s.fmu.get_state_into(&mut st))
        }),
        // the saved state was taken while instantiated
        f("fmi2SetFMUstate", Both, ALIVE, ok_then(I), |s| {
            Some(s.fmu.set_state(s.saved))
        }),
        f("fmi2FreeFMUstate", Both, ALIVE, ok, |s| {
            Some(s.fmu.free_state(&mut s.saved))
        }),
        f("fmi2SerializedFMUstateSize", Both, ALIVE, ok, |s| {
            Some(s.fmu.serialized_size(s.saved).0)
        }),
        f("fmi2SerializeFMUstate", Both, ALIVE, ok, |s| {
            let mut buffer = vec![0u8; s.bytes.len()];
            Some(s.fmu.serialize_into(s.saved, &mut buffer))
        }),
        f("fmi2DeSerializeFMUstate", Both, ALIVE, ok, |s| {
            Some(s.fmu.deserialize(&s.bytes).0)
        }),
        f("fmi2GetDirectionalDerivative", Both, GETTABLE, Directional, |s| {
            let mut dv = f64::NAN;
            Some(unsafe { fmi2GetDirectionalDerivative(s.fmu.c(), &s.unknown_vr, 1, &s.known_vr, 1, &1.0, &mut dv) })
        }),
        // Co-simulation functions.
        f(
            "fmi2SetRealInputDerivatives",
            Cs,
            SETTABLE,
            Unsupported("canInterpolateInputs = false"),
            |s| Some(unsafe { fmi2SetRealInputDerivatives(s.fmu.c(), &s.input_vr, 1, &1, &0.0) }),
        ),
        f(
            "fmi2GetRealOutputDerivatives",
            Cs,
            &[SM, T, E],
            Unsupported("maxOutputDerivativeOrder = 0"),
            |s| {
                let mut v = 0.0;
                Some(unsafe { fmi2GetRealOutputDerivatives(s.fmu.c(), &s.real_vr, 1, &1, &mut v) })
            },
        ),
        f("fmi2DoStep", Cs, &[SM], ok, |s| Some(s.fmu.step(s.time, H))),
        // stepInProgress only, which is unreachable
        f("fmi2CancelStep", Cs, &[], ok, |s| Some(s.fmu.cancel_step())),
        f("fmi2GetStatus", Cs, STATUS, ok, |s| {
            let mut v = fmi2Fatal;
            let status = unsafe { fmi2GetStatus(s.fmu.c(), fmi2DoStepStatus, &mut v) };
            if status == fmi2OK {
                assert_eq!(v, fmi2OK);
            }
            Some(status)
        }),
        f("fmi2GetRealStatus", Cs, STATUS, ok, |s| {
            let mut v = f64::NAN;
            let status = unsafe { fmi2GetRealStatus(s.fmu.c(), fmi2LastSuccessfulTime, &mut v) };
            if status == fmi2OK {
                assert_eq!(v, s.time);
            }
            Some(status)
        }),
        // no Integer status kind exists for co-simulation: "not available"
        f("fmi2GetIntegerStatus", Cs, STATUS, Status(fmi2Discard, None), |s| {
            let mut v = 0;
            Some(unsafe { fmi2GetIntegerStatus(s.fmu.c(), fmi2DoStepStatus, &mut v) })
        }),
        f("fmi2GetBooleanStatus", Cs, STATUS, ok, |s| {
            let mut v = fmi2True;
            let status = unsafe { fmi2GetBooleanStatus(s.fmu.c(), fmi2Terminated, &mut v) };
            if status == fmi2OK {
                assert_eq!(v, fmi2False, "the FMU never asks to terminate");
            }
            Some(status)
        }),
        f("fmi2GetStringStatus", Cs, STATUS, Status(fmi2Discard, None), |s| {
            let mut v: fmi2String = std::ptr::null();
            Some(unsafe { fmi2GetStringStatus(s.fmu.c(), fmi2PendingStatus, &mut v) })
        }),
        // Model Exchange functions.
        f("fmi2EnterEventMode", Me, EVENT_OR_CONT, ok_then(EM), |s| {
            Some(s.fmu.enter_event_mode())
        }),
        f("fmi2NewDiscreteStates", Me, &[EM], ok, |s| {
            let (status, info) = s.fmu.new_discrete_states();
            if status == fmi2OK {
                assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
                assert_eq!(info.terminateSimulation, fmi2False);
                // True at the closed loop's controller samples (tests/fmi2_me_driver.rs).
                assert!(
                    [fmi2False, fmi2True].contains(&info.valuesOfContinuousStatesChanged),
                    "written"
                );
                assert_eq!(info.nominalsOfContinuousStatesChanged, fmi2False);
                assert_ne!(info.nextEventTimeDefined, -1, "written");
            }
            Some(status)
        }),
        f("fmi2EnterContinuousTimeMode", Me, &[EM], ok_then(CT), |s| {
            Some(s.fmu.enter_continuous_time_mode())
        }),
        f("fmi2CompletedIntegratorStep", Me, &[CT], ok, |s| {
            let (status, enter, terminate) = s.fmu.completed_integrator_step();
            if status == fmi2OK {
                assert_eq!((enter, terminate), (fmi2False, fmi2False));
            }
            Some(status)
        }),
        f("fmi2SetTime", Me, EVENT_OR_CONT, ok, |s| Some(s.fmu.set_time(s.time))),
        f("fmi2SetContinuousStates", Me, &[CT], ok, |s| {
            Some(s.fmu.set_continuous_states(&s.x0))
        }),
        f("fmi2GetContinuousStates", Me, ME_GETTABLE, ok, |s| {
            let mut x = vec![f64::NAN; s.fmu.nx()];
            let status = s.fmu.get_continuous_states(&mut x);
            if status == fmi2OK {
                assert_eq!(x, s.x0, "the initial states");
            }
            Some(status)
        }),
        f("fmi2GetDerivatives", Me, &[EM, CT, T, E], ok, |s| {
            let mut dx = vec![f64::NAN; s.fmu.nx()];
            let status = s.fmu.get_derivatives(&mut dx);
            if status == fmi2OK {
                assert!(dx.iter().all(|v| v.is_finite()), "{dx:?}");
            }
            Some(status)
        }),
        f("fmi2GetEventIndicators", Me, ME_GETTABLE, ok, |s| {
            let mut z = vec![f64::NAN; s.fmu.ni()];
            let status = s.fmu.get_event_indicators(&mut z);
            if status == fmi2OK {
                assert!(z.iter().all(|v| v.is_finite()), "{z:?}");
            }
            Some(status)
        }),
        f("fmi2GetNominalsOfContinuousStates", Me, &[I, EM, CT, T, E], ok, |s| {
            let mut n = vec![f64::NAN; s.fmu.nx()];
            let status = s.fmu.get_nominals(&mut n);
            if status == fmi2OK {
                assert!(n.iter().all(|v| v.is_finite() && *v > 0.0), "{n:?}");
            }
            Some(status)
        }),
    ]
}

#[test]
fn every_function_in_every_reachable_state() {
    let funcs = functions();
    state_table::assert_complete(&funcs, 44 - 3);
    assert_eq!(funcs.iter().filter(|f| f.iface == Me).count(), 10);
    assert_eq!(funcs.iter().filter(|f| f.iface == Cs).count(), 9);
    let pairs = state_table::check_every_pair("FMI 2.0 state table", &funcs);
    assert_eq!(pairs, 41 * (6 + 7) * 3);
}

/// An illegal call is not only refused: the instance is then in the error state, where only
/// the error row of the table is accepted, and fmi2Reset recovers it completely.
#[test]
fn an_illegal_call_leads_to_the_error_state_and_reset_recovers() {
    for decl in all_declarations() {
        let s = Setup::reach(decl, Kind::CoSimulation, SM, &[]);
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
        let x0 = Setup::initial_states(decl);
        let s = Setup::reach(decl, Kind::ModelExchange, CT, &x0);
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
    let n = state_table::check_panics(&functions());
    assert_eq!(n, 41 * 2 * 3);
    println!("panic hook: {n} (function, kind, FMU) triples answered fmi2Fatal (fmi2FreeInstance: freed)");
}

/// fmi2Instantiate with a panic after the instance was built: NULL, and the panic is reported
/// through the logger.
#[test]
fn a_panic_inside_instantiate_gives_null() {
    shared::quiet_injected_panics();
    for decl in all_declarations() {
        for &kind in Setup::KINDS {
            let sink = fmi2_common::LogSink::default();
            let cb = fmi2_common::callbacks(&sink);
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
    for &kind in Setup::KINDS {
        let fmu = Fmu::of_type(decl, kind.fmu_type(), true);
        assert!(!fmu.c().is_null());
    }
}

/// The unreachable states stay unreachable: no call in this file ever got fmi2Pending, and a
/// step that fails gives fmi2Error (the error state), never fmi2Discard (stepFailed).
#[test]
fn steps_never_pend_and_failures_are_errors_not_discards() {
    for decl in all_declarations() {
        let s = Setup::reach(decl, Kind::CoSimulation, SM, &[]);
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
