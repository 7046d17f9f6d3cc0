//! The three FMUs in Model Exchange, integrated by the native ME importer of
//! tests/fmi2_common/me.rs (adaptive Dormand–Prince 5(4), time events, state events located by
//! bisection), against the same FMUs in co-simulation (docs/model.md §9):
//! - the plant with constant flows, noise off, matches its CS trajectory to 1e-6 rad;
//! - the closed loop (noise off, no sensor delay) matches its CS trajectory to 1e-6 rad;
//! - with `plant.sensor.continuous` the plant announces no time event and `*_meas` are the
//!   true values;
//! - the controller's time events are exactly at k·ctrl.Ts and its outputs equal those of the
//!   CS controller fed the same inputs;
//! - the event indicators of the end stop and of a slack muscle change sign where the
//!   behaviour switches;
//! - a solver that restarts only when the FMU says the continuous states changed (fmusim's
//!   rule) integrates the closed loop as correctly as one that restarts at every event: each
//!   controller sample reports it; the plant's sensor samples, which change outputs only, not.

mod fmi2_common;

use fmi2_common::me::{EventKind, MeDriver, Restart};
use fmi2_common::Fmu;
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::closed_loop::ClosedLoopModel;
use pneumatic_robot::models::controller::ControllerModel;
use pneumatic_robot::models::plant::PlantModel;

const FLOWS: [f64; 3] = [1e-3, -5e-4, 0.0];
const RTOL: f64 = 1e-10;

fn set_flows(fmu: &Fmu, mdot: [f64; 3]) {
    let vrs = [fmu.vr("mdot[1]"), fmu.vr("mdot[2]"), fmu.vr("mdot[3]")];
    assert_eq!(fmu.set_reals(&vrs, &mdot), fmi2OK, "{:?}", fmu.errors());
}

fn phi(fmu: &Fmu) -> [f64; 2] {
    [fmu.get("phi[1]"), fmu.get("phi[2]")]
}

/// Steps `cs` (communication step `h`, `n` steps) and integrates the ME instance of `d` to the
/// same communication points, comparing phi there: the largest difference and the largest
/// |phi| of the CS instance, rad.
fn cs_against_me(cs: &Fmu, d: &mut MeDriver, h: f64, n: usize) -> (f64, f64) {
    let mut max_diff: f64 = 0.0;
    let mut moved: f64 = 0.0;
    for k in 0..n {
        assert_eq!(cs.step(k as f64 * h, h), fmi2OK, "{:?}", cs.errors());
        d.advance_to((k + 1) as f64 * h);
        let (a, b) = (phi(cs), phi(d.fmu));
        for j in 0..2 {
            max_diff = max_diff.max((a[j] - b[j]).abs());
            moved = moved.max(a[j].abs());
        }
    }
    (max_diff, moved)
}

/// Runs the plant in CS and in ME, comparing phi at every communication point.
#[test]
fn plant_me_matches_plant_cs() {
    let decl = PlantModel::declaration();
    let start = [("plant.noise.enabled", 0.0), ("plant.solver.rtol", RTOL)];
    let (h, n) = (1e-3, 500);
    let cs = Fmu::new(decl);
    assert_eq!(cs.setup_experiment(None, 0.0, None), fmi2OK);
    for (name, v) in start {
        cs.set_any(name, v);
    }
    set_flows(&cs, FLOWS);
    assert_eq!(cs.enter_initialization_mode(), fmi2OK);
    assert_eq!(cs.exit_initialization_mode(), fmi2OK);
    let me = Fmu::new_me(decl);
    assert_eq!(me.setup_experiment(None, 0.0, None), fmi2OK);
    set_flows(&me, FLOWS);
    let mut d = MeDriver::start(&me, 0.0, &start, RTOL);
    assert_eq!(phi(&cs), phi(&me), "the same start");
    let (max_diff, moved) = cs_against_me(&cs, &mut d, h, n);
    println!(
        "plant ME vs CS over {} s (mdot = {FLOWS:?} kg/s, rtol {RTOL:e}): max |dphi| = {max_diff:.3e} rad (|phi| up to {moved:.3} rad); ME: {} steps, {} rejected, {} events",
        n as f64 * h,
        d.steps,
        d.rejected,
        d.events.len()
    );
    assert!(moved > 0.01, "the plate moved ({moved} rad)");
    assert!(max_diff <= 1e-6, "max |dphi| = {max_diff:e} rad");
    // The sensor samples are time events on the grid of plant.sensor.Ts (1e-4 s by default).
    assert!(d.events.iter().filter(|e| e.kind == EventKind::Time).count() >= 4999);
}

