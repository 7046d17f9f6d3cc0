//! A closed-loop run for profilers: scenario S1 with noise and Kalman filter, native (no FMI).
use pneumatic_robot::control::controller::{Controller, ControllerSettings, Measurements};
use pneumatic_robot::control::trajectory::TrajectorySettings;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::{PlantSetup, PlantSimulation};
fn main() {
    let seconds: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(10.0);
    let plant = PlantSimulation::new(
        PlantParameters::default(),
        SensorParameters::default(),
        PlantSetup::default(),
        0.0,
    )
    .unwrap();
    let m = plant.sensors.measured(0.0);
    let first = Measurements {
        dx: m.dx,
        p: m.p,
        phi_ref: [0.0; 2],
    };
    let ctrl = Controller::new(
        PlantParameters::default(),
        ControllerSettings::default(),
        TrajectorySettings::default(),
        &first,
    )
    .unwrap();
    let mut sim = ClosedLoopSimulation::new(plant, ctrl);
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
