//! Project tasks: `cargo xtask fmu` packs the FMUs, `cargo xtask test` runs every test.

mod animation;
mod c_abi;
mod calibrate;
mod conformance;
mod cross_check;
mod icons;
mod packer;
mod ssp;
mod terminals;
mod windows;

/// Markdown files that carry generated variable tables.
const DOCUMENTS_WITH_TABLES: [&str; 1] = ["docs/variables.md"];

/// The documents with every table they carry regenerated: (path, old text, new text).
fn regenerated_documents() -> Result<Vec<(PathBuf, String, String)>> {
    let mut out = Vec::new();
    let mut covered = std::collections::BTreeSet::new();
    for doc in DOCUMENTS_WITH_TABLES {
        let path = root().join(doc);
        let old = fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut text = old.clone();
        for decl in all_declarations() {
            if let Some(updated) = pneumatic_robot_tools::documentation::replace_table(&text, decl) {
                text = updated;
                covered.insert(decl.info.model_identifier);
            }
        }
        out.push((path, old, text));
    }
    for decl in all_declarations() {
        if !covered.contains(decl.info.model_identifier) {
            return Err(format!(
                "no document has a variable table for {}",
                decl.info.model_identifier
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod readme_tests {
    #[test]
    fn documented_variable_tables_match_the_declarations() {
        for (path, old, new) in super::regenerated_documents().unwrap() {
            assert!(old == new, "{} is stale: run `cargo xtask readme`", path.display());
        }
    }

    #[test]
    fn docs_tools_md_lists_every_task() {
        use clap::CommandFactory;
        let path = super::root().join("docs/tools.md");
        let guide = std::fs::read_to_string(&path).unwrap();
        for task in super::Cli::command().get_subcommands() {
            let named = format!("`cargo xtask {}", task.get_name());
            assert!(guide.contains(&named), "{} does not list {named}`", path.display());
        }
    }

    #[test]
    fn every_test_file_is_in_the_tests_readme() {
        let root = super::root();
        let readme = std::fs::read_to_string(root.join("tests/README.md")).unwrap();
        let mut missing = Vec::new();
        for dir in ["tests", "tests/c", "tests/python", "tools/tests", "xtask/tests"] {
            for entry in std::fs::read_dir(root.join(dir)).unwrap() {
                let path = entry.unwrap().path();
                let is_test = matches!(
                    path.extension().and_then(|e| e.to_str()),
                    Some("rs" | "py" | "c" | "h" | "sh")
                );
                let name = path.file_name().unwrap().to_string_lossy().into_owned();
                // tests/ files are named as in the table (`c/x.c` for tests/c); tools and xtask in full.
                let listed = match dir {
                    "tests" | "tests/python" => format!("`{name}`"),
                    "tests/c" => format!("`c/{name}`"),
                    _ => format!("`{dir}/{name}`"),
                };
                if is_test && !readme.contains(&listed) {
                    missing.push(format!("{dir}/{name}"));
                }
            }
        }
        assert!(missing.is_empty(), "tests/README.md lacks {missing:?}");
    }

    #[test]
    fn readme_and_compare_say_in_their_help_which_files_they_write() {
        use clap::CommandFactory;
        let help = |task: &str| {
            super::Cli::command()
                .find_subcommand_mut(task)
                .unwrap_or_else(|| panic!("no task {task}"))
                .render_long_help()
                .to_string()
        };
        let readme = help("readme");
        for document in super::DOCUMENTS_WITH_TABLES {
            assert!(readme.contains(document), "{document} not in\n{readme}");
        }
        let compare = help("compare");
        let document = super::tune::COMPARISON_DOCUMENT;
        assert!(compare.contains(document), "{document} not in\n{compare}");
        // Neither writes README.md (its tables moved to docs/).
        for text in [readme, compare] {
            assert!(!text.contains("README"), "{text}");
        }
    }
}

use clap::{Parser, Subcommand};
use packer::FmiVersion;
use pneumatic_robot::declaration::variables::ModelDeclaration;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot_tools::commands::{identify, linearize, tune, workspace};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Parser)]
#[command(about = "Build, pack and test the pneumatic robot FMUs")]
struct Cli {
    #[command(subcommand)]
    command: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Build the cdylib in release mode and pack `target/fmu/<modelIdentifier>.fmu` (FMI 2.0) and
    /// `target/fmu/fmi3/<modelIdentifier>.fmu` (FMI 3.0) for every model.
    Fmu,
    /// Build, pack, and run the Rust, C and Python (fmpy) tests.
    Test {
        /// Skip the Python tests (no virtual environment is created).
        #[arg(long)]
        no_python: bool,
    },
    /// Build the FMUs and simulate the reference scenario, writing results and plots to results/.
    Demo,
    /// Identify a muscle's force law from bench data (RLS), write FMU start values and plots.
    Identify(identify::IdentifyArgs),
    /// Calibrate the plant from a recording (output-error identification): parameters with standard errors, start values, plots.
    Calibrate(calibrate::CalibrateArgs),
    /// Map the angles the plate can be held at rest, write CSVs and maps.
    Workspace(workspace::WorkspaceArgs),
    /// Run the benchmarks B1-B4 (native driver, then B3 through fmpy) and print their table,
    /// with the instructions per controller sample and per plant step (callgrind).
    Bench {
        /// Only time Model Exchange against Co-Simulation in fmpy (5 s of each FMU) and write the
        /// measured table into docs/performance.md and the ratios into README.md.
        #[arg(long)]
        model_exchange: bool,
    },
    /// Regenerate the variable tables in docs/variables.md from the declarations.
    Readme,
    /// Write the self-contained 3D animation page (three.js inlined) of a result CSV.
    Animate(animation::AnimateArgs),
    /// Write the FMI cross-check folders (FMU, reference result, inputs, options, ReadMe) of
    /// every FMU, FMI version and interface to target/cross-check/fmus; or, with --validate,
    /// check an importer's result against one folder.
    CrossCheck(cross_check::CrossCheckArgs),
    /// Compile and run the C ABI checks (FMI 2.0 and 3.0, the project's headers, and the official
    /// ones given with --official) on the release library, which must be built.
    CAbi {
        /// A directory with the official FMI headers (e.g. fmpy's c-code).
        #[arg(long)]
        official: Option<PathBuf>,
    },
    /// Linearise the plant at a static equilibrium: print A, B, C, D and the eigenvalues of A, write CSVs.
    Linearize(linearize::LinearizeArgs),
    /// Tune a control law's gains (particle swarm, native simulation): print gains and metrics before and after.
    #[command(after_long_help = tune::COST_HELP)]
    Tune(tune::TuneArgs),
    /// Compare the control laws (with and without the full model) on S1, S2, S3, model errors and a Monte Carlo study; write the table of docs/control_laws.md.
    Compare(tune::CompareArgs),
}

type Result<T> = std::result::Result<T, String>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("$ {cmd:?}");
    let status = cmd.status().map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed with {status}"))
    }
}

/// Runs `cmd` with its output captured: its standard output, or its standard error in the
/// error if it fails.
fn stdout_of(cmd: &mut Command) -> Result<String> {
    let out = cmd.output().map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{cmd:?} failed:\n{}", String::from_utf8_lossy(&out.stderr)));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

fn library_path() -> PathBuf {
    root().join("target/release/libpneumatic_robot.so")
}

fn fmu_dir() -> PathBuf {
    root().join("target/fmu")
}

/// The largest FMU binary (`.so` or `.dll`) we ship, bytes (an FMU's binary should stay ≤ 3 MB, what importers expect to
/// unpack quickly; the release
/// profile without debug info gives about 1.1 MB).
const MAX_BINARY_BYTES: usize = 3_000_000;

/// An error when a binary to pack is larger than [`MAX_BINARY_BYTES`] (debug info crept back
/// into the release profile, or the FMU binary links code it does not need).
fn check_binary_size(path: &Path, bytes: &[u8]) -> Result<()> {
    if bytes.len() > MAX_BINARY_BYTES {
        return Err(format!(
            "{} has {} bytes, more than the {MAX_BINARY_BYTES} an FMU binary may have: \
             is debug info on in [profile.release]?",
            path.display(),
            bytes.len()
        ));
    }
    eprintln!("{}: {} bytes", path.display(), bytes.len());
    Ok(())
}

/// Builds the shared library, packs one FMI 2.0 FMU per declaration and the SSP of the plant and
/// controller, and one FMI 3.0 FMU per declaration (target/fmu/fmi3/); returns the FMI 2.0 FMUs.
fn build_fmus() -> Result<Vec<PathBuf>> {
    run(cargo().args(["build", "--release", "--lib", "-p", "pneumatic_robot"]))?;
    let library = fs::read(library_path()).map_err(|e| format!("cannot read {}: {e}", library_path().display()))?;
    check_binary_size(&library_path(), &library)?;
    let windows_dll = match windows::build_windows_dll(&root())? {
        Some(path) => {
            let dll = fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            check_binary_size(&path, &dll)?;
            Some(dll)
        }
        None => None,
    };
    let mut written = Vec::new();
    for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        fs::create_dir_all(version.directory(&fmu_dir())).map_err(|e| e.to_string())?;
        for decl in all_declarations() {
            let fmu = packer::pack(version, &fmu_dir(), decl, &library, windows_dll.as_deref())?;
            if version == FmiVersion::Fmi2 {
                written.push(fmu);
            }
        }
        // The SSP holds the FMI 2.0 FMUs.
        if version == FmiVersion::Fmi2 {
            ssp::pack(&fmu_dir())?;
        }
    }
    Ok(written)
}

/// Creates (or reuses) .venv with the pinned requirements; returns its python.
fn python_venv() -> Result<PathBuf> {
    let venv = root().join(".venv");
    let python = venv.join("bin/python");
    let requirements = root().join("tests/python/requirements.txt");
    let wanted = fs::read_to_string(&requirements).map_err(|e| e.to_string())?;
    let stamp = venv.join("requirements.installed");
    if fs::read_to_string(&stamp).ok().as_deref() == Some(wanted.as_str()) && python.exists() {
        return Ok(python);
    }
    if !python.exists() {
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    run(Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r"])
        .arg(&requirements))?;
    fs::write(&stamp, wanted).map_err(|e| e.to_string())?;
    Ok(python)
}

/// 1,000 instances created, simulated, serialised and freed by a C driver under valgrind: no
/// memory errors, nothing definitely or indirectly lost.
///
/// Without valgrind the check is skipped with a line saying what to install, so the test
/// command passes on a machine with only Rust, a C compiler and Python; `REQUIRE_VALGRIND=1`
/// (set by `.ci/run`, which installs it) turns the skip into a failure.
fn memory_check() -> Result<()> {
    if Command::new("valgrind").arg("--version").output().is_err() {
        let message = "valgrind memory check: valgrind is not installed (apt-get install valgrind)";
        if std::env::var("REQUIRE_VALGRIND").as_deref() == Ok("1") {
            return Err(format!("{message}; REQUIRE_VALGRIND=1"));
        }
        eprintln!("SKIP: {message}");
        return Ok(());
    }
    // The FMI 2.0 and FMI 3.0 life cycles (tests/c/fmi2_memory_driver.c, fmi3_memory_driver.c).
    for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let exe = match version {
            FmiVersion::Fmi2 => c_abi::compile_c(
                "fmi2_memory_driver.c",
                &root().join("fmi-headers"),
                "fmi2_memory_driver",
                &["-ldl"],
            )?,
            FmiVersion::Fmi3 => c_abi::compile_c(
                "fmi3_memory_driver.c",
                &root().join("fmi-headers"),
                "fmi3_memory_driver",
                &["-ldl", "-lm"],
            )?,
        };
        let mut cmd = Command::new("valgrind");
        cmd.args([
            "--error-exitcode=1",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite,indirect",
        ])
        .arg(&exe)
        .arg(library_path());
        for decl in all_declarations() {
            match version {
                FmiVersion::Fmi2 => cmd.arg(version.model_description(decl)?.1),
                FmiVersion::Fmi3 => cmd.args(fmi3_memory_args(decl)?),
            };
        }
        run(&mut cmd)?;
    }
    Ok(())
}

/// The per-model arguments of fmi3_memory_driver: the instantiation token, a continuous
/// Float64 input array (value reference, length) and a Float64 output (value reference,
/// length).
fn fmi3_memory_args(decl: &'static ModelDeclaration) -> Result<Vec<String>> {
    use pneumatic_robot::declaration::variables::{Causality, VarType, Variability};
    let view = pneumatic_robot::fmi3::variables::view(decl);
    let id = decl.info.model_identifier;
    let input = view
        .variables
        .iter()
        .find(|a| a.causality == Causality::Input && a.variability == Variability::Continuous)
        .ok_or_else(|| format!("{id}: no continuous input"))?;
    let output = view
        .variables
        .iter()
        .find(|a| a.causality == Causality::Output && a.var_type == VarType::Real)
        .ok_or_else(|| format!("{id}: no Float64 output"))?;
    Ok(vec![
        pneumatic_robot::fmi3::model_description::instantiation_token(decl),
        input.value_reference.to_string(),
        input.len().to_string(),
        output.value_reference.to_string(),
        output.len().to_string(),
    ])
}

/// `cargo clippy --workspace --all-targets -- -D warnings`. Without the clippy component the
/// lint is skipped with a line saying how to install it; `REQUIRE_CLIPPY=1` (set by `.ci/run`,
/// which installs it) turns the skip into a failure.
/// clippy with `-D warnings`, `cargo fmt --check`, and the API documentation with `-D warnings`.
fn lint() -> Result<()> {
    let installed = cargo()
        .args(["clippy", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !installed {
        let message = "clippy: the clippy component is not installed (rustup component add clippy)";
        if std::env::var("REQUIRE_CLIPPY").as_deref() == Ok("1") {
            return Err(format!("{message}; REQUIRE_CLIPPY=1"));
        }
        eprintln!("SKIP: {message}");
        return Ok(());
    }
    run(cargo().args([
        "clippy",
        "--release",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]))?;
    // The code is formatted as rustfmt writes it.
    run(cargo().args(["fmt", "--all", "--", "--check"]))?;
    // The API documentation builds without a warning: a broken intra-doc link is an error.
    run(cargo()
        .args(["doc", "--no-deps", "--workspace", "--release"])
        .env("RUSTDOCFLAGS", "-D warnings"))
}

fn c_abi(official: Option<&Path>) -> Result<()> {
    let own = root().join("fmi-headers");
    for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        c_abi::check(version, &own, "own_headers")?;
        if let Some(official) = official {
            c_abi::check(version, official, "official_headers")?;
        }
    }
    Ok(())
}

fn test(no_python: bool) -> Result<()> {
    let fmus = build_fmus()?;
    // The cross-check folders that tests/python/test_cross_check.py checks.
    cross_check::write_folders()?;
    lint()?;
    run(cargo().args(["test", "--workspace", "--release"]))?;
    for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        c_abi::check(version, &root().join("fmi-headers"), "own_headers")?;
    }
    // The Windows DLLs' exports (and a run under Wine where it is installed); skips with a
    // message when the FMUs carry no win64 binary.
    run(Command::new("bash")
        .arg(root().join("tests/windows_exports.sh"))
        .args(&fmus)
        .env("FMI3_ABI_ARGS", c_abi::fmi3_abi_args(all_declarations()[0])?.join(" ")))?;
    memory_check()?;
    if no_python {
        eprintln!("skipping the Python tests (--no-python)");
        return Ok(());
    }
    let python = python_venv()?;
    let out = Command::new(&python)
        .args([
            "-c",
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
        ])
        .output()
        .map_err(|e| e.to_string())?;
    let official = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        c_abi::check(version, &official, "official_headers")?;
    }
    for fmu in &fmus {
        // fmpy's console script; it exits non-zero when the validation finds problems.
        run(Command::new(python.with_file_name("fmpy")).arg("validate").arg(fmu))?;
    }
    run(Command::new(&python)
        .args(["-m", "pytest", "-q", "tests/python"])
        .current_dir(root()))?;
    eprintln!("all tests passed: Rust (cargo test), C ABI FMI 2 and FMI 3 (own and official headers), Windows exports, valgrind (FMI 2 and FMI 3), fmpy validate and pytest");
    Ok(())
}

