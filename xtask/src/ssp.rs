//! Packs `target/fmu/PneumaticRobotSystem.ssp` (SSP 1.0) from the description that
//! `pneumatic_robot::ssp` generates next to the model descriptions, reads the written archive
//! back and checks it against the declarations (as `conformance` does for the model
//! descriptions) before it is kept.

use pneumatic_robot::declaration::variables::{Causality, VarType, Variable};
use pneumatic_robot::fmi::xml::format_real;
use pneumatic_robot::fmi2::model_description::guid;
use pneumatic_robot::ssp::*;
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io::{Read, Write as _};
use std::path::{Path, PathBuf};

/// The closed loop as the issue and the specification (§11) state it, written out by hand on
/// purpose: the generator derives the connections from the declarations, and the check compares
/// them with this independent list. (start element, start connector, end element, end connector)
const EXPECTED_CONNECTIONS: [(&str, &str, &str, &str); 8] = [
    ("wrist", "dX10_meas", "controller", "dX10_meas"),
    ("wrist", "dX11_meas", "controller", "dX11_meas"),
    ("wrist", "p_meas[1]", "controller", "p_meas[1]"),
    ("wrist", "p_meas[2]", "controller", "p_meas[2]"),
    ("wrist", "p_meas[3]", "controller", "p_meas[3]"),
    ("controller", "mdot[1]", "wrist", "mdot[1]"),
    ("controller", "mdot[2]", "wrist", "mdot[2]"),
    ("controller", "mdot[3]", "wrist", "mdot[3]"),
];

/// Writes the SSP from the FMUs already packed in `fmu_dir`, reads it back and checks it.
pub fn pack(fmu_dir: &Path) -> Result<PathBuf> {
    let components = components()?;
    let path = fmu_dir.join(SSP_FILE);
    let file = fs::File::create(&path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    // The FMUs are zip archives already: storing them avoids compressing them twice.
    let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let deflated = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8], options| -> Result<()> {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())
    };
    add(
        "SystemStructure.ssd",
        system_structure(&components)?.as_bytes(),
        deflated,
    )?;
    for c in &components {
        let fmu = fmu_dir.join(format!("{}.fmu", c.id()));
        let bytes = fs::read(&fmu).map_err(|e| format!("cannot read {} (pack the FMUs first): {e}", fmu.display()))?;
        add(&c.source(), &bytes, stored)?;
        add(&c.parameter_set_source(), parameter_set(c)?.as_bytes(), deflated)?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    let problems = check_archive(&path, &components)?;
    if !problems.is_empty() {
        return Err(format!(
            "{}: the SSP disagrees with the declarations:\n  {}",
            path.display(),
            problems.join("\n  ")
        ));
    }
    eprintln!(
        "packed {} ({} components, {} connections, step {} s)",
        path.display(),
        components.len(),
        EXPECTED_CONNECTIONS.len(),
        format_real(step_size(&components)?)
    );
    Ok(path)
}

// ---- reading back -------------------------------------------------------------------------

#[derive(Debug, Deserialize)]
struct Ssd {
    #[serde(rename = "@version")]
    version: String,
    #[serde(rename = "System")]
    system: System,
    #[serde(rename = "Units")]
    units: UnitList,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
}

#[derive(Debug, Deserialize)]
struct System {
    #[serde(rename = "Elements")]
    elements: Elements,
    #[serde(rename = "Connections")]
    connections: Connections,
}

#[derive(Debug, Deserialize)]
struct Elements {
    #[serde(rename = "Component", default)]
    components: Vec<SsdComponent>,
}

#[derive(Debug, Deserialize)]
struct SsdComponent {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@source")]
    source: String,
    #[serde(rename = "Connectors")]
    connectors: Connectors,
    #[serde(rename = "ParameterBindings")]
    parameter_bindings: ParameterBindings,
}

#[derive(Debug, Deserialize)]
struct Connectors {
    #[serde(rename = "Connector", default)]
    connectors: Vec<Connector>,
}

#[derive(Debug, Deserialize)]
struct Connector {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@kind")]
    kind: String,
    #[serde(rename = "Real")]
    real: Option<Typed>,
    #[serde(rename = "Integer")]
    integer: Option<Typed>,
    #[serde(rename = "Boolean")]
    boolean: Option<Typed>,
}

#[derive(Debug, Deserialize)]
struct Typed {
    #[serde(rename = "@unit")]
    unit: Option<String>,
}

