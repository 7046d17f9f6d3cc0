//! `cargo xtask workspace`: the angles the plate can be held at rest, as CSV maps per mean
//! muscle force.

use super::{check_argument, check_output_directory, create_output_directory, given_or_default, write, Result};
use crate::workspace::{axis_ranges, map, WorkspaceLimits};
use pneumatic_robot::physics::PlantParameters;
use std::fmt::Write as _;
use std::ops::Bound;
use std::path::{Path, PathBuf};

/// The default output directory, inside the repository.
pub const DEFAULT_OUT: &str = "results/workspace";

/// The grid steps allowed, rad: coarser grids miss the workspace's shape, finer ones grow the
/// grid ((2 phi_stop / step + 1)² poses, 491,401 at the minimum) and its CSV for no visible
/// gain.
pub const MIN_STEP: f64 = 0.001;
pub const MAX_STEP: f64 = 0.1;

/// The largest mean force, N, at which some pose can be held: the force of one muscle at the
/// supply pressure and zero contraction, the most a muscle gives within the pressure range
/// (its force falls with contraction, and a stretched muscle is outside the fit). Three
/// muscles whose mean exceeds it would need one of them above it. Rounded down to a whole
/// newton, so that the message states a plain number.
pub fn max_mean_force(params: &PlantParameters) -> f64 {
    params.force.force(0.0, params.valve.p_max).floor()
}

#[derive(clap::Args)]
pub struct WorkspaceArgs {
    /// Mean muscle force(s) in N; give several to compare (`--mean-force 15 50`). Each is positive and at most one
    /// muscle's force at the supply pressure and zero contraction.
    #[arg(long = "mean-force", num_args = 1.., default_values_t = vec![15.0, 50.0, 100.0], allow_negative_numbers = true)]
    pub mean_forces: Vec<f64>,
    /// Grid step in rad, in [0.001, 0.1].
    #[arg(long, default_value_t = 0.005, allow_negative_numbers = true)]
    pub step: f64,
    /// Lowest admissible single-muscle force in N, at least 0 and below every mean force.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub floor: f64,
    /// Output directory; a relative path is taken from the current directory [default:
    /// results/workspace in the repository].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Do not draw the plots (no Python needed).
    #[arg(long)]
    pub no_plots: bool,
}

impl WorkspaceArgs {
    /// The directory the command writes to.
    pub fn output_directory(&self, root: &Path) -> PathBuf {
        given_or_default(root, self.out.as_deref(), DEFAULT_OUT)
    }
}

/// Checks every argument against what the plant allows, before any work.
fn check(params: &PlantParameters, args: &WorkspaceArgs, out: &Path) -> Result<()> {
    check_argument("--step", args.step, "rad", MIN_STEP..=MAX_STEP, "")?;
    let max_force = max_mean_force(params);
    let why = format!(
        "one muscle's force at the supply pressure {} bar absolute and zero contraction",
        params.valve.p_max / 1e5
    );
    for &mean in &args.mean_forces {
        check_argument(
            "--mean-force",
            mean,
            "N",
            (Bound::Excluded(0.0), Bound::Included(max_force)),
            &why,
        )?;
    }
    for (k, mean) in args.mean_forces.iter().enumerate() {
        if args.mean_forces[..k].contains(mean) {
            return Err(format!(
                "--mean-force {mean} N is given twice: its map would overwrite itself"
            ));
        }
    }
    let lowest_mean = args.mean_forces.iter().copied().fold(f64::INFINITY, f64::min);
    check_argument(
        "--floor",
        args.floor,
        "N",
        (Bound::Included(0.0), Bound::Excluded(lowest_mean)),
        "below the smallest --mean-force: the three forces average the mean",
    )?;
    check_output_directory(out)
}

/// Runs the command: checks the arguments, then writes one CSV map per mean force to the
/// output directory and prints each axis's reachable range; returns the files written.
pub fn workspace_command(root: &Path, args: &WorkspaceArgs) -> Result<Vec<PathBuf>> {
    let params = PlantParameters::default();
    let out = args.output_directory(root);
    check(&params, args, &out)?;
    create_output_directory(&out)?;
    let half = params.stop.phi_stop;
    let n = (2.0 * half / args.step).round() as usize + 1;
    let mut written = Vec::new();
    for &mean in &args.mean_forces {
        let limits = WorkspaceLimits {
            force_floor: args.floor,
            ..WorkspaceLimits::new(&params, mean)
        };
        let poses = map(&params, &limits, half, n);
        let mut csv =
            String::from("phi1_rad,phi2_rad,reachable,reason,F1_n,F2_n,F3_n,p1_pa,p2_pa,p3_pa,dl1_m,dl2_m,dl3_m\n");
        for p in &poses {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                p.phi[0],
                p.phi[1],
                p.verdict.is_reachable() as u8,
                p.verdict.reason(),
                p.forces[0],
                p.forces[1],
                p.forces[2],
                p.pressures[0],
                p.pressures[1],
                p.pressures[2],
                p.contractions[0],
                p.contractions[1],
                p.contractions[2]
            );
        }
        let path = out.join(format!("workspace_{mean}N.csv"));
        write(&path, &csv)?;
        written.push(path);
        let reachable = poses.iter().filter(|p| p.verdict.is_reachable()).count();
        let r = axis_ranges(&params, &limits, 1e-3);
        println!(
            "mean force {mean} N: {reachable} of {} grid poses reachable; phi1 in [{:.3}, {:.3}] rad, phi2 in [{:.3}, {:.3}] rad (end stops at ±{})",
            poses.len(),
            r[0][0],
            r[0][1],
            r[1][0],
            r[1][1],
            params.stop.phi_stop
        );
    }
    Ok(written)
}
