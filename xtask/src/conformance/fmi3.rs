//! Reads a generated FMI 3.0 modelDescription.xml back with quick-xml + serde and checks it
//! against the Rust declaration and its FMI 3 view (`pneumatic_robot::fmi3::variables`): every
//! variable with its dimension, start values, derivative link and attributes, the
//! ModelStructure lists with their dependencies, and the instantiation token as the hash of the
//! shipped text.

use super::{check_unit, defined_units, ensure, DefaultExperiment, NamedElement, UnitDefinitions, FMI3};
use pneumatic_robot::declaration::variables::{Causality, Initial, ModelDeclaration, VarType, Variable};
use pneumatic_robot::fmi3::model_description::type_element;
use pneumatic_robot::fmi3::variables::{ArrayVariable, Fmi3View};
use pneumatic_robot::models::units::UNITS;
use serde::Deserialize;
use std::collections::{BTreeSet, HashMap};

#[derive(Debug, Deserialize)]
struct FmiModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@instantiationToken")]
    instantiation_token: String,
    #[serde(rename = "@variableNamingConvention")]
    naming_convention: Option<String>,
    #[serde(rename = "ModelExchange")]
    model_exchange: Interface,
    #[serde(rename = "CoSimulation")]
    co_simulation: Interface,
    #[serde(rename = "UnitDefinitions")]
    unit_definitions: Option<UnitDefinitions>,
    #[serde(rename = "LogCategories")]
    log_categories: Option<LogCategories>,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

/// The attributes of `<ModelExchange>` and `<CoSimulation>` the FMUs set (the others have
/// their schema defaults).
#[derive(Debug, Deserialize)]
struct Interface {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_fmu_state: Option<bool>,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_fmu_state: Option<bool>,
    #[serde(rename = "@providesDirectionalDerivatives")]
    provides_directional_derivatives: Option<bool>,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    only_once_per_process: Option<bool>,
    #[serde(rename = "@needsCompletedIntegratorStep")]
    needs_completed_integrator_step: Option<bool>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: Option<bool>,
    #[serde(rename = "@hasEventMode")]
    has_event_mode: Option<bool>,
    #[serde(rename = "@providesIntermediateUpdate")]
    provides_intermediate_update: Option<bool>,
    #[serde(rename = "@canReturnEarlyAfterIntermediateUpdate")]
    can_return_early: Option<bool>,
}

#[derive(Debug, Deserialize)]
struct LogCategories {
    #[serde(rename = "Category", default)]
    categories: Vec<NamedElement>,
}

#[derive(Debug, Deserialize)]
struct ModelVariables {
    #[serde(rename = "$value", default)]
    variables: Vec<TypedVariable>,
}

/// The variable elements the FMUs use; any other element does not parse.
#[derive(Debug, Deserialize)]
enum TypedVariable {
    Float64(VariableElement),
    Int32(VariableElement),
    Boolean(VariableElement),
}

impl TypedVariable {
    fn tag_and_element(&self) -> (&'static str, &VariableElement) {
        match self {
            Self::Float64(e) => ("Float64", e),
            Self::Int32(e) => ("Int32", e),
            Self::Boolean(e) => ("Boolean", e),
        }
    }
}

#[derive(Debug, Deserialize)]
struct VariableElement {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "@variability")]
    variability: Option<String>,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "@unit")]
    unit: Option<String>,
    #[serde(rename = "@displayUnit")]
    display_unit: Option<String>,
    #[serde(rename = "@nominal")]
    nominal: Option<f64>,
    #[serde(rename = "@min")]
    min: Option<f64>,
    #[serde(rename = "@max")]
    max: Option<f64>,
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@derivative")]
    derivative: Option<u32>,
    #[serde(rename = "Dimension", default)]
    dimensions: Vec<Dimension>,
}

#[derive(Debug, Deserialize)]
struct Dimension {
    #[serde(rename = "@start")]
    start: Option<usize>,
    #[serde(rename = "@valueReference")]
    value_reference: Option<u32>,
}

#[derive(Debug, Deserialize)]
struct ModelStructure {
    #[serde(rename = "$value", default)]
    entries: Vec<StructureEntry>,
}

