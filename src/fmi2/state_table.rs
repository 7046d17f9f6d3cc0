//! Where each FMI 2.0 function may be called: Co-Simulation (standard §4.2.4) and Model
//! Exchange (§3.2.3), one rule per function (or group of functions alike), in the same form as
//! the FMI 3.0 table (`src/fmi3/state_table.rs`). `stepComplete` is [`FmiState::StepMode`](crate::fmi::FmiState::StepMode).

use crate::fmi::state_machine::{CallRule, FmiState::*, ALIVE};

const AFTER_INITIALIZATION: &[crate::fmi::FmiState] = &[
    InitializationMode,
    StepMode,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
];
/// Where variables may be set (which ones, by causality and variability, is the setting
/// rules' job).
const SETTABLE: &[crate::fmi::FmiState] = &[
    Instantiated,
    InitializationMode,
    StepMode,
    EventMode,
    ContinuousTimeMode,
];

pub const SET_DEBUG_LOGGING: CallRule = CallRule::common(ALIVE);
pub const FREE_INSTANCE: CallRule = CallRule::common(ALIVE).or_in(&[Fatal]);
pub const SETUP_EXPERIMENT: CallRule = CallRule::common(&[Instantiated]);
pub const ENTER_INITIALIZATION_MODE: CallRule = CallRule::common(&[Instantiated]);
pub const EXIT_INITIALIZATION_MODE: CallRule = CallRule::common(&[InitializationMode]);
pub const TERMINATE: CallRule = CallRule::common(&[StepMode, StepFailed, StepCanceled, EventMode, ContinuousTimeMode]);
pub const RESET: CallRule = CallRule::common(AFTER_INITIALIZATION).or_in(&[Instantiated]);
pub const GET_VALUES: CallRule = CallRule::common(AFTER_INITIALIZATION);
pub const SET_VALUES: CallRule = CallRule::common(SETTABLE);
/// fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate and the serialisation functions.
pub const FMU_STATE: CallRule = CallRule::common(AFTER_INITIALIZATION).or_in(&[Instantiated]);
pub const GET_DIRECTIONAL_DERIVATIVE: CallRule = CallRule::common(AFTER_INITIALIZATION);

// Co-Simulation.
pub const SET_REAL_INPUT_DERIVATIVES: CallRule = CallRule::co_simulation(SETTABLE);
pub const GET_REAL_OUTPUT_DERIVATIVES: CallRule =
    CallRule::co_simulation(&[StepMode, StepFailed, StepCanceled, Terminated, Error]);
pub const DO_STEP: CallRule = CallRule::co_simulation(&[StepMode]);
pub const CANCEL_STEP: CallRule = CallRule::co_simulation(&[StepInProgress]);
pub const GET_STATUS: CallRule =
    CallRule::co_simulation(&[StepMode, StepInProgress, StepFailed, StepCanceled, Terminated]);

// Model Exchange.
pub const ENTER_EVENT_MODE: CallRule = CallRule::model_exchange(&[EventMode, ContinuousTimeMode]);
pub const NEW_DISCRETE_STATES: CallRule = CallRule::model_exchange(&[EventMode]);
pub const ENTER_CONTINUOUS_TIME_MODE: CallRule = CallRule::model_exchange(&[EventMode]);
pub const COMPLETED_INTEGRATOR_STEP: CallRule = CallRule::model_exchange(&[ContinuousTimeMode]);
pub const SET_TIME: CallRule = CallRule::model_exchange(&[EventMode, ContinuousTimeMode]);
pub const SET_CONTINUOUS_STATES: CallRule = CallRule::model_exchange(&[ContinuousTimeMode]);
/// fmi2GetEventIndicators and fmi2GetContinuousStates.
pub const ME_INQUIRY: CallRule =
    CallRule::model_exchange(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
pub const GET_DERIVATIVES: CallRule = CallRule::model_exchange(&[EventMode, ContinuousTimeMode, Terminated, Error]);
pub const GET_NOMINALS_OF_CONTINUOUS_STATES: CallRule =
    CallRule::model_exchange(&[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error]);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_but_free_instance_after_fatal() {
        for rule in [SET_DEBUG_LOGGING, RESET, GET_VALUES, FMU_STATE, DO_STEP] {
            assert!(!rule.allows(Fatal));
        }
        assert!(FREE_INSTANCE.allows(Fatal));
    }

    #[test]
    fn after_error_only_recovery_and_inspection() {
        let rules = [
            ("SetDebugLogging", SET_DEBUG_LOGGING),
            ("FreeInstance", FREE_INSTANCE),
            ("SetupExperiment", SETUP_EXPERIMENT),
            ("EnterInitializationMode", ENTER_INITIALIZATION_MODE),
            ("ExitInitializationMode", EXIT_INITIALIZATION_MODE),
            ("Terminate", TERMINATE),
            ("Reset", RESET),
            ("GetValues", GET_VALUES),
            ("SetValues", SET_VALUES),
            ("FmuState", FMU_STATE),
            ("DoStep", DO_STEP),
        ];
        let allowed: Vec<_> = rules.iter().filter(|(_, r)| r.allows(Error)).map(|(n, _)| *n).collect();
        assert_eq!(
            allowed,
            ["SetDebugLogging", "FreeInstance", "Reset", "GetValues", "FmuState"]
        );
    }
}
