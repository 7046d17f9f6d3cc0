//! The closed-loop FMU through its C functions: tunable model parameters of the controller
//! take effect, and late communication points (where k·Ts and the master's times round apart)
//! are handled.

mod fmi2_common;

use fmi2_common::Fmu;
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::models::closed_loop::ClosedLoopModel;

fn run(fmu: &Fmu, t0: f64, steps: usize, h: f64) -> f64 {
    let mut t = t0;
    for _ in 0..steps {
        assert_eq!(fmu.step(t, h), fmi2OK, "t = {t}: {:?}", fmu.errors());
        t += h;
    }
    t
}

#[test]
fn a_tunable_parameter_of_the_controller_model_changes_the_commands() {
    let decl = ClosedLoopModel::declaration();
    let (a, b) = (Fmu::new(decl), Fmu::new(decl));
    a.init(&[("plant.noise.enabled", 0.0)]);
    b.init(&[("plant.noise.enabled", 0.0)]);
    let t = run(&a, 0.0, 10, 1e-3);
    run(&b, 0.0, 10, 1e-3);
    assert_eq!(a.get("mdot[1]"), b.get("mdot[1]"));
    // The controller's gravity compensation uses ctrl.model.g: doubling it must show.
    assert_eq!(b.set("ctrl.model.g", 2.0 * 9.81), fmi2OK, "{:?}", b.errors());
    run(&a, t, 1, 1e-3);
    run(&b, t, 1, 1e-3);
    assert_ne!(a.get("mdot[1]"), b.get("mdot[1]"));
}

#[test]
fn late_communication_points_are_accepted() {
    // Around t = 512 s the sample instants k·1e-4 and the sums of 1 ms steps differ by more
    // than 1e-9·Ts; every step must still go through.
    let fmu = Fmu::new(ClosedLoopModel::declaration());
    assert_eq!(fmu.setup_experiment(None, 512.0, None), fmi2OK);
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    run(&fmu, 512.0, 100, 1e-3);
    assert!(fmu.get("phi[1]").is_finite());
}
