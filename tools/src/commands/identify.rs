//! `cargo xtask identify`: a muscle's force law identified from bench data (or a synthetic
//! bench), with FMU start values and the data for the plots.

use super::{
    check_argument, check_count, check_output_directory, create_output_directory, given_or_default, write, Result,
};
use crate::identification::bench::{read_csv, ReadOptions, SyntheticBench};
use crate::identification::fit::{identify, FitOptions, Identification, MAX_DEGREE};
use pneumatic_robot::physics::params::ForceCharacteristic;
use std::fmt::Write as _;
use std::fs;
use std::ops::Bound;
use std::path::{Path, PathBuf};

/// The default bench data and output directory, inside the repository.
pub const DEFAULT_DATA: &str = "data/dmsp10-250_force_map.csv";
pub const DEFAULT_OUT: &str = "results/identification";

#[derive(clap::Args)]
pub struct IdentifyArgs {
    /// Bench data CSV (columns length_m or contraction_m, pressure_gauge_pa or pressure_abs_pa,
    /// force_n); a relative path is taken from the current directory [default:
    /// data/dmsp10-250_force_map.csv in the repository].
    #[arg(long, conflicts_with = "synthetic")]
    pub data: Option<PathBuf>,
    /// Identify from a synthetic bench run (20,000 states over 10 pressures) of the default muscle instead.
    #[arg(long)]
    pub synthetic: bool,
    /// Noise of the synthetic bench (standard deviation, at least 0), N.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true, requires = "synthetic")]
    pub noise: f64,
    /// Seed of the synthetic bench.
    #[arg(long, default_value_t = 1, requires = "synthetic")]
    pub seed: u64,
    /// Nominal muscle length in m, at least every measured length (default: the first length in
    /// the file).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "synthetic")]
    pub nominal_length: Option<f64>,
    /// Degree of f1 (the pressure polynomial), at most 8 (at most 3 for FMU start values).
    #[arg(long, default_value_t = 3)]
    pub degree_f1: usize,
    /// Degree of f2 (the elastic polynomial), at most 8 (at most 3 for FMU start values).
    #[arg(long, default_value_t = 3)]
    pub degree_f2: usize,
    /// RLS forgetting factor in (0, 1].
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub forgetting: f64,
    /// Output directory; a relative path is taken from the current directory [default:
    /// results/identification in the repository].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Do not draw the plots (no Python needed).
    #[arg(long)]
    pub no_plots: bool,
}

impl IdentifyArgs {
    /// The bench data file the command reads.
    pub fn data_file(&self, root: &Path) -> PathBuf {
        given_or_default(root, self.data.as_deref(), DEFAULT_DATA)
    }

    /// The directory the command writes to.
    pub fn output_directory(&self, root: &Path) -> PathBuf {
        given_or_default(root, self.out.as_deref(), DEFAULT_OUT)
    }
}

/// Checks every argument before any work (the data file's rows are checked as it is read).
fn check(args: &IdentifyArgs, out: &Path) -> Result<()> {
    check_argument("--noise", args.noise, "N", 0.0.., "a standard deviation")?;
    if let Some(l0) = args.nominal_length {
        check_argument(
            "--nominal-length",
            l0,
            "m",
            (Bound::Excluded(0.0), Bound::Unbounded),
            "",
        )?;
    }
    // The FMUs' start values take at most cubics; higher degrees still fit and print.
    check_count("--degree-f1", args.degree_f1 as u64, 0, MAX_DEGREE as u64, "")?;
    check_count("--degree-f2", args.degree_f2 as u64, 0, MAX_DEGREE as u64, "")?;
    check_argument(
        "--forgetting",
        args.forgetting,
        "",
        (Bound::Excluded(0.0), Bound::Included(1.0)),
        "1 weighs all points equally",
    )?;
    check_output_directory(out)
}

