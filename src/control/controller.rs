//! The sampled cascade of docs/model.md §4: inverse kinematics → Kalman filter → angle controller →
//! desired torques → force allocation → force controller → mass-flow law → saturation.

use super::allocation::allocate;
use super::backstepping::BacksteppingGains;
use super::body_model::{body_terms, BodyTerms};
use super::flatness::AxisReference;
use super::inverse_kinematics::InverseKinematics;
use super::kalman::{AxisKalman, KalmanSettings};
pub use super::law::ControlLaw;
use super::law::{angle_stage, force_stage, DesiredForces, Estimates};
use super::mass_flow::mass_flow;
pub use super::sliding_mode::SlidingModeGains;
use super::trajectory::{Trajectory, TrajectorySettings};
use crate::physics::dynamics::gravity_torque;
use crate::physics::kinematics::Rotation;
use crate::physics::plant::Plant;
use crate::physics::PlantParameters;
use serde::{Deserialize, Serialize};

/// Controller settings (the `ctrl.*` parameters).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerSettings {
    /// Sample period, s.
    pub ts: f64,
    /// Double pole of the angle error dynamics, 1/s (eq. 43).
    pub lambda_phi: f64,
    /// Pole of the force error dynamics, 1/s.
    pub lambda_f: f64,
    /// Requested mean muscle force, N.
    pub f_mean: f64,
    /// Lowest admissible mean force (paper §5.1), N.
    pub f_min: f64,
    /// Lowest force any single muscle is asked for, N.
    pub f_floor: f64,
    pub kf_enabled: bool,
    pub kf_q: [f64; 3],
    pub kf_r: f64,
    pub kf_p0: [f64; 3],
    /// Time constant of the rate filter used when the Kalman filter is off, s.
    pub kf_off_tau: f64,
    /// The control law (`ctrl.law`, docs/model.md §4.1).
    pub law: ControlLaw,
    /// Angle laws and Kalman filter with the pose-dependent mass matrix, Coriolis and gravity
    /// terms instead of `J = diag(I1, I2)` (`ctrl.model.full_dynamics`, docs/model.md §4.1).
    pub full_dynamics: bool,
    /// Gains of the sliding-mode law (`ctrl.smc.*`).
    pub smc: SlidingModeGains,
    /// Gains of the backstepping law (`ctrl.bs.*`).
    pub bs: BacksteppingGains,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            ts: 1e-4,
            lambda_phi: 225.0,
            lambda_f: 1100.0,
            f_mean: 50.0,
            f_min: 15.0,
            f_floor: 0.0,
            kf_enabled: true,
            kf_q: [0.0, 1e-4, 1e-1],
            // (sigma_X / 0.035 m)² with sigma_X = 1e-5 m.
            kf_r: (1e-5f64 / 0.035).powi(2),
            kf_p0: [1e-6, 1e-2, 1e-2],
            kf_off_tau: 1e-3,
            law: ControlLaw::Flatness,
            full_dynamics: false,
            smc: SlidingModeGains::default(),
            bs: BacksteppingGains::default(),
        }
    }
}

impl ControllerSettings {
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("ctrl.Ts", self.ts),
            ("ctrl.lambda_phi", self.lambda_phi),
            ("ctrl.lambda_F", self.lambda_f),
            ("ctrl.kf.r", self.kf_r),
            ("ctrl.kf.off_tau", self.kf_off_tau),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be positive"));
            }
        }
        for (name, v) in [
            ("ctrl.F_mean", self.f_mean),
            ("ctrl.F_min", self.f_min),
            ("ctrl.F_floor", self.f_floor),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v} must be finite and not negative"));
            }
        }
        for (k, q) in self.kf_q.iter().chain(&self.kf_p0).enumerate() {
            if !(q.is_finite() && *q >= 0.0) {
                return Err(format!(
                    "Kalman intensity/covariance entry {k} = {q} must not be negative"
                ));
            }
        }
        // Below 1 µs a sample is faster than any valve; above 0.1 s nothing is controlled.
        if !(1e-6..=0.1).contains(&self.ts) {
            return Err(format!("ctrl.Ts = {} s must lie in [1e-6, 0.1] s", self.ts));
        }
        self.smc.validate()?;
        self.bs.validate()
    }
}

/// The controller's inputs at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    pub dx: [f64; 2],
    pub p: [f64; 3],
    pub phi_ref: [f64; 2],
}

