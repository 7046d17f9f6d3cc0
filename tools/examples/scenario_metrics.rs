//! Runs the docs/model.md §5 scenarios natively (no FMI) with the default controller and prints the
//! target metrics; a quick check while tuning. The runner and the metrics are those of
//! `cargo xtask tune` (`pneumatic_robot_tools::tuning`); the authoritative numbers come from the
//! fmpy tests on the closed-loop FMU.
//!
//!     cargo run --release -p pneumatic_robot_tools --example scenario_metrics
use pneumatic_robot::control::controller::ControllerSettings;
use pneumatic_robot_tools::tuning::{run_case, Case, Scenario};

fn main() {
    let settings = ControllerSettings::default();
    let cases = [
        ("S1 noise off", Case::nominal(Scenario::S1, false)),
        ("S1 noise on ", Case::nominal(Scenario::S1, true)),
        ("S2 noise on ", Case::nominal(Scenario::S2, true)),
        ("S3 noise on ", Case::nominal(Scenario::S3, true)),
    ];
    for (name, case) in cases {
        let started = std::time::Instant::now();
        match run_case(&settings, &case) {
            Ok(m) => println!(
                "{name}: angle RMS {:.3e} rad, force RMS {:.3e} N, friction ratio {:.2} %, p in [{:.3}, {:.3}] bar, \
                 min F (S3: after 0.1 s) {:.2} N, valve limit {:.2} %, chattering {:.3e} kg/s, wall {:?}",
                m.angle_rms,
                m.force_rms,
                100.0 * m.friction_ratio,
                m.p_min / 1e5,
                m.p_max / 1e5,
                m.force_min,
                100.0 * m.valve_limit_fraction,
                m.chattering,
                started.elapsed()
            ),
            Err(e) => println!("{name}: failed: {e}"),
        }
    }
}
