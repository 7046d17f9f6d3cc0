//! Exact derivatives of the plant (docs/model.md §9, directional derivatives) by forward-mode automatic
//! differentiation: [`Plant::evaluate`] run with dual numbers (`num_dual::Dual64`), the same
//! generic function that the simulation runs with `f64`.
//!
//! At the non-smooth points of the model the derivative is the one-sided derivative of the
//! branch the `f64` code takes there: a slack muscle (`max(F, 0)`: `F ≤ 0` gives tension 0 and
//! derivative 0), the `±mdot_max` clamp (derivative 0 only strictly beyond the limit), the
//! ends of the taper bands (`margin ≤ 0` and `margin ≥ taper` are constant), the ISO 6358
//! switches (choked for `p_down/p_up ≤ b_cr`; where the command and the valve capacity are
//! equal, the capacity's) and the end stops (at `|phi| = phi_stop` exactly: inside, 0). A zero
//! flow command is not a kink away from the pressure limits (the fill and vent branches have
//! the same slope there); the derivative follows the direction of `dmdot` (see
//! [`crate::physics::pneumatics::effective_flow`]), so `∂f/∂mdot` at `mdot = 0` is the slope
//! for increasing flow.

use super::kinematics::sensor_length_changes;
use super::plant::{Plant, StateVector, STATE_DIM};
use num_dual::Dual64;

/// Directional derivative of everything the plant computes at `(x, mdot)` along `(dx, dmdot)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantTangent {
    /// `d(dx/dt)`.
    pub derivative: [f64; STATE_DIM],
    /// `dF` of the characteristic force (the outputs `F[i]`, before `max(F, 0)`).
    pub force: [f64; 3],
    /// `d dl`.
    pub contraction: [f64; 3],
    /// `d tau`.
    pub muscle_torque: [f64; 2],
    /// `d tau_f`.
    pub friction_torque: [f64; 2],
    /// `d mdot_eff`.
    pub mdot_effective: [f64; 3],
    /// `d dX10`, `d dX11`: the true potentiometer length changes of docs/model.md §3.1 (no noise, no delay).
    pub sensor_change: [f64; 2],
}

/// Which state derivatives (rows: `der(phi1), der(phi2), der(omega1), der(omega2), der(p1..3)`)
/// depend on which states (columns: `phi1, phi2, omega1, omega2, p1, p2, p3`): `der(phi_j)` only
/// on `omega_j`; `der(omega_j)` on every state; `der(p_i)` on the angles, the angular
/// velocities and its own pressure. At generic points (off equilibrium, no slack muscle, flows
/// inside the limits) the exact Jacobian is non-zero exactly where this is `true`
/// (tests/plant_derivatives.rs): the ModelStructure dependencies of the Model-Exchange plant.
pub const DERIVATIVE_DEPENDS_ON_STATE: [[bool; STATE_DIM]; STATE_DIM] = {
    let mut d = [[false; STATE_DIM]; STATE_DIM];
    d[0][2] = true;
    d[1][3] = true;
    let mut j = 0;
    while j < STATE_DIM {
        d[2][j] = true;
        d[3][j] = true;
        j += 1;
    }
    let mut i = 0;
    while i < 3 {
        d[4 + i] = [true, true, true, true, false, false, false];
        d[4 + i][4 + i] = true;
        i += 1;
    }
    d
};

/// Which state derivatives (rows as in [`DERIVATIVE_DEPENDS_ON_STATE`]) depend on which inputs
/// (columns: `mdot[1..3]`): `der(p_i)` on `mdot_i` alone; the mechanics on none (the flows act
/// through the pressures only).
pub const DERIVATIVE_DEPENDS_ON_INPUT: [[bool; 3]; STATE_DIM] = {
    let mut d = [[false; 3]; STATE_DIM];
    let mut i = 0;
    while i < 3 {
        d[4 + i][i] = true;
        i += 1;
    }
    d
};

fn duals<const N: usize>(value: &[f64; N], tangent: &[f64; N]) -> [Dual64; N] {
    std::array::from_fn(|i| Dual64::new(value[i], tangent[i]))
}

fn eps<const N: usize>(v: [Dual64; N]) -> [f64; N] {
    v.map(|d| d.eps)
}

impl Plant {
    /// Directional derivative of everything the plant computes at `(x, mdot)` along
    /// `(dx, dmdot)`, exact (forward-mode AD through [`Plant::evaluate`]); one-sided at the
    /// kinks as the module documentation says.
    pub fn directional_derivative(
        &self,
        x: &StateVector,
        mdot: &[f64; 3],
        dx: &StateVector,
        dmdot: &[f64; 3],
    ) -> PlantTangent {
        let x = duals(x, dx);
        let e = self.evaluate(&x, &duals(mdot, dmdot));
        let sensor = sensor_length_changes(&self.params.geometry, [x[0], x[1]]);
        PlantTangent {
            derivative: eps(e.derivative),
            force: eps(e.outputs.force),
            contraction: eps(e.outputs.kinematics.contraction),
            muscle_torque: eps(e.outputs.muscle_torque),
            friction_torque: eps(e.outputs.friction_torque),
            mdot_effective: eps(e.outputs.mdot_effective),
            sensor_change: eps(sensor),
        }
    }

    /// `A = ∂f/∂x` (7×7) and `B = ∂f/∂mdot` (7×3) of `f = dx/dt`, exact (AD), row-major:
    /// `a[i][j] = ∂f_i/∂x_j`, `b[i][k] = ∂f_i/∂mdot_k`. One-sided at the kinks as
    /// [`Plant::directional_derivative`] (`B` at `mdot = 0`: the slope for increasing flow).
    pub fn jacobians(
        &self,
        x: &StateVector,
        mdot: &[f64; 3],
    ) -> ([[f64; STATE_DIM]; STATE_DIM], [[f64; 3]; STATE_DIM]) {
        let mut a = [[0.0; STATE_DIM]; STATE_DIM];
        let mut b = [[0.0; 3]; STATE_DIM];
        let m = duals(mdot, &[0.0; 3]);
        for j in 0..STATE_DIM {
            let mut direction = [0.0; STATE_DIM];
            direction[j] = 1.0;
            let column = self.evaluate(&duals(x, &direction), &m).derivative;
            for i in 0..STATE_DIM {
                a[i][j] = column[i].eps;
            }
        }
        let xs = duals(x, &[0.0; STATE_DIM]);
        for k in 0..3 {
            let mut direction = [0.0; 3];
            direction[k] = 1.0;
            let column = self.evaluate(&xs, &duals(mdot, &direction)).derivative;
            for i in 0..STATE_DIM {
                b[i][k] = column[i].eps;
            }
        }
        (a, b)
    }
}
