//! `fmi2GetDirectionalDerivative` of the plant (docs/model.md §9) through the C functions, against
//! central finite differences of what the same FMU computes through its other functions:
//! the state derivatives (`fmi2SetContinuousStates` + `fmi2GetDerivatives`) and the outputs
//! (`fmi2GetReal`), with respect to every state and every input, at several points away from
//! equilibrium and away from the switches. Also the closed loop and the controller refuse it
//! (they declare providesDirectionalDerivative = false), and bad references are errors.

mod fmi2_common;

use fmi2_common::Fmu;
use pneumatic_robot::declaration::variables::{Causality, VarType};
use pneumatic_robot::fmi2::exports::fmi2GetDirectionalDerivative;
use pneumatic_robot::fmi2::types::fmi2Status::{self, *};
use pneumatic_robot::models::all_declarations;

fn plant_me() -> Fmu {
    let fmu = Fmu::new_me(all_declarations()[0]);
    assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    assert_eq!(fmu.new_discrete_states().0, fmi2OK);
    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
    fmu
}

fn directional(fmu: &Fmu, unknown: &[u32], known: &[u32], seed: &[f64]) -> (fmi2Status, Vec<f64>) {
    let mut out = vec![f64::NAN; unknown.len()];
    // SAFETY: a live instance; arrays of the announced lengths.
    let status = unsafe {
        fmi2GetDirectionalDerivative(
            fmu.c(),
            unknown.as_ptr(),
            unknown.len(),
            known.as_ptr(),
            known.len(),
            seed.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    (status, out)
}

/// Every unknown (state derivatives, then the Real outputs) at the current point.
fn unknowns_now(fmu: &Fmu, outputs: &[u32]) -> Vec<f64> {
    let mut values = fmu.derivatives();
    let mut out = vec![0.0; outputs.len()];
    assert_eq!(fmu.get_reals(outputs, &mut out), fmi2OK);
    values.extend(out);
    values
}

#[test]
fn directional_derivatives_match_central_differences_at_several_points() {
    let decl = all_declarations()[0];
    let fmu = plant_me();
    let states: Vec<u32> = decl.states.iter().map(|s| s.state).collect();
    let derivatives: Vec<u32> = decl.states.iter().map(|s| s.derivative).collect();
    let inputs = fmu.vrs_where(|v| v.causality == Causality::Input);
    // The Real outputs that are not sampled (the sampled *_meas are piecewise constant).
    let outputs =
        fmu.vrs_where(|v| v.causality == Causality::Output && v.var_type == VarType::Real && !v.name.contains("_meas"));
    let unknown: Vec<u32> = derivatives.iter().chain(&outputs).copied().collect();
    // Off-equilibrium points inside the switches' smooth regions (no end stop, no slack
    // muscle, pressures outside the taper bands): [phi, omega, p] and mdot.
    let points: [([f64; 7], [f64; 3]); 4] = [
        ([0.1, -0.05, 0.8, -1.2, 3.0e5, 4.5e5, 2.5e5], [2e-3, -1e-3, 5e-4]),
        ([-0.2, 0.15, -1.5, 0.4, 5.5e5, 2.0e5, 6.0e5], [-3e-3, 4e-3, 1e-3]),
        ([0.25, 0.25, 0.1, 2.0, 6.5e5, 6.5e5, 6.5e5], [1e-3, 1e-3, -2e-3]),
        ([0.0, -0.28, -0.3, -0.6, 2.2e5, 7.0e5, 4.0e5], [0.0, -5e-3, 3e-3]),
    ];
    // Scales of the states and inputs: the central-difference step is 1e-6 of each.
    let state_scale = [0.1, 0.1, 1.0, 1.0, 1e5, 1e5, 1e5];
    let input_scale = 1e-3;
    let mut worst: f64 = 0.0;
    for (x, mdot) in points {
        for (k, &vr) in inputs.iter().enumerate() {
            assert_eq!(fmu.set_reals(&[vr], &[mdot[k]]), fmi2OK);
        }
        assert_eq!(fmu.set_continuous_states(&x), fmi2OK);
        let knowns: Vec<(u32, f64, bool)> = states
            .iter()
            .zip(state_scale)
            .map(|(&vr, s)| (vr, s, true))
            .chain(inputs.iter().map(|&vr| (vr, input_scale, false)))
            .collect();
        for (column, &(vr, scale, is_state)) in knowns.iter().enumerate() {
            let (status, exact) = directional(&fmu, &unknown, &[vr], &[1.0]);
            assert_eq!(status, fmi2OK, "{:?}", fmu.errors());
            let h = 1e-6 * scale;
            let at = |delta: f64| {
                if is_state {
                    let mut xp = x;
                    xp[column] += delta;
                    assert_eq!(fmu.set_continuous_states(&xp), fmi2OK);
                } else {
                    assert_eq!(fmu.set_reals(&[vr], &[mdot[column - 7] + delta]), fmi2OK);
                }
                let values = unknowns_now(&fmu, &outputs);
                assert_eq!(fmu.set_continuous_states(&x), fmi2OK);
                if !is_state {
                    assert_eq!(fmu.set_reals(&[vr], &[mdot[column - 7]]), fmi2OK);
                }
                values
            };
            let (plus, minus) = (at(h), at(-h));
            for (row, &u) in unknown.iter().enumerate() {
                let central = (plus[row] - minus[row]) / (2.0 * h);
                // Relative to the size of the derivative of this unknown along this known, with
                // a floor for entries that are zero: the central difference's truncation error
                // is O(h^2) and its rounding error about 1e-16 |value| / h.
                let floor = 1e-8 * (plus[row].abs() + minus[row].abs()) / h + 1e-12;
                let difference = (exact[row] - central).abs() / (central.abs() + floor);
                worst = worst.max(difference);
                assert!(
                    difference < 1e-5,
                    "d {} / d {} at x = {x:?}, mdot = {mdot:?}: exact {:e}, central {central:e}",
                    decl.variables[u as usize].name,
                    decl.variables[vr as usize].name,
                    exact[row]
                );
            }
        }
    }
    println!("largest relative difference of the directional derivatives from central differences: {worst:.2e}");
}

#[test]
fn a_seed_combines_linearly_and_outputs_in_co_simulation_too() {
    let decl = all_declarations()[0];
    let me = plant_me();
    let d = |name: &str| decl.by_name(name).unwrap().value_reference;
    let unknown = [d("der(omega[1])"), d("der(p[2])"), d("F[2]")];
    let (s1, a) = directional(&me, &unknown, &[d("phi[1]")], &[1.0]);
    let (s2, b) = directional(&me, &unknown, &[d("p[2]")], &[1.0]);
    let (s3, both) = directional(&me, &unknown, &[d("phi[1]"), d("p[2]")], &[2.0, -3.0]);
    assert_eq!((s1, s2, s3), (fmi2OK, fmi2OK, fmi2OK));
    for k in 0..unknown.len() {
        let expected = 2.0 * a[k] - 3.0 * b[k];
        assert!((both[k] - expected).abs() <= 1e-12 * expected.abs().max(1e-300), "{k}");
    }
    // Co-simulation: the output F[2] w.r.t. p[2] is the slope f1(dl) of the characteristic.
    let cs = Fmu::new(decl);
    assert_eq!(cs.setup_experiment(None, 0.0, None), fmi2OK);
    assert_eq!(cs.enter_initialization_mode(), fmi2OK);
    assert_eq!(cs.exit_initialization_mode(), fmi2OK);
    let (status, slope) = directional(&cs, &[d("F[2]")], &[d("p[2]")], &[1.0]);
    assert_eq!(status, fmi2OK, "{:?}", cs.errors());
    // f1(dl) = a0 + a1 dl + a2 dl² + a3 dl³ with the defaults of docs/model.md §3.2, at the contraction shown.
    let dl = cs.get("dl[2]");
    let a = [8.8348e-4, -7.2522e-3, -1.9101e-1, 2.4065e0];
    let f1: f64 = a.iter().enumerate().map(|(k, c)| c * dl.powi(k as i32)).sum();
    assert!(
        (slope[0] - f1).abs() < 1e-3 * f1.abs(),
        "dF/dp = {} vs f1(dl = {dl}) = {f1} from the coefficients of docs/model.md §3.2",
        slope[0]
    );
}

#[test]
fn bad_references_and_models_without_derivatives_are_errors() {
    let decl = all_declarations()[0];
    let fmu = plant_me();
    let d = |name: &str| decl.by_name(name).unwrap().value_reference;
    let (status, _) = directional(&fmu, &[d("der(phi[1])")], &[d("plant.m")], &[1.0]);
    assert_eq!(status, fmi2Error);
    assert!(
        fmu.errors().last().unwrap().contains("plant.m is not a known"),
        "{:?}",
        fmu.errors()
    );
    let fmu = plant_me();
    let (status, _) = directional(&fmu, &[d("plant.m")], &[d("phi[1]")], &[1.0]);
    assert_eq!(status, fmi2Error);
    assert!(fmu.errors().last().unwrap().contains("plant.m is not an unknown"));
    let fmu = plant_me();
    let (status, _) = directional(&fmu, &[d("der(phi[1])")], &[d("phi[1]")], &[f64::NAN]);
    assert_eq!(status, fmi2Error);
    let fmu = plant_me();
    let (status, _) = directional(&fmu, &[9999], &[d("phi[1]")], &[1.0]);
    assert_eq!(status, fmi2Error);
    for decl in &all_declarations()[1..] {
        let fmu = Fmu::new(decl);
        assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
        assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        let (status, _) = directional(&fmu, &[0], &[0], &[1.0]);
        assert_eq!(status, fmi2Error);
        assert!(fmu
            .errors()
            .last()
            .unwrap()
            .contains("providesDirectionalDerivative = false"));
    }
}
