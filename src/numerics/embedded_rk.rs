//! Dormand–Prince 5(4) with error control, first-same-as-last, and cubic Hermite interpolation
//! between accepted steps (for sampling sensors at instants inside a step).
//!
//! Each call of [`EmbeddedRk::integrate`] restarts the method at its first point (the FSAL
//! derivative is recomputed), because the FMU's inputs change at communication points; the
//! proposed step size is carried over, so a sequence of short communication steps costs no
//! more than the error control demands.

use serde::{Deserialize, Serialize};

/// Error tolerances: a step is accepted when the RMS over the components of
/// `err_i / (atol_i + rtol·max(|x_i|, |x_i_new|))` is at most 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerances<const N: usize> {
    pub rtol: f64,
    #[serde(with = "serde_arrays")]
    pub atol: [f64; N],
}

/// Counters of the work done, for benchmarks and diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Statistics {
    pub rhs_evaluations: u64,
    pub accepted_steps: u64,
    pub rejected_steps: u64,
}

/// Why an integration could not be completed.
#[derive(Clone, Debug, PartialEq)]
pub enum IntegrationError {
    StepSizeTooSmall { t: f64, h: f64 },
    TooManySteps { t: f64, steps: u64 },
    NonFiniteState { t: f64 },
}

impl std::fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::StepSizeTooSmall { t, h } => {
                write!(f, "step size {h:e} s too small at t = {t} s")
            }
            Self::TooManySteps { t, steps } => {
                write!(f, "more than {steps} steps needed, stopped at t = {t} s")
            }
            Self::NonFiniteState { t } => write!(f, "the state became non-finite at t = {t} s"),
        }
    }
}

/// One accepted step: both end points with their derivatives.
pub struct AcceptedStep<'a, const N: usize> {
    pub t0: f64,
    pub x0: &'a [f64; N],
    pub f0: &'a [f64; N],
    pub t1: f64,
    pub x1: &'a [f64; N],
    pub f1: &'a [f64; N],
}

impl<const N: usize> AcceptedStep<'_, N> {
    /// Cubic Hermite interpolation at `t` in `[t0, t1]`: third order, local error O(h⁴).
    #[inline(always)]
    pub fn interpolate(&self, t: f64) -> [f64; N] {
        let h = self.t1 - self.t0;
        if h <= 0.0 {
            return *self.x1;
        }
        let s = ((t - self.t0) / h).clamp(0.0, 1.0);
        let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
        let h10 = s * (1.0 - s) * (1.0 - s);
        let h01 = s * s * (3.0 - 2.0 * s);
        let h11 = s * s * (s - 1.0);
        std::array::from_fn(|i| h00 * self.x0[i] + h10 * h * self.f0[i] + h01 * self.x1[i] + h11 * h * self.f1[i])
    }
}

/// The right-hand side `x' = f(t, x)`. Closures are right-hand sides; a model can implement it
/// directly with an always-inlined method, so that an instruction-set-specific caller (see
/// [`super::isa`]) compiles the evaluation too.
pub trait RightHandSide<const N: usize> {
    fn derivative(&mut self, t: f64, x: &[f64; N]) -> [f64; N];

    /// The derivative at a step's end, which becomes the next step's start if the step is
    /// accepted (first same as last): a right-hand side that keeps the evaluation at the
    /// current point for its outputs keeps this one, and need not keep the stages'.
    #[inline(always)]
    fn end_derivative(&mut self, t: f64, x: &[f64; N]) -> [f64; N] {
        self.derivative(t, x)
    }
}

impl<F: FnMut(f64, &[f64; N]) -> [f64; N], const N: usize> RightHandSide<N> for F {
    #[inline(always)]
    fn derivative(&mut self, t: f64, x: &[f64; N]) -> [f64; N] {
        self(t, x)
    }
}

