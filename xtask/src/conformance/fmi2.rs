//! The FMI 2.0 modelDescription.xml read back and checked against its declaration.

use super::{check_unit, defined_units, ensure, DefaultExperiment, UnitDefinitions, FMI2};
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variable};
use serde::Deserialize;
use std::collections::BTreeSet;

#[derive(Debug, Deserialize)]
struct FmiModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: usize,
    #[serde(rename = "ModelExchange")]
    model_exchange: ModelExchange,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    unit_definitions: Option<UnitDefinitions>,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
}

#[derive(Debug, Deserialize)]
struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Debug, Deserialize)]
struct CoSimulation {
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
}

#[derive(Debug, Deserialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<ScalarVariable>,
}

#[derive(Debug, Deserialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@causality")]
    causality: String,
    #[serde(rename = "@variability")]
    variability: String,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "Real")]
    real: Option<TypeElement>,
    #[serde(rename = "Integer")]
    integer: Option<TypeElement>,
    #[serde(rename = "Boolean")]
    boolean: Option<TypeElement>,
}

#[derive(Debug, Deserialize)]
struct TypeElement {
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@unit")]
    unit: Option<String>,
    #[serde(rename = "@displayUnit")]
    display_unit: Option<String>,
    #[serde(rename = "@derivative")]
    derivative: Option<usize>,
}

#[derive(Debug, Deserialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Option<UnknownList>,
    #[serde(rename = "Derivatives")]
    derivatives: Option<UnknownList>,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Option<UnknownList>,
}

#[derive(Debug, Deserialize)]
struct UnknownList {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<Unknown>,
}

#[derive(Debug, Deserialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
}

/// The unknowns of a ModelStructure list (none where the list is missing).
fn unknowns(list: &Option<UnknownList>) -> &[Unknown] {
    list.as_ref().map_or(&[], |l| &l.unknowns)
}

/// The dependency indices of `u` in the description and those declared for `v`.
fn dependencies(u: &Unknown, v: &Variable) -> (Vec<usize>, Vec<usize>) {
    let listed = u
        .dependencies
        .as_deref()
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|d| d.parse().ok())
        .collect();
    (listed, v.dependencies.iter().map(|d| *d as usize + 1).collect())
}

