//! What the FMI 2.0 and FMI 3.0 state-table tests (tests/fmi2_state_table.rs,
//! tests/fmi3_state_table.rs) share: the states, a function's row of the table, and the loops
//! that call every function in every reachable state of every kind of instance of every FMU, on
//! a fresh instance per call, and compare what happens with the row. Each test keeps its own
//! table, written out from its standard, and how an instance reaches each state.

use pneumatic_robot::declaration::variables::ModelDeclaration;
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::types::fmi2Status;
use pneumatic_robot::fmi3::types::fmi3Status;
use pneumatic_robot::models::all_declarations;
use std::fmt::Debug;

/// The reachable states: I instantiated, Init initializationMode, EM eventMode, CT
/// continuousTimeMode, SM stepMode (FMI 2.0 stepComplete), T terminated, E error, F fatal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum S {
    I,
    Init,
    EM,
    CT,
    SM,
    T,
    E,
    F,
}

impl S {
    pub fn fmi(self) -> FmiState {
        match self {
            S::I => FmiState::Instantiated,
            S::Init => FmiState::InitializationMode,
            S::EM => FmiState::EventMode,
            S::CT => FmiState::ContinuousTimeMode,
            S::SM => FmiState::StepMode,
            S::T => FmiState::Terminated,
            S::E => FmiState::Error,
            S::F => FmiState::Fatal,
        }
    }
}

/// Which instances a function belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Iface {
    Both,
    Me,
    Cs,
    /// Co-Simulation with event mode only (FMI 3.0 eventModeUsed = true; refused in a
    /// Co-Simulation instance without).
    CsEvents,
}

/// What an allowed call gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome<Status> {
    /// This status, and then this state (None: unchanged); nothing logged as an error.
    Status(Status, Option<S>),
    /// OK and then, by kind, this state (in the order of [`Instance::KINDS`]); nothing logged
    /// as an error.
    ByKind(&'static [S]),
    /// A function the FMUs do not provide: Error with a message (starting with the function's
    /// name) containing the text, then the error state.
    Unsupported(&'static str),
    /// GetDirectionalDerivative: OK (state unchanged) if the model description says
    /// providesDirectionalDerivative, otherwise Error naming "providesDirectionalDerivative =
    /// false", then the error state.
    Directional,
    /// The instance is gone.
    Freed,
}

/// A function's row of the table: its name, the instances it belongs to, the states it is
/// allowed in, what it gives there, and how to call it on an instance in a state (None: the
/// call returns nothing).
pub struct Func<T: Instance> {
    pub name: &'static str,
    pub iface: Iface,
    pub allowed: &'static [S],
    pub outcome: Outcome<T::Status>,
    pub call: fn(&mut T) -> Option<T::Status>,
}

impl<T: Instance> Func<T> {
    pub fn new(
        name: &'static str,
        iface: Iface,
        allowed: &'static [S],
        outcome: Outcome<T::Status>,
        call: fn(&mut T) -> Option<T::Status>,
    ) -> Self {
        Func {
            name,
            iface,
            allowed,
            outcome,
            call,
        }
    }
}

/// OK, and then the state `next`.
pub fn ok_then<Status: Codes>(next: S) -> Outcome<Status> {
    Outcome::Status(Status::OK, Some(next))
}

/// An instance after a call: its state (None once freed), the messages it logged as errors
/// (fatal ones included) and as fatal errors, and whether it was freed.
pub struct Seen {
    pub state: Option<FmiState>,
    pub errors: Vec<String>,
    pub fatal: Vec<String>,
    pub freed: bool,
}

/// The statuses the loops look for, of either standard.
pub trait Codes: Copy + Debug + PartialEq + 'static {
    const OK: Self;
    const ERROR: Self;
    const FATAL: Self;
}

impl Codes for fmi2Status {
    const OK: Self = fmi2Status::fmi2OK;
    const ERROR: Self = fmi2Status::fmi2Error;
    const FATAL: Self = fmi2Status::fmi2Fatal;
}

