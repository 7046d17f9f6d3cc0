//! The system of the plant and controller FMUs as an SSP 1.0 description, generated next to the
//! model descriptions from the same declarations (`crate::models::all_declarations()`): the
//! two components, their closed-loop connections, one parameter set per component with the
//! declared defaults, and a default experiment stepping at the controller's sample period.
//! `cargo xtask fmu` zips it with the FMUs and checks the archive against the declarations.

use crate::declaration::variables::{Causality, ModelDeclaration, VarType, Variable};
use crate::fmi::xml::{format_real, xml_escape};
use crate::models::all_declarations;
use crate::models::units::UNITS;
use std::collections::BTreeSet;
use std::fmt::Write as _;

pub const SSP_FILE: &str = "PneumaticRobotSystem.ssp";
pub const SYSTEM_NAME: &str = "PneumaticRobotSystem";
pub const PLANT_ID: &str = "PneumaticRobotPlant";
pub const CONTROLLER_ID: &str = "PneumaticRobotController";
/// The controller parameter whose default is the system's communication step: one controller
/// sample per step, as the closed-loop FMU samples.
pub const SAMPLE_PERIOD: &str = "ctrl.Ts";
pub const PARAMETER_SET_NAME: &str = "defaults";

/// The components' instance names. No parameter name may begin with a component's name and a
/// dot: OMSimulator reads `plant.noise.enabled` in the parameter set bound to a component named
/// `plant` as "component `plant`, variable `noise.enabled`", finds no such variable and skips
/// the rest of the set. The plant's parameters are `plant.*` and the controller's `ctrl.*`, so
/// the plant instance is the `wrist` (checked for every parameter set by the SSP's tests).
pub const PLANT_COMPONENT: &str = "wrist";
pub const CONTROLLER_COMPONENT: &str = "controller";

pub type Result<T> = std::result::Result<T, String>;

/// One FMU of the system: its instance name in the SSD and its declaration.
pub struct Component {
    pub name: &'static str,
    pub decl: &'static ModelDeclaration,
}

impl Component {
    pub fn id(&self) -> &'static str {
        self.decl.info.model_identifier
    }
    /// Where the FMU lies inside the archive (SSP 1.0 §2: resources/ holds the components).
    pub fn source(&self) -> String {
        format!("resources/{}.fmu", self.id())
    }
    pub fn parameter_set_source(&self) -> String {
        format!("resources/{}.ssv", self.name)
    }
}

/// The plant and the controller, in the order they are listed in the SSD.
pub fn components() -> Result<[Component; 2]> {
    let find = |id: &str| {
        all_declarations()
            .into_iter()
            .find(|d| d.info.model_identifier == id)
            .ok_or_else(|| format!("no declaration with modelIdentifier {id}"))
    };
    Ok([
        Component {
            name: PLANT_COMPONENT,
            decl: find(PLANT_ID)?,
        },
        Component {
            name: CONTROLLER_COMPONENT,
            decl: find(CONTROLLER_ID)?,
        },
    ])
}

/// An FMU variable becomes a connector when a tool can connect or set it; `time` and locals
/// cannot be.
pub fn connector_kind(v: &Variable) -> Option<&'static str> {
    match v.causality {
        Causality::Input => Some("input"),
        Causality::Output => Some("output"),
        Causality::Parameter => Some("parameter"),
        Causality::CalculatedParameter => Some("calculatedParameter"),
        Causality::Local | Causality::Independent => None,
    }
}

/// A connection of the loop: (start element, start connector, end element, end connector).
pub type Connection = (String, String, String, String);

/// Every output of one component that feeds the input of the same name of the other: the
/// plant's noisy sensor signals into the controller, the controller's mass flows into the plant.
/// The controller's `phi_ref` inputs have no source and stay at their start values (its built-in
/// trajectory is the default).
pub fn connections(components: &[Component; 2]) -> Vec<Connection> {
    let mut out = Vec::new();
    for from in components {
        for to in components.iter().filter(|c| c.name != from.name) {
            for output in from.decl.variables.iter().filter(|v| v.causality == Causality::Output) {
                let feeds_an_input = to
                    .decl
                    .by_name(&output.name)
                    .is_some_and(|input| input.causality == Causality::Input);
                if feeds_an_input {
                    out.push((
                        from.name.into(),
                        output.name.clone(),
                        to.name.into(),
                        output.name.clone(),
                    ));
                }
            }
        }
    }
    out
}

