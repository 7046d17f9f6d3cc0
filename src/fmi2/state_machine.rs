//! The FMI 2.0 state machines of co-simulation (standard §4.2.4) and model exchange (§3.2.3):
//! which function may be called in which state. An instance lives in the states of one
//! interface only, so one mask per function serves both (as in the FMI reference FMUs); the
//! functions of the other interface are refused by [`Function::interface`] first.

use serde::{Deserialize, Serialize};

/// States of an instance. `StepInProgress` is never observable here because `fmi2DoStep`
/// always completes synchronously. `StepComplete` … `StepCanceled` are co-simulation states,
/// `EventMode` and `ContinuousTimeMode` model-exchange states; the others are common.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FmiState {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8,
    EventMode = 1 << 9,
    ContinuousTimeMode = 1 << 10,
}

/// The interface an instance was created for (`fmuType` of `fmi2Instantiate`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl FmiState {
    pub const ALL: [FmiState; 11] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::StepComplete,
        Self::StepInProgress,
        Self::StepFailed,
        Self::StepCanceled,
        Self::Terminated,
        Self::Error,
        Self::Fatal,
        Self::EventMode,
        Self::ContinuousTimeMode,
    ];

    pub fn bit(self) -> u16 {
        self as u16
    }
}

use FmiState::*;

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
const ANY_BUT_FATAL: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
const AFTER_INIT: u16 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
/// Where variables may be set (which ones, by causality and variability, is `setting`'s job).
const SETTABLE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
]);
/// Where the model-exchange inquiries of states and event indicators are allowed.
const ME_INQUIRY: u16 = mask(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
/// The FMU-state functions and reset: everywhere a getter may be called, and before initialisation.
const STATE_OPS: u16 = AFTER_INIT | Instantiated as u16;

/// The functions that take an instance, for the allowed-state table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetValues,
    SetValues,
    FmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetEventIndicators,
    GetContinuousStates,
    GetDerivatives,
    GetNominalsOfContinuousStates,
}

impl Function {
    /// States in which the standard allows the call.
    pub fn allowed_states(self) -> u16 {
        match self {
            Self::SetDebugLogging => ANY_BUT_FATAL,
            Self::FreeInstance => ANY_BUT_FATAL | Fatal.bit(),
            Self::SetupExperiment | Self::EnterInitializationMode => Instantiated.bit(),
            Self::ExitInitializationMode => InitializationMode.bit(),
            Self::Terminate => mask(&[StepComplete, StepFailed, StepCanceled, EventMode, ContinuousTimeMode]),
            Self::Reset => STATE_OPS,
            Self::GetValues | Self::GetDirectionalDerivative => AFTER_INIT,
            Self::SetValues | Self::SetRealInputDerivatives => SETTABLE,
            Self::FmuState => STATE_OPS,
            Self::GetRealOutputDerivatives => mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]),
            Self::DoStep => StepComplete.bit(),
            Self::CancelStep => StepInProgress.bit(),
            Self::GetStatus => mask(&[StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated]),
            Self::EnterEventMode => mask(&[EventMode, ContinuousTimeMode]),
            Self::NewDiscreteStates | Self::EnterContinuousTimeMode => EventMode.bit(),
            Self::CompletedIntegratorStep | Self::SetContinuousStates => ContinuousTimeMode.bit(),
            Self::SetTime => mask(&[EventMode, ContinuousTimeMode]),
            Self::GetEventIndicators | Self::GetContinuousStates => ME_INQUIRY,
            Self::GetDerivatives => mask(&[EventMode, ContinuousTimeMode, Terminated, Error]),
            Self::GetNominalsOfContinuousStates => {
                mask(&[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error])
            }
        }
    }

    /// The interface a function belongs to, or `None` for the common functions.
    pub fn interface(self) -> Option<Interface> {
        match self {
            Self::SetRealInputDerivatives
            | Self::GetRealOutputDerivatives
            | Self::DoStep
            | Self::CancelStep
            | Self::GetStatus => Some(Interface::CoSimulation),
            Self::EnterEventMode
            | Self::NewDiscreteStates
            | Self::EnterContinuousTimeMode
            | Self::CompletedIntegratorStep
            | Self::SetTime
            | Self::SetContinuousStates
            | Self::GetEventIndicators
            | Self::GetContinuousStates
            | Self::GetDerivatives
            | Self::GetNominalsOfContinuousStates => Some(Interface::ModelExchange),
            _ => None,
        }
    }

    pub fn allowed_in(self, state: FmiState) -> bool {
        self.allowed_states() & state.bit() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_but_free_instance_after_fatal() {
        for f in [
            Function::SetDebugLogging,
            Function::Reset,
            Function::GetValues,
            Function::FmuState,
            Function::DoStep,
        ] {
            assert!(!f.allowed_in(Fatal));
        }
        assert!(Function::FreeInstance.allowed_in(Fatal));
    }

    #[test]
    fn after_error_only_recovery_and_inspection() {
        let allowed: Vec<_> = [
            Function::SetDebugLogging,
            Function::FreeInstance,
            Function::SetupExperiment,
            Function::EnterInitializationMode,
            Function::ExitInitializationMode,
            Function::Terminate,
            Function::Reset,
            Function::GetValues,
            Function::SetValues,
            Function::FmuState,
            Function::DoStep,
        ]
        .into_iter()
        .filter(|f| f.allowed_in(Error))
        .collect();
        assert_eq!(
            allowed,
            [
                Function::SetDebugLogging,
                Function::FreeInstance,
                Function::Reset,
                Function::GetValues,
                Function::FmuState
            ]
        );
    }
}
