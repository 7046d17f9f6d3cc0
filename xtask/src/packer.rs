//! One packer for both FMI versions: an FMU archive is the generated modelDescription.xml
//! (checked against its declaration first), the documentation page, the cdylib under the
//! version's platform directories, and whatever [`extra_entries`] adds.

use crate::conformance;
use crate::Result;
use pneumatic_robot::declaration::variables::ModelDeclaration;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The FMI version an FMU is packed for; every difference between the two archives is a
/// method here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    Fmi2,
    Fmi3,
}

impl FmiVersion {
    /// The description and its GUID (FMI 2) or instantiation token (FMI 3).
    pub fn model_description(self, decl: &ModelDeclaration) -> Result<(String, String)> {
        match self {
            Self::Fmi2 => pneumatic_robot::fmi2::model_description::generate(decl),
            Self::Fmi3 => pneumatic_robot::fmi3::model_description::generate(decl),
        }
    }

    /// Every difference between `xml` and `decl` (empty: they agree).
    fn conformance_problems(self, decl: &ModelDeclaration, xml: &str) -> Result<Vec<String>> {
        match self {
            Self::Fmi2 => conformance::fmi2::check(decl, xml),
            Self::Fmi3 => conformance::fmi3::check(decl, xml),
        }
    }

    /// How the error message names the description.
    fn description_name(self) -> &'static str {
        match self {
            Self::Fmi2 => "modelDescription.xml",
            Self::Fmi3 => "FMI 3.0 modelDescription.xml",
        }
    }

    fn documentation_page(self, decl: &ModelDeclaration, token: &str) -> String {
        match self {
            Self::Fmi2 => pneumatic_robot_tools::documentation::html_page(decl, token),
            Self::Fmi3 => pneumatic_robot_tools::documentation::html_page_fmi3(decl, token),
        }
    }

    /// The archive directories of the Linux and Windows binaries (the standards' platform names).
    fn platforms(self) -> (&'static str, &'static str) {
        match self {
            Self::Fmi2 => ("binaries/linux64", "binaries/win64"),
            Self::Fmi3 => ("binaries/x86_64-linux", "binaries/x86_64-windows"),
        }
    }

    /// Where the packed FMUs go, below target/fmu.
    pub fn directory(self, fmu_dir: &Path) -> PathBuf {
        match self {
            Self::Fmi2 => fmu_dir.to_path_buf(),
            Self::Fmi3 => fmu_dir.join("fmi3"),
        }
    }

    /// The line `cargo xtask fmu` prints for a packed FMU.
    fn summary(self, decl: &ModelDeclaration, path: &Path, token: &str) -> String {
        match self {
            Self::Fmi2 => format!(
                "packed {} ({} variables, GUID {token})",
                path.display(),
                decl.variables.len()
            ),
            Self::Fmi3 => format!(
                "packed {} (FMI 3.0, {} variables for {} scalars, instantiation token {token})",
                path.display(),
                pneumatic_robot::fmi3::variables::Fmi3View::new(decl).variables.len(),
                decl.variables.len()
            ),
        }
    }
}

/// One file of an FMU archive beside the description, the documentation and the binaries:
/// its path in the archive and its bytes, or a directory (a name ending in `/`, no bytes).
pub struct ArchiveEntry {
    pub name: String,
    pub bytes: Option<Vec<u8>>,
}

/// The further entries of `decl`'s FMU for `version`, written after the binaries, in order.
/// Anything an FMU carries besides its description, documentation and binaries (icons,
/// terminals, resources) is added here.
fn extra_entries(version: FmiVersion, decl: &ModelDeclaration) -> Result<Vec<ArchiveEntry>> {
    Ok(match version {
        FmiVersion::Fmi2 => vec![
            // The icon a tool shows in its diagram (FMI 2.0: `model.png` at the root).
            ArchiveEntry {
                name: "model.png".into(),
                bytes: Some(crate::icons::icon(decl)?.1),
            },
            // An empty resources/ directory: the FMU reads nothing from it, but importers hand
            // its URI to fmi2Instantiate.
            ArchiveEntry {
                name: "resources/".into(),
                bytes: None,
            },
        ],
        // terminalsAndIcons/: the icon and the terminals that join plant and controller.
        FmiVersion::Fmi3 => crate::terminals::fmi3_entries(decl)?
            .into_iter()
            .map(|(name, bytes)| ArchiveEntry {
                name,
                bytes: Some(bytes),
            })
            .collect(),
    })
}

/// Packs `<directory>/<modelIdentifier>.fmu` for `version` (see [`FmiVersion::directory`])
/// with the Linux `library` and, where built, the Windows DLL.
pub fn pack(
    version: FmiVersion,
    fmu_dir: &Path,
    decl: &ModelDeclaration,
    library: &[u8],
    windows_dll: Option<&[u8]>,
) -> Result<PathBuf> {
    let id = decl.info.model_identifier;
    let (xml, token) = version.model_description(decl)?;
    let problems = version.conformance_problems(decl, &xml)?;
    if !problems.is_empty() {
        return Err(format!(
            "{id}: the generated {} disagrees with the declaration:\n  {}",
            version.description_name(),
            problems.join("\n  ")
        ));
    }
    let path = version.directory(fmu_dir).join(format!("{id}.fmu"));
    let file = fs::File::create(&path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: Option<&[u8]>| -> Result<()> {
        match bytes {
            Some(bytes) => {
                zip.start_file(name, options).map_err(|e| e.to_string())?;
                zip.write_all(bytes).map_err(|e| e.to_string())
            }
            None => zip.add_directory(name, options).map_err(|e| e.to_string()),
        }
    };
    add("modelDescription.xml", Some(xml.as_bytes()))?;
    let documentation = version.documentation_page(decl, &token);
    add("documentation/index.html", Some(documentation.as_bytes()))?;
    let (linux, windows) = version.platforms();
    add(&format!("{linux}/{id}.so"), Some(library))?;
    if let Some(dll) = windows_dll {
        add(&format!("{windows}/{id}.dll"), Some(dll))?;
    }
    for entry in extra_entries(version, decl)? {
        add(&entry.name, entry.bytes.as_deref())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    eprintln!("{}", version.summary(decl, &path, &token));
    Ok(path)
}
