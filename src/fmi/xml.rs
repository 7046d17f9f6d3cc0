//! What both standards' model descriptions (and the SSP) are written with: escaping, reals that
//! read back exactly, the unit definitions, and the hash that names a description (the FMI 2.0
//! GUID, the FMI 3.0 instantiation token).

use crate::declaration::units::display_offset;
use crate::declaration::variables::ModelDeclaration;
use crate::fmi::logging::LOG_CATEGORIES;
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::fmt::Write;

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

pub fn unit_definitions(decl: &ModelDeclaration, base_units: BaseUnits) -> Result<String, String> {
    let used: BTreeSet<&str> = decl.variables.iter().filter_map(|v| v.unit).collect();
    let mut out = String::new();
    // Keep the order of the unit table so the output is stable and grouped sensibly.
    for unit in decl.units.units.iter().filter(|u| used.contains(u.name)) {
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
        if decl.units.lookup(name).is_none() {
            return Err(format!(
                "unit {name} is used but not defined in the declaration's unit table"
            ));
        }
    }
    Ok(out.trim_end().to_string())
}

/// A model-description template filled in: first what both standards' templates share (the
/// model's names, version, default experiment, units, log categories and variables), then the
/// standard's own `(placeholder, text)` pairs in order. Exactly one placeholder must remain,
/// `id_placeholder`, which stands for the hash of the text ([`with_hash_id`]).
pub fn fill_template(
    template: Template,
    decl: &ModelDeclaration,
    base_units: BaseUnits,
    model_variables: &str,
    specific: &[(&str, &str)],
) -> Result<String, String> {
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
    let mut filled = template
        .text
        .replace("{{modelName}}", &xml_escape(info.model_name))
        .replace("{{modelIdentifier}}", &xml_escape(info.model_identifier))
        .replace("{{description}}", &xml_escape(info.description))
        .replace("{{version}}", FMU_VERSION)
        .replace("{{stopTime}}", &format_real(info.stop_time))
        .replace("{{tolerance}}", &format_real(info.tolerance))
        .replace("{{stepSize}}", &format_real(info.step_size))
        .replace("{{UnitDefinitions}}", &unit_definitions(decl, base_units)?)
        .replace("{{LogCategories}}", &categories.join("\n"))
        .replace("{{ModelVariables}}", model_variables);
    for (placeholder, text) in specific {
        filled = filled.replace(placeholder, text);
    }
    if filled.matches("{{").count() != 1 || !filled.contains(template.id_placeholder) {
        let rest = filled.replace(template.id_placeholder, "");
        let at = rest.find("{{").unwrap_or(0);
        let near: String = rest[at..].chars().take(30).collect();
        return Err(format!("unfilled placeholder in {} near {near}", template.name));
    }
    Ok(filled)
}

/// A model-description template: its file name (for messages), its text, and the placeholder
/// of the hash that names the generated description.
#[derive(Clone, Copy)]
pub struct Template {
    pub name: &'static str,
    pub text: &'static str,
    pub id_placeholder: &'static str,
}

/// The description with its placeholder replaced by the hash of the text, and that hash.
pub fn with_hash_id(text: &str, id_placeholder: &str) -> (String, String) {
    let id = hash_id(text);
    (text.replace(id_placeholder, &id), id)
}

/// The id of a generated description, or for a declaration that does not render, the reason,
/// which no importer's id matches.
pub fn id_of(generated: Result<(String, String), String>) -> String {
    generated
        .map(|(_, id)| id)
        .unwrap_or_else(|e| format!("invalid model description: {e}"))
}

/// For the boundaries' tests: every declaration renders with no placeholder left, its
/// description contains its id, `id` gives that id again, and no two ids are the same. Returns
/// the descriptions with their ids.
#[cfg(test)]
pub fn check_every_declaration_has_a_distinct_id(
    generate: fn(&ModelDeclaration) -> Result<(String, String), String>,
    id: fn(&ModelDeclaration) -> String,
) -> Vec<(String, String)> {
    let mut ids = BTreeSet::new();
    let mut descriptions = Vec::new();
    for decl in crate::exported_models().iter().map(|m| m.declaration) {
        let (xml, generated_id) = generate(decl).unwrap();
        assert!(xml.contains(&format!("=\"{generated_id}\"")));
        assert_eq!(id(decl), generated_id, "deterministic");
        assert!(ids.insert(generated_id.clone()));
        assert!(!xml.contains("{{"));
        descriptions.push((xml, generated_id));
    }
    descriptions
}

/// `"true"` or `"false"`, as XML writes a boolean.
pub fn xml_bool(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

/// The name of a text: its SHA-256 written as a braced UUID (of a model description with the
/// name itself left out: the FMI 2.0 GUID, the FMI 3.0 instantiation token).
pub fn hash_id(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_template_must_keep_exactly_its_id_placeholder() {
        let decl = crate::exported_models()[0].declaration;
        let template = |text| Template {
            name: "t.xml.in",
            text,
            id_placeholder: "{{id}}",
        };
        let filled = fill_template(
            template("<m name=\"{{modelName}}\" id=\"{{id}}\"/>"),
            decl,
            BaseUnits::All,
            "",
            &[],
        );
        assert_eq!(filled.unwrap(), "<m name=\"PneumaticRobotPlant\" id=\"{{id}}\"/>");
        let left = fill_template(template("{{id}} {{Unknown}}"), decl, BaseUnits::All, "", &[]);
        assert!(left
            .unwrap_err()
            .contains("unfilled placeholder in t.xml.in near {{Unknown}}"));
        assert!(fill_template(template("no id"), decl, BaseUnits::All, "", &[]).is_err());
        let (text, id) = with_hash_id("a {{id}}", "{{id}}");
        assert_eq!(text, format!("a {id}"));
        assert_eq!(id, hash_id("a {{id}}"));
    }

    #[test]
    fn reals_round_trip_through_their_text() {
        for v in [0.0147, 1e-5, 8.8348e-4, -6.1778e5, 5.63e-4, 1.0 / 3.0] {
            assert_eq!(format_real(v).parse::<f64>().unwrap(), v);
        }
    }
}
