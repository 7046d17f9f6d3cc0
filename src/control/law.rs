//! The choice of control law (`ctrl.law`, docs/model.md §4.1) and the two places where the laws differ:
//! how the errors become desired torques (angle loop, docs/model.md §4 steps 3–4) and how the force
//! errors become the force rates `v_F` the mass-flow law realises (step 6). Inverse kinematics,
//! the Kalman filter, the allocation and the mass-flow law are shared.

use super::backstepping::{force_rates, virtual_torque, Motion, VirtualTorque};
use super::body_model::{body_terms_rate, BodyTerms};
use super::controller::ControllerSettings;
use super::flatness::{angle_control, desired_torque, force_control, AxisReference};
use super::sliding_mode;
use crate::physics::kinematics::{MuscleKinematics, Rotation};
use crate::physics::plant::Plant;
use num_dual::Dual64;
use serde::{Deserialize, Serialize};

/// `ctrl.law`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControlLaw {
    /// The paper's flatness-based cascade (eqs. 32, 33, 37).
    #[default]
    Flatness = 0,
    /// Sliding mode with boundary layers on the angle and force surfaces.
    SlidingMode = 1,
    /// Backstepping through the actuator (force) dynamics.
    Backstepping = 2,
}

impl TryFrom<i32> for ControlLaw {
    type Error = String;
    fn try_from(code: i32) -> Result<Self, String> {
        match code {
            0 => Ok(Self::Flatness),
            1 => Ok(Self::SlidingMode),
            2 => Ok(Self::Backstepping),
            _ => Err(format!(
                "ctrl.law = {code} is not a control law: 0 = flatness, 1 = sliding mode, 2 = backstepping"
            )),
        }
    }
}

/// What the angle loop hands on: the desired torques, and for backstepping what its force
/// loop needs besides.
#[derive(Clone, Copy, Debug)]
pub struct AngleStage {
    pub torque: [f64; 2],
    backstepping: Option<Backstepping>,
}

/// What the backstepping force loop needs from the angle loop.
#[derive(Clone, Copy, Debug)]
struct Backstepping {
    virtual_torque: VirtualTorque,
    terms: BodyTerms,
    terms_rate: BodyTerms,
    /// d/dt ∂l_i/∂phi_j along the estimated rate.
    arm_rate: [[f64; 2]; 3],
}

/// The estimates one sample's laws work on.
#[derive(Clone, Copy, Debug)]
pub struct Estimates {
    pub phi: [f64; 2],
    pub omega: [f64; 2],
    pub friction: [f64; 2],
    /// The friction estimate's change over the last sample divided by `Ts`, N m/s.
    pub friction_rate: [f64; 2],
    /// Muscle torques from the estimated forces, `tau_M`, N m.
    pub muscle_torque: [f64; 2],
}

