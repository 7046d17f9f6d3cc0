//! The FMI 3.0 state machines (standard §3.2 Model Exchange, §4.2 Co-Simulation), table-driven:
//! every function that takes an instance (71 of the 75: fmi3GetVersion and the three
//! fmi3Instantiate* do not) is called in every reachable state of all three FMUs, on a fresh
//! instance per pair, for three kinds of instance: Model Exchange, Co-Simulation with
//! eventModeUsed = false and Co-Simulation with eventModeUsed = true.
//!
//! Reachable states: instantiated, initializationMode, eventMode (ME; CS with eventModeUsed),
//! continuousTimeMode (ME), stepMode (CS; `FmiState::StepMode`), terminated, error, fatal
//! (through the `fmi3::testing` panic hook). Configuration, reconfiguration, clock activation
//! and intermediate update are never entered: no structural parameters, clocks or intermediate
//! updates.
//!
//! Expected: an allowed call gives its documented status and next state; a refused one gives
//! fmi3Error with a logged message "<function>: illegal call…", after which the instance is in
//! the error state (a fatal one stays fatal). Functions the FMUs do not provide (adjoint
//! derivatives, variable dependencies, configuration, clocks, output derivatives) give
//! fmi3Error in every state, with "not provided" where the standard would allow them.
//!
//! The allowed-state table, written out from the standard independently of
//! `src/fmi3/state_machine.rs` (I instantiated, Init initializationMode, EM eventMode, CT
//! continuousTimeMode, SM stepMode, T terminated, E error; "alive" = all but fatal):
//!
//! | function | allowed in |
//! |---|---|
//! | fmi3SetDebugLogging, fmi3Reset, FMU-state functions, fmi3GetNumberOf{ContinuousStates,EventIndicators} (ME) | alive |
//! | fmi3FreeInstance | all |
//! | fmi3EnterInitializationMode | I |
//! | fmi3ExitInitializationMode | Init (then EM for ME and CS with events, SM for CS) |
//! | fmi3EnterEventMode | CT (ME), SM (CS with eventModeUsed only) |
//! | fmi3Terminate | EM, CT, SM |
//! | fmi3Get{Type}, fmi3GetDirectionalDerivative | Init, EM, CT, SM, T, E |
//! | fmi3SetFloat64, fmi3SetFloat32 | I, Init, EM, CT, SM |
//! | fmi3Set{other types} | I, Init, EM, SM (no continuous-time variable of those types) |
//! | fmi3UpdateDiscreteStates, fmi3EvaluateDiscreteStates | EM |
//! | fmi3EnterContinuousTimeMode (ME) | EM |
//! | fmi3CompletedIntegratorStep, fmi3SetContinuousStates (ME) | CT |
//! | fmi3SetTime (ME) | EM, CT |
//! | fmi3GetContinuousStateDerivatives, fmi3GetEventIndicators, fmi3GetContinuousStates (ME) | Init, EM, CT, T, E |
//! | fmi3GetNominalsOfContinuousStates (ME) | I, Init, EM, CT, T, E |
//! | fmi3EnterStepMode (CS) | EM |
//! | fmi3DoStep (CS) | SM |
//! | ME functions on a CS instance, CS functions on an ME instance | none (wrong interface) |

mod common;
mod fmi3_common;

use fmi3_common::{Fmu3, Kind};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi3::exports::*;
use pneumatic_robot::fmi3::types::fmi3Status::{self, *};
use pneumatic_robot::fmi3::types::*;
use pneumatic_robot::fmi3::variables::view;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot::models::variables::{Causality, ModelDeclaration, VarType, Variability};
use std::ptr::{null, null_mut};

/// The communication step (a whole multiple of the controller's ctrl.Ts).
const H: f64 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    I,
    Init,
    EM,
    CT,
    SM,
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
            EM => FmiState::EventMode,
            CT => FmiState::ContinuousTimeMode,
            SM => FmiState::StepMode,
            T => FmiState::Terminated,
            E => FmiState::Error,
            F => FmiState::Fatal,
        }
    }
}

const KINDS: [Kind; 3] = [Kind::ModelExchange, Kind::CoSimulation, Kind::CoSimulationEvents];

