//! A plant run for profilers: 10 s of sinusoidal flows at 1 ms steps, native (no FMI).
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::plant::{PlantSetup, PlantSimulation};
fn main() {
    let rtol: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(1e-6);
    let mut p = PlantSimulation::new(
        PlantParameters::default(),
        SensorParameters::default(),
        PlantSetup {
            rtol,
            ..Default::default()
        },
        0.0,
    )
    .unwrap();
    let w = 2.0 * std::f64::consts::PI;
    let t0 = std::time::Instant::now();
    for k in 0..10_000 {
        let t = k as f64 * 1e-3;
        let u = [
            2e-4 * (w * t).sin(),
            2e-4 * (w * 1.3 * t + 1.0).sin(),
            2e-4 * (w * 0.7 * t + 2.0).sin(),
        ];
        p.advance(t + 1e-3, u).unwrap();
    }
    println!("{:?} {:?} phi {:?}", t0.elapsed(), p.solver.statistics, &p.state[..2]);
}
