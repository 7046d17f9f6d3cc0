//! Reading and writing variables: which variable may be set when (FMI 2.0 §2.2.7 and the
//! causality/variability table), range and finiteness checks, and tunable parameters taking
//! effect between steps. A refused call changes nothing.

use super::instance::{first_non_finite, fmt_real, format_value, Instance};
use super::logging::ModelLogAdapter;
use super::state_machine::FmiState;
use crate::declaration::variables::{Causality, Values, VarType, Variability};
use crate::fmi::model::FmuModel;

/// Stores `values` (already checked) at `vrs`.
fn write_values<T: Copy>(target: &mut Values, vrs: &[u32], values: &[T], as_real: &impl Fn(T) -> f64) {
    for (&vr, &value) in vrs.iter().zip(values) {
        target.set_real(vr, as_real(value));
    }
}

impl<M: FmuModel> Instance<M> {
    /// Reads values. In the error state nothing is recomputed: the values are those at the
    /// time of the error (for diagnosis), which in Model Exchange are those at the time and
    /// states the solver set last (the outputs follow them as they do outside the error state,
    /// so fmi2GetReal and fmi2GetContinuousStates agree). A value that is not finite is never
    /// handed out.
    pub(super) fn get<T>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        ty: VarType,
        read: impl Fn(&Values, u32) -> T,
    ) -> Result<(), String> {
        for &vr in vrs {
            Self::variable(vr, ty)?;
        }
        if self.state != FmiState::Error {
            self.refresh()?;
        } else if self.data.states_changed {
            let sim = &mut self.data;
            if let Some(model) = sim.model.as_mut() {
                model.update_outputs(&mut sim.values);
            }
            sim.states_changed = false;
        }
        let values = &self.data.values;
        if let Some(&vr) = vrs.iter().find(|&&vr| !values.real(vr).is_finite()) {
            return Err(format!(
                "{} has no finite value (the last computation failed)",
                M::declaration().variables[vr as usize].name
            ));
        }
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = read(values, vr);
        }
        Ok(())
    }

    /// Checks every requested assignment before applying any, so a refused call changes nothing.
    pub(super) fn set<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        ty: VarType,
        as_real: impl Fn(T) -> f64,
    ) -> Result<(), String> {
        let before_initialization = matches!(self.state, FmiState::Instantiated | FmiState::InitializationMode);
        let mut any_tunable = false;
        let mut any_input = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = Self::variable(vr, ty)?;
            let x = as_real(value);
            match (v.causality, v.variability) {
                (Causality::Input, _) => any_input = true,
                // FMI 2.0 §3.2.3: in Continuous-Time Mode only continuous inputs may change;
                // tunable parameters wait for Event Mode.
                (Causality::Parameter, Variability::Tunable) if self.state == FmiState::ContinuousTimeMode => {
                    return Err(format!(
                        "{} is a tunable parameter: in Continuous-Time Mode only inputs can be set (enter Event Mode first)",
                        v.name
                    ));
                }
                (Causality::Parameter, Variability::Tunable) => any_tunable = true,
                (Causality::Parameter, _) => {
                    if !before_initialization {
                        return Err(format!(
                            "{} is a fixed parameter: it can only be set before initialisation mode is left",
                            v.name
                        ));
                    }
                }
                (c, _) => {
                    return Err(format!(
                        "{} is a variable of causality {} and cannot be set",
                        v.name,
                        c.as_str()
                    ))
                }
            }
            if !x.is_finite() {
                return Err(format!("{} = {x} is not a finite number; nothing was set", v.name));
            }
            if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
                // Bounds in the variable's own type (an Integer's as integers); an absent
                // bound is the open end of the range.
                let bound = |b: Option<f64>, open: &str| b.map_or_else(|| open.to_string(), |b| format_value(v, b));
                return Err(format!(
                    "{} = {} lies outside [{}, {}]; nothing was set",
                    v.name,
                    format_value(v, x),
                    bound(v.min, "-inf"),
                    bound(v.max, "inf")
                ));
            }
        }
        if before_initialization {
            // Checked together on entering and leaving initialisation mode (a consistent set of
            // parameters may pass through inconsistent combinations while being set).
            write_values(&mut self.data.values, vrs, values, &as_real);
            self.data.needs_initialization = true;
        } else if any_tunable {
            self.set_tunables(vrs, values, &as_real)?;
            self.data.inputs_changed |= any_input;
        } else {
            write_values(&mut self.data.values, vrs, values, &as_real);
            self.data.inputs_changed |= any_input;
        }
        Ok(())
    }

    /// Tunable parameters between steps take effect now, on copies, so that a value the model
    /// refuses changes nothing and the error comes from this call.
    fn set_tunables<T: Copy>(&mut self, vrs: &[u32], values: &[T], as_real: &impl Fn(T) -> f64) -> Result<(), String> {
        let decl = M::declaration();
        let sim = &mut self.data;
        let mut new_values = sim.values.clone();
        write_values(&mut new_values, vrs, values, as_real);
        let setting = || {
            vrs.iter()
                .zip(values)
                .map(|(&vr, &x)| {
                    let v = &decl.variables[vr as usize];
                    format!("{} = {}", v.name, format_value(v, as_real(x)))
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut model = sim.model.clone();
        if let Some(m) = model.as_mut() {
            if let Err(e) = m.tunable_parameters_changed(&mut new_values, &mut ModelLogAdapter(&self.logger)) {
                return Err(format!("{e}; nothing was set ({})", setting()));
            }
        }
        if let Some(v) = first_non_finite(decl, &new_values) {
            return Err(format!(
                "{} would become non-finite with these parameter values; nothing was set ({})",
                v.name,
                setting()
            ));
        }
        for &vr in vrs
            .iter()
            .filter(|&&vr| decl.variables[vr as usize].causality == Causality::Parameter)
        {
            let (old, new) = (sim.values.real(vr), new_values.real(vr));
            if old.to_bits() != new.to_bits() {
                self.logger.event(&format!(
                    "t = {}: {} changed from {} to {}",
                    sim.time,
                    decl.variables[vr as usize].name,
                    fmt_real(old),
                    fmt_real(new)
                ));
            }
        }
        sim.values = new_values;
        sim.model = model;
        Ok(())
    }
}
