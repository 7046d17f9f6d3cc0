//! The plant FMU driven through its exported C functions: life cycle, refusals, FMU state.

mod common;

use common::Fmu;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::models::plant::PlantModel;
use pneumatic_robot::models::CoSimModel;
use std::ffi::CStr;

fn decl() -> &'static pneumatic_robot::models::variables::ModelDeclaration {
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
    assert_eq!(fmi2Terminate(fmu.c), fmi2OK);
    assert_eq!(fmi2Reset(fmu.c), fmi2OK);
    fmu.init(&[]);
    assert_eq!(fmu.get("phi[1]"), 0.0);
}

#[test]
fn wrong_guid_and_model_exchange_give_no_instance_and_a_message() {
    let (fmu, messages) = Fmu::try_new(decl(), "{00000000-0000-0000-0000-000000000000}", "file:///tmp");
    assert!(fmu.is_none());
    assert!(messages.iter().any(|m| m.contains("matches no model")), "{messages:?}");
    for bad in ["", "http://example.com/x"] {
        let (fmu, messages) = Fmu::try_new(decl(), &pneumatic_robot::models::model_description::guid(decl()), bad);
        assert!(fmu.is_none(), "{bad}");
        assert!(messages.iter().any(|m| m.contains("resource location")), "{messages:?}");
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
    assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2Error);
    assert_eq!(fmi2Reset(fmu.c), fmi2OK);
    fmu.init(&[]);
    assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2Error);
}

#[test]
fn bad_value_references_null_arrays_and_non_finite_values_are_refused() {
    let fmu = Fmu::new(decl());
    fmu.init(&[]);
    let mut v = 0.0;
    assert_eq!(fmi2GetReal(fmu.c, [100_000u32].as_ptr(), 1, &mut v), fmi2Error);
    assert!(fmu.last_error().contains("unknown value reference 100000"));
    fmi2Reset(fmu.c);
    fmu.init(&[]);
    assert_eq!(fmi2GetReal(fmu.c, std::ptr::null(), 1, &mut v), fmi2Error);
    assert!(fmu.last_error().contains("NULL"));
    fmi2Reset(fmu.c);
    fmu.init(&[]);
    // A multi-value set with one bad entry sets nothing: the valid value for mdot[1] must not
    // arrive (getters still answer in the error state).
    let before = fmu.get("mdot[1]");
    let vrs = [fmu.vr("mdot[1]"), fmu.vr("mdot[2]")];
    assert_eq!(
        fmi2SetReal(fmu.c, vrs.as_ptr(), 2, [0.004, f64::NAN].as_ptr()),
        fmi2Error
    );
    assert!(fmu.last_error().contains("not a finite number"));
    assert_eq!(fmu.get("mdot[1]"), before);
    fmi2Reset(fmu.c);
    fmu.init(&[]);
    // Outputs and fixed parameters after initialisation cannot be set.
    assert_eq!(fmu.set("phi[1]", 0.1), fmi2Error);
    fmi2Reset(fmu.c);
    fmu.init(&[]);
    assert_eq!(fmu.set("plant.I1", 1e-3), fmi2Error);
    assert!(fmu.last_error().contains("fixed parameter"));
    fmi2Reset(fmu.c);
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
        fmi2Reset(fmu.c);
        fmu.init(&[]);
    }
    assert_eq!(fmu.step(0.5, 1e-3), fmi2Error);
    assert!(fmu.last_error().contains("does not match"));
    fmi2Reset(fmu.c);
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
    assert_eq!(fmi2GetFMUstate(fmu.c, &mut state), fmi2OK);
    let mut size = 0usize;
    assert_eq!(fmi2SerializedFMUstateSize(fmu.c, state, &mut size), fmi2OK);
    let mut bytes = vec![0i8; size];
    assert_eq!(fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size), fmi2OK);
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
    assert_eq!(fmi2SetFMUstate(fmu.c, state), fmi2OK);
    assert_eq!(run(&fmu), reference, "restored state");
    let other = Fmu::new(decl());
    let mut restored = std::ptr::null_mut();
    assert_eq!(
        fmi2DeSerializeFMUstate(other.c, bytes.as_ptr(), size, &mut restored),
        fmi2OK
    );
    assert_eq!(fmi2SetFMUstate(other.c, restored), fmi2OK);
    assert_eq!(run(&other), reference, "deserialized into another instance");
    // Corruption and truncation are caught.
    let mut corrupted = bytes.clone();
    corrupted[size / 2] ^= 0x55;
    let mut s2 = std::ptr::null_mut();
    assert_eq!(
        fmi2DeSerializeFMUstate(other.c, corrupted.as_ptr(), size, &mut s2),
        fmi2Error
    );
    assert!(other.last_error().contains("corrupted"), "{}", other.last_error());
    fmi2Reset(other.c);
    assert_eq!(
        fmi2DeSerializeFMUstate(other.c, bytes.as_ptr(), size - 7, &mut s2),
        fmi2Error
    );
    assert_eq!(fmi2FreeFMUstate(fmu.c, &mut state), fmi2OK);
    assert!(state.is_null());
}

#[test]
fn logging_off_is_silent_and_percent_is_escaped() {
    let fmu = Fmu::new(decl());
    assert_eq!(fmi2SetDebugLogging(fmu.c, 0, 0, std::ptr::null()), fmi2OK);
    assert_eq!(fmu.step(0.0, 1e-3), fmi2Error);
    assert!(fmu.sink.messages.lock().unwrap().is_empty());
    fmi2Reset(fmu.c);
    assert_eq!(fmi2SetDebugLogging(fmu.c, 1, 0, std::ptr::null()), fmi2OK);
    // An unknown category named "100%" is refused, and the message echoing it has the % doubled
    // because importers use it as a printf format.
    let name = std::ffi::CString::new("100%").unwrap();
    let names = [name.as_ptr()];
    assert_eq!(fmi2SetDebugLogging(fmu.c, 1, 1, names.as_ptr()), fmi2Error);
    let messages = fmu.sink.messages.lock().unwrap();
    let last = &messages.last().unwrap().2;
    assert!(last.contains("\"100%%\""), "{last}");
}