impl Codes for fmi3Status {
    const OK: Self = fmi3Status::fmi3OK;
    const ERROR: Self = fmi3Status::fmi3Error;
    const FATAL: Self = fmi3Status::fmi3Fatal;
}

/// An instance of one standard in a state of the table, with what the calls need; what the
/// loops need of the standard.
pub trait Instance: Sized {
    /// How an instance was created.
    type Kind: Copy + Debug + PartialEq + 'static;
    type Status: Codes;

    /// Every kind of instance, in the order of [`Outcome::ByKind`].
    const KINDS: &'static [Self::Kind];

    /// The interface of an instance of `kind`: Me, Cs, or CsEvents (FMI 3.0 Co-Simulation with
    /// eventModeUsed = true).
    fn interface(kind: Self::Kind) -> Iface;
    /// The states an instance of `kind` can reach.
    fn states(kind: Self::Kind) -> &'static [S];
    /// The continuous states of a freshly initialised Model Exchange instance (once per FMU).
    fn initial_states(decl: &'static ModelDeclaration) -> Vec<f64>;
    /// A fresh instance of `kind` in `state`; `x0` are the FMU's [`Instance::initial_states`].
    fn reach(decl: &'static ModelDeclaration, kind: Self::Kind, state: S, x0: &[f64]) -> Self;
    fn seen(&self) -> Seen;
    /// The texts a refusal of `f` in an instance of `kind` logs (after "<name>: "), one of them.
    fn refusals(f: &Func<Self>, kind: Self::Kind) -> &'static [&'static str];
    /// Sets the test hook that makes the next call panic inside the FMU.
    fn panic_on_next_call(&self) -> bool;
    /// What the standard says of an instance after fatal (asserted; `ctx` names the call); frees it.
    fn after_fatal(&mut self, ctx: &str);
    /// Where [`check_panics`] calls a function allowed nowhere in an instance of `kind` (None:
    /// it is not called there).
    fn panic_state_of_unallowed(kind: Self::Kind) -> Option<S>;

    /// Whether `f` is allowed in `state` of an instance of `kind`; by default [`in_row`].
    fn allowed(f: &Func<Self>, kind: Self::Kind, state: S) -> bool {
        in_row(f, kind, state)
    }
}

/// Whether `f` belongs to the interface of an instance of `kind` and `state` is in its row.
pub fn in_row<T: Instance>(f: &Func<T>, kind: T::Kind, state: S) -> bool {
    let iface_ok = match f.iface {
        Iface::Both => true,
        Iface::Me => T::interface(kind) == Iface::Me,
        Iface::Cs => T::interface(kind) != Iface::Me,
        Iface::CsEvents => T::interface(kind) == Iface::CsEvents,
    };
    iface_ok && f.allowed.contains(&state)
}

/// The table has `count` functions, none twice.
pub fn assert_complete<T: Instance>(funcs: &[Func<T>], count: usize) {
    assert_eq!(funcs.len(), count, "{count} functions take an instance");
    let mut names: Vec<&str> = funcs.iter().map(|f| f.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), count, "no function twice");
}

