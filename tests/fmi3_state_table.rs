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
//! | fmi3GetOutputDerivatives (CS) | SM, T, E (not provided: maxOutputDerivativeOrder = 0) |
//! | ME functions on a CS instance, CS functions on an ME instance | none (wrong interface) |

mod fmi3_common;
mod shared;

use fmi3_common::{Fmu3, Kind};
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variability};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi3::exports::*;
use pneumatic_robot::fmi3::types::fmi3Status::{self, *};
use pneumatic_robot::fmi3::types::*;
use pneumatic_robot::fmi3::variables::view;
use pneumatic_robot::models::all_declarations;
use shared::state_table::{self, ok_then, Func, Iface, Iface::*, Instance, Outcome::*, Seen, S, S::*};
use std::ptr::{null, null_mut};

/// The communication step (a whole multiple of the controller's ctrl.Ts).
const H: f64 = 1e-3;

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

/// fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative (the same parameters).
type DerivativeFn = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3ValueReference,
    usize,
    *const fmi3Float64,
    usize,
    *mut fmi3Float64,
    usize,
) -> fmi3Status;

/// A derivative function for the output (unknown) and the input (known) of `s`, with `n_seed`
/// seeds of 1 and `n_sensitivity` sensitivities.
fn derivative(s: &Setup, function: DerivativeFn, n_seed: usize, n_sensitivity: usize) -> Option<fmi3Status> {
    let seed = vec![1.0; n_seed];
    let mut sensitivity = vec![0.0; n_sensitivity];
    // SAFETY: a live instance (or NULL once freed), one value reference each, and arrays of the
    // announced lengths.
    Some(unsafe {
        function(
            s.fmu.c,
            &s.output_vr,
            1,
            &s.input_vr,
            1,
            seed.as_ptr(),
            n_seed,
            sensitivity.as_mut_ptr(),
            n_sensitivity,
        )
    })
}

/// fmi3GetNumberOfEventIndicators or fmi3GetNumberOfContinuousStates; a count given with
/// fmi3OK must be `expected`.
fn number_of(
    s: &Setup,
    function: unsafe extern "C" fn(fmi3Instance, *mut usize) -> fmi3Status,
    expected: usize,
) -> Option<fmi3Status> {
    let mut n = usize::MAX;
    // SAFETY: a live instance (or NULL once freed) and a pointer to a local.
    let status = unsafe { function(s.fmu.c, &mut n) };
    if status == fmi3OK {
        assert_eq!(n, expected);
    }
    Some(status)
}

impl Instance for Setup {
    type Kind = Kind;
    type Status = fmi3Status;

    const KINDS: &'static [Kind] = &[Kind::ModelExchange, Kind::CoSimulation, Kind::CoSimulationEvents];

    fn interface(kind: Kind) -> Iface {
        match kind {
            Kind::ModelExchange => Me,
            Kind::CoSimulation => Cs,
            Kind::CoSimulationEvents => CsEvents,
        }
    }

