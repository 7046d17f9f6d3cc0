//! The control laws of docs/model.md §4.1 (`ctrl.law`) and the controller's full rigid-body model
//! (`ctrl.model.full_dynamics`) on the native closed loop (no FMI, so each run is ~0.1 s), and
//! the FMU refusing an unknown law (FMI 2 and FMI 3).
//!
//! Expectations come from docs/model.md §5 (the S1 noisy angle target of 2e-4 rad, pressures in
//! [1, 8] bar), from the physics (what the inertia mismatch of a fixed `J` puts into the friction
//! estimate, computed from the reference trajectory alone), and from the flatness law as the
//! yardstick of a switching-free law (the chattering measure).

mod fmi2_common;
mod fmi3_common;

use fmi2_common::Fmu;
use fmi3_common::{Fmu3, Kind};
use pneumatic_robot::control::controller::{ControlLaw, Controller, ControllerSettings, Measurements};
use pneumatic_robot::control::trajectory::TrajectorySettings;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi3::exports::fmi3SetInt32;
use pneumatic_robot::fmi3::types::fmi3Status::*;
use pneumatic_robot::models::all_declarations;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::{PlantSetup, PlantSimulation};
use std::f64::consts::PI;

const LAWS: [ControlLaw; 3] = [ControlLaw::Flatness, ControlLaw::SlidingMode, ControlLaw::Backstepping];

/// docs/model.md §5 metrics of one S1 run, outputs sampled every 1 ms on [0.5 s, stop].
#[derive(Debug)]
struct Run {
    /// Pooled RMS of the true `phi − phi_des`, rad.
    angle: f64,
    /// Pooled RMS of `tau_f_est − tau_f`, N m.
    friction_error: f64,
    /// Pooled RMS of the true friction torque, N m.
    friction: f64,
    /// Pressure range over the whole run, Pa.
    pressure: (f64, f64),
    /// Smallest muscle force after 0.1 s, N.
    min_force: f64,
    /// RMS of the sample-to-sample change of `mdot`, pooled over the muscles, kg/s.
    chatter: f64,
}

/// S1 (the closed-loop defaults) with the controller `settings` and its model `model`
/// against the default plant changed by `plant`.
// Axis and muscle indices run over several parallel arrays at once.
#[allow(clippy::needless_range_loop)]
fn s1(
    settings: ControllerSettings,
    model: PlantParameters,
    plant: impl FnOnce(&mut PlantParameters),
    noise: bool,
    stop: f64,
) -> Run {
    let sensors = SensorParameters::noise_and_delay(noise);
    let mut params = PlantParameters::default();
    plant(&mut params);
    let plant = PlantSimulation::new(params, sensors, PlantSetup::default(), 0.0).unwrap();
    let first = plant.sensors.measured(0.0);
    let measurements = Measurements {
        dx: first.dx,
        p: first.p,
        phi_ref: [0.0; 2],
    };
    let controller = Controller::new(model, settings, TrajectorySettings::default(), &measurements).unwrap();
    let mut sim = ClosedLoopSimulation::new(plant, controller);
    let (mut angle, mut friction_error, mut friction, mut n) = (0.0, 0.0, 0.0, 0usize);
    let mut pressure = (f64::INFINITY, 0.0f64);
    let mut min_force = f64::INFINITY;
    let (mut chatter, mut changes) = (0.0, 0usize);
    let mut previous: Option<[f64; 3]> = None;
    for k in 1..=(stop * 1000.0).round() as usize {
        let t = k as f64 * 1e-3;
        sim.advance(t, [0.0; 2], |ts, o| {
            if ts >= 0.5 - 1e-9 {
                if let Some(p) = previous {
                    chatter += (0..3).map(|i| (o.mdot[i] - p[i]).powi(2)).sum::<f64>();
                    changes += 3;
                }
                previous = Some(o.mdot);
            }
        })
        .unwrap();
        let x = sim.plant.state;
        let o = sim.plant.model.outputs(&x, &sim.mdot);
        for i in 0..3 {
            pressure = (pressure.0.min(x[4 + i]), pressure.1.max(x[4 + i]));
        }
        if t >= 0.1 - 1e-12 {
            min_force = o.force.iter().fold(min_force, |m, &f| m.min(f));
        }
        if t >= 0.5 - 1e-12 {
            let c = &sim.controller.last;
            // phi_des as the FMUs output it: the trajectory at the output time (docs/model.md §5).
            let phi_des = sim.controller.desired_angles(t);
            for j in 0..2 {
                angle += (x[j] - phi_des[j]).powi(2);
                friction_error += (c.tau_f_est[j] - o.friction_torque[j]).powi(2);
                friction += o.friction_torque[j].powi(2);
            }
            n += 2;
        }
    }
    Run {
        angle: (angle / n as f64).sqrt(),
        friction_error: (friction_error / n as f64).sqrt(),
        friction: (friction / n as f64).sqrt(),
        pressure,
        min_force,
        chatter: (chatter / changes as f64).sqrt(),
    }
}

