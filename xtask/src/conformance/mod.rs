//! Reads a generated modelDescription.xml (FMI 2.0 or 3.0) back with quick-xml + serde and
//! checks it against the Rust declaration it came from, so a generator bug can never ship.
//! The two versions' documents differ in most elements, each has its own module; what they
//! share (the unit definitions, the default experiment, the token as a hash of the text, the
//! way a problem is recorded) lives here, once.

pub mod fmi2;
pub mod fmi3;

use serde::Deserialize;
use sha2::{Digest, Sha256};
use std::collections::{BTreeSet, HashMap};

/// Records `message()` as a problem unless `ok`.
pub(crate) fn ensure(ok: bool, message: impl FnOnce() -> String, problems: &mut Vec<String>) {
    if !ok {
        problems.push(message());
    }
}

/// Whether `token` is the first 16 bytes of the SHA-256 of `xml` with `placeholder` in the
/// token's place, as a braced UUID (the FMI 2 GUID, and the FMI 3 instantiation token with
/// its own placeholder). Recomputed from the text that ships, so a token that does not follow
/// from the content (stale, constant, from another build) is caught whatever the generator
/// does.
pub(crate) fn token_is_the_hash_of(xml: &str, token: &str, placeholder: &str) -> bool {
    let digest = Sha256::digest(xml.replace(token, placeholder).as_bytes());
    let hex: String = digest[..16].iter().map(|b| format!("{b:02x}")).collect();
    let groups: Vec<&str> = token
        .strip_prefix('{')
        .and_then(|g| g.strip_suffix('}'))
        .map(|g| g.split('-').collect())
        .unwrap_or_default();
    groups.iter().map(|g| g.len()).eq([8, 4, 4, 4, 12]) && groups.concat() == hex
}

#[derive(Debug, Deserialize)]
pub(crate) struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct Unit {
    #[serde(rename = "@name")]
    pub name: String,
    /// Checked for FMI 3 only (FMI 2.0 makes it optional and the check never asked for it).
    #[serde(rename = "BaseUnit")]
    pub base_unit: Option<Empty>,
    #[serde(rename = "DisplayUnit", default)]
    pub display_units: Vec<NamedElement>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct Empty {}

#[derive(Debug, Deserialize)]
pub(crate) struct NamedElement {
    #[serde(rename = "@name")]
    pub name: String,
}

/// `<DefaultExperiment>`; FMI 2 descriptions are checked for stop time and step size only.
#[derive(Debug, Deserialize)]
pub(crate) struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    pub start_time: Option<f64>,
    #[serde(rename = "@stopTime")]
    pub stop_time: f64,
    #[serde(rename = "@stepSize")]
    pub step_size: f64,
    #[serde(rename = "@tolerance")]
    pub tolerance: Option<f64>,
}

/// The defined units, each with the names of its display units.
pub(crate) fn defined_units(definitions: &Option<UnitDefinitions>) -> HashMap<&str, BTreeSet<&str>> {
    definitions
        .iter()
        .flat_map(|u| &u.units)
        .map(|u| {
            (
                u.name.as_str(),
                u.display_units.iter().map(|d| d.name.as_str()).collect(),
            )
        })
        .collect()
}

/// That the variable `name`'s unit (if it has one) is defined, and its display unit (if it
/// has one) is defined for that unit.
pub(crate) fn check_unit(
    name: &str,
    unit: Option<&str>,
    display_unit: Option<&str>,
    units: &HashMap<&str, BTreeSet<&str>>,
    p: &mut Vec<String>,
) {
    let Some(unit) = unit else { return };
    match units.get(unit) {
        None => p.push(format!("{name}: unit {unit} missing from UnitDefinitions")),
        Some(displays) => {
            if let Some(d) = display_unit {
                ensure(
                    displays.contains(d),
                    || format!("{name}: display unit {d} not defined for {unit}"),
                    p,
                );
            }
        }
    }
}

/// What both versions' checks are tested for, given a version.
#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use pneumatic_robot::models::all_declarations;
    use pneumatic_robot::models::variables::ModelDeclaration;

    /// A version's generator and check.
    pub(crate) struct Version {
        name: &'static str,
        /// The description text and its token (GUID or instantiation token).
        generate: fn(&ModelDeclaration) -> Result<(String, String), String>,
        check: fn(&ModelDeclaration, &str) -> Result<Vec<String>, String>,
        /// Whether a token is the hash of a text.
        is_the_hash: fn(&str, &str) -> bool,
        /// The token's attribute, which the problems with the token name.
        token_attribute: &'static str,
    }

    pub(crate) const FMI2: Version = Version {
        name: "FMI 2.0",
        generate: pneumatic_robot::fmi2::model_description::generate,
        check: fmi2::check,
        is_the_hash: fmi2::guid_is_the_hash_of,
        token_attribute: "guid",
    };

    pub(crate) const FMI3: Version = Version {
        name: "FMI 3.0",
        generate: pneumatic_robot::fmi3::model_description::generate,
        check: fmi3::check,
        is_the_hash: fmi3::instantiation_token_is_the_hash_of,
        token_attribute: "instantiationToken",
    };

    /// Each edit `(from, to)` of `decl`'s generated description (`from` occurs in it) breaks
    /// one thing the check must see: a problem besides the token's, which goes stale too.
    pub(crate) fn assert_each_edit_is_caught<S: AsRef<str>>(
        version: &Version,
        decl: &ModelDeclaration,
        edits: &[(S, S)],
    ) {
        let (xml, _) = (version.generate)(decl).unwrap();
        for (from, to) in edits {
            let (from, to) = (from.as_ref(), to.as_ref());
            assert!(xml.contains(from), "{} {from}", version.name);
            let tampered = xml.replacen(from, to, 1);
            let problems = (version.check)(decl, &tampered).unwrap();
            assert!(
                problems.len() >= 2 && problems.iter().any(|p| !p.contains(version.token_attribute)),
                "{} {from} -> {to}: {problems:?}",
                version.name
            );
        }
    }

    #[test]
    fn generated_descriptions_agree_with_their_declarations() {
        for version in [FMI2, FMI3] {
            for decl in all_declarations() {
                let (xml, _) = (version.generate)(decl).unwrap();
                assert_eq!(
                    (version.check)(decl, &xml).unwrap(),
                    Vec::<String>::new(),
                    "{} {}",
                    version.name,
                    decl.info.model_identifier
                );
            }
        }
    }

    /// The token is checked against its definition, computed here from the shipped text: an
    /// edit that no field check sees (a comment) leaves the token stale, and that alone is
    /// caught.
    #[test]
    fn the_token_is_the_sha256_of_the_shipped_description() {
        for version in [FMI2, FMI3] {
            for decl in all_declarations() {
                let (xml, token) = (version.generate)(decl).unwrap();
                assert!((version.is_the_hash)(&xml, &token), "{}: {token}", version.name);
                let edited = xml.replacen("</fmiModelDescription>", "<!-- edited -->\n</fmiModelDescription>", 1);
                assert_ne!(edited, xml);
                let problems = (version.check)(decl, &edited).unwrap();
                assert_eq!(problems.len(), 1, "{}: {problems:?}", version.name);
                assert!(
                    problems[0].contains("is not the SHA-256"),
                    "{}: {problems:?}",
                    version.name
                );
            }
        }
    }
}
