//! Fitting the force and volume characteristics (docs/model.md §3.2, §3.3) by RLS.

use super::bench::BenchPoint;
use super::rls::{batch_least_squares, RecursiveLeastSquares};
use nalgebra::DVector;
use pneumatic_robot::physics::polynomial::eval;

/// Which characteristic is fitted: both are `g1(dl)·(p − p_atm) + sign·g2(dl)` with
/// polynomials `g1`, `g2` in the contraction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Characteristic {
    /// `F = f1(dl)(p − p_atm) − f2(dl)`, N.
    Force,
    /// `V = aV(dl)(p − p_atm) + bV(dl)`, m³.
    Volume,
}

impl Characteristic {
    fn offset_sign(self) -> f64 {
        match self {
            Self::Force => -1.0,
            Self::Volume => 1.0,
        }
    }
}

/// The highest polynomial degree the fit takes: beyond it the scaled regressors' powers are
/// too alike for a bench's few hundred points.
pub const MAX_DEGREE: usize = 8;

/// Fit settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    pub characteristic: Characteristic,
    /// Degree of the polynomial multiplying the gauge pressure (`f1`, `aV`).
    pub pressure_degree: usize,
    /// Degree of the pressure-independent polynomial (`f2`, `bV`).
    pub offset_degree: usize,
    /// RLS forgetting factor in (0, 1]; 1 weighs all points equally.
    pub forgetting: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            characteristic: Characteristic::Force,
            pressure_degree: 3,
            offset_degree: 3,
            forgetting: 1.0,
        }
    }
}

/// An identified characteristic with its statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct Identification {
    pub options: FitOptions,
    /// Coefficients of the pressure polynomial, ascending powers (`a_m` or `aV_k`).
    pub pressure_coefficients: Vec<f64>,
    /// Coefficients of the offset polynomial, ascending powers (`b_n` or `bV_l`).
    pub offset_coefficients: Vec<f64>,
    pub residual_rms: f64,
    pub residual_max: f64,
    pub points_used: usize,
}

impl Identification {
    /// The characteristic's value at contraction `dl` and gauge pressure `p_gauge`.
    pub fn predict(&self, dl: f64, p_gauge: f64) -> f64 {
        eval(&self.pressure_coefficients, dl) * p_gauge
            + self.options.characteristic.offset_sign() * eval(&self.offset_coefficients, dl)
    }
}

/// The internal coordinates of a fit. The raw regressors `p_g dl^m` span many orders of
/// magnitude and monomials on `[0, dl_max]` are nearly collinear, so the fit works with
/// `u = 2 dl/dl_max − 1 ∈ [−1, 1]`, the pressure divided by its largest value and the output
/// divided by its largest magnitude, and converts the coefficients back to SI powers of `dl`.
struct Basis {
    options: FitOptions,
    dl_max: f64,
    p_scale: f64,
    y_scale: f64,
}

impl Basis {
    fn new(options: FitOptions, points: &[BenchPoint]) -> Self {
        let max_abs = |f: fn(&BenchPoint) -> f64| points.iter().map(|p| f(p).abs()).fold(0.0, f64::max);
        Self {
            options,
            dl_max: max_abs(|p| p.contraction).max(1e-9),
            p_scale: max_abs(|p| p.gauge_pressure).max(1e-12),
            y_scale: max_abs(|p| p.value).max(1e-300),
        }
    }

    fn len(&self) -> usize {
        self.options.pressure_degree + self.options.offset_degree + 2
    }

    fn regressor(&self, p: &BenchPoint) -> DVector<f64> {
        let u = 2.0 * p.contraction / self.dl_max - 1.0;
        let pg = p.gauge_pressure / self.p_scale;
        let sign = self.options.characteristic.offset_sign();
        let pressure = (0..=self.options.pressure_degree).map(|m| pg * u.powi(m as i32));
        let offset = (0..=self.options.offset_degree).map(|n| sign * u.powi(n as i32));
        DVector::from_iterator(self.len(), pressure.chain(offset))
    }

