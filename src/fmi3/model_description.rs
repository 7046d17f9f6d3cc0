//! Generates the FMI 3.0 `modelDescription.xml` from a [`ModelDeclaration`], seen through its
//! [`Fmi3View`] (vectors as arrays), and the template `modelDescription3.xml.in`; the
//! instantiation token is derived from the generated text as the FMI 2 GUID is (SHA-256 of the
//! text with the token left out, as a braced UUID).

use super::variables::{ArrayVariable, Fmi3View};
use crate::declaration::variables::{Causality, Initial, ModelDeclaration, VarType};
use crate::fmi::xml::{fill_template, format_real, id_of, with_hash_id, xml_bool, xml_escape, BaseUnits, Template};
use std::fmt::Write;

/// What stands for the instantiation token in the text that is hashed.
pub const TOKEN_PLACEHOLDER: &str = "{{instantiationToken}}";

const TEMPLATE: Template = Template {
    name: "modelDescription3.xml.in",
    text: include_str!("../../modelDescription3.xml.in"),
    id_placeholder: TOKEN_PLACEHOLDER,
};

/// The FMI 3 element of a declaration type.
pub fn type_element(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
    }
}

/// A value of type `t` as FMI 3 writes it (`start`, `min`, `max`).
fn value_text(t: VarType, x: f64) -> String {
    match t {
        VarType::Real => format_real(x),
        VarType::Integer => format!("{}", x as i32),
        VarType::Boolean => (if x != 0.0 { "true" } else { "false" }).to_string(),
    }
}

fn model_variable(decl: &ModelDeclaration, view: &Fmi3View, a: &ArrayVariable) -> String {
    let v = a.first(decl);
    let element = type_element(a.var_type);
    let mut out = format!(
        "    <{element} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        xml_escape(&a.name),
        a.value_reference,
        xml_escape(&view.description(decl, a)),
        a.causality.as_str(),
        a.variability.as_str()
    );
    if let Some(initial) = v.initial {
        let _ = write!(out, " initial=\"{}\"", initial.as_str());
    }
    if let Some(unit) = v.unit {
        let _ = write!(out, " unit=\"{}\"", xml_escape(unit));
    }
    if let Some(display) = v.display_unit {
        let _ = write!(out, " displayUnit=\"{}\"", xml_escape(display));
    }
    if let Some(nominal) = v.nominal {
        let _ = write!(out, " nominal=\"{}\"", format_real(nominal));
    }
    if let Some(min) = v.min {
        let _ = write!(out, " min=\"{}\"", value_text(a.var_type, min));
    }
    if let Some(max) = v.max {
        let _ = write!(out, " max=\"{}\"", value_text(a.var_type, max));
    }
    if v.start.is_some() {
        let starts: Vec<String> = a
            .elements
            .iter()
            .map(|&vr| value_text(a.var_type, decl.variables[vr as usize].start.unwrap_or(0.0)))
            .collect();
        let _ = write!(out, " start=\"{}\"", starts.join(" "));
    }
    if let Some(state) = view.derivative_of(decl, a) {
        let _ = write!(out, " derivative=\"{state}\"");
    }
    match a.dimension {
        None => out.push_str("/>"),
        Some(n) => {
            let _ = write!(out, ">\n      <Dimension start=\"{n}\"/>\n    </{element}>");
        }
    }
    out
}

/// The FMI 3 variables listed as `ModelStructure/InitialUnknown`: the outputs, calculated
/// parameters, continuous states and state derivatives the FMU computes at initialisation.
pub fn initial_unknowns(decl: &ModelDeclaration, view: &Fmi3View) -> Vec<u32> {
    let is_state = |vr| decl.states.iter().any(|s| s.state == vr || s.derivative == vr);
    view.variables
        .iter()
        .filter(|a| {
            let v = a.first(decl);
            let calculated = matches!(v.initial, Some(Initial::Calculated) | Some(Initial::Approx));
            let listed = matches!(a.causality, Causality::Output | Causality::CalculatedParameter)
                || a.elements.iter().any(|&vr| is_state(vr));
            calculated && listed
        })
        .map(|a| a.value_reference)
        .collect()
}