    fn states(kind: Kind) -> &'static [S] {
        match kind {
            Kind::ModelExchange => &[I, Init, EM, CT, T, E, F],
            Kind::CoSimulation => &[I, Init, SM, T, E, F],
            Kind::CoSimulationEvents => &[I, Init, EM, SM, T, E, F],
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

    /// An instance of `kind` in `state`; `x0` are the continuous states after initialisation.
    fn reach(decl: &'static ModelDeclaration, kind: Kind, state: S, x0: &[f64]) -> Setup {
        shared::quiet_injected_panics();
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
            x = x0.to_vec();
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

    fn seen(&self) -> Seen {
        Seen {
            state: self.fmu.state(),
            errors: self.fmu.errors(),
            fatal: self
                .fmu
                .messages()
                .into_iter()
                .filter(|m| m.0 == fmi3Fatal)
                .map(|m| m.1)
                .collect(),
            freed: self.fmu.c.is_null(),
        }
    }

    fn refusals(f: &Func<Self>, _: Kind) -> &'static [&'static str] {
        if f.name == "fmi3EnterEventMode" {
            &["illegal call", "eventModeUsed = false"]
        } else {
            &["illegal call"]
        }
    }

    /// As in the row, and fmi3EnterEventMode from Step Mode only with eventModeUsed.
    fn allowed(f: &Func<Self>, kind: Kind, state: S) -> bool {
        let event_mode_ok = !(f.name == "fmi3EnterEventMode" && kind == Kind::CoSimulation);
        event_mode_ok && state_table::in_row(f, kind, state)
    }

    fn panic_on_next_call(&self) -> bool {
        self.fmu.panic_on_next_call()
    }

    /// Every later call is refused, even fmi3Reset; fmi3FreeInstance still frees.
    fn after_fatal(&mut self, ctx: &str) {
        assert_eq!(self.fmu.reset(), fmi3Error, "{ctx}");
        self.fmu.free();
    }

    fn panic_state_of_unallowed(_: Kind) -> Option<S> {
        None
    }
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
            Func::<Setup>::new(stringify!($get), Both, GETTABLE, Status(fmi3OK, None), |s| {
                let mut v: [$t; 1] = [$zero];
                Some(unsafe { $get(s.fmu.c, null(), 0, v.as_mut_ptr(), 0) })
            }),
            Func::<Setup>::new(stringify!($set), Both, $settable, Status(fmi3OK, None), |s| {
                let v: [$t; 1] = [$zero];
                Some(unsafe { $set(s.fmu.c, null(), 0, v.as_ptr(), 0) })
            }),
        ]
    };
}

