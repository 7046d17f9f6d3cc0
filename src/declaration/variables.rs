//! The variable declaration: each FMU declares its variables once, here, in Rust. The model
//! description, the value store, the README's tables and the checks of the FMI layer are all
//! derived from it.

use super::units::UnitTable;

/// FMI value reference. In this crate a variable's value reference is its index in the
/// declaration, unique across types.
pub type ValueReference = u32;

/// A variable's type, in FMI 2.0's words (FMI 3.0 writes `Float64`, `Int32`, `Boolean`; its
/// boundary translates).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::CalculatedParameter => "calculatedParameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
            Self::Independent => "independent",
        }
    }
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

impl Initial {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Approx => "approx",
            Self::Calculated => "calculated",
        }
    }
}

impl VarType {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
        }
    }
}

/// One scalar variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: ValueReference,
    pub var_type: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// Start value (Integer and Boolean values are stored as exact small reals).
    pub start: Option<f64>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub description: String,
    /// For an element `name[i]` of a vector declared in one call: the description of the whole
    /// vector, the template with `{i}` for the index (the FMI 3.0 array variable's description,
    /// `crate::fmi3::variables`). `None` for scalars and elements declared one by one.
    pub array_description: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// For outputs and state derivatives: the knowns (inputs and continuous states) whose
    /// value at the same instant it depends on (`ModelStructure/{Outputs,Derivatives}/
    /// Unknown/@dependencies`).
    pub dependencies: Vec<ValueReference>,
    /// For a state derivative: the state it is the derivative of (`Real/@derivative`).
    pub derivative_of: Option<ValueReference>,
    /// For a continuous state: its nominal magnitude (`Real/@nominal`).
    pub nominal: Option<f64>,
}

/// A continuous state of a Model Exchange FMU and the variable holding its derivative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuousState {
    pub state: ValueReference,
    pub derivative: ValueReference,
    pub nominal: f64,
}

/// Everything the model description says about an FMU besides its variables.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    pub model_identifier: &'static str,
    pub model_name: &'static str,
    pub description: &'static str,
    pub stop_time: f64,
    pub step_size: f64,
    pub tolerance: f64,
    /// Whether the model gives the partial derivatives (the standards' directional derivatives).
    pub provides_directional_derivative: bool,
}

/// A complete declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDeclaration {
    pub info: ModelInfo,
    pub variables: Vec<Variable>,
    /// The table the variables' units come from (their `UnitDefinitions`).
    pub units: &'static UnitTable,
    /// Value references of the Real variables the model computes (everything but parameters
    /// and inputs): what must stay finite. Derived from `variables` by the builder.
    pub computed_reals: Vec<ValueReference>,
    /// The same as runs of consecutive value references, for the check after every step.
    pub computed_real_runs: Vec<std::ops::Range<usize>>,
    /// The continuous states in the order of the Model Exchange state vector.
    pub states: Vec<ContinuousState>,
    /// Number of event indicators (the non-smooth switches the model exposes to an ME solver).
    pub event_indicators: usize,
    /// The variables `eventIndicator[1..]` holding them, in the order of the indicator vector
    /// (`event_indicators` of them).
    pub event_indicator_variables: Vec<ValueReference>,
}

impl ModelDeclaration {
    pub fn variable(&self, vr: ValueReference) -> Option<&Variable> {
        self.variables.get(vr as usize)
    }

