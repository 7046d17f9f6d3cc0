//! Runs the SPEC §5 scenarios natively (no FMI) and prints the target metrics; a quick check
//! while tuning. The authoritative numbers come from the fmpy tests on the closed-loop FMU.
use pneumatic_robot::control::controller::{Controller, ControllerSettings, Measurements};
use pneumatic_robot::control::trajectory::{TrajectoryMode, TrajectorySettings};
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::{PlantSetup, PlantSimulation};

// Axis and muscle indices run over several parallel arrays at once.
#[allow(clippy::needless_range_loop)]
fn run(name: &str, noise: bool, traj: TrajectorySettings, setup: PlantSetup, stop: f64) {
    let sensors = if noise {
        SensorParameters::default()
    } else {
        SensorParameters {
            noise_enabled: false,
            delay: 0.0,
            ..Default::default()
        }
    };
    let plant = PlantSimulation::new(PlantParameters::default(), sensors, setup, 0.0).unwrap();
    let first = plant.sensors.measured(0.0);
    let ctrl = Controller::new(
        PlantParameters::default(),
        ControllerSettings::default(),
        traj,
        &Measurements {
            dx: first.dx,
            p: first.p,
            phi_ref: [0.0; 2],
        },
    )
    .unwrap();
    let mut sim = ClosedLoopSimulation::new(plant, ctrl);
    let (mut ea, mut ef, mut efr, mut tf, mut n) = (0.0, 0.0, 0.0, 0.0, 0usize);
    let (mut pmin, mut pmax, mut fmin) = (f64::INFINITY, 0.0f64, f64::INFINITY);
    let t0 = std::time::Instant::now();
    for k in 1..=(stop * 1000.0).round() as usize {
        let t = k as f64 * 1e-3;
        sim.advance(t, [0.0; 2], |_, _| {}).unwrap();
        let x = sim.plant.state;
        let o = sim.plant.model.outputs(&x, &sim.mdot);
        for i in 0..3 {
            pmin = pmin.min(x[4 + i]);
            pmax = pmax.max(x[4 + i]);
        }
        if t >= 0.1 - 1e-12 {
            fmin = o.force.iter().fold(fmin, |m, &f| m.min(f));
        }
        if t >= 0.5 - 1e-12 {
            let c = &sim.controller.last;
            for j in 0..2 {
                ea += (x[j] - c.reference[j].phi).powi(2);
                efr += (c.tau_f_est[j] - o.friction_torque[j]).powi(2);
                tf += o.friction_torque[j].powi(2);
            }
            for i in 0..3 {
                ef += (o.force[i] - c.f_des[i]).powi(2);
            }
            n += 1;
        }
    }
    println!("{name}: angle RMS {:.3e} rad, force RMS {:.3e} N, friction ratio {:.2} %, p in [{:.3}, {:.3}] bar, min F after 0.1 s {:.2} N, wall {:?}",
        (ea / (2 * n) as f64).sqrt(), (ef / (3 * n) as f64).sqrt(), 100.0 * (efr / tf).sqrt(), pmin / 1e5, pmax / 1e5, fmin, t0.elapsed());
}

fn main() {
    let s1 = TrajectorySettings::default();
    run("S1 noise off", false, s1.clone(), PlantSetup::default(), 5.0);
    run("S1 noise on ", true, s1, PlantSetup::default(), 5.0);
    let s2 = TrajectorySettings {
        mode: TrajectoryMode::Waypoints,
        ..Default::default()
    };
    run("S2 noise on ", true, s2, PlantSetup::default(), 4.5);
    let s3 = TrajectorySettings {
        amplitude: [0.0; 2],
        ..Default::default()
    };
    run(
        "S3 noise on ",
        true,
        s3,
        PlantSetup {
            equilibrium_start: false,
            ..Default::default()
        },
        2.0,
    );
}
