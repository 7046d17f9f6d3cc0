//! Excitation runs to record, and synthetic recordings of them made with the project's plant:
//! the closed-loop multi-sine of `cargo xtask calibrate --experiment` (`ctrl.traj.mode` 2) and
//! open-loop multi-sine flows with short valve-saturating pulses for the plant FMU.

use super::recording::Recording;
use pneumatic_robot::control::controller::ControllerSettings;
use pneumatic_robot::control::trajectory::{TrajectoryMode, TrajectorySettings};
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::closed_loop::ClosedLoopSimulation;
use pneumatic_robot::simulation::plant::{PlantSetup, PlantSimulation};
use std::f64::consts::PI;

/// Recommended length of a recording, s: eight periods of the slowest component (0.4 Hz).
pub const RECOMMENDED_DURATION: f64 = 20.0;

/// The closed-loop excitation: three sines per axis from 0.4 to 2.9 Hz (periods from 2.5 s,
/// the plate's slow pressure-driven motion, to 0.34 s, where the inertia shows), amplitudes
/// summing to 0.19 and 0.16 rad, inside the default workspace (`ctrl.traj.phi_limit` 0.3 rad)
/// at the default mean force, and reversing each axis several times a second.
pub fn excitation_trajectory() -> TrajectorySettings {
    TrajectorySettings {
        mode: TrajectoryMode::MultiSine,
        ms_amplitude: [[0.1, 0.06, 0.03], [0.08, 0.05, 0.03]],
        ms_frequency: [[0.4, 1.1, 2.3], [0.5, 1.3, 2.9]],
        offset: [0.0, 0.0],
        ..Default::default()
    }
}

/// The closed-loop FMU's start values of [`excitation_trajectory`], as JSON.
pub fn excitation_start_values() -> serde_json::Value {
    let t = excitation_trajectory();
    let mut map = serde_json::Map::new();
    map.insert("ctrl.traj.mode".into(), serde_json::json!(2));
    for j in 0..2 {
        for k in 0..3 {
            map.insert(
                format!("ctrl.traj.ms{}.A[{}]", j + 1, k + 1),
                serde_json::json!(t.ms_amplitude[j][k]),
            );
            map.insert(
                format!("ctrl.traj.ms{}.f[{}]", j + 1, k + 1),
                serde_json::json!(t.ms_frequency[j][k]),
            );
        }
        map.insert(format!("ctrl.traj.offset[{}]", j + 1), serde_json::json!(0.0));
    }
    serde_json::Value::Object(map)
}

/// Open-loop excitation of the plant FMU's `mdot` inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowExcitation {
    /// Frequencies of the sines, Hz.
    pub frequencies: Vec<f64>,
    /// Pressure amplitude each sine gives in a muscle of 30 cm³, Pa (the flow amplitude grows
    /// with the frequency so that every component moves the pressure as much).
    pub pressure_amplitude: f64,
    /// Every `pulse_period` s one muscle in turn gets `pulse_factor · mdot_max` for one row,
    /// then the opposite 40 ms later: the valve saturates, and the steps excite the plate.
    pub pulse_period: f64,
    pub pulse_factor: f64,
    /// A slow sine common to the three muscles that lowers and raises every pressure by this
    /// much, Pa: at low pressure the muscles are soft, and the small torques (gravity,
    /// Coulomb friction) move the plate measurably.
    pub common_amplitude: f64,
    pub common_frequency: f64,
    /// Phases of the sines differ per muscle; `seed` chooses them.
    pub seed: u64,
}

impl Default for FlowExcitation {
    fn default() -> Self {
        Self {
            frequencies: vec![0.35, 0.8, 1.7, 3.1],
            pressure_amplitude: 0.6e5,
            pulse_period: 1.0,
            pulse_factor: 1.5,
            common_amplitude: 1.2e5,
            common_frequency: 0.125,
            seed: 1,
        }
    }
}

