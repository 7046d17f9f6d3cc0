//! The plate alone, driven by the recorded pressures: the muscle forces follow from the
//! measured pressure and the contraction (eqs. 3–6), so the mechanics (inertias, gravity
//! moment, friction, the force law) can be calibrated without the flows, from a recording
//! without flow columns or one whose flows were sampled slower than the controller changes
//! them ([`super::decimation`]).
//!
//! The measured pressures and potentiometer lengths pass the same sensor chain (sampling and
//! delay), so the plate driven by the measured pressures at the recording's times reproduces
//! the measured lengths at those times: the delays cancel and no sensor model is needed.
//!
//! The limit of the method is the pressure sensors' noise: the simulated plate feels it, the
//! real one did not (a stiff, lightly damped plate rings with the noise near its resonance;
//! smoothing the pressures blurs the valve's steps instead). With flows that move the plate
//! hard (the pulses of `--experiment`) the inertias and friction still come out within a few
//! per cent; a closed loop moves the plate gently and feeds the sensors' noise back into the
//! real pressures, and the estimates would be off by 10–40 %: the calibration refuses the
//! mechanical groups then ([`dynamic_excitation`]). The Coulomb friction, a torque far below
//! the noise's, and the gravity moment come out 5–18 % off even on open-loop recordings: they
//! are fitted (the inertias need them) but not written as start values.

use super::equation_error::{inertial_and_pressure_noise_torques, Smoothed};
use super::output_error::{InitialState, Simulated};
use super::recording::Recording;
use pneumatic_robot::physics::kinematics::sensor_length_changes;
use pneumatic_robot::physics::plant::Plant;
use pneumatic_robot::physics::PlantParameters;

/// Longest integration step, s: the classic Runge–Kutta step over a quarter of the sensor
/// period keeps the plate's fastest mode (the Coulomb law's slope, about 300 1/s at the
/// defaults) at `h·λ` below 0.1, where the method's error is far below the sensor noise.
pub const MAX_STEP: f64 = 0.25e-3;

/// The pressures between two rows, linear in time (the recording's rows are all that is known).
fn pressures_at(p: &[[f64; 3]], k: usize, fraction: f64) -> [f64; 3] {
    let next = (k + 1).min(p.len() - 1);
    std::array::from_fn(|i| p[k][i] + fraction * (p[next][i] - p[k][i]))
}

/// The plate's angular state `[phi1, phi2, omega1, omega2]` derivative at pressures `p`.
fn plate_derivative(plant: &Plant, state: [f64; 4], p: [f64; 3]) -> [f64; 4] {
    let x = [state[0], state[1], state[2], state[3], p[0], p[1], p[2]];
    let d = plant.derivatives(&x, &[0.0; 3]);
    [d[0], d[1], d[2], d[3]]
}

/// Simulates the plate from `initial` (its angles and rates; the pressures are the
/// recording's) with the recorded pressures, by classic fourth-order Runge–Kutta, and returns
/// the potentiometer lengths at every row (no simulated pressures: they are the input).
pub fn simulate_plate(params: &PlantParameters, rec: &Recording, initial: &InitialState) -> Result<Simulated, String> {
    let plant = Plant::new(params.clone());
    let pressures = &rec.p;
    let stop = params.stop.phi_stop;
    let mut state = [
        initial.phi[0].clamp(-stop, stop),
        initial.phi[1].clamp(-stop, stop),
        initial.omega[0],
        initial.omega[1],
    ];
    let mut out = Simulated {
        first_row: initial.row,
        dx: Vec::with_capacity(rec.len() - initial.row),
        p: Vec::new(),
    };
    let add = |s: [f64; 4], d: [f64; 4], h: f64| -> [f64; 4] { std::array::from_fn(|i| s[i] + h * d[i]) };
    for k in initial.row..rec.len() {
        out.dx
            .push(sensor_length_changes(&params.geometry, [state[0], state[1]]));
        if k + 1 == rec.len() {
            break;
        }
        let interval = rec.time[k + 1] - rec.time[k];
        let substeps = (interval / MAX_STEP).ceil().max(1.0) as usize;
        let h = interval / substeps as f64;
        for n in 0..substeps {
            let f0 = n as f64 / substeps as f64;
            let (p0, pm, p1) = (
                pressures_at(pressures, k, f0),
                pressures_at(pressures, k, f0 + 0.5 / substeps as f64),
                pressures_at(pressures, k, f0 + 1.0 / substeps as f64),
            );
            let k1 = plate_derivative(&plant, state, p0);
            let k2 = plate_derivative(&plant, add(state, k1, 0.5 * h), pm);
            let k3 = plate_derivative(&plant, add(state, k2, 0.5 * h), pm);
            let k4 = plate_derivative(&plant, add(state, k3, h), p1);
            state = std::array::from_fn(|i| state[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        if state.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "the plate driven by the recorded pressures left the finite range at t = {} s",
                rec.time[k + 1]
            ));
        }
    }
    Ok(out)
}

/// How far the recording's mechanics stand out of the pressure sensors' noise `sigma_p`
/// when the pressures drive the plate: per axis, the plate's RMS inertial torque (at the start
/// inertias) and the Coulomb friction `tau_R` (at the start), each over the RMS torque the
/// noise stands for, on the smoothed samples.
pub fn dynamic_excitation(s: &Smoothed, start: &PlantParameters, sigma_p: f64) -> ([f64; 2], [f64; 2]) {
    let (inertial, noise) = inertial_and_pressure_noise_torques(s, start, sigma_p);
    (
        std::array::from_fn(|j| inertial[j] / noise[j].max(1e-300)),
        std::array::from_fn(|j| start.friction.coulomb / noise[j].max(1e-300)),
    )
}

/// Found on the study's recordings: the closed-loop multi-sine gives 0.11–0.21 (and estimates
/// 10–40 % off), the open-loop flows of `--experiment` 0.44–1.1 (within a few per cent).
pub const MIN_DYNAMIC_EXCITATION: f64 = 0.3;
