//! `cargo xtask cross-check`: the exporter's folders of the FMI cross-check rules, one per FMU,
//! FMI version and interface,
//! `target/cross-check/fmus/{2.0,3.0}/{cs,me}/{linux64|x86_64-linux}/PneumaticRobot/<version>/<Model>/`
//! with `<Model>.fmu`, the reference result `<Model>_ref.csv` of a defined run, its inputs
//! `<Model>_in.csv` (plant and controller), `<Model>_ref.opt` (start, stop, step, relative
//! tolerance) and a `ReadMe.md` saying what the run is.
//!
//! The reference results are computed natively by the models the FMUs run (the `FmuModel`
//! of each, stepped as an importer steps a co-simulation FMU: inputs interpolated linearly at
//! each communication point and held over the step), not by an importer. Every run uses the
//! FMU's default parameters, as the rules want: an importer sets only the inputs. The sensors
//! are then sampled (every 1e-4 s, with seeded noise and a 1e-4 s delay) and the controller
//! samples every 1e-4 s: a Model Exchange importer meets these as time events, which it
//! resolves exactly, and integrates the continuous plant with its own solver in between.
//!
//! CSV columns: FMI 2.0 scalar names (`phi[1]`); for FMI 3.0 the array variables' names, the
//! elements separated by spaces in one cell, as fmpy's `write_csv` writes arrays (the FMI 3.0
//! cross-check has no rule of its own for arrays).

use super::{fmu_dir, root, Result};
use pneumatic_robot::declaration::variables::{ModelDeclaration, ValueReference, Values};
use pneumatic_robot::fmi::model::{FmuModel, NoLog};
use pneumatic_robot::fmi::xml::FMU_VERSION;
use pneumatic_robot::fmi3::variables::Fmi3View;
use pneumatic_robot::models::{for_each_model, ModelVisitor};
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// The exporting tool's name in the folder names.
const TOOL: &str = "PneumaticRobot";

/// Communication step of every run, s (the plant's and closed loop's default step size).
const STEP: f64 = 1e-3;

/// Stop time of every run, s (the input tables span it).
const STOP_TIME: f64 = 1.0;

/// Relative tolerance given to the importer's solver (`_ref.opt`): tight enough that an ME
/// importer's own integration error stays far inside the validation band.
const REL_TOL: f64 = 1e-6;

/// An input table: times and, per input (FMI 3 array name), its elements over time.
#[derive(Clone, Debug)]
pub struct Inputs {
    pub time: Vec<f64>,
    pub signals: Vec<(&'static str, Vec<Vec<f64>>)>,
}

impl Inputs {
    /// Element values of every input at `t`, linear between the rows (held beyond the ends).
    fn at(&self, t: f64) -> Vec<Vec<f64>> {
        let k = self.time.partition_point(|&x| x <= t);
        self.signals
            .iter()
            .map(|(_, rows)| {
                if k == 0 {
                    return rows[0].clone();
                }
                if k >= self.time.len() {
                    return rows[rows.len() - 1].clone();
                }
                let (t0, t1) = (self.time[k - 1], self.time[k]);
                let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
                rows[k - 1].iter().zip(&rows[k]).map(|(a, b)| a + w * (b - a)).collect()
            })
            .collect()
    }
}

/// One defined run of one model.
pub struct Run {
    pub model: &'static str,
    pub description: &'static str,
    /// Recorded outputs (FMI 3 names; FMI 2 columns are their elements' scalar names).
    pub outputs: &'static [&'static str],
    pub inputs: Option<Inputs>,
}

