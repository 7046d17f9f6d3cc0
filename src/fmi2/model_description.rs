//! Generates `modelDescription.xml` from a [`ModelDeclaration`] and the template
//! `modelDescription.xml.in`, and derives the GUID from the generated text.

use crate::fmi::logging::LOG_CATEGORIES;
use crate::fmi::xml::{format_real, hash_id, unit_definitions, xml_escape, BaseUnits, FMU_VERSION};
use crate::models::variables::{Causality, Initial, ModelDeclaration, VarType, Variable};
use std::fmt::Write;

const TEMPLATE: &str = include_str!("../../modelDescription.xml.in");
const GUID_PLACEHOLDER: &str = "{{guid}}";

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
    let categories: Vec<String> = LOG_CATEGORIES
        .iter()
        .map(|(name, description)| {
            format!(
                "    <Category name=\"{name}\" description=\"{}\"/>",
                xml_escape(description)
            )
        })
        .collect();
    let info = &decl.info;
    let filled = TEMPLATE
        .replace("{{modelName}}", &xml_escape(info.model_name))
        .replace("{{modelIdentifier}}", &xml_escape(info.model_identifier))
        .replace("{{description}}", &xml_escape(info.description))
        .replace("{{version}}", FMU_VERSION)
        .replace("{{stopTime}}", &format_real(info.stop_time))
        .replace("{{tolerance}}", &format_real(info.tolerance))
        .replace("{{stepSize}}", &format_real(info.step_size))
        .replace("{{UnitDefinitions}}", &unit_definitions(decl, BaseUnits::All)?)
        .replace("{{LogCategories}}", &categories.join("\n"))
        .replace("{{ModelVariables}}", &variables.join("\n"))
        .replace("{{Outputs}}", outputs.trim_end())
        .replace("{{Derivatives}}\n", &derivatives)
        .replace("{{numberOfEventIndicators}}", &decl.event_indicators.to_string())
        .replace(
            "{{providesDirectionalDerivative}}",
            if info.provides_directional_derivative {
                "true"
            } else {
                "false"
            },
        )
        .replace("{{InitialUnknowns}}", initial_unknowns.trim_end());
    if let Some(start) = filled.find("{{") {
        if !filled[start..].starts_with(GUID_PLACEHOLDER) || filled.matches("{{").count() != 1 {
            return Err(format!(
                "unfilled placeholder in modelDescription.xml.in near {}",
                &filled[start..start + 20.min(filled.len() - start)]
            ));
        }
    }
    Ok(filled)
}

/// The complete `modelDescription.xml` and its GUID.
pub fn generate(decl: &ModelDeclaration) -> Result<(String, String), String> {
    let text = render_without_guid(decl)?;
    let guid = hash_id(&text);
    Ok((text.replace(GUID_PLACEHOLDER, &guid), guid))
}

/// The GUID of a declaration (what `fmi2Instantiate` expects).
pub fn guid(decl: &ModelDeclaration) -> String {
    generate(decl)
        .map(|(_, g)| g)
        .unwrap_or_else(|e| format!("invalid model description: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::all_declarations;
    use std::collections::BTreeSet;

    #[test]
    fn every_declaration_renders_and_has_a_stable_distinct_guid() {
        let mut guids = BTreeSet::new();
        for decl in all_declarations() {
            let (xml, g) = generate(decl).unwrap();
            assert!(xml.contains(&g));
            assert_eq!(guid(decl), g, "deterministic");
            assert!(guids.insert(g));
            assert!(!xml.contains("{{"));
        }
    }

    #[test]
    fn changing_a_start_value_changes_the_guid() {
        let decl = all_declarations()[0];
        let mut changed = decl.clone();
        let k = changed
            .variables
            .iter()
            .position(|v| v.start.is_some() && v.causality == Causality::Parameter)
            .unwrap();
        changed.variables[k].start = Some(changed.variables[k].start.unwrap() + 1.0);
        assert_ne!(guid(decl), guid(&changed));
    }
}
