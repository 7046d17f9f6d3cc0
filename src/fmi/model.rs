//! What the FMI core needs of a model: the trait every FMU's model implements (one for both
//! interfaces and both standards), how a model reports to the importer, and how it refuses.
//! Nothing here knows a C type or a standard's function name.

use crate::declaration::variables::{ModelDeclaration, ValueReference, Values};
use serde::{de::DeserializeOwned, Serialize};

/// Where a model reports what an importer should hear about (the FMI layer routes these to
/// the logger callback under the declared categories).
pub trait ModelLog {
    /// Something the user should know: a saturation, a clamped reference, solver trouble.
    fn warning(&mut self, message: &str);
    /// A notable event: initialisation done, a floor becoming active, a parameter change.
    fn event(&mut self, message: &str);
}

/// A log that drops everything (for tests and native drivers).
pub struct NoLog;

impl ModelLog for NoLog {
    fn warning(&mut self, _: &str) {}
    fn event(&mut self, _: &str) {}
}

/// Why a model refused a request. Models say what is wrong in their own terms; the FMI layer
/// renders it for the importer (`"<function>: <message>"`) and, for parameters refused at
/// initialisation, finds the variables that cause it.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelError {
    /// Parameter, start or input values the model cannot run with (the message names them).
    InvalidParameters(String),
    /// A communication step the model cannot take as asked (not on its sample grid, too long).
    UnsupportedStep(String),
    /// The simulation failed on its way (the integrator gave up).
    SimulationFailed(String),
    /// A request this model does not serve, or with arguments it cannot take (which variables).
    Unsupported(String),
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InvalidParameters(m)
            | Self::UnsupportedStep(m)
            | Self::SimulationFailed(m)
            | Self::Unsupported(m) => f.write_str(m),
        }
    }
}

/// What a model's event update tells the importer's solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventUpdate {
    /// The time of the next time event, if any.
    pub next_event_time: Option<f64>,
    /// Whether the right-hand side of the continuous states changed discontinuously at this
    /// event (the closed loop's controller sample holds new flows): the importer must restart
    /// its solver here instead of continuing a step begun with the old derivatives. Reported
    /// to the importer as "the values of the continuous states changed" (FMI 2
    /// `valuesOfContinuousStatesChanged`, FMI 3 likewise), the one flag every importer acts on.
    pub dynamics_changed: bool,
}

/// What the FMI layer needs from a model. The model keeps its own state (serialisable, so FMU
/// states can be saved); the variable values live in [`Values`], owned by the instance.
pub trait FmuModel: Clone + Serialize + DeserializeOwned + Send + 'static {
    /// The variable declaration, built once.
    fn declaration() -> &'static ModelDeclaration;

    /// Builds the model from the parameter and input values at `start_time` and writes the
    /// calculated parameters and initial outputs. Called on entering and on leaving
    /// initialisation mode. An error names the offending parameter.
    fn initialize(values: &mut Values, start_time: f64, log: &mut dyn ModelLog) -> Result<Self, ModelError>;

    /// Advances from `t` to `t + h` with the inputs held at their current values, and writes
    /// the outputs at `t + h`.
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, log: &mut dyn ModelLog) -> Result<(), ModelError>;

    /// Recomputes the outputs that depend directly on inputs after an input was set.
    fn inputs_changed(&mut self, values: &mut Values);

    /// Takes over tunable parameters set between steps.
    fn tunable_parameters_changed(&mut self, values: &mut Values, log: &mut dyn ModelLog) -> Result<(), ModelError>;

    // Model Exchange (docs/model.md §9): the importer's solver integrates the continuous states
    // (`declaration().states`) and stops at the time events the model announces. The
    // derivatives are the same function the co-simulation integrator calls.

    /// The continuous states, in the order of `declaration().states`.
    fn continuous_states(&self) -> &[f64];

    /// Takes over the time the importer's solver is at.
    fn set_time(&mut self, t: f64);

    /// Takes over the continuous states (finite, as many as declared: checked by the caller).
    fn set_continuous_states(&mut self, x: &[f64]);

    /// The state derivatives at the current time, states and inputs.
    fn derivatives(&mut self, values: &Values, dx: &mut [f64]);

    /// The event indicators (`declaration().event_indicators` of them) at the current time,
    /// states and inputs.
    fn event_indicators(&mut self, values: &Values, z: &mut [f64]);

    /// Runs the sampled parts due at the current time (sensor samples, controller samples),
    /// writes the outputs, and says when the next time event is and whether the continuous
    /// dynamics changed.
    fn update_discrete_states(
        &mut self,
        values: &mut Values,
        log: &mut dyn ModelLog,
    ) -> Result<EventUpdate, ModelError>;

    /// Recomputes the outputs at the current time and states (after the importer changed them).
    fn update_outputs(&mut self, values: &mut Values);

    /// Directional derivative of the unknowns (state derivatives, outputs) `unknown` along the
    /// seeds `seed` of the knowns (continuous states, inputs) `known`, written to `out`
    /// (the standards' directional-derivative call). Only models whose declaration says
    /// `provides_directional_derivative` implement it.
    fn directional_derivative(
        &self,
        _values: &Values,
        _known: &[ValueReference],
        _seed: &[f64],
        _unknown: &[ValueReference],
        _out: &mut [f64],
    ) -> Result<(), ModelError> {
        Err(ModelError::Unsupported(
            "not provided by this FMU (providesDirectionalDerivative = false)".into(),
        ))
    }
}
