//! Angles from the potentiometer lengths by Newton's method (docs/model.md §4 step 1; the paper used a
//! lookup table, Newton with the analytic Jacobian is exact).

use crate::physics::kinematics::{sensor_lengths_with_jacobian, sensor_zero_lengths, Rotation};
use crate::physics::params::Geometry;

/// Bound on `|e_{k+1}| / |e_k|²` for Newton's method on the sensor equations over the
/// workspace (`β γ / 2` of the Newton–Kantorovich theorem: |J⁻¹| ≈ 29 rad/m times the
/// curvature of the sensor lengths ≈ 0.035 m/rad², halved, is about 0.5). The test
/// `newton_error_is_quadratic_with_the_stated_constant` measures 0.67 over the workspace and
/// requires a safety factor of four.
pub const NEWTON_CONTRACTION: f64 = 3.0;

/// Why Newton's method gave no angle.
#[derive(Clone, Debug, PartialEq)]
pub enum IkError {
    /// Not converged within the iteration limit.
    NotConverged { iterations: usize, residual: f64 },
    /// The iterate left the physical range `|phi| ≤ phi_limit`.
    OutsideWorkspace { phi: [f64; 2] },
    /// The sensor Jacobian is singular there.
    Singular,
}

impl std::fmt::Display for IkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotConverged { iterations, residual } => {
                write!(
                    f,
                    "inverse kinematics did not converge in {iterations} iterations (residual {residual:e} m)"
                )
            }
            Self::OutsideWorkspace { phi } => write!(f, "inverse kinematics left the workspace at phi = {phi:?}"),
            Self::Singular => write!(f, "the sensor Jacobian is singular"),
        }
    }
}

/// Solves `dX(phi) = measured` for `phi`, starting at `guess`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InverseKinematics {
    pub max_iterations: usize,
    /// Converged when the Newton update is below this, rad.
    pub tolerance: f64,
    pub phi_limit: f64,
    zero: [f64; 2],
}

impl InverseKinematics {
    pub fn new(geometry: &Geometry, phi_limit: f64) -> Self {
        let zero = sensor_zero_lengths(geometry);
        Self {
            max_iterations: 8,
            tolerance: 1e-13,
            phi_limit,
            zero,
        }
    }

    pub fn solve(&self, geometry: &Geometry, measured: [f64; 2], guess: [f64; 2]) -> Result<[f64; 2], IkError> {
        self.solve_with_rotation(geometry, measured, guess).map(|(phi, _)| phi)
    }

