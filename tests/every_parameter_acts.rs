//! No dead parameters (a parameter that changes nothing misleads its user): for every FMU and every parameter it declares
//! (Real, Integer, Boolean), setting a different legal value changes at least one output or
//! calculated parameter, in a scenario where the parameter matters, against the same scenario
//! with the default value. The parameters are enumerated from the declarations, so a parameter
//! added without effect fails here; the parameter's own value (and every other parameter) is
//! never compared, so reading a value back cannot pass.

mod fmi2_common;

use fmi2_common::Fmu;
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variable};
use pneumatic_robot::models::all_declarations;
use std::collections::HashMap;

const PLANT: &str = "PneumaticRobotPlant";
const CONTROLLER: &str = "PneumaticRobotController";
const CLOSED_LOOP: &str = "PneumaticRobot";

/// Simulated time per run and communication step (a whole multiple of every `ctrl.Ts` below).
const DURATION: f64 = 0.1;
const STEP: f64 = 1e-3;
const STEPS: usize = (DURATION / STEP) as usize;

/// A change smaller than this, relative to the largest magnitude the output takes in either
/// run, is rounding, not an effect.
const RELATIVE_EFFECT: f64 = 1e-9;

/// Start values every run of an FMU begins from (both the default and the changed run).
fn base_context(model_identifier: &str) -> &'static [(&'static str, f64)] {
    match model_identifier {
        // Muscle 1 fills and muscle 2 vents at 1 g/s: the plate moves (inertia, friction,
        // gravity act) and the pressures cross 6 and 3 bar within the run (docs/model.md §3.3 limits).
        PLANT => &[("mdot[1]", 1e-3), ("mdot[2]", -1e-3)],
        // Pressures near the equilibrium of 50 N and a tilted plate (phi ≈ (0.06, −0.03) rad,
        // so gravity acts, docs/model.md §3.4): the flows stay below the valve limit.
        CONTROLLER => &[
            ("p_meas[1]", 4.4e5),
            ("p_meas[2]", 4.5e5),
            ("p_meas[3]", 4.6e5),
            ("dX10_meas", -2e-3),
            ("dX11_meas", 1e-3),
        ],
        // Scenario S1 (docs/model.md §5): the closed-loop defaults.
        _ => &[],
    }
}

/// Inputs changed halfway through every run: the controller FMU's measurements move, so that
/// rate filters and the inverse kinematics' range check see a changing angle (phi1 ≈ 0.23 rad);
/// the external reference steps, which only the prefilter of `ctrl.traj.mode = 0` sees (it
/// starts at rest on the initial reference).
fn halfway_inputs(model_identifier: &str) -> &'static [(&'static str, f64)] {
    match model_identifier {
        CONTROLLER => &[("dX10_meas", -8e-3), ("p_meas[1]", 4.2e5), ("phi_ref[1]", 0.1)],
        CLOSED_LOOP => &[("phi_ref[1]", 0.1)],
        _ => &[],
    }
}

/// How a parameter is exercised: the value to set instead of the default, and start values
/// (on top of the base context, in both runs) that put it to work.
struct Case {
    /// Full parameter name.
    name: &'static str,
    /// The FMU this case is for; `None`: every FMU that declares the parameter.
    fmu: Option<&'static str>,
    /// `None`: the generic rule of [`alternative_value`].
    value: Option<f64>,
    context: &'static [(&'static str, f64)],
}

const fn case(name: &'static str, value: f64) -> Case {
    Case {
        name,
        fmu: None,
        value: Some(value),
        context: &[],
    }
}

const fn in_context(name: &'static str, value: Option<f64>, context: &'static [(&'static str, f64)]) -> Case {
    Case {
        name,
        fmu: None,
        value,
        context,
    }
}

const fn only_in(
    fmu: &'static str,
    name: &'static str,
    value: Option<f64>,
    context: &'static [(&'static str, f64)],
) -> Case {
    Case {
        name,
        fmu: Some(fmu),
        value,
        context,
    }
}