/// The ModelStructure elements, in the order the schema requires.
#[derive(Debug, PartialEq, Eq, PartialOrd, Ord, Clone, Copy)]
enum Kind {
    Output,
    ContinuousStateDerivative,
    ClockedState,
    InitialUnknown,
    EventIndicator,
}

#[derive(Debug, Deserialize)]
enum StructureEntry {
    Output(Unknown),
    ContinuousStateDerivative(Unknown),
    ClockedState(Unknown),
    InitialUnknown(Unknown),
    EventIndicator(Unknown),
}

impl StructureEntry {
    fn split(&self) -> (Kind, &Unknown) {
        match self {
            Self::Output(u) => (Kind::Output, u),
            Self::ContinuousStateDerivative(u) => (Kind::ContinuousStateDerivative, u),
            Self::ClockedState(u) => (Kind::ClockedState, u),
            Self::InitialUnknown(u) => (Kind::InitialUnknown, u),
            Self::EventIndicator(u) => (Kind::EventIndicator, u),
        }
    }
}

#[derive(Debug, Deserialize)]
struct Unknown {
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
}

/// The declaration name of element `i` (0-based) of the FMI 3 variable `name`: `x[i+1]`, or
/// `der(x[i+1])` for `der(x)`.
fn element_name(name: &str, i: usize) -> String {
    match name.strip_prefix("der(").and_then(|n| n.strip_suffix(')')) {
        Some(inner) => format!("der({inner}[{}])", i + 1),
        None => format!("{name}[{}]", i + 1),
    }
}

/// A start value as its declaration stores it (Boolean as 0/1, Integer as an exact real).
fn parse_value(t: VarType, s: &str) -> Option<f64> {
    match t {
        VarType::Boolean => match s {
            "true" | "1" => Some(1.0),
            "false" | "0" => Some(0.0),
            _ => None,
        },
        VarType::Integer => s.parse::<i32>().ok().map(f64::from),
        VarType::Real => s.parse::<f64>().ok(),
    }
}

/// The FMI 3 value references of the declaration scalars `scalars`, each once, ascending.
fn as_fmi3(view: &Fmi3View, scalars: impl IntoIterator<Item = u32>) -> Vec<u32> {
    let set: BTreeSet<u32> = scalars.into_iter().map(|vr| view.of_scalar(vr).0).collect();
    set.into_iter().collect()
}

/// The FMI 3 dependencies the declaration gives `a`: the union over its elements.
fn declared_dependencies(decl: &ModelDeclaration, view: &Fmi3View, a: &ArrayVariable) -> Vec<u32> {
    as_fmi3(
        view,
        a.elements
            .iter()
            .flat_map(|&vr| decl.variables[vr as usize].dependencies.iter().copied()),
    )
}

fn listed_dependencies(u: &Unknown) -> Option<Vec<u32>> {
    u.dependencies
        .as_deref()
        .map(|d| d.split_whitespace().map(|x| x.parse().unwrap_or(u32::MAX)).collect())
}