fn with_law(law: ControlLaw) -> ControllerSettings {
    ControllerSettings {
        law,
        ..Default::default()
    }
}

/// The controller's model with every inertia 10 % above the plant's.
fn heavier_model() -> PlantParameters {
    let mut model = PlantParameters::default();
    model.body.inertia = model.body.inertia.map(|i| 1.1 * i);
    model
}

#[test]
fn every_law_meets_the_s1_noisy_angle_target_within_the_pressure_range_also_with_10_percent_inertia_error() {
    // docs/model.md §5: angle error RMS ≤ 2e-4 rad on noisy S1 (5 s, the full scenario: the noise makes
    // shorter windows a different statistic), pressures within [1, 8] bar, no slack muscle.
    for law in LAWS {
        for (what, model) in [
            ("exact model", PlantParameters::default()),
            ("+10 % inertia", heavier_model()),
        ] {
            let r = s1(with_law(law), model, |_| {}, true, 5.0);
            println!("{law:?}, {what}: {r:?}");
            assert!(r.angle <= 2e-4, "{law:?}, {what}: angle error RMS {:.3e} rad", r.angle);
            assert!(
                r.pressure.0 >= 1e5 && r.pressure.1 <= 8e5,
                "{law:?}, {what}: pressures {:?} Pa",
                r.pressure
            );
            assert!(
                r.min_force > 0.0,
                "{law:?}, {what}: a muscle went slack ({} N)",
                r.min_force
            );
        }
    }
}

#[test]
fn the_sliding_mode_boundary_layers_keep_mdot_as_free_of_chattering_as_the_linear_flatness_law() {
    // The measure: RMS of the sample-to-sample change of mdot. Its yardstick is the flatness
    // law, which has no switching at all: what it shows is the sensor noise passing its linear
    // gains. Inside its boundary layers the sliding-mode law is linear too, so it may exceed
    // that by no more than a quarter; without layers (sign functions) the valves switch by
    // k·J/(lever arm) and k_F/(f1 k_u) every time the noise flips a surface's sign, measured
    // at more than ten times the yardstick, so the measure tells the two apart.
    // S1 for 1.5 s with noise, the controller's model the plant's.
    let chatter = |settings| s1(settings, PlantParameters::default(), |_| {}, true, 1.5).chatter;
    let flatness = chatter(with_law(ControlLaw::Flatness));
    let layers = chatter(with_law(ControlLaw::SlidingMode));
    let mut no_layers = with_law(ControlLaw::SlidingMode);
    no_layers.smc.boundary = 0.0;
    no_layers.smc.boundary_f = 0.0;
    let switching = chatter(no_layers);
    println!("chattering (RMS of the change of mdot per sample): flatness {flatness:.4e}, sliding mode {layers:.4e}, without layers {switching:.4e} kg/s");
    let threshold = 1.25 * flatness;
    assert!(layers <= threshold, "with layers {layers:.4e} > {threshold:.4e} kg/s");
    assert!(
        switching > 4.0 * threshold,
        "without layers {switching:.4e} kg/s: the measure does not see the switching"
    );
}

