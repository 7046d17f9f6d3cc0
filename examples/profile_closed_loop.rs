//! A closed-loop run for profilers: scenario S1 with noise and Kalman filter, native (no FMI).
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::PlantSetup;
fn main() {
    let seconds: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(10.0);
    // S1 defaults: noise, delay and the Kalman filter on.
    let plant = (Default::default(), Default::default(), PlantSetup::closed_loop());
    let mut sim = ClosedLoopSimulation::from_settings(plant, Default::default(), 0.0).unwrap();
    let t0 = std::time::Instant::now();
    let steps = (seconds * 1000.0).round() as usize;
    for k in 1..=steps {
        sim.advance(k as f64 * 1e-3, [0.0; 2], |_, _| {}).unwrap();
    }
    println!(
        "{:?} for {seconds} s: {:?} phi {:?}",
        t0.elapsed(),
        sim.plant.solver.statistics,
        &sim.plant.state[..2]
    );
}
