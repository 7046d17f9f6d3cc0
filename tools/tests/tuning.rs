//! `cargo xtask tune`'s search (`pneumatic_robot_tools::tuning::tune`): from deliberately bad
//! poles it finds gains that meet the S1 target, on a short horizon with a small swarm.

use pneumatic_robot::control::controller::{ControlLaw, ControllerSettings};
use pneumatic_robot_tools::tuning::{
    law_gains, run_case, tune, Case, CostOptions, Scenario, SwarmOptions, ANGLE_TARGET, LAWS,
};
use std::sync::atomic::{AtomicU64, Ordering};

#[test]
fn tuning_repairs_bad_flatness_poles_on_a_short_horizon() {
    // lambda_phi = 60 1/s is about a quarter of the paper's pole: the error dynamics
    // e'' + 2λe' + λ²e = d/J (eq. 32) pass a slow disturbance d (friction-estimate error,
    // inertia mismatch) with the static gain 1/(J λ²), 14 times that of λ = 225 1/s; with
    // lambda_F = 200 1/s the force loop lags too. The start misses the 2e-4 rad target.
    let bad = ControllerSettings {
        lambda_phi: 60.0,
        lambda_f: 200.0,
        ..Default::default()
    };
    let options = CostOptions {
        scenarios: vec![Scenario::S1],
        model_error: false,
        horizon: 1.5,
        chattering_limit: None,
        stability_check: false,
    };
    let swarm = SwarmOptions {
        particles: 6,
        iterations: 5,
        seed: 3,
    };
    let evaluations = AtomicU64::new(0);
    let tuned = tune(&bad, law_gains(ControlLaw::Flatness), &options, &swarm, &|| {
        evaluations.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    let window = Case::nominal(Scenario::S1, true).with_stop_time(options.horizon);
    let before = run_case(&bad, &window).unwrap();
    let after = run_case(&tuned.settings, &window).unwrap();
    println!("before {before:?}\nafter {after:?}\ntuned {:?}", tuned.settings);
    // The starting point misses the docs/model.md §5 target; the tuned gains meet it, with pressures in
    // [1, 8] bar and no slack muscle.
    assert!(before.angle_rms > 2.0 * ANGLE_TARGET, "{before:?}");
    assert!(after.angle_rms <= ANGLE_TARGET, "{after:?}");
    assert!(after.p_min >= 1e5 && after.p_max <= 8e5, "{after:?}");
    assert_eq!(after.slack_fraction, 0.0);
    // The reported cost is the cost of the reported gains, and below the start's.
    assert!(tuned.cost < tuned.start_cost);
    assert!((tuned.cost - after.cost()).abs() <= 1e-12 * tuned.cost.max(1.0));
    // Every evaluation of the swarm was counted: the initial swarm and one per particle and
    // iteration.
    assert_eq!(evaluations.load(Ordering::Relaxed), 6 * (5 + 1));
    assert_eq!(tuned.evaluations, 36);
    // The tuned gains stay within their bounds.
    for g in law_gains(ControlLaw::Flatness) {
        let v = (g.get)(&tuned.settings);
        assert!(
            (g.lower * (1.0 - 1e-12)..=g.upper * (1.0 + 1e-12)).contains(&v),
            "{g:?}: {v}"
        );
    }
}

/// Every gain the tuner searches names a tunable parameter of the closed-loop FMU, whose
/// declared unit is the gain's unit in docs/model.md §4/§4.1 (the tuner prints the declaration's).
#[test]
fn the_tuned_gains_are_tunable_parameters_of_the_fmu_with_their_units() {
    use pneumatic_robot::declaration::variables::{Causality, Variability};
    use pneumatic_robot::fmi::FmuModel;
    use pneumatic_robot::models::closed_loop::ClosedLoopModel;
    let expected = [
        ("ctrl.lambda_phi", "1/s"),
        ("ctrl.lambda_F", "1/s"),
        ("ctrl.smc.c", "1/s"),
        ("ctrl.smc.k", "rad/s2"),
        ("ctrl.smc.boundary", "rad/s"),
        ("ctrl.smc.k_F", "N/s"),
        ("ctrl.smc.boundary_F", "N"),
        ("ctrl.bs.k1", "1/s"),
        ("ctrl.bs.k2", "1/s"),
        ("ctrl.bs.k3", "1/s"),
    ];
    let gains: Vec<_> = LAWS.iter().flat_map(|&law| law_gains(law).iter()).collect();
    assert_eq!(gains.len(), expected.len());
    let decl = ClosedLoopModel::declaration();
    for (gain, (name, unit)) in gains.iter().zip(expected) {
        assert_eq!(gain.name, name);
        let v = decl.by_name(name).unwrap_or_else(|| panic!("{name} is not declared"));
        assert_eq!(
            (v.causality, v.variability),
            (Causality::Parameter, Variability::Tunable),
            "{name}"
        );
        assert_eq!(gain.unit(), unit, "{name}");
    }
    // `--law` takes the `ctrl.law` codes: one past the last is refused.
    assert!(ControlLaw::try_from(LAWS.len() as i32).is_err());
}
