//! Building the model from the variable values (`fmi2EnterInitializationMode`, and again
//! before outputs are read when something was set in initialisation mode), and, when the
//! model refuses its parameters, finding which of them is to blame.

use super::instance::{first_non_finite, fmt_real, format_value, Instance};
use super::logging::ModelLogAdapter;
use crate::declaration::variables::{Causality, Values, Variable};
use crate::fmi::model::{FmuModel, ModelError, ModelLog, NoLog};

/// At most this many single-parameter trials explain a failed initialisation.
const MAX_BLAME_TRIALS: usize = 64;

impl<M: FmuModel> Instance<M> {
    /// Builds the model from `values` (written with the initial outputs) and checks that every
    /// computed value is finite.
    fn build(values: &mut Values, start_time: f64, log: &mut dyn ModelLog) -> Result<M, ModelError> {
        let model = M::initialize(values, start_time, log)?;
        if let Some(v) = first_non_finite(M::declaration(), values) {
            return Err(ModelError::InvalidParameters(format!(
                "{} is not finite at the start ({}); the parameters are outside the model's range",
                v.name,
                fmt_real(values.real(v.value_reference))
            )));
        }
        Ok(model)
    }

    /// Initialises on a copy of the values, so a failure leaves the instance as it was; the
    /// error names the parameters (or inputs) that cause it.
    pub(super) fn initialize(&mut self) -> Result<(), String> {
        let sim = &mut self.data;
        let mut values = sim.values.clone();
        match Self::build(&mut values, sim.start_time, &mut ModelLogAdapter(&self.logger)) {
            Ok(model) => {
                sim.values = values;
                sim.model = Some(model);
                sim.time = sim.start_time;
                sim.needs_initialization = false;
                sim.inputs_changed = false;
                self.logger.event(&format!(
                    "{} initialised at t = {}",
                    M::declaration().info.model_identifier,
                    sim.start_time
                ));
                Ok(())
            }
            Err(e @ ModelError::InvalidParameters(_)) => Err(self.explain_initialization_failure(e)),
            Err(e) => Err(e.to_string()),
        }
    }

    /// Finds which of the parameters and inputs set away from their start values make the
    /// initialisation fail: each one alone is put back to its start value, and if the model
    /// then initialises, it is named. (The model's own message may use a short name, such as
    /// `I1`, which is ambiguous in the closed loop with `plant.I1` and `ctrl.model.I1`.)
    fn explain_initialization_failure(&self, error: ModelError) -> String {
        let decl = M::declaration();
        let sim = &self.data;
        let changed: Vec<(&Variable, f64)> = decl
            .variables
            .iter()
            .filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input))
            .filter_map(|v| {
                let start = v.start?;
                let x = sim.values.real(v.value_reference);
                (x.to_bits() != start.to_bits()).then_some((v, start))
            })
            .collect();
        if changed.is_empty() {
            return error.to_string();
        }
        let culprits: Vec<String> = changed
            .iter()
            .take(MAX_BLAME_TRIALS)
            .filter(|(v, start)| {
                let mut trial = sim.values.clone();
                trial.set_real(v.value_reference, *start);
                Self::build(&mut trial, sim.start_time, &mut NoLog).is_ok()
            })
            .map(|(v, start)| {
                format!(
                    "{} = {} (start value {})",
                    v.name,
                    format_value(v, sim.values.real(v.value_reference)),
                    format_value(v, *start)
                )
            })
            .collect();
        if culprits.is_empty() {
            let list: Vec<String> = changed
                .iter()
                .take(16)
                .map(|(v, _)| format!("{} = {}", v.name, format_value(v, sim.values.real(v.value_reference))))
                .collect();
            format!(
                "{error} (set away from their start values: {}{})",
                list.join(", "),
                if changed.len() > list.len() { ", ..." } else { "" }
            )
        } else {
            format!("{error}: caused by {}", culprits.join(", "))
        }
    }

    /// Brings outputs up to date before they are read.
    pub(super) fn refresh(&mut self) -> Result<(), String> {
        if self.data.needs_initialization {
            self.initialize()?;
        }
        let sim = &mut self.data;
        if sim.inputs_changed {
            if let Some(model) = sim.model.as_mut() {
                model.inputs_changed(&mut sim.values);
            }
            sim.inputs_changed = false;
            if let Some(v) = first_non_finite(M::declaration(), &sim.values) {
                return Err(format!("{} became non-finite after an input was set", v.name));
            }
        }
        if sim.states_changed {
            if let Some(model) = sim.model.as_mut() {
                model.update_outputs(&mut sim.values);
            }
            sim.states_changed = false;
            if let Some(v) = first_non_finite(M::declaration(), &sim.values) {
                return Err(format!(
                    "{} is not finite at t = {} for the time and states the solver set",
                    v.name,
                    fmt_real(sim.time)
                ));
            }
        }
        Ok(())
    }
}