/// The table: function, interface, allowed in, outcome there, and the call.
fn functions() -> Vec<Func<Setup>> {
    let ok = Status(fmi3OK, None);
    let f = Func::<Setup>::new;
    // The `unsafe` blocks pass s.fmu.c, a live instance (each pair gets a fresh one;
    // fmi3FreeInstance is the last call made on it), and pointers to locals or fields of `s`,
    // each valid for the count announced.
    let mut table = vec![
        f("fmi3SetDebugLogging", Both, ALIVE, ok, |s| {
            Some(unsafe { fmi3SetDebugLogging(s.fmu.c, fmi3True, 0, null()) })
        }),
        f("fmi3FreeInstance", Both, ALL, Freed, |s| {
            s.fmu.free();
            None
        }),
        f("fmi3EnterInitializationMode", Both, &[I], ok_then(Init), |s| {
            Some(s.fmu.enter_init())
        }),
        // then EM for ME, SM for CS, EM for CS with events
        f(
            "fmi3ExitInitializationMode",
            Both,
            &[Init],
            ByKind(&[EM, SM, EM]),
            |s| Some(s.fmu.exit_init()),
        ),
        // CT for ME; SM for CS with events (the CS instance without never has SM allowed)
        f("fmi3EnterEventMode", Both, &[CT, SM], ok_then(EM), |s| {
            Some(s.fmu.enter_event_mode())
        }),
        f("fmi3Terminate", Both, &[EM, CT, SM], ok_then(T), |s| {
            Some(s.fmu.terminate())
        }),
        f("fmi3Reset", Both, ALIVE, ok_then(I), |s| Some(s.fmu.reset())),
        f("fmi3GetFloat64", Both, GETTABLE, ok, |s| {
            let mut v = vec![f64::NAN; s.float_n];
            Some(s.fmu.get_f64(&[s.float_vr], &mut v))
        }),
        f("fmi3GetInt32", Both, GETTABLE, ok, |s| {
            let mut v = [0i32; 1];
            Some(unsafe { fmi3GetInt32(s.fmu.c, &s.int_vr, 1, v.as_mut_ptr(), 1) })
        }),
        f("fmi3GetBoolean", Both, GETTABLE, ok, |s| {
            let mut v = [9u8; 1];
            Some(unsafe { fmi3GetBoolean(s.fmu.c, &s.bool_vr, 1, v.as_mut_ptr(), 1) })
        }),
        f("fmi3SetFloat64", Both, FLOAT_SETTABLE, ok, |s| {
            Some(s.fmu.set_f64(&[s.input_vr], &s.input_start.clone()))
        }),
        f("fmi3SetInt32", Both, OTHER_SETTABLE, ok, |s| {
            Some(unsafe { fmi3SetInt32(s.fmu.c, null(), 0, null(), 0) })
        }),
        f("fmi3SetBoolean", Both, OTHER_SETTABLE, ok, |s| {
            Some(unsafe { fmi3SetBoolean(s.fmu.c, null(), 0, null(), 0) })
        }),
        f("fmi3GetBinary", Both, GETTABLE, ok, |s| {
            Some(unsafe { fmi3GetBinary(s.fmu.c, null(), 0, null_mut(), null_mut(), 0) })
        }),
        f("fmi3SetBinary", Both, OTHER_SETTABLE, ok, |s| {
            Some(unsafe { fmi3SetBinary(s.fmu.c, null(), 0, null(), null(), 0) })
        }),
        f("fmi3GetNumberOfVariableDependencies", Both, ALIVE, NOT_PROVIDED, |s| {
            let mut n = 0usize;
            Some(unsafe { fmi3GetNumberOfVariableDependencies(s.fmu.c, s.output_vr, &mut n) })
        }),
        f("fmi3GetVariableDependencies", Both, ALIVE, NOT_PROVIDED, |s| {
            let (mut a, mut b, mut c, mut d) = (0usize, 0u32, 0usize, 0 as libc::c_int);
            Some(unsafe { fmi3GetVariableDependencies(s.fmu.c, s.output_vr, &mut a, &mut b, &mut c, &mut d, 1) })
        }),
        f("fmi3GetFMUState", Both, ALIVE, ok, |s| {
            let mut st: fmi3FMUState = null_mut();
            let status = unsafe { fmi3GetFMUState(s.fmu.c, &mut st) };
            if status == fmi3OK {
                assert_eq!(unsafe { fmi3FreeFMUState(s.fmu.c, &mut st) }, fmi3OK);
            }
            Some(status)
        }),
        // the saved state was taken while instantiated
        f("fmi3SetFMUState", Both, ALIVE, ok_then(I), |s| {
            Some(unsafe { fmi3SetFMUState(s.fmu.c, s.saved) })
        }),
        f("fmi3FreeFMUState", Both, ALIVE, ok, |s| {
            Some(unsafe { fmi3FreeFMUState(s.fmu.c, &mut s.saved) })
        }),
        f("fmi3SerializedFMUStateSize", Both, ALIVE, ok, |s| {
            let mut n = 0usize;
            let status = unsafe { fmi3SerializedFMUStateSize(s.fmu.c, s.saved, &mut n) };
            if status == fmi3OK {
                assert_eq!(n, s.bytes.len());
            }
            Some(status)
        }),
        f("fmi3SerializeFMUState", Both, ALIVE, ok, |s| {
            let mut b = vec![0u8; s.bytes.len()];
            let status = unsafe { fmi3SerializeFMUState(s.fmu.c, s.saved, b.as_mut_ptr(), b.len()) };
            if status == fmi3OK {
                assert_eq!(b, s.bytes);
            }
            Some(status)
        }),
        f("fmi3DeserializeFMUState", Both, ALIVE, ok, |s| {
            let mut st: fmi3FMUState = null_mut();
            let status = unsafe { fmi3DeserializeFMUState(s.fmu.c, s.bytes.as_ptr(), s.bytes.len(), &mut st) };
            if status == fmi3OK {
                assert_eq!(unsafe { fmi3FreeFMUState(s.fmu.c, &mut st) }, fmi3OK);
            }
            Some(status)
        }),
        // output to input (the adjoint: input to output)
        f("fmi3GetDirectionalDerivative", Both, GETTABLE, Directional, |s| {
            derivative(s, fmi3GetDirectionalDerivative, s.input_start.len(), s.output_n)
        }),
        f(
            "fmi3GetAdjointDerivative",
            Both,
            ALIVE,
            Unsupported("providesAdjointDerivatives = false"),
            |s| derivative(s, fmi3GetAdjointDerivative, s.output_n, s.input_start.len()),
        ),
        f(
            "fmi3EnterConfigurationMode",
            Both,
            ALIVE,
            NO_STRUCTURAL_PARAMETERS,
            |s| Some(unsafe { fmi3EnterConfigurationMode(s.fmu.c) }),
        ),
        f(
            "fmi3ExitConfigurationMode",
            Both,
            ALIVE,
            NO_STRUCTURAL_PARAMETERS,
            |s| Some(unsafe { fmi3ExitConfigurationMode(s.fmu.c) }),
        ),
        f("fmi3GetIntervalDecimal", Both, ALIVE, NO_CLOCKS, |s| {
            let (mut v, mut q) = (0.0, 0 as fmi3IntervalQualifierRaw);
            Some(unsafe { fmi3GetIntervalDecimal(s.fmu.c, &0, 1, &mut v, &mut q) })
        }),
        f("fmi3GetIntervalFraction", Both, ALIVE, NO_CLOCKS, |s| {
            let (mut a, mut b, mut q) = (0u64, 0u64, 0 as fmi3IntervalQualifierRaw);
            Some(unsafe { fmi3GetIntervalFraction(s.fmu.c, &0, 1, &mut a, &mut b, &mut q) })
        }),
        f("fmi3GetShiftDecimal", Both, ALIVE, NO_CLOCKS, |s| {
            let mut v = 0.0;
            Some(unsafe { fmi3GetShiftDecimal(s.fmu.c, &0, 1, &mut v) })
        }),
        f("fmi3GetShiftFraction", Both, ALIVE, NO_CLOCKS, |s| {
            let (mut a, mut b) = (0u64, 0u64);
            Some(unsafe { fmi3GetShiftFraction(s.fmu.c, &0, 1, &mut a, &mut b) })
        }),
        f("fmi3SetIntervalDecimal", Both, ALIVE, NO_CLOCKS, |s| {
            Some(unsafe { fmi3SetIntervalDecimal(s.fmu.c, &0, 1, &1.0) })
        }),
        f("fmi3SetIntervalFraction", Both, ALIVE, NO_CLOCKS, |s| {
            Some(unsafe { fmi3SetIntervalFraction(s.fmu.c, &0, 1, &1, &1) })
        }),
        f("fmi3SetShiftDecimal", Both, ALIVE, NO_CLOCKS, |s| {
            Some(unsafe { fmi3SetShiftDecimal(s.fmu.c, &0, 1, &1.0) })
        }),
        f("fmi3SetShiftFraction", Both, ALIVE, NO_CLOCKS, |s| {
            Some(unsafe { fmi3SetShiftFraction(s.fmu.c, &0, 1, &1, &1) })
        }),
        f("fmi3ActivateModelPartition", Both, ALIVE, NO_CLOCKS, |s| {
            Some(unsafe { fmi3ActivateModelPartition(s.fmu.c, 0, s.time) })
        }),
        f("fmi3EvaluateDiscreteStates", Both, &[EM], ok, |s| {
            Some(unsafe { fmi3EvaluateDiscreteStates(s.fmu.c) })
        }),
        f("fmi3UpdateDiscreteStates", Both, &[EM], ok, |s| {
            Some(s.fmu.update_discrete_states().0)
        }),
        // Model Exchange
        f("fmi3EnterContinuousTimeMode", Me, &[EM], ok_then(CT), |s| {
            Some(unsafe { fmi3EnterContinuousTimeMode(s.fmu.c) })
        }),
        f("fmi3CompletedIntegratorStep", Me, &[CT], ok, |s| {
            Some(s.fmu.completed_integrator_step().0)
        }),
        f("fmi3SetTime", Me, &[EM, CT], ok, |s| Some(s.fmu.set_time(s.time))),
        f("fmi3SetContinuousStates", Me, &[CT], ok, |s| {
            Some(s.fmu.set_states(&s.x.clone()))
        }),
        f("fmi3GetContinuousStateDerivatives", Me, ME_INQUIRY, ok, |s| {
            Some(s.fmu.derivatives(&mut vec![0.0; s.fmu.nx()]))
        }),
        f("fmi3GetEventIndicators", Me, ME_INQUIRY, ok, |s| {
            Some(s.fmu.event_indicators(&mut vec![0.0; s.fmu.ni()]))
        }),
        f("fmi3GetContinuousStates", Me, ME_INQUIRY, ok, |s| {
            Some(s.fmu.get_states(&mut vec![0.0; s.fmu.nx()]))
        }),
        f(
            "fmi3GetNominalsOfContinuousStates",
            Me,
            &[I, Init, EM, CT, T, E],
            ok,
            |s| {
                let mut v = vec![0.0; s.fmu.nx()];
                Some(unsafe { fmi3GetNominalsOfContinuousStates(s.fmu.c, v.as_mut_ptr(), v.len()) })
            },
        ),
        f("fmi3GetNumberOfEventIndicators", Me, ALIVE, ok, |s| {
            number_of(s, fmi3GetNumberOfEventIndicators, s.fmu.ni())
        }),
        f("fmi3GetNumberOfContinuousStates", Me, ALIVE, ok, |s| {
            number_of(s, fmi3GetNumberOfContinuousStates, s.fmu.nx())
        }),
        // Co-Simulation
        f("fmi3EnterStepMode", CsEvents, &[EM], ok_then(SM), |s| {
            Some(unsafe { fmi3EnterStepMode(s.fmu.c) })
        }),
        f(
            "fmi3GetOutputDerivatives",
            Cs,
            &[SM, T, E],
            Unsupported("maxOutputDerivativeOrder = 0"),
            |s| {
                let mut v = vec![0.0; s.output_n];
                Some(unsafe { fmi3GetOutputDerivatives(s.fmu.c, &s.output_vr, 1, &1, v.as_mut_ptr(), v.len()) })
            },
        ),
        f("fmi3DoStep", Cs, &[SM], ok, |s| Some(s.fmu.do_step(s.time, H).0)),
    ];
    table.extend(absent!(fmi3GetFloat32, fmi3SetFloat32, f32, 0.0, FLOAT_SETTABLE));
    table.extend(absent!(fmi3GetInt8, fmi3SetInt8, i8, 0, OTHER_SETTABLE));
    table.extend(absent!(fmi3GetUInt8, fmi3SetUInt8, u8, 0, OTHER_SETTABLE));
    table.extend(absent!(fmi3GetInt16, fmi3SetInt16, i16, 0, OTHER_SETTABLE));
    table.extend(absent!(fmi3GetUInt16, fmi3SetUInt16, u16, 0, OTHER_SETTABLE));
    table.extend(absent!(fmi3GetUInt32, fmi3SetUInt32, u32, 0, OTHER_SETTABLE));
    table.extend(absent!(fmi3GetInt64, fmi3SetInt64, i64, 0, OTHER_SETTABLE));
    table.extend(absent!(fmi3GetUInt64, fmi3SetUInt64, u64, 0, OTHER_SETTABLE));
    table.extend(absent!(
        fmi3GetString,
        fmi3SetString,
        fmi3String,
        null(),
        OTHER_SETTABLE
    ));
    table.extend(absent!(fmi3GetClock, fmi3SetClock, u8, 0, OTHER_SETTABLE));
    table
}