/// What is done after each accepted step (sampling inside it); closures are observers.
pub trait StepObserver<const N: usize> {
    fn accepted(&mut self, step: &AcceptedStep<'_, N>);
}

impl<G: FnMut(&AcceptedStep<'_, N>), const N: usize> StepObserver<N> for G {
    #[inline(always)]
    fn accepted(&mut self, step: &AcceptedStep<'_, N>) {
        self(step)
    }
}

// Butcher tableau of Dormand & Prince (1980).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Difference between the fifth- and the embedded fourth-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;
const MAX_STEPS_PER_CALL: u64 = 1_000_000;

#[inline(always)]
fn combine<const N: usize>(x: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *x;
    for (c, k) in terms {
        let hc = h * c;
        for i in 0..N {
            out[i] += hc * k[i];
        }
    }
    out
}

/// Step-size factors without libm: `x^(−1/k)` for `x > 0` by a bit-level first
/// guess and four Newton steps on `y^(−k) = x` (relative error below 1e-6, far more than a
/// step-size factor needs; a libm `powf` costs 100 instructions per step).
#[inline(always)]
fn inverse_root(x: f64, k: u32) -> f64 {
    // log2(y) = −log2(x)/k, read off the exponent-and-mantissa bits.
    const ONE_BITS: f64 = 4_607_182_418_800_017_408.0; // bits of 1.0 as a number
    let kf = k as f64;
    let guess_bits = ONE_BITS + (ONE_BITS - x.to_bits() as f64) / kf;
    let mut y = f64::from_bits(guess_bits as u64);
    for _ in 0..4 {
        // y ← y (k + 1 − x y^k) / k
        y *= (kf + 1.0 - x * y.powi(k as i32)) / kf;
    }
    y
}

/// The integrator with its carried-over step-size proposal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EmbeddedRk<const N: usize> {
    pub tolerances: Tolerances<N>,
    /// Largest step allowed (infinite: no limit).
    pub max_step: f64,
    /// Step size proposed by the last accepted step.
    pub proposed_step: Option<f64>,
    pub statistics: Statistics,
}

impl<const N: usize> EmbeddedRk<N> {
    pub fn new(tolerances: Tolerances<N>) -> Self {
        Self {
            tolerances,
            max_step: f64::INFINITY,
            proposed_step: None,
            statistics: Statistics::default(),
        }
    }

    #[inline(always)]
    fn scale(&self, x0: &[f64; N], x1: &[f64; N], i: usize) -> f64 {
        self.tolerances.atol[i] + self.tolerances.rtol * x0[i].abs().max(x1[i].abs())
    }

    #[inline(always)]
    fn norm(&self, v: &[f64; N], x0: &[f64; N], x1: &[f64; N]) -> f64 {
        let sum: f64 = (0..N).map(|i| (v[i] / self.scale(x0, x1, i)).powi(2)).sum();
        (sum / N as f64).sqrt()
    }