/// What one sample computes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ControllerOutputs {
    pub mdot: [f64; 3],
    pub phi_ik: [f64; 2],
    pub phi_est: [f64; 2],
    pub omega_est: [f64; 2],
    pub tau_f_est: [f64; 2],
    pub reference: [AxisReference; 2],
    pub f_des: [f64; 3],
    pub f_est: [f64; 3],
    pub floor_active: bool,
    pub ik_failed: bool,
    pub reference_clamped: bool,
    pub flow_saturated: bool,
}

/// The controller and its memory between samples.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Controller {
    /// The controller's own model of the robot (`ctrl.model.*`).
    pub model: Plant,
    ik: InverseKinematics,
    pub settings: ControllerSettings,
    trajectory: Trajectory,
    kalman: [AxisKalman; 2],
    phi_ik: [f64; 2],
    previous_f_des: Option<[f64; 3]>,
    /// Rate estimate of the filter used when the Kalman filter is off.
    filtered_rate: [f64; 2],
    pub last: ControllerOutputs,
}

impl Controller {
    pub fn new(
        model: PlantParameters,
        settings: ControllerSettings,
        trajectory: TrajectorySettings,
        first: &Measurements,
    ) -> Result<Self, String> {
        model.validate().map_err(|e| format!("ctrl.model.{e}"))?;
        settings.validate()?;
        trajectory.validate()?;
        let ik = InverseKinematics::new(&model.geometry, model.stop.phi_stop);
        let phi0 = ik
            .solve(&model.geometry, first.dx, [0.0; 2])
            .map_err(|e| format!("initial angles: {e}"))?;
        let kalman = std::array::from_fn(|j| {
            AxisKalman::new(
                &KalmanSettings {
                    inertia: model.body.inertia[j],
                    ts: settings.ts,
                    q: settings.kf_q,
                    r: settings.kf_r,
                    p0: settings.kf_p0,
                },
                phi0[j],
            )
        });
        Ok(Self {
            trajectory: Trajectory::new(trajectory, settings.ts, first.phi_ref),
            ik,
            model: Plant::new(model),
            settings,
            kalman,
            phi_ik: phi0,
            previous_f_des: None,
            filtered_rate: [0.0; 2],
            last: ControllerOutputs {
                phi_ik: phi0,
                phi_est: phi0,
                ..Default::default()
            },
        })
    }

    /// The desired angles at time `t` (see [`Trajectory::desired_at`]).
    pub fn desired_angles(&self, t: f64) -> [f64; 2] {
        self.trajectory.desired_at(t)
    }

    /// Takes over changed tunable settings (gains, forces, trajectory shape, the model's
    /// tunable parameters); the filter states and the sample period stay as they are.
    pub fn retune(
        &mut self,
        model: PlantParameters,
        settings: ControllerSettings,
        trajectory: TrajectorySettings,
    ) -> Result<(), String> {
        model.validate().map_err(|e| format!("ctrl.model.{e}"))?;
        settings.validate()?;
        trajectory.validate()?;
        let ts = self.settings.ts;
        self.settings = ControllerSettings { ts, ..settings };
        self.trajectory.settings = trajectory;
        self.model = Plant::new(model);
        Ok(())
    }

