//! Generates `modelDescription.xml` from a [`ModelDeclaration`] and the template
//! `modelDescription.xml.in`, and derives the GUID from the generated text.

use super::logging::LOG_CATEGORIES;
use crate::models::units::{display_offset, lookup, UNITS};
use crate::models::variables::{Causality, Initial, ModelDeclaration, VarType, Variable};
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::fmt::Write;

const TEMPLATE: &str = include_str!("../../modelDescription.xml.in");
const GUID_PLACEHOLDER: &str = "{{guid}}";

/// The version every FMU carries (`modelDescription.xml` and `documentation/index.html`): the
/// version of this library, which is what the FMU binary is built from.
pub const FMU_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Escapes text for an XML attribute value.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// A real number written so that parsing it gives back the same `f64`.
pub fn format_real(v: f64) -> String {
    format!("{v:?}")
}

/// Which units get a `<BaseUnit>` element (it is optional in both standards).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseUnits {
    /// Every unit (FMI 2.0).
    All,
    /// Every unit without kelvin in it (FMI 3.0): rust-fmi's FMI 3 schema (fmi-schema, as of
    /// fmi-sim 0.7.0) spells the base-unit attributes `K` and `A` in lower case and refuses
    /// the whole model description at a `K=`; the temperature units keep their names and
    /// display units, which is what importers show.
    WithoutKelvin,
}

/// Kelvin's place in a unit's exponents (kg, m, s, K, rad).
const KELVIN: usize = 3;

pub(crate) fn unit_definitions(decl: &ModelDeclaration, base_units: BaseUnits) -> Result<String, String> {
    let used: BTreeSet<&str> = decl.variables.iter().filter_map(|v| v.unit).collect();
    let mut out = String::new();
    // Keep the order of the unit table so the output is stable and grouped sensibly.
    for unit in UNITS.iter().filter(|u| used.contains(u.name)) {
        let names = ["kg", "m", "s", "K", "rad"];
        let mut base = String::new();
        for (name, e) in names.iter().zip(unit.exponents) {
            if e != 0 {
                let _ = write!(base, " {name}=\"{e}\"");
            }
        }
        let _ = writeln!(out, "    <Unit name=\"{}\">", xml_escape(unit.name));
        if base_units == BaseUnits::All || unit.exponents[KELVIN] == 0 {
            let _ = writeln!(out, "      <BaseUnit{base}/>");
        }
        for (display, factor) in unit.display {
            let offset = display_offset(display);
            let offset_attr = if offset != 0.0 {
                format!(" offset=\"{}\"", format_real(offset))
            } else {
                String::new()
            };
            let _ = writeln!(
                out,
                "      <DisplayUnit name=\"{}\" factor=\"{}\"{offset_attr}/>",
                xml_escape(display),
                format_real(*factor)
            );
        }
        let _ = writeln!(out, "    </Unit>");
    }
    for name in &used {
        if lookup(name).is_none() {
            return Err(format!("unit {name} is used but not defined in models::units::UNITS"));
        }
    }
    Ok(out.trim_end().to_string())
}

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

/// GUID of the description text: a SHA-256 of the text with the GUID left out, written as a
/// braced UUID.
pub(crate) fn guid_of(text_without_guid: &str) -> String {
    let digest = Sha256::digest(text_without_guid.as_bytes());
    let h: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// The complete `modelDescription.xml` and its GUID.
pub fn generate(decl: &ModelDeclaration) -> Result<(String, String), String> {
    let text = render_without_guid(decl)?;
    let guid = guid_of(&text);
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

    #[test]
    fn reals_round_trip_through_their_text() {
        for v in [0.0147, 1e-5, 8.8348e-4, -6.1778e5, 5.63e-4, 1.0 / 3.0] {
            assert_eq!(format_real(v).parse::<f64>().unwrap(), v);
        }
    }
}
