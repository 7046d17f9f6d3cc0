//! Force allocation (paper eqs. 27–30): the three muscle forces that produce the desired
//! torques with a given mean force, raised where needed so no muscle is asked for less than a
//! floor (docs/model.md §4 step 5).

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
///
/// Solved in closed form: with the rows `r_1, r_2, r_3` of `A_f`, the columns of `A_f⁻¹` are
/// `r_2×r_3`, `r_3×r_1`, `r_1×r_2` over `det = r_1·(r_2×r_3)`, so `u` and `n` cost three cross
/// products (a twelfth of an LU factorisation with two solves). `None` when `A_f` is singular.
#[inline(always)]
pub fn allocate(k: &MuscleKinematics, tau_d: [f64; 2], mean_force: f64, floor: f64) -> Option<Allocation> {
    let d = &k.dlength_dphi;
    let r1 = Vector3::new(-d[0][0], -d[1][0], -d[2][0]);
    let r2 = Vector3::new(-d[0][1], -d[1][1], -d[2][1]);
    let r3 = Vector3::repeat(1.0 / 3.0);
    let (c23, c31, c12) = (r2.cross(&r3), r3.cross(&r1), r1.cross(&r2));
    let det = r1.dot(&c23);
    if !(det.is_finite() && det != 0.0) {
        return None;
    }
    let u = (c23 * tau_d[0] + c31 * tau_d[1]) / det;
    let n = c12 / det;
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
    fn closed_form_agrees_with_lu_over_the_workspace() {
        let g = Geometry::default();
        for a in -3..=3 {
            for b in -3..=3 {
                let k = muscles(&g, &Rotation::new([a as f64 * 0.1, b as f64 * 0.1]));
                let (tau_d, mean) = ([0.3 * a as f64, -0.2 * b as f64 + 0.1], 50.0);
                let lu = allocation_matrix(&k).lu();
                let expected = lu.solve(&Vector3::new(tau_d[0], tau_d[1], mean)).unwrap();
                let got = allocate(&k, tau_d, mean, 0.0).unwrap().forces;
                for i in 0..3 {
                    assert!(
                        (got[i] - expected[i]).abs() < 1e-11 * (1.0 + expected[i].abs()),
                        "{got:?} vs {expected}"
                    );
                }
            }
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
