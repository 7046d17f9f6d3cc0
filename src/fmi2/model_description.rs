//! Generates `modelDescription.xml` from a [`ModelDeclaration`] and the template
//! `modelDescription.xml.in`, and derives the GUID from the generated text.

use crate::declaration::variables::{Causality, Initial, ModelDeclaration, VarType, Variable};
use crate::fmi::xml::{fill_template, format_real, id_of, with_hash_id, xml_bool, xml_escape, BaseUnits, Template};
use std::fmt::Write;

const TEMPLATE: Template = Template {
    name: "modelDescription.xml.in",
    text: include_str!("../../modelDescription.xml.in"),
    id_placeholder: "{{guid}}",
};

fn scalar_variable(v: &Variable) -> String {
    let mut head = format!(
        "    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"",
        xml_escape(&v.name),
        v.value_reference,
        v.causality.as_str(),
        v.variability.as_str()
    );
    if let Some(initial) = v.initial {
        // `initial` is only written where it differs from nothing-given being allowed; the FMI
        // default for parameters is exact and for outputs calculated, which we state explicitly.
        let _ = write!(head, " initial=\"{}\"", initial.as_str());
    }
    let _ = write!(head, " description=\"{}\">", xml_escape(&v.description));
    let mut attrs = String::new();
    if let Some(unit) = v.unit {
        let _ = write!(attrs, " unit=\"{}\"", xml_escape(unit));
    }
    if let Some(display) = v.display_unit {
        let _ = write!(attrs, " displayUnit=\"{}\"", xml_escape(display));
    }
    if let Some(state) = v.derivative_of {
        // ScalarVariable indices count from 1 in value-reference order.
        let _ = write!(attrs, " derivative=\"{}\"", state + 1);
    }
    if let Some(nominal) = v.nominal {
        let _ = write!(attrs, " nominal=\"{}\"", format_real(nominal));
    }
    // min and max in the variable's own type (xs:int for Integer).
    let bound = |x: f64| match v.var_type {
        VarType::Integer => format!("{}", x as i32),
        _ => format_real(x),
    };
    if let Some(min) = v.min {
        let _ = write!(attrs, " min=\"{}\"", bound(min));
    }
    if let Some(max) = v.max {
        let _ = write!(attrs, " max=\"{}\"", bound(max));
    }
    if let Some(start) = v.start {
        let text = match v.var_type {
            VarType::Real => format_real(start),
            VarType::Integer => format!("{}", start as i32),
            VarType::Boolean => (if start != 0.0 { "true" } else { "false" }).to_string(),
        };
        let _ = write!(attrs, " start=\"{text}\"");
    }
    format!("{head}\n      <{}{attrs}/>\n    </ScalarVariable>", v.var_type.as_str())
}

/// The filled-in template with the GUID placeholder still in place.
fn render_without_guid(decl: &ModelDeclaration) -> Result<String, String> {
    let variables: Vec<String> = decl.variables.iter().map(scalar_variable).collect();
    let index_of = |vr: u32| vr + 1; // ModelVariables are listed in value-reference order
    let unknown = |v: &Variable| {
        let deps: Vec<String> = v.dependencies.iter().map(|d| index_of(*d).to_string()).collect();
        format!(
            "      <Unknown index=\"{}\" dependencies=\"{}\"/>\n",
            index_of(v.value_reference),
            deps.join(" ")
        )
    };
    let mut outputs = String::new();
    let mut initial_unknowns = String::new();
    for v in &decl.variables {
        if v.causality == Causality::Output {
            outputs.push_str(&unknown(v));
        }
        // Outputs, calculated parameters and state derivatives the FMU computes at
        // initialisation (the states among the outputs are in this list already).
        let calculated = matches!(v.initial, Some(Initial::Calculated) | Some(Initial::Approx));
        let listed =
            matches!(v.causality, Causality::Output | Causality::CalculatedParameter) || v.derivative_of.is_some();
        if calculated && listed {
            let _ = writeln!(
                initial_unknowns,
                "      <Unknown index=\"{}\"/>",
                index_of(v.value_reference)
            );
        }
    }
    // An empty <Derivatives> is not allowed by the schema: the element is left out without states.
    let derivatives = if decl.states.is_empty() {
        String::new()
    } else {
        let list: String = decl
            .states
            .iter()
            .map(|s| unknown(&decl.variables[s.derivative as usize]))
            .collect();
        format!("    <Derivatives>\n{list}    </Derivatives>\n")
    };
    let event_indicator_count = decl.event_indicators.to_string();
    fill_template(
        TEMPLATE,
        decl,
        BaseUnits::All,
        &variables.join("\n"),
        &[
            ("{{Outputs}}", outputs.trim_end()),
            ("{{Derivatives}}\n", &derivatives),
            ("{{numberOfEventIndicators}}", &event_indicator_count),
            (
                "{{providesDirectionalDerivative}}",
                xml_bool(decl.info.provides_directional_derivative),
            ),
            ("{{InitialUnknowns}}", initial_unknowns.trim_end()),
        ],
    )
}

/// The complete `modelDescription.xml` and its GUID.
pub fn generate(decl: &ModelDeclaration) -> Result<(String, String), String> {
    Ok(with_hash_id(&render_without_guid(decl)?, TEMPLATE.id_placeholder))
}

/// The GUID of a declaration (what `fmi2Instantiate` expects).
pub fn guid(decl: &ModelDeclaration) -> String {
    id_of(generate(decl))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::xml::check_every_declaration_has_a_distinct_id;
    use crate::models::all_declarations;

    #[test]
    fn every_declaration_renders_and_has_a_stable_distinct_guid() {
        for (xml, guid) in check_every_declaration_has_a_distinct_id(generate, super::guid) {
            assert!(xml.contains(&format!("guid=\"{guid}\"")));
        }
    }

    #[test]
    fn changing_a_start_value_changes_the_guid() {
        let changed = crate::models::plant_declaration_with_a_start_changed();
        assert_ne!(guid(all_declarations()[0]), guid(&changed));
    }
}
