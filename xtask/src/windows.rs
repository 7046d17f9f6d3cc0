//! The Windows (win64) binary of the FMUs: the same cdylib cross-compiled for
//! `x86_64-pc-windows-gnu` with the MinGW-w64 linker, when both are installed.
//!
//! [`build_windows_dll`] returns `Ok(None)` with one line on stderr naming what is missing and
//! how to install it, so that `cargo xtask fmu` still packs the Linux-only FMUs on a machine
//! without the cross toolchain. The environment variable `FMU_WIN64` changes that:
//! `FMU_WIN64=require` turns a missing prerequisite into an error (for CI), `FMU_WIN64=skip`
//! skips the Windows build. The DLL is built into its own target directory, `target/windows`,
//! and its export table is checked for all 44 FMI 2.0 functions (Co-Simulation and Model
//! Exchange) and all 75 FMI 3.0 functions with objdump.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The Rust target of the Windows binary.
pub const TARGET: &str = "x86_64-pc-windows-gnu";

/// The MinGW-w64 C compiler used as linker (Rust's default for [`TARGET`]).
pub const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";

/// Cargo's linker override for [`TARGET`]; when set, it names the linker to look for.
const LINKER_VARIABLE: &str = "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER";

/// What installs the Rust target.
pub const INSTALL_TARGET: &str = "rustup target add x86_64-pc-windows-gnu";

/// What installs the MinGW-w64 cross compiler (Debian and Ubuntu).
pub const INSTALL_MINGW: &str = "apt-get install gcc-mingw-w64-x86-64";

/// The 44 functions of FMI 2.0: the common ones, the Co-Simulation ones and the Model
/// Exchange ones.
pub const FMI2_FUNCTIONS: [&str; 44] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetNominalsOfContinuousStates",
];

/// The 75 functions of FMI 3.0 (common, Model Exchange, Co-Simulation, Scheduled Execution),
/// exported beside the FMI 2.0 ones by the same binary.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// Builds `pneumatic_robot.dll` for win64 and checks its exports; `Ok(None)` (after one line
/// on stderr) when the Rust target or the MinGW-w64 linker is not installed.
pub fn build_windows_dll(root: &Path) -> Result<Option<PathBuf>, String> {
    let mode = std::env::var("FMU_WIN64").unwrap_or_default();
    match mode.as_str() {
        "" | "auto" | "require" => {}
        "skip" | "0" | "off" => {
            eprintln!("skipping the win64 binary (FMU_WIN64={mode})");
            return Ok(None);
        }
        other => return Err(format!("FMU_WIN64={other}: expected auto, require or skip")),
    }
    let missing = missing_prerequisites();
    if !missing.is_empty() {
        let (what, install): (Vec<&str>, Vec<&str>) = missing.iter().map(|(w, i)| (w.as_str(), *i)).unzip();
        let message = format!(
            "no binaries/win64 in the FMUs: {} {} not installed; to add them run `{}`",
            what.join(" and "),
            if what.len() == 1 { "is" } else { "are" },
            install.join(" && ")
        );
        if mode == "require" {
            return Err(format!("{message} (FMU_WIN64=require)"));
        }
        eprintln!("note: {message}");
        return Ok(None);
    }

    let target_dir = root.join("target").join("windows");
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.current_dir(root)
        .args([
            "build",
            "--release",
            "--lib",
            "-p",
            "pneumatic_robot",
            "--target",
            TARGET,
            "--target-dir",
        ])
        .arg(&target_dir);
    if std::env::var_os(LINKER_VARIABLE).is_none() {
        cmd.env(LINKER_VARIABLE, MINGW_GCC);
    }
    eprintln!("$ {cmd:?}");
    let status = cmd.status().map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if !status.success() {
        return Err(format!("{cmd:?} failed with {status}"));
    }
    let dll = target_dir.join(TARGET).join("release").join("pneumatic_robot.dll");
    if !dll.is_file() {
        return Err(format!("the Windows build succeeded but {} is missing", dll.display()));
    }
    let exports = exported_fmi_functions(&dll)?;
    let absent = missing_functions(&exports);
    if !absent.is_empty() {
        return Err(format!(
            "{} does not export {} of the 44 FMI 2.0 and 75 FMI 3.0 functions: {}",
            dll.display(),
            absent.len(),
            absent.join(", ")
        ));
    }
    eprintln!(
        "built {} (exports all 44 FMI 2.0 functions, Co-Simulation and Model Exchange, and all 75 FMI 3.0 functions)",
        dll.display()
    );
    Ok(Some(dll))
}

