//! Which variable may be set when (FMI 2.0 §2.2.7, co-simulation), per class, for every
//! variable of all three FMUs. The cases are built from `all_declarations()` and each
//! variable's causality and variability, so a new variable is covered without touching this file.
//!
//! | class | instantiated | initializationMode | stepComplete |
//! |---|---|---|---|
//! | input | yes | yes | yes |
//! | tunable parameter | yes | yes | yes (takes effect at once; a value the model refuses is an error of this call) |
//! | fixed parameter | yes | yes | no: fmi2Error "fixed parameter" |
//! | output, calculatedParameter, local, independent (`time`) | no | no | no |
//!
//! Every setter or getter of the wrong type is refused ("is of type"). In terminated, error and
//! fatal no setter is allowed at all (see fmi2_state_table.rs).
//!
//! "A refused call changes nothing" is checked through FMU states: after the refused call the
//! instance's serialized FMU state must be byte-identical to that of a twin instance that went
//! through the same calls but got an illegal call (fmi2CancelStep) instead, which only moves it
//! to the error state. The twin's state is computed once per FMU and state; the instance under
//! test goes back to its saved state with fmi2SetFMUstate after every case.

mod fmi2_common;

use fmi2_common::Fmu;
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variability, Variable};
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;

const H: f64 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq)]
enum S {
    Instantiated,
    InitializationMode,
    StepComplete,
}

const SETTABLE: [S; 3] = [S::Instantiated, S::InitializationMode, S::StepComplete];

fn bring(fmu: &Fmu, state: S) {
    match state {
        S::Instantiated => {}
        S::InitializationMode => {
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK, "{:?}", fmu.errors());
        }
        S::StepComplete => {
            fmu.init_default();
            fmu.run(0.0, H, 2);
        }
    }
}

fn set_as(fmu: &Fmu, vr: u32, ty: VarType, x: f64) -> fmi2Status {
    match ty {
        VarType::Real => fmu.set_reals(&[vr], &[x]),
        VarType::Integer => fmu.set_integers(&[vr], &[x as i32]),
        VarType::Boolean => fmu.set_booleans(&[vr], &[(x != 0.0) as fmi2Boolean]),
    }
}

fn get_as(fmu: &Fmu, vr: u32, ty: VarType) -> (fmi2Status, f64) {
    match ty {
        VarType::Real => {
            let mut v = [f64::NAN];
            (fmu.get_reals(&[vr], &mut v), v[0])
        }
        VarType::Integer => {
            let mut v = [0];
            (fmu.get_integers(&[vr], &mut v), v[0] as f64)
        }
        VarType::Boolean => {
            let mut v = [0];
            (fmu.get_booleans(&[vr], &mut v), v[0] as f64)
        }
    }
}

/// A value different from the start value that the model accepts, so that a set which is
/// dropped cannot pass for one that arrived: Reals 1 % off, Integers one step away within the
/// declared min/max (the admissible codes), Booleans negated.
fn new_value(v: &Variable) -> f64 {
    let start = v.start.unwrap_or(0.0);
    let x = match v.var_type {
        VarType::Real if start == 0.0 => 1e-4,
        VarType::Real => start * 1.01,
        VarType::Integer if v.max.is_none_or(|max| start + 1.0 <= max) => start + 1.0,
        VarType::Integer => start - 1.0,
        VarType::Boolean => (start == 0.0) as i32 as f64,
    };
    assert_ne!(x, start, "{}", v.name);
    assert!(
        v.min.is_none_or(|min| x >= min) && v.max.is_none_or(|max| x <= max),
        "{} = {x} outside [{:?}, {:?}]",
        v.name,
        v.min,
        v.max
    );
    x
}

/// An instance in `state` that goes back there after each refused case, and the serialized
/// FMU state of a twin that only got an illegal call.
struct Refusals {
    fmu: Fmu,
    saved: fmi2FMUstate,
    twin_bytes: Vec<u8>,
    cases: usize,
}

impl Refusals {
    fn new(decl: &'static ModelDeclaration, state: S) -> Self {
        let twin = Fmu::new(decl);
        bring(&twin, state);
        assert_eq!(twin.cancel_step(), fmi2Error);
        let s = twin.get_state();
        let twin_bytes = twin.serialize(s);
        let fmu = Fmu::new(decl);
        bring(&fmu, state);
        let saved = fmu.get_state();
        Refusals {
            fmu,
            saved,
            twin_bytes,
            cases: 0,
        }
    }

