//! The equilibrium start of the plant (docs/model.md §3.5): the pressures that hold a pose at rest.
//! It solves the force allocation of the controller (eqs. 27–30) for the static torques, so it
//! sits here, above both the physics and the control modules.

use crate::control::allocation::allocate;
use crate::physics::dynamics::gravity_torque;
use crate::physics::kinematics::{muscles, Rotation};
use crate::physics::PlantParameters;

/// Absolute pressures that hold the plate at rest at `phi` with mean muscle force `mean_force`
/// (docs/model.md §3.5): the muscle torques cancel gravity, friction is zero at rest.
pub fn equilibrium_pressures(params: &PlantParameters, phi: [f64; 2], mean_force: f64) -> Result<[f64; 3], String> {
    let rot = Rotation::new(phi);
    let k = muscles(&params.geometry, &rot);
    let gravity = gravity_torque(&params.body, &rot);
    // The controller's allocation with no force floor: the torques cancel gravity.
    let forces = allocate(&k, [-gravity[0], -gravity[1]], mean_force, f64::NEG_INFINITY)
        .ok_or_else(|| format!("the allocation matrix is singular at phi = {phi:?}"))?
        .forces;
    let mut p = [0.0; 3];
    for i in 0..3 {
        if forces[i] <= 0.0 {
            return Err(format!(
                "muscle {} would need a pushing force ({:.3} N) to hold phi = {phi:?} at a mean force of {mean_force} N",
                i + 1,
                forces[i]
            ));
        }
        p[i] = params.force.pressure_for_force(k.contraction[i], forces[i]);
        if !p[i].is_finite() || p[i] <= 0.0 {
            return Err(format!(
                "muscle {} has no finite pressure for {:.3} N",
                i + 1,
                forces[i]
            ));
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::plant::{derivatives, outputs};

    #[test]
    fn equilibrium_state_has_zero_derivative() {
        let params = PlantParameters::default();
        for &phi in &[[0.0, 0.0], [0.2, -0.1], [-0.15, 0.25]] {
            let p = equilibrium_pressures(&params, phi, 50.0).unwrap();
            let x = [phi[0], phi[1], 0.0, 0.0, p[0], p[1], p[2]];
            let dx = derivatives(&params, &x, &[0.0; 3]);
            for (k, d) in dx.iter().enumerate() {
                let scale = if k < 4 { 1e-9 } else { 1e-6 };
                assert!(d.abs() < scale, "state {k}: {d} at {phi:?}");
            }
            let out = outputs(&params, &x, &[0.0; 3]);
            let mean = out.force.iter().sum::<f64>() / 3.0;
            assert!((mean - 50.0).abs() < 1e-9);
        }
    }
}
