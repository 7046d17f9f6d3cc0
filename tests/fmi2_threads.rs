//! Instances are independent: eight closed-loop instances stepped at the same time in eight
//! threads (different noise seeds, noise on, 0.5 s at 1 ms communication steps) give
//! bit-identical results to the same eight runs made one after another; likewise eight Model
//! Exchange instances of the closed loop integrated by the native ME driver (tests/fmi2_common/me.rs)
//! in eight threads. Nothing in the library is shared between instances but immutable
//! declarations.

mod fmi2_common;

use fmi2_common::me::MeDriver;
use fmi2_common::Fmu;
use pneumatic_robot::models::all_declarations;
use std::sync::Barrier;

const H: f64 = 1e-3;
const STEPS: usize = 500;
const RUNS: u64 = 8;

fn closed_loop() -> &'static pneumatic_robot::declaration::variables::ModelDeclaration {
    all_declarations()
        .into_iter()
        .find(|d| d.info.model_identifier == "PneumaticRobot")
        .expect("closed-loop FMU")
}

/// One run: every Real after every step, as bits.
fn run(seed: u64, start: Option<&Barrier>) -> Vec<u64> {
    let fmu = Fmu::new(closed_loop());
    fmu.init(&[("plant.noise.seed", seed as f64), ("plant.noise.enabled", 1.0)]);
    if let Some(b) = start {
        b.wait(); // all threads step at the same time
    }
    let mut out = Vec::with_capacity(STEPS * 250);
    let mut t = 0.0;
    for _ in 0..STEPS {
        assert_eq!(
            fmu.step(t, H),
            pneumatic_robot::fmi2::types::fmi2Status::fmi2OK,
            "{:?}",
            fmu.errors()
        );
        t += H;
        out.extend(fmu.get_all_reals().iter().map(|x| x.to_bits()));
    }
    out
}

/// Runs seeds 1..=RUNS, each in its own thread, all starting together at a barrier: the
/// results by seed.
fn in_threads(run: fn(u64, Option<&Barrier>) -> Vec<u64>) -> Vec<Vec<u64>> {
    let barrier = Barrier::new(RUNS as usize);
    std::thread::scope(|s| {
        let handles: Vec<_> = (1..=RUNS)
            .map(|seed| {
                s.spawn({
                    let barrier = &barrier;
                    move || run(seed, Some(barrier))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("thread")).collect()
    })
}

/// Runs seeds 1..=RUNS one after another and then in threads ([`in_threads`]): each threaded
/// run must be bit-identical to the sequential one of its seed, and the seeds must matter (so
/// that the comparison is not trivially equal). Returns the length of a run and the times
/// taken sequentially and in threads.
fn assert_threads_match_sequential(run: fn(u64, Option<&Barrier>) -> Vec<u64>, what: &str) -> (usize, f64, f64) {
    let started = std::time::Instant::now();
    let sequential: Vec<Vec<u64>> = (1..=RUNS).map(|seed| run(seed, None)).collect();
    let t_seq = started.elapsed().as_secs_f64();
    let started = std::time::Instant::now();
    let parallel = in_threads(run);
    let t_par = started.elapsed().as_secs_f64();
    for (k, (a, b)) in sequential.iter().zip(&parallel).enumerate() {
        assert!(
            a == b,
            "seed {}: the threaded {what} differs from the sequential one",
            k + 1
        );
    }
    assert!(sequential[0] != sequential[1]);
    (sequential[0].len(), t_seq, t_par)
}

#[test]
fn eight_instances_in_eight_threads_match_the_sequential_runs() {
    let (values, t_seq, t_par) = assert_threads_match_sequential(run, "run");
    println!(
        "threads: {RUNS} closed-loop runs of {STEPS} steps bit-identical ({values} values each); sequential {t_seq:.2} s, parallel {t_par:.2} s"
    );
}

/// One Model Exchange run of the closed loop: every Real and the continuous states at every
/// 1 ms output point, as bits.
fn run_me(seed: u64, start: Option<&Barrier>) -> Vec<u64> {
    let fmu = Fmu::new_me(closed_loop());
    let mut d = MeDriver::start(
        &fmu,
        0.0,
        &[("plant.noise.seed", seed as f64), ("plant.noise.enabled", 1.0)],
        1e-8,
    );
    if let Some(b) = start {
        b.wait();
    }
    let mut out = Vec::new();
    for k in 1..=ME_POINTS {
        d.advance_to(k as f64 * H);
        out.extend(fmu.get_all_reals().iter().map(|x| x.to_bits()));
        out.extend(fmu.states().iter().map(|x| x.to_bits()));
    }
    out
}

const ME_POINTS: usize = 100;

#[test]
fn eight_me_instances_in_eight_threads_match_the_sequential_runs() {
    let (values, _, _) = assert_threads_match_sequential(run_me, "ME run");
    println!("threads: {RUNS} closed-loop ME runs of {ME_POINTS} output points bit-identical ({values} values each)");
}
