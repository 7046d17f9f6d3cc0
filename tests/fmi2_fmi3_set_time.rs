//! Model Exchange time may not go back past what the standard allows, in FMI 2.0 and 3.0, for
//! all three FMUs. FMI 3.0 §3.2.1: the time set "must be larger or equal to startTime, the time at
//! the second last call to fmi3CompletedIntegratorStep, the time at the last call to
//! fmi3EnterEventMode"; FMI 2.0 §3.2.3: "as soon as an event occurred, going back in time is
//! forbidden". Times back to the last completed integrator step stay legal (a solver's
//! interpolation or a rejected step).
//!
//! Expected, from the standards' text: a refused time gives Error with a message naming the
//! limit, and the instance enters the error state; a legal one gives OK.
//!
//! Also here, for FMI 3.0 (FMI 2.0: tests/fmi2_me_driver.rs): a controller sample of the closed
//! loop reports that the continuous states' values changed, so that an importer restarts its
//! solver; a sensor sample of the plant, which changes outputs only, does not.

mod fmi2_common;
mod fmi3_common;

use fmi2_common::Fmu;
use fmi3_common::{Fmu3, Kind};
use pneumatic_robot::declaration::variables::ModelDeclaration;
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::fmi2::types::fmi2Status;
use pneumatic_robot::fmi3::types::fmi3Status;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot::models::closed_loop::ClosedLoopModel;
use pneumatic_robot::models::plant::PlantModel;