/// Calls every function of `funcs` in every reachable state of every kind of instance of every
/// FMU and compares with its row: an allowed call gives its [`Outcome`]; a refused one gives
/// Error, logs "<name>: " and one of its [`Instance::refusals`], and leaves the instance in
/// the error state (a fatal one stays fatal). Panics listing every mismatch; prints a summary
/// headed `title`. Returns the number of (function, state) pairs.
pub fn check_every_pair<T: Instance>(title: &str, funcs: &[Func<T>]) -> usize {
    let (mut pairs, mut allowed_pairs) = (0, 0);
    let mut mismatches = Vec::new();
    for decl in all_declarations() {
        let x0 = T::initial_states(decl);
        assert_eq!(x0.len(), decl.states.len());
        for (k, &kind) in T::KINDS.iter().enumerate() {
            for f in funcs {
                for &state in T::states(kind) {
                    let mut s = T::reach(decl, kind, state, &x0);
                    let status = (f.call)(&mut s);
                    let seen = s.seen();
                    pairs += 1;
                    let last = seen.errors.last().map_or("", String::as_str);
                    let named = last.starts_with(&format!("{}: ", f.name));
                    let now = seen.state;
                    let ok = if T::allowed(f, kind, state) {
                        allowed_pairs += 1;
                        let ok_then = |next: S| {
                            status == Some(T::Status::OK) && now == Some(next.fmi()) && seen.errors.is_empty()
                        };
                        let error_then = |text: &str| {
                            status == Some(T::Status::ERROR) && last.contains(text) && now == Some(FmiState::Error)
                        };
                        match f.outcome {
                            Outcome::Freed => status.is_none() && seen.freed,
                            Outcome::Status(expected, next) => {
                                status == Some(expected)
                                    && now == Some(next.unwrap_or(state).fmi())
                                    && seen.errors.is_empty()
                            }
                            Outcome::ByKind(next) => ok_then(next[k]),
                            Outcome::Directional if decl.info.provides_directional_derivative => {
                                status == Some(T::Status::OK) && now == Some(state.fmi())
                            }
                            Outcome::Directional => error_then("providesDirectionalDerivative = false"),
                            Outcome::Unsupported(text) => named && error_then(text),
                        }
                    } else {
                        let after = if state == S::F {
                            FmiState::Fatal
                        } else {
                            FmiState::Error
                        };
                        status == Some(T::Status::ERROR)
                            && named
                            && T::refusals(f, kind).iter().any(|r| last.contains(r))
                            && now == Some(after)
                    };
                    if !ok {
                        mismatches.push(format!(
                            "{} {kind:?} {} in {state:?}: {status:?}, now {now:?}, errors {:?}",
                            decl.info.model_identifier, f.name, seen.errors
                        ));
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
        "{title}: {pairs} function x state pairs tested ({} functions, {} kinds of instance, {} FMUs), {allowed_pairs} allowed, {} refused",
        funcs.len(),
        T::KINDS.len(),
        all_declarations().len(),
        pairs - allowed_pairs
    );
    pairs
}

/// Every function answers Fatal when a panic happens inside it (the test hook makes the next
/// call panic inside the FMU): each function of `funcs`, for every kind of instance of every
/// FMU, in the first state where it is allowed (else [`Instance::panic_state_of_unallowed`]).
/// The instance is then fatal, the panic is logged, and [`Instance::after_fatal`] holds; a
/// FreeInstance still frees. Returns the number of calls.
pub fn check_panics<T: Instance>(funcs: &[Func<T>]) -> usize {
    let mut n = 0;
    for decl in all_declarations() {
        let x0 = T::initial_states(decl);
        for &kind in T::KINDS {
            for f in funcs {
                let allowed_in = T::states(kind)
                    .iter()
                    .copied()
                    .find(|&st| st != S::F && T::allowed(f, kind, st));
                let Some(state) = allowed_in.or_else(|| T::panic_state_of_unallowed(kind)) else {
                    continue;
                };
                let mut s = T::reach(decl, kind, state, &x0);
                assert!(s.panic_on_next_call());
                let status = (f.call)(&mut s);
                let ctx = format!("{} {kind:?} {} in {state:?}", decl.info.model_identifier, f.name);
                n += 1;
                if f.outcome == Outcome::Freed {
                    // returns nothing; the unwinding dropped (freed) the instance
                    assert!(status.is_none() && s.seen().freed, "{ctx}");
                    continue;
                }
                assert_eq!(status, Some(T::Status::FATAL), "{ctx}");
                let seen = s.seen();
                assert_eq!(seen.state, Some(FmiState::Fatal), "{ctx}");
                assert!(
                    seen.fatal.iter().any(|m| m.contains("internal error (panic")),
                    "{ctx}: {:?}",
                    seen.fatal
                );
                s.after_fatal(&ctx);
            }
        }
    }
    n
}