/// Checks one FMI 3 variable against the declaration scalars it holds.
fn check_variable(
    decl: &ModelDeclaration,
    view: &Fmi3View,
    units: &HashMap<&str, BTreeSet<&str>>,
    tag: &str,
    e: &VariableElement,
    a: &ArrayVariable,
    p: &mut Vec<String>,
) {
    let v: &Variable = &decl.variables[a.elements[0] as usize];
    let what = |field: &str| format!("{}: {field} differs", a.name);
    ensure(e.name == a.name, || format!("{}: name {}", a.name, e.name), p);
    ensure(tag == type_element(v.var_type), || what("type"), p);
    ensure(
        e.causality.as_deref() == Some(v.causality.as_str()),
        || what("causality"),
        p,
    );
    ensure(
        e.variability.as_deref() == Some(v.variability.as_str()),
        || what("variability"),
        p,
    );
    ensure(
        e.initial.as_deref() == v.initial.map(Initial::as_str),
        || what("initial"),
        p,
    );
    ensure(
        e.description
            .as_deref()
            .is_some_and(|d| !d.is_empty() && d == view.description(decl, a)),
        || what("description"),
        p,
    );
    ensure(e.unit.as_deref() == v.unit, || what("unit"), p);
    ensure(e.display_unit.as_deref() == v.display_unit, || what("displayUnit"), p);
    ensure(e.nominal == v.nominal, || what("nominal"), p);
    ensure(e.min == v.min && e.max == v.max, || what("min/max"), p);
    check_unit(&a.name, v.unit, v.display_unit, units, p);
    // The dimension, and every element being the declaration scalar of its name with the
    // attributes the FMI 3 variable states once.
    match a.dimension {
        None => ensure(e.dimensions.is_empty(), || what("Dimension (a scalar has none)"), p),
        Some(n) => ensure(
            e.dimensions.len() == 1
                && e.dimensions[0].start == Some(n)
                && e.dimensions[0].value_reference.is_none()
                && n == a.elements.len(),
            || {
                format!(
                    "{}: Dimension {:?} for {} elements",
                    a.name,
                    e.dimensions,
                    a.elements.len()
                )
            },
            p,
        ),
    }
    for (i, &vr) in a.elements.iter().enumerate() {
        let s = &decl.variables[vr as usize];
        let expected = if a.dimension.is_some() {
            element_name(&a.name, i)
        } else {
            a.name.clone()
        };
        ensure(
            s.name == expected
                && s.var_type == v.var_type
                && s.causality == v.causality
                && s.variability == v.variability
                && s.initial == v.initial
                && s.unit == v.unit
                && s.display_unit == v.display_unit
                && s.nominal == v.nominal
                && (s.min, s.max) == (v.min, v.max),
            || format!("{}: element {i} is {}, which does not fit", a.name, s.name),
            p,
        );
    }
    // Start values: one per element, or none at all.
    let declared: Vec<Option<f64>> = a.elements.iter().map(|&vr| decl.variables[vr as usize].start).collect();
    let listed: Option<Vec<Option<f64>>> = e
        .start
        .as_deref()
        .map(|s| s.split_whitespace().map(|x| parse_value(v.var_type, x)).collect());
    match listed {
        None => ensure(
            declared.iter().all(Option::is_none),
            || format!("{}: no start, declared {declared:?}", a.name),
            p,
        ),
        Some(listed) => ensure(
            listed == declared,
            || format!("{}: start {:?} vs declared {declared:?}", a.name, e.start),
            p,
        ),
    }
    if matches!(v.causality, Causality::Parameter | Causality::Input) {
        ensure(
            e.start.is_some(),
            || what("start (required for parameters and inputs)"),
            p,
        );
    }
    // The derivative link, element by element: element i of der(x) is the derivative of
    // element i of x.
    let states: Vec<Option<(u32, usize)>> = a
        .elements
        .iter()
        .map(|&vr| decl.variables[vr as usize].derivative_of.map(|s| view.of_scalar(s)))
        .collect();
    match (e.derivative, states.first().copied().flatten()) {
        (None, None) => ensure(
            states.iter().all(Option::is_none),
            || what("derivative (some elements are derivatives)"),
            p,
        ),
        (Some(d), Some(_)) => ensure(
            states.iter().enumerate().all(|(i, s)| *s == Some((d, i)))
                && view.variable(d).is_some_and(|s| s.elements.len() == a.elements.len()),
            || {
                format!(
                    "{}: derivative=\"{d}\" is not the declared state, element by element",
                    a.name
                )
            },
            p,
        ),
        (listed, declared) => p.push(format!(
            "{}: derivative {listed:?}, declared the derivative of {declared:?}",
            a.name
        )),
    }
}