#[derive(Debug, Deserialize)]
struct ParameterBindings {
    #[serde(rename = "ParameterBinding", default)]
    bindings: Vec<ParameterBinding>,
}

#[derive(Debug, Deserialize)]
struct ParameterBinding {
    #[serde(rename = "@source")]
    source: String,
}

#[derive(Debug, Deserialize)]
struct Connections {
    #[serde(rename = "Connection", default)]
    connections: Vec<SsdConnection>,
}

#[derive(Debug, Deserialize)]
struct SsdConnection {
    #[serde(rename = "@startElement")]
    start_element: String,
    #[serde(rename = "@startConnector")]
    start_connector: String,
    #[serde(rename = "@endElement")]
    end_element: String,
    #[serde(rename = "@endConnector")]
    end_connector: String,
}

#[derive(Debug, Deserialize)]
struct UnitList {
    #[serde(rename = "Unit", default)]
    units: Vec<SsdUnit>,
}

#[derive(Debug, Deserialize)]
struct SsdUnit {
    #[serde(rename = "@name")]
    name: String,
}

#[derive(Debug, Deserialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: f64,
    #[serde(rename = "@stopTime")]
    stop_time: f64,
    #[serde(rename = "Annotations")]
    annotations: Annotations,
}

#[derive(Debug, Deserialize)]
struct Annotations {
    #[serde(rename = "Annotation")]
    annotation: OspAnnotation,
}

#[derive(Debug, Deserialize)]
struct OspAnnotation {
    #[serde(rename = "@type")]
    annotation_type: String,
    #[serde(rename = "Algorithm")]
    algorithm: Algorithm,
}

#[derive(Debug, Deserialize)]
struct Algorithm {
    #[serde(rename = "FixedStepAlgorithm")]
    fixed_step: FixedStep,
}

#[derive(Debug, Deserialize)]
struct FixedStep {
    #[serde(rename = "@baseStepSize")]
    base_step_size: f64,
}

#[derive(Debug, Deserialize)]
struct Ssv {
    #[serde(rename = "Parameters")]
    parameters: SsvParameters,
}

#[derive(Debug, Deserialize)]
struct SsvParameters {
    #[serde(rename = "Parameter", default)]
    parameters: Vec<SsvParameter>,
}

#[derive(Debug, Deserialize)]
struct SsvParameter {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "Real")]
    real: Option<SsvValue>,
    #[serde(rename = "Integer")]
    integer: Option<SsvValue>,
    #[serde(rename = "Boolean")]
    boolean: Option<SsvValue>,
}

#[derive(Debug, Deserialize)]
struct SsvValue {
    #[serde(rename = "@value")]
    value: String,
    #[serde(rename = "@unit")]
    unit: Option<String>,
}

#[derive(Debug, Deserialize)]
struct ModelDescriptionGuid {
    #[serde(rename = "@guid")]
    guid: String,
}

fn read_entry(archive: &mut zip::ZipArchive<fs::File>, name: &str) -> Result<Vec<u8>> {
    let mut entry = archive
        .by_name(name)
        .map_err(|e| format!("{name} is missing from the archive: {e}"))?;
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    Ok(bytes)
}

fn text(bytes: Vec<u8>, name: &str) -> Result<String> {
    String::from_utf8(bytes).map_err(|e| format!("{name} is not UTF-8: {e}"))
}

/// The GUID of the modelDescription.xml inside an FMU archive given as bytes.
fn fmu_guid(fmu: Vec<u8>) -> Result<String> {
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(fmu)).map_err(|e| e.to_string())?;
    let mut xml = String::new();
    archive
        .by_name("modelDescription.xml")
        .map_err(|e| e.to_string())?
        .read_to_string(&mut xml)
        .map_err(|e| e.to_string())?;
    let md: ModelDescriptionGuid = quick_xml::de::from_str(&xml).map_err(|e| e.to_string())?;
    Ok(md.guid)
}

fn ensure(ok: bool, message: impl FnOnce() -> String, problems: &mut Vec<String>) {
    if !ok {
        problems.push(message());
    }
}

