//! What both standards' model descriptions (and the SSP) are written with: escaping, reals that
//! read back exactly, the unit definitions, and the hash that names a description (the FMI 2.0
//! GUID, the FMI 3.0 instantiation token).

use crate::models::units::{display_offset, lookup, UNITS};
use crate::models::variables::ModelDeclaration;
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
    fn reals_round_trip_through_their_text() {
        for v in [0.0147, 1e-5, 8.8348e-4, -6.1778e5, 5.63e-4, 1.0 / 3.0] {
            assert_eq!(format_real(v).parse::<f64>().unwrap(), v);
        }
    }
}
