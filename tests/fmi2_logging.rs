//! Logging through the importer's callback. The declared categories (modelDescription.xml
//! `LogCategories`, from `LOG_CATEGORIES`) are the filter:
//!
//! | category | status | what | default with loggingOn = fmi2True |
//! |---|---|---|---|
//! | logStatusError | fmi2Error (fmi2Fatal for an internal panic) | every refused call, and why | on |
//! | logStatusWarning | fmi2Warning | clamped references, inverse-kinematics failures | on |
//! | logEvents | fmi2OK | initialisation done, tunable parameters changed, force floor (in)active | on |
//! | logCalls | fmi2OK | the name of every FMI function called | off |
//!
//! `loggingOn = fmi2False` at instantiation switches every category off (errors included);
//! fmi2SetDebugLogging(on, 0, NULL) switches all four, with names only those named (the others
//! keep their setting); an unknown name is an error that changes nothing. `%` in messages is
//! doubled (importers pass the message to printf as the format); the importer's
//! componentEnvironment and the instance name come back with every message.

mod fmi2_common;

use fmi2_common::{Fmu, Instantiation};
use pneumatic_robot::declaration::variables::ModelDeclaration;
use pneumatic_robot::fmi::logging::LOG_CATEGORIES;
use pneumatic_robot::fmi2::model_description::{generate, guid};
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;

const H: f64 = 1e-3;

fn categories(fmu: &Fmu) -> Vec<String> {
    fmu.messages().into_iter().map(|m| m.1).collect()
}

fn count(fmu: &Fmu, category: &str) -> usize {
    categories(fmu).iter().filter(|c| *c == category).count()
}

/// Produces one message of each category where the model has one: an error (illegal call, on
/// a throw-away copy of the instance state), events (initialisation, a tunable change), a
/// warning (a clamped external reference, controller FMUs only).
fn provoke(fmu: &Fmu) {
    let decl = fmu.decl;
    if decl.by_name("ctrl.traj.mode").is_some() {
        fmu.set_any("ctrl.traj.mode", 0.0);
        fmu.set_any("phi_ref[1]", 1.0); // beyond ctrl.traj.phi_limit = 0.3 rad
    }
    fmu.init_default();
    let t = fmu.run(0.0, H, 2);
    let tunable = decl
        .variables
        .iter()
        .find(|v| v.variability == pneumatic_robot::declaration::variables::Variability::Tunable)
        .unwrap();
    assert_eq!(fmu.set(&tunable.name, tunable.start.unwrap() * 1.01), fmi2OK);
    fmu.run(t, H, 1);
    let saved = fmu.get_state();
    assert_eq!(fmu.enter_initialization_mode(), fmi2Error);
    assert_eq!(fmu.set_state(saved), fmi2OK);
}

fn has_warnings(decl: &ModelDeclaration) -> bool {
    decl.by_name("ctrl.traj.mode").is_some()
}

#[test]
fn the_declared_categories_are_the_ones_logged() {
    for decl in all_declarations() {
        let (xml, _) = generate(decl).expect("model description");
        for (name, _) in LOG_CATEGORIES {
            assert!(xml.contains(&format!("<Category name=\"{name}\"")), "{name} declared");
        }
        let fmu = Fmu::with_logging(decl, true);
        assert_eq!(fmu.set_debug_logging(true, &[]), fmi2OK);
        provoke(&fmu);
        for (category, status) in fmu.messages().iter().map(|m| (m.1.clone(), m.0)) {
            assert!(
                LOG_CATEGORIES.iter().any(|(n, _)| *n == category),
                "undeclared category {category}"
            );
            let expected: &[i32] = match category.as_str() {
                "logStatusError" => &[fmi2Error as i32, fmi2Fatal as i32],
                "logStatusWarning" => &[fmi2Warning as i32],
                _ => &[fmi2OK as i32],
            };
            assert!(expected.contains(&status), "{category} with status {status}");
        }
        for (name, _) in LOG_CATEGORIES {
            if name != "logStatusWarning" || has_warnings(decl) {
                assert!(
                    count(&fmu, name) > 0,
                    "{} logged nothing under {name}",
                    decl.info.model_identifier
                );
            }
        }
    }
}