    pub fn by_name(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Start values of every variable, indexed by value reference (0 where none).
    pub fn start_values(&self) -> Vec<f64> {
        self.variables.iter().map(|v| v.start.unwrap_or(0.0)).collect()
    }
}

/// Builds a declaration, handing out value references in order.
pub struct DeclarationBuilder {
    units: &'static UnitTable,
    variables: Vec<Variable>,
    states: Vec<ContinuousState>,
    event_indicator_variables: Vec<ValueReference>,
}

/// Expands `{i}` in a description to the 1-based element index.
fn element_description(description: &str, i: usize) -> String {
    description.replace("{i}", &i.to_string())
}

impl DeclarationBuilder {
    /// A builder of a declaration whose units come from `units`.
    pub fn new(units: &'static UnitTable) -> Self {
        Self {
            units,
            variables: Vec::new(),
            states: Vec::new(),
            event_indicator_variables: Vec::new(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        name: String,
        var_type: VarType,
        causality: Causality,
        variability: Variability,
        initial: Option<Initial>,
        start: Option<f64>,
        unit: &'static str,
        description: String,
    ) -> ValueReference {
        assert!(
            !self.variables.iter().any(|v| v.name == name),
            "variable {name} declared twice"
        );
        let vr = self.variables.len() as ValueReference;
        let (unit, display_unit) = if var_type == VarType::Real && !unit.is_empty() {
            (Some(unit), self.units.default_display_unit(unit))
        } else {
            (None, None)
        };
        self.variables.push(Variable {
            name,
            value_reference: vr,
            var_type,
            causality,
            variability,
            initial,
            start,
            unit,
            display_unit,
            description,
            array_description: None,
            min: None,
            max: None,
            dependencies: Vec::new(),
            derivative_of: None,
            nominal: None,
        });
        vr
    }

    /// The independent variable `time`.
    pub fn time(&mut self) -> ValueReference {
        self.push(
            "time".into(),
            VarType::Real,
            Causality::Independent,
            Variability::Continuous,
            None,
            None,
            "s",
            "Simulation time".into(),
        )
    }

    /// A parameter of type `var_type` with its start value (as the declaration stores it: a
    /// real; 1 and 0 for a Boolean); `tunable` ones may change between communication steps.
    fn parameter(
        &mut self,
        name: &str,
        var_type: VarType,
        start: f64,
        unit: &'static str,
        description: &str,
        tunable: bool,
    ) -> ValueReference {
        let variability = if tunable {
            Variability::Tunable
        } else {
            Variability::Fixed
        };
        self.push(
            name.into(),
            var_type,
            Causality::Parameter,
            variability,
            Some(Initial::Exact),
            Some(start),
            unit,
            description.into(),
        )
    }

    /// A Real parameter with start value; `tunable` ones may change between communication steps.
    pub fn real_parameter(
        &mut self,
        name: &str,
        start: f64,
        unit: &'static str,
        description: &str,
        tunable: bool,
    ) -> ValueReference {
        self.parameter(name, VarType::Real, start, unit, description, tunable)
    }

    pub fn integer_parameter(&mut self, name: &str, start: i32, description: &str, tunable: bool) -> ValueReference {
        self.parameter(name, VarType::Integer, start as f64, "", description, tunable)
    }

    pub fn boolean_parameter(&mut self, name: &str, start: bool, description: &str, tunable: bool) -> ValueReference {
        let start = if start { 1.0 } else { 0.0 };
        self.parameter(name, VarType::Boolean, start, "", description, tunable)
    }

    /// A parameter computed by the FMU from other parameters.
    pub fn calculated_parameter(&mut self, name: &str, unit: &'static str, description: &str) -> ValueReference {
        self.push(
            name.into(),
            VarType::Real,
            Causality::CalculatedParameter,
            Variability::Fixed,
            Some(Initial::Calculated),
            None,
            unit,
            description.into(),
        )
    }

    /// A continuous Real input with its start value.
    pub fn real_input(&mut self, name: &str, start: f64, unit: &'static str, description: &str) -> ValueReference {
        self.push(
            name.into(),
            VarType::Real,
            Causality::Input,
            Variability::Continuous,
            None,
            Some(start),
            unit,
            description.into(),
        )
    }

    /// Continuous Real inputs `name[1..N]`; `{i}` in the description becomes the index.
    pub fn real_inputs<const N: usize>(
        &mut self,
        name: &str,
        start: f64,
        unit: &'static str,
        description: &str,
    ) -> [ValueReference; N] {
        self.vector(name, description, |d, element, text| {
            d.real_input(element, start, unit, text)
        })
    }

    /// A continuous Real variable the model computes (an output or a local).
    fn computed(
        &mut self,
        name: String,
        causality: Causality,
        unit: &'static str,
        description: String,
    ) -> ValueReference {
        self.push(
            name,
            VarType::Real,
            causality,
            Variability::Continuous,
            Some(Initial::Calculated),
            None,
            unit,
            description,
        )
    }

    /// A continuous Real output.
    pub fn real_output(&mut self, name: &str, unit: &'static str, description: &str) -> ValueReference {
        self.computed(name.into(), Causality::Output, unit, description.into())
    }

    /// Continuous Real outputs `name[1..N]`; `{i}` in the description becomes the index.
    pub fn real_outputs<const N: usize>(
        &mut self,
        name: &str,
        unit: &'static str,
        description: &str,
    ) -> [ValueReference; N] {
        self.vector(name, description, |d, element, text| d.real_output(element, unit, text))
    }

    /// The elements `name[1..N]` of a vector, each declared by `declare(self, element name,
    /// element description)`, where `{i}` in `description` becomes the index; the elements
    /// keep `description` itself for the FMI 3 array.
    fn vector<const N: usize>(
        &mut self,
        name: &str,
        description: &str,
        mut declare: impl FnMut(&mut Self, &str, &str) -> ValueReference,
    ) -> [ValueReference; N] {
        std::array::from_fn(|k| {
            let element = format!("{name}[{}]", k + 1);
            let vr = declare(self, &element, &element_description(description, k + 1));
            self.variables[vr as usize].array_description = Some(description.into());
            vr
        })
    }

    /// Declares that output (or state derivative) `unknown` depends at the same instant on the
    /// input or continuous state `known`.
    pub fn depends_on(&mut self, unknown: ValueReference, known: ValueReference) {
        let deps = &mut self.variables[unknown as usize].dependencies;
        if !deps.contains(&known) {
            deps.push(known);
            deps.sort_unstable();
        }
    }

    /// Declares `state` (a continuous Real variable) a continuous state of Model Exchange, with a
    /// new local variable `der(<name>)` for its derivative; returns the derivative's reference.
    pub fn continuous_state(
        &mut self,
        state: ValueReference,
        derivative_unit: &'static str,
        nominal: f64,
    ) -> ValueReference {
        let (name, description, array_description) = {
            let v = &self.variables[state as usize];
            assert!(v.var_type == VarType::Real && v.variability == Variability::Continuous);
            // The derivative of an element `x[k]` of a vector is an element of `der(x)`.
            let array_description = v.array_description.as_ref().and_then(|template| {
                let base = v.name.strip_suffix(']')?.rsplit_once('[')?.0;
                Some(format!("Time derivative of {base}[{{i}}]: {template}"))
            });
            (v.name.clone(), v.description.clone(), array_description)
        };
        let derivative = self.computed(
            format!("der({name})"),
            Causality::Local,
            derivative_unit,
            format!("Time derivative of {name}: {description}"),
        );
        self.variables[derivative as usize].derivative_of = Some(state);
        self.variables[derivative as usize].array_description = array_description;
        self.variables[state as usize].nominal = Some(nominal);
        self.states.push(ContinuousState {
            state,
            derivative,
            nominal,
        });
        derivative
    }

    /// Declares `n` event indicators as the local continuous Real vector `eventIndicator[1..n]`
    /// (FMI 3.0 lists event indicators in `ModelStructure/EventIndicator` by value reference,
    /// so they are variables; FMI 2.0 counts them in `numberOfEventIndicators`). The model's
    /// `event_indicators` computes their values; returns their value references.
    pub fn event_indicator_variables(&mut self, n: usize) -> Vec<ValueReference> {
        const DESCRIPTION: &str = "Event indicator {i} of the plant's non-smooth switches (sign change = a switch)";
        let first = self.event_indicator_variables.len();
        let vrs: Vec<ValueReference> = (first + 1..=first + n)
            .map(|i| {
                let vr = self.computed(
                    format!("eventIndicator[{i}]"),
                    Causality::Local,
                    "",
                    element_description(DESCRIPTION, i),
                );
                self.variables[vr as usize].array_description = Some(DESCRIPTION.into());
                vr
            })
            .collect();
        self.event_indicator_variables.extend(&vrs);
        vrs
    }

    /// Sets the admissible range of a variable (written as `min`/`max`).
    pub fn range(&mut self, vr: ValueReference, min: Option<f64>, max: Option<f64>) {
        let v = &mut self.variables[vr as usize];
        v.min = min;
        v.max = max;
    }

    pub fn finish(self, info: ModelInfo) -> ModelDeclaration {
        let computed_reals = self
            .variables
            .iter()
            .filter(|v| v.var_type == VarType::Real && !matches!(v.causality, Causality::Parameter | Causality::Input))
            .map(|v| v.value_reference)
            .collect::<Vec<_>>();
        let mut computed_real_runs: Vec<std::ops::Range<usize>> = Vec::new();
        for &vr in &computed_reals {
            let vr = vr as usize;
            match computed_real_runs.last_mut() {
                Some(run) if run.end == vr => run.end += 1,
                _ => computed_real_runs.push(vr..vr + 1),
            }
        }
        ModelDeclaration {
            info,
            units: self.units,
            computed_reals,
            computed_real_runs,
            variables: self.variables,
            states: self.states,
            event_indicators: self.event_indicator_variables.len(),
            event_indicator_variables: self.event_indicator_variables,
        }
    }
}

/// Values of all variables of an instance, indexed by value reference.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Values {
    values: Vec<f64>,
}

impl Values {
    pub fn from_declaration(decl: &ModelDeclaration) -> Self {
        Self {
            values: decl.start_values(),
        }
    }