/// Every difference between `xml` and `decl`, as readable messages (empty: they agree).
pub fn check(decl: &ModelDeclaration, xml: &str) -> Result<Vec<String>, String> {
    let md: FmiModelDescription =
        quick_xml::de::from_str(xml).map_err(|e| format!("modelDescription.xml does not parse: {e}"))?;
    let mut p = Vec::new();
    let info = &decl.info;
    FMI2.check_root(decl, xml, &md.fmi_version, &md.guid, &md.model_name, &mut p);
    let (me, cs) = (&md.model_exchange, &md.co_simulation);
    ensure(
        me.model_identifier == info.model_identifier && cs.model_identifier == info.model_identifier,
        || "modelIdentifier".into(),
        &mut p,
    );
    ensure(
        md.number_of_event_indicators == decl.event_indicators,
        || {
            format!(
                "numberOfEventIndicators {} vs declared {}",
                md.number_of_event_indicators, decl.event_indicators
            )
        },
        &mut p,
    );
    ensure(
        me.provides_directional_derivative == info.provides_directional_derivative
            && cs.provides_directional_derivative == info.provides_directional_derivative,
        || "providesDirectionalDerivative".into(),
        &mut p,
    );
    ensure(
        cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state && cs.variable_step,
        || "capability flags".into(),
        &mut p,
    );
    ensure(
        md.default_experiment.stop_time == info.stop_time && md.default_experiment.step_size == info.step_size,
        || "DefaultExperiment".into(),
        &mut p,
    );
    let units = defined_units(&md.unit_definitions);
    ensure(
        md.model_variables.variables.len() == decl.variables.len(),
        || {
            format!(
                "{} ScalarVariables for {} declared",
                md.model_variables.variables.len(),
                decl.variables.len()
            )
        },
        &mut p,
    );
    for (sv, v) in md.model_variables.variables.iter().zip(&decl.variables) {
        let what = |field: &str| format!("{}: {field} differs", v.name);
        ensure(sv.name == v.name, || what("name"), &mut p);
        ensure(
            sv.value_reference == v.value_reference,
            || what("valueReference"),
            &mut p,
        );
        ensure(sv.causality == v.causality.as_str(), || what("causality"), &mut p);
        ensure(sv.variability == v.variability.as_str(), || what("variability"), &mut p);
        ensure(
            sv.initial.as_deref() == v.initial.map(|i| i.as_str()),
            || what("initial"),
            &mut p,
        );
        ensure(
            sv.description
                .as_deref()
                .is_some_and(|d| d == v.description && !d.is_empty()),
            || what("description"),
            &mut p,
        );
        let element = match v.var_type {
            VarType::Real => sv.real.as_ref(),
            VarType::Integer => sv.integer.as_ref(),
            VarType::Boolean => sv.boolean.as_ref(),
        };
        let Some(element) = element else {
            p.push(what("type"));
            continue;
        };
        let start = element.start.as_deref().map(|s| match v.var_type {
            VarType::Boolean => Some(if s == "true" { 1.0 } else { 0.0 }),
            _ => s.parse::<f64>().ok(),
        });
        ensure(
            start.flatten() == v.start,
            || format!("{}: start {:?} vs declared {:?}", v.name, element.start, v.start),
            &mut p,
        );
        ensure(element.unit.as_deref() == v.unit, || what("unit"), &mut p);
        ensure(
            element.display_unit.as_deref() == v.display_unit,
            || what("displayUnit"),
            &mut p,
        );
        check_unit(&v.name, v.unit, v.display_unit, &units, &mut p);
        if v.causality == Causality::Parameter || v.causality == Causality::Input {
            ensure(
                element.start.is_some(),
                || what("start (required for parameters and inputs)"),
                &mut p,
            );
        }
    }
    let outputs: Vec<usize> = decl
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.value_reference as usize + 1)
        .collect();
    let listed = unknowns(&md.model_structure.outputs);
    ensure(
        listed.iter().map(|u| u.index).collect::<Vec<_>>() == outputs,
        || "ModelStructure/Outputs does not list exactly the outputs".into(),
        &mut p,
    );
    for u in listed {
        let v = &decl.variables[u.index - 1];
        let (deps, declared) = dependencies(u, v);
        ensure(
            deps == declared,
            || format!("{}: output dependencies {deps:?} vs declared {declared:?}", v.name),
            &mut p,
        );
    }
    // Model Exchange: the derivatives in state order, each pointing at its state, with the
    // declared dependencies.
    let derivatives = unknowns(&md.model_structure.derivatives);
    ensure(
        derivatives.len() == decl.states.len(),
        || format!("{} Derivatives for {} states", derivatives.len(), decl.states.len()),
        &mut p,
    );
    for (u, state) in derivatives.iter().zip(&decl.states) {
        let v = &decl.variables[state.derivative as usize];
        ensure(
            u.index == state.derivative as usize + 1,
            || format!("Derivatives lists {} where {} belongs", u.index, v.name),
            &mut p,
        );
        let points_at = md.model_variables.variables[state.derivative as usize]
            .real
            .as_ref()
            .and_then(|r| r.derivative);
        ensure(
            points_at == Some(state.state as usize + 1),
            || format!("{}: derivative attribute {points_at:?}", v.name),
            &mut p,
        );
        let (deps, declared) = dependencies(u, v);
        ensure(
            deps == declared,
            || format!("{}: derivative dependencies {deps:?} vs declared {declared:?}", v.name),
            &mut p,
        );
    }
    let initial: BTreeSet<usize> = unknowns(&md.model_structure.initial_unknowns)
        .iter()
        .map(|u| u.index)
        .collect();
    for v in &decl.variables {
        if matches!(v.causality, Causality::Output | Causality::CalculatedParameter) {
            ensure(
                initial.contains(&(v.value_reference as usize + 1)),
                || format!("{} missing from InitialUnknowns", v.name),
                &mut p,
            );
        }
    }
    Ok(p)
}