#[test]
fn defaults_are_all_but_log_calls() {
    for decl in all_declarations() {
        let fmu = Fmu::with_logging(decl, true);
        provoke(&fmu);
        let id = decl.info.model_identifier;
        assert!(count(&fmu, "logStatusError") > 0, "{id}");
        assert!(count(&fmu, "logEvents") > 0, "{id}");
        assert!(
            fmu.messages()
                .iter()
                .any(|m| m.1 == "logEvents" && m.2.contains("initialised")),
            "{id}"
        );
        assert!(
            fmu.messages()
                .iter()
                .any(|m| m.1 == "logEvents" && m.2.contains("changed from")),
            "{id}"
        );
        if has_warnings(decl) {
            assert!(
                fmu.messages()
                    .iter()
                    .any(|m| m.1 == "logStatusWarning" && m.2.contains("clamped")),
                "{id}: {:?}",
                fmu.messages()
            );
        }
        assert_eq!(count(&fmu, "logCalls"), 0, "{id}: logCalls is off by default");
    }
}

#[test]
fn log_calls_traces_every_call_when_asked_for() {
    for decl in all_declarations() {
        let fmu = Fmu::with_logging(decl, true);
        assert_eq!(fmu.set_debug_logging(true, &["logCalls"]), fmi2OK);
        fmu.clear_log();
        fmu.init_default();
        fmu.run(0.0, H, 3);
        let calls: Vec<String> = fmu
            .messages()
            .into_iter()
            .filter(|m| m.1 == "logCalls")
            .map(|m| m.2)
            .collect();
        assert_eq!(
            calls,
            [
                "fmi2SetupExperiment",
                "fmi2EnterInitializationMode",
                "fmi2ExitInitializationMode",
                "fmi2DoStep",
                "fmi2DoStep",
                "fmi2DoStep"
            ]
        );
        // and off again by name; the other categories keep their setting
        assert_eq!(fmu.set_debug_logging(false, &["logCalls"]), fmi2OK);
        fmu.clear_log();
        assert_eq!(fmu.step(99.0, H), fmi2Error);
        assert_eq!(categories(&fmu), ["logStatusError"]);
    }
}

#[test]
fn each_category_can_be_switched_off_alone() {
    for decl in all_declarations() {
        for (off, _) in LOG_CATEGORIES {
            let fmu = Fmu::with_logging(decl, true);
            assert_eq!(fmu.set_debug_logging(true, &[]), fmi2OK); // all four on
            assert_eq!(fmu.set_debug_logging(false, &[off]), fmi2OK);
            fmu.clear_log(); // that call itself was traced while logCalls was on
            provoke(&fmu);
            assert_eq!(count(&fmu, off), 0, "{} with {off} off", decl.info.model_identifier);
            for (other, _) in LOG_CATEGORIES.iter().filter(|(n, _)| *n != off) {
                if *other != "logStatusWarning" || has_warnings(decl) {
                    assert!(count(&fmu, other) > 0, "{other} still on");
                }
            }
        }
    }
}

#[test]
fn logging_off_reports_errors_only() {
    for decl in all_declarations() {
        // loggingOn = false at instantiation: warnings, events and calls are silent, but the
        // errors arrive (docs/model.md §7), each under logStatusError with status fmi2Error.
        let fmu = Fmu::with_logging(decl, false);
        provoke(&fmu);
        assert_eq!(fmu.step(99.0, H), fmi2Error);
        assert_eq!(categories(&fmu), ["logStatusError", "logStatusError"]);
        let errors: Vec<_> = fmu.messages().into_iter().map(|(status, _, m)| (status, m)).collect();
        assert_eq!(errors.len(), 2, "{errors:?}");
        assert!(
            errors.iter().all(|(status, _)| *status == fmi2Error as i32),
            "{errors:?}"
        );
        assert!(
            errors[0]
                .1
                .starts_with("fmi2EnterInitializationMode: illegal call sequence"),
            "{errors:?}"
        );
        assert!(
            errors[1].1.starts_with("fmi2DoStep: communication point 99"),
            "{errors:?}"
        );
        // switching logStatusError off by name silences them
        fmu.clear_log();
        assert_eq!(fmu.set_debug_logging(false, &["logStatusError"]), fmi2OK);
        assert_eq!(fmu.step(99.0, H), fmi2Error);
        assert!(fmu.messages().is_empty(), "{:?}", fmu.messages());
        // and so does fmi2SetDebugLogging(fmi2False, 0, NULL), which switches every category
        let fmu = Fmu::with_logging(decl, true);
        assert_eq!(fmu.set_debug_logging(false, &[]), fmi2OK);
        provoke(&fmu);
        assert!(fmu.messages().is_empty(), "{:?}", fmu.messages());
    }
}