impl FlowExcitation {
    /// The commanded flows at rows `k·step`, `k < rows`.
    pub fn flows(&self, params: &PlantParameters, step: f64, rows: usize) -> Vec<[f64; 3]> {
        let gas = &params.gas;
        // kg per Pa of pressure change in 30 cm³ (eq. 34 without motion).
        let capacity = 30e-6 / (gas.n * gas.r * gas.temperature);
        let mut phases = [[0.0; 3]; 8];
        let mut state = self.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        for row in phases.iter_mut() {
            for v in row.iter_mut() {
                // xorshift: fixed, reproducible phases.
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                *v = 2.0 * PI * (state >> 11) as f64 / (1u64 << 53) as f64;
            }
        }
        let pulse_rows = (self.pulse_period / step).round().max(1.0) as usize;
        let back = (0.04 / step).round().max(1.0) as usize;
        (0..rows)
            .map(|k| {
                let t = k as f64 * step;
                // Pressure p0 − A sin(w t) in every muscle: the flow A w cos(w t) out of each.
                let w = 2.0 * PI * self.common_frequency;
                let common = -self.common_amplitude * w * capacity * (w * t).cos();
                let mut m = [common; 3];
                for (c, f) in self.frequencies.iter().enumerate() {
                    let amplitude = self.pressure_amplitude * 2.0 * PI * f * capacity;
                    for (i, v) in m.iter_mut().enumerate() {
                        *v += amplitude * (2.0 * PI * f * t + phases[c % 8][i]).sin();
                    }
                }
                if self.pulse_factor > 0.0 && k >= pulse_rows {
                    let pulse = self.pulse_factor * params.valve.mdot_max;
                    let (n, r) = (k / pulse_rows, k % pulse_rows);
                    let muscle = n % 3;
                    let sign = if (n / 3) % 2 == 0 { 1.0 } else { -1.0 };
                    if r == 0 {
                        m[muscle] = sign * pulse;
                    } else if r == back {
                        m[muscle] = -sign * pulse;
                    }
                }
                m
            })
            .collect()
    }
}

/// A recording of the plant with parameters `truth` driven by `flows` (`flows[k]` held from
/// `k·step` to `(k+1)·step`), sensors `sensors`, from the plant FMU's default start (at rest at
/// `phi = 0`, mean force 50 N), written as fmpy writes the plant FMU's result: row `k` has the
/// outputs at `k·step` and the input that acted up to them ([`FlowTiming::ActedBefore`](super::FlowTiming::ActedBefore);
/// row 0 the first flow).
pub fn open_loop_recording(
    truth: &PlantParameters,
    sensors: &SensorParameters,
    flows: &[[f64; 3]],
    step: f64,
) -> Result<Recording, String> {
    let mut sim = PlantSimulation::new(truth.clone(), sensors.clone(), PlantSetup::default(), 0.0)?;
    let mut rec = Recording::default();
    for k in 0..flows.len() {
        let t = k as f64 * step;
        let s = sim.measured_at(t);
        rec.time.push(t);
        rec.dx.push(s.dx);
        rec.p.push(s.p);
        rec.mdot.push(flows[k.saturating_sub(1)]);
        sim.advance((k + 1) as f64 * step, flows[k])?;
    }
    Ok(rec)
}

/// A recording of the closed loop (the closed-loop FMU's simulation: the plant `truth`, the
/// controller with its model `controller_model` and the default settings, following
/// `trajectory`) over `duration`, one row per controller sample, as the closed-loop FMU's
/// outputs at communication points one sample apart: the measurement at the sample and the
/// flow held up to it, commanded at the sample before ([`FlowTiming::ActedBefore`](super::FlowTiming::ActedBefore); row 0
/// the first command).
pub fn closed_loop_recording(
    truth: &PlantParameters,
    controller_model: &PlantParameters,
    sensors: &SensorParameters,
    trajectory: &TrajectorySettings,
    duration: f64,
) -> Result<Recording, String> {
    let settings = ControllerSettings::default();
    let ts = settings.ts;
    let mut sim = ClosedLoopSimulation::from_settings(
        (truth.clone(), sensors.clone(), PlantSetup::closed_loop()),
        (controller_model.clone(), settings, trajectory.clone()),
        0.0,
    )?;
    let rows = (duration / ts).round() as usize;
    let mut rec = Recording::default();
    let mut held = None;
    for k in 0..rows {
        let t = k as f64 * ts;
        let s = sim.plant.measured_at(t);
        let previous = held;
        sim.advance((k + 1) as f64 * ts, [0.0; 2], |_, out| held = Some(out.mdot))?;
        rec.time.push(t);
        rec.dx.push(s.dx);
        rec.p.push(s.p);
        rec.mdot.push(previous.or(held).unwrap_or(sim.mdot));
    }
    Ok(rec)
}