    /// [`Self::solve`], returning the rotation at the solution too. The iterates stay within
    /// a few 1e-4 rad of the warm start, so their rotations come from the start's by
    /// [`Rotation::near`] (one sine and cosine per angle and sample instead of one per
    /// iteration).
    #[inline(always)]
    pub fn solve_with_rotation(
        &self,
        geometry: &Geometry,
        measured: [f64; 2],
        guess: [f64; 2],
    ) -> Result<([f64; 2], Rotation), IkError> {
        let base = Rotation::new(guess);
        let mut phi = guess;
        let mut residual = f64::INFINITY;
        for _ in 0..self.max_iterations {
            let (x, jac) = sensor_lengths_with_jacobian(geometry, &base.near(guess, phi));
            let r = [x[0] - self.zero[0] - measured[0], x[1] - self.zero[1] - measured[1]];
            residual = r[0].abs().max(r[1].abs());
            let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
            if !det.is_finite() || det.abs() < 1e-300 {
                return Err(IkError::Singular);
            }
            let step = [
                (jac[1][1] * r[0] - jac[0][1] * r[1]) / det,
                (-jac[1][0] * r[0] + jac[0][0] * r[1]) / det,
            ];
            phi = [phi[0] - step[0], phi[1] - step[1]];
            if !(phi[0].abs() <= self.phi_limit && phi[1].abs() <= self.phi_limit) {
                return Err(IkError::OutsideWorkspace { phi });
            }
            // Newton converges quadratically: the error left after a step of size |step| is at
            // most NEWTON_CONTRACTION·|step|², so a step that small is the last one needed (one
            // evaluation of the sensor kinematics per sample saved).
            let size = step[0].abs().max(step[1].abs());
            if size <= self.tolerance || NEWTON_CONTRACTION * size * size <= self.tolerance {
                return Ok((phi, base.near(guess, phi)));
            }
        }
        Err(IkError::NotConverged {
            iterations: self.max_iterations,
            residual,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kinematics::sensor_length_changes;

    #[test]
    fn newton_error_is_quadratic_with_the_stated_constant() {
        // One Newton step from phi + delta: the error left over |delta|², the largest over
        // the workspace and over offsets up to 1e-2 rad, must stay a quarter of the constant.
        let g = Geometry::default();
        let ik = InverseKinematics {
            max_iterations: 1,
            ..InverseKinematics::new(&g, 0.35)
        };
        let mut worst: f64 = 0.0;
        for a in -6..=6 {
            for b in -6..=6 {
                let phi = [a as f64 * 0.05, b as f64 * 0.05];
                let dx = sensor_length_changes(&g, phi);
                for (k, scale) in [1e-2, 1e-3, 1e-4].iter().enumerate() {
                    let (s, c) = (k as f64 * 2.1 + a as f64).sin_cos();
                    let delta = [scale * s, scale * c];
                    let size = delta[0].abs().max(delta[1].abs());
                    let guess = [phi[0] + delta[0], phi[1] + delta[1]];
                    // One iteration: the result comes back as "not converged" unless the step
                    // was tiny; either way recompute the single step here.
                    let one = match ik.solve(&g, dx, guess) {
                        Ok(p) => p,
                        Err(_) => single_newton_step(&ik, &g, dx, guess),
                    };
                    let error = (one[0] - phi[0]).abs().max((one[1] - phi[1]).abs());
                    worst = worst.max(error / (size * size));
                }
            }
        }
        assert!(worst * 4.0 <= NEWTON_CONTRACTION, "|e1|/|e0|² up to {worst}");
        assert!(worst > 0.05, "the bound is not vacuous: {worst}");
    }

    fn single_newton_step(ik: &InverseKinematics, g: &Geometry, dx: [f64; 2], guess: [f64; 2]) -> [f64; 2] {
        let (x, jac) = sensor_lengths_with_jacobian(g, &Rotation::new(guess));
        let r = [x[0] - ik.zero[0] - dx[0], x[1] - ik.zero[1] - dx[1]];
        let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
        [
            guess[0] - (jac[1][1] * r[0] - jac[0][1] * r[1]) / det,
            guess[1] - (-jac[1][0] * r[0] + jac[0][0] * r[1]) / det,
        ]
    }

    #[test]
    fn round_trip_over_the_workspace_is_exact() {
        let g = Geometry::default();
        let ik = InverseKinematics::new(&g, 0.35);
        let mut worst: f64 = 0.0;
        let n = 30;
        for a in 0..=n {
            for b in 0..=n {
                let phi = [-0.3 + 0.6 * a as f64 / n as f64, -0.3 + 0.6 * b as f64 / n as f64];
                let dx = sensor_length_changes(&g, phi);
                // Cold start from the centre: the hardest case for the warm-started solver.
                let solved = ik.solve(&g, dx, [0.0, 0.0]).unwrap();
                worst = worst.max((solved[0] - phi[0]).abs()).max((solved[1] - phi[1]).abs());
            }
        }
        assert!(worst <= 1e-10, "{worst}");
    }

    #[test]
    fn unreachable_lengths_are_reported() {
        let g = Geometry::default();
        let ik = InverseKinematics::new(&g, 0.35);
        // A length change of −5 cm is far beyond the ±0.35 rad range (about −12 mm).
        let err = ik.solve(&g, [-0.05, 0.0], [0.0, 0.0]).unwrap_err();
        assert!(
            matches!(err, IkError::OutsideWorkspace { .. } | IkError::NotConverged { .. }),
            "{err:?}"
        );
    }
}