/// The variable dependencies: in the model description only.
const NOT_PROVIDED: state_table::Outcome<fmi3Status> = Unsupported("not provided");
/// Configuration Mode: no structural parameters in these models.
const NO_STRUCTURAL_PARAMETERS: state_table::Outcome<fmi3Status> = Unsupported("no structural parameters");
/// The clock functions: no clocks in these models.
const NO_CLOCKS: state_table::Outcome<fmi3Status> = Unsupported("no clocks");

#[test]
fn every_function_in_every_reachable_state() {
    let funcs = functions();
    state_table::assert_complete(&funcs, 75 - 4);
    let pairs = state_table::check_every_pair("FMI 3.0 state table", &funcs);
    assert_eq!(pairs, 71 * (7 + 6 + 7) * 3);
}

/// An illegal call leads to the error state, where getters still work for diagnosis and no
/// step is accepted, and fmi3Reset recovers completely.
#[test]
fn an_illegal_call_leads_to_the_error_state_and_reset_recovers() {
    for decl in all_declarations() {
        let x0 = Setup::initial_states(decl);
        for &kind in Setup::KINDS {
            let s = Setup::reach(decl, kind, if kind == Kind::ModelExchange { CT } else { SM }, &x0);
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
    let n = state_table::check_panics(&functions());
    assert!(n > 71 * 3, "{n}");
    println!("FMI 3 panic hook: {n} (function, kind, FMU) triples answered fmi3Fatal");
}