fn demo() -> Result<()> {
    build_fmus()?;
    let python = python_venv()?;
    run(Command::new(&python)
        .arg("examples/reference_scenario.py")
        .current_dir(root()))?;
    animation::demo_pages(&python)
}

/// Draws the plots of a tool's CSV output `files` with the project's Python environment, into
/// the directory that holds them (where the command wrote them, whichever way it resolved its
/// `--out`).
fn plot(script: &str, files: Vec<PathBuf>) -> Result<()> {
    let Some(out) = files.first().and_then(|f| f.parent()) else {
        return Ok(());
    };
    let python = python_venv()?;
    run(Command::new(&python).arg(root().join("examples").join(script)).arg(out))?;
    eprintln!("wrote {} data files and the plots to {}", files.len(), out.display());
    Ok(())
}

/// `cargo xtask bench --model-exchange`: the wall times of docs/performance.md's Model Exchange
/// table, measured in one run by benches/model_exchange_fmpy.py, written there and into the
/// README as ratios.
fn model_exchange_timings() -> Result<()> {
    build_fmus()?;
    let python = python_venv()?;
    run(Command::new(&python)
        .arg(root().join("benches/model_exchange_fmpy.py"))
        .arg("--write"))
}

fn bench() -> Result<()> {
    build_fmus()?;
    // The profiling profile: release code with symbols, so that a benchmark can be rerun
    // under callgrind (BENCH=B1 RUNS=1) from the same build.
    let table = stdout_of(cargo().args(["bench", "--profile", "profiling", "--bench", "fmu_benchmarks"]))?;
    print!("{table}");
    instruction_counts()?;
    // The accuracy the cost is bought at: fixed step of the closed loop and the
    // plant's adaptive integrator against tight references.
    print!(
        "{}",
        stdout_of(cargo().args(["run", "--release", "--quiet", "--example", "integrator_accuracy"]))?
    );
    // B3's FMU share needs B1's native time for the same calls.
    let b1 = table
        .lines()
        .find(|l| l.starts_with("| B1"))
        .and_then(|l| l.split('|').nth(2))
        .and_then(|cell| cell.trim().split('x').next())
        .and_then(|x| x.trim().parse::<f64>().ok())
        .ok_or("no B1 result in the benchmark table")?;
    let python = python_venv()?;
    run(Command::new(&python)
        .arg(root().join("benches/b3_fmpy.py"))
        .arg(b1.to_string()))?;
    eprintln!(
        "benchmarks done (machine: `nproc` = {}, see README for the reference table)",
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    );
    Ok(())
}

