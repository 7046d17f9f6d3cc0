//! Cubic (or any degree) polynomials in the contraction, used by the force and volume laws.
//! Generic over the [`Scalar`] (the coefficients are parameters, `f64`).

use super::scalar::Scalar;

/// Evaluates `Σ c_k x^k` and its derivative with Horner's scheme.
#[inline]
pub fn eval_with_derivative<T: Scalar>(coefficients: &[f64], x: T) -> (T, T) {
    let mut value = T::zero();
    let mut derivative = T::zero();
    for &c in coefficients.iter().rev() {
        derivative = derivative * x + value;
        value = value * x + c;
    }
    (value, derivative)
}

/// Evaluates `Σ c_k x^k`.
#[inline]
pub fn eval<T: Scalar>(coefficients: &[f64], x: T) -> T {
    coefficients.iter().rev().fold(T::zero(), |acc, &c| acc * x + c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn horner_matches_power_sum_and_derivative() {
        let c = [1.5, -2.0, 0.25, 3.0];
        let x = 0.7_f64;
        let expected: f64 = c.iter().enumerate().map(|(k, ck)| ck * x.powi(k as i32)).sum();
        let expected_d: f64 = c
            .iter()
            .enumerate()
            .skip(1)
            .map(|(k, ck)| k as f64 * ck * x.powi(k as i32 - 1))
            .sum();
        let (v, d) = eval_with_derivative(&c, x);
        assert!((v - expected).abs() < 1e-14);
        assert!((d - expected_d).abs() < 1e-14);
        assert!((eval(&c, x) - expected).abs() < 1e-14);
    }
}
