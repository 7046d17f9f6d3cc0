//! Force allocation (paper eqs. 27–30): the three muscle forces that produce the desired
//! torques with a given mean force, raised where needed so no muscle is asked for less than a
//! floor (SPEC §4 step 5).

use crate::physics::kinematics::MuscleKinematics;
use nalgebra::{Matrix3, Vector3};

/// The allocation matrix of eqs. 27–30: rows 1–2 map forces to torques (`−∂l_i/∂phi_j`),
/// row 3 takes the mean force.
pub fn allocation_matrix(k: &MuscleKinematics) -> Matrix3<f64> {
    let mut a = Matrix3::zeros();
    for i in 0..3 {
        a[(0, i)] = -k.dlength_dphi[i][0];
        a[(1, i)] = -k.dlength_dphi[i][1];
        a[(2, i)] = 1.0 / 3.0;
    }
    a
}

/// Result of the allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation {
    pub forces: [f64; 3],
    /// The mean force actually used (above the requested one when the floor is active).
    pub mean_force: f64,
    pub floor_active: bool,
}

/// `A_f F = [tau_d1, tau_d2, F_m]` with `F = u + F_m n`, `u = A_f⁻¹[tau_d; 0]`, `n = A_f⁻¹e₃`,
/// `F_m = max(mean_force, max_i (floor − u_i)/n_i)`.
pub fn allocate(k: &MuscleKinematics, tau_d: [f64; 2], mean_force: f64, floor: f64) -> Option<Allocation> {
    let lu = allocation_matrix(k).lu();
    let u = lu.solve(&Vector3::new(tau_d[0], tau_d[1], 0.0))?;
    let n = lu.solve(&Vector3::new(0.0, 0.0, 1.0))?;
    let mut mean = mean_force;
    for i in 0..3 {
        if n[i] > 0.0 {
            mean = mean.max((floor - u[i]) / n[i]);
        }
    }
    let forces = std::array::from_fn(|i| u[i] + mean * n[i]);
    Some(Allocation {
        forces,
        mean_force: mean,
        floor_active: mean > mean_force,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kinematics::{muscles, Rotation};
    use crate::physics::params::Geometry;

    #[test]
    fn reproduces_desired_torques_and_mean_force() {
        let g = Geometry::default();
        for &phi in &[[0.0, 0.0], [0.2, -0.1], [-0.25, 0.3]] {
            let k = muscles(&g, &Rotation::new(phi));
            let tau_d = [0.8, -0.5];
            let a = allocate(&k, tau_d, 50.0, 0.0).unwrap();
            let tau = k.torques(a.forces);
            assert!((tau[0] - tau_d[0]).abs() < 1e-12 && (tau[1] - tau_d[1]).abs() < 1e-12);
            assert!((a.forces.iter().sum::<f64>() / 3.0 - 50.0).abs() < 1e-12);
            assert!(!a.floor_active);
        }
    }

    #[test]
    fn floor_raises_the_mean_until_the_weakest_muscle_reaches_it() {
        let g = Geometry::default();
        let k = muscles(&g, &Rotation::new([0.0, 0.0]));
        // A large torque would ask muscle 1 to push at 50 N mean force.
        let tau_d = [5.0, 0.0];
        let a = allocate(&k, tau_d, 50.0, 15.0).unwrap();
        assert!(a.floor_active);
        let weakest = a.forces.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!((weakest - 15.0).abs() < 1e-9, "{weakest}");
        let tau = k.torques(a.forces);
        assert!((tau[0] - 5.0).abs() < 1e-12 && tau[1].abs() < 1e-12);
    }
}