/// Communication steps per callgrind run: 1 s, enough that the first steps' one-off work (the
/// Kalman covariance reaches its fixed point after 0.06 s, the initial transient of S1) is a
/// small share of what a long study pays per sample, few enough that a run under callgrind
/// takes seconds.
const CALLGRIND_STEPS: u64 = 1000;

/// Controller samples in one 1 ms communication step at the default ctrl.Ts = 1e-4 s.
const CONTROLLER_SAMPLES_PER_STEP: u64 = 10;

/// The cost unit of docs/model.md §12: instructions counted by callgrind inside `fmi2DoStep`, per
/// controller sample of the closed loop and per 1 ms step of the plant, as two more rows of
/// the benchmark table. Instruction counts, unlike wall time, compare across machines.
///
/// Without valgrind the counts are skipped with a line saying what to install.
fn instruction_counts() -> Result<()> {
    if Command::new("valgrind").arg("--version").output().is_err() {
        eprintln!("SKIP: instruction counts: valgrind is not installed (apt-get install valgrind)");
        return Ok(());
    }
    // The same profiling build as the benchmarks: release code, with symbols for callgrind.
    run(cargo().args(["build", "--profile", "profiling", "--example", "fmu_steps"]))?;
    // N steps minus 0 steps: whatever fmi2DoStep does only once per instance (nothing today,
    // as the 0-step run counts 0) stays out of the per-step figure.
    let per_step = |model: &str| -> Result<f64> {
        let n = do_step_instructions(model, CALLGRIND_STEPS)?;
        let zero = do_step_instructions(model, 0)?;
        Ok(n.saturating_sub(zero) as f64 / CALLGRIND_STEPS as f64)
    };
    let closed_loop = per_step("closed_loop")? / CONTROLLER_SAMPLES_PER_STEP as f64;
    let plant = per_step("plant")?;
    println!("| cost: closed loop S1, noise + KF, Ts 1e-4, step 1 ms (callgrind, inside fmi2DoStep) | {closed_loop:.0} instructions per controller sample (target 5,000) |");
    println!("| cost: plant, step 1 ms, flows changing, rtol 1e-6 (callgrind, inside fmi2DoStep) | {plant:.0} instructions per step (target 7,000) |");
    Ok(())
}