#[test]
fn closed_loop_me_matches_closed_loop_cs() {
    let decl = ClosedLoopModel::declaration();
    // The closed loop in CS with the adaptive integrator at the driver's tolerance (its fixed
    // step per sample has its own bound, tests/closed_loop_integrator.rs).
    let start = [
        ("plant.noise.enabled", 0.0),
        ("plant.sensor.delay", 0.0),
        ("plant.solver.rtol", RTOL),
        ("plant.solver.fixed_step", 0.0),
    ];
    let (h, n) = (1e-3, 200);
    let cs = Fmu::new(decl);
    cs.init(&start);
    let me = Fmu::new_me(decl);
    let mut d = MeDriver::start(&me, 0.0, &start, RTOL);
    let (max_diff, moved) = cs_against_me(&cs, &mut d, h, n);
    println!(
        "closed loop ME vs CS over {} s (noise off, no sensor delay, rtol {RTOL:e}): max |dphi| = {max_diff:.3e} rad (|phi| up to {moved:.3} rad); ME: {} steps, {} rejected, {} events",
        n as f64 * h,
        d.steps,
        d.rejected,
        d.events.len()
    );
    assert!(moved > 1e-3, "the plate moved ({moved} rad)");
    assert!(max_diff <= 1e-6, "max |dphi| = {max_diff:e} rad");
}

fn pressures(fmu: &Fmu) -> [f64; 3] {
    [fmu.get("p[1]"), fmu.get("p[2]"), fmu.get("p[3]")]
}

/// The closed loop (noise off, no sensor delay) in ME with a driver restarting as `restart`
/// says, against the CS run with the adaptive integrator at a tight tolerance, over 20 ms of
/// S1 (its start-up, with the flows changing most from sample to sample): the largest pressure
/// and angle differences at the 0.1 ms communication points, and the restarts the FMU asked for.
fn closed_loop_me_error(restart: Restart) -> (f64, f64, usize) {
    let decl = ClosedLoopModel::declaration();
    let start = [
        ("plant.noise.enabled", 0.0),
        ("plant.sensor.delay", 0.0),
        ("plant.solver.rtol", 1e-10),
        ("plant.solver.fixed_step", 0.0),
    ];
    let (h, n) = (1e-4, 200);
    let cs = Fmu::new(decl);
    cs.init(&start);
    let me = Fmu::new_me(decl);
    let mut d = MeDriver::start_with(&me, 0.0, &start, 1e-8, restart);
    let (mut dp, mut dphi): (f64, f64) = (0.0, 0.0);
    for k in 0..n {
        assert_eq!(cs.step(k as f64 * h, h), fmi2OK, "{:?}", cs.errors());
        d.advance_to((k + 1) as f64 * h);
        let (a, b) = (pressures(&cs), pressures(&me));
        dp = (0..3).map(|i| (a[i] - b[i]).abs()).fold(dp, f64::max);
        let (a, b) = (phi(&cs), phi(&me));
        dphi = (0..2).map(|j| (a[j] - b[j]).abs()).fold(dphi, f64::max);
    }
    println!(
        "closed loop ME ({restart:?}) vs CS, 20 ms, noise and delay off: max |dp| = {dp:.3e} Pa, max |dphi| = {dphi:.3e} rad; {} restarts requested",
        d.restarts_requested
    );
    (dp, dphi, d.restarts_requested)
}