fn states(kind: Kind) -> &'static [S] {
    match kind {
        Kind::ModelExchange => &[I, Init, EM, CT, T, E, F],
        Kind::CoSimulation => &[I, Init, SM, T, E, F],
        Kind::CoSimulationEvents => &[I, Init, EM, SM, T, E, F],
    }
}

/// An instance in a given state, with a state saved while instantiated, its serialization, the
/// instance's time and the value references the calls use.
struct Setup {
    fmu: Fmu3,
    saved: fmi3FMUState,
    bytes: Vec<u8>,
    time: f64,
    float_vr: u32,
    float_n: usize,
    int_vr: u32,
    bool_vr: u32,
    input_vr: u32,
    input_start: Vec<f64>,
    output_vr: u32,
    output_n: usize,
    /// The continuous states (ME, where readable; the initial ones otherwise).
    x: Vec<f64>,
}

fn reach(decl: &'static ModelDeclaration, kind: Kind, state: S) -> Setup {
    common::quiet_injected_panics();
    let fmu = Fmu3::new(decl, kind);
    let saved = fmu.get_state();
    let bytes = fmu.serialize(saved);
    let me = kind == Kind::ModelExchange;
    let mut time = 0.0;
    let fail = |fmu: &Fmu3, time: f64| {
        if me {
            assert_eq!(fmu.set_time(f64::NAN), fmi3Error);
        } else {
            // a real failure (the communication point does not match), not an illegal call
            assert_eq!(fmu.do_step(time + 0.5, H).0, fmi3Error);
        }
    };
    match state {
        I => {}
        Init => assert_eq!(fmu.enter_init(), fmi3OK),
        EM => fmu.init(),
        CT | SM | T | E | F => {
            fmu.init();
            if me {
                fmu.settle_events();
            } else {
                if kind == Kind::CoSimulationEvents {
                    // SAFETY: a live instance.
                    assert_eq!(unsafe { fmi3EnterStepMode(fmu.c) }, fmi3OK);
                }
                let (status, (_, _, _, last)) = fmu.do_step(0.0, H);
                assert_eq!(status, fmi3OK, "{:?}", fmu.errors());
                time = last;
            }
            match state {
                T => assert_eq!(fmu.terminate(), fmi3OK),
                E => fail(&fmu, time),
                F => {
                    assert!(fmu.panic_on_next_call());
                    assert_eq!(fmu.get_f64(&[], &mut []), fmi3Fatal);
                }
                _ => {}
            }
        }
    }
    assert_eq!(fmu.state(), Some(state.fmi()), "reaching {state:?} ({kind:?})");
    let mut x = vec![0.0; fmu.nx()];
    if !(me && ME_INQUIRY.contains(&state)) || fmu.get_states(&mut x) != fmi3OK {
        x = initial_states(decl);
    }
    fmu.clear_log();
    let v = view(decl);
    let first = |f: &dyn Fn(&pneumatic_robot::fmi3::variables::ArrayVariable) -> bool| {
        v.variables.iter().find(|a| f(a)).expect("variable")
    };
    let float = first(&|a| a.var_type == VarType::Real);
    // a continuous input (set in Continuous-Time Mode too)
    let input = first(&|a| a.causality == Causality::Input && a.variability == Variability::Continuous);
    let output = first(&|a| a.var_type == VarType::Real && a.causality == Causality::Output);
    let input_start = input
        .elements
        .iter()
        .map(|&e| decl.variables[e as usize].start.unwrap_or(0.0))
        .collect();
    Setup {
        saved,
        bytes,
        time,
        float_vr: float.value_reference,
        float_n: float.len(),
        int_vr: first(&|a| a.var_type == VarType::Integer).value_reference,
        bool_vr: first(&|a| a.var_type == VarType::Boolean).value_reference,
        input_vr: input.value_reference,
        input_start,
        output_vr: output.value_reference,
        output_n: output.len(),
        x,
        fmu,
    }
}

/// The continuous states after initialisation, from a separate ME instance.
fn initial_states(decl: &'static ModelDeclaration) -> Vec<f64> {
    let fmu = Fmu3::new(decl, Kind::ModelExchange);
    fmu.init();
    let mut x = vec![0.0; fmu.nx()];
    assert_eq!(fmu.get_states(&mut x), fmi3OK);
    x
}

