//! The three control laws of docs/model.md §4.1 (`ctrl.law`), each with `J` fixed and with the full
//! model (`ctrl.model.full_dynamics`), on scenario S1 natively (no FMI): clean, noisy, and
//! noisy with +10 % inertia error in the controller's model. Prints the docs/model.md §5 metrics and
//! the chattering measure of `mdot` (RMS of its sample-to-sample change), measured by the
//! tuner's runner (`pneumatic_robot_tools::tuning::run_case`).
//!
//! `cargo run --release -p pneumatic_robot_tools --example control_laws [-- <stop time in s>]`
use pneumatic_robot::control::controller::{ControlLaw, ControllerSettings};
use pneumatic_robot_tools::tuning::{run_case, Case, Scenario};

fn main() {
    let stop: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(5.0);
    println!("S1, metrics on [0.5 s, {stop} s]; chatter = RMS of the sample-to-sample change of mdot");
    println!("| law | full model | scenario | angle RMS rad | force RMS N | friction ratio % | p bar | chatter g/s | valve limit % |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for law in [ControlLaw::Flatness, ControlLaw::SlidingMode, ControlLaw::Backstepping] {
        for full_dynamics in [false, true] {
            let settings = ControllerSettings {
                law,
                full_dynamics,
                ..Default::default()
            };
            let noisy = Case::nominal(Scenario::S1, true).with_stop_time(stop);
            let mut heavier = noisy.clone();
            for inertia in &mut heavier.controller_model.body.inertia {
                *inertia *= 1.1;
            }
            for (name, case) in [
                ("clean", Case::nominal(Scenario::S1, false).with_stop_time(stop)),
                ("noisy", noisy),
                ("noisy, +10 % inertia", heavier),
            ] {
                match run_case(&settings, &case) {
                    Ok(m) => println!(
                        "| {law:?} | {full_dynamics} | {name} | {:.3e} | {:.3e} | {:.2} | {:.2}–{:.2} | {:.4} | {:.2} |",
                        m.angle_rms,
                        m.force_rms,
                        100.0 * m.friction_ratio,
                        m.p_min / 1e5,
                        m.p_max / 1e5,
                        1e3 * m.chattering,
                        100.0 * m.valve_limit_fraction
                    ),
                    Err(e) => println!("| {law:?} | {full_dynamics} | {name} | failed: {e} |"),
                }
            }
        }
    }
}
