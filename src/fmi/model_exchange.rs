//! Model Exchange (FMI 2.0 §3, docs/model.md §9): the importer's solver sets the time and the
//! continuous states, reads derivatives and event indicators, and at time events lets the
//! model run its sampled parts. The checks here (finite time and states, the lengths of the
//! arrays, what may be set when) are the model-exchange counterpart of [`super::stepping`].

use super::instance::{first_non_finite, fmt_real, unknown_value_reference, Instance};
use super::logging::ModelLogAdapter;
use super::stepping::TIME_TOLERANCE;
use crate::declaration::variables::Values;
use crate::fmi::model::{EventUpdate, FmuModel};

impl<M: FmuModel> Instance<M> {
    fn model_mut(&mut self) -> Result<&mut M, String> {
        if self.data.needs_initialization {
            self.initialize()?;
        }
        self.data
            .model
            .as_mut()
            .ok_or_else(|| "the model is not initialised".into())
    }

    /// An event happens at the current time: no time before it may be set any more.
    pub(super) fn mark_event(&mut self) {
        let sim = &mut self.data;
        sim.earliest_settable_time = sim.earliest_settable_time.max(sim.time);
        sim.last_completed_step_time = sim.time;
    }

    /// `fmi2SetTime`: forward, or back as far as the solver may still interpolate (to the
    /// step before the last completed one), never before the start or the last event.
    pub(super) fn set_model_time(&mut self, t: f64) -> Result<(), String> {
        if !t.is_finite() {
            return Err(format!("time {t} is not finite"));
        }
        let earliest = self.data.earliest_settable_time;
        if t < earliest - TIME_TOLERANCE * earliest.abs().max(1.0) {
            return Err(format!(
                "time {} is before {}, the earliest time that may be set now (the start time, the last event or the second last completed integrator step): going back in time is forbidden",
                fmt_real(t),
                fmt_real(earliest)
            ));
        }
        self.model_mut()?.set_time(t);
        self.data.time = t;
        self.data.states_changed = true;
        Ok(())
    }

    /// `fmi2SetContinuousStates`: all states at once, all finite, or nothing is set.
    pub(super) fn set_states(&mut self, x: &[f64]) -> Result<(), String> {
        let decl = M::declaration();
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "x[{k}] ({}) = {} is not finite; no state was set",
                decl.variables[decl.states[k].state as usize].name, x[k]
            ));
        }
        self.model_mut()?.set_continuous_states(x);
        self.data.states_changed = true;
        Ok(())
    }

    /// `fmi2GetContinuousStates`.
    pub(super) fn states(&mut self, x: &mut [f64]) -> Result<(), String> {
        x.copy_from_slice(self.model_mut()?.continuous_states());
        Ok(())
    }

    /// `fmi2GetDerivatives`: never a non-finite value (the states are outside the model's range).
    pub(super) fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        let decl = M::declaration();
        self.finite_evaluation(dx, M::derivatives, |k| {
            decl.variables[decl.states[k].derivative as usize].name.clone()
        })
    }

    /// `fmi2GetEventIndicators`, likewise.
    pub(super) fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), String> {
        self.finite_evaluation(z, M::event_indicators, |k| format!("event indicator {k}"))
    }

    /// `evaluate` of the model at the current values into `out`, refused when an element (named
    /// in the message by `name`) is not finite.
    fn finite_evaluation(
        &mut self,
        out: &mut [f64],
        evaluate: impl FnOnce(&mut M, &Values, &mut [f64]),
        name: impl Fn(usize) -> String,
    ) -> Result<(), String> {
        self.model_mut()?;
        let sim = &mut self.data;
        let model = sim.model.as_mut().ok_or("the model is not initialised")?;
        evaluate(model, &sim.values, out);
        if let Some(k) = out.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "{} = {} at t = {} is not finite: the states are outside the model's range",
                name(k),
                out[k],
                fmt_real(sim.time)
            ));
        }
        Ok(())
    }

    /// `fmi2NewDiscreteStates`: the sampled parts due now run; returns the next time event.
    pub(super) fn update_discrete_states(&mut self) -> Result<EventUpdate, String> {
        self.refresh()?;
        let sim = &mut self.data;
        let model = sim.model.as_mut().ok_or("the model is not initialised")?;
        let next = model
            .update_discrete_states(&mut sim.values, &mut ModelLogAdapter(&self.logger))
            .map_err(|e| e.to_string())?;
        sim.states_changed = false;
        if let Some(v) = first_non_finite(M::declaration(), &sim.values) {
            return Err(format!("{} became non-finite at t = {}", v.name, sim.time));
        }
        Ok(next)
    }

    /// `fmi2GetDirectionalDerivative` (model exchange and co-simulation alike).
    pub(super) fn directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        let decl = M::declaration();
        for &vr in unknown.iter().chain(known) {
            if decl.variable(vr).is_none() {
                return Err(unknown_value_reference(vr, decl.variables.len()));
            }
        }
        if let Some(k) = seed.iter().position(|v| !v.is_finite()) {
            return Err(format!("seed value {k} = {} is not finite", seed[k]));
        }
        self.refresh()?;
        let sim = &self.data;
        let model = sim.model.as_ref().ok_or("the model is not initialised")?;
        model
            .directional_derivative(&sim.values, known, seed, unknown, out)
            .map_err(|e| e.to_string())
    }
}