/// FMU start values for an identified force law, keyed by parameter name, for both the plant
/// and the controller's model (a new muscle changes both).
pub fn start_values_json(id: &Identification) -> Result<String> {
    if id.pressure_coefficients.len() > 4 || id.offset_coefficients.len() > 4 {
        return Err(
            "the FMUs take cubic force polynomials: identify with --degree-f1 and --degree-f2 of at most 3".into(),
        );
    }
    let mut map = serde_json::Map::new();
    for prefix in ["plant.", "ctrl.model."] {
        for k in 0..4 {
            let a = id.pressure_coefficients.get(k).copied().unwrap_or(0.0);
            let b = id.offset_coefficients.get(k).copied().unwrap_or(0.0);
            map.insert(format!("{prefix}muscle.a{k}"), serde_json::json!(a));
            map.insert(format!("{prefix}muscle.b{k}"), serde_json::json!(b));
        }
    }
    serde_json::to_string_pretty(&serde_json::Value::Object(map)).map_err(|e| e.to_string())
}

/// Appends `values` to `csv` as one row.
fn csv_row(csv: &mut String, values: &[f64]) {
    let cells: Vec<String> = values.iter().map(f64::to_string).collect();
    let _ = writeln!(csv, "{}", cells.join(","));
}

/// Runs the command: checks the arguments, reads (or generates) the bench data, fits the force
/// law, prints it and writes the start values and the plots' data; returns the files written.
pub fn identify_command(root: &Path, args: &IdentifyArgs) -> Result<Vec<PathBuf>> {
    let out = args.output_directory(root);
    check(args, &out)?;
    let (points, source) = if args.synthetic {
        let truth = ForceCharacteristic::default();
        let bench = SyntheticBench {
            noise_sigma: args.noise,
            seed: args.seed,
            ..Default::default()
        };
        let points = bench.generate(|dl, p, _| Some(truth.force(dl, truth.p_atm + p)).filter(|f| *f > 0.0));
        (
            points,
            format!("synthetic bench run (noise {} N, seed {})", args.noise, args.seed),
        )
    } else {
        let path = args.data_file(root);
        let text = fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let options = ReadOptions {
            nominal_length: args.nominal_length,
            ..Default::default()
        };
        let data = read_csv(&text, &options).map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!(
            "read {} rows with a force from {} ({} without a measured force skipped)",
            data.points.len(),
            path.display(),
            data.skipped_unmeasured
        );
        (data.points, path.display().to_string())
    };
    let options = FitOptions {
        pressure_degree: args.degree_f1,
        offset_degree: args.degree_f2,
        forgetting: args.forgetting,
        ..Default::default()
    };
    let id = identify(&points, options).map_err(|e| e.to_string())?;
    println!("force law F = f1(dl)(p - p_atm) - f2(dl) identified from {source}:");
    for (k, a) in id.pressure_coefficients.iter().enumerate() {
        println!("  a{k} = {a:+.6e}");
    }
    for (k, b) in id.offset_coefficients.iter().enumerate() {
        println!("  b{k} = {b:+.6e}");
    }
    println!(
        "  residual RMS {:.3} N, max {:.3} N, {} points used",
        id.residual_rms, id.residual_max, id.points_used
    );
    create_output_directory(&out)?;
    let mut written = Vec::new();
    match start_values_json(&id) {
        Ok(json) => {
            let path = out.join("start_values.json");
            write(&path, &json)?;
            written.push(path);
        }
        Err(e) => eprintln!("no start_values.json: {e}"),
    }
    let mut csv = String::from("contraction_m,pressure_gauge_pa,force_measured_n,force_fitted_n\n");
    for p in &points {
        let fitted = id.predict(p.contraction, p.gauge_pressure);
        csv_row(&mut csv, &[p.contraction, p.gauge_pressure, p.value, fitted]);
    }
    let points_path = out.join("fit_points.csv");
    write(&points_path, &csv)?;
    written.push(points_path);
    let dl_max = points.iter().map(|p| p.contraction).fold(0.0, f64::max);
    let p_max = points.iter().map(|p| p.gauge_pressure).fold(0.0, f64::max);
    let mut surface = String::from("contraction_m,pressure_gauge_pa,force_fitted_n\n");
    for a in 0..=40 {
        for b in 0..=40 {
            let (dl, p) = (dl_max * a as f64 / 40.0, p_max * b as f64 / 40.0);
            csv_row(&mut surface, &[dl, p, id.predict(dl, p)]);
        }
    }
    let surface_path = out.join("fit_surface.csv");
    write(&surface_path, &surface)?;
    written.push(surface_path);
    Ok(written)
}