    /// `call` must be refused with a message containing `text` and change nothing.
    fn refused(&mut self, ctx: &str, text: &str, call: impl FnOnce(&Fmu) -> fmi2Status) {
        self.fmu.clear_log();
        assert_eq!(call(&self.fmu), fmi2Error, "{ctx} must be refused");
        let message = self.fmu.last_error();
        assert!(message.contains(text), "{ctx}: {message}");
        let s = self.fmu.get_state();
        let bytes = self.fmu.serialize(s);
        assert!(bytes == self.twin_bytes, "{ctx}: the refused call changed the instance");
        let mut s = s;
        assert_eq!(self.fmu.free_state(&mut s), fmi2OK);
        assert_eq!(self.fmu.set_state(self.saved), fmi2OK);
        self.cases += 1;
    }
}

fn variables_where(decl: &'static ModelDeclaration, f: impl Fn(&Variable) -> bool) -> Vec<&'static Variable> {
    decl.variables.iter().filter(|v| f(v)).collect()
}

fn is_input(v: &Variable) -> bool {
    v.causality == Causality::Input
}
fn is_tunable(v: &Variable) -> bool {
    v.causality == Causality::Parameter && v.variability == Variability::Tunable
}
fn is_fixed(v: &Variable) -> bool {
    v.causality == Causality::Parameter && v.variability == Variability::Fixed
}
fn is_computed(v: &Variable) -> bool {
    matches!(
        v.causality,
        Causality::Output | Causality::CalculatedParameter | Causality::Local | Causality::Independent
    )
}

/// Sets `v` to a new value in `state` and checks it is accepted and read back (in
/// instantiated: after entering initialisation mode), and that the FMU still steps.
fn accepted_in(decl: &'static ModelDeclaration, v: &Variable, state: S) {
    let ctx = format!("{} {} in {state:?}", decl.info.model_identifier, v.name);
    let fmu = Fmu::new(decl);
    bring(&fmu, state);
    let x = new_value(v);
    assert_eq!(
        set_as(&fmu, v.value_reference, v.var_type, x),
        fmi2OK,
        "{ctx}: {:?}",
        fmu.errors()
    );
    let mut t = 0.0;
    match state {
        S::Instantiated => {
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK, "{ctx}: {:?}", fmu.errors());
            assert_eq!(get_as(&fmu, v.value_reference, v.var_type), (fmi2OK, x), "{ctx}");
            assert_eq!(fmu.exit_initialization_mode(), fmi2OK, "{ctx}: {:?}", fmu.errors());
        }
        S::InitializationMode => {
            assert_eq!(get_as(&fmu, v.value_reference, v.var_type), (fmi2OK, x), "{ctx}");
            assert_eq!(fmu.exit_initialization_mode(), fmi2OK, "{ctx}: {:?}", fmu.errors());
        }
        S::StepComplete => t = 2.0 * H,
    }
    assert_eq!(get_as(&fmu, v.value_reference, v.var_type), (fmi2OK, x), "{ctx}");
    assert_eq!(fmu.step(t, H), fmi2OK, "{ctx}: {:?}", fmu.errors());
    assert_eq!(
        get_as(&fmu, v.value_reference, v.var_type),
        (fmi2OK, x),
        "{ctx} after a step"
    );
}

/// Every variable `selected` picks, some in every FMU, is accepted in every settable state
/// ([`accepted_in`]); the number of (variable, state) cases.
fn accepted_whenever_settable(selected: impl Fn(&Variable) -> bool) -> usize {
    let mut n = 0;
    for decl in all_declarations() {
        let variables = variables_where(decl, &selected);
        assert!(!variables.is_empty(), "{}", decl.info.model_identifier);
        for v in variables {
            for state in SETTABLE {
                accepted_in(decl, v, state);
                n += 1;
            }
        }
    }
    n
}

/// The comparison is sensitive: an accepted set, followed by the twin's illegal call, gives a
/// different FMU state.
#[test]
fn the_twin_comparison_detects_a_change() {
    for decl in all_declarations() {
        for state in SETTABLE {
            let r = Refusals::new(decl, state);
            let input = variables_where(decl, is_input)[0];
            assert_eq!(
                set_as(&r.fmu, input.value_reference, VarType::Real, new_value(input)),
                fmi2OK
            );
            assert_eq!(r.fmu.cancel_step(), fmi2Error);
            let s = r.fmu.get_state();
            assert!(
                r.fmu.serialize(s) != r.twin_bytes,
                "{} {state:?}",
                decl.info.model_identifier
            );
        }
    }
}