/// The default communication step: the controller's sample period.
pub fn step_size(components: &[Component; 2]) -> Result<f64> {
    components
        .iter()
        .find_map(|c| c.decl.by_name(SAMPLE_PERIOD))
        .and_then(|v| v.start)
        .ok_or_else(|| format!("no component declares {SAMPLE_PERIOD} with a start value"))
}

pub fn stop_time(components: &[Component; 2]) -> f64 {
    components.iter().map(|c| c.decl.info.stop_time).fold(0.0, f64::max)
}

pub fn type_element(v: &Variable) -> String {
    match (v.var_type, v.unit) {
        (VarType::Real, Some(unit)) => format!("<ssc:Real unit=\"{}\"/>", xml_escape(unit)),
        (VarType::Real, None) => "<ssc:Real/>".into(),
        (VarType::Integer, _) => "<ssc:Integer/>".into(),
        (VarType::Boolean, _) => "<ssc:Boolean/>".into(),
    }
}

/// `<ssc:Unit>` elements for `units`, with the base-unit exponents of `models::units`.
pub fn unit_elements(units: &BTreeSet<&str>, indent: &str) -> Result<String> {
    let mut out = String::new();
    for name in units {
        let unit = UNITS
            .lookup(name)
            .ok_or_else(|| format!("unit {name} is not defined in models::units::UNITS"))?;
        let mut base = String::new();
        for (symbol, exponent) in ["kg", "m", "s", "K", "rad"].iter().zip(unit.exponents) {
            if exponent != 0 {
                let _ = write!(base, " {symbol}=\"{exponent}\"");
            }
        }
        let _ = writeln!(
            out,
            "{indent}<ssc:Unit name=\"{}\"><ssc:BaseUnit{base}/></ssc:Unit>",
            xml_escape(name)
        );
    }
    Ok(out)
}

pub fn used_units<'a>(variables: impl Iterator<Item = &'a Variable>) -> BTreeSet<&'static str> {
    variables
        .filter(|v| connector_kind(v).is_some())
        .filter_map(|v| v.unit)
        .collect()
}