/// Every difference between the SSP at `path` and the declarations (empty: they agree).
pub fn check_archive(path: &Path, components: &[Component; 2]) -> Result<Vec<String>> {
    let file = fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{} is no zip archive: {e}", path.display()))?;
    let ssd = text(read_entry(&mut archive, "SystemStructure.ssd")?, "SystemStructure.ssd")?;
    let mut parameter_sets = BTreeMap::new();
    let mut guids = BTreeMap::new();
    for c in components {
        let source = c.parameter_set_source();
        parameter_sets.insert(c.name, text(read_entry(&mut archive, &source)?, &source)?);
        guids.insert(c.name, fmu_guid(read_entry(&mut archive, &c.source())?)?);
    }
    let mut p = check(&ssd, &parameter_sets, components)?;
    for c in components {
        ensure(
            guids[c.name] == guid(c.decl),
            || {
                format!(
                    "{}: the FMU in the archive is not the one of the declaration (GUID)",
                    c.source()
                )
            },
            &mut p,
        );
    }
    Ok(p)
}

/// Checks the SSD text and the parameter sets (by component name) against the declarations.
pub fn check(ssd: &str, parameter_sets: &BTreeMap<&str, String>, components: &[Component; 2]) -> Result<Vec<String>> {
    let parsed: Ssd = quick_xml::de::from_str(ssd).map_err(|e| format!("SystemStructure.ssd does not parse: {e}"))?;
    let mut p = Vec::new();
    ensure(
        parsed.version == "1.0",
        || format!("SSD version {}", parsed.version),
        &mut p,
    );
    let defined_units: BTreeSet<&str> = parsed.units.units.iter().map(|u| u.name.as_str()).collect();
    let listed: Vec<&str> = parsed
        .system
        .elements
        .components
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    ensure(
        listed == components.iter().map(|c| c.name).collect::<Vec<_>>(),
        || format!("components {listed:?}"),
        &mut p,
    );
    for (ssd_component, c) in parsed.system.elements.components.iter().zip(components) {
        ensure(
            ssd_component.source == c.source(),
            || format!("{}: source {}", c.name, ssd_component.source),
            &mut p,
        );
        p.extend(check_connectors(
            &ssd_component.connectors.connectors,
            c,
            &defined_units,
        ));
        let bindings: Vec<&str> = ssd_component
            .parameter_bindings
            .bindings
            .iter()
            .map(|b| b.source.as_str())
            .collect();
        ensure(
            bindings == [c.parameter_set_source().as_str()],
            || format!("{}: parameter bindings {bindings:?}", c.name),
            &mut p,
        );
        match parameter_sets.get(c.name) {
            None => p.push(format!("{}: no parameter set", c.name)),
            Some(ssv) => p.extend(check_parameter_set(
                ssv,
                c,
                &components.iter().map(|c| c.name).collect::<Vec<_>>(),
            )?),
        }
    }
    let connections: Vec<(&str, &str, &str, &str)> = parsed
        .system
        .connections
        .connections
        .iter()
        .map(|c| {
            (
                c.start_element.as_str(),
                c.start_connector.as_str(),
                c.end_element.as_str(),
                c.end_connector.as_str(),
            )
        })
        .collect();
    let expected: BTreeSet<_> = EXPECTED_CONNECTIONS.iter().copied().collect();
    ensure(
        connections.iter().copied().collect::<BTreeSet<_>>() == expected && connections.len() == expected.len(),
        || format!("connections {connections:?} are not the closed loop {EXPECTED_CONNECTIONS:?}"),
        &mut p,
    );
    for (start_element, start_connector, end_element, end_connector) in &connections {
        let variable = |element: &str, connector: &str| {
            components
                .iter()
                .find(|c| c.name == element)
                .and_then(|c| c.decl.by_name(connector))
        };
        match (
            variable(start_element, start_connector),
            variable(end_element, end_connector),
        ) {
            (Some(from), Some(to)) => {
                ensure(
                    from.causality == Causality::Output && to.causality == Causality::Input,
                    || {
                        format!(
                            "{start_element}.{start_connector} -> {end_element}.{end_connector} is not output -> input"
                        )
                    },
                    &mut p,
                );
                ensure(
                    from.unit == to.unit && from.var_type == to.var_type,
                    || {
                        format!("{start_element}.{start_connector} -> {end_element}.{end_connector} joins different types or units")
                    },
                    &mut p,
                );
            }
            _ => p.push(format!(
                "{start_element}.{start_connector} -> {end_element}.{end_connector}: unknown end"
            )),
        }
    }
    let experiment = &parsed.default_experiment;
    ensure(
        experiment.start_time == 0.0 && experiment.stop_time == stop_time(components),
        || {
            format!(
                "DefaultExperiment {} to {} s",
                experiment.start_time, experiment.stop_time
            )
        },
        &mut p,
    );
    ensure(
        experiment.annotations.annotation.annotation_type == "com.opensimulationplatform"
            && experiment.annotations.annotation.algorithm.fixed_step.base_step_size == step_size(components)?,
        || {
            format!(
                "DefaultExperiment step {} s is not {SAMPLE_PERIOD}",
                experiment.annotations.annotation.algorithm.fixed_step.base_step_size
            )
        },
        &mut p,
    );
    Ok(p)
}

