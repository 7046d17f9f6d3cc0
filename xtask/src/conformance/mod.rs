//! Reads a generated modelDescription.xml (FMI 2.0 or 3.0) back with quick-xml + serde and
//! checks it against the Rust declaration it came from, so a generator bug can never ship.
//! The two versions' documents differ in most elements, each has its own module; what they
//! share (the root element's version, token and model name, the unit definitions, the default
//! experiment, the way a problem is recorded) lives here, once, as do the tests both versions'
//! checks pass.

pub mod fmi2;
pub mod fmi3;

use pneumatic_robot::declaration::variables::ModelDeclaration;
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

/// What the two versions' root elements differ in.
#[derive(Clone, Copy)]
pub(crate) struct Version {
    /// The `fmiVersion`.
    pub fmi_version: &'static str,
    /// The attribute holding the token: the FMI 2 GUID, the FMI 3 instantiation token.
    pub token_attribute: &'static str,
    /// What stands in the token's place in the text the token is the hash of.
    pub token_placeholder: &'static str,
    /// The token of a declaration's description.
    pub declared_token: fn(&ModelDeclaration) -> String,
}

pub(crate) const FMI2: Version = Version {
    fmi_version: "2.0",
    token_attribute: "guid",
    // The placeholder of src/fmi2/model_description.rs.
    token_placeholder: "{{guid}}",
    declared_token: pneumatic_robot::fmi2::model_description::guid,
};

pub(crate) const FMI3: Version = Version {
    fmi_version: "3.0",
    token_attribute: "instantiationToken",
    token_placeholder: pneumatic_robot::fmi3::model_description::TOKEN_PLACEHOLDER,
    declared_token: pneumatic_robot::fmi3::model_description::instantiation_token,
};

