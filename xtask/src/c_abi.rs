//! The C ABI checks (tests/c/fmi2_abi_check.c for FMI 2.0, tests/c/fmi3_abi_check.c for FMI
//! 3.0): one runner compiles a check against a header directory and runs it on the release
//! library with the plant's arguments for that version.

use crate::packer::FmiVersion;
use crate::{library_path, root, run, Result};
use pneumatic_robot::declaration::variables::ModelDeclaration;
use pneumatic_robot::models::all_declarations;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Compiles the C driver `tests/c/<source>` strictly (C99, every warning an error) against
/// `headers` into `target/<exe>`, linked with `libraries`; returns the executable.
pub fn compile_c(source: &str, headers: &Path, exe: &str, libraries: &[&str]) -> Result<PathBuf> {
    let exe = root().join("target").join(exe);
    run(Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(headers)
        .arg(root().join("tests/c").join(source))
        .arg("-o")
        .arg(&exe)
        .args(libraries))?;
    Ok(exe)
}

/// Compiles the C ABI check of `version` against `headers` (`label` names the executable) and
/// runs it on the library.
pub fn check(version: FmiVersion, headers: &Path, label: &str) -> Result<()> {
    let decl = all_declarations()[0];
    let (source, exe, libraries): (_, _, &[&str]) = match version {
        FmiVersion::Fmi2 => ("fmi2_abi_check.c", format!("fmi2_abi_check_{label}"), &["-ldl"]),
        FmiVersion::Fmi3 => ("fmi3_abi_check.c", format!("fmi3_abi_check_{label}"), &["-ldl", "-lm"]),
    };
    let exe = compile_c(source, headers, &exe, libraries)?;
    let args = match version {
        FmiVersion::Fmi2 => fmi2_abi_args(decl)?,
        FmiVersion::Fmi3 => fmi3_abi_args(decl)?,
    };
    run(Command::new(&exe).arg(library_path()).args(args))
}

/// The arguments of fmi2_abi_check after the library: GUID, resource URI, the value references
/// of `mdot[1]` (input), `phi[1]` (output), the noise seed and switch, nx, ni.
fn fmi2_abi_args(decl: &ModelDeclaration) -> Result<Vec<String>> {
    let vr = |name: &str| -> Result<String> {
        decl.by_name(name)
            .map(|v| v.value_reference.to_string())
            .ok_or_else(|| format!("no variable {name}"))
    };
    let (_, guid) = FmiVersion::Fmi2.model_description(decl)?;
    Ok(vec![
        guid,
        format!("file://{}/", root().join("target/fmu").display()),
        vr("mdot[1]")?,
        vr("phi[1]")?,
        vr("plant.noise.seed")?,
        vr("plant.noise.enabled")?,
        decl.states.len().to_string(),
        decl.event_indicators.to_string(),
    ])
}

/// The arguments of fmi3_abi_check after the library: token, input array VR and length,
/// output array VR and length, nx, ni (the FMI 3 value references and lengths of the arrays
/// `mdot` and `phi`, the first continuous state).
pub fn fmi3_abi_args(decl: &'static ModelDeclaration) -> Result<Vec<String>> {
    let view = pneumatic_robot::fmi3::variables::view(decl);
    let array = |name: &str| {
        view.by_name(name)
            .map(|a| (a.value_reference, a.len()))
            .ok_or_else(|| format!("no FMI 3 variable {name}"))
    };
    let (mdot, n_in) = array("mdot")?;
    let (phi, n_out) = array("phi")?;
    Ok(vec![
        pneumatic_robot::fmi3::model_description::instantiation_token(decl),
        mdot.to_string(),
        n_in.to_string(),
        phi.to_string(),
        n_out.to_string(),
        decl.states.len().to_string(),
        decl.event_indicators.to_string(),
    ])
}
