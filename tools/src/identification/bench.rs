//! Bench data: reading measured runs from CSV, and generating synthetic runs like the paper's
//! (about 20,000 states over 10 pressures, with measurement noise).

use rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal, Uniform};
use rand_pcg::Pcg64;

/// One bench state: contraction `dl` (m), gauge pressure (Pa), and the measured value (force
/// in N, or volume in m³).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchPoint {
    pub contraction: f64,
    pub gauge_pressure: f64,
    pub value: f64,
}

/// Bench data read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchData {
    pub points: Vec<BenchPoint>,
    /// Rows skipped because no value was measured (a 0 or an empty cell).
    pub skipped_unmeasured: usize,
    /// Nominal length used to turn lengths into contractions, if the file gave lengths.
    pub nominal_length: Option<f64>,
}

/// How to read a bench file.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Name of the measured column (`force_n` or `volume_m3`).
    pub value_column: String,
    /// Nominal muscle length; `None`: the first length in the file (the uncontracted muscle).
    pub nominal_length: Option<f64>,
    /// Atmospheric pressure for files with absolute pressures (`pressure_abs_pa`).
    pub p_atm: f64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            value_column: "force_n".into(),
            nominal_length: None,
            p_atm: 1e5,
        }
    }
}

fn parse(row: usize, column: &str, text: &str) -> Result<Option<f64>, String> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(None);
    }
    let v: f64 = t
        .parse()
        .map_err(|_| format!("line {row}: {column} = \"{t}\" is not a number"))?;
    if !v.is_finite() {
        return Err(format!("line {row}: {column} = {t} is not finite"));
    }
    Ok(Some(v))
}

/// Reads bench data from CSV text. Columns (header row, `#` comment lines allowed): a length
/// `length_m` or a contraction `contraction_m`; a pressure `pressure_gauge_pa` or
/// `pressure_abs_pa`; and the measured value column. Rows whose value is 0 or empty are
/// skipped: "no value measured", as in the paper's data.
pub fn read_csv(text: &str, options: &ReadOptions) -> Result<BenchData, String> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(text.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| format!("cannot read the header row: {e}"))?
        .clone();
    let find = |name: &str| headers.iter().position(|h| h == name);
    let columns = headers.iter().collect::<Vec<_>>().join(", ");
    // The position of column `a`, or else of column `b`, and whether it is `a`.
    let either = |a: &str, b: &str| match (find(a), find(b)) {
        (Some(k), _) => Ok((k, true)),
        (None, Some(k)) => Ok((k, false)),
        _ => Err(format!("missing column {a} or {b} (the file has: {columns})")),
    };
    let (geometry_column, is_length) = either("length_m", "contraction_m")?;
    let (pressure_column, is_gauge) = either("pressure_gauge_pa", "pressure_abs_pa")?;
    let value_column = find(&options.value_column)
        .ok_or_else(|| format!("missing column {} (the file has: {columns})", options.value_column))?;
    let mut nominal = options.nominal_length;
    let mut points = Vec::new();
    let mut skipped = 0;
    for record in reader.records() {
        let record = record.map_err(|e| format!("malformed CSV: {e}"))?;
        let line = record.position().map(|p| p.line() as usize).unwrap_or(0);
        let cell = |k: usize| record.get(k).unwrap_or("");
        let geometry = parse(line, &headers[geometry_column], cell(geometry_column))?
            .ok_or_else(|| format!("line {line}: {} is empty", &headers[geometry_column]))?;
        let pressure = parse(line, &headers[pressure_column], cell(pressure_column))?
            .ok_or_else(|| format!("line {line}: {} is empty", &headers[pressure_column]))?;
        let contraction = if is_length {
            let l0 = *nominal.get_or_insert(geometry);
            l0 - geometry
        } else {
            geometry
        };
        let gauge_pressure = if is_gauge { pressure } else { pressure - options.p_atm };
        match parse(line, &options.value_column, cell(value_column))? {
            Some(v) if v != 0.0 => points.push(BenchPoint {
                contraction,
                gauge_pressure,
                value: v,
            }),
            _ => skipped += 1,
        }
    }
    if let Some(l0) = nominal {
        // A NaN length is rejected like a non-positive one.
        if l0.is_nan() || l0 <= 0.0 {
            return Err(format!("the nominal length {l0} m must be positive"));
        }
    }
    Ok(BenchData {
        points,
        skipped_unmeasured: skipped,
        nominal_length: if is_length { nominal } else { None },
    })
}

/// A synthetic bench run.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntheticBench {
    /// Number of states in the run.
    pub states: usize,
    /// The gauge pressure levels, Pa.
    pub pressures: Vec<f64>,
    /// Largest contraction visited, m.
    pub max_contraction: f64,
    /// Standard deviation of the measurement noise on the value.
    pub noise_sigma: f64,
    pub seed: u64,
}

impl Default for SyntheticBench {
    fn default() -> Self {
        // Ten levels from 0.5 to 6.5 bar gauge and contractions up to 21 % of 0.25 m: the
        // range of the DMSP-10-250 map.
        Self {
            states: 20_000,
            pressures: (0..10).map(|k| 0.5e5 + k as f64 * (6.0e5 / 9.0)).collect(),
            max_contraction: 0.21 * 0.25,
            noise_sigma: 2.0,
            seed: 1,
        }
    }
}

impl SyntheticBench {
    /// Generates the run: each state has a random pressure level and contraction; `truth(dl,
    /// p_gauge, progress)` gives the true value (progress runs from 0 to 1 over the run, for
    /// drifting characteristics) or `None` where nothing can be measured (a slack muscle).
    pub fn generate(&self, truth: impl Fn(f64, f64, f64) -> Option<f64>) -> Vec<BenchPoint> {
        let mut rng = Pcg64::seed_from_u64(self.seed);
        let level = Uniform::new(0, self.pressures.len().max(1));
        let stroke = Uniform::new_inclusive(0.0, self.max_contraction);
        let mut points = Vec::with_capacity(self.states);
        let mut attempts = 0usize;
        while points.len() < self.states && attempts < 100 * self.states.max(1) {
            attempts += 1;
            let p = self.pressures[level.sample(&mut rng)];
            let dl = stroke.sample(&mut rng);
            let progress = points.len() as f64 / self.states.max(1) as f64;
            if let Some(v) = truth(dl, p, progress) {
                let z: f64 = StandardNormal.sample(&mut rng);
                points.push(BenchPoint {
                    contraction: dl,
                    gauge_pressure: p,
                    value: v + self.noise_sigma * z,
                });
            }
        }
        points
    }
}