#[test]
fn a_solver_restarted_only_when_told_integrates_the_closed_loop_as_the_cs_reference() {
    let (dp, dphi, requested) = closed_loop_me_error(Restart::OnlyWhenTold);
    // Every controller sample in (0, 20 ms] asks for the restart (and the first, at t = 0).
    assert!((200..=201).contains(&requested), "{requested} restarts requested");
    let (dp_fresh, dphi_fresh, _) = closed_loop_me_error(Restart::EveryStep);
    assert!(dp <= 1.0 && dphi <= 1e-8, "{dp} Pa, {dphi} rad");
    assert!(dp <= 2.0 * dp_fresh.max(1e-3) && dphi <= 2.0 * dphi_fresh.max(1e-12));
    // Without the restarts, a step begun before a sample carries the old flows' derivative
    // past it: the error the flag removes (fmusim measured 136 Pa without it).
    let (dp_stale, _, _) = closed_loop_me_error(Restart::Never);
    assert!(
        dp_stale > 20.0 * dp.max(0.05),
        "{dp_stale} Pa without restarts against {dp} Pa"
    );
}

#[test]
fn the_plant_asks_no_restart_at_its_sensor_samples() {
    let decl = PlantModel::declaration();
    let start = [("plant.noise.enabled", 0.0), ("plant.solver.rtol", RTOL)];
    let me = Fmu::new_me(decl);
    assert_eq!(me.setup_experiment(None, 0.0, None), fmi2OK);
    set_flows(&me, FLOWS);
    let mut d = MeDriver::start_with(&me, 0.0, &start, 1e-8, Restart::OnlyWhenTold);
    d.advance_to(0.02);
    let sensor_samples = d.events.iter().filter(|e| e.kind == EventKind::Time).count();
    assert!(sensor_samples >= 199, "{sensor_samples} sensor samples");
    assert_eq!(d.restarts_requested, 0);
}

#[test]
fn continuous_sensors_announce_no_time_event_and_measure_the_true_values() {
    let decl = PlantModel::declaration();
    let me = Fmu::new_me(decl);
    assert_eq!(me.setup_experiment(None, 0.0, None), fmi2OK);
    set_flows(&me, FLOWS);
    let mut d = MeDriver::start(&me, 0.0, &[("plant.sensor.continuous", 1.0)], 1e-8);
    assert_eq!(d.next_time_event, None, "nextEventTimeDefined is false");
    let (status, info) = {
        assert_eq!(me.enter_event_mode(), fmi2OK);
        let r = me.new_discrete_states();
        assert_eq!(me.enter_continuous_time_mode(), fmi2OK);
        r
    };
    assert_eq!(status, fmi2OK);
    assert_eq!(info.nextEventTimeDefined, fmi2False);
    for k in 1..=20 {
        d.advance_to(k as f64 * 5e-3);
        assert_eq!(d.next_time_event, None);
        for (meas, truth) in [
            ("dX10_meas", "dX10"),
            ("dX11_meas", "dX11"),
            ("p_meas[1]", "p[1]"),
            ("p_meas[2]", "p[2]"),
            ("p_meas[3]", "p[3]"),
        ] {
            assert_eq!(me.get(meas), me.get(truth), "{meas} at t = {}", d.t);
        }
    }
    assert!(d.events.iter().all(|e| e.kind == EventKind::Initial), "{:?}", d.events);
    assert!(me.get("dX10").abs() > 1e-5, "the plate moved");
}