/// Instructions executed inside `fmi2DoStep` (and what it calls) by examples/fmu_steps.rs for
/// `steps` steps of `model`. Collection is off at start and toggled on only while
/// fmi2DoStep runs, so instantiation, initialisation, the driver's fmi2SetReal calls and
/// fmi2FreeInstance do not count. The callgrind file stays in target/callgrind for
/// callgrind_annotate.
fn do_step_instructions(model: &str, steps: u64) -> Result<u64> {
    let dir = root().join("target/callgrind");
    fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let out_file = dir.join(format!("fmu_steps.{model}.{steps}.out"));
    let mut cmd = Command::new("valgrind");
    cmd.args([
        "--tool=callgrind",
        "--collect-atstart=no",
        "--toggle-collect=fmi2DoStep",
    ])
    .arg(format!("--callgrind-out-file={}", out_file.display()))
    .arg(root().join("target/profiling/examples/fmu_steps"))
    .arg(model)
    .arg(steps.to_string());
    stdout_of(&mut cmd)?;
    let text = fs::read_to_string(&out_file).map_err(|e| format!("cannot read {}: {e}", out_file.display()))?;
    // The file's `totals:` line: the collected events, here instructions (Ir) only.
    text.lines()
        .find_map(|l| l.strip_prefix("totals:"))
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| format!("no totals line in {}", out_file.display()))
}