/// `Output`, `ContinuousStateDerivative`, `InitialUnknown` and `EventIndicator`, in the order
/// of the schema. Outputs and state derivatives carry their instant dependencies (FMI 3 value
/// references, for arrays the union over the elements); initial unknowns and event indicators
/// carry none, which says "may depend on every known" (the declaration does not break them
/// down).
fn model_structure(decl: &ModelDeclaration, view: &Fmi3View) -> String {
    let mut out = String::new();
    let with_dependencies = |out: &mut String, element: &str, a: &ArrayVariable| {
        let deps: Vec<String> = view.dependencies(decl, a).iter().map(u32::to_string).collect();
        let _ = writeln!(
            out,
            "    <{element} valueReference=\"{}\" dependencies=\"{}\"/>",
            a.value_reference,
            deps.join(" ")
        );
    };
    for a in view.variables.iter().filter(|a| a.causality == Causality::Output) {
        with_dependencies(&mut out, "Output", a);
    }
    for vr in view.state_derivatives(decl) {
        with_dependencies(&mut out, "ContinuousStateDerivative", &view.variables[vr as usize]);
    }
    for vr in initial_unknowns(decl, view) {
        let _ = writeln!(out, "    <InitialUnknown valueReference=\"{vr}\"/>");
    }
    for vr in view.event_indicators(decl) {
        let _ = writeln!(out, "    <EventIndicator valueReference=\"{vr}\"/>");
    }
    out.trim_end().to_string()
}

/// The filled-in template with the token placeholder still in place.
fn render_without_token(decl: &ModelDeclaration) -> Result<String, String> {
    let view = Fmi3View::new(decl);
    let variables: Vec<String> = view.variables.iter().map(|a| model_variable(decl, &view, a)).collect();
    fill_template(
        TEMPLATE,
        decl,
        BaseUnits::WithoutKelvin,
        &variables.join("\n"),
        &[
            ("{{ModelStructure}}", &model_structure(decl, &view)),
            (
                "{{providesDirectionalDerivatives}}",
                xml_bool(decl.info.provides_directional_derivative),
            ),
        ],
    )
}

/// The complete FMI 3.0 `modelDescription.xml` and its instantiation token.
pub fn generate(decl: &ModelDeclaration) -> Result<(String, String), String> {
    Ok(with_hash_id(&render_without_token(decl)?, TOKEN_PLACEHOLDER))
}

/// The instantiation token of a declaration (what `fmi3Instantiate*` expects).
pub fn instantiation_token(decl: &ModelDeclaration) -> String {
    id_of(generate(decl))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::xml::check_every_declaration_has_a_distinct_id;
    use crate::models::all_declarations;

    #[test]
    fn every_declaration_renders_with_a_distinct_token() {
        for (xml, token) in check_every_declaration_has_a_distinct_id(generate, instantiation_token) {
            assert!(xml.contains(&format!("instantiationToken=\"{token}\"")));
            assert!(xml.contains("fmiVersion=\"3.0\""));
        }
    }

    #[test]
    fn changing_a_start_value_changes_the_token() {
        let changed = crate::models::plant_declaration_with_a_start_changed();
        assert_ne!(
            instantiation_token(all_declarations()[0]),
            instantiation_token(&changed)
        );
    }

    #[test]
    fn the_plant_lists_arrays_states_and_event_indicators() {
        let decl = all_declarations()[0];
        assert_eq!(decl.info.model_identifier, "PneumaticRobotPlant");
        let (xml, _) = generate(decl).unwrap();
        let view = super::super::variables::view(decl);
        let vr = |name: &str| view.by_name(name).unwrap().value_reference;
        assert!(xml.contains(&format!(
            "<Float64 name=\"der(phi)\" valueReference=\"{}\"",
            vr("der(phi)")
        )));
        assert!(xml.contains(&format!(
            "derivative=\"{}\">\n      <Dimension start=\"2\"/>",
            vr("phi")
        )));
        assert!(xml.contains(&format!(
            "<EventIndicator valueReference=\"{}\"/>",
            vr("eventIndicator")
        )));
        assert_eq!(xml.matches("<ContinuousStateDerivative ").count(), 3);
        // an array input with its start list, and the time without start or initial
        assert!(xml.contains(&format!(
            "<Float64 name=\"mdot\" valueReference=\"{}\" description=\"Commanded mass flow into muscle i",
            vr("mdot")
        )));
        assert!(xml.contains("start=\"0.0 0.0 0.0\">\n      <Dimension start=\"3\"/>\n    </Float64>"));
        assert!(xml.contains(
            "<Float64 name=\"time\" valueReference=\"0\" description=\"Simulation time\" causality=\"independent\" variability=\"continuous\" unit=\"s\"/>"
        ));
    }
}