/// The component of `components` whose name, followed by a dot, begins the parameter name `name` (compared
/// without regard to case, as a tool might), if any: such a name is ambiguous in an SSP.
fn misread_as_component<'a>(name: &str, components: &[&'a str]) -> Option<&'a str> {
    components.iter().copied().find(|component| {
        name.len() > component.len()
            && name.as_bytes()[component.len()] == b'.'
            && name[..component.len()].eq_ignore_ascii_case(component)
    })
}

/// Checks a component's connectors against its declaration: one for each input, output and
/// parameter, each of the declared kind and type, with the declared unit, defined in the SSD's
/// units (`defined_units`).
fn check_connectors(connectors: &[Connector], c: &Component, defined_units: &BTreeSet<&str>) -> Vec<String> {
    let mut p = Vec::new();
    let expected: Vec<&Variable> = c
        .decl
        .variables
        .iter()
        .filter(|v| connector_kind(v).is_some())
        .collect();
    ensure(
        connectors.len() == expected.len(),
        || {
            format!(
                "{}: {} connectors for {} declared variables",
                c.name,
                connectors.len(),
                expected.len()
            )
        },
        &mut p,
    );
    for connector in connectors {
        let Some(v) = c.decl.by_name(&connector.name) else {
            p.push(format!(
                "{}: connector {} is no variable of {}",
                c.name,
                connector.name,
                c.id()
            ));
            continue;
        };
        let what = |field: &str| format!("{}.{}: {field} differs from the declaration", c.name, v.name);
        ensure(
            Some(connector.kind.as_str()) == connector_kind(v),
            || what("kind"),
            &mut p,
        );
        let typed = match v.var_type {
            VarType::Real => connector.real.as_ref(),
            VarType::Integer => connector.integer.as_ref(),
            VarType::Boolean => connector.boolean.as_ref(),
        };
        match typed {
            None => p.push(what("type")),
            Some(t) => {
                ensure(t.unit.as_deref() == v.unit, || what("unit"), &mut p);
                if let Some(unit) = &t.unit {
                    ensure(
                        defined_units.contains(unit.as_str()),
                        || format!("{}.{}: unit {unit} missing from ssd:Units", c.name, v.name),
                        &mut p,
                    );
                }
            }
        }
    }
    p
}