/// A recorded result: times and per output its elements over time.
pub struct Table {
    pub time: Vec<f64>,
    pub columns: Vec<(&'static str, Vec<Vec<f64>>)>,
}

/// The scalar value references of an FMI 3 variable name of `decl`.
fn elements(decl: &ModelDeclaration, name: &str) -> Result<Vec<ValueReference>> {
    Fmi3View::new(decl)
        .by_name(name)
        .map(|a| a.elements.clone())
        .ok_or_else(|| format!("{}: no variable {name}", decl.info.model_identifier))
}

/// Steps model `M` as a co-simulation importer does and records `outputs`.
fn simulate<M: FmuModel>(run: &Run, outputs: &[&'static str]) -> Result<Table> {
    let decl = M::declaration();
    let id = decl.info.model_identifier;
    let mut values = Values::from_declaration(decl);
    let output_refs: Vec<Vec<ValueReference>> = outputs.iter().map(|o| elements(decl, o)).collect::<Result<_>>()?;
    let input_refs: Vec<Vec<ValueReference>> = match &run.inputs {
        Some(i) => i
            .signals
            .iter()
            .map(|(n, _)| elements(decl, n))
            .collect::<Result<_>>()?,
        None => Vec::new(),
    };
    let apply = |values: &mut Values, t: f64| {
        if let Some(inputs) = &run.inputs {
            for (refs, v) in input_refs.iter().zip(inputs.at(t)) {
                for (&vr, x) in refs.iter().zip(v) {
                    values.set_real(vr, x);
                }
            }
        }
    };
    apply(&mut values, 0.0);
    let mut log = NoLog;
    let mut model = M::initialize(&mut values, 0.0, &mut log).map_err(|e| format!("{id}: {e}"))?;
    let steps = (STOP_TIME / STEP).round() as usize;
    let mut table = Table {
        time: Vec::with_capacity(steps + 1),
        columns: outputs.iter().map(|&o| (o, Vec::with_capacity(steps + 1))).collect(),
    };
    let record = |values: &Values, t: f64, table: &mut Table| {
        table.time.push(t);
        for ((_, column), refs) in table.columns.iter_mut().zip(&output_refs) {
            column.push(refs.iter().map(|&vr| values.real(vr)).collect());
        }
    };
    record(&values, 0.0, &mut table);
    for k in 0..steps {
        let t = k as f64 * STEP;
        apply(&mut values, t);
        model.inputs_changed(&mut values);
        model
            .do_step(&mut values, t, STEP, &mut log)
            .map_err(|e| format!("{id} at t = {t}: {e}"))?;
        record(&values, (k + 1) as f64 * STEP, &mut table);
    }
    Ok(table)
}

/// [`simulate`] for the model named `run.model`.
pub fn reference(run: &Run, outputs: &[&'static str]) -> Result<Table> {
    struct Find<'a> {
        run: &'a Run,
        outputs: &'a [&'static str],
        result: Option<Result<Table>>,
    }
    impl ModelVisitor for Find<'_> {
        fn visit<M: FmuModel>(&mut self) {
            if self.result.is_none() && M::declaration().info.model_identifier == self.run.model {
                self.result = Some(simulate::<M>(self.run, self.outputs));
            }
        }
    }
    let mut find = Find {
        run,
        outputs,
        result: None,
    };
    for_each_model(&mut find);
    find.result.unwrap_or_else(|| Err(format!("no model {}", run.model)))
}

/// The plant's valve commands, kg/s at the given times: rest, then each muscle filled and
/// vented in turn (within a fifth of the valve limit 0.0147 kg/s), then rest. Linear between.
fn plant_inputs() -> Inputs {
    let time = vec![0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0];
    let mdot = [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [2.5e-3, -1.5e-3, 0.0],
        [2.5e-3, 1.0e-3, -2.0e-3],
        [-2.0e-3, 1.0e-3, 2.0e-3],
        [0.0, -1.0e-3, 0.0],
        [0.0, 0.0, 0.0],
    ];
    Inputs {
        time,
        signals: vec![("mdot", mdot.iter().map(|r| r.to_vec()).collect())],
    }
}

/// The controller's measured pressures p_meas, Pa: about the equilibrium start's 4.45 bar
/// (absolute), each muscle swinging by 0.3 bar at 1 Hz a third of a period after the one
/// before, every 10 ms (linear between). The potentiometer inputs stay at their start value 0
/// (the plate level): fmpy's input table cannot mix FMI 3 arrays and scalars, and the same run
/// serves FMI 2 and FMI 3.
fn controller_inputs() -> Inputs {
    let time: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let p_meas = time
        .iter()
        .map(|t| {
            (0..3)
                .map(|i| {
                    let phase = 2.0 * std::f64::consts::PI * (t + i as f64 / 3.0);
                    4.45e5 + 0.3e5 * phase.sin()
                })
                .collect()
        })
        .collect();
    Inputs {
        time,
        signals: vec![("p_meas", p_meas)],
    }
}

