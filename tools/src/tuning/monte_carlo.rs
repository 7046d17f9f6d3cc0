//! The Monte Carlo study over plant parameter errors.

use super::metrics::Metrics;
use super::runner::{run_case, Case, Scenario};
use pneumatic_robot::control::controller::ControllerSettings;
use pneumatic_robot::physics::PlantParameters;
use rand_core::{RngCore, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use rayon::prelude::*;

/// The Monte Carlo study of `examples/monte_carlo.py`, natively: S1 (noise on) `runs` times with
/// the plant's inertia (`I1..I3`), force coefficients `a_m`, `b_n` and friction (`b`, `tau_R`)
/// scaled by four independent factors `~ Normal(1, sigma)` (clipped at 0.05) and a distinct
/// noise seed per run, the controller keeping its nominal model. Runs in parallel; the results
/// are in run order.
pub fn monte_carlo(
    settings: &ControllerSettings,
    runs: usize,
    sigma: f64,
    seed: u64,
    stop_time: f64,
) -> Vec<Result<Metrics, String>> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let cases: Vec<Case> = (0..runs)
        .map(|k| {
            let mut scale = || {
                let z: f64 = StandardNormal.sample(&mut rng);
                (1.0 + sigma * z).max(0.05)
            };
            let (inertia, a, b, friction) = (scale(), scale(), scale(), scale());
            let mut plant = PlantParameters::default();
            plant.body.inertia = plant.body.inertia.map(|i| i * inertia);
            plant.force.a = plant.force.a.map(|c| c * a);
            plant.force.b = plant.force.b.map(|c| c * b);
            plant.friction.viscous *= friction;
            plant.friction.coulomb *= friction;
            let mut case = Case::nominal(Scenario::S1, true).with_stop_time(stop_time);
            case.plant = plant;
            // Distinct seeds: the run index in the high bits, a draw in the low ones.
            case.sensors.seed = ((k as u64) << 32) | (rng.next_u64() & 0xffff_ffff);
            case
        })
        .collect();
    cases.par_iter().map(|case| run_case(settings, case)).collect()
}