/// `SystemStructure.ssd`.
pub fn system_structure(components: &[Component; 2]) -> Result<String> {
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<!-- Generated by `cargo xtask fmu` from the FMU declarations in src/models/: edit those, not this file. -->"
    );
    // The prefixes ssd, ssc, ssv and osp are the ones libcosim's parser looks for by name.
    let _ = writeln!(
        x,
        "<ssd:SystemStructureDescription xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         xmlns:osp=\"https://opensimulationplatform.com/xsd/OspModelDescription\" \
         version=\"1.0\" name=\"{SYSTEM_NAME}\" generationTool=\"pneumatic_robot xtask {}\">",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        "  <ssd:System name=\"{SYSTEM_NAME}\" description=\"Pneumatic robot hand axis: the plant FMU closed by the controller FMU (sensor signals to the controller, mass flows to the plant)\">"
    );
    let _ = writeln!(x, "    <ssd:Elements>");
    for c in components {
        let _ = writeln!(
            x,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\" implementation=\"CoSimulation\">",
            c.name,
            c.source()
        );
        let _ = writeln!(x, "        <ssd:Connectors>");
        for v in &c.decl.variables {
            if let Some(kind) = connector_kind(v) {
                let _ = writeln!(
                    x,
                    "          <ssd:Connector name=\"{}\" kind=\"{kind}\" description=\"{}\">{}</ssd:Connector>",
                    xml_escape(&v.name),
                    xml_escape(&v.description),
                    type_element(v)
                );
            }
        }
        let _ = writeln!(x, "        </ssd:Connectors>");
        let _ = writeln!(x, "        <ssd:ParameterBindings>");
        let _ = writeln!(
            x,
            "          <ssd:ParameterBinding type=\"application/x-ssp-parameter-set\" source=\"{}\"/>",
            c.parameter_set_source()
        );
        let _ = writeln!(x, "        </ssd:ParameterBindings>");
        let _ = writeln!(x, "      </ssd:Component>");
    }
    let _ = writeln!(x, "    </ssd:Elements>");
    let _ = writeln!(x, "    <ssd:Connections>");
    for (start_element, start_connector, end_element, end_connector) in connections(components) {
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{start_element}\" startConnector=\"{}\" endElement=\"{end_element}\" endConnector=\"{}\"/>",
            xml_escape(&start_connector),
            xml_escape(&end_connector)
        );
    }
    let _ = writeln!(x, "    </ssd:Connections>");
    let _ = writeln!(x, "  </ssd:System>");
    let units = used_units(components.iter().flat_map(|c| &c.decl.variables));
    let _ = writeln!(x, "  <ssd:Units>");
    x.push_str(&unit_elements(&units, "    ")?);
    let _ = writeln!(x, "  </ssd:Units>");
    // SSP 1.0 has no step size attribute; libcosim reads its fixed step from this OSP annotation
    // (and fmpy and other tools ignore it).
    let _ = writeln!(
        x,
        "  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{}\">",
        format_real(stop_time(components))
    );
    let _ = writeln!(x, "    <ssd:Annotations>");
    let _ = writeln!(x, "      <ssc:Annotation type=\"com.opensimulationplatform\">");
    let _ = writeln!(
        x,
        "        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"{}\"/></osp:Algorithm>",
        format_real(step_size(components)?)
    );
    let _ = writeln!(x, "      </ssc:Annotation>");
    let _ = writeln!(x, "    </ssd:Annotations>");
    let _ = writeln!(x, "  </ssd:DefaultExperiment>");
    let _ = writeln!(x, "</ssd:SystemStructureDescription>");
    Ok(x)
}

pub fn parameter_value(v: &Variable) -> Result<String> {
    let start = v
        .start
        .ok_or_else(|| format!("parameter {} has no start value", v.name))?;
    Ok(match v.var_type {
        VarType::Real => match v.unit {
            Some(unit) => format!(
                "<ssv:Real value=\"{}\" unit=\"{}\"/>",
                format_real(start),
                xml_escape(unit)
            ),
            None => format!("<ssv:Real value=\"{}\"/>", format_real(start)),
        },
        VarType::Integer => format!("<ssv:Integer value=\"{}\"/>", start as i32),
        VarType::Boolean => format!("<ssv:Boolean value=\"{}\"/>", start != 0.0),
    })
}

/// The parameter set of one component: every parameter with its declared default, so that a
/// user changes the scenario here instead of in the FMUs.
pub fn parameter_set(component: &Component) -> Result<String> {
    let parameters: Vec<&Variable> = component
        .decl
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .collect();
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<!-- Defaults of the {} FMU ({}), generated by `cargo xtask fmu`. Edit a value to change the scenario. -->",
        component.name,
        component.id()
    );
    let _ = writeln!(
        x,
        "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" version=\"1.0\" name=\"{PARAMETER_SET_NAME}\">"
    );
    let _ = writeln!(x, "  <ssv:Parameters>");
    for v in &parameters {
        let _ = writeln!(
            x,
            "    <ssv:Parameter name=\"{}\" description=\"{}\">{}</ssv:Parameter>",
            xml_escape(&v.name),
            xml_escape(&v.description),
            parameter_value(v)?
        );
    }
    let _ = writeln!(x, "  </ssv:Parameters>");
    let units: BTreeSet<&str> = parameters.iter().filter_map(|v| v.unit).collect();
    if !units.is_empty() {
        let _ = writeln!(x, "  <ssv:Units>");
        x.push_str(&unit_elements(&units, "    ")?);
        let _ = writeln!(x, "  </ssv:Units>");
    }
    let _ = writeln!(x, "</ssv:ParameterSet>");
    Ok(x)
}