/// The runs, one per model.
pub fn runs() -> Result<Vec<Run>> {
    let closed_loop = Run {
        model: "PneumaticRobot",
        description: "The closed loop at its defaults for 1 s: the sine reference phi1_d = 0.2 sin(2 pi t), phi2_d = 0.15 cos(2 pi t) (scenario S1), sensor noise (seed 1) and delay on. No inputs.",
        outputs: &["phi", "p", "mdot", "dX10", "dX11"],
        inputs: None,
    };
    let controller = Run {
        model: "PneumaticRobotController",
        description: "The controller at its defaults (sine reference of scenario S1) for 1 s, open loop: the measured pressures p_meas of <Model>_in.csv swing by 0.3 bar about 4.45 bar at 1 Hz, a third of a period apart; the potentiometer inputs stay at their start value 0 (the plate held level). With the plate held while the reference moves, the valve commands switch between the valve limits of +-14.7 g/s and the Kalman filter's friction estimate winds up to about 1.6 N.m.",
        outputs: &["mdot", "phi_IK", "phi_est", "phi_des", "tau_f_est"],
        inputs: Some(controller_inputs()),
    };
    let plant = Run {
        model: "PneumaticRobotPlant",
        description: "The plant at its defaults (equilibrium start at phi = 0, sensor noise and delay on) for 1 s, driven open loop by the valve commands mdot of <Model>_in.csv: at rest until 0.1 s, then each muscle filled and vented in turn (piecewise linear, at most 2.5 g/s), at rest again at 1 s. The plate swings to phi1 = -0.357 rad, into the end stop at 0.35 rad, and muscle 1 reaches the supply pressure of 8 bar: an ME importer meets these switches as state events (the FMU's event indicators).",
        outputs: &["phi", "omega", "p", "dX10", "dX11"],
        inputs: Some(plant_inputs()),
    };
    Ok(vec![plant, controller, closed_loop])
}

/// A number as the CSVs write it: the shortest text that reads back to the same value,
/// in exponent form when that is shorter.
fn number(x: f64) -> String {
    let plain = format!("{x}");
    let exponent = format!("{x:e}");
    if exponent.len() < plain.len() {
        exponent
    } else {
        plain
    }
}