/// What an allowed call gives.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Outcome {
    /// This status, then this state (None: unchanged).
    Status(fmi3Status, Option<S>),
    /// fmi3OK and then, by kind: ME, CS, CS with events.
    ByKind(S, S, S),
    /// A function the FMUs do not provide: fmi3Error naming why (or the illegal call), then
    /// the error state; in every alive state.
    Unsupported(&'static str),
    /// fmi3GetDirectionalDerivative: fmi3OK if the model provides directional derivatives,
    /// else fmi3Error naming it.
    Directional,
    Freed,
}

/// Which instances a function belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Iface {
    Both,
    Me,
    Cs,
    /// Co-Simulation with eventModeUsed = true only (refused in a CS instance without events).
    CsEvents,
}

struct Func {
    name: &'static str,
    iface: Iface,
    allowed: &'static [S],
    outcome: Outcome,
    call: fn(&mut Setup) -> Option<fmi3Status>,
}

const ALIVE: &[S] = &[I, Init, EM, CT, SM, T, E];
const ALL: &[S] = &[I, Init, EM, CT, SM, T, E, F];
const GETTABLE: &[S] = &[Init, EM, CT, SM, T, E];
const FLOAT_SETTABLE: &[S] = &[I, Init, EM, CT, SM];
const OTHER_SETTABLE: &[S] = &[I, Init, EM, SM];
const ME_INQUIRY: &[S] = &[Init, EM, CT, T, E];

/// A getter/setter of a type none of the models' variables has, called with no value
/// references.
macro_rules! absent {
    ($get:ident, $set:ident, $t:ty, $zero:expr, $settable:expr) => {
        [
            Func {
                name: stringify!($get),
                iface: Iface::Both,
                allowed: GETTABLE,
                outcome: Outcome::Status(fmi3OK, None),
                call: |s| {
                    let mut v: [$t; 1] = [$zero];
                    Some(unsafe { $get(s.fmu.c, null(), 0, v.as_mut_ptr(), 0) })
                },
            },
            Func {
                name: stringify!($set),
                iface: Iface::Both,
                allowed: $settable,
                outcome: Outcome::Status(fmi3OK, None),
                call: |s| {
                    let v: [$t; 1] = [$zero];
                    Some(unsafe { $set(s.fmu.c, null(), 0, v.as_ptr(), 0) })
                },
            },
        ]
    };
}