#[test]
fn inputs_can_be_set_whenever_setting_is_allowed() {
    let n = accepted_whenever_settable(is_input);
    println!("inputs: {n} variable x state cases accepted");
}

#[test]
fn tunable_parameters_can_be_set_between_steps() {
    let mut n = accepted_whenever_settable(is_tunable);
    for decl in all_declarations() {
        let tunables = variables_where(decl, is_tunable);
        // Between steps the change is reported as an event and acts from the next step on.
        let fmu = Fmu::new(decl);
        bring(&fmu, S::StepComplete);
        fmu.clear_log();
        let v = tunables[0];
        assert_eq!(set_as(&fmu, v.value_reference, v.var_type, new_value(v)), fmi2OK);
        assert!(
            fmu.messages()
                .iter()
                .any(|m| m.1 == "logEvents" && m.2.contains(&v.name) && m.2.contains("changed")),
            "{:?}",
            fmu.messages()
        );
        // A tunable value the model refuses is refused by fmi2SetReal itself, and changes nothing.
        for (name, bad, text) in [
            ("plant.friction.b", -1.0, "friction.b"),
            ("plant.friction.eps", 0.0, "friction.eps"),
            ("ctrl.lambda_phi", -5.0, "ctrl.lambda_phi"),
            ("ctrl.F_mean", -1.0, "ctrl.F_mean"),
        ] {
            let Some(var) = decl.by_name(name) else { continue };
            let mut r = Refusals::new(decl, S::StepComplete);
            let ctx = format!("{} {name} = {bad} between steps", decl.info.model_identifier);
            r.refused(&ctx, text, |f| f.set_reals(&[var.value_reference], &[bad]));
            // and a set of several values with one bad one sets none of them
            if let Some(good) = tunables.iter().find(|t| t.name != name && t.var_type == VarType::Real) {
                let vrs = [good.value_reference, var.value_reference];
                let xs = [new_value(good), bad];
                r.refused(&ctx, text, |f| f.set_reals(&vrs, &xs));
            }
            n += r.cases;
        }
    }
    println!("tunable parameters: {n} cases");
}

/// A tunable parameter set between steps acts from the next step on: twin instances run in
/// step, one gets the new value, and after one more step the output the parameter drives
/// differs between them (and was bit-identical before). A set that is only stored, or only
/// read back, fails here.
#[test]
fn tunable_parameters_set_between_steps_act_on_the_outputs() {
    // (tunable, new value, an output it drives within one communication step). ctrl.model.g
    // acts only away from phi = 0, where gravity has a torque: fmi2_closed_loop_c_calls.rs checks it.
    let cases: &[(&str, f64, &str)] = &[
        ("plant.g", 2.0 * 9.81, "omega[1]"),
        ("plant.friction.b", 1.0, "omega[1]"),
        ("ctrl.lambda_phi", 150.0, "mdot[1]"),
        ("ctrl.lambda_F", 700.0, "mdot[1]"),
        ("ctrl.F_mean", 70.0, "mdot[1]"),
        ("ctrl.traj.amplitude[1]", 0.1, "mdot[1]"),
    ];
    let mut n = 0;
    for decl in all_declarations() {
        let twins = || {
            let fmu = Fmu::new(decl);
            let mut start: Vec<(&str, f64)> = Vec::new();
            if decl.by_name("plant.noise.enabled").is_some() {
                start.push(("plant.noise.enabled", 0.0));
            }
            fmu.init(&start);
            if decl.by_name("mdot[1]").is_some_and(|v| v.causality == Causality::Input) {
                // the plant alone: tip the plate so that gravity and friction act
                assert_eq!(fmu.set("mdot[1]", 0.002), fmi2OK);
            }
            if decl
                .by_name("p_meas[1]")
                .is_some_and(|v| v.causality == Causality::Input)
            {
                // the controller alone: measured pressures at an operating point (4.45 bar),
                // where the commanded flows are not saturated at the valve limit
                for i in 1..=3 {
                    assert_eq!(fmu.set(&format!("p_meas[{i}]"), 4.45e5), fmi2OK);
                }
            }
            fmu
        };
        for &(name, x, output) in cases {
            let Some(v) = decl.by_name(name) else { continue };
            assert!(is_tunable(v), "{name}");
            assert_ne!(v.start, Some(x), "{name}: the new value must differ from the start");
            let ctx = format!("{} {name} = {x}", decl.info.model_identifier);
            let (kept, changed) = (twins(), twins());
            let t = kept.run(0.0, H, 20);
            changed.run(0.0, H, 20);
            assert_eq!(
                kept.get(output).to_bits(),
                changed.get(output).to_bits(),
                "{ctx}: twins"
            );
            assert_eq!(changed.set(name, x), fmi2OK, "{ctx}: {:?}", changed.errors());
            kept.run(t, H, 1);
            changed.run(t, H, 1);
            let (before, after) = (kept.get(output), changed.get(output));
            assert!(before != after, "{ctx}: {output} stayed {before}");
            n += 1;
        }
    }
    assert!(n >= 9, "{n} cases");
    println!("tunables between steps: {n} cases change their output");
}