/// The controller in ME: a time event at each k·ctrl.Ts. Between events the outputs hold the
/// last sample; at t_(k+1), before the event there, they equal the CS controller's after
/// fmi2DoStep(t_k, ctrl.Ts) with the same inputs.
#[test]
fn controller_time_events_are_on_the_sample_grid_and_match_cs() {
    let decl = ControllerModel::declaration();
    let cs = Fmu::new(decl);
    let me = Fmu::new_me(decl);
    assert_eq!(me.nx(), 0);
    assert_eq!(me.ni(), 0);
    let ts = me.decl.by_name("ctrl.Ts").unwrap().start.unwrap();
    let inputs: Vec<u32> = [
        "dX10_meas",
        "dX11_meas",
        "p_meas[1]",
        "p_meas[2]",
        "p_meas[3]",
        "phi_ref[1]",
    ]
    .iter()
    .map(|n| me.vr(n))
    .collect();
    let u = |k: usize| {
        let x = k as f64 * 0.01;
        [
            1e-4 * x.sin(),
            -5e-5 * (0.7 * x).cos(),
            4.4e5 + 2e3 * x.sin(),
            4.5e5,
            4.45e5 - 1e3 * x.cos(),
            0.05 * (0.3 * x).sin(),
        ]
    };
    let outputs: Vec<u32> = me
        .decl
        .variables
        .iter()
        .filter(|v| v.causality == pneumatic_robot::declaration::variables::Causality::Output)
        .map(|v| v.value_reference)
        .collect();
    let read = |f: &Fmu| {
        let mut v = vec![0.0; outputs.len()];
        assert_eq!(f.get_reals(&outputs, &mut v), fmi2OK, "{:?}", f.errors());
        v
    };
    // Both: the inputs of sample 0 before initialisation ends (the Kalman filter starts from
    // them); ME then has the first event iteration.
    for f in [&cs, &me] {
        assert_eq!(f.setup_experiment(None, 0.0, None), fmi2OK);
        assert_eq!(f.enter_initialization_mode(), fmi2OK);
        assert_eq!(f.set_reals(&inputs, &u(0)), fmi2OK);
        assert_eq!(f.exit_initialization_mode(), fmi2OK);
    }
    let (status, info) = me.new_discrete_states();
    assert_eq!(status, fmi2OK);
    assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
    assert_eq!(info.nextEventTimeDefined, fmi2True);
    assert_eq!(info.nextEventTime, ts, "the first event after the one at 0");
    assert_eq!(me.enter_continuous_time_mode(), fmi2OK);
    let n = 500;
    let mut next = info.nextEventTime;
    for k in 0..n {
        // CS: the inputs of sample k, held over one step of ctrl.Ts.
        assert_eq!(cs.set_reals(&inputs, &u(k)), fmi2OK);
        assert_eq!(cs.step(k as f64 * ts, ts), fmi2OK, "{:?}", cs.errors());
        // ME: the solver reaches the next time event; the outputs there (before the event)
        // hold sample k. They are compared at the CS instance's time t_k + Ts (the desired
        // angles are a function of the time, and t_k + Ts may differ from (k+1)·Ts by an ulp).
        let t = (k + 1) as f64 * ts;
        assert_eq!(next.to_bits(), t.to_bits(), "time event {} at exactly (k+1)·Ts", k + 1);
        assert_eq!(me.set_time(0.5 * (k as f64 * ts + t)), fmi2OK);
        assert_eq!(me.set_time(k as f64 * ts + ts), fmi2OK);
        let (status, enter, _) = me.completed_integrator_step();
        assert_eq!((status, enter), (fmi2OK, fmi2False));
        let (a, b) = (read(&cs), read(&me));
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "{} at t = {t}: CS {x}, ME {y}",
                me.decl.variables[outputs[i] as usize].name
            );
        }
        // The event at t runs sample k + 1 on its inputs.
        assert_eq!(me.set_time(next), fmi2OK);
        assert_eq!(me.enter_event_mode(), fmi2OK);
        assert_eq!(me.set_reals(&inputs, &u(k + 1)), fmi2OK);
        let (status, info) = me.new_discrete_states();
        assert_eq!(status, fmi2OK, "{:?}", me.errors());
        assert_eq!(info.nextEventTimeDefined, fmi2True);
        next = info.nextEventTime;
        assert_eq!(me.enter_continuous_time_mode(), fmi2OK);
    }
    // The generic driver sees the same grid.
    let me2 = Fmu::new_me(decl);
    let mut d = MeDriver::start(&me2, 0.0, &[], 1e-8);
    d.advance_to(50.0 * ts);
    let times: Vec<f64> = d.events.iter().map(|e| e.time).collect();
    let grid: Vec<f64> = (0..=50).map(|k| k as f64 * ts).collect();
    assert_eq!(times, grid);
    for (at, te) in &d.announced {
        let k = (te / ts).round();
        assert_eq!(te.to_bits(), (k * ts).to_bits(), "announced at {at}: {te}");
    }
    println!("controller ME: {n} time events exactly at k·ctrl.Ts = k·{ts} s, outputs bit-identical to CS");
}

