//! The closed loop's fixed step per controller sample (docs/model.md §12): its trajectory
//! stays within 1e-7 rad of an rtol 1e-11 reference over S1 (noise and delay off), far below
//! the 1e-4 rad tracking error; and the compilation chosen for the processor (AVX or the
//! baseline) gives bit-identical results.
use pneumatic_robot::numerics::isa::Isa;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::{Integrator, PlantSetup};

fn closed_loop(integrator: Integrator, rtol: f64, noise: bool) -> ClosedLoopSimulation {
    let sensors = SensorParameters::noise_and_delay(noise);
    let setup = PlantSetup {
        rtol,
        integrator,
        ..Default::default()
    };
    ClosedLoopSimulation::from_settings((PlantParameters::default(), sensors, setup), Default::default(), 0.0).unwrap()
}

/// The closed-loop FMU's integrator (`from_settings` makes its step one sample long).
fn fixed_step() -> Integrator {
    PlantSetup::closed_loop().integrator
}

/// The angles at every 1 ms over `seconds`.
fn angles(mut sim: ClosedLoopSimulation, isa: Isa, seconds: f64) -> Vec<[f64; 2]> {
    (1..=(seconds * 1000.0).round() as usize)
        .map(|k| {
            sim.advance_with(isa, k as f64 * 1e-3, [0.0; 2], |_, _| {}).unwrap();
            [sim.plant.state[0], sim.plant.state[1]]
        })
        .collect()
}

fn largest_difference(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x[0] - y[0]).abs().max((x[1] - y[1]).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn fixed_step_stays_within_1e_7_rad_of_the_tight_reference_over_s1() {
    let reference = angles(closed_loop(Integrator::default(), 1e-11, false), Isa::Detected, 5.0);
    let fixed = angles(closed_loop(fixed_step(), 1e-6, false), Isa::Detected, 5.0);
    let worst = largest_difference(&fixed, &reference);
    // Not vacuous: the plate tracks a 0.2 rad sine, and half the step is far off.
    let half_step = angles(
        closed_loop(
            Integrator {
                max_step: 0.5e-4,
                ..fixed_step()
            },
            1e-6,
            false,
        ),
        Isa::Detected,
        5.0,
    );
    let worst_half = largest_difference(&half_step, &reference);
    eprintln!("S1 noise off, 5 s: fixed step vs rtol 1e-11: {worst:.3e} rad (half the step: {worst_half:.3e} rad)");
    assert!(worst <= 1e-7, "{worst:e} rad");
    // Third order: halving the step divides the error by about eight.
    assert!(
        worst_half < worst / 5.0 && worst_half > worst / 12.0,
        "{worst:e} -> {worst_half:e}"
    );
}

#[test]
fn the_avx_and_the_baseline_compilations_agree_bit_for_bit() {
    // Closed loop with noise (fixed step) and with the adaptive integrator, plant alone.
    for integrator in [fixed_step(), Integrator::default()] {
        let a = angles(closed_loop(integrator, 1e-6, true), Isa::Detected, 0.3);
        let b = angles(closed_loop(integrator, 1e-6, true), Isa::Baseline, 0.3);
        assert_eq!(a, b, "{integrator:?}");
    }
    let run = |isa: Isa| {
        let mut p = closed_loop(Integrator::default(), 1e-6, true).plant;
        let mut out = Vec::new();
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            let mdot = [2e-4 * (6.0 * t).sin(), -1e-4, 1.5e-4 * (4.0 * t).cos()];
            p.advance_with(isa, t + 1e-3, mdot).unwrap();
            out.push(p.state);
        }
        out
    };
    assert_eq!(run(Isa::Detected), run(Isa::Baseline));
}