/// RMS over [0.5 s, stop] of what a fixed `J = diag(I1, I2)` misses of the plate's dynamics
/// on the S1 reference (docs/model.md §3.4): `(M(phi) − J) phi'' + C(phi, phi')`, computed from the
/// reference trajectory alone.
fn inertia_mismatch_rms(stop: f64) -> f64 {
    let [i1, _, i3] = PlantParameters::default().body.inertia;
    let w = 2.0 * PI;
    let (mut sum, mut n) = (0.0, 0usize);
    let mut t = 0.5;
    while t <= stop + 1e-12 {
        // phi1 = 0.2 sin(w t), phi2 = 0.15 cos(w t).
        let (phi2, rate1, rate2, accel1) = (
            0.15 * (w * t).cos(),
            0.2 * w * (w * t).cos(),
            -0.15 * w * (w * t).sin(),
            -0.2 * w * w * (w * t).sin(),
        );
        let (s, c) = phi2.sin_cos();
        let axis1 = (i3 - i1) * s * s * accel1 + 2.0 * (i3 - i1) * s * c * rate1 * rate2;
        let axis2 = -(i3 - i1) * s * c * rate1 * rate1;
        sum += axis1 * axis1 + axis2 * axis2;
        n += 2;
        t += 1e-3;
    }
    (sum / n as f64).sqrt()
}

#[test]
fn with_a_fixed_j_the_inertia_mismatch_lands_in_the_friction_estimate_and_the_full_model_removes_it() {
    // A frictionless plate and an exact model, clean S1: with J fixed the Kalman filter can
    // only explain the plate's pose-dependent inertia and Coriolis torques (≈ 1.7 % of I1 at
    // phi2 = 0.15 rad) as friction, so its friction estimate is that mismatch (computed here
    // from the reference: 5.6e-5 N m RMS over [0.5, 2] s); with the full model there is
    // nothing left to explain. Measured: 5.54e-5 N m with J fixed (within 0.3 % of the
    // mismatch), 9.3e-7 N m with the full model (the filter's lag behind the remaining
    // rounding-level model differences), for all three laws.
    let stop = 2.0;
    let expected = inertia_mismatch_rms(stop);
    let frictionless = |p: &mut PlantParameters| {
        p.friction.viscous = 0.0;
        p.friction.coulomb = 0.0;
    };
    for law in LAWS {
        let fixed = s1(with_law(law), PlantParameters::default(), frictionless, false, stop);
        let full = s1(
            ControllerSettings {
                full_dynamics: true,
                ..with_law(law)
            },
            PlantParameters::default(),
            frictionless,
            false,
            stop,
        );
        println!(
            "{law:?}: friction estimate RMS (truth 0) J fixed {:.3e}, full model {:.3e} N m; mismatch from the reference {expected:.3e} N m",
            fixed.friction_error, full.friction_error
        );
        assert_eq!(fixed.friction, 0.0);
        assert!(
            (fixed.friction_error / expected - 1.0).abs() < 0.1,
            "{law:?}: J fixed {:.3e} vs mismatch {expected:.3e} N m",
            fixed.friction_error
        );
        assert!(
            full.friction_error < 0.05 * expected,
            "{law:?}: full model {:.3e} N m",
            full.friction_error
        );
    }
}

#[test]
fn an_unknown_control_law_is_refused_with_a_message_through_fmi2_and_fmi3() {
    let mut n = 0;
    for decl in all_declarations() {
        let Some(v) = decl.by_name("ctrl.law") else { continue };
        for code in [3, -1] {
            let fmu = Fmu::new(decl);
            assert_eq!(fmu.set_integers(&[v.value_reference], &[code]), fmi2Error);
            let m = fmu.last_error();
            assert!(
                m.starts_with(&format!("fmi2SetInteger: ctrl.law = {code} lies outside [")),
                "{m}"
            );
            // The default stays, and the instance initialises with it.
            let mut law = [9];
            assert_eq!(fmu.get_integers(&[v.value_reference], &mut law), fmi2OK);
            assert_eq!(law, [0]);

            let fmu3 = Fmu3::new(decl, Kind::CoSimulation);
            let vr = fmu3.vr("ctrl.law");
            // SAFETY: a live instance; one value reference and one value.
            let status = unsafe { fmi3SetInt32(fmu3.c, &vr, 1, &code, 1) };
            assert_eq!(status, fmi3Error);
            let m = fmu3.last_error();
            assert!(
                m.starts_with("fmi3SetInt32: ") && m.contains(&format!("ctrl.law = {code} lies outside [")),
                "{m}"
            );
            n += 1;
        }
        // Every legal code initialises and runs.
        for code in 0..=2 {
            let fmu = Fmu::new(decl);
            fmu.init(&[("ctrl.law", code as f64)]);
            let h = decl.info.step_size;
            fmu.run(0.0, h, 10);
            assert!(fmu.get("mdot[1]").is_finite());
        }
    }
    assert_eq!(n, 4, "ctrl.law in the controller and the closed-loop FMU");
}
