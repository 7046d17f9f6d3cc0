//! Bad inputs from an importer, and what each gets (all three FMUs unless noted). "Error" means
//! fmi2Error plus a message through the logger (category logStatusError) naming the function
//! and the offending argument or variable; the instance is then in the error state (only
//! getters, FMU-state functions, fmi2SetDebugLogging, fmi2Reset and fmi2FreeInstance accepted).
//! A refused call changes nothing.
//!
//! | bad input | answer |
//! |---|---|
//! | NaN, +inf, -inf for any input or parameter (fmi2SetReal) | Error "... is not a finite number; nothing was set" |
//! | ±1e300 for an input | accepted; the physics responds (next rows) |
//! | `mdot[i]` = ±1e300 (plant) | valve saturation: `mdot_eff` stays within ±`plant.valve.mdot_max` (0.0147 kg/s), pressures stay positive (no inflow above p_max = 8 bar, no outflow below p_min = 1 bar; the ideal valve has no backflow, so a closed muscle compressed or expanded by the plate's motion reaches about 10 bar or 0.8 bar), \|phi\| within the end stops (+ their spring deflection), no output NaN |
//! | controller inputs `dX*_meas`, `p_meas`, `phi_ref` = ±1e300 | accepted; inverse kinematics fails (warning, previous angle kept), references are clamped to ±`ctrl.traj.phi_limit` (warning), flows saturate at the valve limit; outputs finite |
//! | ±1e300 for a parameter | either Error at fmi2Enter/ExitInitializationMode naming the parameter, or accepted; a step that then cannot be computed is an Error of fmi2DoStep ("plant integration failed: step size ... too small", "... became non-finite"); never a NaN with fmi2OK |
//! | negative physical constants, zero inertia, zero sample times, ... (`plant.I1 = 0`, `plant.gas.T = -1`, `ctrl.Ts = 0`, `ctrl.model.I1 = 0`, ...) | Error at fmi2EnterInitializationMode (set while instantiated) or fmi2ExitInitializationMode (set in initialisation mode), the message names the parameter with its full name: "fmi2EnterInitializationMode: I1 = 0 must be positive: caused by plant.I1 = 0 (start value 0.0005632583333333332)" |
//! | a tunable parameter the model refuses, set between steps (`plant.friction.b = -1`) | Error of that fmi2SetReal, nothing set |
//! | invalid Integer codes (`ctrl.traj.mode = 9`, `ctrl.traj.wp.count = 9`, `plant.valve.model = 2`, `ctrl.law = 3`) | Error from the fmi2SetInteger, naming the declared range |
//! | communication step size 0, negative, NaN, ±inf | Error "communication step size ... must be positive and finite" |
//! | step size above 1000 s | Error "exceeds the largest supported step" (each ctrl.Ts sample runs inside a step: 1000 s are 1e7 samples) |
//! | step size too small to change the time (1e-300 at t = 1) | Error "too small to advance the time" |
//! | controller: step not a whole multiple of ctrl.Ts | accepted: the samples `k·ctrl.Ts` inside it run (README: controller FMU timing; tests/python/test_controller_steps.py) |
//! | communication point ≠ instance time by more than 1e-9 · max(\|t\|, 1) | Error "does not match the instance's time"; within that (a master's rounding) accepted, and the master's value is adopted |
//! | a step past the stop time given to fmi2SetupExperiment (beyond the same tolerance) | Error "goes past the stop time" (the standard requires it) |
//! | value-reference array NULL (with nvr > 0), value array NULL | Error "vr is NULL but n elements were announced"; nvr = 0 with NULL arrays is fmi2OK |
//! | unknown value reference (≥ number of variables, u32::MAX), or one of the wrong type | Error "unknown value reference ..." / "is of type ..."; in a set of several nothing is set |
//! | fmi2Get/SetString with any value reference | Error "no String variables" |
//! | fmi2SetDebugLogging with unknown, NULL, or a NULL array of categories | Error, settings unchanged |
//! | NULL FMUstate pointers, a state of another instance, a freed state | Error |
//! | fmi2SerializeFMUstate into a buffer that is too small | Error naming both sizes |
//! | fmi2GetStatus & co. with a NULL value | Error |
//! | fmi2GetStatus & co. with a status kind that does not apply | fmi2Discard (nothing written) |
//! | any function with a NULL instance | fmi2Error, nothing logged (no logger known); fmi2FreeInstance(NULL) does nothing |
//! | fmi2Instantiate: NULL callback struct | NULL, message on stderr (no logger) |
//! | fmi2Instantiate: NULL logger function | an instance that works and reports nothing (as the FMI reference FMUs); allocateMemory/freeMemory may be NULL (canNotUseMemoryManagementFunctions = true) |
//! | fmi2Instantiate: NULL, empty or all-blank instanceName | NULL + message |
//! | fmi2Instantiate: NULL GUID, unknown GUID | NULL + message listing the GUIDs of this binary; the GUID is matched ignoring case and surrounding blanks |
//! | fmi2Instantiate: fmuType other than ModelExchange (0) or CoSimulation (1), e.g. 2 or -1 | NULL + message |
//! | Model Exchange functions (non-finite time or states, wrong nx / ni, NULL arrays, ...) | see fmi2_me_bad_inputs.rs |
//! | any resource location: NULL, empty, a plain or relative path, a Windows path, a URI of any scheme | accepted, nothing logged |
//! | internal panic (a bug) | fmi2Fatal and a message; NULL from fmi2Instantiate (see fmi2_state_table.rs) |

