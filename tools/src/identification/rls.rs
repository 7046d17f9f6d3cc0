//! Recursive least squares with exponential forgetting, on internally scaled regressors.

use nalgebra::{DMatrix, DVector};

/// RLS estimator of `y = xᵀθ`. Regressors and output are divided by fixed scales before the
/// update, so that the raw regressors (which here span many orders of magnitude: gauge
/// pressures of 1e5 Pa times contractions of 1e-2 m cubed) give a well-conditioned covariance;
/// [`Self::coefficients`] returns θ in the raw, SI units.
#[derive(Clone, Debug)]
pub struct RecursiveLeastSquares {
    /// Estimate in scaled units.
    theta: DVector<f64>,
    /// Covariance in scaled units.
    p: DMatrix<f64>,
    forgetting: f64,
    regressor_scale: DVector<f64>,
    output_scale: f64,
    updates: usize,
}

impl RecursiveLeastSquares {
    /// `forgetting` in (0, 1]; `initial_covariance` is the prior variance of each scaled
    /// coefficient (large: no prior knowledge).
    pub fn new(regressor_scale: DVector<f64>, output_scale: f64, forgetting: f64, initial_covariance: f64) -> Self {
        let n = regressor_scale.len();
        Self {
            theta: DVector::zeros(n),
            p: DMatrix::identity(n, n) * initial_covariance,
            forgetting,
            regressor_scale,
            output_scale,
            updates: 0,
        }
    }

    /// One update with the raw regressor `x` and output `y`.
    pub fn update(&mut self, x: &DVector<f64>, y: f64) {
        let xs = x.component_div(&self.regressor_scale);
        let ys = y / self.output_scale;
        let px = &self.p * &xs;
        let gain = &px / (self.forgetting + xs.dot(&px));
        let error = ys - xs.dot(&self.theta);
        self.theta += &gain * error;
        self.p = (&self.p - &gain * px.transpose()) / self.forgetting;
        // Keep the covariance exactly symmetric against rounding.
        self.p = (&self.p + self.p.transpose()) * 0.5;
        self.updates += 1;
    }

    /// θ in raw units.
    pub fn coefficients(&self) -> DVector<f64> {
        self.theta.component_div(&self.regressor_scale) * self.output_scale
    }

    pub fn updates(&self) -> usize {
        self.updates
    }
}

/// Batch least squares on the same scaling (SVD), for comparison and rank checks. Returns
/// θ in raw units and the ratio of the smallest to the largest singular value of the scaled
/// regressor matrix.
pub fn batch_least_squares(
    rows: &[DVector<f64>],
    y: &[f64],
    regressor_scale: &DVector<f64>,
    output_scale: f64,
) -> (DVector<f64>, f64) {
    let n = regressor_scale.len();
    let a = DMatrix::from_fn(rows.len(), n, |r, c| rows[r][c] / regressor_scale[c]);
    let b = DVector::from_iterator(y.len(), y.iter().map(|v| v / output_scale));
    let svd = a.svd(true, true);
    let max = svd.singular_values.max();
    let min = svd.singular_values.min();
    let theta = svd.solve(&b, 1e-14 * max).unwrap_or_else(|_| DVector::zeros(n));
    (
        theta.component_div(regressor_scale) * output_scale,
        if max > 0.0 { min / max } else { 0.0 },
    )
}
