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
//! fatal no setter is allowed at all (see fmi_state_table.rs).
//!
//! "A refused call changes nothing" is checked through FMU states: after the refused call the
//! instance's serialized FMU state must be byte-identical to that of a twin instance that went
//! through the same calls but got an illegal call (fmi2CancelStep) instead, which only moves it
//! to the error state. The twin's state is computed once per FMU and state; the instance under
//! test goes back to its saved state with fmi2SetFMUstate after every case.

mod common;

use common::Fmu;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot::models::variables::{Causality, ModelDeclaration, VarType, Variability, Variable};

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
        VarType::Real => fmi2SetReal(fmu.c(), &vr, 1, &x),
        VarType::Integer => fmi2SetInteger(fmu.c(), &vr, 1, &(x as i32)),
        VarType::Boolean => fmi2SetBoolean(fmu.c(), &vr, 1, &((x != 0.0) as i32)),
    }
}

fn get_as(fmu: &Fmu, vr: u32, ty: VarType) -> (fmi2Status, f64) {
    match ty {
        VarType::Real => {
            let mut v = f64::NAN;
            (fmi2GetReal(fmu.c(), &vr, 1, &mut v), v)
        }
        VarType::Integer => {
            let mut v = 0;
            (fmi2GetInteger(fmu.c(), &vr, 1, &mut v), v as f64)
        }
        VarType::Boolean => {
            let mut v = 0;
            (fmi2GetBoolean(fmu.c(), &vr, 1, &mut v), v as f64)
        }
    }
}

/// A value different from the start value that the model accepts (Integer and Boolean
/// parameters keep their start value: their other codes are not all valid).
fn new_value(v: &Variable) -> f64 {
    let start = v.start.unwrap_or(0.0);
    match v.var_type {
        VarType::Real if start == 0.0 => 1e-4,
        VarType::Real => start * 1.01,
        _ => start,
    }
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
    let mut n = 0;
    for decl in all_declarations() {
        let inputs = variables_where(decl, is_input);
        assert!(!inputs.is_empty());
        for v in inputs {
            for state in SETTABLE {
                accepted_in(decl, v, state);
                n += 1;
            }
        }
    }
    println!("inputs: {n} variable x state cases accepted");
}

#[test]
fn tunable_parameters_can_be_set_between_steps() {
    let mut n = 0;
    for decl in all_declarations() {
        let tunables = variables_where(decl, is_tunable);
        assert!(!tunables.is_empty(), "{}", decl.info.model_identifier);
        for v in &tunables {
            for state in SETTABLE {
                accepted_in(decl, v, state);
                n += 1;
            }
        }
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
            r.refused(&ctx, text, |f| fmi2SetReal(f.c(), &var.value_reference, 1, &bad));
            // and a set of several values with one bad one sets none of them
            if let Some(good) = tunables.iter().find(|t| t.name != name && t.var_type == VarType::Real) {
                let vrs = [good.value_reference, var.value_reference];
                let xs = [new_value(good), bad];
                r.refused(&ctx, text, |f| fmi2SetReal(f.c(), vrs.as_ptr(), 2, xs.as_ptr()));
            }
            n += r.cases;
        }
    }
    println!("tunable parameters: {n} cases");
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
        r.refused("input + fixed parameter", "fixed parameter", |f| {
            fmi2SetReal(f.c(), vrs.as_ptr(), 2, xs.as_ptr())
        });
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