/// The prerequisites of the Windows build that are not installed: (what, how to install it).
fn missing_prerequisites() -> Vec<(String, &'static str)> {
    let mut missing = Vec::new();
    if !rust_target_installed() {
        missing.push((format!("the Rust target {TARGET}"), INSTALL_TARGET));
    }
    let linker = std::env::var(LINKER_VARIABLE).unwrap_or_else(|_| MINGW_GCC.to_string());
    if !runs(Command::new(&linker).arg("--version")) {
        missing.push((format!("the MinGW-w64 linker {linker}"), INSTALL_MINGW));
    }
    missing
}

/// Whether the standard library for [`TARGET`] is there: rustc prints a target-libdir even
/// for a target that is not installed, so the directory must also hold libstd.
fn rust_target_installed() -> bool {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let Ok(out) = Command::new(rustc)
        .args(["--print", "target-libdir", "--target", TARGET])
        .output()
    else {
        return false;
    };
    if !out.status.success() {
        return false;
    }
    let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.flatten().any(|e| {
            let name = e.file_name();
            let name = name.to_string_lossy();
            name.starts_with("libstd-") && name.ends_with(".rlib")
        })
    })
}

/// Whether a command starts and exits with success (its output is discarded).
fn runs(cmd: &mut Command) -> bool {
    cmd.output().is_ok_and(|o| o.status.success())
}

