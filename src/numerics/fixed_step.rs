//! Explicit Runge–Kutta methods with a fixed step, for a sampled loop whose input changes at
//! every sample: an adaptive method cannot take a step across two samples anyway, so one step
//! per sample of a fixed-order method spends exactly the work its error needs and no more
//! (no error estimate, no rejected steps, no step-size control).

use serde::{Deserialize, Serialize};

/// The right-hand side `x' = f(x)` of one step (the inputs held over it). Closures are stage
/// functions; a model can implement it directly with an always-inlined method, so that an
/// instruction-set-specific caller (see [`super::isa`]) compiles the evaluation too.
pub trait StageFunction<const N: usize> {
    fn derivative(&mut self, x: &[f64; N]) -> [f64; N];
}

impl<F: FnMut(&[f64; N]) -> [f64; N], const N: usize> StageFunction<N> for F {
    #[inline(always)]
    fn derivative(&mut self, x: &[f64; N]) -> [f64; N] {
        self(x)
    }
}

/// The fixed-step methods offered (Butcher 2016, §23–§32).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FixedStepMethod {
    /// Heun's second-order method, 2 stages.
    Heun2,
    /// Kutta's third-order method, 3 stages.
    Kutta3,
    /// Ralston's third-order method (smallest error bound of the 3-stage methods), 3 stages.
    Ralston3,
    /// The classical fourth-order method, 4 stages.
    Classic4,
}

impl FixedStepMethod {
    /// The order of convergence of the global error.
    pub fn order(self) -> u32 {
        match self {
            Self::Heun2 => 2,
            Self::Kutta3 | Self::Ralston3 => 3,
            Self::Classic4 => 4,
        }
    }

    /// Right-hand side evaluations per step.
    pub fn stages(self) -> u32 {
        self.order()
    }

    /// One step of size `h` from `x`, for `x' = f(x)` (autonomous over the step: the inputs
    /// are held).
    #[inline(always)]
    pub fn step<const N: usize>(self, f: &mut impl StageFunction<N>, x: &[f64; N], h: f64) -> [f64; N] {
        match self {
            Self::Heun2 => {
                let k1 = f.derivative(x);
                let k2 = f.derivative(&axpy(x, h, &k1));
                std::array::from_fn(|i| x[i] + 0.5 * h * (k1[i] + k2[i]))
            }
            Self::Kutta3 => {
                let k1 = f.derivative(x);
                let k2 = f.derivative(&axpy(x, 0.5 * h, &k1));
                let x3: [f64; N] = std::array::from_fn(|i| x[i] + h * (2.0 * k2[i] - k1[i]));
                let k3 = f.derivative(&x3);
                std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 4.0 * k2[i] + k3[i]))
            }
            Self::Ralston3 => {
                let k1 = f.derivative(x);
                let k2 = f.derivative(&axpy(x, 0.5 * h, &k1));
                let k3 = f.derivative(&axpy(x, 0.75 * h, &k2));
                std::array::from_fn(|i| x[i] + h / 9.0 * (2.0 * k1[i] + 3.0 * k2[i] + 4.0 * k3[i]))
            }
            Self::Classic4 => {
                let k1 = f.derivative(x);
                let k2 = f.derivative(&axpy(x, 0.5 * h, &k1));
                let k3 = f.derivative(&axpy(x, 0.5 * h, &k2));
                let k4 = f.derivative(&axpy(x, h, &k3));
                std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
            }
        }
    }
}

/// `x + a·k`.
#[inline(always)]
fn axpy<const N: usize>(x: &[f64; N], a: f64, k: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| x[i] + a * k[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Global error at t = 1 of `x' = A x` (a damped oscillator and a decay), exact solution
    /// known in closed form, for `n` steps.
    fn error(method: FixedStepMethod, n: u32) -> f64 {
        let (sigma, w, k): (f64, f64, f64) = (0.7, 3.0, 1.3);
        let mut f = |x: &[f64; 3]| [-sigma * x[0] + w * x[1], -w * x[0] - sigma * x[1], -k * x[2]];
        let mut x = [1.0, 0.0, 1.0];
        let h = 1.0 / n as f64;
        for _ in 0..n {
            x = method.step(&mut f, &x, h);
        }
        let decay = (-sigma).exp();
        let exact = [decay * w.cos(), -decay * w.sin(), (-k).exp()];
        (0..3).map(|i| (x[i] - exact[i]).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn each_method_converges_with_its_order() {
        for method in [
            FixedStepMethod::Heun2,
            FixedStepMethod::Kutta3,
            FixedStepMethod::Ralston3,
            FixedStepMethod::Classic4,
        ] {
            let (coarse, fine) = (error(method, 40), error(method, 80));
            let observed = (coarse / fine).log2();
            let order = method.order() as f64;
            assert!(
                (observed - order).abs() < 0.15,
                "{method:?}: observed order {observed:.3}, expected {order}"
            );
        }
    }
}
