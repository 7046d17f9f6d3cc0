//! `cargo xtask linearize`: the plant linearised at a static equilibrium (docs/model.md §9): prints
//! `A`, `B`, `C`, `D` and the eigenvalues of `A`, writes them as CSV.

use super::{check_argument, check_output_directory, create_output_directory, given_or_default, write, Result};
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::equilibrium::equilibrium_pressures;
use pneumatic_robot::simulation::linearization::{
    frequency_and_damping, linearize, Linearization, INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES,
};
use std::fmt::Write as _;
use std::ops::Bound;
use std::path::{Path, PathBuf};

/// The default output directory, inside the repository.
pub const DEFAULT_OUT: &str = "results/linearization";

#[derive(clap::Args)]
pub struct LinearizeArgs {
    /// Pose phi1 of the equilibrium, rad, within the end stops ±0.35 rad.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub phi1: f64,
    /// Pose phi2 of the equilibrium, rad, within the end stops ±0.35 rad.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub phi2: f64,
    /// Mean muscle force of the equilibrium, N (docs/model.md §3.5, plant.init.F_mean); the
    /// pressures that hold the pose with it must lie within [1, 8] bar absolute.
    #[arg(long = "F-mean", default_value_t = 50.0, allow_negative_numbers = true)]
    pub f_mean: f64,
    /// Output directory; a relative path is taken from the current directory [default:
    /// results/linearization in the repository].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl LinearizeArgs {
    /// The directory the command writes to.
    pub fn output_directory(&self, root: &Path) -> PathBuf {
        given_or_default(root, self.out.as_deref(), DEFAULT_OUT)
    }
}

/// Checks the operating point before any work: the pose within the end stops, a positive mean
/// force, and holding pressures within [atmosphere, supply] (SPEC §7: a tool's operating point
/// the robot cannot hold is refused, naming the argument, its value and the limit).
fn check(params: &PlantParameters, args: &LinearizeArgs, out: &Path) -> Result<()> {
    let stop = params.stop.phi_stop;
    let within_stops = -stop..=stop;
    check_argument("--phi1", args.phi1, "rad", within_stops.clone(), "the end stops")?;
    check_argument("--phi2", args.phi2, "rad", within_stops, "the end stops")?;
    check_argument(
        "--F-mean",
        args.f_mean,
        "N",
        (Bound::Excluded(0.0), Bound::Unbounded),
        "",
    )?;
    let point = format!(
        "--phi1 {} rad, --phi2 {} rad, --F-mean {} N",
        args.phi1, args.phi2, args.f_mean
    );
    let pressures = equilibrium_pressures(params, [args.phi1, args.phi2], args.f_mean)
        .map_err(|e| format!("{point}: no static equilibrium: {e}"))?;
    let (p_min, p_max) = (params.valve.p_min, params.valve.p_max);
    for (i, &p) in pressures.iter().enumerate() {
        if !(p_min..=p_max).contains(&p) {
            let remedy = if p > p_max {
                "a smaller --F-mean"
            } else {
                "a larger --F-mean"
            };
            return Err(format!(
                "{point}: muscle {} would need {:.4} bar absolute to hold the pose, outside [p_atm, p_supply] = [{}, {}] bar (try {remedy} or a pose nearer the centre)",
                i + 1,
                p / 1e5,
                p_min / 1e5,
                p_max / 1e5
            ));
        }
    }
    check_output_directory(out)
}

