//! The plant FMU driven through its exported C functions: life cycle, refusals, FMU state.

mod fmi2_common;

use fmi2_common::Fmu;
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::models::plant::PlantModel;
use std::ffi::CStr;

fn decl() -> &'static pneumatic_robot::declaration::variables::ModelDeclaration {
    PlantModel::declaration()
}

#[test]
fn version_and_platform() {
    assert_eq!(unsafe { CStr::from_ptr(fmi2GetVersion()) }.to_str().unwrap(), "2.0");
    assert_eq!(
        unsafe { CStr::from_ptr(fmi2GetTypesPlatform()) }.to_str().unwrap(),
        "default"
    );
}

#[test]
fn full_life_cycle_with_flow_into_muscle_one() {
    let fmu = Fmu::new(decl());
    fmu.init(&[("plant.noise.enabled", 0.0)]);
    let p0 = fmu.get("p[1]");
    assert_eq!(fmu.set("mdot[1]", 0.002), fmi2OK);
    let mut t = 0.0;
    for _ in 0..100 {
        assert_eq!(fmu.step(t, 1e-3), fmi2OK, "{:?}", fmu.errors());
        t += 1e-3;
    }
    assert!(fmu.get("p[1]") > p0);
    // Muscle 1 sits on the +y axis: pulling it tips the +y edge down, phi1 < 0.
    assert!(fmu.get("phi[1]") < -1e-3, "{}", fmu.get("phi[1]"));
    assert!((fmu.get("time") - 0.1).abs() < 1e-12);
    assert_eq!(fmu.terminate(), fmi2OK);
    assert_eq!(fmu.reset(), fmi2OK);
    fmu.init(&[]);
    assert_eq!(fmu.get("phi[1]"), 0.0);
}

#[test]
fn wrong_guid_and_model_exchange_give_no_instance_and_a_message() {
    let (fmu, messages) = Fmu::try_new(decl(), "{00000000-0000-0000-0000-000000000000}", "file:///tmp");
    assert!(fmu.is_none());
    assert!(messages.iter().any(|m| m.contains("matches no model")), "{messages:?}");
}

#[test]
fn any_resource_location_gives_a_working_instance() {
    // The FMUs need no resources (docs/model.md §7): forms importers pass are all accepted.
    let guid = pneumatic_robot::fmi2::model_description::guid(decl());
    for location in [
        "",
        "http://example.com/x",
        "relative/resources",
        "C:\\fmu\\resources",
        "file://server/share",
    ] {
        let (fmu, messages) = Fmu::try_new(decl(), &guid, location);
        let fmu = fmu.unwrap_or_else(|| panic!("{location:?} refused: {messages:?}"));
        fmu.init(&[]);
        assert_eq!(fmu.step(0.0, 1e-3), fmi2OK, "{location:?}");
    }
}

#[test]
fn calls_in_the_wrong_state_are_refused_with_a_message() {
    let fmu = Fmu::new(decl());
    // fmi2DoStep before initialisation
    assert_eq!(fmu.step(0.0, 1e-3), fmi2Error);
    assert!(
        fmu.last_error().contains("illegal call sequence"),
        "{}",
        fmu.last_error()
    );
    // in the error state only recovery is possible
    assert_eq!(fmu.enter_initialization_mode(), fmi2Error);
    assert_eq!(fmu.reset(), fmi2OK);
    fmu.init(&[]);
    assert_eq!(fmu.exit_initialization_mode(), fmi2Error);
}

#[test]
fn bad_value_references_null_arrays_and_non_finite_values_are_refused() {
    let fmu = Fmu::new(decl());
    fmu.init(&[]);
    let mut v = [0.0];
    assert_eq!(fmu.get_reals(&[100_000], &mut v), fmi2Error);
    assert!(fmu.last_error().contains("unknown value reference 100000"));
    fmu.reset();
    fmu.init(&[]);
    // SAFETY: a live instance; the NULL vr array announced as 1 element is what is tested
    // (the FMU checks it before reading), the value pointer has room for 1.
    let status = unsafe { fmi2GetReal(fmu.c(), std::ptr::null(), 1, v.as_mut_ptr()) };
    assert_eq!(status, fmi2Error);
    assert!(fmu.last_error().contains("NULL"));
    fmu.reset();
    fmu.init(&[]);
    // A multi-value set with one bad entry sets nothing: the valid value for mdot[1] must not
    // arrive (getters still answer in the error state).
    let before = fmu.get("mdot[1]");
    let vrs = [fmu.vr("mdot[1]"), fmu.vr("mdot[2]")];
    assert_eq!(fmu.set_reals(&vrs, &[0.004, f64::NAN]), fmi2Error);
    assert!(fmu.last_error().contains("not a finite number"));
    assert_eq!(fmu.get("mdot[1]"), before);
    fmu.reset();
    fmu.init(&[]);
    // Outputs and fixed parameters after initialisation cannot be set.
    assert_eq!(fmu.set("phi[1]", 0.1), fmi2Error);
    fmu.reset();
    fmu.init(&[]);
    assert_eq!(fmu.set("plant.I1", 1e-3), fmi2Error);
    assert!(fmu.last_error().contains("fixed parameter"));
    fmu.reset();
    fmu.init(&[]);
    // Tunable parameters may change between steps.
    assert_eq!(fmu.set("plant.friction.b", 0.2), fmi2OK);
    assert_eq!(fmu.step(0.0, 1e-3), fmi2OK);
}