/// Physical parameters with default 0 (the generic rule scales the default), declared by both
/// the plant (`plant.*`) and the controller's model (`ctrl.model.*`), with the value to set:
/// sensor and joint offsets of 2 mm (z_t; the base and top points of X10 in x and z, of X11 in
/// y and z), and volume compliances of the order of aV0 over powers of dl ≈ 0.02 m.
fn shared_zero_defaults() -> Vec<(String, f64)> {
    let mut parameters = vec![("z_t".to_string(), 2e-3)];
    for (sensor, axes) in [("X10", [1, 3]), ("X11", [2, 3])] {
        for point in ["base", "top"] {
            parameters.extend(axes.map(|k| (format!("{sensor}.{point}[{k}]"), 2e-3)));
        }
    }
    let compliances = [("volume.aV1", 1e-10), ("volume.aV2", 5e-9), ("volume.aV3", 2e-7)];
    parameters.extend(compliances.map(|(name, value)| (name.to_string(), value)));
    parameters
}

/// All eight waypoints visited within the run: 10 ms moves, no holds, from t = 0.
const WAYPOINT_RUN: &[(&str, f64)] = &[
    ("ctrl.traj.mode", 3.0),
    ("ctrl.traj.wp.count", 8.0),
    ("ctrl.traj.wp.start", 0.0),
    ("ctrl.traj.wp.move_time", 0.01),
    ("ctrl.traj.wp.hold_time", 0.0),
];
const MULTI_SINE: &[(&str, f64)] = &[("ctrl.traj.mode", 2.0)];
/// Plant FMU: commands close to the valve limit of 14.7 g/s; the plate is driven to an end stop.
const LARGE_FLOWS: &[(&str, f64)] = &[("mdot[1]", 0.0145), ("mdot[2]", -0.0145)];
/// The ISO 6358 valve (docs/model.md §3.3) with commands beyond what it passes: filling from 8 bar into
/// 4.45 bar passes 13.6 g/s, venting from 4.45 bar is choked at 8.3 g/s. In the closed loop
/// S1's initial step commands the saturated 14.7 g/s.
const ISO_VALVE: &[(&str, f64)] = &[("plant.valve.model", 1.0)];
/// The same for the plant FMU, with the large flows as commands.
const ISO_VALVE_PLANT: &[(&str, f64)] = &[("plant.valve.model", 1.0), ("mdot[1]", 0.0145), ("mdot[2]", -0.0145)];
/// End stops moved to 0.1 rad (plant FMU, driven there by large flows) and 0.05 rad (closed
/// loop, where S1 asks for 0.12 rad within the run).
const IN_END_STOP_PLANT: &[(&str, f64)] = &[("plant.stop.phi", 0.1), ("mdot[1]", 0.0145), ("mdot[2]", -0.0145)];
const IN_END_STOP_LOOP: &[(&str, f64)] = &[("plant.stop.phi", 0.05)];
/// The other control laws of docs/model.md §4.1, and the controller's full rigid-body model (where
/// I3 enters, through the mass matrix and the Coriolis terms).
const SLIDING_MODE: &[(&str, f64)] = &[("ctrl.law", 1.0)];
const BACKSTEPPING: &[(&str, f64)] = &[("ctrl.law", 2.0)];
const FULL_DYNAMICS: &[(&str, f64)] = &[("ctrl.model.full_dynamics", 1.0)];