impl Version {
    /// Records where the root element's `fmiVersion`, token and `modelName` (as `xml` has them)
    /// differ from this version's and `decl`'s; the token must also be the hash of `xml`.
    pub(crate) fn check_root(
        &self,
        decl: &ModelDeclaration,
        xml: &str,
        fmi_version: &str,
        token: &str,
        model_name: &str,
        p: &mut Vec<String>,
    ) {
        let attribute = self.token_attribute;
        ensure(
            fmi_version == self.fmi_version,
            || format!("fmiVersion {fmi_version}"),
            p,
        );
        ensure(
            token_is_the_hash_of(xml, token, self.token_placeholder),
            || format!("{attribute} {token} is not the SHA-256 of the description without it"),
            p,
        );
        let declared = (self.declared_token)(decl);
        ensure(
            token == declared,
            || format!("{attribute} {token} differs from the declaration's {declared}"),
            p,
        );
        ensure(
            model_name == decl.info.model_name,
            || format!("modelName {model_name}"),
            p,
        );
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use pneumatic_robot::fmi3::variables::Fmi3View;
    use pneumatic_robot::models::all_declarations;

    /// A version, its generator of the description text and its token, and its check.
    type Tested = (
        Version,
        fn(&ModelDeclaration) -> Result<(String, String), String>,
        fn(&ModelDeclaration, &str) -> Result<Vec<String>, String>,
    );

    const TESTED_FMI2: Tested = (FMI2, pneumatic_robot::fmi2::model_description::generate, fmi2::check);
    const TESTED_FMI3: Tested = (FMI3, pneumatic_robot::fmi3::model_description::generate, fmi3::check);

    /// Each edit `(from, to)` of `decl`'s generated description (`from` occurs in it) breaks
    /// one thing the check must see: a problem besides those naming the token's attribute
    /// `token_attribute` (the token goes stale too).
    fn assert_each_edit_is_caught<S: AsRef<str>>(
        tested: Tested,
        token_attribute: &str,
        decl: &ModelDeclaration,
        edits: &[(S, S)],
    ) {
        let (version, generate, check) = tested;
        let (xml, _) = generate(decl).unwrap();
        for (from, to) in edits {
            let (from, to) = (from.as_ref(), to.as_ref());
            assert!(xml.contains(from), "{} {from}", version.fmi_version);
            let tampered = xml.replacen(from, to, 1);
            let problems = check(decl, &tampered).unwrap();
            assert!(
                problems.len() >= 2 && problems.iter().any(|p| !p.contains(token_attribute)),
                "{} {from} -> {to}: {problems:?}",
                version.fmi_version
            );
        }
    }

    /// A model's generated description in one version.
    struct Generated {
        version: Version,
        check: fn(&ModelDeclaration, &str) -> Result<Vec<String>, String>,
        decl: &'static ModelDeclaration,
        xml: String,
        token: String,
    }

    /// Every model's description in both versions.
    fn every_description() -> Vec<Generated> {
        let mut all = Vec::new();
        for (version, generate, check) in [TESTED_FMI2, TESTED_FMI3] {
            for decl in all_declarations() {
                let (xml, token) = generate(decl).unwrap();
                all.push(Generated {
                    version,
                    check,
                    decl,
                    xml,
                    token,
                });
            }
        }
        all
    }

    #[test]
    fn generated_descriptions_agree_with_their_declarations() {
        for g in every_description() {
            let what = format!("{} {}", g.version.fmi_version, g.decl.info.model_identifier);
            assert_eq!((g.check)(g.decl, &g.xml).unwrap(), Vec::<String>::new(), "{what}");
        }
    }

    /// The token is checked against its definition, computed here from the shipped text: an
    /// edit that no field check sees (a comment) leaves the token stale, and that alone is
    /// caught.
    #[test]
    fn the_token_is_the_sha256_of_the_shipped_description() {
        for g in every_description() {
            let what = format!("{} {}", g.version.fmi_version, g.decl.info.model_identifier);
            assert!(
                token_is_the_hash_of(&g.xml, &g.token, g.version.token_placeholder),
                "{what}: {}",
                g.token
            );
            let edited = g
                .xml
                .replacen("</fmiModelDescription>", "<!-- edited -->\n</fmiModelDescription>", 1);
            assert_ne!(edited, g.xml);
            let problems = (g.check)(g.decl, &edited).unwrap();
            assert_eq!(problems.len(), 1, "{what}: {problems:?}");
            assert!(problems[0].contains("is not the SHA-256"), "{what}: {problems:?}");
        }
    }

    /// The GUID's hash against a known answer computed outside Rust (Python's hashlib.sha256 of
    /// the text with the placeholder), and a GUID of the wrong shape.
    #[test]
    fn the_guid_hash_matches_a_known_answer() {
        let text = "<a guid=\"{e4b39982-758f-4df8-2f59-8da4e8fbb884}\"/>";
        let is_the_hash = |guid| token_is_the_hash_of(text, guid, FMI2.token_placeholder);
        assert!(is_the_hash("{e4b39982-758f-4df8-2f59-8da4e8fbb884}"));
        assert!(!is_the_hash("{e4b39982758f4df82f598da4e8fbb884}"));
    }

    #[test]
    fn a_tampered_fmi2_description_is_caught() {
        let edits = [
            ("causality=\"input\"", "causality=\"output\""),
            ("unit=\"rad\"", "unit=\"m\""),
        ];
        assert_each_edit_is_caught(TESTED_FMI2, "guid", all_declarations()[0], &edits);
    }

    #[test]
    fn a_tampered_fmi3_description_is_caught() {
        let decl = all_declarations()[0];
        let view = Fmi3View::new(decl);
        let vr = |name: &str| view.by_name(name).unwrap().value_reference;
        let edits = [
            (
                "<Dimension start=\"2\"/>".to_string(),
                "<Dimension start=\"3\"/>".to_string(),
            ),
            (
                format!("derivative=\"{}\"", vr("phi")),
                format!("derivative=\"{}\"", vr("omega")),
            ),
            (
                format!("    <EventIndicator valueReference=\"{}\"/>\n", vr("eventIndicator")),
                String::new(),
            ),
            ("start=\"0.0 0.0 0.0\"".into(), "start=\"0.0 0.0\"".into()),
            ("causality=\"input\"".into(), "causality=\"output\"".into()),
            ("unit=\"rad\"".into(), "unit=\"m\"".into()),
            (
                format!(
                    "<Output valueReference=\"{}\" dependencies=\"{}\"",
                    vr("phi"),
                    vr("phi")
                ),
                format!("<Output valueReference=\"{}\" dependencies=\"\"", vr("phi")),
            ),
        ];
        assert_each_edit_is_caught(TESTED_FMI3, "instantiationToken", decl, &edits);
    }
}