/// The Model Exchange calls this test makes, in either standard.
trait ModelExchange {
    /// Instantiates, initialises at `start` and enters Continuous-Time Mode.
    fn started(decl: &'static ModelDeclaration, start: f64) -> Self
    where
        Self: Sized;
    /// SetTime: whether it succeeded.
    fn set_time(&self, t: f64) -> bool;
    fn completed_integrator_step(&self);
    /// EnterEventMode, the event iteration, EnterContinuousTimeMode.
    fn event(&self);
    fn state(&self) -> Option<FmiState>;
    fn last_error(&self) -> String;
}

impl ModelExchange for Fmu {
    fn started(decl: &'static ModelDeclaration, start: f64) -> Self {
        let fmu = Fmu::new_me(decl);
        assert_eq!(fmu.setup_experiment(None, start, None), fmi2Status::fmi2OK);
        assert_eq!(fmu.enter_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(fmu.exit_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(fmu.new_discrete_states().0, fmi2Status::fmi2OK);
        assert_eq!(fmu.enter_continuous_time_mode(), fmi2Status::fmi2OK);
        fmu
    }
    fn set_time(&self, t: f64) -> bool {
        Fmu::set_time(self, t) == fmi2Status::fmi2OK
    }
    fn completed_integrator_step(&self) {
        assert_eq!(Fmu::completed_integrator_step(self).0, fmi2Status::fmi2OK);
    }
    fn event(&self) {
        assert_eq!(self.enter_event_mode(), fmi2Status::fmi2OK);
        assert_eq!(self.new_discrete_states().0, fmi2Status::fmi2OK);
        assert_eq!(self.enter_continuous_time_mode(), fmi2Status::fmi2OK);
    }
    fn state(&self) -> Option<FmiState> {
        self.fmi_state()
    }
    fn last_error(&self) -> String {
        Fmu::last_error(self)
    }
}

impl ModelExchange for Fmu3 {
    /// FMI 3 instances of the test support start at 0 (`start` must be 0).
    fn started(decl: &'static ModelDeclaration, start: f64) -> Self {
        assert_eq!(start, 0.0);
        let fmu = Fmu3::new(decl, Kind::ModelExchange);
        fmu.init();
        fmu.settle_events();
        fmu
    }
    fn set_time(&self, t: f64) -> bool {
        Fmu3::set_time(self, t) == fmi3Status::fmi3OK
    }
    fn completed_integrator_step(&self) {
        assert_eq!(Fmu3::completed_integrator_step(self).0, fmi3Status::fmi3OK);
    }
    fn event(&self) {
        assert_eq!(self.enter_event_mode(), fmi3Status::fmi3OK);
        self.settle_events();
    }
    fn state(&self) -> Option<FmiState> {
        Fmu3::state(self)
    }
    fn last_error(&self) -> String {
        Fmu3::last_error(self)
    }
}

/// `fmu.set_time(t)` is refused, naming the limit `earliest`, and the instance is in error.
fn assert_refused(fmu: &impl ModelExchange, t: f64, earliest: &str, what: &str) {
    assert!(!fmu.set_time(t), "{what}: SetTime({t}) accepted");
    let message = fmu.last_error();
    assert!(
        message.contains("SetTime")
            && message.contains(&format!("is before {earliest}"))
            && message.contains("back in time"),
        "{what}: {message}"
    );
    assert_eq!(fmu.state(), Some(FmiState::Error), "{what}");
}

fn check_time_limits<F: ModelExchange>(decl: &'static ModelDeclaration, start: f64) {
    let name = decl.info.model_identifier;
    // Before the start time, in Continuous-Time Mode.
    let fmu = F::started(decl, start);
    assert_refused(&fmu, start - 1.0, &format!("{start}"), name);

    // Integrator steps completed at start + 1 ms and start + 2 ms: back to 1.5 ms (within the
    // last step) is legal, back to 0.5 ms (before the second last completed step) is not.
    let fmu = F::started(decl, start);
    for k in 1..=2 {
        assert!(fmu.set_time(start + k as f64 * 1e-3), "{name}: {}", fmu.last_error());
        fmu.completed_integrator_step();
    }
    assert!(fmu.set_time(start + 1.5e-3), "{name}: {}", fmu.last_error());
    assert!(
        fmu.set_time(start + 1e-3),
        "{name}: back to the second last completed step"
    );
    assert_refused(&fmu, start + 0.5e-3, &format!("{}", start + 1e-3), name);

    // After an event at t1, nothing before t1.
    let fmu = F::started(decl, start);
    let t1 = start + 3e-4;
    assert!(fmu.set_time(t1));
    fmu.event();
    assert!(fmu.set_time(t1), "{name}: the event's own time stays legal");
    assert!(fmu.set_time(t1 + 1e-4));
    assert_refused(&fmu, t1 - 1e-6, &format!("{t1}"), name);
}

#[test]
fn fmi2_set_time_refuses_times_before_the_start_the_last_event_and_the_second_last_step() {
    for decl in all_declarations() {
        check_time_limits::<Fmu>(decl, 0.5);
    }
}

#[test]
fn fmi3_set_time_refuses_times_before_the_start_the_last_event_and_the_second_last_step() {
    for decl in all_declarations() {
        check_time_limits::<Fmu3>(decl, 0.0);
    }
}

/// Runs the FMI 3 ME instance to its next time event and through it; whether the event said
/// the continuous states' values changed.
fn next_event_asks_restart(fmu: &Fmu3, next: f64) -> (bool, f64) {
    assert_eq!(fmu.set_time(next), fmi3Status::fmi3OK);
    assert_eq!(fmu.completed_integrator_step().0, fmi3Status::fmi3OK);
    assert_eq!(fmu.enter_event_mode(), fmi3Status::fmi3OK);
    let (status, need, next_event, values_changed) = fmu.update_discrete_states_with_flags();
    assert_eq!((status, need), (fmi3Status::fmi3OK, false), "{:?}", fmu.errors());
    fmu.settle_events();
    (values_changed, next_event.expect("a next time event"))
}

#[test]
fn fmi3_controller_samples_ask_for_a_solver_restart_and_sensor_samples_do_not() {
    let closed_loop = Fmu3::new(ClosedLoopModel::declaration(), Kind::ModelExchange);
    closed_loop.init();
    let mut next = closed_loop.settle_events().expect("the first sample");
    for _ in 0..5 {
        let (restart, following) = next_event_asks_restart(&closed_loop, next);
        assert!(restart, "the controller sample at {next} s changes the flows");
        next = following;
    }
    let plant = Fmu3::new(PlantModel::declaration(), Kind::ModelExchange);
    plant.init();
    let mut next = plant.settle_events().expect("the first sensor sample");
    for _ in 0..5 {
        let (restart, following) = next_event_asks_restart(&plant, next);
        assert!(!restart, "the sensor sample at {next} s changes outputs only");
        next = following;
    }
}