#[test]
fn bad_step_sizes_and_time_mismatch_are_refused_but_rounding_is_accepted() {
    let fmu = Fmu::new(decl());
    fmu.init(&[]);
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(fmu.step(0.0, h), fmi2Error, "h = {h}");
        fmu.reset();
        fmu.init(&[]);
    }
    assert_eq!(fmu.step(0.5, 1e-3), fmi2Error);
    assert!(fmu.last_error().contains("does not match"));
    fmu.reset();
    fmu.init(&[]);
    // 0.1 + 0.2 != 0.3 in floating point; the master's rounding must not matter.
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    assert_eq!(fmu.step(0.1, 0.2), fmi2OK);
    assert_eq!(fmu.step(0.1 + 0.2, 0.1), fmi2OK, "{:?}", fmu.errors());
}

#[test]
fn restored_and_deserialized_states_continue_bit_identically() {
    let fmu = Fmu::new(decl());
    fmu.init(&[]); // noise on: the generator state must be saved too
    fmu.set("mdot[2]", 0.003);
    let mut t = 0.0;
    for _ in 0..20 {
        assert_eq!(fmu.step(t, 1e-3), fmi2OK);
        t += 1e-3;
    }
    let mut state = std::ptr::null_mut();
    assert_eq!(fmu.get_state_into(&mut state), fmi2OK);
    let (status, size) = fmu.serialized_size(state);
    assert_eq!(status, fmi2OK);
    let mut bytes = vec![0u8; size];
    assert_eq!(fmu.serialize_into(state, &mut bytes), fmi2OK);
    let run = |fmu: &Fmu| {
        let mut t = t;
        let mut outputs = Vec::new();
        for _ in 0..30 {
            assert_eq!(fmu.step(t, 1e-3), fmi2OK);
            t += 1e-3;
            outputs.push(fmu.get_all_reals());
        }
        outputs
    };
    let reference = run(&fmu);
    assert_eq!(fmu.set_state(state), fmi2OK);
    assert_eq!(run(&fmu), reference, "restored state");
    let other = Fmu::new(decl());
    let mut restored = std::ptr::null_mut();
    assert_eq!(other.deserialize_into(&bytes, &mut restored), fmi2OK);
    assert_eq!(other.set_state(restored), fmi2OK);
    assert_eq!(run(&other), reference, "deserialized into another instance");
    // Corruption and truncation are caught.
    let mut corrupted = bytes.clone();
    corrupted[size / 2] ^= 0x55;
    let mut s2 = std::ptr::null_mut();
    assert_eq!(other.deserialize_into(&corrupted, &mut s2), fmi2Error);
    assert!(other.last_error().contains("corrupted"), "{}", other.last_error());
    other.reset();
    assert_eq!(other.deserialize_into(&bytes[..size - 7], &mut s2), fmi2Error);
    assert_eq!(fmu.free_state(&mut state), fmi2OK);
    assert!(state.is_null());
}

#[test]
fn logging_off_is_silent_and_percent_is_escaped() {
    let fmu = Fmu::new(decl());
    assert_eq!(fmu.set_debug_logging(false, &[]), fmi2OK);
    assert_eq!(fmu.step(0.0, 1e-3), fmi2Error);
    assert!(fmu.sink.messages.lock().unwrap().is_empty());
    fmu.reset();
    assert_eq!(fmu.set_debug_logging(true, &[]), fmi2OK);
    // An unknown category named "100%" is refused, and the message echoing it has the % doubled
    // because importers use it as a printf format: the logger's printf turns it back into one.
    assert_eq!(fmu.set_debug_logging(true, &["100%"]), fmi2Error);
    let format = fmu.formats().last().cloned().unwrap();
    assert!(format.contains("\"100%%\""), "{format}");
    assert!(fmu.last_error().contains("\"100%\""), "{}", fmu.last_error());
}