/// `printf("%.6e")`: Rust's `{:.6e}` with a signed, two-digit exponent.
fn sci(v: f64) -> String {
    let s = format!("{v:.6e}");
    match s.split_once('e') {
        Some((mantissa, exponent)) => match exponent.parse::<i32>() {
            Ok(e) => format!("{mantissa}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs()),
            Err(_) => s,
        },
        None => s, // inf, NaN
    }
}

/// A labelled matrix as text, `%.6e`.
fn table(name: &str, rows: &[&str], cols: &[&str], values: &[Vec<f64>]) -> String {
    let mut s = format!("{name} =\n{:>12}", "");
    for c in cols {
        let _ = write!(s, " {c:>13}");
    }
    s.push('\n');
    for (r, row) in rows.iter().zip(values) {
        let _ = write!(s, "{r:>12}");
        for v in row {
            let _ = write!(s, " {:>13}", sci(*v));
        }
        s.push('\n');
    }
    s
}

/// A labelled matrix as CSV (full precision: shortest round-trip decimals).
fn csv(rows: &[&str], cols: &[&str], values: &[Vec<f64>]) -> String {
    let mut s = String::from("row");
    for c in cols {
        let _ = write!(s, ",{c}");
    }
    s.push('\n');
    for (r, row) in rows.iter().zip(values) {
        s.push_str(r);
        for v in row {
            let _ = write!(s, ",{v:e}");
        }
        s.push('\n');
    }
    s
}

fn rows<const N: usize>(m: &[[f64; N]]) -> Vec<Vec<f64>> {
    m.iter().map(|r| r.to_vec()).collect()
}

/// Runs the command: prints the matrices and eigenvalues, writes the CSV files to `out`
/// (see [`LinearizeArgs::output_directory`]); returns the files written.
pub fn linearize_command(root: &Path, args: &LinearizeArgs) -> Result<Vec<PathBuf>> {
    let params = PlantParameters::default();
    let out = args.output_directory(root);
    check(&params, args, &out)?;
    let lin = linearize(&params, [args.phi1, args.phi2], args.f_mean)?;
    print!("{}", report(&lin, args));
    create_output_directory(&out)?;
    let derivatives: Vec<String> = STATE_NAMES.iter().map(|s| format!("der({s})")).collect();
    let der: Vec<&str> = derivatives.iter().map(String::as_str).collect();
    let files = [
        ("A.csv", csv(&der, &STATE_NAMES, &rows(&lin.a))),
        ("B.csv", csv(&der, &INPUT_NAMES, &rows(&lin.b))),
        ("C.csv", csv(&OUTPUT_NAMES, &STATE_NAMES, &rows(&lin.c))),
        ("D.csv", csv(&OUTPUT_NAMES, &INPUT_NAMES, &rows(&lin.d))),
        ("eigenvalues.csv", eigenvalue_csv(&lin)),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out.join(name);
        write(&path, &text)?;
        written.push(path);
    }
    eprintln!("wrote {} files to {}", written.len(), out.display());
    Ok(written)
}

fn eigenvalue_csv(lin: &Linearization) -> String {
    let mut s = String::from("re,im,natural_frequency_rad_s,damping_ratio\n");
    for l in lin.eigenvalues {
        let (w, z) = frequency_and_damping(l);
        let z = z.map(|z| format!("{z:e}")).unwrap_or_default();
        let _ = writeln!(s, "{:e},{:e},{w:e},{z}", l.re, l.im);
    }
    s
}

fn report(lin: &Linearization, args: &LinearizeArgs) -> String {
    let mut s = format!(
        "Plant linearised at the static equilibrium phi = ({}, {}) rad, F_mean = {} N:\n\
         x0 = [{}] (rad, rad/s, Pa), u0 = mdot = 0\n\
         dx/dt = A (x - x0) + B (u - u0), y = C x + D u; A, B exact (forward-mode AD)\n\n",
        args.phi1,
        args.phi2,
        args.f_mean,
        lin.x0.map(sci).join(", ")
    );
    let derivatives: Vec<String> = STATE_NAMES.iter().map(|s| format!("der({s})")).collect();
    let der: Vec<&str> = derivatives.iter().map(String::as_str).collect();
    s += &table("A", &der, &STATE_NAMES, &rows(&lin.a));
    s += "\n";
    s += &table("B", &der, &INPUT_NAMES, &rows(&lin.b));
    s += "\n";
    s += &table("C", &OUTPUT_NAMES, &STATE_NAMES, &rows(&lin.c));
    s += "\n";
    s += &table("D", &OUTPUT_NAMES, &INPUT_NAMES, &rows(&lin.d));
    s += "\neigenvalues of A (1/s), sorted by real part:\n";
    // Below this modulus an eigenvalue is zero to rounding (the Schur form's backward error).
    let zero = 1e-9 * lin.eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max);
    for l in lin.eigenvalues {
        let (w, z) = frequency_and_damping(l);
        let sign = if l.im < 0.0 { "-" } else { "+" };
        let _ = write!(s, "  {:>13} {sign} {:>12}i", sci(l.re), sci(l.im.abs()));
        if l.norm() <= zero {
            s += "   zero (to rounding): an integrator";
        } else if l.im.abs() > zero {
            let hz = w / (2.0 * std::f64::consts::PI);
            let z = z.unwrap_or(f64::NAN);
            let _ = write!(
                s,
                "   natural frequency {} rad/s ({} Hz), damping ratio {z:.4}",
                sci(w),
                sci(hz)
            );
        } else {
            let _ = write!(s, "   real, time constant {} s", sci(-1.0 / l.re));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_style_exponent() {
        assert_eq!(sci(1234.5), "1.234500e+03");
        assert_eq!(sci(-0.00012), "-1.200000e-04");
        assert_eq!(sci(0.0), "0.000000e+00");
    }
}