/// Steps 3–4: desired torques `tau_d = M v + C + tau_f_est − tau_g` (eq. 33; `M = J`, `C = 0`
/// unless `full_dynamics`) with `v` from the flatness (eq. 32) or sliding-mode law, or the
/// backstepping law's virtual torque. `terms` is the model at `phi_IK` and the estimated rate.
#[inline]
pub fn angle_stage(
    s: &ControllerSettings,
    model: &Plant,
    reference: &[AxisReference; 2],
    e: &Estimates,
    phi_ik: [f64; 2],
    terms: &BodyTerms,
) -> AngleStage {
    match s.law {
        ControlLaw::Flatness | ControlLaw::SlidingMode => {
            // Plain loops: this runs every sample, and its instructions count in the cost per sample
            // (docs/performance.md).
            let mut torque = [0.0; 2];
            for j in 0..2 {
                let v = if s.law == ControlLaw::Flatness {
                    angle_control(&reference[j], e.phi[j], e.omega[j], s.lambda_phi)
                } else {
                    sliding_mode::angle_control(&s.smc, &reference[j], e.phi[j], e.omega[j])
                };
                torque[j] = desired_torque(terms.mass[j], v, e.friction[j], terms.gravity[j]);
                if s.full_dynamics {
                    torque[j] += terms.velocity[j];
                }
            }
            AngleStage {
                torque,
                backstepping: None,
            }
        }
        ControlLaw::Backstepping => {
            let omega_dot = terms.acceleration(e.muscle_torque, e.friction);
            let rate = body_terms_rate(&model.params.body, s.full_dynamics, phi_ik, e.omega, omega_dot);
            let motion = Motion {
                phi: e.phi,
                omega: e.omega,
                omega_dot,
                friction: e.friction,
                friction_rate: e.friction_rate,
            };
            let vt = virtual_torque(&s.bs, reference, &motion, terms, &rate);
            // d/dt ∂l_i/∂phi_j along the estimated rate, exactly (forward mode).
            let rot = Rotation::new([Dual64::new(phi_ik[0], e.omega[0]), Dual64::new(phi_ik[1], e.omega[1])]);
            let arm_rate = model.kinematics_at(&rot).dlength_dphi.map(|row| row.map(|x| x.eps));
            AngleStage {
                torque: vt.torque,
                backstepping: Some(Backstepping {
                    virtual_torque: vt,
                    terms: *terms,
                    terms_rate: rate,
                    arm_rate,
                }),
            }
        }
    }
}

/// The allocation's outcome the force loop needs.
#[derive(Clone, Copy, Debug)]
pub struct DesiredForces {
    pub forces: [f64; 3],
    /// `(F_d,k − F_d,k−1)/Ts` (docs/model.md §4 step 6), used by the flatness and sliding-mode laws.
    pub difference_rate: [f64; 3],
    /// The muscle held at `ctrl.F_floor` while the floor is active.
    pub floor_muscle: Option<usize>,
}

/// Step 6: the force rates `v_F` per muscle.
#[inline]
pub fn force_stage(
    s: &ControllerSettings,
    angle: &AngleStage,
    k: &MuscleKinematics,
    desired: &DesiredForces,
    f_est: [f64; 3],
) -> [f64; 3] {
    let (f_des, f_des_rate) = (desired.forces, desired.difference_rate);
    match (s.law, &angle.backstepping) {
        (ControlLaw::Backstepping, Some(b)) => force_rates(
            &s.bs,
            k,
            &b.arm_rate,
            f_des,
            f_est,
            desired.floor_muscle,
            &b.virtual_torque,
            &b.terms,
            &b.terms_rate,
        )
        // A singular allocation matrix (never inside the workspace): the plain force loop.
        .unwrap_or_else(|| std::array::from_fn(|i| -s.bs.k3 * (f_est[i] - f_des[i]))),
        _ => {
            let mut v_f = [0.0; 3];
            for i in 0..3 {
                v_f[i] = if s.law == ControlLaw::SlidingMode {
                    sliding_mode::force_control(&s.smc, f_des[i], f_des_rate[i], f_est[i])
                } else {
                    force_control(f_des[i], f_des_rate[i], f_est[i], s.lambda_f)
                };
            }
            v_f
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_map_to_laws_and_others_are_refused_with_the_meaning_of_each_code() {
        assert_eq!(ControlLaw::try_from(0), Ok(ControlLaw::Flatness));
        assert_eq!(ControlLaw::try_from(1), Ok(ControlLaw::SlidingMode));
        assert_eq!(ControlLaw::try_from(2), Ok(ControlLaw::Backstepping));
        for bad in [3, -1] {
            let e = ControlLaw::try_from(bad).unwrap_err();
            assert!(e.contains("ctrl.law") && e.contains("2 = backstepping"), "{e}");
        }
        for law in [ControlLaw::Flatness, ControlLaw::SlidingMode, ControlLaw::Backstepping] {
            assert_eq!(ControlLaw::try_from(law as i32), Ok(law));
        }
    }
}
