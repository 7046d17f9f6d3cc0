//! An FMI 3 instance through the exported `fmi3*` functions, for the FMI 3 integration tests:
//! the FMI 3 logger callback collects every message of the instance.
#![allow(dead_code)]

use pneumatic_robot::declaration::variables::{ModelDeclaration, VarType};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi3::exports::*;
use pneumatic_robot::fmi3::model_description::instantiation_token;
use pneumatic_robot::fmi3::testing;
use pneumatic_robot::fmi3::types::fmi3Status::{self, *};
use pneumatic_robot::fmi3::types::*;
use pneumatic_robot::fmi3::variables::view;
use std::ffi::{CStr, CString};
use std::sync::Mutex;

/// The messages an FMI 3 instance logged (the environment pointer points at one of these).
pub struct Sink(pub Mutex<Vec<(fmi3Status, String)>>);

pub unsafe extern "C" fn log_message(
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

/// How an instance was created.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    ModelExchange,
    /// Co-Simulation, eventModeUsed = false.
    CoSimulation,
    /// Co-Simulation, eventModeUsed = true.
    CoSimulationEvents,
}

/// An FMI 3 instance (freed on drop unless already freed).
pub struct Fmu3 {
    pub c: fmi3Instance,
    pub decl: &'static ModelDeclaration,
    pub kind: Kind,
    pub sink: Box<Sink>,
}

pub type Flags = (fmi3Boolean, fmi3Boolean, fmi3Boolean, fmi3Float64);

/// The outputs of fmi3UpdateDiscreteStates, as written by the FMU.
#[derive(Clone, Copy, Debug)]
pub struct DiscreteUpdate {
    pub need_update: fmi3Boolean,
    pub terminate: fmi3Boolean,
    pub nominals_changed: fmi3Boolean,
    pub values_changed: fmi3Boolean,
    pub next_event_defined: fmi3Boolean,
    pub next_event: f64,
}

impl Fmu3 {
    pub fn new(decl: &'static ModelDeclaration, kind: Kind) -> Self {
        Self::with_logging(decl, kind, false)
    }

    pub fn with_logging(decl: &'static ModelDeclaration, kind: Kind, logging_on: bool) -> Self {
        Self::try_new(decl, kind, &instantiation_token(decl), logging_on)
            .unwrap_or_else(|messages| panic!("instantiate: {messages:?}"))
    }