/// Every difference between the FMI 3.0 `xml` and `decl`, as readable messages (empty: they
/// agree).
pub fn check(decl: &ModelDeclaration, xml: &str) -> Result<Vec<String>, String> {
    let md: FmiModelDescription =
        quick_xml::de::from_str(xml).map_err(|e| format!("the FMI 3.0 modelDescription.xml does not parse: {e}"))?;
    let view = Fmi3View::new(decl);
    let mut p = Vec::new();
    let info = &decl.info;
    FMI3.check_root(
        decl,
        xml,
        &md.fmi_version,
        &md.instantiation_token,
        &md.model_name,
        &mut p,
    );
    ensure(
        md.naming_convention.as_deref() == Some("structured"),
        || "variableNamingConvention".into(),
        &mut p,
    );
    let (me, cs) = (&md.model_exchange, &md.co_simulation);
    ensure(
        me.model_identifier == info.model_identifier && cs.model_identifier == info.model_identifier,
        || "modelIdentifier".into(),
        &mut p,
    );
    for (name, i) in [("ModelExchange", me), ("CoSimulation", cs)] {
        ensure(
            i.can_get_and_set_fmu_state == Some(true)
                && i.can_serialize_fmu_state == Some(true)
                && i.only_once_per_process != Some(true),
            || format!("{name}: FMU state capability flags"),
            &mut p,
        );
        ensure(
            i.provides_directional_derivatives.unwrap_or(false) == info.provides_directional_derivative,
            || format!("{name}: providesDirectionalDerivatives"),
            &mut p,
        );
    }
    ensure(
        me.needs_completed_integrator_step == Some(false),
        || "ModelExchange: needsCompletedIntegratorStep".into(),
        &mut p,
    );
    ensure(
        cs.variable_step == Some(true)
            && cs.has_event_mode == Some(false)
            && cs.provides_intermediate_update == Some(false)
            && cs.can_return_early == Some(false),
        || "CoSimulation: capability flags".into(),
        &mut p,
    );
    let de = &md.default_experiment;
    ensure(
        de.start_time == Some(0.0)
            && de.stop_time == info.stop_time
            && de.step_size == info.step_size
            && de.tolerance == Some(info.tolerance),
        || "DefaultExperiment".into(),
        &mut p,
    );
    let categories: Vec<&str> = md
        .log_categories
        .iter()
        .flat_map(|c| &c.categories)
        .map(|c| c.name.as_str())
        .collect();
    ensure(
        categories
            .iter()
            .copied()
            .eq(pneumatic_robot::fmi::logging::LOG_CATEGORIES.iter().map(|(n, _)| *n)),
        || format!("LogCategories {categories:?}"),
        &mut p,
    );
    let units = defined_units(&md.unit_definitions);
    // Every unit has its BaseUnit but those with kelvin in them, which have none: rust-fmi's
    // FMI 3 reader refuses the attributes `K` and `A` (it expects them in lower case).
    for u in md.unit_definitions.iter().flat_map(|u| &u.units) {
        let has_kelvin = UNITS.lookup(&u.name).is_some_and(|d| d.exponents[3] != 0);
        ensure(
            u.base_unit.is_some() != has_kelvin,
            || {
                format!(
                    "unit {}: BaseUnit {}",
                    u.name,
                    if has_kelvin {
                        "given (rust-fmi refuses K=)"
                    } else {
                        "missing"
                    }
                )
            },
            &mut p,
        );
    }
    ensure(
        !xml.contains(" K=\"") && !xml.contains(" A=\""),
        || "an attribute K= or A= (rust-fmi's FMI 3 reader refuses it)".into(),
        &mut p,
    );

    // ModelVariables: one per variable of the view, FMI 3 value reference = index, and every
    // declaration scalar an element of exactly one.
    let variables = &md.model_variables.variables;
    ensure(
        variables.len() == view.variables.len(),
        || {
            format!(
                "{} variables for {} in the FMI 3 view",
                variables.len(),
                view.variables.len()
            )
        },
        &mut p,
    );
    let mut covered = vec![0usize; decl.variables.len()];
    for (k, (tv, a)) in variables.iter().zip(&view.variables).enumerate() {
        let (tag, e) = tv.tag_and_element();
        ensure(
            e.value_reference == k as u32 && a.value_reference == k as u32,
            || format!("{}: valueReference {} at position {k}", a.name, e.value_reference),
            &mut p,
        );
        for &vr in &a.elements {
            covered[vr as usize] += 1;
        }
        check_variable(decl, &view, &units, tag, e, a, &mut p);
    }
    if let Some(vr) = covered.iter().position(|&n| n != 1) {
        p.push(format!(
            "{} is an element of {} FMI 3 variables",
            decl.variables[vr].name, covered[vr]
        ));
    }
    ensure(
        variables
            .iter()
            .filter(|v| v.tag_and_element().1.causality.as_deref() == Some("independent"))
            .count()
            == 1,
        || "not exactly one independent variable".into(),
        &mut p,
    );

    // ModelStructure: the lists in schema order, each exactly as the declaration says.
    let entries: Vec<(Kind, &Unknown)> = md.model_structure.entries.iter().map(StructureEntry::split).collect();
    ensure(
        entries.windows(2).all(|w| w[0].0 <= w[1].0),
        || "ModelStructure elements out of the schema's order".into(),
        &mut p,
    );
    let of_kind =
        |kind: Kind| -> Vec<&Unknown> { entries.iter().filter(|(k, _)| *k == kind).map(|(_, u)| *u).collect() };
    let outputs = of_kind(Kind::Output);
    let expected: Vec<u32> = view
        .variables
        .iter()
        .filter(|a| a.causality == Causality::Output)
        .map(|a| a.value_reference)
        .collect();
    ensure(
        outputs.iter().map(|u| u.value_reference).eq(expected.iter().copied()),
        || "ModelStructure/Output does not list exactly the outputs".into(),
        &mut p,
    );
    let derivatives = of_kind(Kind::ContinuousStateDerivative);
    let mut expected: Vec<u32> = Vec::new();
    for s in &decl.states {
        let d = view.of_scalar(s.derivative).0;
        if !expected.contains(&d) {
            expected.push(d);
        }
    }
    ensure(
        derivatives
            .iter()
            .map(|u| u.value_reference)
            .eq(expected.iter().copied()),
        || "ModelStructure/ContinuousStateDerivative does not list the state derivatives in state order".into(),
        &mut p,
    );
    // The states behind the derivatives, element by element, are the declared state vector.
    let state_vector: Vec<u32> = derivatives
        .iter()
        .filter_map(|u| {
            let d = view.variable(u.value_reference)?;
            let s = variables
                .get(d.value_reference as usize)?
                .tag_and_element()
                .1
                .derivative?;
            view.variable(s).map(|s| s.elements.clone())
        })
        .flatten()
        .collect();
    ensure(
        state_vector.iter().copied().eq(decl.states.iter().map(|s| s.state)),
        || format!("the derivatives' states {state_vector:?} are not the declared state vector"),
        &mut p,
    );
    for u in outputs.iter().chain(&derivatives) {
        let Some(a) = view.variable(u.value_reference) else {
            p.push(format!(
                "ModelStructure lists the unknown value reference {}",
                u.value_reference
            ));
            continue;
        };
        let declared = declared_dependencies(decl, &view, a);
        ensure(
            listed_dependencies(u).as_ref() == Some(&declared),
            || format!("{}: dependencies {:?} vs declared {declared:?}", a.name, u.dependencies),
            &mut p,
        );
    }
    let initial: BTreeSet<u32> = of_kind(Kind::InitialUnknown)
        .iter()
        .map(|u| u.value_reference)
        .collect();
    let is_state = |vr: u32| decl.states.iter().any(|s| s.state == vr || s.derivative == vr);
    let expected: BTreeSet<u32> = view
        .variables
        .iter()
        .filter(|a| {
            let v = &decl.variables[a.elements[0] as usize];
            let calculated = matches!(v.initial, Some(Initial::Calculated | Initial::Approx));
            calculated
                && (matches!(v.causality, Causality::Output | Causality::CalculatedParameter)
                    || a.elements.iter().any(|&vr| is_state(vr)))
        })
        .map(|a| a.value_reference)
        .collect();
    ensure(
        initial == expected,
        || format!("ModelStructure/InitialUnknown lists {initial:?}, expected {expected:?}"),
        &mut p,
    );
    let indicators = of_kind(Kind::EventIndicator);
    let elements: Vec<u32> = indicators
        .iter()
        .filter_map(|u| view.variable(u.value_reference))
        .flat_map(|a| a.elements.iter().copied())
        .collect();
    ensure(
        elements == decl.event_indicator_variables && elements.len() == decl.event_indicators,
        || {
            format!(
                "ModelStructure/EventIndicator holds {} indicators {elements:?}, declared {} {:?}",
                elements.len(),
                decl.event_indicators,
                decl.event_indicator_variables
            )
        },
        &mut p,
    );
    ensure(
        of_kind(Kind::ClockedState).is_empty(),
        || "ModelStructure/ClockedState listed (the FMUs have no clocks)".into(),
        &mut p,
    );
    Ok(p)
}