fn readme() -> Result<()> {
    for (path, old, new) in regenerated_documents()? {
        if old != new {
            fs::write(&path, new).map_err(|e| e.to_string())?;
            eprintln!("updated the variable tables in {}", path.display());
        }
    }
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Task::Fmu => build_fmus().map(|fmus| {
            eprintln!("wrote {} FMU(s) to {}", fmus.len(), fmu_dir().display());
        }),
        Task::Test { no_python } => test(no_python),
        Task::Demo => demo(),
        Task::Readme => readme(),
        Task::Animate(args) => animation::animate_command(&args),
        Task::CrossCheck(args) => cross_check::cross_check_command(&args),
        Task::CAbi { official } => c_abi(official.as_deref()),
        Task::Bench { model_exchange: false } => bench(),
        Task::Bench { model_exchange: true } => model_exchange_timings(),
        Task::Linearize(args) => linearize::linearize_command(&root(), &args).map(|_| ()),
        Task::Tune(args) => tune::tune_command(&args),
        Task::Compare(args) => tune::compare_command(&root(), &args),
        Task::Identify(args) => identify::identify_command(&root(), &args).and_then(|files| {
            if args.no_plots {
                Ok(())
            } else {
                plot("plot_identification.py", files)
            }
        }),
        Task::Calibrate(args) => calibrate::calibrate_command(&root(), &args).and_then(|(files, poor_fit)| {
            if !files.is_empty() && !args.no_plots {
                plot("plot_calibration.py", files)?;
            }
            // A poor fit ends in its error after the plots, which show it.
            poor_fit.map_or(Ok(()), Err)
        }),
        Task::Workspace(args) => workspace::workspace_command(&root(), &args).and_then(|files| {
            if args.no_plots {
                Ok(())
            } else {
                plot("plot_workspace.py", files)
            }
        }),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