fn functions() -> Vec<Func> {
    use Outcome::*;
    let ok = Status(fmi3OK, None);
    // The `unsafe` blocks pass s.fmu.c, a live instance (each pair gets a fresh one;
    // fmi3FreeInstance is the last call made on it), and pointers to locals or fields of `s`,
    // each valid for the count announced.
    let mut f = vec![
        Func {
            name: "fmi3SetDebugLogging",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(unsafe { fmi3SetDebugLogging(s.fmu.c, fmi3True, 0, null()) }),
        },
        Func {
            name: "fmi3FreeInstance",
            iface: Iface::Both,
            allowed: ALL,
            outcome: Freed,
            call: |s| {
                s.fmu.free();
                None
            },
        },
        Func {
            name: "fmi3EnterInitializationMode",
            iface: Iface::Both,
            allowed: &[I],
            outcome: Status(fmi3OK, Some(Init)),
            call: |s| Some(s.fmu.enter_init()),
        },
        Func {
            name: "fmi3ExitInitializationMode",
            iface: Iface::Both,
            allowed: &[Init],
            outcome: ByKind(EM, SM, EM),
            call: |s| Some(s.fmu.exit_init()),
        },
        Func {
            name: "fmi3EnterEventMode",
            iface: Iface::Both,
            // CT for ME; SM for CS with events (the CS instance without never has SM allowed)
            allowed: &[CT, SM],
            outcome: Status(fmi3OK, Some(EM)),
            call: |s| Some(s.fmu.enter_event_mode()),
        },
        Func {
            name: "fmi3Terminate",
            iface: Iface::Both,
            allowed: &[EM, CT, SM],
            outcome: Status(fmi3OK, Some(T)),
            call: |s| Some(s.fmu.terminate()),
        },
        Func {
            name: "fmi3Reset",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Status(fmi3OK, Some(I)),
            call: |s| Some(s.fmu.reset()),
        },
        Func {
            name: "fmi3GetFloat64",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: ok,
            call: |s| {
                let mut v = vec![f64::NAN; s.float_n];
                Some(s.fmu.get_f64(&[s.float_vr], &mut v))
            },
        },
        Func {
            name: "fmi3GetInt32",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: ok,
            call: |s| {
                let mut v = [0i32; 1];
                Some(unsafe { fmi3GetInt32(s.fmu.c, &s.int_vr, 1, v.as_mut_ptr(), 1) })
            },
        },
        Func {
            name: "fmi3GetBoolean",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: ok,
            call: |s| {
                let mut v = [9u8; 1];
                Some(unsafe { fmi3GetBoolean(s.fmu.c, &s.bool_vr, 1, v.as_mut_ptr(), 1) })
            },
        },
        Func {
            name: "fmi3SetFloat64",
            iface: Iface::Both,
            allowed: FLOAT_SETTABLE,
            outcome: ok,
            call: |s| Some(s.fmu.set_f64(&[s.input_vr], &s.input_start.clone())),
        },
        Func {
            name: "fmi3SetInt32",
            iface: Iface::Both,
            allowed: OTHER_SETTABLE,
            outcome: ok,
            call: |s| Some(unsafe { fmi3SetInt32(s.fmu.c, null(), 0, null(), 0) }),
        },
        Func {
            name: "fmi3SetBoolean",
            iface: Iface::Both,
            allowed: OTHER_SETTABLE,
            outcome: ok,
            call: |s| Some(unsafe { fmi3SetBoolean(s.fmu.c, null(), 0, null(), 0) }),
        },
        Func {
            name: "fmi3GetBinary",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: ok,
            call: |s| Some(unsafe { fmi3GetBinary(s.fmu.c, null(), 0, null_mut(), null_mut(), 0) }),
        },
        Func {
            name: "fmi3SetBinary",
            iface: Iface::Both,
            allowed: OTHER_SETTABLE,
            outcome: ok,
            call: |s| Some(unsafe { fmi3SetBinary(s.fmu.c, null(), 0, null(), null(), 0) }),
        },
        Func {
            name: "fmi3GetNumberOfVariableDependencies",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("not provided"),
            call: |s| {
                let mut n = 0usize;
                Some(unsafe { fmi3GetNumberOfVariableDependencies(s.fmu.c, s.output_vr, &mut n) })
            },
        },
        Func {
            name: "fmi3GetVariableDependencies",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("not provided"),
            call: |s| {
                let (mut a, mut b, mut c, mut d) = (0usize, 0u32, 0usize, 0 as libc::c_int);
                Some(unsafe { fmi3GetVariableDependencies(s.fmu.c, s.output_vr, &mut a, &mut b, &mut c, &mut d, 1) })
            },
        },
        Func {
            name: "fmi3GetFMUState",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut st: fmi3FMUState = null_mut();
                let status = unsafe { fmi3GetFMUState(s.fmu.c, &mut st) };
                if status == fmi3OK {
                    assert_eq!(unsafe { fmi3FreeFMUState(s.fmu.c, &mut st) }, fmi3OK);
                }
                Some(status)
            },
        },
        Func {
            name: "fmi3SetFMUState",
            iface: Iface::Both,
            allowed: ALIVE,
            // the saved state was taken while instantiated
            outcome: Status(fmi3OK, Some(I)),
            call: |s| Some(unsafe { fmi3SetFMUState(s.fmu.c, s.saved) }),
        },
        Func {
            name: "fmi3FreeFMUState",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| Some(unsafe { fmi3FreeFMUState(s.fmu.c, &mut s.saved) }),
        },
        Func {
            name: "fmi3SerializedFMUStateSize",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut n = 0usize;
                let status = unsafe { fmi3SerializedFMUStateSize(s.fmu.c, s.saved, &mut n) };
                if status == fmi3OK {
                    assert_eq!(n, s.bytes.len());
                }
                Some(status)
            },
        },
        Func {
            name: "fmi3SerializeFMUState",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut b = vec![0u8; s.bytes.len()];
                let status = unsafe { fmi3SerializeFMUState(s.fmu.c, s.saved, b.as_mut_ptr(), b.len()) };
                if status == fmi3OK {
                    assert_eq!(b, s.bytes);
                }
                Some(status)
            },
        },
        Func {
            name: "fmi3DeserializeFMUState",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut st: fmi3FMUState = null_mut();
                let status = unsafe { fmi3DeserializeFMUState(s.fmu.c, s.bytes.as_ptr(), s.bytes.len(), &mut st) };
                if status == fmi3OK {
                    assert_eq!(unsafe { fmi3FreeFMUState(s.fmu.c, &mut st) }, fmi3OK);
                }
                Some(status)
            },
        },
        Func {
            name: "fmi3GetDirectionalDerivative",
            iface: Iface::Both,
            allowed: GETTABLE,
            outcome: Directional,
            call: |s| {
                let seed = vec![1.0; s.input_start.len()];
                let mut sens = vec![0.0; s.output_n];
                Some(unsafe {
                    fmi3GetDirectionalDerivative(
                        s.fmu.c,
                        &s.output_vr,
                        1,
                        &s.input_vr,
                        1,
                        seed.as_ptr(),
                        seed.len(),
                        sens.as_mut_ptr(),
                        sens.len(),
                    )
                })
            },
        },
        Func {
            name: "fmi3GetAdjointDerivative",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("providesAdjointDerivatives = false"),
            call: |s| {
                let seed = vec![1.0; s.output_n];
                let mut sens = vec![0.0; s.input_start.len()];
                Some(unsafe {
                    fmi3GetAdjointDerivative(
                        s.fmu.c,
                        &s.output_vr,
                        1,
                        &s.input_vr,
                        1,
                        seed.as_ptr(),
                        seed.len(),
                        sens.as_mut_ptr(),
                        sens.len(),
                    )
                })
            },
        },
        Func {
            name: "fmi3EnterConfigurationMode",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no structural parameters"),
            call: |s| Some(unsafe { fmi3EnterConfigurationMode(s.fmu.c) }),
        },
        Func {
            name: "fmi3ExitConfigurationMode",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no structural parameters"),
            call: |s| Some(unsafe { fmi3ExitConfigurationMode(s.fmu.c) }),
        },
        Func {
            name: "fmi3GetIntervalDecimal",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| {
                let (mut v, mut q) = (0.0, 0 as fmi3IntervalQualifierRaw);
                Some(unsafe { fmi3GetIntervalDecimal(s.fmu.c, &0, 1, &mut v, &mut q) })
            },
        },
        Func {
            name: "fmi3GetIntervalFraction",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| {
                let (mut a, mut b, mut q) = (0u64, 0u64, 0 as fmi3IntervalQualifierRaw);
                Some(unsafe { fmi3GetIntervalFraction(s.fmu.c, &0, 1, &mut a, &mut b, &mut q) })
            },
        },
        Func {
            name: "fmi3GetShiftDecimal",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| {
                let mut v = 0.0;
                Some(unsafe { fmi3GetShiftDecimal(s.fmu.c, &0, 1, &mut v) })
            },
        },
        Func {
            name: "fmi3GetShiftFraction",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| {
                let (mut a, mut b) = (0u64, 0u64);
                Some(unsafe { fmi3GetShiftFraction(s.fmu.c, &0, 1, &mut a, &mut b) })
            },
        },
        Func {
            name: "fmi3SetIntervalDecimal",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| Some(unsafe { fmi3SetIntervalDecimal(s.fmu.c, &0, 1, &1.0) }),
        },
        Func {
            name: "fmi3SetIntervalFraction",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| Some(unsafe { fmi3SetIntervalFraction(s.fmu.c, &0, 1, &1, &1) }),
        },
        Func {
            name: "fmi3SetShiftDecimal",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| Some(unsafe { fmi3SetShiftDecimal(s.fmu.c, &0, 1, &1.0) }),
        },
        Func {
            name: "fmi3SetShiftFraction",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| Some(unsafe { fmi3SetShiftFraction(s.fmu.c, &0, 1, &1, &1) }),
        },
        Func {
            name: "fmi3ActivateModelPartition",
            iface: Iface::Both,
            allowed: ALIVE,
            outcome: Unsupported("no clocks"),
            call: |s| Some(unsafe { fmi3ActivateModelPartition(s.fmu.c, 0, s.time) }),
        },
        Func {
            name: "fmi3EvaluateDiscreteStates",
            iface: Iface::Both,
            allowed: &[EM],
            outcome: ok,
            call: |s| Some(unsafe { fmi3EvaluateDiscreteStates(s.fmu.c) }),
        },
        Func {
            name: "fmi3UpdateDiscreteStates",
            iface: Iface::Both,
            allowed: &[EM],
            outcome: ok,
            call: |s| Some(s.fmu.update_discrete_states().0),
        },
        // Model Exchange
        Func {
            name: "fmi3EnterContinuousTimeMode",
            iface: Iface::Me,
            allowed: &[EM],
            outcome: Status(fmi3OK, Some(CT)),
            call: |s| Some(unsafe { fmi3EnterContinuousTimeMode(s.fmu.c) }),
        },
        Func {
            name: "fmi3CompletedIntegratorStep",
            iface: Iface::Me,
            allowed: &[CT],
            outcome: ok,
            call: |s| Some(s.fmu.completed_integrator_step().0),
        },
        Func {
            name: "fmi3SetTime",
            iface: Iface::Me,
            allowed: &[EM, CT],
            outcome: ok,
            call: |s| Some(s.fmu.set_time(s.time)),
        },
        Func {
            name: "fmi3SetContinuousStates",
            iface: Iface::Me,
            allowed: &[CT],
            outcome: ok,
            call: |s| Some(s.fmu.set_states(&s.x.clone())),
        },
        Func {
            name: "fmi3GetContinuousStateDerivatives",
            iface: Iface::Me,
            allowed: ME_INQUIRY,
            outcome: ok,
            call: |s| Some(s.fmu.derivatives(&mut vec![0.0; s.fmu.nx()])),
        },
        Func {
            name: "fmi3GetEventIndicators",
            iface: Iface::Me,
            allowed: ME_INQUIRY,
            outcome: ok,
            call: |s| Some(s.fmu.event_indicators(&mut vec![0.0; s.fmu.ni()])),
        },
        Func {
            name: "fmi3GetContinuousStates",
            iface: Iface::Me,
            allowed: ME_INQUIRY,
            outcome: ok,
            call: |s| Some(s.fmu.get_states(&mut vec![0.0; s.fmu.nx()])),
        },
        Func {
            name: "fmi3GetNominalsOfContinuousStates",
            iface: Iface::Me,
            allowed: &[I, Init, EM, CT, T, E],
            outcome: ok,
            call: |s| {
                let mut v = vec![0.0; s.fmu.nx()];
                Some(unsafe { fmi3GetNominalsOfContinuousStates(s.fmu.c, v.as_mut_ptr(), v.len()) })
            },
        },
        Func {
            name: "fmi3GetNumberOfEventIndicators",
            iface: Iface::Me,
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut n = usize::MAX;
                let status = unsafe { fmi3GetNumberOfEventIndicators(s.fmu.c, &mut n) };
                if status == fmi3OK {
                    assert_eq!(n, s.fmu.ni());
                }
                Some(status)
            },
        },
        Func {
            name: "fmi3GetNumberOfContinuousStates",
            iface: Iface::Me,
            allowed: ALIVE,
            outcome: ok,
            call: |s| {
                let mut n = usize::MAX;
                let status = unsafe { fmi3GetNumberOfContinuousStates(s.fmu.c, &mut n) };
                if status == fmi3OK {
                    assert_eq!(n, s.fmu.nx());
                }
                Some(status)
            },
        },
        // Co-Simulation
        Func {
            name: "fmi3EnterStepMode",
            iface: Iface::CsEvents,
            allowed: &[EM],
            outcome: Status(fmi3OK, Some(SM)),
            call: |s| Some(unsafe { fmi3EnterStepMode(s.fmu.c) }),
        },
        Func {
            name: "fmi3GetOutputDerivatives",
            iface: Iface::Cs,
            allowed: ALIVE,
            outcome: Unsupported("maxOutputDerivativeOrder = 0"),
            call: |s| {
                let mut v = vec![0.0; s.output_n];
                Some(unsafe { fmi3GetOutputDerivatives(s.fmu.c, &s.output_vr, 1, &1, v.as_mut_ptr(), v.len()) })
            },
        },
        Func {
            name: "fmi3DoStep",
            iface: Iface::Cs,
            allowed: &[SM],
            outcome: ok,
            call: |s| Some(s.fmu.do_step(s.time, H).0),
        },
    ];
    f.extend(absent!(fmi3GetFloat32, fmi3SetFloat32, f32, 0.0, FLOAT_SETTABLE));
    f.extend(absent!(fmi3GetInt8, fmi3SetInt8, i8, 0, OTHER_SETTABLE));
    f.extend(absent!(fmi3GetUInt8, fmi3SetUInt8, u8, 0, OTHER_SETTABLE));
    f.extend(absent!(fmi3GetInt16, fmi3SetInt16, i16, 0, OTHER_SETTABLE));
    f.extend(absent!(fmi3GetUInt16, fmi3SetUInt16, u16, 0, OTHER_SETTABLE));
    f.extend(absent!(fmi3GetUInt32, fmi3SetUInt32, u32, 0, OTHER_SETTABLE));
    f.extend(absent!(fmi3GetInt64, fmi3SetInt64, i64, 0, OTHER_SETTABLE));
    f.extend(absent!(fmi3GetUInt64, fmi3SetUInt64, u64, 0, OTHER_SETTABLE));
    f.extend(absent!(
        fmi3GetString,
        fmi3SetString,
        fmi3String,
        null(),
        OTHER_SETTABLE
    ));
    f.extend(absent!(fmi3GetClock, fmi3SetClock, u8, 0, OTHER_SETTABLE));
    f
}