    #[inline]
    pub fn real(&self, vr: ValueReference) -> f64 {
        self.values[vr as usize]
    }

    #[inline]
    pub fn set_real(&mut self, vr: ValueReference, v: f64) {
        self.values[vr as usize] = v;
    }

    #[inline]
    pub fn integer(&self, vr: ValueReference) -> i32 {
        self.values[vr as usize] as i32
    }

    #[inline]
    pub fn set_integer(&mut self, vr: ValueReference, v: i32) {
        self.values[vr as usize] = v as f64;
    }

    #[inline]
    pub fn boolean(&self, vr: ValueReference) -> bool {
        self.values[vr as usize] != 0.0
    }

    #[inline]
    pub fn set_boolean(&mut self, vr: ValueReference, v: bool) {
        self.values[vr as usize] = if v { 1.0 } else { 0.0 };
    }

    /// Real values `vrs` as an array.
    #[inline]
    pub fn reals<const N: usize>(&self, vrs: &[ValueReference; N]) -> [f64; N] {
        vrs.map(|vr| self.real(vr))
    }

    /// Writes an array of values to `vrs`.
    #[inline]
    pub fn set_reals<const N: usize>(&mut self, vrs: &[ValueReference; N], v: &[f64; N]) {
        for (vr, x) in vrs.iter().zip(v) {
            self.set_real(*vr, *x);
        }
    }

    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether a value in `runs` (ranges of value references) is infinite or NaN: `v·0` is 0
    /// for finite `v` and NaN otherwise, so a sum of them is NaN exactly when some value is
    /// not finite (and cannot overflow). Four sums, over blocks of four.
    pub fn any_non_finite(&self, runs: &[std::ops::Range<usize>]) -> bool {
        let mut sums = [0.0f64; 4];
        for run in runs {
            let (blocks, rest) = self.values[run.clone()].as_chunks::<4>();
            for block in blocks {
                for i in 0..4 {
                    sums[i] += block[i] * 0.0;
                }
            }
            for v in rest {
                sums[0] += v * 0.0;
            }
        }
        (sums[0] + sums[1] + sums[2] + sums[3]).is_nan()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::Values;

    #[test]
    fn a_non_finite_value_is_found_in_any_run_at_any_position() {
        let runs = [0..1, 3..14, 20..29];
        let finite = Values {
            values: (0..32).map(|i| 1e308 * if i % 2 == 0 { 1.0 } else { -1.0 }).collect(),
        };
        assert!(!finite.any_non_finite(&runs));
        for run in &runs {
            for i in run.clone() {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut values = finite.clone();
                    values.values[i] = bad;
                    assert!(values.any_non_finite(&runs), "{bad} at {i}");
                }
            }
        }
        // Outside the runs it is not looked at.
        let mut outside = finite.clone();
        outside.values[2] = f64::NAN;
        outside.values[31] = f64::INFINITY;
        assert!(!outside.any_non_finite(&runs));
    }
}
