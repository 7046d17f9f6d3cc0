//! `cargo xtask calibrate`: the plant's parameters from a recording of a run (output-error
//! identification, docs/calibration.md), the excitation run to record (`--experiment`), and
//! the recovery and controller tables of the guide (`--study`).

use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot_tools::calibration::columns::ColumnMap;
use pneumatic_robot_tools::calibration::experiment::{excitation_start_values, FlowExcitation, RECOMMENDED_DURATION};
use pneumatic_robot_tools::calibration::recording::Recording;
use pneumatic_robot_tools::calibration::study::{
    controller_study, controller_table, recover, recovery_summary, recovery_table, study_plants, STUDY_DURATION,
};
use pneumatic_robot_tools::calibration::{
    calibrate, poor_fits, report, CalibrationOptions, FlowTiming, Group, POOR_FIT_ADVICE,
};
use pneumatic_robot_tools::commands::{check_output_directory, given_or_default};
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// Recording CSV (a relative path is taken from the current directory): time, dX10_meas and dX11_meas (or `phi[1]`, `phi[2]`), `p_meas[1..3]`, and `mdot[1..3]` if recorded
    /// (a result CSV of the plant or closed-loop FMU written by fmpy is one; other names and units: --column, --time, --gauge).
    pub recording: Option<PathBuf>,
    /// Groups to fit, comma-separated: inertia, friction, volume, valve, muscle (default: every
    /// group but muscle that the recording excites).
    #[arg(long)]
    pub fit: Option<String>,
    /// FMU start values (JSON of "plant.NAME": value) to start from instead of the defaults,
    /// e.g. the start_values.json of `cargo xtask identify`; plant.sensor.Ts and
    /// plant.sensor.delay set the recording's sensor timing.
    #[arg(long)]
    pub start_values: Option<PathBuf>,
    /// The recording's flow in row k acts from row k to row k+1 (a controller log writing each
    /// command with its measurement); default: it acted up to row k, as in fmpy's result CSV.
    #[arg(long)]
    pub flows_lead: bool,
    /// A log's own column for a quantity of the recording, with its unit:
    /// `QUANTITY=COLUMN[:UNIT]`, e.g. `dX10_meas=pot_x:mm`, `phi[1]=angle_a:deg`, `p_meas[1]=P1:bar`
    /// (or bar_gauge, kPa, Pa_gauge...), `mdot[1]=flow1:g/s`; repeat per column.
    #[arg(long = "column", value_name = "QUANTITY=COLUMN[:UNIT]")]
    pub columns: Vec<String>,
    /// The log's time column and unit: `COLUMN[:UNIT]` (s or ms), e.g. `t:ms`.
    #[arg(long, value_name = "COLUMN[:UNIT]")]
    pub time: Option<String>,
    /// Every pressure column holds gauge pressures (the atmosphere, plant.p_atm, is added).
    #[arg(long)]
    pub gauge: bool,
    /// Output directory; a relative path is taken from the current directory [default:
    /// results/calibration in the repository].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the excitation run to record instead, into OUT/experiment/ (closed-loop
    /// multi-sine start values and open-loop flows for the plant FMU); takes no recording.
    #[arg(long)]
    pub experiment: bool,
    /// Regenerate the recovery and controller tables of docs/calibration.md and the summary in
    /// README.md (the study's files into OUT/study.md); takes no recording.
    #[arg(long)]
    pub study: bool,
    /// Do not draw the plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Write start_values.json even when the calibrated simulation does not reproduce the
    /// recording (a residual above twice the noise, or worse than at the start values on some
    /// signal); the report and the JSON (key "calibration.poor_fit") say so.
    #[arg(long)]
    pub accept_poor_fit: bool,
}

type Result<T> = std::result::Result<T, String>;