/// Whether `f` is allowed in `state` of an instance of `kind`, and whether a refusal is for the
/// interface (the text of the message differs).
fn allowed(f: &Func, kind: Kind, state: S) -> bool {
    let iface_ok = match f.iface {
        Iface::Both => true,
        Iface::Me => kind == Kind::ModelExchange,
        Iface::Cs => kind != Kind::ModelExchange,
        Iface::CsEvents => kind == Kind::CoSimulationEvents,
    };
    // fmi3EnterEventMode from Step Mode only with eventModeUsed
    let event_mode_ok = !(f.name == "fmi3EnterEventMode" && kind == Kind::CoSimulation);
    iface_ok && event_mode_ok && f.allowed.contains(&state)
}

#[test]
fn every_function_in_every_reachable_state() {
    let funcs = functions();
    assert_eq!(funcs.len() + 4, 75, "71 functions take an instance");
    let mut names: Vec<&str> = funcs.iter().map(|f| f.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), 71, "no function twice");
    let (mut pairs, mut allowed_pairs) = (0, 0);
    let mut mismatches = Vec::new();
    for decl in all_declarations() {
        for kind in KINDS {
            for f in &funcs {
                for &state in states(kind) {
                    let mut s = reach(decl, kind, state);
                    let status = (f.call)(&mut s);
                    let ctx = format!("{} {kind:?} {} in {state:?}", decl.info.model_identifier, f.name);
                    pairs += 1;
                    let last = s.fmu.last_error();
                    let now = s.fmu.state();
                    let ok = if allowed(f, kind, state) {
                        allowed_pairs += 1;
                        let errors = s.fmu.errors();
                        match f.outcome {
                            Outcome::Freed => status.is_none() && s.fmu.c.is_null(),
                            Outcome::Status(expected, next) => {
                                status == Some(expected)
                                    && now == Some(next.unwrap_or(state).fmi())
                                    && errors.is_empty()
                            }
                            Outcome::ByKind(me, cs, cse) => {
                                let next = match kind {
                                    Kind::ModelExchange => me,
                                    Kind::CoSimulation => cs,
                                    Kind::CoSimulationEvents => cse,
                                };
                                status == Some(fmi3OK) && now == Some(next.fmi()) && errors.is_empty()
                            }
                            Outcome::Directional if decl.info.provides_directional_derivative => {
                                status == Some(fmi3OK) && now == Some(state.fmi())
                            }
                            Outcome::Directional => {
                                status == Some(fmi3Error)
                                    && last.contains("providesDirectionalDerivative")
                                    && now == Some(FmiState::Error)
                            }
                            Outcome::Unsupported(text) => {
                                status == Some(fmi3Error)
                                    && last.starts_with(&format!("{}: ", f.name))
                                    && (last.contains(text) || last.contains("illegal call"))
                                    && now == Some(FmiState::Error)
                            }
                        }
                    } else {
                        let after = if state == F { FmiState::Fatal } else { FmiState::Error };
                        let why_ok = last.starts_with(&format!("{}: ", f.name))
                            && (last.contains("illegal call")
                                || (f.name == "fmi3EnterEventMode" && last.contains("eventModeUsed = false")));
                        status == Some(fmi3Error) && why_ok && now == Some(after)
                    };
                    if !ok {
                        mismatches.push(format!("{ctx}: {status:?}, now {now:?}, last error {last:?}"));
                    }
                }
            }
        }
    }
    assert!(
        mismatches.is_empty(),
        "{} mismatches:\n{}",
        mismatches.len(),
        mismatches.join("\n")
    );
    println!(
        "FMI 3 state table: {pairs} function x state pairs ({} functions, 3 instance kinds, {} FMUs), {allowed_pairs} allowed, {} refused",
        funcs.len(),
        all_declarations().len(),
        pairs - allowed_pairs
    );
    assert_eq!(pairs, 71 * (7 + 6 + 7) * 3);
}