    /// An instance instantiated with `token`, or the messages of the refused instantiation.
    pub fn try_new(
        decl: &'static ModelDeclaration,
        kind: Kind,
        token: &str,
        logging_on: bool,
    ) -> Result<Self, Vec<(fmi3Status, String)>> {
        let sink = Box::new(Sink(Mutex::new(Vec::new())));
        let name = CString::new("fmi3 test").unwrap();
        let token = CString::new(token).unwrap();
        let env = &*sink as *const Sink as fmi3InstanceEnvironment;
        let logging = if logging_on { fmi3True } else { fmi3False };
        // SAFETY: valid C strings; the sink outlives the instance (freed in Drop first).
        let c = unsafe {
            match kind {
                Kind::ModelExchange => fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    std::ptr::null(),
                    fmi3False,
                    logging,
                    env,
                    Some(log_message),
                ),
                Kind::CoSimulation | Kind::CoSimulationEvents => fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    std::ptr::null(),
                    fmi3False,
                    logging,
                    if kind == Kind::CoSimulationEvents {
                        fmi3True
                    } else {
                        fmi3False
                    },
                    fmi3False,
                    std::ptr::null(),
                    0,
                    env,
                    Some(log_message),
                    None,
                ),
            }
        };
        if c.is_null() {
            return Err(sink.0.lock().unwrap().clone());
        }
        Ok(Self { c, decl, kind, sink })
    }

    pub fn messages(&self) -> Vec<(fmi3Status, String)> {
        self.sink.0.lock().unwrap().clone()
    }

    /// The messages with status fmi3Error or fmi3Fatal.
    pub fn errors(&self) -> Vec<String> {
        self.messages()
            .into_iter()
            .filter(|(s, _)| matches!(s, fmi3Error | fmi3Fatal))
            .map(|(_, m)| m)
            .collect()
    }

    pub fn last_error(&self) -> String {
        self.errors().pop().unwrap_or_default()
    }

    pub fn clear_log(&self) {
        self.sink.0.lock().unwrap().clear();
    }

    pub fn state(&self) -> Option<FmiState> {
        // SAFETY: NULL or a live instance.
        unsafe { testing::state(self.c) }
    }

    pub fn panic_on_next_call(&self) -> bool {
        // SAFETY: NULL or a live instance.
        unsafe { testing::panic_on_next_call(self.c) }
    }

    pub fn free(&mut self) {
        // SAFETY: a live instance (or NULL), freed once.
        unsafe { fmi3FreeInstance(self.c) };
        self.c = std::ptr::null_mut();
    }

    pub fn vr(&self, name: &str) -> u32 {
        view(self.decl)
            .by_name(name)
            .unwrap_or_else(|| panic!("no FMI 3 variable {name}"))
            .value_reference
    }

    pub fn nx(&self) -> usize {
        self.decl.states.len()
    }

    pub fn ni(&self) -> usize {
        self.decl.event_indicators
    }

    pub fn enter_init(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3EnterInitializationMode(self.c, fmi3False, 0.0, 0.0, fmi3False, 0.0) }
    }

    pub fn exit_init(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3ExitInitializationMode(self.c) }
    }

    /// Enter and exit initialisation mode (Event Mode for ME and CS with events, else Step Mode).
    pub fn init(&self) {
        assert_eq!(self.enter_init(), fmi3OK, "{:?}", self.errors());
        assert_eq!(self.exit_init(), fmi3OK, "{:?}", self.errors());
    }

    pub fn get_f64(&self, vrs: &[u32], out: &mut [f64]) -> fmi3Status {
        // SAFETY: arrays of the announced lengths.
        unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) }
    }

    pub fn set_f64(&self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        // SAFETY: arrays of the announced lengths.
        unsafe { fmi3SetFloat64(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }

    /// fmi3DoStep with the flags it returns.
    pub fn do_step(&self, t: f64, h: f64) -> (fmi3Status, Flags) {
        let (mut e, mut term, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
        // SAFETY: a live instance and pointers to locals.
        let status = unsafe { fmi3DoStep(self.c, t, h, fmi3False, &mut e, &mut term, &mut early, &mut last) };
        (status, (e, term, early, last))
    }

    /// fmi3DoStep from `t` by `h`, asserting fmi3OK, no event, no request to terminate, no
    /// early return and the step's end as lastSuccessfulTime.
    pub fn step(&self, t: f64, h: f64) {
        let (status, flags) = self.do_step(t, h);
        assert_eq!(status, fmi3OK, "step at {t}: {:?}", self.errors());
        assert_eq!(flags, (fmi3False, fmi3False, fmi3False, t + h), "step at {t}");
    }

    /// Every Float64 variable, flattened, and the declaration scalars they hold (same order).
    pub fn all_float64(&self) -> (Vec<f64>, Vec<u32>) {
        let reals = || view(self.decl).variables.iter().filter(|a| a.var_type == VarType::Real);
        let vrs: Vec<u32> = reals().map(|a| a.value_reference).collect();
        let scalars: Vec<u32> = reals().flat_map(|a| a.elements.iter().copied()).collect();
        let mut values = vec![f64::NAN; scalars.len()];
        assert_eq!(self.get_f64(&vrs, &mut values), fmi3OK, "{:?}", self.errors());
        (values, scalars)
    }

    /// fmi3GetFMUState into a new state (asserting fmi3OK).
    pub fn get_state(&self) -> fmi3FMUState {
        let mut state: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: a live instance and a pointer to a local handle (NULL: make a new state).
        assert_eq!(
            unsafe { fmi3GetFMUState(self.c, &mut state) },
            fmi3OK,
            "{:?}",
            self.errors()
        );
        state
    }

    /// The serialization of a state of this instance (asserting fmi3OK).
    pub fn serialize(&self, state: fmi3FMUState) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: a live instance, a handle (the FMU checks it) and a pointer to a local; then a
        // buffer of the announced size.
        unsafe {
            assert_eq!(
                fmi3SerializedFMUStateSize(self.c, state, &mut size),
                fmi3OK,
                "{:?}",
                self.errors()
            );
            let mut bytes = vec![0u8; size];
            assert_eq!(
                fmi3SerializeFMUState(self.c, state, bytes.as_mut_ptr(), size),
                fmi3OK,
                "{:?}",
                self.errors()
            );
            bytes
        }
    }

    /// fmi3DeserializeFMUState into a new state: the status and the state.
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi3Status, fmi3FMUState) {
        let mut state: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: a live instance, `bytes.len()` readable bytes and a pointer to a local handle.
        let status = unsafe { fmi3DeserializeFMUState(self.c, bytes.as_ptr(), bytes.len(), &mut state) };
        (status, state)
    }

    pub fn set_state(&self, state: fmi3FMUState) -> fmi3Status {
        // SAFETY: a live instance and a handle, which the FMU checks.
        unsafe { fmi3SetFMUState(self.c, state) }
    }

    /// fmi3FreeFMUState: on success `*state` becomes NULL.
    pub fn free_state(&self, state: &mut fmi3FMUState) -> fmi3Status {
        // SAFETY: a live instance and a pointer to the caller's handle.
        unsafe { fmi3FreeFMUState(self.c, state) }
    }

    /// fmi3UpdateDiscreteStates: status, discreteStatesNeedUpdate, next event time.
    pub fn update_discrete_states(&self) -> (fmi3Status, bool, Option<f64>) {
        let (status, need, next, _) = self.update_discrete_states_with_flags();
        (status, need, next)
    }

    /// fmi3UpdateDiscreteStates: status, discreteStatesNeedUpdate, next event time,
    /// valuesOfContinuousStatesChanged.
    pub fn update_discrete_states_with_flags(&self) -> (fmi3Status, bool, Option<f64>, bool) {
        let (status, u) = self.update_discrete_states_raw();
        (
            status,
            u.need_update == fmi3True,
            (u.next_event_defined == fmi3True).then_some(u.next_event),
            u.values_changed == fmi3True,
        )
    }

    /// fmi3UpdateDiscreteStates: the status and every output as the FMU wrote it (each flag
    /// starts as 9, neither fmi3True nor fmi3False, so an unwritten one shows).
    pub fn update_discrete_states_raw(&self) -> (fmi3Status, DiscreteUpdate) {
        let mut u = DiscreteUpdate {
            need_update: 9,
            terminate: 9,
            nominals_changed: 9,
            values_changed: 9,
            next_event_defined: 9,
            next_event: f64::NAN,
        };
        // SAFETY: a live instance and pointers to the fields of a local.
        let status = unsafe {
            fmi3UpdateDiscreteStates(
                self.c,
                &mut u.need_update,
                &mut u.terminate,
                &mut u.nominals_changed,
                &mut u.values_changed,
                &mut u.next_event_defined,
                &mut u.next_event,
            )
        };
        (status, u)
    }

    /// The event iteration, then Continuous-Time Mode; the next time event.
    pub fn settle_events(&self) -> Option<f64> {
        loop {
            let (status, need, next) = self.update_discrete_states();
            assert_eq!(status, fmi3OK, "{:?}", self.errors());
            if !need {
                assert_eq!(self.enter_continuous_time_mode(), fmi3OK, "{:?}", self.errors());
                return next;
            }
        }
    }

    pub fn enter_continuous_time_mode(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3EnterContinuousTimeMode(self.c) }
    }

    pub fn enter_event_mode(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3EnterEventMode(self.c) }
    }

    pub fn set_time(&self, t: f64) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3SetTime(self.c, t) }
    }

    pub fn set_states(&self, x: &[f64]) -> fmi3Status {
        // SAFETY: an array of the announced length.
        unsafe { fmi3SetContinuousStates(self.c, x.as_ptr(), x.len()) }
    }

    pub fn get_states(&self, x: &mut [f64]) -> fmi3Status {
        // SAFETY: an array of the announced length.
        unsafe { fmi3GetContinuousStates(self.c, x.as_mut_ptr(), x.len()) }
    }

    pub fn derivatives(&self, dx: &mut [f64]) -> fmi3Status {
        // SAFETY: an array of the announced length.
        unsafe { fmi3GetContinuousStateDerivatives(self.c, dx.as_mut_ptr(), dx.len()) }
    }

    pub fn event_indicators(&self, z: &mut [f64]) -> fmi3Status {
        // SAFETY: an array of the announced length.
        unsafe { fmi3GetEventIndicators(self.c, z.as_mut_ptr(), z.len()) }
    }

    pub fn completed_integrator_step(&self) -> (fmi3Status, bool) {
        let (mut enter, mut term) = (9u8, 9u8);
        // SAFETY: a live instance and pointers to locals.
        let status = unsafe { fmi3CompletedIntegratorStep(self.c, fmi3True, &mut enter, &mut term) };
        (status, enter == fmi3True)
    }

    pub fn terminate(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3Terminate(self.c) }
    }

    pub fn reset(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3Reset(self.c) }
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        self.free();
    }
}