mod fmi2_common;

use fmi2_common::{Fmu, Instantiation};
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variable};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::model_description::guid;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;
use std::ffi::CString;

const H: f64 = 1e-3;

fn settable_reals(decl: &'static ModelDeclaration) -> Vec<&'static Variable> {
    decl.variables
        .iter()
        .filter(|v| v.var_type == VarType::Real && matches!(v.causality, Causality::Input | Causality::Parameter))
        .collect()
}

fn in_error_state(fmu: &Fmu) -> bool {
    fmu.fmi_state() == Some(FmiState::Error)
}

/// An initialised Co-Simulation instance and its state saved right then.
fn initialised(decl: &'static ModelDeclaration) -> (Fmu, fmi2FMUstate) {
    let fmu = Fmu::new(decl);
    fmu.init_default();
    let saved = fmu.get_state();
    (fmu, saved)
}

/// An initialised Co-Simulation instance after `n` steps of H, and its time.
fn stepped(decl: &'static ModelDeclaration, n: usize) -> (Fmu, f64) {
    let fmu = Fmu::new(decl);
    fmu.init_default();
    let t = fmu.run(0.0, H, n);
    (fmu, t)
}

/// A refusal: `fmi2Error`, logged as an error that starts with the function's name and names
/// the problem (`text`); then the instance is put back into `saved`.
fn assert_refused_and_restore(fmu: &Fmu, saved: fmi2FMUstate, status: fmi2Status, function: &str, text: &str) {
    fmu.assert_refused(status, function, text);
    assert_eq!(fmu.set_state(saved), fmi2OK);
}

#[test]
fn non_finite_values_are_refused_for_every_input_and_parameter() {
    let mut n = 0;
    for decl in all_declarations() {
        let fmu = Fmu::new(decl);
        let saved = fmu.get_state();
        for v in settable_reals(decl) {
            for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert_eq!(fmu.set_reals(&[v.value_reference], &[x]), fmi2Error, "{} = {x}", v.name);
                assert_eq!(fmu.last_status(), Some(fmi2Error as i32));
                let m = fmu.last_error();
                assert!(
                    m.starts_with(&format!("fmi2SetReal: {} = {x} is not a finite number", v.name)),
                    "{m}"
                );
                assert_eq!(fmu.set_state(saved), fmi2OK);
                n += 1;
            }
        }
        // nothing was set: the instance initialises with the start values
        fmu.init_default();
        for v in settable_reals(decl) {
            assert_eq!(
                fmu.get(&v.name).to_bits(),
                v.start.unwrap_or(0.0).to_bits(),
                "{}",
                v.name
            );
        }
    }
    println!("non-finite values: {n} refusals");
}

#[test]
fn absurd_mass_flows_saturate_at_the_valve_and_keep_the_plant_physical() {
    let decl = all_declarations()[0];
    let fmu = Fmu::new(decl);
    fmu.init(&[("plant.noise.enabled", 0.0)]);
    let stop = fmu.get("plant.stop.phi");
    let mdot_max = fmu.get("plant.valve.mdot_max");
    let p_max = fmu.get("plant.p_max");
    assert_eq!(mdot_max, 0.0147);
    let patterns = [
        [1e300, -1e300, 1e300],
        [-1e300, 1e300, -1e300],
        [1e300, 1e300, 1e300],
        [-1e300; 3],
    ];
    let mut t = 0.0;
    let mut max_phi: f64 = 0.0;
    let (mut min_p, mut max_p) = (f64::INFINITY, 0.0f64);
    for pattern in patterns {
        for (i, x) in pattern.iter().enumerate() {
            assert_eq!(fmu.set(&format!("mdot[{}]", i + 1), *x), fmi2OK);
        }
        for _ in 0..100 {
            assert_eq!(fmu.step(t, H), fmi2OK, "t = {t}: {:?}", fmu.errors());
            t += H;
            let values = fmu.get_all_reals();
            assert!(values.iter().all(|x| x.is_finite()));
            for i in 1..=3 {
                let eff = fmu.get(&format!("mdot_eff[{i}]"));
                assert!(eff.abs() <= mdot_max, "mdot_eff[{i}] = {eff}");
                // No inflow above p_max and no outflow below p_min, but the ideal valve has no
                // backflow either: a closed muscle compressed (expanded) by the motion goes
                // above p_max (below p_min). Observed: about 10 bar and 0.8 bar.
                let p = fmu.get(&format!("p[{i}]"));
                max_p = max_p.max(p);
                min_p = min_p.min(p);
                assert!(p > 0.0 && p <= 1.5 * p_max, "p[{i}] = {p}");
            }
            for i in 1..=2 {
                let phi = fmu.get(&format!("phi[{i}]"));
                max_phi = max_phi.max(phi.abs());
                assert!(phi.abs() < stop + 0.05, "phi[{i}] = {phi} beyond the end stop {stop}");
            }
        }
    }
    println!(
        "mdot = ±1e300: 0.4 s, |mdot_eff| <= {mdot_max}, max |phi| = {max_phi:.4} rad (end stop {stop}), p in [{min_p:.0}, {max_p:.0}] Pa"
    );
}

