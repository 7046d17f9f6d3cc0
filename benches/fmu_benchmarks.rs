//! Benchmarks B1, B2 and B4: the FMUs driven through their exported C functions by a native
//! driver, median of several runs. Run with `cargo bench --profile profiling --bench
//! fmu_benchmarks` (the release code with symbols, for callgrind) or `cargo xtask bench`
//! (the same, then B3 through fmpy).

#[path = "../tests/fmi2_common/mod.rs"]
mod fmi2_common;

use fmi2_common::{sinusoidal_flows, Fmu};
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration};
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::closed_loop::ClosedLoopModel;
use pneumatic_robot::models::plant::PlantModel;
use std::time::Instant;

/// An initialised instance, created like a master would with loggingOn = false, through the
/// tests' safe wrapper (its logger is the C logger of tests/c/test_logger.c).
struct Instance(Fmu);

impl Instance {
    fn new(decl: &'static ModelDeclaration, start: &[(&str, f64)]) -> Self {
        let fmu = Fmu::with_logging(decl, false);
        fmu.init(start);
        Self(fmu)
    }

    fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.0.vr(n)).collect()
    }

    fn outputs(&self) -> Vec<u32> {
        self.0
            .decl
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.value_reference)
            .collect()
    }
}

impl std::ops::Deref for Instance {
    type Target = Fmu;
    fn deref(&self) -> &Fmu {
        &self.0
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// Runs per benchmark (the median is reported); RUNS=1 for profiling.
fn runs() -> usize {
    std::env::var("RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(5)
}

/// B1: closed loop, S1, 10 s, noise and Kalman filter on, ctrl.Ts = 1e-4, communication step
/// 1 ms, reading all outputs at every step like a master would.
fn b1() -> f64 {
    let times: Vec<f64> = (0..runs())
        .map(|_| {
            let fmu = Instance::new(ClosedLoopModel::declaration(), &[]);
            let outs = fmu.outputs();
            let mut values = vec![0.0; outs.len()];
            let start = Instant::now();
            for k in 0..10_000 {
                assert_eq!(fmu.step(k as f64 * 1e-3, 1e-3), fmi2Status::fmi2OK);
                fmu.get_reals(&outs, &mut values);
            }
            start.elapsed().as_secs_f64()
        })
        .collect();
    10.0 / median(times)
}

/// Runs the plant 10 s with sinusoidal flows at 1 ms; returns (wall time, angles at every step).
fn plant_run(rtol: f64) -> (f64, Vec<[f64; 2]>) {
    let fmu = Instance::new(PlantModel::declaration(), &[("plant.solver.rtol", rtol)]);
    let inputs = fmu.vrs(&["mdot[1]", "mdot[2]", "mdot[3]"]);
    let angles = fmu.vrs(&["phi[1]", "phi[2]"]);
    let mut trace = Vec::with_capacity(10_000);
    let start = Instant::now();
    for k in 0..10_000 {
        let t = k as f64 * 1e-3;
        let u = sinusoidal_flows(t);
        fmu.set_reals(&inputs, &u);
        assert_eq!(fmu.step(t, 1e-3), fmi2Status::fmi2OK);
        let mut phi = [0.0; 2];
        fmu.get_reals(&angles, &mut phi);
        trace.push(phi);
    }
    (start.elapsed().as_secs_f64(), trace)
}

/// B2: plant alone, default tolerance: real-time factor and the angle error against a
/// tight-tolerance run of the same inputs.
fn b2() -> (f64, f64) {
    let (_, reference) = plant_run(1e-11);
    let runs: Vec<(f64, Vec<[f64; 2]>)> = (0..runs()).map(|_| plant_run(1e-6)).collect();
    let error = runs[0]
        .1
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
        .fold(0.0, f64::max);
    (10.0 / median(runs.iter().map(|r| r.0).collect()), error)
}

/// B4: per-call cost of fmi2DoStep (plant, 1 ms), fmi2GetReal (all outputs), fmi2SetReal
/// (the three inputs), in microseconds.
fn b4() -> (f64, f64, f64) {
    let fmu = Instance::new(PlantModel::declaration(), &[("plant.noise.enabled", 1.0)]);
    let outs = fmu.outputs();
    let inputs = fmu.vrs(&["mdot[1]", "mdot[2]", "mdot[3]"]);
    let mut values = vec![0.0; outs.len()];
    let n = 20_000;
    let per_call = |f: &mut dyn FnMut(usize)| {
        median(
            (0..runs())
                .map(|_| {
                    let start = Instant::now();
                    for k in 0..n {
                        f(k);
                    }
                    start.elapsed().as_secs_f64() / n as f64 * 1e6
                })
                .collect(),
        )
    };
    let mut t = 0.0;
    let step = per_call(&mut |_| {
        let u = sinusoidal_flows(t);
        fmu.set_reals(&inputs, &u);
        fmu.step(t, 1e-3);
        t += 1e-3;
    });
    let get = per_call(&mut |_| {
        fmu.get_reals(&outs, &mut values);
    });
    let set = per_call(&mut |k| {
        let u = [1e-4 * (k % 7) as f64; 3];
        fmu.set_reals(&inputs, &u);
    });
    (step, get, set)
}

fn main() {
    // `cargo test --benches` passes --bench-less arguments; run only under `cargo bench`.
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    // BENCH=B1,B2 selects benchmarks (for profiling one under callgrind); default: all.
    let selected = std::env::var("BENCH").unwrap_or_else(|_| "B1,B2,B4".into());
    let wanted = |name: &str| selected.split(',').any(|s| s.trim() == name);
    println!("| benchmark | result |");
    println!("|---|---|");
    if wanted("B1") {
        println!(
            "| B1 closed loop S1, 10 s, noise + KF, Ts 1e-4, step 1 ms | {:.0}x real time |",
            b1()
        );
    }
    if wanted("B2") {
        let (b2, b2_error) = b2();
        println!("| B2 plant, 10 s sinusoidal flows, step 1 ms, rtol 1e-6 | {b2:.0}x real time, max angle error {b2_error:.1e} rad vs rtol 1e-11 |");
    }
    if wanted("B4") {
        let (step, get, set) = b4();
        println!("| B4 fmi2DoStep (plant, 1 ms, flows changing) | {step:.2} µs per call |");
        println!("| B4 fmi2GetReal (all outputs) | {get:.3} µs per call |");
        println!("| B4 fmi2SetReal (3 inputs) | {set:.3} µs per call |");
    }
}
