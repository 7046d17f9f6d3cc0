//! The plant's integration inside fmi2DoStep: convergence order, error against tolerance,
//! independence of the communication step, and the equilibrium start.

use pneumatic_robot::numerics::embedded_rk::{EmbeddedRk, Tolerances};
use pneumatic_robot::physics::plant::{derivatives, STATE_DIM};
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::plant::{PlantSetup, PlantSimulation};

fn quiet_sensors() -> SensorParameters {
    SensorParameters::noise_and_delay(false)
}

fn plant(rtol: f64) -> PlantSimulation {
    PlantSimulation::new(
        PlantParameters::default(),
        quiet_sensors(),
        PlantSetup {
            rtol,
            ..Default::default()
        },
        0.0,
    )
    .unwrap()
}

/// A flow pattern that moves the plate and changes all pressures without hitting a limit.
const FLOWS: [f64; 3] = [0.003, -0.001, 0.0005];

fn advance_in_steps(rtol: f64, steps: &[f64]) -> [f64; STATE_DIM] {
    let mut p = plant(rtol);
    let mut t = 0.0;
    for h in steps {
        t += h;
        p.advance(t, FLOWS).unwrap();
    }
    p.state
}

#[test]
fn equilibrium_start_stays_at_rest_for_five_seconds() {
    let mut p = plant(1e-6);
    let mut worst: f64 = 0.0;
    for k in 1..=5000 {
        p.advance(k as f64 * 1e-3, [0.0; 3]).unwrap();
        worst = worst.max(p.state[0].abs()).max(p.state[1].abs());
    }
    eprintln!("equilibrium drift of phi over 5 s: {worst:e} rad");
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn fixed_step_method_on_the_plant_converges_with_order_five() {
    // The smoothed Coulomb friction tanh(omega/eps) with eps = 0.01 rad/s has huge higher
    // derivatives while omega crosses zero, which keeps any step size of interest out of the
    // asymptotic range there; a wider eps leaves the order of the method to be seen.
    let mut params = PlantParameters::default();
    params.friction.eps = 1.0;
    let start = plant(1e-6).state;
    // The angles at 0.8 ms intervals over 20 ms of motion; the error is the largest deviation
    // over all of them, so a lucky cancellation at one instant cannot fake the order.
    let run = |h: f64| {
        let mut solver = EmbeddedRk::new(Tolerances {
            rtol: 1.0,
            atol: [1.0; STATE_DIM],
        });
        let mut f = |_: f64, x: &[f64; STATE_DIM]| derivatives(&params, x, &FLOWS);
        let mut x = start;
        let per_sample = (0.0008 / h).round() as usize;
        let mut samples = Vec::new();
        for k in 0..25 * per_sample {
            let f0 = f(k as f64 * h, &x);
            x = solver.step(&mut f, k as f64 * h, &x, &f0, h).0;
            if (k + 1) % per_sample == 0 {
                samples.push([x[0], x[1]]);
            }
        }
        samples
    };
    let reference = run(0.0008 / 256.0);
    let error = |h: f64| {
        run(h)
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
            .fold(0.0, f64::max)
    };
    let (e1, e2, e3) = (error(0.0008 / 2.0), error(0.0008 / 4.0), error(0.0008 / 8.0));
    let (o1, o2) = ((e1 / e2).log2(), (e2 / e3).log2());
    eprintln!("observed order on the plant: {o1:.2}, {o2:.2} (errors {e1:e}, {e2:e}, {e3:e})");
    assert!((o1 - 5.0).abs() < 0.5 && (o2 - 5.0).abs() < 0.5, "{o1} {o2}");
}

#[test]
fn angle_error_follows_the_tolerance() {
    let steps = vec![1e-3; 200];
    let reference = advance_in_steps(1e-11, &steps);
    let mut previous = f64::INFINITY;
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let x = advance_in_steps(rtol, &steps);
        let err = (x[0] - reference[0]).abs().max((x[1] - reference[1]).abs());
        eprintln!("rtol {rtol:e}: angle error after 0.2 s {err:e} rad");
        // The stated bound: the angle error stays below rtol × 1 rad.
        assert!(err < rtol, "rtol {rtol}: {err}");
        assert!(err < previous);
        previous = err;
    }
}

#[test]
fn communication_step_does_not_change_the_result() {
    let reference = advance_in_steps(1e-8, &vec![1e-3; 100]);
    let tiny = advance_in_steps(1e-8, &vec![1e-5; 10_000]);
    let coarse = advance_in_steps(1e-8, &[0.1]);
    // Variable steps: a deterministic irregular pattern summing to 0.1 s.
    let mut irregular = Vec::new();
    let mut total = 0.0;
    let mut k = 0u32;
    while total < 0.1 - 1e-12 {
        let h = (1e-5 * (1 + (k * 7919) % 97) as f64).min(0.1 - total);
        irregular.push(h);
        total += h;
        k += 1;
    }
    let variable = advance_in_steps(1e-8, &irregular);
    for (name, x) in [("1e-5", tiny), ("0.1", coarse), ("variable", variable)] {
        let d = (x[0] - reference[0]).abs().max((x[1] - reference[1]).abs());
        assert!(d < 1e-8, "{name}: {d}");
        let dp = (x[4] - reference[4]).abs() / reference[4];
        assert!(dp < 1e-7, "{name}: pressure {dp}");
    }
}