fn check_parameter_set(ssv: &str, c: &Component, component_names: &[&str]) -> Result<Vec<String>> {
    let parsed: Ssv =
        quick_xml::de::from_str(ssv).map_err(|e| format!("{} does not parse: {e}", c.parameter_set_source()))?;
    let mut p = Vec::new();
    let declared: Vec<&Variable> = c
        .decl
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .collect();
    let names: Vec<&str> = parsed.parameters.parameters.iter().map(|q| q.name.as_str()).collect();
    ensure(
        names == declared.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(),
        || {
            format!(
                "{}: the parameter set does not list exactly the declared parameters",
                c.name
            )
        },
        &mut p,
    );
    for name in &names {
        ensure(
            misread_as_component(name, component_names).is_none(),
            || {
                format!(
                    "{}: parameter {name} begins with the component name {:?} and a dot (OMSimulator would look for it in that component and skip the set)",
                    c.name,
                    misread_as_component(name, component_names).unwrap_or_default()
                )
            },
            &mut p,
        );
    }
    for (q, v) in parsed.parameters.parameters.iter().zip(&declared) {
        let what = |field: &str| format!("{} parameter {}: {field} differs from the declaration", c.name, v.name);
        let (value, unit) = match v.var_type {
            VarType::Real => (
                q.real.as_ref().and_then(|r| r.value.parse::<f64>().ok()),
                q.real.as_ref().and_then(|r| r.unit.as_deref()),
            ),
            VarType::Integer => (
                q.integer
                    .as_ref()
                    .and_then(|r| r.value.parse::<i32>().ok())
                    .map(f64::from),
                None,
            ),
            VarType::Boolean => (
                q.boolean
                    .as_ref()
                    .and_then(|r| r.value.parse::<bool>().ok())
                    .map(|b| if b { 1.0 } else { 0.0 }),
                None,
            ),
        };
        ensure(value.is_some() && value == v.start, || what("value or type"), &mut p);
        ensure(unit == v.unit, || what("unit"), &mut p);
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn generated() -> (String, BTreeMap<&'static str, String>, [Component; 2]) {
        let components = components().unwrap();
        let ssd = system_structure(&components).unwrap();
        let sets = components.iter().map(|c| (c.name, parameter_set(c).unwrap())).collect();
        (ssd, sets, components)
    }

    #[test]
    fn the_generated_system_agrees_with_the_declarations() {
        let (ssd, sets, components) = generated();
        assert_eq!(check(&ssd, &sets, &components).unwrap(), Vec::<String>::new());
    }

    #[test]
    fn the_loop_is_the_five_sensor_signals_and_the_three_flows() {
        let components = components().unwrap();
        let derived: BTreeSet<Connection> = connections(&components).into_iter().collect();
        let expected: BTreeSet<Connection> = EXPECTED_CONNECTIONS
            .iter()
            .map(|(a, b, c, d)| (a.to_string(), b.to_string(), c.to_string(), d.to_string()))
            .collect();
        assert_eq!(derived, expected);
    }

    #[test]
    fn the_default_step_is_the_controller_sample_period() {
        let components = components().unwrap();
        assert_eq!(step_size(&components).unwrap(), 1e-4);
    }

    #[test]
    fn a_tampered_system_is_caught() {
        let (ssd, sets, components) = generated();
        let tampered = [
            ssd.replacen("kind=\"input\"", "kind=\"output\"", 1),
            ssd.replacen("unit=\"Pa\"", "unit=\"bar\"", 1),
            ssd.replacen("endConnector=\"mdot[1]\"", "endConnector=\"mdot[2]\"", 1),
            ssd.replacen("baseStepSize=\"0.0001\"", "baseStepSize=\"0.001\"", 1),
        ];
        for text in tampered {
            assert_ne!(text, ssd, "the tampering must change the text");
            assert!(!check(&text, &sets, &components).unwrap().is_empty());
        }
        let mut wrong_default = sets.clone();
        let plant = wrong_default.get_mut(PLANT_COMPONENT).unwrap();
        *plant = plant.replacen("<ssv:Boolean value=\"true\"/>", "<ssv:Boolean value=\"false\"/>", 1);
        assert_ne!(plant, &sets[PLANT_COMPONENT]);
        assert!(!check(&ssd, &wrong_default, &components).unwrap().is_empty());
    }

    #[test]
    fn no_parameter_name_begins_with_a_component_name_and_a_dot() {
        // The rule the check enforces, on names that break it and names that do not.
        let names = [PLANT_COMPONENT, CONTROLLER_COMPONENT];
        assert_eq!(
            misread_as_component("wrist.noise.enabled", &names),
            Some(PLANT_COMPONENT)
        );
        assert_eq!(
            misread_as_component("Controller.Ts", &names),
            Some(CONTROLLER_COMPONENT)
        );
        assert_eq!(misread_as_component("plant.noise.enabled", &names), None);
        assert_eq!(misread_as_component("wristband.x", &names), None);
        assert_eq!(misread_as_component("ctrl.Ts", &names), None);
        // Every parameter set of the system passes it.
        let (_, sets, components) = generated();
        for c in &components {
            assert_eq!(
                check_parameter_set(&sets[c.name], c, &names).unwrap(),
                Vec::<String>::new()
            );
        }
        // The plant's set bound to a component named `plant` (the name OMSimulator misread) fails.
        let plant = Component {
            name: "plant",
            decl: components[0].decl,
        };
        let problems = check_parameter_set(&sets[PLANT_COMPONENT], &plant, &["plant", CONTROLLER_COMPONENT]).unwrap();
        assert!(
            !problems.is_empty()
                && problems
                    .iter()
                    .all(|m| m.contains("begins with the component name \"plant\"")),
            "{problems:?}"
        );
    }
}
