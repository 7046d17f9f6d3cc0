//! Angles from the potentiometer lengths by Newton's method (SPEC §4 step 1; the paper used a
//! lookup table, Newton with the analytic Jacobian is exact).

use crate::physics::kinematics::{sensor_lengths_with_jacobian, sensor_zero_lengths, Rotation};
use crate::physics::params::Geometry;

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
        let mut phi = guess;
        let mut residual = f64::INFINITY;
        for _ in 0..self.max_iterations {
            let (x, jac) = sensor_lengths_with_jacobian(geometry, &Rotation::new(phi));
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
            if step[0].abs().max(step[1].abs()) <= self.tolerance {
                return Ok(phi);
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
