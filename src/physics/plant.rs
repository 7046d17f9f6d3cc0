//! The plant's state equations: kinematics, muscles, pneumatics and dynamics put together
//! (docs/model.md §3.1–§3.4).
//!
//! [`Plant::evaluate`] is generic over the [`Scalar`]: with `f64` it is the simulation's
//! right-hand side, with dual numbers it gives exact directional derivatives
//! ([`Plant::directional_derivative`], [`Plant::jacobians`], in `physics::tangent`).

use super::dynamics::{accelerations, end_stop_torque, friction_torque, gravity_torque};
use super::kinematics::{Attachments, MuscleKinematics, Rotation};
use super::params::PlantParameters;
use super::pneumatics::{effective_flow, pressure_gain};
use super::scalar::Scalar;
use serde::{Deserialize, Serialize};

pub use super::tangent::{PlantTangent, DERIVATIVE_DEPENDS_ON_INPUT, DERIVATIVE_DEPENDS_ON_STATE};

/// Number of continuous states: `phi[2], omega[2], p[3]`.
pub const STATE_DIM: usize = 7;

/// The continuous state vector `[phi1, phi2, omega1, omega2, p1, p2, p3]` (absolute pressures).
pub type StateVector = [f64; STATE_DIM];

/// Everything the plant computes at one instant besides the derivatives: what the outputs show.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlantOutputs<T = f64> {
    pub kinematics: MuscleKinematics<T>,
    /// Force of the characteristic (negative when slack would be needed), N.
    pub force: [T; 3],
    /// Tension acting on the plate, `max(F, 0)`, N.
    pub tension: [T; 3],
    /// Generalised muscle torques, N m.
    pub muscle_torque: [T; 2],
    /// Friction torques, N m.
    pub friction_torque: [T; 2],
    /// Mass flow after valve and supply limits, kg/s.
    pub mdot_effective: [T; 3],
}

/// Splits a state vector into its parts.
#[inline]
pub fn unpack<T: Copy>(x: &[T; STATE_DIM]) -> ([T; 2], [T; 2], [T; 3]) {
    ([x[0], x[1]], [x[2], x[3]], [x[4], x[5], x[6]])
}

/// The plant's parameters with what is derived from them once (the attachment points). It
/// serialises as its parameters alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "PlantParameters", into = "PlantParameters")]
pub struct Plant {
    pub params: PlantParameters,
    attachments: Attachments,
}

impl From<PlantParameters> for Plant {
    fn from(params: PlantParameters) -> Self {
        Self {
            attachments: Attachments::new(&params.geometry),
            params,
        }
    }
}

impl From<Plant> for PlantParameters {
    fn from(plant: Plant) -> Self {
        plant.params
    }
}

impl Plant {
    pub fn new(params: PlantParameters) -> Self {
        params.into()
    }

    /// Muscle kinematics at `phi`.
    #[inline]
    pub fn kinematics(&self, phi: [f64; 2]) -> MuscleKinematics {
        self.attachments.muscles(&Rotation::new(phi))
    }

    /// Muscle kinematics at the pose of `rot`.
    #[inline]
    pub fn kinematics_at<T: Scalar>(&self, rot: &Rotation<T>) -> MuscleKinematics<T> {
        self.attachments.muscles(rot)
    }

    /// Algebraic part of the model at state `x` with commanded flows `mdot`.
    pub fn outputs<T: Scalar>(&self, x: &[T; STATE_DIM], mdot: &[T; 3]) -> PlantOutputs<T> {
        self.outputs_at(&Rotation::new([x[0], x[1]]), x, mdot)
    }

    // Plain loops rather than `array::map`/`from_fn`, and inlined into `evaluate`: this runs
    // four times per controller sample, and the combinators cost a third more instructions.
    #[inline(always)]
    fn outputs_at<T: Scalar>(&self, rot: &Rotation<T>, x: &[T; STATE_DIM], mdot: &[T; 3]) -> PlantOutputs<T> {
        let params = &self.params;
        let (_, omega, p) = unpack(x);
        let kinematics = self.attachments.muscles(rot);
        let zero = T::zero();
        let (mut force, mut tension, mut mdot_effective) = ([zero; 3], [zero; 3], [zero; 3]);
        for i in 0..3 {
            force[i] = params.force.force(kinematics.contraction[i], p[i]);
            tension[i] = force[i].max(zero);
            mdot_effective[i] = effective_flow(&params.valve, &params.gas, p[i], mdot[i]);
        }
        PlantOutputs {
            kinematics,
            force,
            tension,
            muscle_torque: kinematics.torques(tension),
            friction_torque: [
                friction_torque(&params.friction, omega[0]),
                friction_torque(&params.friction, omega[1]),
            ],
            mdot_effective,
        }
    }

    /// State derivative `dx/dt` (docs/model.md §3.3, §3.4).
    pub fn derivatives<T: Scalar>(&self, x: &[T; STATE_DIM], mdot: &[T; 3]) -> [T; STATE_DIM] {
        self.evaluate(x, mdot).derivative
    }

    /// State derivative with the outputs and pressure gains it was computed from: `f64` for
    /// simulation, a dual number for derivatives (the one model code for both).
    #[inline]
    pub fn evaluate<T: Scalar>(&self, x: &[T; STATE_DIM], mdot: &[T; 3]) -> Evaluation<T> {
        self.evaluate_at(&Rotation::new([x[0], x[1]]), x, mdot)
    }