#[test]
fn fixed_parameters_only_before_exit_initialization_mode() {
    let mut accepted = 0;
    let mut refused = 0;
    for decl in all_declarations() {
        let fixed = variables_where(decl, is_fixed);
        assert!(!fixed.is_empty());
        let mut r = Refusals::new(decl, S::StepComplete);
        for v in &fixed {
            for state in [S::Instantiated, S::InitializationMode] {
                let ctx = format!("{} {} in {state:?}", decl.info.model_identifier, v.name);
                let fmu = Fmu::new(decl);
                bring(&fmu, state);
                let x = new_value(v);
                assert_eq!(set_as(&fmu, v.value_reference, v.var_type, x), fmi2OK, "{ctx}");
                if state == S::Instantiated {
                    assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
                    assert_eq!(fmu.enter_initialization_mode(), fmi2OK, "{ctx}: {:?}", fmu.errors());
                }
                assert_eq!(fmu.exit_initialization_mode(), fmi2OK, "{ctx}: {:?}", fmu.errors());
                assert_eq!(get_as(&fmu, v.value_reference, v.var_type), (fmi2OK, x), "{ctx}");
                accepted += 1;
            }
            let ctx = format!("{} {} after initialisation", decl.info.model_identifier, v.name);
            let x = v.start.unwrap_or(0.0); // even its own start value
            r.refused(&ctx, "fixed parameter", |f| set_as(f, v.value_reference, v.var_type, x));
        }
        // A set mixing an input (allowed) with a fixed parameter sets nothing.
        let input = variables_where(decl, is_input)[0];
        let p = fixed
            .iter()
            .find(|v| v.var_type == VarType::Real)
            .expect("a Real fixed parameter");
        let vrs = [input.value_reference, p.value_reference];
        let xs = [new_value(input), new_value(p)];
        r.refused("input + fixed parameter", "fixed parameter", |f| f.set_reals(&vrs, &xs));
        refused += r.cases;
    }
    println!("fixed parameters: {accepted} accepted before exitInitializationMode, {refused} refused after");
}

#[test]
fn outputs_calculated_parameters_and_time_are_never_settable() {
    let mut n = 0;
    for decl in all_declarations() {
        let computed = variables_where(decl, is_computed);
        assert!(computed.iter().any(|v| v.causality == Causality::Independent));
        assert!(computed.iter().any(|v| v.causality == Causality::Output));
        for state in SETTABLE {
            let mut r = Refusals::new(decl, state);
            for v in &computed {
                let ctx = format!("{} {} in {state:?}", decl.info.model_identifier, v.name);
                r.refused(&ctx, "cannot be set", |f| {
                    set_as(f, v.value_reference, v.var_type, 0.25)
                });
            }
            n += r.cases;
        }
    }
    let plant = all_declarations()[0];
    assert_eq!(
        plant.by_name("plant.h").map(|v| v.causality),
        Some(Causality::CalculatedParameter)
    );
    println!("outputs, calculated parameters, time: {n} refusals");
}

#[test]
fn setters_and_getters_of_the_wrong_type_are_refused() {
    let types = [VarType::Real, VarType::Integer, VarType::Boolean];
    let mut n = 0;
    for decl in all_declarations() {
        for state in [S::Instantiated, S::StepComplete] {
            let mut r = Refusals::new(decl, state);
            for v in &decl.variables {
                for ty in types.iter().copied().filter(|t| *t != v.var_type) {
                    let ctx = format!("{} {} set as {ty:?} in {state:?}", decl.info.model_identifier, v.name);
                    let x = v.start.unwrap_or(1.0);
                    r.refused(&ctx, "is of type", |f| set_as(f, v.value_reference, ty, x));
                    if state == S::StepComplete {
                        r.refused(&ctx, "is of type", |f| get_as(f, v.value_reference, ty).0);
                    }
                }
            }
            n += r.cases;
        }
    }
    println!("type mismatches: {n} refusals");
}
