//! The number type the plant's equations are written in: `f64` for simulation, and
//! [`Dual64`] (forward-mode automatic differentiation, crate `num-dual`) for exact
//! directional derivatives and Jacobians. One model code serves both: every function of
//! the plant is generic over [`Scalar`] and monomorphised, so the `f64` path compiles to the
//! same operations, in the same order, as a plain `f64` implementation.
//!
//! Parameters stay `f64`. Mixed operations are written with the scalar on the left
//! (`x * c`, `x + c`, `x / c`; `T::from(c) - x` where a constant comes first), which for
//! `f64` is bit-identical to the other order (IEEE addition and multiplication commute).
//!
//! Non-smooth functions (`max`, `min`, `clamp`, branches on a comparison) compare real parts
//! and return the branch the `f64` code takes, with that branch's derivative: a one-sided
//! derivative at a kink.

use nalgebra::{ClosedAddAssign, ClosedMulAssign, ClosedSubAssign};
use num_dual::Dual64;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number, or a real number with a derivative part, as the plant's equations use it.
pub trait Scalar:
    nalgebra::Scalar
    + Copy
    + num_traits::Zero
    + num_traits::One
    + ClosedAddAssign
    + ClosedMulAssign
    + ClosedSubAssign
    + Sub<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + From<f64>
{
    /// The value (real part).
    fn re(self) -> f64;
    /// The derivative part (0 for `f64`): which way a directional derivative points.
    fn tangent(self) -> f64;
    fn sqrt(self) -> Self;
    fn tanh(self) -> Self;
    /// `(sin x, cos x)` by [`crate::physics::kinematics::sin_cos`] (the Taylor polynomial of
    /// the plant); for duals the derivative parts are `cos x · ε` and `−sin x · ε`.
    fn sin_cos(self) -> (Self, Self);
    /// `f64::max` (a NaN gives the other operand); duals: the operand with the larger real part,
    /// `other` on a tie.
    fn max(self, other: Self) -> Self;
    /// `f64::min`; duals: the operand with the smaller real part, `other` on a tie.
    fn min(self, other: Self) -> Self;
    /// `f64::clamp`; duals: the bound (derivative 0) only strictly outside `[lo, hi]`.
    fn clamp(self, lo: f64, hi: f64) -> Self;
}

/// `tanh x` to within two ulps of libm's, at a third of its instructions (the friction law
/// calls it twice per derivative evaluation): Lambert's continued fraction
/// `x/(1 + x²/(3 + x²/(5 + …)))` below |x| = 1 (ten levels: truncation below 1e-19 there),
/// `1 − 2/(e^{2|x|} + 1)` up to 20 (no cancellation, tanh > 0.76; the exponential by
/// [`exp_moderate`]), and ±1 beyond (where `1 − tanh` is below half an ulp of 1).
#[inline]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    let t = if a < 1.0 {
        let z = a * a;
        let mut d = 21.0;
        for k in (0..10).rev() {
            d = (2 * k + 1) as f64 + z / d;
        }
        a / d
    } else if a < 20.0 {
        1.0 - 2.0 / (exp_moderate(2.0 * a) + 1.0)
    } else if a >= 20.0 {
        1.0
    } else {
        return x; // NaN
    };
    t.copysign(x)
}

/// `e^x` for |x| ≤ 700 (no overflow, underflow or NaN handling: the callers' arguments lie
/// well inside), within one ulp, by fdlibm's `__ieee754_exp` algorithm (Sun Microsystems 1993,
/// freely distributable): `x = k ln2 + r` with |r| ≤ ln2/2 and ln2 in two parts (Cody–Waite),
/// `e^r` from a degree-5 Remez polynomial `R(r²)` as `1 + r + r·c/(2 − c)` with
/// `c = r − r² R(r²)`, and `2^k` put into the exponent bits. Inline, it costs a third of
/// libm's call in the friction law's `tanh`, which the plant's slow motions reach at every
/// evaluation.
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub fn exp_moderate(x: f64) -> f64 {
    debug_assert!(x.abs() <= 700.0, "{x}");
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    const INV_LN2: f64 = std::f64::consts::LOG2_E;
    const P1: f64 = 1.666_666_666_666_660_190_37e-1;
    const P2: f64 = -2.777_777_777_701_559_338_42e-3;
    const P3: f64 = 6.613_756_321_437_934_361_17e-5;
    const P4: f64 = -1.653_390_220_546_525_153_90e-6;
    const P5: f64 = 4.138_136_797_057_238_460_39e-8;
    // Nearest integer by the 1.5·2^52 shift (exact for |x/ln2| < 2^51; no libm `round`).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let k = (x * INV_LN2 + SHIFT) - SHIFT;
    let hi = x - k * LN2_HI;
    let lo = k * LN2_LO;
    let r = hi - lo;
    let t = r * r;
    let c = r - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))));
    let y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    y * f64::from_bits(((1023 + k as i64) as u64) << 52)
}