    /// Runs one sample at time `t` and returns (and keeps) its outputs.
    #[inline(always)]
    pub fn sample(&mut self, t: f64, m: &Measurements) -> ControllerOutputs {
        let s = &self.settings;
        let plant = &self.model;
        let model = &plant.params;
        // 1. Inverse kinematics, warm-started; on failure keep the previous angle.
        let ik = &self.ik;
        let previous_ik = self.phi_ik;
        let (phi_ik, rot, ik_failed) = match ik.solve_with_rotation(&model.geometry, m.dx, self.phi_ik) {
            Ok((phi, rot)) => (phi, rot, false),
            Err(_) => (self.phi_ik, Rotation::new(self.phi_ik), true),
        };
        self.phi_ik = phi_ik;
        let k = plant.kinematics_at(&rot);
        // Plain loops rather than `array::from_fn`/`map` on this path: they run every sample and
        // the combinators cost more instructions than the arithmetic inside them.
        let mut f_est = [0.0; 3];
        let mut tension = [0.0; 3];
        for i in 0..3 {
            f_est[i] = model.force.force(k.contraction[i], m.p[i]);
            tension[i] = f_est[i].max(0.0);
        }
        let tau_m = k.torques(tension);
        let tau_g = gravity_torque(&model.body, &rot);
        // 2. State and friction estimate.
        let (phi_est, omega_est, tau_f_est) = if s.kf_enabled {
            if s.full_dynamics {
                // docs/model.md §4.1: M(phi_IK) as the axis inertia and C(phi_IK, omega) at the rate
                // estimate the prediction starts from, moved to the input side.
                let prior = self.kalman.each_ref().map(|k| k.rate());
                let terms = body_terms(&model.body, true, &rot, prior);
                for j in 0..2 {
                    self.kalman[j].set_inertia(terms.mass[j], s.ts);
                    self.kalman[j].step(tau_m[j] + tau_g[j] - terms.velocity[j], phi_ik[j]);
                }
            } else {
                for j in 0..2 {
                    self.kalman[j].step(tau_m[j] + tau_g[j], phi_ik[j]);
                }
            }
            let [a, b] = &self.kalman;
            (
                [a.angle(), b.angle()],
                [a.rate(), b.rate()],
                [a.friction(), b.friction()],
            )
        } else {
            // Backward-Euler discretisation of omega = s/(tau s + 1) phi.
            for j in 0..2 {
                self.filtered_rate[j] =
                    (s.kf_off_tau * self.filtered_rate[j] + (phi_ik[j] - previous_ik[j])) / (s.kf_off_tau + s.ts);
            }
            (phi_ik, self.filtered_rate, [0.0; 2])
        };
        // 3.–4. Angle law (docs/model.md §4.1) and desired torques.
        let (reference, reference_clamped) = self.trajectory.reference(t, m.phi_ref);
        let terms = if s.full_dynamics {
            body_terms(&model.body, true, &rot, omega_est)
        } else {
            BodyTerms::fixed(&model.body, tau_g)
        };
        let estimates = Estimates {
            phi: phi_est,
            omega: omega_est,
            friction: tau_f_est,
            // The filter's update of its friction state this sample (0 at the first sample and
            // without the filter, where the estimate stays 0); only backstepping uses it.
            friction_rate: if s.law == ControlLaw::Backstepping && self.previous_f_des.is_some() {
                std::array::from_fn(|j| (tau_f_est[j] - self.last.tau_f_est[j]) / s.ts)
            } else {
                [0.0; 2]
            },
            muscle_torque: tau_m,
        };
        let angle = angle_stage(s, plant, &reference, &estimates, phi_ik, &terms);
        let tau_d = angle.torque;
        // 5. Force allocation with the mean-force floor.
        let mean = s.f_mean.max(s.f_min);
        let allocation = allocate(&k, tau_d, mean, s.f_floor);
        let (f_des, floor_active) = match allocation {
            Some(a) => (a.forces, a.floor_active),
            None => (self.previous_f_des.unwrap_or([mean; 3]), false),
        };
        // 6. Force controller.
        let mut f_des_rate = [0.0; 3];
        if let Some(prev) = self.previous_f_des {
            for i in 0..3 {
                f_des_rate[i] = (f_des[i] - prev[i]) / s.ts;
            }
        }
        self.previous_f_des = Some(f_des);
        let desired = DesiredForces {
            forces: f_des,
            difference_rate: f_des_rate,
            // The muscle at the floor is the weakest (only backstepping needs to know).
            floor_muscle: (floor_active && s.law == ControlLaw::Backstepping)
                .then(|| (0..3).fold(0, |m, i| if f_des[i] < f_des[m] { i } else { m })),
        };
        let v_f = force_stage(s, &angle, &k, &desired, f_est);
        // 7. Mass-flow law and valve saturation.
        let dl_rate = k.contraction_rate(omega_est);
        let mut flow_saturated = false;
        let mut mdot = [0.0; 3];
        for i in 0..3 {
            let raw = mass_flow(
                &model.force,
                &model.volume,
                &model.gas,
                k.contraction[i],
                dl_rate[i],
                m.p[i],
                v_f[i],
            );
            let limit = model.valve.mdot_max;
            if !raw.is_finite() {
                flow_saturated = true;
                continue;
            }
            flow_saturated |= raw.abs() > limit;
            mdot[i] = raw.clamp(-limit, limit);
        }
        self.last = ControllerOutputs {
            mdot,
            phi_ik,
            phi_est,
            omega_est,
            tau_f_est,
            reference,
            f_des,
            f_est,
            floor_active,
            ik_failed,
            reference_clamped,
            flow_saturated,
        };
        self.last
    }
}