/// The exported `fmi2*` and `fmi3*` symbols of a PE DLL, sorted, read with `objdump -p` (the MinGW-w64
/// one, or the host's, which also reads PE files on Debian).
pub fn exported_fmi_functions(dll: &Path) -> Result<Vec<String>, String> {
    let mut errors = Vec::new();
    for objdump in ["x86_64-w64-mingw32-objdump", "objdump"] {
        match Command::new(objdump).arg("-p").arg(dll).output() {
            Ok(out) if out.status.success() => {
                return Ok(parse_fmi_exports(&String::from_utf8_lossy(&out.stdout)));
            }
            Ok(out) => errors.push(format!(
                "{objdump} -p failed with {}: {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )),
            Err(e) => errors.push(format!("cannot run {objdump}: {e}")),
        }
    }
    Err(format!(
        "cannot read the exports of {}: {}",
        dll.display(),
        errors.join("; ")
    ))
}

/// The `fmi2*` and `fmi3*` names in the "[Ordinal/Name Pointer] Table" of `objdump -p` output, sorted and
/// without duplicates. The table ends at the first blank line; each entry is `[ n] name`
/// (binutils 2.40) or `[ n] +base[ m]  hint name` (other versions): the name is the last field.
pub fn parse_fmi_exports(objdump_output: &str) -> Vec<String> {
    let mut names: Vec<String> = objdump_output
        .lines()
        .skip_while(|line| !line.contains("[Ordinal/Name Pointer] Table"))
        .skip(1)
        .take_while(|line| !line.trim().is_empty())
        .filter(|line| line.trim_start().starts_with('['))
        .filter_map(|line| line.split_whitespace().last())
        .filter(|name| name.starts_with("fmi2") || name.starts_with("fmi3"))
        .map(str::to_string)
        .collect();
    names.sort();
    names.dedup();
    names
}

/// The FMI 2.0 functions (Co-Simulation and Model Exchange) and FMI 3.0 functions that are
/// not among `exports`.
pub fn missing_functions(exports: &[String]) -> Vec<&'static str> {
    FMI2_FUNCTIONS
        .iter()
        .chain(FMI3_FUNCTIONS.iter())
        .copied()
        .filter(|f| !exports.iter().any(|e| e == f))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shortened `x86_64-w64-mingw32-objdump -p pneumatic_robot.dll` (binutils 2.40): an import
    /// of a name starting with fmi2 and the export address table must not count.
    const SAMPLE: &str = "
pneumatic_robot.dll:     file format pei-x86-64

The Import Tables (interpreted .idata section contents)
 vma:            Hint    Time      Forward  DLL       First
                 Table   Stamp     Chain    Name      Thunk
 00187000	001870a0 00000000 00000000 00188838 00187668

	DLL Name: KERNEL32.dll
	vma:  Hint/Ord Member-Name Bound-To
	187c30	    3  fmi2ImportedNotExported
	187c40	    1  WakeByAddressAll

There is an export table in .edata at 0x180186000

The Export Tables (interpreted .edata section contents)

Export Flags 			0
Time/Date stamp 		6b1dc111
Major/Minor 			0/0
Name 				000000000018617c pneumatic_robot.dll
Ordinal Base 			1
Number in:
	Export Address Table 		00000004
	[Name Pointer/Ordinal] Table	00000004
Table Addresses
	Export Address Table 		0000000000186028
	Name Pointer Table 		00000000001860b0
	Ordinal Table 			0000000000186138

Export Address Table -- Ordinal Base 1
	[   0] +base[   1] 15cd0 Export RVA
	[   1] +base[   2] 16140 Export RVA
	[   2] +base[   3] 167c0 Export RVA
	[   3] +base[   4] 16c90 Export RVA

[Ordinal/Name Pointer] Table
	[   0] fmi2CancelStep
	[   1] fmi2DoStep
	[   2] fmi2GetVersion
	[   3] fmi3DoStep
	[   4] rust_eh_personality

The Function Table (interpreted .pdata section contents)
vma:			BeginAddress	 EndAddress	  UnwindData
 0000000180001000:	0000000180001000 0000000180001013 0000000180189000
";

    #[test]
    fn parses_the_export_names_of_objdump_output() {
        assert_eq!(
            parse_fmi_exports(SAMPLE),
            ["fmi2CancelStep", "fmi2DoStep", "fmi2GetVersion", "fmi3DoStep"]
        );
    }

    #[test]
    fn parses_the_format_with_base_and_hint_columns() {
        let text = "[Ordinal/Name Pointer] Table\n\t[   1] +base[   2]  0001 fmi2GetReal\n\
                    \t[   0] +base[   1]  0000 fmi2DoStep\n\nPE File Base Relocations\n\tfmi2Other\n";
        assert_eq!(parse_fmi_exports(text), ["fmi2DoStep", "fmi2GetReal"]);
    }

    #[test]
    fn output_without_an_export_table_has_no_exports() {
        assert!(parse_fmi_exports("a.dll:     file format pei-x86-64\n\nDLL Name: KERNEL32.dll\n").is_empty());
    }

    #[test]
    fn names_the_functions_that_are_not_exported() {
        let exports = parse_fmi_exports(SAMPLE);
        let missing = missing_functions(&exports);
        assert_eq!(missing.len(), 41 + 74);
        assert!(missing.contains(&"fmi2Instantiate") && !missing.contains(&"fmi2DoStep"));
        assert!(missing.contains(&"fmi3GetFloat64") && !missing.contains(&"fmi3DoStep"));
        let all: Vec<String> = FMI2_FUNCTIONS
            .iter()
            .chain(FMI3_FUNCTIONS.iter())
            .map(|s| s.to_string())
            .collect();
        assert!(missing_functions(&all).is_empty());
    }

    #[test]
    fn the_function_lists_have_44_and_75_distinct_names_of_their_version() {
        for (functions, count, prefix) in [(&FMI2_FUNCTIONS[..], 44, "fmi2"), (&FMI3_FUNCTIONS[..], 75, "fmi3")] {
            let mut names = functions.to_vec();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), count, "{prefix}");
            assert!(names.iter().all(|n| n.starts_with(prefix)), "{prefix}");
        }
    }
}