/// The CSV of a table: FMI 2 scalar columns, or FMI 3 array cells.
fn csv(decl: &ModelDeclaration, time: &[f64], columns: &[(&'static str, Vec<Vec<f64>>)], fmi3: bool) -> Result<String> {
    let mut header = vec!["\"time\"".to_string()];
    for (name, _) in columns {
        if fmi3 {
            header.push(format!("\"{name}\""));
        } else {
            for vr in elements(decl, name)? {
                header.push(format!("\"{}\"", decl.variables[vr as usize].name));
            }
        }
    }
    let mut out = header.join(",") + "\n";
    for (k, t) in time.iter().enumerate() {
        let mut cells = vec![number(*t)];
        for (_, column) in columns {
            let row = &column[k];
            if fmi3 {
                cells.push(row.iter().map(|&x| number(x)).collect::<Vec<_>>().join(" "));
            } else {
                cells.extend(row.iter().map(|&x| number(x)));
            }
        }
        let _ = writeln!(out, "{}", cells.join(","));
    }
    Ok(out)
}

fn declaration(id: &str) -> Result<&'static ModelDeclaration> {
    pneumatic_robot::models::all_declarations()
        .into_iter()
        .find(|d| d.info.model_identifier == id)
        .ok_or_else(|| format!("no model {id}"))
}

fn write(path: &Path, text: impl AsRef<[u8]>) -> Result<()> {
    fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

#[derive(clap::Args)]
pub struct CrossCheckArgs {
    /// Check your importer's result against one cross-check folder instead of writing the
    /// folders: FOLDER (holds `<Model>_ref.csv` and `<Model>_ref.opt`) and RESULT.csv (a time
    /// column and the reference's variables; FMI 3 arrays as fmpy writes them, in one cell, or
    /// flattened as `phi[1]`, `phi_1` or `phi.1`). fmpy's validate_result decides; exit status 1
    /// when the result fails.
    #[arg(long, num_args = 2, value_names = ["FOLDER", "RESULT.csv"])]
    pub validate: Option<Vec<PathBuf>>,
}

/// The script that runs fmpy's validator on a folder and a result.
const VALIDATE_SCRIPT: &str = "examples/cross_check_validate.py";

/// `cargo xtask cross-check`: writes every folder under `target/cross-check/fmus` (the FMUs
/// built first), or with `--validate` checks a result against one folder.
pub fn cross_check_command(args: &CrossCheckArgs) -> Result<()> {
    match args.validate.as_deref() {
        Some([folder, result]) => validate(folder, result),
        Some(other) => Err(format!("--validate takes FOLDER RESULT.csv, got {} paths", other.len())),
        None => {
            super::build_fmus()?;
            write_folders().map(|_| ())
        }
    }
}

/// fmpy's `validate_result` of `result` against the reference of `folder`, run by
/// [`VALIDATE_SCRIPT`] in the project's Python environment. The validator is fmpy's own (the
/// one the cross-check rules name), not a re-implementation; the script only reads FMI 3
/// array cells and flattened names into the one-number columns it takes.
fn validate(folder: &Path, result: &Path) -> Result<()> {
    // Relative paths are the user's, from the directory the command was run in.
    if !folder.is_dir() {
        return Err(format!(
            "--validate FOLDER {}: no such directory (a folder of target/cross-check/fmus, written by `cargo xtask cross-check`)",
            folder.display()
        ));
    }
    if !result.is_file() {
        return Err(format!("--validate RESULT.csv {}: no such file", result.display()));
    }
    let python = super::python_venv()?;
    let status = std::process::Command::new(python)
        .arg(root().join(VALIDATE_SCRIPT))
        .arg(folder)
        .arg(result)
        .status()
        .map_err(|e| format!("cannot run {VALIDATE_SCRIPT}: {e}"))?;
    match status.code() {
        Some(0) => Ok(()),
        Some(1) => Err(format!(
            "{} does not pass the cross-check of {}",
            result.display(),
            folder.display()
        )),
        _ => Err(format!(
            "{VALIDATE_SCRIPT} could not check {} ({status})",
            result.display()
        )),
    }
}

/// The folders of [`cross_check_command`] from the FMUs already packed.
pub fn write_folders() -> Result<Vec<PathBuf>> {
    let base = root().join("target/cross-check/fmus");
    if base.exists() {
        fs::remove_dir_all(&base).map_err(|e| format!("cannot clear {}: {e}", base.display()))?;
    }
    let mut folders = Vec::new();
    for run in runs()? {
        let decl = declaration(run.model)?;
        let table = reference(&run, run.outputs)?;
        for (version, platform, fmu) in [
            ("2.0", "linux64", fmu_dir().join(format!("{}.fmu", run.model))),
            (
                "3.0",
                "x86_64-linux",
                fmu_dir().join("fmi3").join(format!("{}.fmu", run.model)),
            ),
        ] {
            let fmi3 = version == "3.0";
            for interface in ["cs", "me"] {
                let dir = base
                    .join(version)
                    .join(interface)
                    .join(platform)
                    .join(TOOL)
                    .join(FMU_VERSION)
                    .join(run.model);
                fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
                fs::copy(&fmu, dir.join(format!("{}.fmu", run.model)))
                    .map_err(|e| format!("cannot copy {}: {e}", fmu.display()))?;
                write(
                    &dir.join(format!("{}_ref.csv", run.model)),
                    csv(decl, &table.time, &table.columns, fmi3)?,
                )?;
                if let Some(inputs) = &run.inputs {
                    write(
                        &dir.join(format!("{}_in.csv", run.model)),
                        csv(decl, &inputs.time, &inputs.signals, fmi3)?,
                    )?;
                }
                write(
                    &dir.join(format!("{}_ref.opt", run.model)),
                    format!("StartTime,0.0\nStopTime,{STOP_TIME}\nStepSize,{STEP}\nRelTol,{REL_TOL:e}\n"),
                )?;
                write(&dir.join("ReadMe.md"), readme(&run, version, interface, fmi3))?;
                eprintln!("wrote {}", dir.display());
                folders.push(dir);
            }
        }
    }
    eprintln!("wrote {} cross-check folders under {}", folders.len(), base.display());
    Ok(folders)
}

fn readme(run: &Run, version: &str, interface: &str, fmi3: bool) -> String {
    let kind = if interface == "cs" {
        "Co-Simulation"
    } else {
        "Model Exchange"
    };
    let columns = if fmi3 {
        "FMI 3.0 variable names; an array's elements are separated by spaces in one cell, as fmpy's `write_csv` writes arrays"
    } else {
        "FMI 2.0 scalar variable names"
    };
    let inputs = if run.inputs.is_some() {
        format!(
            "Inputs: `{0}_in.csv` (interpolate linearly between its rows).",
            run.model
        )
    } else {
        "Inputs: none.".to_string()
    };
    let how = if interface == "cs" {
        format!("Co-simulate with a communication step of {STEP} s.")
    } else {
        format!(
            "Integrate with your own solver at relative tolerance {REL_TOL:e} and output interval {STEP} s. \
             The sampled parts (the sensors, and the controller where there is one, every 1e-4 s) are time \
             events the FMU announces: stop at each."
        )
    };
    format!(
        "# {model} — FMI {version} {kind}\n\n{description}\n\n\
         Every parameter at its start value. {inputs} {how}\n\n\
         `{model}_ref.csv` is the reference result: the model the FMU runs, stepped natively by the exporter at \
         {STEP} s (inputs interpolated at each communication point and held over the step). Columns: {columns}.\n\n\
         `{model}_ref.opt`: start time, stop time, step size, relative tolerance. A result passes when fewer than \
         10 % of its samples leave the band around the reference that `fmpy.cross_check.validate_result` \
         draws (10 % of each signal's range, 21 of 1000 samples wide). Check yours from the repository with \
         `cargo xtask cross-check --validate <this folder> RESULT.csv` (FMI 3 arrays in one cell as fmpy \
         writes them, or flattened as `phi[1]`, `phi_1` or `phi.1`).\n\n\
         Made by `cargo xtask cross-check` ({TOOL} {FMU_VERSION}).\n",
        model = run.model,
        description = run.description.replace("<Model>", run.model),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_are_linear_between_rows_and_held_beyond() {
        let inputs = plant_inputs();
        assert_eq!(inputs.at(-1.0)[0], vec![0.0, 0.0, 0.0]);
        let mid = inputs.at(0.2)[0].clone();
        assert!(
            (mid[0] - 1.25e-3).abs() < 1e-12 && (mid[1] + 0.75e-3).abs() < 1e-12,
            "{mid:?}"
        );
        assert_eq!(inputs.at(5.0)[0], vec![0.0, 0.0, 0.0]);
    }

    #[test]
    fn csv_columns_are_fmi2_scalars_or_fmi3_arrays() {
        let decl = declaration("PneumaticRobotPlant").unwrap();
        let columns = vec![("mdot", vec![vec![1.0, 2.0, 3.5]])];
        let fmi2 = csv(decl, &[0.5], &columns, false).unwrap();
        assert_eq!(fmi2, "\"time\",\"mdot[1]\",\"mdot[2]\",\"mdot[3]\"\n0.5,1,2,3.5\n");
        let fmi3 = csv(decl, &[0.5], &columns, true).unwrap();
        assert_eq!(fmi3, "\"time\",\"mdot\"\n0.5,1 2 3.5\n");
        assert_eq!(number(2.5e-7), "2.5e-7");
        assert_eq!(number(-0.00125), "-0.00125");
    }
}