    /// One Dormand–Prince step of size `h` from `(t, x)` with `f0 = f(t, x)`: returns the
    /// fifth-order solution, its derivative and the error estimate vector.
    #[inline(always)]
    pub fn step<F: RightHandSide<N>>(
        &mut self,
        f: &mut F,
        t: f64,
        x: &[f64; N],
        f0: &[f64; N],
        h: f64,
    ) -> ([f64; N], [f64; N], [f64; N]) {
        let k1 = *f0;
        let k2 = f.derivative(t + C2 * h, &combine(x, h, &[(A21, &k1)]));
        let k3 = f.derivative(t + C3 * h, &combine(x, h, &[(A31, &k1), (A32, &k2)]));
        let k4 = f.derivative(t + C4 * h, &combine(x, h, &[(A41, &k1), (A42, &k2), (A43, &k3)]));
        let k5 = f.derivative(
            t + C5 * h,
            &combine(x, h, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
        );
        let k6 = f.derivative(
            t + h,
            &combine(x, h, &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)]),
        );
        let x1 = combine(x, h, &[(A71, &k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)]);
        let k7 = f.end_derivative(t + h, &x1);
        self.statistics.rhs_evaluations += 6;
        let err =
            std::array::from_fn(|i| h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]));
        (x1, k7, err)
    }

    /// Starting step by the heuristic of Hairer, Nørsett & Wanner (II.4).
    fn initial_step<F: RightHandSide<N>>(&mut self, f: &mut F, t: f64, x: &[f64; N], f0: &[f64; N]) -> f64 {
        let d0 = self.norm(x, x, x);
        let d1 = self.norm(f0, x, x);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        let x_euler = combine(x, h0, &[(1.0, f0)]);
        let f_euler = f.derivative(t + h0, &x_euler);
        self.statistics.rhs_evaluations += 1;
        let diff: [f64; N] = std::array::from_fn(|i| f_euler[i] - f0[i]);
        let d2 = self.norm(&diff, x, x) / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(0.2)
        };
        (100.0 * h0).min(h1)
    }

    /// Integrates `x' = f(t, x)` from `t0` to `t1` in place, calling `on_step` after every
    /// accepted step (in time order) so the caller can sample inside it.
    pub fn integrate<F, G>(
        &mut self,
        t0: f64,
        t1: f64,
        x: &mut [f64; N],
        f: F,
        on_step: G,
    ) -> Result<(), IntegrationError>
    where
        F: RightHandSide<N>,
        G: StepObserver<N>,
    {
        self.integrate_from(t0, t1, x, None, f, on_step)
    }

    /// As [`Self::integrate`], with the derivative at the start given by the caller when it
    /// has it (`start_derivative = f(t0, x)`, e.g. updated cheaply for a new input), which
    /// saves one evaluation per restart.
    #[inline(always)]
    pub fn integrate_from<F, G>(
        &mut self,
        t0: f64,
        t1: f64,
        x: &mut [f64; N],
        start_derivative: Option<[f64; N]>,
        mut f: F,
        mut on_step: G,
    ) -> Result<(), IntegrationError>
    where
        F: RightHandSide<N>,
        G: StepObserver<N>,
    {
        if t1 <= t0 {
            return Ok(());
        }
        let mut t = t0;
        let mut f0 = match start_derivative {
            Some(f0) => f0,
            None => {
                self.statistics.rhs_evaluations += 1;
                f.derivative(t, x)
            }
        };
        let mut h = match self.proposed_step {
            Some(h) if h.is_finite() && h > 0.0 => h,
            _ => self.initial_step(&mut f, t, x, &f0),
        };
        let mut steps = 0u64;
        let mut last_rejected = false;
        while t < t1 {
            h = h.min(self.max_step);
            let remaining = t1 - t;
            let last = h >= remaining * (1.0 - 1e-12);
            let h_try = if last { remaining } else { h };
            if h_try <= 1e-14 * t.abs().max(1.0) {
                return Err(IntegrationError::StepSizeTooSmall { t, h: h_try });
            }
            steps += 1;
            if steps > MAX_STEPS_PER_CALL {
                return Err(IntegrationError::TooManySteps {
                    t,
                    steps: MAX_STEPS_PER_CALL,
                });
            }
            let (x1, f1, err) = self.step(&mut f, t, x, &f0, h_try);
            let error = self.norm(&err, x, &x1);
            let finite = error.is_finite() && x1.iter().all(|v| v.is_finite());
            if finite && error <= 1.0 {
                let t_new = if last { t1 } else { t + h_try };
                on_step.accepted(&AcceptedStep {
                    t0: t,
                    x0: x,
                    f0: &f0,
                    t1: t_new,
                    x1: &x1,
                    f1: &f1,
                });
                t = t_new;
                *x = x1;
                f0 = f1;
                self.statistics.accepted_steps += 1;
                let mut fac = if error == 0.0 {
                    FAC_MAX
                } else {
                    SAFETY * inverse_root(error, 5)
                };
                fac = fac.clamp(FAC_MIN, if last_rejected { 1.0 } else { FAC_MAX });
                h = h_try * fac;
                if !last || self.proposed_step.is_none() || h > self.proposed_step.unwrap_or(0.0) {
                    self.proposed_step = Some(h);
                }
                last_rejected = false;
            } else {
                self.statistics.rejected_steps += 1;
                let fac = if finite {
                    (SAFETY * inverse_root(error, 5)).clamp(FAC_MIN, 1.0)
                } else {
                    0.25
                };
                h = h_try * fac;
                last_rejected = true;
            }
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(IntegrationError::NonFiniteState { t });
        }
        Ok(())
    }
}