/// d der(omega_j) / d x_m at the driver's current state, by a one-sided difference of size
/// `delta` (towards `sign`), through fmi2SetContinuousStates / fmi2GetDerivatives.
fn slope(fmu: &Fmu, x: &[f64], m: usize, j: usize, delta: f64) -> f64 {
    let base = {
        assert_eq!(fmu.set_continuous_states(x), fmi2OK);
        fmu.derivatives()[2 + j]
    };
    let mut y = x.to_vec();
    y[m] += delta;
    assert_eq!(fmu.set_continuous_states(&y), fmi2OK);
    let moved = fmu.derivatives()[2 + j];
    assert_eq!(fmu.set_continuous_states(x), fmi2OK);
    (moved - base) / delta
}

/// A plate driven into its end stop: indicator j (phi_stop - |phi_j|) changes sign at the
/// located event, where |phi_j| = phi_stop and the end-stop spring starts acting: the stiffness
/// d der(omega_j)/d phi_j jumps by about -k_stop/I_j there.
#[test]
fn the_end_stop_indicator_changes_sign_where_the_stop_starts_acting() {
    let decl = PlantModel::declaration();
    let me = Fmu::new_me(decl);
    assert_eq!(me.setup_experiment(None, 0.0, None), fmi2OK);
    set_flows(&me, [1e-2, -1e-2, -1e-2]);
    let mut d = MeDriver::start(&me, 0.0, &[("plant.noise.enabled", 0.0)], 1e-8);
    let phi_stop = me.get("plant.stop.phi");
    let mut t = 0.0;
    while d
        .state_events()
        .iter()
        .all(|e| e.kind != EventKind::State(vec![0]) && e.kind != EventKind::State(vec![1]))
    {
        t += 1e-3;
        assert!(t < 2.0, "no end-stop event within 2 s: phi = {:?}", phi(&me));
        d.advance_to(t);
    }
    let event = d
        .state_events()
        .into_iter()
        .find(|e| matches!(&e.kind, EventKind::State(v) if v.contains(&0) || v.contains(&1)))
        .cloned()
        .unwrap();
    let EventKind::State(which) = &event.kind else {
        unreachable!()
    };
    let j = which[0];
    assert!(event.z_before[j] > 0.0 && event.z_after[j] <= 0.0, "{event:?}");
    // Bring the FMU back to the event: the states at the event time.
    let mut probe = Fmu::new_me(decl);
    assert_eq!(probe.setup_experiment(None, 0.0, None), fmi2OK);
    set_flows(&probe, [1e-2, -1e-2, -1e-2]);
    let mut p = MeDriver::start(&probe, 0.0, &[("plant.noise.enabled", 0.0)], 1e-8);
    p.advance_to(event.time);
    let x = p.x.clone();
    assert!(
        (x[j].abs() - phi_stop).abs() < 1e-7,
        "|phi_{}| = {} at the event, phi_stop = {phi_stop}",
        j + 1,
        x[j].abs()
    );
    // Stiffness on the two sides of the stop (the state moved to just inside / just beyond).
    let side = x[j].signum();
    let mut inside = x.clone();
    inside[j] = side * (phi_stop - 1e-4);
    let mut beyond = x.clone();
    beyond[j] = side * (phi_stop + 1e-4);
    let k_inside = slope(&probe, &inside, j, j, -side * 1e-6);
    let k_beyond = slope(&probe, &beyond, j, j, side * 1e-6);
    let k_stop = me.get("plant.stop.k");
    let inertia = me.get(&format!("plant.I{}", j + 1));
    println!(
        "end stop: indicator {j} changed sign at t = {:.10} s, |phi| - phi_stop = {:.2e} rad; stiffness inside {k_inside:.4e}, beyond {k_beyond:.4e} (k_stop / I = {:.4e})",
        event.time,
        x[j].abs() - phi_stop,
        k_stop / inertia
    );
    assert!(
        (k_inside - k_beyond) > 0.1 * k_stop / inertia,
        "the stop stiffens the joint beyond phi_stop"
    );
    probe.free();
}