#[test]
fn absurd_controller_inputs_give_saturated_finite_outputs() {
    for decl in all_declarations().into_iter().skip(1) {
        let inputs: Vec<&Variable> = decl
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .collect();
        for v in inputs {
            for x in [1e300, -1e300] {
                let fmu = Fmu::new(decl);
                if decl.by_name("ctrl.traj.mode").is_some() && v.name.starts_with("phi_ref") {
                    fmu.set_any("ctrl.traj.mode", 0.0); // the external reference is used
                }
                fmu.init_default();
                assert_eq!(fmu.set(&v.name, x), fmi2OK);
                fmu.run(0.0, H, 50);
                let values = fmu.get_all_reals();
                assert!(values.iter().all(|x| x.is_finite()), "{} = {x}", v.name);
                for i in 1..=3 {
                    assert!(fmu.get(&format!("mdot[{i}]")).abs() <= 0.0147 + 1e-12);
                }
            }
        }
    }
}

/// Every Real parameter at ±1e300: refused at initialisation with its name, or accepted (the
/// bad-input table of docs/fmi_behaviour.md allows both); then steps either succeed with finite values or are refused by fmi2DoStep
/// with the documented message. Each of the three outcomes is checked exactly: fmi2Error (never
/// fmi2Fatal or a silent fmi2OK with a NaN) and a message naming the function and the cause.
#[test]
fn huge_parameters_are_refused_by_name_or_simulated_without_nan() {
    for decl in all_declarations() {
        let (mut init_refused, mut ran, mut step_refused) = (0, 0, 0);
        for v in settable_reals(decl)
            .into_iter()
            .filter(|v| v.causality == Causality::Parameter)
        {
            for x in [1e300, -1e300] {
                let ctx = format!("{} {} = {x:e}", decl.info.model_identifier, v.name);
                let fmu = Fmu::new(decl);
                assert_eq!(fmu.set(&v.name, x), fmi2OK, "{ctx}");
                assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
                let (mut status, mut function) = (fmu.enter_initialization_mode(), "fmi2EnterInitializationMode");
                if status == fmi2OK {
                    (status, function) = (fmu.exit_initialization_mode(), "fmi2ExitInitializationMode");
                }
                if status != fmi2OK {
                    assert_eq!(status, fmi2Error, "{ctx}");
                    assert_eq!(fmu.last_status(), Some(fmi2Error as i32), "{ctx}");
                    let m = fmu.last_error();
                    assert!(
                        m.starts_with(&format!("{function}: ")) && m.contains(&format!("caused by {} = {x:e}", v.name)),
                        "{ctx}: {m}"
                    );
                    init_refused += 1;
                    continue;
                }
                let mut t = 0.0;
                let mut failed = false;
                for _ in 0..5 {
                    let status = fmu.step(t, H);
                    if status == fmi2OK {
                        t += H;
                        let values = fmu.try_all_values();
                        assert!(
                            values.as_ref().is_some_and(|xs| xs.iter().all(|y| y.is_finite())),
                            "{ctx}: fmi2OK but {values:?} {:?}",
                            fmu.errors()
                        );
                        continue;
                    }
                    assert_eq!(status, fmi2Error, "{ctx}");
                    assert_eq!(fmu.last_status(), Some(fmi2Error as i32), "{ctx}");
                    let m = fmu.last_error();
                    assert!(
                        m.starts_with("fmi2DoStep: ")
                            && ((m.contains("integration failed: step size") && m.contains("too small"))
                                || m.contains("became non-finite")),
                        "{ctx}: {m}"
                    );
                    // what can still be read is finite; the rest is refused, never NaN
                    let mut y = [f64::NAN];
                    for w in decl.variables.iter().filter(|w| w.var_type == VarType::Real) {
                        match fmu.get_reals(&[w.value_reference], &mut y) {
                            fmi2OK => assert!(y[0].is_finite(), "{ctx}: {} read as {} with fmi2OK", w.name, y[0]),
                            status => {
                                assert_eq!(status, fmi2Error, "{ctx}: {}", w.name);
                                let m = fmu.last_error();
                                assert!(
                                    m.starts_with(&format!("fmi2GetReal: {} has no finite value", w.name)),
                                    "{ctx}: {m}"
                                );
                            }
                        }
                    }
                    failed = true;
                    break;
                }
                if failed {
                    step_refused += 1
                } else {
                    ran += 1
                }
            }
        }
        println!(
            "{} parameters at ±1e300: {init_refused} refused at initialisation (named), {ran} simulated, {step_refused} refused by fmi2DoStep",
            decl.info.model_identifier
        );
    }
}

