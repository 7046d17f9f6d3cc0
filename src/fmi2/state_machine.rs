//! The FMI 2.0 co-simulation state machine (standard §4.2.4): which function may be called in
//! which state.

use serde::{Deserialize, Serialize};

/// States of a co-simulation slave. `StepInProgress` is never observable here because
/// `fmi2DoStep` always completes synchronously.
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
}

impl FmiState {
    pub const ALL: [FmiState; 9] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::StepComplete,
        Self::StepInProgress,
        Self::StepFailed,
        Self::StepCanceled,
        Self::Terminated,
        Self::Error,
        Self::Fatal,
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
]);
const AFTER_INIT: u16 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const SETTABLE: u16 = mask(&[Instantiated, InitializationMode, StepComplete]);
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
}

impl Function {
    /// States in which the standard allows the call.
    pub fn allowed_states(self) -> u16 {
        match self {
            Self::SetDebugLogging => ANY_BUT_FATAL,
            Self::FreeInstance => ANY_BUT_FATAL | Fatal.bit(),
            Self::SetupExperiment | Self::EnterInitializationMode => Instantiated.bit(),
            Self::ExitInitializationMode => InitializationMode.bit(),
            Self::Terminate => mask(&[StepComplete, StepFailed, StepCanceled]),
            Self::Reset => STATE_OPS,
            Self::GetValues | Self::GetDirectionalDerivative => AFTER_INIT,
            Self::SetValues | Self::SetRealInputDerivatives => SETTABLE,
            Self::FmuState => STATE_OPS,
            Self::GetRealOutputDerivatives => mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]),
            Self::DoStep => StepComplete.bit(),
            Self::CancelStep => StepInProgress.bit(),
            Self::GetStatus => mask(&[StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated]),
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