#[test]
fn unknown_categories_are_refused_and_change_nothing() {
    for decl in all_declarations() {
        let fmu = Fmu::with_logging(decl, true);
        assert_eq!(fmu.set_debug_logging(false, &["logEvents", "logNothing"]), fmi2Error);
        let m = fmu.last_error();
        assert!(
            m.contains("unknown log category \"logNothing\"") && m.contains("logCalls"),
            "{m}"
        );
        // logEvents is still on (nothing changed), logCalls still off
        assert_eq!(fmu.reset(), fmi2OK);
        fmu.clear_log();
        fmu.init_default();
        assert!(count(&fmu, "logEvents") > 0);
        assert_eq!(count(&fmu, "logCalls"), 0);
    }
}

#[test]
fn percent_signs_are_doubled_in_every_message() {
    for decl in all_declarations() {
        let fmu = Fmu::with_logging(decl, true);
        assert_eq!(fmu.set_debug_logging(true, &["100%", "%s%n%d"]), fmi2Error);
        // what the FMU passed to the logger, before printf
        let m = fmu.formats().last().cloned().unwrap();
        assert!(m.contains("\"100%%\""), "{m}");
        assert_ne!(m.replace("%%", ""), m);
        assert!(
            !m.replace("%%", "").contains('%'),
            "a single % would be a printf directive: {m}"
        );
        // and in everything else logged in a full run
        assert_eq!(fmu.reset(), fmi2OK);
        assert_eq!(fmu.set_debug_logging(true, &[]), fmi2OK);
        provoke(&fmu);
        for m in fmu.formats() {
            assert!(!m.replace("%%", "").contains('%'), "{m}");
        }
    }
}

/// The round trip through an importer's printf: the logger (tests/c/test_logger.c) formats
/// what the FMU passed with vsnprintf, and a literal `%`, even one that looks like a directive,
/// arrives as one `%`.
#[test]
fn a_literal_percent_arrives_once_after_printf_formatting() {
    for decl in all_declarations() {
        let fmu = Fmu::with_logging(decl, true);
        for (name, echoed) in [("100%", "\"100%\""), ("%s%n%d", "\"%s%n%d\"")] {
            fmu.clear_log();
            assert_eq!(fmu.set_debug_logging(true, &[name]), fmi2Error);
            let m = fmu.last_error();
            assert!(m.contains(&format!("unknown log category {echoed}")), "{m}");
            assert!(!m.contains("%%"), "{m}");
            assert_eq!(fmu.reset(), fmi2OK);
        }
    }
}

#[test]
fn the_component_environment_and_instance_name_come_back() {
    for decl in all_declarations() {
        // two instances, two environments (each a different sink): each message arrives at the
        // environment of its own instance, with that instance's name
        let g = guid(decl);
        let [first, second] = ["first", "second 100%"].map(|name| {
            let args = Instantiation {
                name: Some(name),
                fmu_type: fmi2CoSimulation,
                guid: Some(&g),
                resource: Some("file:///tmp"),
                logging_on: true,
            };
            Fmu::instantiate(decl, &args).0.expect("instance")
        });
        assert_eq!(first.step(0.0, H), fmi2Error);
        assert_eq!(second.step(0.0, H), fmi2Error);
        assert_eq!(second.step(0.0, H), fmi2Error);
        assert_eq!(first.messages().len(), 1);
        assert_eq!(second.messages().len(), 2);
        assert!(first.sink.names.lock().unwrap().iter().all(|n| n == "first"));
        // the instance name is an argument, not a format: passed unchanged
        assert!(second.sink.names.lock().unwrap().iter().all(|n| n == "second 100%"));
    }
}
