//! The tuning cost of `cargo xtask tune` (noisy S1, 5 s) on a grid of the flatness law's two
//! poles, and the clean-S1 force error beside it: how flat the optimum is and where the
//! paper's (225, 1100) 1/s sit in it.
//!
//!     cargo run --release -p pneumatic_robot_tools --example cost_landscape
use pneumatic_robot::control::controller::ControllerSettings;
use pneumatic_robot_tools::tuning::{case_cost, run_case, Case, Scenario};
use rayon::prelude::*;

fn main() {
    let lambda_phi = [100.0, 150.0, 225.0, 300.0, 350.0, 450.0, 600.0, 800.0];
    let lambda_f = [100.0, 200.0, 400.0, 700.0, 1100.0, 2000.0, 3500.0];
    let grid: Vec<(f64, f64)> = lambda_phi
        .iter()
        .flat_map(|&a| lambda_f.iter().map(move |&b| (a, b)))
        .collect();
    let results: Vec<(f64, f64)> = grid
        .par_iter()
        .map(|&(a, b)| {
            let settings = ControllerSettings {
                lambda_phi: a,
                lambda_f: b,
                ..Default::default()
            };
            let noisy = case_cost(&run_case(&settings, &Case::nominal(Scenario::S1, true)));
            let clean_force =
                run_case(&settings, &Case::nominal(Scenario::S1, false)).map_or(f64::NAN, |m| m.force_rms);
            (noisy, clean_force)
        })
        .collect();
    println!("cost (noisy S1, 1.0 = 2e-4 rad) / clean-S1 force error RMS in N");
    print!("{:>12}", "phi \\ F");
    for b in lambda_f {
        print!(" {b:>14}");
    }
    println!();
    for (row, a) in lambda_phi.iter().enumerate() {
        print!("{a:>12}");
        for col in 0..lambda_f.len() {
            let (cost, force) = results[row * lambda_f.len() + col];
            print!(" {cost:>6.3}/{force:<7.4}");
        }
        println!();
    }
}
