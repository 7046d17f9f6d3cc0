//! One FMU driven through its exported functions: instantiate, initialise, STEPS calls of
//! fmi2DoStep with a 1 ms communication step, free. `cargo xtask bench` runs it under
//! callgrind to count the instructions of fmi2DoStep.
//!
//! Usage: `fmu_steps closed_loop|plant STEPS`
//! - `closed_loop`: PneumaticRobot with its defaults (S1, noise on, ctrl.Ts = 1e-4 s, so 10
//!   controller samples per step);
//! - `plant`: PneumaticRobotPlant at the default tolerance, the three mass flows set to new
//!   values (the benchmarks' sinusoidal flows) before every step.
#[path = "../tests/fmi2_common/mod.rs"]
mod fmi2_common;

use fmi2_common::{sinusoidal_flows, Fmu};
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::fmi2::types::fmi2Status;
use pneumatic_robot::models::closed_loop::ClosedLoopModel;
use pneumatic_robot::models::plant::PlantModel;

const COMMUNICATION_STEP: f64 = 1e-3;

fn main() {
    let usage = "usage: fmu_steps closed_loop|plant STEPS";
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, steps] = args.as_slice() else {
        panic!("{usage}");
    };
    let steps: usize = steps.parse().unwrap_or_else(|_| panic!("{usage}"));
    let decl = match model.as_str() {
        "closed_loop" => ClosedLoopModel::declaration(),
        "plant" => PlantModel::declaration(),
        _ => panic!("{usage}"),
    };
    let fmu = Fmu::with_logging(decl, false);
    fmu.init_default();
    // The closed loop has no inputs to change: its defaults are scenario S1.
    let flow_inputs = (model == "plant").then(|| ["mdot[1]", "mdot[2]", "mdot[3]"].map(|n| fmu.vr(n)));
    for k in 0..steps {
        let t = k as f64 * COMMUNICATION_STEP;
        if let Some(inputs) = &flow_inputs {
            fmu.set_reals(inputs, &sinusoidal_flows(t));
        }
        assert_eq!(
            fmu.step(t, COMMUNICATION_STEP),
            fmi2Status::fmi2OK,
            "{:?}",
            fmu.errors()
        );
    }
}
