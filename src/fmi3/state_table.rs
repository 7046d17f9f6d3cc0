//! Where each FMI 3.0 function may be called: Model Exchange (standard §3.2) and Co-Simulation
//! (§4.2), one rule per function (or group of functions alike), in the same form as the FMI
//! 2.0 table (`src/fmi2/state_table.rs`). Configuration, reconfiguration, clock activation and
//! intermediate update are never entered: the models have no structural parameters, no clocks
//! and no intermediate updates (their functions are refused in every state).

use crate::fmi::state_machine::{CallRule, FmiState, FmiState::*, Interface};

/// Where values may be read (the error state for diagnosis, as in FMI 2.0).
const GETTABLE: &[FmiState] = &[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    Terminated,
    Error,
];

/// Every state an FMI 3.0 instance can be in but the fatal one: where values may be read, and
/// Instantiated.
const ALIVE: CallRule = CallRule::common(GETTABLE).or_in(&[Instantiated]);

pub const SET_DEBUG_LOGGING: CallRule = ALIVE;
pub const ENTER_INITIALIZATION_MODE: CallRule = CallRule::common(&[Instantiated]);
pub const EXIT_INITIALIZATION_MODE: CallRule = CallRule::common(&[InitializationMode]);
/// Model Exchange from Continuous-Time Mode; Co-Simulation from Step Mode (with eventModeUsed).
pub const ENTER_EVENT_MODE: CallRule = CallRule::common(&[ContinuousTimeMode, StepMode]);
pub const TERMINATE: CallRule = CallRule::common(&[EventMode, ContinuousTimeMode, StepMode]);
pub const RESET: CallRule = ALIVE;
pub const GET_VALUES: CallRule = CallRule::common(GETTABLE);
/// Float64 variables (which ones, by causality and variability, is the setting rules' job).
pub const SET_FLOAT: CallRule = CallRule::common(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
]);
/// Int32, Boolean and the other discrete types: not in Continuous-Time Mode (they are never
/// continuous).
pub const SET_DISCRETE: CallRule = CallRule::common(&[Instantiated, InitializationMode, EventMode, StepMode]);
/// fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState and the serialisation functions.
pub const FMU_STATE: CallRule = ALIVE;
pub const GET_DIRECTIONAL_DERIVATIVE: CallRule = CallRule::common(GETTABLE);
/// A function these FMUs do not provide: refused with a message in every state but fatal.
pub const NOT_PROVIDED: CallRule = ALIVE;
/// fmi3UpdateDiscreteStates and fmi3EvaluateDiscreteStates (Model Exchange, and Co-Simulation
/// with eventModeUsed).
pub const UPDATE_DISCRETE_STATES: CallRule = CallRule::common(&[EventMode]);

// Model Exchange.
pub const ENTER_CONTINUOUS_TIME_MODE: CallRule = CallRule::model_exchange(&[EventMode]);
/// fmi3CompletedIntegratorStep and fmi3SetContinuousStates.
pub const CONTINUOUS_TIME: CallRule = CallRule::model_exchange(&[ContinuousTimeMode]);
pub const SET_TIME: CallRule = CallRule::model_exchange(&[EventMode, ContinuousTimeMode]);
/// The derivatives, event indicators, states and nominals.
pub const ME_INQUIRY: CallRule =
    CallRule::model_exchange(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
pub const GET_NOMINALS_OF_CONTINUOUS_STATES: CallRule = ME_INQUIRY.or_in(&[Instantiated]);
/// fmi3GetNumberOfContinuousStates and fmi3GetNumberOfEventIndicators.
pub const GET_NUMBER_OF: CallRule = CallRule {
    interface: Some(Interface::ModelExchange),
    ..ALIVE
};

// Co-Simulation.
/// From Event Mode only ("to change from Event Mode into Step Mode"); without eventModeUsed,
/// fmi3ExitInitializationMode itself enters Step Mode.
pub const ENTER_STEP_MODE: CallRule = CallRule::co_simulation(&[EventMode]);
pub const DO_STEP: CallRule = CallRule::co_simulation(&[StepMode]);
pub const GET_OUTPUT_DERIVATIVES: CallRule = CallRule::co_simulation(&[StepMode, Terminated, Error]);
