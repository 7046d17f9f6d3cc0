//! Closed loop S1 with noise and delay off: the largest angle difference over 5 s between the
//! closed loop integrated with each integrator and an adaptive rtol 1e-11 reference (the
//! accuracy figure of SPEC §12 / issue 14). Usage: `integrator_accuracy [seconds]`.
use pneumatic_robot::control::controller::{Controller, ControllerSettings, Measurements};
use pneumatic_robot::control::trajectory::TrajectorySettings;
use pneumatic_robot::numerics::fixed_step::FixedStepMethod;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::{Integrator, PlantSetup, PlantSimulation};

fn trajectory(integrator: Integrator, rtol: f64, seconds: f64) -> Vec<[f64; 2]> {
    let sensors = SensorParameters {
        noise_enabled: false,
        delay: 0.0,
        ..Default::default()
    };
    let setup = PlantSetup {
        rtol,
        integrator,
        ..Default::default()
    };
    let plant = PlantSimulation::new(PlantParameters::default(), sensors, setup, 0.0).unwrap();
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
    (1..=(seconds * 1000.0).round() as usize)
        .map(|k| {
            sim.advance(k as f64 * 1e-3, [0.0; 2], |_, _| {}).unwrap();
            [sim.plant.state[0], sim.plant.state[1]]
        })
        .collect()
}

fn main() {
    let seconds: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(5.0);
    let reference = trajectory(Integrator::default(), 1e-11, seconds);
    let deviation = |run: &[[f64; 2]]| {
        let d: Vec<f64> = run
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
            .collect();
        let (k, worst) = d
            .iter()
            .enumerate()
            .fold((0, 0.0f64), |(bk, bv), (k, v)| if *v > bv { (k, *v) } else { (bk, bv) });
        let late = d[500..].iter().fold(0.0f64, |a, v| a.max(*v));
        format!(
            "{worst:.3e} at t = {:.3} s; after 0.5 s {late:.3e}",
            (k + 1) as f64 * 1e-3
        )
    };
    println!(
        "adaptive rtol 1e-6: {} rad",
        deviation(&trajectory(Integrator::default(), 1e-6, seconds))
    );
    for method in [
        FixedStepMethod::Kutta3,
        FixedStepMethod::Ralston3,
        FixedStepMethod::Classic4,
    ] {
        for max_step in [1e-4, 5e-5] {
            let run = trajectory(
                Integrator {
                    fixed_step: true,
                    method,
                    max_step,
                },
                1e-6,
                seconds,
            );
            println!("{method:?} h = {max_step:e}: {} rad", deviation(&run));
        }
    }
}