/// An illegal call leads to the error state, where getters still work for diagnosis and no
/// step is accepted, and fmi3Reset recovers completely.
#[test]
fn an_illegal_call_leads_to_the_error_state_and_reset_recovers() {
    for decl in all_declarations() {
        for kind in KINDS {
            let s = reach(decl, kind, if kind == Kind::ModelExchange { CT } else { SM });
            assert_eq!(s.fmu.enter_init(), fmi3Error);
            assert!(s.fmu.last_error().contains("illegal call"), "{}", s.fmu.last_error());
            assert_eq!(s.fmu.state(), Some(FmiState::Error));
            let mut v = vec![0.0; s.float_n];
            assert_eq!(s.fmu.get_f64(&[s.float_vr], &mut v), fmi3OK, "getters for diagnosis");
            assert_eq!(s.fmu.do_step(s.time, H).0, fmi3Error);
            assert_eq!(s.fmu.terminate(), fmi3Error);
            assert_eq!(s.fmu.reset(), fmi3OK);
            assert_eq!(s.fmu.state(), Some(FmiState::Instantiated));
            s.fmu.init();
        }
    }
}

/// Every function that takes an instance answers fmi3Fatal when a panic happens inside it;
/// the panic is logged, every later call is refused (even fmi3Reset), and fmi3FreeInstance
/// still frees.
#[test]
fn a_panic_inside_any_function_is_answered_with_fatal() {
    let funcs = functions();
    let mut n = 0;
    for decl in all_declarations() {
        for kind in KINDS {
            for f in &funcs {
                let Some(&state) = states(kind).iter().find(|&&st| st != F && allowed(f, kind, st)) else {
                    continue;
                };
                let mut s = reach(decl, kind, state);
                assert!(s.fmu.panic_on_next_call());
                let status = (f.call)(&mut s);
                let ctx = format!("{} {kind:?} {} in {state:?}", decl.info.model_identifier, f.name);
                n += 1;
                if f.name == "fmi3FreeInstance" {
                    assert!(status.is_none() && s.fmu.c.is_null(), "{ctx}");
                    continue;
                }
                assert_eq!(status, Some(fmi3Fatal), "{ctx}");
                assert_eq!(s.fmu.state(), Some(FmiState::Fatal), "{ctx}");
                assert!(
                    s.fmu
                        .messages()
                        .iter()
                        .any(|m| m.0 == fmi3Fatal && m.1.contains("internal error (panic")),
                    "{ctx}: {:?}",
                    s.fmu.messages()
                );
                assert_eq!(s.fmu.reset(), fmi3Error, "{ctx}");
                s.fmu.free();
            }
        }
    }
    assert!(n > 71 * 3, "{n}");
    println!("FMI 3 panic hook: {n} (function, kind, FMU) triples answered fmi3Fatal");
}