#[test]
fn invalid_physical_constants_are_refused_at_initialization_by_name() {
    let cases: &[(&str, f64)] = &[
        ("plant.I1", 0.0),
        ("plant.I2", -1e-4),
        ("plant.I3", 0.0),
        ("plant.m", -0.5),
        ("plant.gas.T", -1.0),
        ("plant.gas.R", 0.0),
        ("plant.gas.n", -1.26),
        ("plant.L0", -0.25),
        ("plant.r_b", 0.0),
        ("plant.p_atm", -1e5),
        ("plant.p_max", 5e4), // below p_min
        ("plant.kappa0", 1.5),
        ("plant.valve.mdot_max", -0.0147),
        ("plant.stop.k", -1000.0),
        ("plant.friction.b", -0.1),
        ("plant.friction.eps", 0.0),
        ("plant.noise.sigma_X", -1e-5),
        ("plant.sensor.Ts", 0.0),
        ("plant.sensor.delay", -1e-4),
        ("plant.solver.rtol", 0.0),
        ("plant.init.F_mean", -50.0),
        ("plant.phi_start[1]", 1.0), // beyond the end stop
        ("ctrl.Ts", 0.0),
        ("ctrl.Ts", -1e-4),
        ("ctrl.lambda_phi", 0.0),
        ("ctrl.lambda_F", -1100.0),
        ("ctrl.kf.r", 0.0),
        ("ctrl.kf.q[1]", -1.0),
        ("ctrl.F_floor", -1.0),
        ("ctrl.traj.prefilter_pole", 0.0),
        ("ctrl.traj.phi_limit", 0.0),
        ("ctrl.smc.c", 0.0),
        ("ctrl.smc.boundary", -1.0),
        ("ctrl.bs.k3", -1500.0),
        ("ctrl.model.I1", 0.0),
        ("ctrl.model.gas.T", -1.0),
        ("ctrl.model.m", 0.0),
        ("ctrl.Ts", 1e-300), // would take forever: below the 1 µs lower bound
        ("plant.sensor.Ts", 1e-300),
    ];
    let mut n = 0;
    for decl in all_declarations() {
        for &(name, x) in cases {
            if decl.by_name(name).is_none() {
                continue;
            }
            // set while instantiated: refused by fmi2EnterInitializationMode
            let fmu = Fmu::new(decl);
            fmu.set_any(name, x);
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2Error, "{name} = {x}");
            let m = fmu.last_error();
            assert!(
                m.starts_with("fmi2EnterInitializationMode: ") && m.contains(&format!("caused by {name} = ")),
                "{} {name} = {x}: {m}",
                decl.info.model_identifier
            );
            assert!(in_error_state(&fmu));
            if n < 2 || name == "ctrl.model.I1" {
                println!("example: {m}");
            }
            // set in initialisation mode: refused by fmi2ExitInitializationMode
            let fmu = Fmu::new(decl);
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
            fmu.set_any(name, x);
            assert_eq!(fmu.exit_initialization_mode(), fmi2Error, "{name} = {x}");
            let m = fmu.last_error();
            assert!(
                m.starts_with("fmi2ExitInitializationMode: ") && m.contains(&format!("caused by {name} = ")),
                "{m}"
            );
            n += 2;
        }
    }
    println!("invalid physical constants: {n} refusals, each naming the parameter");
}

