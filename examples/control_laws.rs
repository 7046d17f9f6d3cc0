//! The three control laws of SPEC §4.1 (`ctrl.law`), each with `J` fixed and with the full
//! model (`ctrl.model.full_dynamics`), on scenario S1 natively (no FMI): clean, noisy, and
//! noisy with +10 % inertia error in the controller's model. Prints the SPEC §5 metrics and
//! the chattering measure of `mdot` (RMS of its sample-to-sample change).
//!
//! `cargo run --release --example control_laws [-- <stop time in s>]`
use pneumatic_robot::control::backstepping::BacksteppingGains;
use pneumatic_robot::control::controller::{
    ControlLaw, Controller, ControllerSettings, Measurements, SlidingModeGains,
};
use pneumatic_robot::control::trajectory::TrajectorySettings;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::{PlantSetup, PlantSimulation};

struct Metrics {
    angle: f64,
    force: f64,
    friction: f64,
    p_range: (f64, f64),
    chatter: f64,
    saturated: f64,
}

// Axis and muscle indices run over several parallel arrays at once.
#[allow(clippy::needless_range_loop)]
fn run(settings: ControllerSettings, model: PlantParameters, noise: bool, stop: f64) -> Metrics {
    let sensors = SensorParameters::noise_and_delay(noise);
    let plant = PlantSimulation::new(PlantParameters::default(), sensors, PlantSetup::default(), 0.0).unwrap();
    let first = plant.sensors.measured(0.0);
    let measurements = Measurements {
        dx: first.dx,
        p: first.p,
        phi_ref: [0.0; 2],
    };
    let ctrl = Controller::new(model, settings, TrajectorySettings::default(), &measurements).unwrap();
    let mut sim = ClosedLoopSimulation::new(plant, ctrl);
    let (mut ea, mut ef, mut efr, mut tf, mut n) = (0.0, 0.0, 0.0, 0.0, 0usize);
    let (mut pmin, mut pmax) = (f64::INFINITY, 0.0f64);
    let (mut chatter, mut saturated, mut samples) = (0.0, 0usize, 0usize);
    let mut previous: Option<[f64; 3]> = None;
    for k in 1..=(stop * 1000.0).round() as usize {
        let t = k as f64 * 1e-3;
        sim.advance(t, [0.0; 2], |ts, o| {
            if ts >= 0.5 - 1e-9 {
                if let Some(p) = previous {
                    chatter += (0..3).map(|i| (o.mdot[i] - p[i]).powi(2)).sum::<f64>();
                    samples += 1;
                    saturated += o.flow_saturated as usize;
                }
                previous = Some(o.mdot);
            }
        })
        .unwrap();
        let x = sim.plant.state;
        let o = sim.plant.model.outputs(&x, &sim.mdot);
        for i in 0..3 {
            pmin = pmin.min(x[4 + i]);
            pmax = pmax.max(x[4 + i]);
        }
        if t >= 0.5 - 1e-12 {
            let c = &sim.controller.last;
            // phi_des as the FMUs output it: the trajectory at the output time (SPEC §5; the
            // last sample's reference lags it by up to one sample).
            let phi_des = sim.controller.desired_angles(t);
            for j in 0..2 {
                ea += (x[j] - phi_des[j]).powi(2);
                efr += (c.tau_f_est[j] - o.friction_torque[j]).powi(2);
                tf += o.friction_torque[j].powi(2);
            }
            for i in 0..3 {
                ef += (o.force[i] - c.f_des[i]).powi(2);
            }
            n += 1;
        }
    }
    Metrics {
        angle: (ea / (2 * n) as f64).sqrt(),
        force: (ef / (3 * n) as f64).sqrt(),
        friction: (efr / tf).sqrt(),
        p_range: (pmin, pmax),
        chatter: (chatter / (3 * samples) as f64).sqrt(),
        saturated: saturated as f64 / samples as f64,
    }
}

fn main() {
    let stop: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(5.0);
    println!("S1, metrics on [0.5 s, {stop} s]; chatter = RMS of the sample-to-sample change of mdot");
    println!("| law | full model | scenario | angle RMS rad | force RMS N | friction ratio % | p bar | chatter g/s | valve limit % |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for law in [ControlLaw::Flatness, ControlLaw::SlidingMode, ControlLaw::Backstepping] {
        for full in [false, true] {
            let mut settings = ControllerSettings {
                law,
                full_dynamics: full,
                ..Default::default()
            };
            // Scratch overrides while exploring: BS="k1,k2,k3", SMC="c,k,boundary,k_F,boundary_F".
            let numbers = |var: &str| -> Vec<f64> {
                std::env::var(var)
                    .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
                    .unwrap_or_default()
            };
            if let [k1, k2, k3] = numbers("BS")[..] {
                settings.bs = BacksteppingGains { k1, k2, k3 };
            }
            if let [c, k, boundary, k_f, boundary_f] = numbers("SMC")[..] {
                settings.smc = SlidingModeGains {
                    c,
                    k,
                    boundary,
                    k_f,
                    boundary_f,
                };
            }
            if std::env::var("LAW").is_ok_and(|l| l != format!("{law:?}")) {
                continue;
            }
            let mut heavier = PlantParameters::default();
            heavier.body.inertia = heavier.body.inertia.map(|i| 1.1 * i);
            for (name, model, noise) in [
                ("clean", PlantParameters::default(), false),
                ("noisy", PlantParameters::default(), true),
                ("noisy, +10 % inertia", heavier, true),
            ] {
                let m = run(settings.clone(), model, noise, stop);
                println!(
                    "| {law:?} | {full} | {name} | {:.3e} | {:.3e} | {:.2} | {:.2}–{:.2} | {:.4} | {:.2} |",
                    m.angle,
                    m.force,
                    100.0 * m.friction,
                    m.p_range.0 / 1e5,
                    m.p_range.1 / 1e5,
                    1e3 * m.chatter,
                    100.0 * m.saturated
                );
            }
        }
    }
}
