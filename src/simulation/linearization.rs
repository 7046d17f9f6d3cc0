//! Linearisation of the plant at a static equilibrium (docs/model.md §9): `A = ∂f/∂x`, `B = ∂f/∂mdot`
//! exact by forward-mode AD ([`Plant::jacobians`]), outputs `phi[1..2]`, `p[1..3]` (`C` a
//! selection, `D = 0`), and the eigenvalues of `A`. `cargo xtask linearize` prints and writes
//! them.

use super::equilibrium::equilibrium_pressures;
use crate::physics::plant::{Plant, StateVector, STATE_DIM};
use crate::physics::PlantParameters;
use nalgebra::{Complex, SMatrix};

/// Names of the states (rows and columns of `A`, rows of `B`, columns of `C`).
pub const STATE_NAMES: [&str; STATE_DIM] = ["phi[1]", "phi[2]", "omega[1]", "omega[2]", "p[1]", "p[2]", "p[3]"];
/// Names of the inputs (columns of `B` and `D`).
pub const INPUT_NAMES: [&str; 3] = ["mdot[1]", "mdot[2]", "mdot[3]"];
/// Names of the outputs (rows of `C` and `D`).
pub const OUTPUT_NAMES: [&str; OUTPUTS] = ["phi[1]", "phi[2]", "p[1]", "p[2]", "p[3]"];
/// Number of outputs: `phi[1..2]`, `p[1..3]`.
pub const OUTPUTS: usize = 5;
/// The state each output is: `phi` are states 0, 1 and `p` states 4, 5, 6.
const OUTPUT_STATE: [usize; OUTPUTS] = [0, 1, 4, 5, 6];

/// `dx/dt ≈ A (x − x0) + B (u − u0)`, `y = C x + D u` at the operating point `(x0, u0)`.
/// All matrices row-major (`a[i][j] = ∂f_i/∂x_j`).
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    /// The equilibrium state: the pose, `omega = 0`, the holding pressures (Pa, absolute).
    pub x0: StateVector,
    /// The inputs there: `mdot = 0`.
    pub u0: [f64; 3],
    pub a: [[f64; STATE_DIM]; STATE_DIM],
    pub b: [[f64; 3]; STATE_DIM],
    pub c: [[f64; STATE_DIM]; OUTPUTS],
    pub d: [[f64; 3]; OUTPUTS],
    /// Eigenvalues of `A`, sorted by real part, then imaginary part (1/s).
    pub eigenvalues: [Complex<f64>; STATE_DIM],
}

/// Linearises the plant at the static equilibrium of pose `phi` with mean muscle force
/// `mean_force` (docs/model.md §3.5): `omega = 0`, the pressures of
/// [`equilibrium_pressures`], `mdot = 0`. `B` is the slope for increasing flow (the same as
/// for decreasing flow while the pressures lie inside the valve's limits).
pub fn linearize(params: &PlantParameters, phi: [f64; 2], mean_force: f64) -> Result<Linearization, String> {
    if !(phi.iter().all(|v| v.is_finite()) && mean_force.is_finite()) {
        return Err(format!(
            "non-finite operating point phi = {phi:?}, F_mean = {mean_force}"
        ));
    }
    let p = equilibrium_pressures(params, phi, mean_force)?;
    let x0 = [phi[0], phi[1], 0.0, 0.0, p[0], p[1], p[2]];
    let u0 = [0.0; 3];
    let plant = Plant::new(params.clone());
    let (a, b) = plant.jacobians(&x0, &u0);
    let mut c = [[0.0; STATE_DIM]; OUTPUTS];
    for (row, &state) in c.iter_mut().zip(OUTPUT_STATE.iter()) {
        row[state] = 1.0;
    }
    let eigenvalues = eigenvalues(&a)?;
    Ok(Linearization {
        x0,
        u0,
        a,
        b,
        c,
        d: [[0.0; 3]; OUTPUTS],
        eigenvalues,
    })
}

/// Scales of the states (rad, rad/s, 1e5 Pa), their nominals in the Model-Exchange sense.
const STATE_SCALE: [f64; STATE_DIM] = [1.0, 1.0, 1.0, 1.0, 1e5, 1e5, 1e5];

/// Eigenvalues of the plant's 7×7 `A` (real Schur form), sorted by real part, then imaginary
/// part. `A` is first brought to the states' scales, `S⁻¹ A S` with `S = diag(1, 1, 1, 1, 1e5,
/// 1e5, 1e5)` (a similarity: the same eigenvalues), so that the pressure columns (Pa) do not
/// swamp the rounding of the mechanical ones: unscaled, the triple zero eigenvalue at rest comes
/// out as large as 2e-6 1/s.
pub fn eigenvalues(a: &[[f64; STATE_DIM]; STATE_DIM]) -> Result<[Complex<f64>; STATE_DIM], String> {
    let m = SMatrix::<f64, STATE_DIM, STATE_DIM>::from_fn(|i, j| a[i][j] * STATE_SCALE[j] / STATE_SCALE[i]);
    let schur = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 10_000)
        .ok_or("the Schur decomposition of A did not converge")?;
    let values = schur.complex_eigenvalues();
    let mut out: [Complex<f64>; STATE_DIM] = std::array::from_fn(|i| values[i]);
    out.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Ok(out)
}

/// Natural frequency `|λ|` (rad/s) and damping ratio `−Re λ / |λ|` of an eigenvalue (`None`
/// for the ratio of λ = 0).
pub fn frequency_and_damping(lambda: Complex<f64>) -> (f64, Option<f64>) {
    let w = lambda.norm();
    (w, (w > 0.0).then(|| -lambda.re / w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_known_matrix() {
        // A damped oscillator (λ = −1 ± 2i), an integrator and four decays.
        let mut a = [[0.0; STATE_DIM]; STATE_DIM];
        a[0][1] = 1.0;
        a[1][0] = -5.0;
        a[1][1] = -2.0;
        for (k, row) in a.iter_mut().enumerate().skip(3) {
            row[k] = -(k as f64);
        }
        let e = eigenvalues(&a).unwrap();
        assert!((e[0].re + 6.0).abs() < 1e-12 && e[0].im == 0.0);
        let pair: Vec<_> = e.iter().filter(|l| l.im.abs() > 1e-9).collect();
        assert_eq!(pair.len(), 2);
        assert!((pair[0].re + 1.0).abs() < 1e-12 && (pair[0].im.abs() - 2.0).abs() < 1e-12);
        let (w, z) = frequency_and_damping(*pair[0]);
        assert!((w - 5f64.sqrt()).abs() < 1e-12 && (z.unwrap() - 1.0 / 5f64.sqrt()).abs() < 1e-12);
        assert!(e[STATE_DIM - 1].norm() < 1e-12);
        assert_eq!(frequency_and_damping(Complex::new(0.0, 0.0)).1, None);
    }
}