/// Start pressures the valves cannot reach (SPEC §3.3, §7: absolute pressures lie in
/// [atmosphere, supply] = [1e5, 8e5] Pa) are refused by fmi2ExitInitializationMode with the
/// parameter, its value and the limit, in the plant and the closed loop; the limits themselves
/// are admissible.
/// Start values to set and the words the refusal must contain.
type RefusalCase<'a> = (&'a [(&'a str, f64)], &'a [&'a str]);

#[test]
fn start_pressures_outside_atmosphere_to_supply_are_refused() {
    let no_equilibrium = ("plant.init.equilibrium", 0.0);
    let cases: &[RefusalCase] = &[
        (
            &[no_equilibrium, ("plant.p_start[1]", 2e6)],
            &["plant.p_start[1] = 2000000 Pa", "supply", "plant.p_max = 800000 Pa"],
        ),
        (
            &[no_equilibrium, ("plant.p_start[2]", 1e9)],
            &["plant.p_start[2] = 1000000000 Pa", "plant.p_max = 800000 Pa"],
        ),
        (
            &[no_equilibrium, ("plant.p_start[3]", 5e4)],
            &["plant.p_start[3] = 50000 Pa", "below", "plant.p_min = 100000 Pa"],
        ),
        // 1e6 N needs about 14,000 bar (the force law's slope is about 8.8e-4 m², docs/model.md §3.2).
        (
            &[("plant.init.F_mean", 1e6)],
            &[
                "plant.init.F_mean = 1000000 N",
                "above the supply pressure plant.p_max = 800000 Pa",
            ],
        ),
    ];
    let mut n = 0;
    for decl in all_declarations() {
        if decl.by_name("plant.p_start[1]").is_none() {
            continue;
        }
        for &(settings, words) in cases {
            let fmu = Fmu::new(decl);
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
            for &(name, x) in settings {
                fmu.set_any(name, x);
            }
            assert_eq!(fmu.exit_initialization_mode(), fmi2Error, "{settings:?}");
            let m = fmu.last_error();
            assert!(m.starts_with("fmi2ExitInitializationMode: "), "{m}");
            if decl.by_name("ctrl.Ts").is_none() {
                println!("example: {m}");
            }
            for w in words {
                assert!(
                    m.contains(w),
                    "{}: {settings:?}: '{w}' missing in: {m}",
                    decl.info.model_identifier
                );
            }
            n += 1;
        }
        // The limits are reachable pressures: a start at the supply and at the atmosphere runs.
        let fmu = Fmu::new(decl);
        fmu.set_any("plant.init.equilibrium", 0.0);
        fmu.set_any("plant.p_start[1]", 8e5);
        fmu.set_any("plant.p_start[2]", 1e5);
        fmu.init_default();
        fmu.run(0.0, H, 5);
    }
    assert_eq!(n, 2 * cases.len(), "the plant and the closed loop");
}

#[test]
fn integer_codes_outside_their_declared_range_are_refused_when_set() {
    let cases: &[(&str, i32)] = &[
        ("ctrl.traj.mode", 9),
        ("ctrl.traj.mode", -1),
        ("ctrl.traj.wp.count", 9),
        ("plant.valve.model", 2),
        ("ctrl.law", 3),
        ("ctrl.law", -1),
    ];
    let mut n = 0;
    for decl in all_declarations() {
        for &(name, code) in cases {
            let Some(v) = decl.by_name(name) else { continue };
            let fmu = Fmu::new(decl);
            let vr = [v.value_reference];
            assert_eq!(fmu.set_integers(&vr, &[code]), fmi2Error, "{name} = {code}");
            assert_eq!(fmu.last_status(), Some(fmi2Error as i32));
            let m = fmu.last_error();
            assert!(
                m.starts_with(&format!("fmi2SetInteger: {name} = {code} lies outside ["))
                    && m.ends_with("nothing was set"),
                "{m}"
            );
            n += 1;
        }
    }
    assert!(n >= 11, "{n}");
}

/// The refusal of an out-of-range integer prints the value and the bounds as integers: the
/// trajectory modes are 0 (external reference) to 3 (docs/model.md §4), and 2³¹−1 is not
/// `2.147483647e9`.
#[test]
fn integer_refusals_print_integers_and_numeric_bounds() {
    for decl in all_declarations() {
        let Some(v) = decl.by_name("ctrl.traj.mode") else {
            continue;
        };
        for code in [99, i32::MAX, i32::MIN] {
            let fmu = Fmu::new(decl);
            assert_eq!(fmu.set_integers(&[v.value_reference], &[code]), fmi2Error);
            assert_eq!(
                fmu.last_error(),
                format!("fmi2SetInteger: ctrl.traj.mode = {code} lies outside [0, 3]; nothing was set")
            );
        }
    }
}

#[test]
fn bad_step_sizes_are_refused() {
    for decl in all_declarations() {
        let (fmu, saved) = initialised(decl);
        for (h, text) in [
            (0.0, "must be positive"),
            (-H, "must be positive"),
            (f64::NAN, "must be positive"),
            (f64::INFINITY, "must be positive"),
            (f64::NEG_INFINITY, "must be positive"),
            (-1e300, "must be positive"),
            (1e300, "exceeds the largest supported step"),
            (1e3 * 1.5, "exceeds the largest supported step"),
        ] {
            assert_refused_and_restore(&fmu, saved, fmu.step(0.0, h), "fmi2DoStep", text);
        }
        // a step too small to change the time
        let t = fmu.run(0.0, 0.1, 10);
        assert!((t - 1.0).abs() < 1e-12);
        fmu.assert_refused(fmu.step(t, 1e-300), "fmi2DoStep", "too small to advance");
    }
}

#[test]
fn communication_points_must_match_the_time_up_to_rounding() {
    for decl in all_declarations() {
        let (fmu, t) = stepped(decl, 10);
        let saved = fmu.get_state();
        for wrong in [t + 1e-6, t - 1e-6, 0.0, t + H, f64::NAN, f64::INFINITY] {
            let status = fmu.step(wrong, H);
            assert_refused_and_restore(&fmu, saved, status, "fmi2DoStep", "does not match the instance's time");
        }
        // within rounding: accepted, and the master's value is adopted
        for near in [t + 5e-13, t - 5e-13, t * (1.0 + 1e-15)] {
            assert_eq!(fmu.step(near, H), fmi2OK, "t = {near}: {:?}", fmu.errors());
            assert_eq!(fmu.last_successful_time(), Some(near + H));
            assert_eq!(fmu.set_state(saved), fmi2OK);
        }
    }
}

#[test]
fn steps_past_the_stop_time_are_refused() {
    for decl in all_declarations() {
        let fmu = Fmu::new(decl);
        assert_eq!(fmu.setup_experiment(Some(1e-6), 0.0, Some(0.01)), fmi2OK);
        assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
        let t = fmu.run(0.0, H, 9);
        let saved = fmu.get_state();
        assert_refused_and_restore(
            &fmu,
            saved,
            fmu.step(t, 2.0 * H),
            "fmi2DoStep",
            "goes past the stop time",
        );
        // the last step lands on the stop time up to rounding (t is 9 * 1e-3 summed up)
        assert_eq!(fmu.step(t, 0.01 - t + 1e-12), fmi2OK, "{:?}", fmu.errors());
        // a stop time before the start time is refused by fmi2SetupExperiment
        let other = Fmu::new(decl);
        assert_eq!(other.setup_experiment(None, 1.0, Some(0.5)), fmi2Error);
        let m = other.last_error();
        assert!(m.starts_with("fmi2SetupExperiment: ") && m.contains("stop"), "{m}");
        assert_eq!(other.reset(), fmi2OK);
        assert_eq!(other.setup_experiment(None, f64::NAN, None), fmi2Error);
        let m = other.last_error();
        assert!(m.starts_with("fmi2SetupExperiment: ") && m.contains("start"), "{m}");
    }
}

#[test]
fn value_reference_arrays_with_null_or_unknown_entries_are_refused() {
    for decl in all_declarations() {
        let (fmu, saved) = initialised(decl);
        let n = decl.variables.len() as u32;
        let input = decl.variables.iter().find(|v| v.causality == Causality::Input).unwrap();
        let mut out = [0.0f64; 4];
        let mut iout = [0i32; 4];
        // the refusal is logged as an error naming the function and the problem; then back
        let refused = |status: fmi2Status, function: &str, text: &str| {
            assert_refused_and_restore(&fmu, saved, status, function, text)
        };
        // SAFETY (each block): a live instance; the NULL array is what is tested and is
        // checked by the FMU before any access; the other arrays have room for the count.
        let status = unsafe { fmi2GetReal(fmu.c(), std::ptr::null(), 2, out.as_mut_ptr()) };
        refused(status, "fmi2GetReal", "vr is NULL but 2 elements were announced");
        let status = unsafe { fmi2GetReal(fmu.c(), [0u32].as_ptr(), 1, std::ptr::null_mut()) };
        refused(status, "fmi2GetReal", "value is NULL but 1 elements were announced");
        let status = unsafe { fmi2SetReal(fmu.c(), std::ptr::null(), 1, &0.0) };
        refused(status, "fmi2SetReal", "vr is NULL but 1 elements were announced");
        let status = unsafe { fmi2SetInteger(fmu.c(), [0u32].as_ptr(), 1, std::ptr::null()) };
        refused(status, "fmi2SetInteger", "value is NULL but 1 elements were announced");
        let status = unsafe { fmi2GetInteger(fmu.c(), std::ptr::null(), usize::MAX, iout.as_mut_ptr()) };
        refused(
            status,
            "fmi2GetInteger",
            &format!("vr is NULL but {} elements were announced", usize::MAX),
        );
        // nvr = 0 with NULL arrays: nothing to do
        // SAFETY: nothing is announced, so nothing is read or written.
        unsafe {
            assert_eq!(fmi2GetReal(fmu.c(), std::ptr::null(), 0, std::ptr::null_mut()), fmi2OK);
            assert_eq!(fmi2SetReal(fmu.c(), std::ptr::null(), 0, std::ptr::null()), fmi2OK);
        }
        for bad in [n, n + 1, 100_000, u32::MAX] {
            let unknown = format!("unknown value reference {bad}");
            refused(fmu.get_reals(&[bad], &mut out[..1]), "fmi2GetReal", &unknown);
            refused(fmu.get_booleans(&[bad], &mut iout[..1]), "fmi2GetBoolean", &unknown);
            // a valid input together with an unknown one: nothing is set
            let before = fmu.get(&input.name);
            let status = fmu.set_reals(&[input.value_reference, bad], &[before + 1e-3, 1.0]);
            assert!(in_error_state(&fmu));
            let mut now = [0.0];
            assert_eq!(fmu.get_reals(&[input.value_reference], &mut now), fmi2OK);
            assert_eq!(now[0], before, "nothing was set");
            refused(status, "fmi2SetReal", &unknown);
        }
        // String variables do not exist
        let mut sv: fmi2String = std::ptr::null();
        // SAFETY: a live instance, one value reference and room for one string.
        let status = unsafe { fmi2GetString(fmu.c(), [0u32].as_ptr(), 1, &mut sv) };
        refused(
            status,
            "fmi2GetString",
            "unknown value reference 0 (this model has no String variables)",
        );
        let text = CString::new("x").unwrap();
        // SAFETY: a live instance, one value reference and one NUL-terminated string.
        let status = unsafe { fmi2SetString(fmu.c(), [0u32].as_ptr(), 1, &text.as_ptr()) };
        refused(
            status,
            "fmi2SetString",
            "unknown value reference 0 (this model has no String variables)",
        );
    }
}

#[test]
fn null_pointers_in_the_other_functions() {
    for decl in all_declarations() {
        let (fmu, saved) = initialised(decl);
        let refused = |status: fmi2Status, function: &str, text: &str| {
            assert_refused_and_restore(&fmu, saved, status, function, text)
        };
        // SAFETY (each block): a live instance; the NULL pointer is what is tested and is
        // checked by the FMU before any access; the other pointers are valid.
        let status = unsafe { fmi2GetFMUstate(fmu.c(), std::ptr::null_mut()) };
        refused(status, "fmi2GetFMUstate", "FMUstate is NULL");
        refused(
            fmu.set_state(std::ptr::null_mut()),
            "fmi2SetFMUstate",
            "not a state of this instance",
        );
        let status = unsafe { fmi2FreeFMUstate(fmu.c(), std::ptr::null_mut()) };
        refused(status, "fmi2FreeFMUstate", "FMUstate is NULL");
        let status = unsafe { fmi2SerializedFMUstateSize(fmu.c(), saved, std::ptr::null_mut()) };
        refused(status, "fmi2SerializedFMUstateSize", "size is NULL");
        let (status, size) = fmu.serialized_size(saved);
        assert_eq!(status, fmi2OK);
        let status = unsafe { fmi2SerializeFMUstate(fmu.c(), saved, std::ptr::null_mut(), size) };
        refused(status, "fmi2SerializeFMUstate", "serializedState is NULL");
        let mut small = vec![0u8; size - 1];
        refused(
            fmu.serialize_into(saved, &mut small),
            "fmi2SerializeFMUstate",
            &format!("the buffer holds {} bytes but the state needs {size}", size - 1),
        );
        // a pointer that is not one of our states, as *FMUstate of fmi2GetFMUstate
        let mut bogus = 0x1234usize as fmi2FMUstate;
        refused(
            fmu.get_state_into(&mut bogus),
            "fmi2GetFMUstate",
            "*FMUstate is not NULL and is not a state of this instance",
        );
        // logging categories
        let status = unsafe { fmi2SetDebugLogging(fmu.c(), 1, 2, std::ptr::null()) };
        refused(
            status,
            "fmi2SetDebugLogging",
            "categories is NULL but 2 elements were announced",
        );
        let names = [std::ptr::null()];
        let status = unsafe { fmi2SetDebugLogging(fmu.c(), 1, 1, names.as_ptr()) };
        refused(status, "fmi2SetDebugLogging", "category name is NULL");
        // status queries: a NULL value is an error; a kind that does not apply is fmi2Discard
        // with the state unchanged and nothing logged
        let status = unsafe { fmi2GetStatus(fmu.c(), fmi2DoStepStatus, std::ptr::null_mut()) };
        refused(status, "fmi2GetStatus", "value is NULL");
        let status = unsafe { fmi2GetRealStatus(fmu.c(), fmi2LastSuccessfulTime, std::ptr::null_mut()) };
        refused(status, "fmi2GetRealStatus", "value is NULL");
        fmu.clear_log();
        let mut r = 0.0;
        let status = unsafe { fmi2GetRealStatus(fmu.c(), 99, &mut r) };
        assert_eq!(status, fmi2Discard);
        assert_eq!(fmu.fmi_state(), Some(FmiState::StepMode));
        assert!(fmu.errors().is_empty(), "{:?}", fmu.errors());
    }
    // a NULL instance: fmi2Error from everything, nothing else happens
    let null = std::ptr::null_mut();
    let mut v = 0.0;
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: a NULL instance is refused before any other argument is looked at.
    unsafe {
        assert_eq!(fmi2SetupExperiment(null, 0, 0.0, 0.0, 0, 0.0), fmi2Error);
        assert_eq!(fmi2EnterInitializationMode(null), fmi2Error);
        assert_eq!(fmi2DoStep(null, 0.0, H, 0), fmi2Error);
        assert_eq!(fmi2GetReal(null, [0u32].as_ptr(), 1, &mut v), fmi2Error);
        assert_eq!(fmi2GetFMUstate(null, &mut s), fmi2Error);
        assert_eq!(fmi2Reset(null), fmi2Error);
        assert_eq!(fmi2SetDebugLogging(null, 1, 0, std::ptr::null()), fmi2Error);
        fmi2FreeInstance(null);
    }
}

/// fmi2Instantiate with its arguments given as `Option<&str>` (None = NULL): the instance, if
/// any, and the messages of the call.
fn instantiate(
    decl: &'static ModelDeclaration,
    name: Option<&str>,
    guid_text: Option<&str>,
    resource: Option<&str>,
    fmu_type: fmi2TypeRaw,
) -> (Option<Fmu>, Vec<String>) {
    let args = Instantiation {
        name,
        fmu_type,
        guid: guid_text,
        resource,
        logging_on: true,
    };
    Fmu::instantiate(decl, &args)
}

#[test]
fn instantiate_refuses_bad_names_guids_and_types_with_a_message() {
    for decl in all_declarations() {
        let g = guid(decl);
        let ok_uri = Some("file:///tmp/resources");
        for (name, guid_text, fmu_type, text) in [
            (None, Some(g.as_str()), fmi2CoSimulation, "instanceName is NULL"),
            (Some(""), Some(g.as_str()), fmi2CoSimulation, "instanceName is empty"),
            (
                Some(" \t "),
                Some(g.as_str()),
                fmi2CoSimulation,
                "instanceName is empty",
            ),
            (Some("x"), None, fmi2CoSimulation, "fmuGUID is NULL"),
            (
                Some("x"),
                Some("{not-a-guid}"),
                fmi2CoSimulation,
                "GUID {not-a-guid} matches no model",
            ),
            (
                Some("x"),
                Some(g.as_str()),
                2,
                "fmuType 2 is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)",
            ),
            (
                Some("x"),
                Some(g.as_str()),
                -1,
                "fmuType -1 is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)",
            ),
            (
                Some("x"),
                Some(g.as_str()),
                7,
                "fmuType 7 is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)",
            ),
        ] {
            let (fmu, messages) = instantiate(decl, name, guid_text, ok_uri, fmu_type);
            assert!(fmu.is_none(), "{name:?} {guid_text:?} {fmu_type}");
            assert!(
                messages.iter().any(|m| m.starts_with("fmi2Instantiate: ")
                    && m.contains(text)
                    && m.ends_with("; no instance created")),
                "{text}: {messages:?}"
            );
        }
        // both interfaces are offered (docs/model.md §9)
        for fmu_type in [fmi2ModelExchange, fmi2CoSimulation] {
            let (fmu, messages) = instantiate(decl, Some("x"), Some(&g), ok_uri, fmu_type);
            assert!(fmu.is_some(), "fmuType {fmu_type}: {messages:?}");
        }
        // the GUID ignores case and surrounding blanks
        for variant in [g.to_uppercase(), g.to_lowercase(), format!("  {g} ")] {
            let (fmu, messages) = instantiate(decl, Some("x"), Some(&variant), ok_uri, fmi2CoSimulation);
            assert!(fmu.is_some(), "{variant}: {messages:?}");
        }
    }
}

#[test]
fn instantiate_without_callbacks_or_logger() {
    let decl = all_declarations()[0];
    let name = CString::new("x").unwrap();
    let g = CString::new(guid(decl)).unwrap();
    let uri = CString::new("file:///tmp").unwrap();
    // NULL callback struct: NULL (the message can only go to stderr)
    // SAFETY: valid strings; the NULL callback struct is what is tested (checked first).
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            1,
        )
    };
    assert!(c.is_null());
    // NULL logger (and NULL memory functions): a working, silent instance
    for decl in all_declarations() {
        let g = CString::new(guid(decl)).unwrap();
        let cb = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        // SAFETY: valid strings and callbacks (no logger: nothing to keep alive); the instance
        // is used only below, with no pointer arguments, and freed once at the end.
        unsafe {
            let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, g.as_ptr(), uri.as_ptr(), &cb, 0, 1);
            assert!(!c.is_null());
            assert_eq!(fmi2SetDebugLogging(c, 1, 0, std::ptr::null()), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
            assert_eq!(fmi2DoStep(c, 0.0, H, 0), fmi2OK);
            assert_eq!(fmi2DoStep(c, 5.0, H, 0), fmi2Error); // an error with nowhere to report it
            fmi2FreeInstance(c);
        }
    }
}

#[test]
fn every_resource_location_is_accepted() {
    // The FMUs need no resources, and importers pass every form (docs/model.md §7): none is refused,
    // none is logged as a problem, and the instance works.
    for decl in all_declarations() {
        let g = guid(decl);
        for location in [
            None,
            Some(""),
            Some("file:///tmp/fmu/resources"),
            Some("file:/tmp/fmu/resources"),
            Some("file://localhost/tmp/fmu/resources"),
            Some("file:///tmp/my%20fmu/resources"),
            Some("file:///C:/Users/x/fmu/resources"),
            Some("http://example.com/fmu/resources"),
            Some("file://otherhost/share/resources"),
            Some("file:relative/resources"),
            Some("/tmp/plain/path"),
            Some("relative/path"),
            Some("C:\\Users\\x\\fmu\\resources"),
            Some("file:///bad%zzescape"),
        ] {
            let (fmu, messages) = instantiate(decl, Some("x"), Some(&g), location, fmi2CoSimulation);
            let fmu = fmu.unwrap_or_else(|| panic!("{location:?} refused: {messages:?}"));
            assert!(messages.is_empty(), "{location:?}: {messages:?}");
            fmu.init_default();
            assert_eq!(fmu.step(0.0, H), fmi2OK, "{location:?}: {:?}", fmu.errors());
        }
    }
}

#[test]
fn refused_calls_leave_getters_working_and_reset_recovers() {
    // after any of the errors above the instance can be inspected and reset
    for decl in all_declarations() {
        let (fmu, t) = stepped(decl, 3);
        fmu.assert_refused(fmu.step(t, -1.0), "fmi2DoStep", "must be positive");
        assert!(in_error_state(&fmu));
        let values = fmu.try_all_values().expect("getters in the error state");
        assert!(values.iter().all(|x| x.is_finite()));
        assert_eq!(fmu.reset(), fmi2OK);
        fmu.init_default();
        fmu.run(0.0, H, 3);
    }
}
