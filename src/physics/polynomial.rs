//! Cubic (or any degree) polynomials in the contraction, used by the force and volume laws.
//! Generic over the [`Scalar`] (the coefficients are parameters, `f64`).

use super::scalar::Scalar;

/// Evaluates `Σ c_k x^k` and its derivative with Horner's scheme.
#[inline]
pub fn eval_with_derivative<T: Scalar>(coefficients: &[f64], x: T) -> (T, T) {
    // Started at the leading coefficient rather than at zero: `0·x` is not foldable in IEEE
    // arithmetic, and this saves two operations per polynomial in every evaluation.
    let Some((&leading, rest)) = coefficients.split_last() else {
        return (T::zero(), T::zero());
    };
    let mut value = T::from(leading);
    let mut derivative = T::zero();
    for (k, &c) in rest.iter().rev().enumerate() {
        derivative = if k == 0 { value } else { derivative * x + value };
        value = value * x + c;
    }
    (value, derivative)
}

/// Evaluates `Σ c_k x^k`.
#[inline]
pub fn eval<T: Scalar>(coefficients: &[f64], x: T) -> T {
    match coefficients.split_last() {
        Some((&leading, rest)) => rest.iter().rev().fold(T::from(leading), |acc, &c| acc * x + c),
        None => T::zero(),
    }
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
        // Low degrees: a constant, a line, and no coefficients at all.
        assert_eq!(eval_with_derivative(&[2.5], x), (2.5, 0.0));
        assert_eq!(eval_with_derivative(&[1.0, 3.0], 0.5), (2.5, 3.0));
        assert_eq!(eval_with_derivative::<f64>(&[], x), (0.0, 0.0));
        assert_eq!(eval(&[2.5], x), 2.5);
    }
}