/// serde for `[f64; N]` with a const-generic `N` (serde's own impls stop at 32 and are not
/// generic).
mod serde_arrays {
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer, const N: usize>(v: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter())
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        v.try_into()
            .map_err(|v: Vec<f64>| D::Error::invalid_length(v.len(), &"an array of the state dimension"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn oscillator(_: f64, x: &[f64; 2]) -> [f64; 2] {
        [x[1], -x[0]]
    }

    fn fixed_step_error(h: f64) -> f64 {
        let mut solver = EmbeddedRk::new(Tolerances {
            rtol: 1.0,
            atol: [1.0; 2],
        });
        let mut x = [1.0, 0.0];
        let mut t = 0.0;
        let n = (1.0 / h).round() as usize;
        let mut f = oscillator;
        for _ in 0..n {
            let f0 = f.derivative(t, &x);
            let (x1, _, _) = solver.step(&mut f, t, &x, &f0, h);
            x = x1;
            t += h;
        }
        ((x[0] - 1f64.cos()).powi(2) + (x[1] + 1f64.sin()).powi(2)).sqrt()
    }

    #[test]
    fn fixed_step_convergence_order_is_five() {
        let e1 = fixed_step_error(0.1);
        let e2 = fixed_step_error(0.05);
        let e3 = fixed_step_error(0.025);
        let order1 = (e1 / e2).log2();
        let order2 = (e2 / e3).log2();
        assert!(
            (order1 - 5.0).abs() < 0.3 && (order2 - 5.0).abs() < 0.3,
            "{order1} {order2}"
        );
    }

    /// The global error against the analytic solution (x1 = cos t, x2 = -sin t) over 10 s.
    ///
    /// Bound: a step is accepted when the RMS over both components of error / scale is <= 1,
    /// with scale = atol + rtol·|x| <= 2·rtol (|x| <= 1, atol = rtol), so each accepted step's
    /// estimated local error has Euclidean norm <= sqrt(2)·2·rtol. The oscillator's flow is a
    /// rotation, which carries an error forward without amplifying it, so the global error is at
    /// most the sum over the accepted steps: err <= n_steps · 2·sqrt(2)·rtol.
    ///
    /// Proportionality: with error-per-step control the step size scales as rtol^(1/5) and the
    /// fifth-order solution's global error as rtol, so err/rtol is the same at every tolerance
    /// (observed 4.1 to 5.3 over six decades). It must stay within a factor 2: a wrong order or
    /// a tolerance applied wrongly (say, to the square of the error) changes it by decades.
    #[test]
    fn adaptive_error_follows_tolerance() {
        let mut ratios = Vec::new();
        for &rtol in &[1e-4, 1e-6, 1e-8, 1e-10] {
            let mut solver = EmbeddedRk::new(Tolerances { rtol, atol: [rtol; 2] });
            let mut x = [1.0, 0.0];
            let mut steps = 0usize;
            solver
                .integrate(0.0, 10.0, &mut x, oscillator, |_: &AcceptedStep<'_, 2>| steps += 1)
                .unwrap();
            let err = ((x[0] - 10f64.cos()).powi(2) + (x[1] + 10f64.sin()).powi(2)).sqrt();
            let bound = steps as f64 * 2.0 * 2f64.sqrt() * rtol;
            assert!(err <= bound, "rtol {rtol}: error {err} above {bound} ({steps} steps)");
            ratios.push(err / rtol);
        }
        let (lo, hi) = ratios
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
        assert!(hi <= 2.0 * lo, "error / rtol not proportional: {ratios:?}");
    }

    #[test]
    fn inverse_root_is_accurate_for_step_factors() {
        for &x in &[1e-12, 3e-7, 0.01, 0.5, 1.0, 7.3, 1e6] {
            let exact = f64::powf(x, -0.2);
            assert!((inverse_root(x, 5) - exact).abs() <= 1e-6 * exact, "{x}");
        }
    }

    #[test]
    fn hermite_interpolation_is_third_order() {
        // Interpolating sin over one step of size h: error ~ h⁴/384 · max|x''''|.
        let h: f64 = 0.1;
        let (x0, x1) = ([0.0f64], [h.sin()]);
        let (f0, f1) = ([1.0f64], [h.cos()]);
        let step = AcceptedStep {
            t0: 0.0,
            x0: &x0,
            f0: &f0,
            t1: h,
            x1: &x1,
            f1: &f1,
        };
        let mid = step.interpolate(h / 2.0)[0];
        assert!((mid - (h / 2.0).sin()).abs() < h.powi(4) / 384.0 * 1.01);
    }

    #[test]
    fn step_endpoints_are_hit_exactly_and_callbacks_cover_the_interval() {
        let mut solver = EmbeddedRk::new(Tolerances {
            rtol: 1e-8,
            atol: [1e-8; 2],
        });
        let mut x = [1.0, 0.0];
        let mut covered = Vec::new();
        solver
            .integrate(0.3, 1.7, &mut x, oscillator, |s: &AcceptedStep<'_, 2>| {
                covered.push((s.t0, s.t1))
            })
            .unwrap();
        assert_eq!(covered.first().unwrap().0, 0.3);
        assert_eq!(covered.last().unwrap().1, 1.7);
        for w in covered.windows(2) {
            assert_eq!(w[0].1, w[1].0);
        }
    }
}
