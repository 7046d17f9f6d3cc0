//! `cargo xtask workspace`: the angles the plate can be held at rest, as CSV maps per mean
//! muscle force.

use super::{write, Result};
use crate::workspace::{axis_ranges, map, WorkspaceLimits};
use pneumatic_robot::physics::PlantParameters;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct WorkspaceArgs {
    /// Mean muscle force(s) in N; give several to compare.
    #[arg(long = "mean-force", default_values_t = vec![15.0, 50.0, 100.0])]
    pub mean_forces: Vec<f64>,
    /// Grid step in rad.
    #[arg(long, default_value_t = 0.005)]
    pub step: f64,
    /// Lowest admissible single-muscle force in N.
    #[arg(long, default_value_t = 0.0)]
    pub floor: f64,
    /// Output directory.
    #[arg(long, default_value = "results/workspace")]
    pub out: PathBuf,
}

pub fn workspace_command(root: &Path, args: &WorkspaceArgs) -> Result<Vec<PathBuf>> {
    if !(args.step > 0.0 && args.step <= 0.1) {
        return Err(format!("--step {} must lie in (0, 0.1] rad", args.step));
    }
    let params = PlantParameters::default();
    let out = root.join(&args.out);
    fs::create_dir_all(&out).map_err(|e| e.to_string())?;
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