    /// Coefficients of `Σ c_m u^m` as coefficients of powers of `dl`, by the binomial theorem
    /// with `u = α dl + β`.
    fn to_dl_powers(&self, c: &[f64]) -> Vec<f64> {
        let (alpha, beta): (f64, f64) = (2.0 / self.dl_max, -1.0);
        let binomial = |n: usize, k: usize| (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64);
        (0..c.len())
            .map(|k| {
                (k..c.len())
                    .map(|m| c[m] * binomial(m, k) * alpha.powi(k as i32) * beta.powi((m - k) as i32))
                    .sum()
            })
            .collect()
    }

    /// Internal estimate → (pressure coefficients, offset coefficients) in SI units.
    fn coefficients(&self, theta: &DVector<f64>) -> (Vec<f64>, Vec<f64>) {
        let split = self.options.pressure_degree + 1;
        let scaled: Vec<f64> = theta.iter().map(|t| t * self.y_scale).collect();
        let pressure = self
            .to_dl_powers(&scaled[..split])
            .into_iter()
            .map(|c| c / self.p_scale)
            .collect();
        let offset = self.to_dl_powers(&scaled[split..]);
        (pressure, offset)
    }
}

/// Why a fit failed.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    TooFewPoints { have: usize, need: usize },
    Undetermined { condition: f64 },
    BadOptions(String),
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooFewPoints { have, need } => write!(f, "too few points: {have} usable, at least {need} needed for the coefficients"),
            Self::Undetermined { condition } => write!(
                f,
                "the data cannot determine the coefficients (scaled regressor matrix has singular-value ratio {condition:.1e}): measure at more distinct pressures and contractions, or lower the polynomial degrees"
            ),
            Self::BadOptions(m) => write!(f, "{m}"),
        }
    }
}

/// Identifies the characteristic from `points` (in their order: with forgetting, later points
/// weigh more).
pub fn identify(points: &[BenchPoint], options: FitOptions) -> Result<Identification, FitError> {
    if !(options.forgetting > 0.0 && options.forgetting <= 1.0) {
        return Err(FitError::BadOptions(format!(
            "the forgetting factor {} must lie in (0, 1]",
            options.forgetting
        )));
    }
    if options.pressure_degree > MAX_DEGREE || options.offset_degree > MAX_DEGREE {
        return Err(FitError::BadOptions(format!(
            "polynomial degrees above {MAX_DEGREE} are not supported"
        )));
    }
    let n = options.pressure_degree + options.offset_degree + 2;
    if points.len() < n {
        return Err(FitError::TooFewPoints {
            have: points.len(),
            need: n,
        });
    }
    let basis = Basis::new(options, points);
    let unit = DVector::from_element(basis.len(), 1.0);
    let rows: Vec<DVector<f64>> = points.iter().map(|p| basis.regressor(p)).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.value / basis.y_scale).collect();
    let (_, condition) = batch_least_squares(&rows, &ys, &unit, 1.0);
    if condition < 1e-9 {
        return Err(FitError::Undetermined { condition });
    }
    let mut rls = RecursiveLeastSquares::new(unit, 1.0, options.forgetting, 1e8);
    for (x, y) in rows.iter().zip(&ys) {
        rls.update(x, *y);
    }
    let (pressure_coefficients, offset_coefficients) = basis.coefficients(&rls.coefficients());
    let mut id = Identification {
        options,
        pressure_coefficients,
        offset_coefficients,
        residual_rms: 0.0,
        residual_max: 0.0,
        points_used: points.len(),
    };
    let residuals: Vec<f64> = points
        .iter()
        .map(|p| id.predict(p.contraction, p.gauge_pressure) - p.value)
        .collect();
    id.residual_rms = (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
    id.residual_max = residuals.iter().map(|r| r.abs()).fold(0.0, f64::max);
    Ok(id)
}

/// The batch least-squares solution (SVD) on the same regressors, as (pressure, offset)
/// coefficients in SI units, for tests and diagnostics.
pub fn batch(points: &[BenchPoint], options: FitOptions) -> (Vec<f64>, Vec<f64>) {
    let basis = Basis::new(options, points);
    let rows: Vec<DVector<f64>> = points.iter().map(|p| basis.regressor(p)).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.value / basis.y_scale).collect();
    let (theta, _) = batch_least_squares(&rows, &ys, &DVector::from_element(basis.len(), 1.0), 1.0);
    basis.coefficients(&theta)
}