/// A muscle going slack: indicator 2 + i (the characteristic force F_i) changes sign at the
/// located event, and from there on the plate no longer feels p_i (d der(omega)/d p_i = 0).
#[test]
fn the_slack_indicator_changes_sign_where_the_muscle_stops_pulling() {
    let decl = PlantModel::declaration();
    let me = Fmu::new_me(decl);
    assert_eq!(me.setup_experiment(None, 0.0, None), fmi2OK);
    // Empty muscle 1 fast: its force falls through zero.
    let flows = [-1e-2, 2e-3, 2e-3];
    set_flows(&me, flows);
    let mut d = MeDriver::start(&me, 0.0, &[("plant.noise.enabled", 0.0)], 1e-8);
    let mut t = 0.0;
    let found = |d: &MeDriver| {
        d.state_events()
            .into_iter()
            .find(|e| matches!(&e.kind, EventKind::State(v) if v.iter().any(|&i| (2..5).contains(&i))))
            .cloned()
    };
    while found(&d).is_none() {
        t += 1e-3;
        assert!(t < 2.0, "no slack event within 2 s: F = {}", me.get("F[1]"));
        d.advance_to(t);
    }
    let event = found(&d).unwrap();
    let EventKind::State(which) = &event.kind else {
        unreachable!()
    };
    let i = which.iter().copied().find(|i| (2..5).contains(i)).unwrap() - 2;
    assert!(event.z_before[2 + i] > 0.0 && event.z_after[2 + i] <= 0.0, "{event:?}");
    // Replay to the event and look at both sides.
    let probe = Fmu::new_me(decl);
    assert_eq!(probe.setup_experiment(None, 0.0, None), fmi2OK);
    set_flows(&probe, flows);
    let mut p = MeDriver::start(&probe, 0.0, &[("plant.noise.enabled", 0.0)], 1e-8);
    p.advance_to(event.time);
    let force = probe.get(&format!("F[{}]", i + 1));
    let x = p.x.clone();
    let dp = 2e3; // Pa: F changes by f1·dp, well beyond the rounding of the event
    let mut taut = x.clone();
    taut[4 + i] += dp;
    let mut slack = x.clone();
    slack[4 + i] -= dp;
    let sens = |y: &[f64]| {
        (0..2)
            .map(|j| slope(&probe, y, 4 + i, j, 10.0).abs())
            .fold(0.0, f64::max)
    };
    let (s_taut, s_slack) = (sens(&taut), sens(&slack));
    println!(
        "slack muscle {}: indicator {} changed sign at t = {:.10} s, F = {force:.3e} N there; |d der(omega)/d p| taut {s_taut:.3e}, slack {s_slack:.3e}",
        i + 1,
        2 + i,
        event.time
    );
    assert!(force.abs() < 1e-3, "F[{}] = {force} N at the event", i + 1);
    assert!(s_taut > 0.0, "a taut muscle's pressure acts on the plate");
    assert_eq!(s_slack, 0.0, "a slack muscle's pressure does not");
}

/// fmi2SetTime alone (no state change) and the time events of the plant: the sensor samples.
#[test]
fn plant_time_events_are_the_sensor_samples() {
    let me = Fmu::new_me(PlantModel::declaration());
    let mut d = MeDriver::start(&me, 0.0, &[("plant.sensor.delay", 0.0)], 1e-8);
    let ts = me.get("plant.sensor.Ts");
    d.advance_to(20.0 * ts);
    let times: Vec<f64> = d
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Time)
        .map(|e| e.time)
        .collect();
    let grid: Vec<f64> = (1..=20).map(|k| k as f64 * ts).collect();
    assert_eq!(times, grid);
}