    /// [`Self::evaluate`] with the rotation at the state's angles given (an integrator that
    /// has it from a nearby point, see [`Rotation::near`]). Always inlined: an integrator
    /// stage needs only the derivative, and inlined, the outputs it does not use cost nothing.
    #[inline(always)]
    pub fn evaluate_at<T: Scalar>(&self, rot: &Rotation<T>, x: &[T; STATE_DIM], mdot: &[T; 3]) -> Evaluation<T> {
        let params = &self.params;
        let (phi, omega, p) = unpack(x);
        let out = self.outputs_at(rot, x, mdot);
        let gravity = gravity_torque(&params.body, rot);
        let mut q = [T::zero(); 2];
        for j in 0..2 {
            q[j] = out.muscle_torque[j] - out.friction_torque[j]
                + gravity[j]
                + end_stop_torque(&params.stop, phi[j], omega[j]);
        }
        let alpha = accelerations(&params.body, rot, omega, q);
        let contraction_rate = out.kinematics.contraction_rate(omega);
        let mut dx = [T::zero(); STATE_DIM];
        dx[0] = omega[0];
        dx[1] = omega[1];
        dx[2] = alpha[0];
        dx[3] = alpha[1];
        let mut gain = [T::zero(); 3];
        let rt = params.gas.r * params.gas.temperature;
        for i in 0..3 {
            let vol = params
                .volume
                .evaluate(out.kinematics.contraction[i], p[i], params.force.p_atm);
            gain[i] = pressure_gain(&params.gas, &vol, p[i]);
            // eq. 34
            dx[4 + i] = gain[i] * (out.mdot_effective[i] * rt - vol.dv_ddl * contraction_rate[i] * p[i]);
        }
        Evaluation {
            derivative: dx,
            outputs: out,
            pressure_gain: gain,
        }
    }

    /// Brings an evaluation at `x` to other flows `mdot`, in place: only the valve flows and
    /// with them the pressure rates change, by `gain · R T · Δmdot_eff` (eq. 34 is affine in
    /// the flow). The result agrees with a new evaluation to rounding.
    pub fn update_flows(&self, e: &mut Evaluation, x: &StateVector, mdot: &[f64; 3]) {
        let params = &self.params;
        let rt = params.gas.r * params.gas.temperature;
        for i in 0..3 {
            let flow = effective_flow(&params.valve, &params.gas, x[4 + i], mdot[i]);
            e.derivative[4 + i] += e.pressure_gain[i] * rt * (flow - e.outputs.mdot_effective[i]);
            e.outputs.mdot_effective[i] = flow;
        }
    }
}

/// One evaluation of the model: the derivative, the outputs, and the pressure gains
/// `n/(V + n p ∂V/∂p)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Evaluation<T = f64> {
    pub derivative: [T; STATE_DIM],
    pub outputs: PlantOutputs<T>,
    pub pressure_gain: [T; 3],
}

/// Algebraic part of the model (convenience for one-off use; simulations keep a [`Plant`]).
pub fn outputs(params: &PlantParameters, x: &StateVector, mdot: &[f64; 3]) -> PlantOutputs {
    Plant::new(params.clone()).outputs(x, mdot)
}

/// State derivative (convenience for one-off use; simulations keep a [`Plant`]).
pub fn derivatives(params: &PlantParameters, x: &StateVector, mdot: &[f64; 3]) -> StateVector {
    Plant::new(params.clone()).derivatives(x, mdot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locked_joint_without_flow_keeps_pressure() {
        let params = PlantParameters::default();
        let x = [0.1, 0.05, 0.0, 0.0, 3e5, 4e5, 5e5];
        let dx = derivatives(&params, &x, &[0.0; 3]);
        assert_eq!(&dx[4..], &[0.0, 0.0, 0.0]);
    }

    #[test]
    fn closed_joint_pressure_rate_follows_gas_law() {
        // dp/dt = n R T mdot / (V + n p ∂V/∂p), computed here from the definitions directly.
        let params = PlantParameters::default();
        let p = 3e5;
        let mdot = 0.002;
        let x = [0.0, 0.0, 0.0, 0.0, p, p, p];
        let dx = derivatives(&params, &x, &[mdot, 0.0, 0.0]);
        let dl = 0.0175_f64;
        let av = 2e-12;
        let bv: f64 = [2.457e-5, 9.112e-4, -5.951e-3, 2.507e-3]
            .iter()
            .enumerate()
            .map(|(k, c)| c * dl.powi(k as i32))
            .sum();
        let v = av * (p - 1e5) + bv;
        let expected = 1.26 * 287.0 * 294.0 * mdot / (v + 1.26 * p * av);
        assert!((dx[4] - expected).abs() < 1e-9 * expected, "{} vs {expected}", dx[4]);
    }

    #[test]
    fn flows_updated_in_place_agree_with_a_new_evaluation() {
        // A moving plate, one muscle filling within the valve range, one saturated at the
        // valve limit, one exhausting near the atmosphere.
        let plant = Plant::new(PlantParameters::default());
        let x = [0.12, -0.07, 0.8, -1.3, 3.2e5, 6.5e5, 1.05e5];
        let mut e = plant.evaluate(&x, &[0.0; 3]);
        for mdot in [[0.002, 1.0, -0.004], [-0.001, 0.0005, 0.003]] {
            plant.update_flows(&mut e, &x, &mdot);
            let fresh = plant.evaluate(&x, &mdot);
            assert_eq!(e.outputs.mdot_effective, fresh.outputs.mdot_effective);
            assert_eq!(e.derivative[..4], fresh.derivative[..4]);
            for i in 4..7 {
                let scale = fresh.derivative[i].abs().max(1.0);
                assert!(
                    (e.derivative[i] - fresh.derivative[i]).abs() <= 1e-12 * scale,
                    "{i}: {e:?} vs {fresh:?}"
                );
            }
            assert_ne!(e.derivative[4], 0.0);
        }
    }
}