fn cases() -> Vec<Case> {
    let mut cases = vec![
        // 5 would add waypoint 5 = (0, 0) where waypoint 4 already is; 3 stops at (0.05, 0.05).
        in_context("ctrl.traj.wp.count", Some(3.0), WAYPOINT_RUN),
        // Plant set-up.
        case("plant.phi_start[1]", 0.05),
        case("plant.phi_start[2]", -0.05),
        in_context("plant.p_start[1]", Some(2e5), &[("plant.init.equilibrium", 0.0)]),
        in_context("plant.p_start[2]", Some(2e5), &[("plant.init.equilibrium", 0.0)]),
        in_context("plant.p_start[3]", Some(2e5), &[("plant.init.equilibrium", 0.0)]),
        case("plant.sensor.Ts", 2e-4),
        // Tighter: the default already accepts one step per communication step of the plant;
        // the closed loop integrates with its fixed step unless that is switched off.
        only_in(PLANT, "plant.solver.rtol", Some(1e-10), &[]),
        only_in(
            CLOSED_LOOP,
            "plant.solver.rtol",
            Some(1e-10),
            &[("plant.solver.fixed_step", 0.0)],
        ),
        only_in(CLOSED_LOOP, "plant.solver.fixed_step", None, &[]),
        // Supply and exhaust limits the pressures reach within the run.
        case("plant.p_max", 4.6e5),
        only_in(PLANT, "plant.p_min", Some(3e5), &[]),
        // Just below the equilibrium start at 4.45 bar: S1's initial step vents a muscle.
        only_in(CLOSED_LOOP, "plant.p_min", Some(4.3e5), &[]),
        in_context(
            "plant.valve.dp_taper",
            Some(5e4),
            &[("plant.p_max", 4.6e5), ("plant.p_min", 3e5)],
        ),
        only_in(PLANT, "plant.valve.model", None, LARGE_FLOWS),
        only_in(PLANT, "plant.valve.C", None, ISO_VALVE_PLANT),
        only_in(PLANT, "plant.valve.b_cr", None, ISO_VALVE_PLANT),
        only_in(PLANT, "plant.valve.rho0", None, ISO_VALVE_PLANT),
        only_in(PLANT, "plant.valve.T0", None, ISO_VALVE_PLANT),
        only_in(CLOSED_LOOP, "plant.valve.C", None, ISO_VALVE),
        only_in(CLOSED_LOOP, "plant.valve.b_cr", None, ISO_VALVE),
        only_in(CLOSED_LOOP, "plant.valve.rho0", None, ISO_VALVE),
        only_in(CLOSED_LOOP, "plant.valve.T0", None, ISO_VALVE),
        only_in(PLANT, "plant.valve.mdot_max", Some(0.01), LARGE_FLOWS),
        // Below the controller's own saturation at ctrl.model.valve.mdot_max = 14.7 g/s, which
        // S1's initial step reaches.
        only_in(CLOSED_LOOP, "plant.valve.mdot_max", Some(0.01), &[]),
        only_in(
            CONTROLLER,
            "ctrl.model.valve.mdot_max",
            None,
            &[("p_meas[1]", 1e5), ("p_meas[2]", 1e5)],
        ),
        // End stops (docs/model.md §3.4).
        only_in(PLANT, "plant.stop.phi", Some(0.1), LARGE_FLOWS),
        only_in(PLANT, "plant.stop.k", None, IN_END_STOP_PLANT),
        only_in(PLANT, "plant.stop.d", None, IN_END_STOP_PLANT),
        only_in(CLOSED_LOOP, "plant.stop.phi", Some(0.05), &[]),
        only_in(CLOSED_LOOP, "plant.stop.k", None, IN_END_STOP_LOOP),
        only_in(CLOSED_LOOP, "plant.stop.d", None, IN_END_STOP_LOOP),
        // The inverse kinematics' range check (docs/model.md §4 step 1) with the plate beyond 0.1 rad.
        case("ctrl.model.stop.phi", 0.1),
        // Controller settings.
        case("ctrl.Ts", 2e-4),
        // Above the mean force the force floor asks for during the initial error.
        in_context("ctrl.F_min", Some(200.0), &[("ctrl.F_mean", 10.0)]),
        case("ctrl.F_floor", 30.0),
        case("ctrl.kf.q[1]", 1e-6),
        // Control laws (docs/model.md §4.1).
        in_context("ctrl.smc.c", None, SLIDING_MODE),
        in_context("ctrl.smc.k", None, SLIDING_MODE),
        in_context("ctrl.smc.boundary", None, SLIDING_MODE),
        in_context("ctrl.smc.k_F", None, SLIDING_MODE),
        in_context("ctrl.smc.boundary_F", None, SLIDING_MODE),
        in_context("ctrl.bs.k1", None, BACKSTEPPING),
        in_context("ctrl.bs.k2", None, BACKSTEPPING),
        in_context("ctrl.bs.k3", None, BACKSTEPPING),
        in_context("ctrl.model.I3", None, FULL_DYNAMICS),
        in_context("ctrl.kf.off_tau", None, &[("ctrl.kf.enabled", 0.0)]),
        // Trajectories (docs/model.md §4).
        in_context("ctrl.traj.prefilter_pole", None, &[("ctrl.traj.mode", 0.0)]),
        case("ctrl.traj.phase[1]", 0.3),
        case("ctrl.traj.offset[1]", 0.05),
        case("ctrl.traj.offset[2]", 0.05),
        case("ctrl.traj.phi_limit", 0.1),
        in_context("ctrl.traj.wp.start", Some(0.05), &[("ctrl.traj.mode", 3.0)]),
        in_context(
            "ctrl.traj.wp.move_time",
            None,
            &[("ctrl.traj.mode", 3.0), ("ctrl.traj.wp.start", 0.0)],
        ),
        in_context(
            "ctrl.traj.wp.hold_time",
            Some(0.03),
            &[
                ("ctrl.traj.mode", 3.0),
                ("ctrl.traj.wp.start", 0.0),
                ("ctrl.traj.wp.move_time", 0.02),
                ("ctrl.traj.wp.hold_time", 0.02),
            ],
        ),
    ];
    for axis in 1..=2 {
        for k in 1..=3 {
            for what in ["A", "f"] {
                let name: &'static str = format!("ctrl.traj.ms{axis}.{what}[{k}]").leak();
                cases.push(in_context(name, None, MULTI_SINE));
            }
        }
        for k in 1..=8 {
            let name: &'static str = format!("ctrl.traj.wp.phi{axis}[{k}]").leak();
            cases.push(in_context(name, Some(0.1), WAYPOINT_RUN));
        }
    }
    for (suffix, value) in shared_zero_defaults() {
        for prefix in ["plant.", "ctrl.model."] {
            cases.push(case(format!("{prefix}{suffix}").leak(), value));
        }
    }
    cases
}

