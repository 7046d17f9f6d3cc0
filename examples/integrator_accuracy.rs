//! The accuracy figures beside the cost (docs/model.md §12), printed by `cargo xtask bench`:
//! the closed loop on S1 (noise and delay off, 5 s) with its fixed step per controller sample
//! against an rtol 1e-11 reference, and the plant alone at each tolerance against rtol 1e-11.
use pneumatic_robot::control::controller::ControllerSettings;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::{Integrator, PlantSetup, PlantSimulation};

fn quiet() -> SensorParameters {
    SensorParameters::noise_and_delay(false)
}

fn plant(integrator: Integrator, rtol: f64) -> PlantSimulation {
    let setup = PlantSetup {
        rtol,
        integrator,
        ..Default::default()
    };
    PlantSimulation::new(PlantParameters::default(), quiet(), setup, 0.0).unwrap()
}

fn closed_loop_angles(integrator: Integrator, rtol: f64) -> Vec<[f64; 2]> {
    let setup = PlantSetup {
        rtol,
        integrator,
        ..Default::default()
    };
    let mut sim =
        ClosedLoopSimulation::from_settings((PlantParameters::default(), quiet(), setup), Default::default(), 0.0)
            .unwrap();
    (1..=5000)
        .map(|k| {
            sim.advance(k as f64 * 1e-3, [0.0; 2], |_, _| {}).unwrap();
            [sim.plant.state[0], sim.plant.state[1]]
        })
        .collect()
}

fn plant_angles(rtol: f64) -> [f64; 2] {
    // 0.2 s of 1 ms steps with flows that move the plate without reaching a limit.
    let mut p = plant(Integrator::default(), rtol);
    for k in 1..=200 {
        p.advance(k as f64 * 1e-3, [0.003, -0.001, 0.0005]).unwrap();
    }
    [p.state[0], p.state[1]]
}

fn main() {
    let reference = closed_loop_angles(Integrator::default(), 1e-11);
    let fixed = Integrator {
        fixed_step: true,
        max_step: ControllerSettings::default().ts,
        ..Default::default()
    };
    let run = closed_loop_angles(fixed, 1e-6);
    let deviation = |a: &[[f64; 2]]| {
        a.iter()
            .zip(&reference)
            .map(|(x, y)| (x[0] - y[0]).abs().max((x[1] - y[1]).abs()))
            .fold(0.0, f64::max)
    };
    let late = run[500..]
        .iter()
        .zip(&reference[500..])
        .map(|(x, y)| (x[0] - y[0]).abs().max((x[1] - y[1]).abs()))
        .fold(0.0, f64::max);
    println!("| accuracy: closed loop S1 (noise off, 5 s), {:?} step per sample vs rtol 1e-11 | {:.3e} rad (target 1e-7; after 0.5 s {late:.3e} rad) |", fixed.method, deviation(&run));
    let plant_reference = plant_angles(1e-11);
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let x = plant_angles(rtol);
        let error = (x[0] - plant_reference[0]).abs().max((x[1] - plant_reference[1]).abs());
        println!(
            "| accuracy: plant 0.2 s, 1 ms steps, rtol {rtol:e} vs 1e-11 | {error:.3e} rad (bound: rtol x 1 rad) |"
        );
    }
}
