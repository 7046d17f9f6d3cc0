//! The call-sequence states of an instance, for both standards, and the one mask type their
//! per-function tables are written in (`src/fmi2/state_table.rs`, `src/fmi3/state_table.rs`,
//! side by side like the masks of the FMI reference FMUs).
//!
//! An instance lives in the states of one interface only (Co-Simulation or Model Exchange), so
//! one mask per function serves both; a function of the other interface is refused first, by
//! [`CallRule::interface`].

use serde::{Deserialize, Serialize};

/// States of an instance. Common: `Instantiated`, `InitializationMode`, `Terminated`, `Error`,
/// `Fatal`. Model Exchange: `EventMode`, `ContinuousTimeMode`. Co-Simulation: `StepMode` (FMI
/// 3.0 "Step Mode", FMI 2.0 "stepComplete"), and, FMI 2.0 only, `StepInProgress`,
/// `StepFailed`, `StepCanceled` (never entered: a step always completes synchronously).
/// FMI 3.0 Co-Simulation with `eventModeUsed` also uses `EventMode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FmiState {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepMode = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8,
    EventMode = 1 << 9,
    ContinuousTimeMode = 1 << 10,
}

impl FmiState {
    pub const ALL: [FmiState; 11] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::StepMode,
        Self::StepInProgress,
        Self::StepFailed,
        Self::StepCanceled,
        Self::Terminated,
        Self::Error,
        Self::Fatal,
        Self::EventMode,
        Self::ContinuousTimeMode,
    ];
}

/// The interface an instance was created for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

/// A set of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateMask(u16);

impl StateMask {
    /// The states listed.
    pub const fn of(states: &[FmiState]) -> Self {
        let mut m = 0;
        let mut k = 0;
        while k < states.len() {
            m |= states[k] as u16;
            k += 1;
        }
        Self(m)
    }

    /// The states of both masks.
    pub const fn or(self, other: StateMask) -> Self {
        Self(self.0 | other.0)
    }

    pub const fn contains(self, state: FmiState) -> bool {
        self.0 & state as u16 != 0
    }
}

/// Where a function may be called: the states the standard allows, and the interface it
/// belongs to (`None`: both).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CallRule {
    pub states: StateMask,
    pub interface: Option<Interface>,
}

impl CallRule {
    /// A function of both interfaces.
    pub const fn common(states: &[FmiState]) -> Self {
        Self {
            states: StateMask::of(states),
            interface: None,
        }
    }

    /// A Co-Simulation function.
    pub const fn co_simulation(states: &[FmiState]) -> Self {
        Self {
            states: StateMask::of(states),
            interface: Some(Interface::CoSimulation),
        }
    }

    /// A Model Exchange function.
    pub const fn model_exchange(states: &[FmiState]) -> Self {
        Self {
            states: StateMask::of(states),
            interface: Some(Interface::ModelExchange),
        }
    }

    /// The same function allowed in `states` as well.
    pub const fn or_in(self, states: &[FmiState]) -> Self {
        Self {
            states: self.states.or(StateMask::of(states)),
            interface: self.interface,
        }
    }

    pub const fn allows(self, state: FmiState) -> bool {
        self.states.contains(state)
    }
}

/// Every state but the fatal one.
pub const ALIVE: &[FmiState] = &[
    FmiState::Instantiated,
    FmiState::InitializationMode,
    FmiState::StepMode,
    FmiState::StepInProgress,
    FmiState::StepFailed,
    FmiState::StepCanceled,
    FmiState::Terminated,
    FmiState::Error,
    FmiState::EventMode,
    FmiState::ContinuousTimeMode,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_hold_exactly_their_states() {
        let rule = CallRule::co_simulation(&[FmiState::StepMode]).or_in(&[FmiState::Terminated]);
        for s in FmiState::ALL {
            assert_eq!(
                rule.allows(s),
                matches!(s, FmiState::StepMode | FmiState::Terminated),
                "{s:?}"
            );
        }
        assert!(!CallRule::common(ALIVE).allows(FmiState::Fatal));
        assert_eq!(rule.interface, Some(Interface::CoSimulation));
    }
}