fn write(path: &Path, text: &str) -> Result<()> {
    fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The files a calibration wrote (for the plots), and the poor-fit error to end with once the
/// plots are drawn (they show why).
pub type Written = (Vec<PathBuf>, Option<String>);

/// The default output directory, inside the repository.
pub const DEFAULT_OUT: &str = "results/calibration";

/// The command; returns the files written (for the plots) when a recording was calibrated.
pub fn calibrate_command(root: &Path, args: &CalibrateArgs) -> Result<Written> {
    let out = given_or_default(root, args.out.as_deref(), DEFAULT_OUT);
    check_output_directory(&out)?;
    // --experiment and --study take no recording: one given with them would be silently
    // ignored, so it is an error, before anything is written.
    if args.experiment || args.study {
        let task = if args.experiment { "--experiment" } else { "--study" };
        if let Some(recording) = &args.recording {
            return Err(format!(
                "{task} takes no recording, and {} was given: run `cargo xtask calibrate {task}` alone, or `cargo xtask calibrate {}` to calibrate",
                recording.display(),
                recording.display()
            ));
        }
        if args.experiment && args.study {
            return Err("--experiment and --study are two tasks: give one".into());
        }
    }
    if args.experiment {
        return experiment(&out.join("experiment")).map(|_| (Vec::new(), None));
    }
    if args.study {
        return study(root, &out).map(|_| (Vec::new(), None));
    }
    // Relative paths are the user's, from the current directory (docs/tools.md).
    let path = args
        .recording
        .as_ref()
        .ok_or("give a recording (CSV), or --experiment, or --study")?;
    // The mapping is checked before anything is read.
    let mut map = ColumnMap {
        gauge: args.gauge,
        ..ColumnMap::default()
    };
    for column in &args.columns {
        map.add_column(column)?;
    }
    if let Some(time) = &args.time {
        map.add_time(time)?;
    }
    let mut start = PlantParameters::default();
    let mut sensors = SensorParameters::default();
    if let Some(json_path) = &args.start_values {
        let text = fs::read_to_string(json_path).map_err(|e| format!("cannot read {}: {e}", json_path.display()))?;
        let json: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: not JSON: {e}", json_path.display()))?;
        let n = report::apply_start_values(&json, &mut start, &mut sensors)
            .map_err(|e| format!("{}: {e}", json_path.display()))?;
        eprintln!("{n} start values from {}", json_path.display());
    }
    let text = fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let (rec, read) = Recording::from_csv_mapped(&text, &start.geometry, &map, start.force.p_atm)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let mut columns_read = format!(
        "read {} rows over {:.3} s from {}:\n",
        rec.len(),
        rec.duration(),
        path.display()
    );
    for line in &read.lines {
        let _ = writeln!(columns_read, "  {line}");
    }
    print!("{columns_read}");
    let options = CalibrationOptions {
        groups: args.fit.as_deref().map(Group::parse_list).transpose()?,
        flow_timing: if args.flows_lead {
            FlowTiming::ActsAfter
        } else {
            FlowTiming::ActedBefore
        },
        start,
        sensors,
        verbose: true,
        ..CalibrationOptions::default()
    };
    let cal = calibrate(&rec, &options).map_err(|e| e.to_string())?;
    let poor = poor_fits(&cal);
    let mut report_text = report::text(&cal);
    if !poor.is_empty() && args.accept_poor_fit {
        report_text += "\n--accept-poor-fit: start_values.json written all the same, marked \"calibration.poor_fit\" (an FMU refuses that key: remove it to use the values).\n";
    }
    print!("{report_text}");
    let summary = columns_read + &report_text;
    fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut written = Vec::new();
    // The report and the traces are written either way: they are what shows why a fit is poor.
    let mut files = vec![
        ("parameters.csv", report::parameters_csv(&cal)),
        ("traces.csv", report::traces_csv(&rec, &cal.before, &cal.after)),
        ("report.md", summary),
    ];
    if poor.is_empty() || args.accept_poor_fit {
        let json = serde_json::to_string_pretty(&report::start_values(&cal)).map_err(|e| e.to_string())?;
        files.insert(0, ("start_values.json", json));
    }
    for (name, content) in files {
        let file = out.join(name);
        write(&file, &content)?;
        written.push(file);
    }
    eprintln!("wrote {}", out.display());
    if !poor.is_empty() && !args.accept_poor_fit {
        let stale = out.join("start_values.json");
        let error = Some(format!(
            "poor fit, so no start_values.json was written{}: the calibrated simulation does not reproduce the recording:\n  {}\n{POOR_FIT_ADVICE}\n(the report, the parameters and the traces are in {})",
            if stale.exists() {
                format!(" (the {} there is from an earlier run)", stale.display())
            } else {
                String::new()
            },
            poor.join("\n  "),
            out.display()
        ));
        return Ok((written, error));
    }
    Ok((written, None))
}

fn experiment(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let json = serde_json::to_string_pretty(&excitation_start_values()).map_err(|e| e.to_string())?;
    write(&dir.join("closed_loop_start_values.json"), &json)?;
    let step = 1e-3;
    let rows = (RECOMMENDED_DURATION / step).round() as usize + 1;
    let flows = FlowExcitation::default().flows(&PlantParameters::default(), step, rows);
    let mut csv = String::from("time,mdot[1],mdot[2],mdot[3]\n");
    for (k, m) in flows.iter().enumerate() {
        let _ = writeln!(csv, "{},{:e},{:e},{:e}", k as f64 * step, m[0], m[1], m[2]);
    }
    write(&dir.join("open_loop_flows.csv"), &csv)?;
    println!(
        "wrote {}:\n  closed_loop_start_values.json: ctrl.traj.mode = 2 (multi-sine, 0.4 to 2.9 Hz, at most 0.19 rad) for the closed-loop FMU or the robot's controller\n  open_loop_flows.csv: mdot[1..3] for the plant FMU, 1 ms rows, sines, a slow common pressure swing and valve-saturating pulses\n\
         Record at least {RECOMMENDED_DURATION} s (eight periods of the closed-loop run's slowest sine) at every controller sample (0.1 ms) or at 1 ms, starting at rest: time, dX10_meas, dX11_meas, p_meas[1..3] and the commanded mdot[1..3]; then `cargo xtask calibrate RECORDING.csv`.\n\
         The valve group needs the flow limit to act: the closed-loop run rarely saturates, the open-loop pulses do.",
        dir.display()
    );
    Ok(())
}

/// Markers around the generated tables in docs/calibration.md.
const BEGIN: &str = "<!-- calibration-study: generated by `cargo xtask calibrate --study` -->";
const END: &str = "<!-- end of calibration-study -->";

fn study(root: &Path, out: &Path) -> Result<()> {
    eprintln!(
        "recovery study: {} plants, {STUDY_DURATION} s recordings",
        study_plants().len()
    );
    let mut results = Vec::new();
    for plant in study_plants() {
        let r = recover(&plant, STUDY_DURATION)?;
        eprintln!(
            "  {}: {}, passes: {}",
            plant.name,
            r.calibration
                .as_ref()
                .map_or("refused".to_string(), |c| format!("{:.1} s", c.seconds)),
            r.passes()
        );
        results.push(r);
    }
    let recovery = recovery_table(&results);
    let summary = recovery_summary(&results);
    eprintln!("controller study");
    let controller = controller_study(STUDY_DURATION)?;
    let controller_text = controller_table(&controller);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let tables = format!(
        "{BEGIN}\n\nRecovery (recordings of {STUDY_DURATION} s, sensor noise on, calibrated from the defaults; error against the truth, s.e. the standard error from the Jacobian; time on {cores} cores):\n\n{recovery}\nThe controller (plant moved {}; its closed-loop multi-sine of {STUDY_DURATION} s recorded with ctrl.model at the defaults, calibrated in {:.1} s):\n\n{controller_text}\n{END}",
        controller_study_plant_name(),
        controller.calibration.seconds
    );
    println!("{tables}");
    fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    write(&out.join("study.md"), &tables)?;
    replace_between(&root.join("docs/calibration.md"), BEGIN, END, &tables)?;
    let readme = format!("{README_BEGIN}\n{summary}{README_END}");
    replace_between(&root.join("README.md"), README_BEGIN, README_END, &readme)
}

/// Markers around the summary in README.md.
const README_BEGIN: &str = "<!-- calibration-summary: generated by `cargo xtask calibrate --study` -->";
const README_END: &str = "<!-- end of calibration-summary -->";

/// Replaces the text from `begin` to `end` (both included) in `path` by `new`.
fn replace_between(path: &Path, begin: &str, end: &str, new: &str) -> Result<()> {
    let text = fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let (Some(a), Some(b)) = (text.find(begin), text.find(end)) else {
        return Err(format!("{} has no markers {begin} … {end}", path.display()));
    };
    let updated = format!("{}{new}{}", &text[..a], &text[b + end.len()..]);
    write(path, &updated)?;
    eprintln!("updated the generated tables in {}", path.display());
    Ok(())
}

fn controller_study_plant_name() -> &'static str {
    pneumatic_robot_tools::calibration::study::controller_study_plant().name
}