/// The value to set when the table gives none: Booleans flipped, Integer codes to the next
/// legal code (the previous one at the top of the declared range), Reals scaled by 1.1.
fn alternative_value(v: &Variable) -> f64 {
    let start = v.start.unwrap_or_else(|| panic!("{} has no start value", v.name));
    match v.var_type {
        VarType::Boolean => 1.0 - start,
        VarType::Integer => {
            if v.max.is_none_or(|max| start + 1.0 <= max) {
                start + 1.0
            } else {
                start - 1.0
            }
        }
        VarType::Real => {
            assert!(
                start != 0.0,
                "{}: default 0, give a legal alternative value in cases()",
                v.name
            );
            let scaled = 1.1 * start;
            if v.max.is_some_and(|max| scaled > max) || v.min.is_some_and(|min| scaled < min) {
                0.9 * start
            } else {
                scaled
            }
        }
    }
}

/// Positions in `Fmu::try_all_values` (Reals, then Integers, then Booleans, each in declaration
/// order) and names of the outputs and calculated parameters.
fn observed(decl: &ModelDeclaration) -> Vec<(usize, &str)> {
    let ordered = [VarType::Real, VarType::Integer, VarType::Boolean]
        .into_iter()
        .flat_map(|ty| decl.variables.iter().filter(move |v| v.var_type == ty));
    ordered
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(k, v)| (k, v.name.as_str()))
        .collect()
}

