//! FMU states (FMI 2.0 §2.1.8): the snapshots an instance handed out, identified by the
//! address of their box, which is what the importer holds as `fmi2FMUstate`. They belong to
//! the instance and are freed with it at the latest.

use super::instance::{Instance, InstanceData};
use super::serialization;
use super::state_machine::{FmiState, Interface};
use crate::fmi::model::FmuModel;
use serde::{Deserialize, Serialize};
use std::ffi::c_void;

/// A saved FMU state: the state-machine state and the instance data.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "M: FmuModel")]
pub struct Snapshot<M: FmuModel> {
    /// The interface of the instance that saved it: a state continues only in its own.
    interface: Interface,
    fmi_state: FmiState,
    data: InstanceData<M>,
}

/// The states an instance handed out.
pub struct StatePool<M: FmuModel> {
    saved: Vec<Box<Snapshot<M>>>,
}

impl<M: FmuModel> Default for StatePool<M> {
    fn default() -> Self {
        Self { saved: Vec::new() }
    }
}

/// The states in which `fmi2GetFMUstate` may be called: the only ones a saved state can hold.
fn savable(state: FmiState) -> bool {
    matches!(
        state,
        FmiState::Instantiated
            | FmiState::InitializationMode
            | FmiState::StepMode
            | FmiState::Terminated
            | FmiState::Error
            | FmiState::EventMode
            | FmiState::ContinuousTimeMode
    )
}

impl<M: FmuModel> StatePool<M> {
    fn position(&self, state: *mut c_void) -> Option<usize> {
        self.saved
            .iter()
            .position(|s| std::ptr::eq(&**s as *const Snapshot<M> as *const c_void, state))
    }

    fn add(&mut self, snapshot: Snapshot<M>) -> *mut c_void {
        let boxed = Box::new(snapshot);
        let handle = &*boxed as *const Snapshot<M> as *mut c_void;
        self.saved.push(boxed);
        handle
    }

    /// Stores `snapshot` in `existing` if that is one of ours (the standard's reuse of a state
    /// handed out before), or in a new state for NULL.
    pub fn save(&mut self, snapshot: Snapshot<M>, existing: *mut c_void) -> Result<*mut c_void, String> {
        if existing.is_null() {
            return Ok(self.add(snapshot));
        }
        let k = self
            .position(existing)
            .ok_or("*FMUstate is not NULL and is not a state of this instance")?;
        *self.saved[k] = snapshot;
        Ok(existing)
    }

    /// The saved state `state`, if it is one of ours and was saved by an instance of
    /// `interface`.
    pub fn get_for(&self, state: *mut c_void, interface: Interface) -> Result<&Snapshot<M>, String> {
        let snapshot = self.get(state)?;
        if snapshot.interface != interface {
            return Err(format!(
                "the state was saved by a {:?} instance and cannot continue in this {interface:?} instance",
                snapshot.interface
            ));
        }
        Ok(snapshot)
    }

    pub fn get(&self, state: *mut c_void) -> Result<&Snapshot<M>, String> {
        self.position(state)
            .map(|k| &*self.saved[k])
            .ok_or_else(|| "not a state of this instance".to_string())
    }

    pub fn free(&mut self, state: *mut c_void) -> Result<(), String> {
        let k = self.position(state).ok_or("not a state of this instance")?;
        self.saved.swap_remove(k);
        Ok(())
    }

    pub fn serialize(&self, state: *mut c_void) -> Result<Vec<u8>, String> {
        serialization::serialize(M::declaration(), self.get(state)?)
    }

    /// Decodes `bytes` into a new state. (`*FMUstate` on entry to `fmi2DeSerializeFMUstate` may
    /// be uninitialised, so it is never looked at: the result is always a new state.)
    pub fn deserialize(&mut self, bytes: &[u8], interface: Interface) -> Result<*mut c_void, String> {
        let snapshot: Snapshot<M> = serialization::deserialize(M::declaration(), bytes)?;
        if snapshot.interface != interface {
            return Err(format!(
                "the state was saved by a {:?} instance and cannot continue in this {interface:?} instance",
                snapshot.interface
            ));
        }
        if snapshot.data.values.len() != M::declaration().variables.len() {
            return Err("the state holds the wrong number of variables".into());
        }
        if !savable(snapshot.fmi_state) {
            return Err(format!(
                "the state claims the instance state {:?}, which no saved state can have",
                snapshot.fmi_state
            ));
        }
        Ok(self.add(snapshot))
    }
}

impl<M: FmuModel> Instance<M> {
    pub(super) fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            interface: self.interface,
            fmi_state: self.state,
            data: self.data.clone(),
        }
    }

    pub(super) fn restore(&mut self, snapshot: Snapshot<M>) {
        self.data = snapshot.data;
        self.state = snapshot.fmi_state;
    }
}
