//! FMU states of Model Exchange instances (all three FMUs, sensor noise on): saved in
//! continuous-time mode and in event mode, restored with fmi2SetFMUstate or serialized and
//! deserialized into a fresh ME instance, the simulation continues bit-identically (every Real,
//! Integer and Boolean and the continuous states at every output point, integrated by the
//! native ME driver of tests/fmi2_common/me.rs). A state saved by a co-simulation instance is
//! refused by a Model Exchange instance and vice versa, with a message.

mod fmi2_common;

use fmi2_common::me::{EventKind, MeDriver};
use fmi2_common::{drive_inputs, Fmu};
use pneumatic_robot::declaration::variables::ModelDeclaration;
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::models::all_declarations;

const H: f64 = 1e-3;
const RTOL: f64 = 1e-8;

/// Runs output points k0 .. k0 + n: inputs set in event mode at each point (as a master with
/// discrete-time inputs does), then integrated to the next point; all values as bits.
fn record(d: &mut MeDriver, k0: usize, n: usize) -> Vec<Vec<u64>> {
    (k0..k0 + n)
        .map(|k| {
            assert_eq!(d.fmu.enter_event_mode(), fmi2OK);
            drive_inputs(d.fmu, k);
            d.event(EventKind::Time, d.z.clone(), false);
            d.advance_to((k + 1) as f64 * H);
            let mut v = d.fmu.try_all_values().expect("values");
            v.extend(d.fmu.states());
            v.iter().map(|x| x.to_bits()).collect()
        })
        .collect()
}

/// Runs `check` for each FMU on a fresh ME instance (sensor noise on by default) with its
/// driver, started at 0 and run through output points 0 .. 20.
fn after_20_points(check: impl Fn(&'static ModelDeclaration, &Fmu, MeDriver)) {
    for decl in all_declarations() {
        let fmu = Fmu::new_me(decl);
        fmi2_common::assert_noise_on_by_default(decl);
        let mut d = MeDriver::start(&fmu, 0.0, &[], RTOL);
        record(&mut d, 0, 20);
        check(decl, &fmu, d);
    }
}

#[test]
fn states_saved_in_continuous_time_mode_continue_bit_identically() {
    after_20_points(|decl, fmu, mut d| {
        let id = decl.info.model_identifier;
        assert_eq!(fmu.fmi_state(), Some(FmiState::ContinuousTimeMode));
        let state = fmu.get_state();
        let bytes = fmu.serialize(state);
        let saved_driver = d.clone();
        let reference = record(&mut d, 20, 30);

        assert_eq!(fmu.set_state(state), fmi2OK);
        assert_eq!(fmu.fmi_state(), Some(FmiState::ContinuousTimeMode));
        let mut again = saved_driver.clone();
        assert_eq!(record(&mut again, 20, 30), reference, "{id}: restored state");

        let other = Fmu::new_me(decl);
        other.restore(&bytes);
        assert_eq!(other.fmi_state(), Some(FmiState::ContinuousTimeMode));
        let mut there = saved_driver.rebind(&other);
        assert_eq!(record(&mut there, 20, 30), reference, "{id}: deserialized state");
        println!("{id} (ME): continuous-time-mode state restored and deserialized, 30 output points bit-identical");
    });
}

#[test]
fn states_saved_in_event_mode_continue_bit_identically() {
    after_20_points(|decl, fmu, mut d| {
        let id = decl.info.model_identifier;
        // In event mode at t = 20 H, with the inputs of point 20 set but the event iteration
        // not yet run.
        assert_eq!(fmu.enter_event_mode(), fmi2OK);
        drive_inputs(fmu, 20);
        let state = fmu.get_state();
        let bytes = fmu.serialize(state);
        let saved_driver = d.clone();
        let finish = |d: &mut MeDriver| {
            assert_eq!(d.fmu.fmi_state(), Some(FmiState::EventMode));
            d.event(EventKind::Time, d.z.clone(), false);
            d.advance_to(21.0 * H);
            let mut first: Vec<u64> = d.fmu.try_all_values().unwrap().iter().map(|x| x.to_bits()).collect();
            first.extend(d.fmu.states().iter().map(|x| x.to_bits()));
            let mut all = vec![first];
            all.extend(record(d, 21, 20));
            all
        };
        let reference = finish(&mut d);
        assert_eq!(fmu.set_state(state), fmi2OK);
        assert_eq!(finish(&mut saved_driver.clone()), reference, "{id}: restored state");
        let other = Fmu::new_me(decl);
        other.restore(&bytes);
        assert_eq!(
            finish(&mut saved_driver.rebind(&other)),
            reference,
            "{id}: deserialized state"
        );
    });
}

#[test]
fn states_of_the_other_interface_are_refused() {
    for decl in all_declarations() {
        let cs = Fmu::new(decl);
        cs.init_default();
        cs.run(0.0, H, 2);
        let cs_state = cs.get_state();
        let cs_bytes = cs.serialize(cs_state);
        let me = Fmu::new_me(decl);
        let mut d = MeDriver::start(&me, 0.0, &[], RTOL);
        d.advance_to(2.0 * H);
        let me_state = me.get_state();
        let me_bytes = me.serialize(me_state);

        for (target, bytes, saved_by, into) in [
            (&me, &cs_bytes, "CoSimulation", "ModelExchange"),
            (&cs, &me_bytes, "ModelExchange", "CoSimulation"),
        ] {
            let before = target.try_all_values().unwrap();
            let (status, _) = target.deserialize(bytes);
            assert_eq!(status, fmi2Error);
            let m = target.last_error();
            assert!(
                m.starts_with("fmi2DeSerializeFMUstate: ")
                    && m.contains(&format!(
                        "the state was saved by a {saved_by} instance and cannot continue in this {into} instance"
                    )),
                "{m}"
            );
            assert_eq!(target.try_all_values().unwrap(), before, "nothing changed");
        }
        // A handle of the other instance is not one of this instance's states either.
        assert_eq!(me.reset(), fmi2OK);
        assert_eq!(me.set_state(cs_state), fmi2Error);
        assert!(
            me.last_error().contains("not a state of this instance"),
            "{}",
            me.last_error()
        );
    }
}
