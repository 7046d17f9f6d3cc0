//! The FMI 3.0 state machines (standard §3.2 Model Exchange, §4.2 Co-Simulation) as masks over
//! the instance states shared with FMI 2.0 ([`FmiState`]): FMI 3's *Step Mode* is
//! [`FmiState::StepComplete`]. The states of configuration, clock activation, intermediate update
//! and reconfiguration are never entered: the models have no structural parameters, no clocks
//! and no intermediate updates (their functions are refused in every state).

use crate::fmi2::state_machine::FmiState::{self, *};
use crate::fmi2::state_machine::Interface;

const fn mask(states: &[FmiState]) -> u16 {
    let mut m = 0;
    let mut k = 0;
    while k < states.len() {
        m |= states[k] as u16;
        k += 1;
    }
    m
}

/// Every state but the fatal one.
pub const ANY_BUT_FATAL: u16 = mask(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    Terminated,
    Error,
]);
/// Where values may be read (the error state for diagnosis, as in FMI 2).
pub const GETTABLE: u16 = mask(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    Terminated,
    Error,
]);
/// Where Float64 variables may be set (which ones, by causality and variability, is the
/// setting rules' job).
pub const FLOAT_SETTABLE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
]);
/// Where Int32 and Boolean variables may be set (not in Continuous-Time Mode: they are never
/// continuous).
pub const DISCRETE_SETTABLE: u16 = mask(&[Instantiated, InitializationMode, EventMode, StepComplete]);
pub const ENTER_INITIALIZATION: u16 = Instantiated as u16;
pub const EXIT_INITIALIZATION: u16 = InitializationMode as u16;
pub const ENTER_EVENT_MODE: u16 = mask(&[ContinuousTimeMode, StepComplete]);
pub const TERMINATE: u16 = mask(&[EventMode, ContinuousTimeMode, StepComplete]);
pub const DIRECTIONAL_DERIVATIVE: u16 = mask(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    Terminated,
    Error,
]);
pub const UPDATE_DISCRETE_STATES: u16 = EventMode as u16;
pub const ENTER_CONTINUOUS_TIME_MODE: u16 = EventMode as u16;
pub const CONTINUOUS_TIME: u16 = ContinuousTimeMode as u16;
pub const SET_TIME: u16 = mask(&[EventMode, ContinuousTimeMode]);
pub const ME_INQUIRY: u16 = mask(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
/// Co-Simulation: from Event Mode only ("to change from Event Mode into Step Mode"); without
/// eventModeUsed, fmi3ExitInitializationMode itself enters Step Mode.
pub const ENTER_STEP_MODE: u16 = EventMode as u16;
pub const DO_STEP: u16 = StepComplete as u16;
pub const OUTPUT_DERIVATIVES: u16 = mask(&[StepComplete, Terminated, Error]);

/// Model Exchange only.
pub const ME: Option<Interface> = Some(Interface::ModelExchange);
/// Co-Simulation only.
pub const CS: Option<Interface> = Some(Interface::CoSimulation);
/// Both interfaces.
pub const COMMON: Option<Interface> = None;