/// The observed values after initialisation and after every communication step.
fn simulate(decl: &'static ModelDeclaration, start_values: &[(&str, f64)]) -> Vec<Vec<f64>> {
    let fmu = Fmu::new(decl);
    fmu.init(start_values);
    let positions: Vec<usize> = observed(decl).iter().map(|o| o.0).collect();
    let record = |fmu: &Fmu| {
        let all = fmu.try_all_values().expect("get all values");
        positions.iter().map(|&k| all[k]).collect::<Vec<f64>>()
    };
    let mut trace = vec![record(&fmu)];
    let mut t = 0.0;
    for k in 0..STEPS {
        if k == STEPS / 2 {
            for &(name, v) in halfway_inputs(decl.info.model_identifier) {
                fmu.set_any(name, v);
            }
        }
        t = fmu.run(t, STEP, 1);
        trace.push(record(&fmu));
    }
    trace
}

/// The largest change of an observed output between two traces, relative to the largest
/// magnitude that output takes in either, with its index.
fn largest_effect(a: &[Vec<f64>], b: &[Vec<f64>]) -> (f64, usize) {
    let n = a[0].len();
    (0..n)
        .map(|i| {
            let scale = a.iter().chain(b).map(|row| row[i].abs()).fold(0.0, f64::max);
            let change = a.iter().zip(b).map(|(x, y)| (x[i] - y[i]).abs()).fold(0.0, f64::max);
            (if scale > 0.0 { change / scale } else { 0.0 }, i)
        })
        .fold((0.0, 0), |best, e| if e.0 > best.0 { e } else { best })
}

#[test]
fn every_parameter_of_every_fmu_changes_an_output() {
    let cases = cases();
    let mut used = vec![false; cases.len()];
    let mut dead = Vec::new();
    let mut total = 0;
    for decl in all_declarations() {
        let id = decl.info.model_identifier;
        let names = observed(decl);
        let mut baselines: HashMap<String, Vec<Vec<f64>>> = HashMap::new();
        let parameters: Vec<&Variable> = decl
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .collect();
        println!(
            "{id}: {} parameters, {} observed outputs",
            parameters.len(),
            names.len()
        );
        for p in &parameters {
            let found = cases
                .iter()
                .position(|c| c.name == p.name && c.fmu.is_none_or(|f| f == id));
            if let Some(k) = found {
                used[k] = true;
            }
            let (value, context) = match found.map(|k| &cases[k]) {
                Some(c) => (c.value.unwrap_or_else(|| alternative_value(p)), c.context),
                None => (alternative_value(p), &[][..]),
            };
            assert_ne!(
                Some(value),
                p.start,
                "{}: the alternative value equals the default",
                p.name
            );
            let mut start: Vec<(&str, f64)> = base_context(id).to_vec();
            start.extend_from_slice(context);
            let baseline = baselines
                .entry(format!("{start:?}"))
                .or_insert_with(|| simulate(decl, &start))
                .clone();
            start.push((p.name.as_str(), value));
            let changed = simulate(decl, &start);
            let (effect, output) = largest_effect(&baseline, &changed);
            let verdict = if effect > RELATIVE_EFFECT { "acts" } else { "DEAD" };
            println!(
                "  {verdict:4} {:32} {:>12.6e} -> {value:<12.6e} largest change {effect:9.2e} in {}",
                p.name,
                p.start.unwrap_or(f64::NAN),
                names[output].1
            );
            if effect <= RELATIVE_EFFECT {
                dead.push(format!("{id}: {}", p.name));
            }
        }
        total += parameters.len();
    }
    let stale: Vec<&str> = cases
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(c, _)| c.name)
        .collect();
    assert!(stale.is_empty(), "table entries for no declared parameter: {stale:?}");
    assert!(
        dead.is_empty(),
        "{} of {total} parameters change no output: {dead:#?}",
        dead.len()
    );
    println!("all {total} parameters of the {} FMUs act", all_declarations().len());
}