impl Scalar for f64 {
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn tangent(self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        tanh(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        super::kinematics::sin_cos(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        f64::clamp(self, lo, hi)
    }
}

impl Scalar for Dual64 {
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn tangent(self) -> f64 {
        self.eps
    }
    /// Written here rather than num-dual's: a zero derivative part stays 0 at `sqrt(0)`
    /// (num-dual's gives `0 · ∞ = NaN`).
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        Dual64::new(r, if self.eps == 0.0 { 0.0 } else { self.eps * 0.5 / r })
    }
    /// `tanh' = 1 − tanh²`, written here: num-dual's `sinh/cosh` overflows to NaN beyond an
    /// argument of about 710 (omega > 7 rad/s with the default eps = 0.01 rad/s).
    #[inline]
    fn tanh(self) -> Self {
        let t = tanh(self.re);
        Dual64::new(t, self.eps * (1.0 - t * t))
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        // The real parts are exactly the f64 path's.
        let (s, c) = super::kinematics::sin_cos(self.re);
        (Dual64::new(s, self.eps * c), Dual64::new(c, -self.eps * s))
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        if self.re > other.re || other.re.is_nan() {
            self
        } else {
            other
        }
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        if self.re < other.re || other.re.is_nan() {
            self
        } else {
            other
        }
    }
    #[inline]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        let x = f64::clamp(self.re, lo, hi);
        if x == self.re {
            self
        } else {
            Dual64::from(x)
        }
    }
}

#[cfg(test)]
mod tanh_tests {
    use super::{exp_moderate, tanh};

    /// The largest difference between `ours` and libm's `reference` over the points `x(k)`,
    /// in units of `unit(reference value)`.
    fn worst_difference(
        ks: std::ops::RangeInclusive<i32>,
        x: impl Fn(i32) -> f64,
        ours: impl Fn(f64) -> f64,
        reference: impl Fn(f64) -> f64,
        unit: impl Fn(f64) -> f64,
    ) -> f64 {
        ks.map(x)
            .map(|x| (ours(x) - reference(x)).abs() / unit(reference(x)))
            .fold(0.0, f64::max)
    }

    #[test]
    fn exponential_agrees_with_libm_to_one_ulp() {
        // Relative to the spacing of the floating-point numbers at the value.
        let ulp = |libm: f64| f64::from_bits(libm.to_bits() + 1) - libm;
        let worst = worst_difference(
            -69_999..=69_999,
            |k| k as f64 * 1e-2 + 3.7e-6,
            exp_moderate,
            f64::exp,
            ulp,
        );
        assert!(worst <= 1.0, "worst difference {worst} ulps");
        assert_eq!(exp_moderate(0.0), 1.0);
        assert_eq!(exp_moderate(std::f64::consts::LN_2 * 10.0).round(), 1024.0);
    }

    #[test]
    fn agrees_with_libm_to_two_ulps() {
        let unit = |libm: f64| libm.abs() * f64::EPSILON;
        let worst = worst_difference(-40_000..=40_000, |k| k as f64 * 5e-4 + 1.3e-7, tanh, f64::tanh, unit);
        assert!(worst <= 2.0, "worst difference {worst} ulps");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(25.0), 1.0);
        assert_eq!(tanh(-1e300), -1.0);
        assert!(tanh(f64::NAN).is_nan());
        assert_eq!(tanh(1e-300), 1e-300);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_rules_match_the_f64_values_and_the_calculus() {
        let x = Dual64::new(0.3, 1.0);
        let (s, c) = Scalar::sin_cos(x);
        assert_eq!((s.re, c.re), crate::physics::kinematics::sin_cos(0.3));
        assert!((s.eps - 0.3f64.cos()).abs() < 1e-15 && (c.eps + 0.3f64.sin()).abs() < 1e-15);
        let t = Scalar::tanh(x);
        assert!((t.eps - (1.0 - 0.3f64.tanh().powi(2))).abs() < 1e-15);
        let r = Scalar::sqrt(x);
        assert!((r.eps - 0.5 / 0.3f64.sqrt()).abs() < 1e-15);
        // Far out and at zero: finite derivatives.
        let far = Scalar::tanh(Dual64::new(1000.0, 1.0));
        assert_eq!((far.re, far.eps), (1.0, 0.0));
        assert_eq!(Scalar::sqrt(Dual64::from(0.0)).eps, 0.0);
        // Kinks: the branch the f64 code takes, with its derivative.
        assert_eq!(Scalar::max(x, Dual64::from(0.0)).eps, 1.0);
        assert_eq!(Scalar::max(-x, Dual64::from(0.0)).eps, 0.0);
        assert_eq!(Scalar::min(x, Dual64::from(0.1)).eps, 0.0);
        assert_eq!(Scalar::clamp(x, -0.3, 0.3).eps, 1.0);
        assert_eq!(Scalar::clamp(x, -0.2, 0.2).eps, 0.0);
        assert_eq!(Scalar::clamp(x, -0.2, 0.2).re, 0.2);
    }
}
