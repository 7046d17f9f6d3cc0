//! Savitzky–Golay smoothing and differentiation on a uniform grid: at each interior sample the
//! value and first two derivatives of the least-squares polynomial of `degree` over the
//! `2·half_width + 1` samples around it (Savitzky and Golay 1964). The equation-error start
//! needs angular accelerations and pressure rates of noisy signals; a local cubic keeps the
//! band of the plate's motion (a few Hz) while it averages the sensor noise of the
//! 0.1–1 ms samples.

use nalgebra::DMatrix;

/// The convolution weights of one filter: value, first and second derivative at the centre.
#[derive(Clone, Debug)]
pub struct SavitzkyGolay {
    pub half_width: usize,
    weights: [Vec<f64>; 3],
    step: f64,
}

impl SavitzkyGolay {
    /// A filter of polynomial `degree` (at least 2) over `2·half_width + 1` samples `step`
    /// apart.
    pub fn new(half_width: usize, degree: usize, step: f64) -> Self {
        let n = 2 * half_width + 1;
        let degree = degree.clamp(2, n - 1);
        // Vandermonde matrix in the scaled abscissa u = (k − centre)/half_width.
        let h = half_width.max(1) as f64;
        let v = DMatrix::from_fn(n, degree + 1, |r, c| {
            ((r as f64 - half_width as f64) / h).powi(c as i32)
        });
        // Rows of the pseudo-inverse give the polynomial's coefficients as weights of the
        // samples; coefficient c is the c-th derivative at u = 0 divided by c!.
        let vt = v.transpose();
        let pinv = (&vt * &v)
            .try_inverse()
            .map(|inv| inv * vt)
            .unwrap_or_else(|| DMatrix::zeros(degree + 1, n));
        let row = |c: usize, factor: f64| (0..n).map(|k| pinv[(c, k)] * factor).collect::<Vec<f64>>();
        Self {
            half_width,
            weights: [
                row(0, 1.0),
                row(1, 1.0 / (h * step)),
                row(2, 2.0 / (h * h * step * step)),
            ],
            step,
        }
    }

    /// A filter whose window spans about `window` seconds.
    pub fn with_window(window: f64, degree: usize, step: f64) -> Self {
        let half_width = ((0.5 * window / step).round() as usize).max(degree.max(2));
        Self::new(half_width, degree, step)
    }

    pub fn step(&self) -> f64 {
        self.step
    }

    /// Derivative `order` (0, 1, 2) of the signal at sample `k` (an interior sample:
    /// `half_width <= k < len − half_width`).
    pub fn apply(&self, signal: &[f64], k: usize, order: usize) -> f64 {
        let start = k - self.half_width;
        self.weights[order]
            .iter()
            .zip(&signal[start..start + self.weights[order].len()])
            .map(|(w, x)| w * x)
            .sum()
    }

    /// The interior samples of a signal of length `len`.
    pub fn interior(&self, len: usize) -> std::ops::Range<usize> {
        self.half_width..len.saturating_sub(self.half_width)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_is_reproduced_with_its_derivatives() {
        let step = 1e-3;
        let f = |t: f64| 2.0 - 3.0 * t + 5.0 * t * t - 7.0 * t * t * t;
        let signal: Vec<f64> = (0..200).map(|k| f(k as f64 * step)).collect();
        let sg = SavitzkyGolay::new(10, 3, step);
        let k = 100;
        let t = k as f64 * step;
        assert!((sg.apply(&signal, k, 0) - f(t)).abs() < 1e-10);
        assert!((sg.apply(&signal, k, 1) - (-3.0 + 10.0 * t - 21.0 * t * t)).abs() < 1e-7);
        assert!((sg.apply(&signal, k, 2) - (10.0 - 42.0 * t)).abs() < 1e-4);
    }
}
