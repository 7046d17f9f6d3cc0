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
    /// The highest gauge pressure a row may have, Pa: a plausibility limit that catches a
    /// wrong unit or a typo (6.9e9 Pa for 6.9e5).
    pub max_gauge_pressure: f64,
}

/// The default of [`ReadOptions::max_gauge_pressure`]: 10 bar gauge, above what a pneumatic
/// muscle is run at (the plant's supply is 8 bar absolute, 7 bar gauge).
pub const MAX_GAUGE_PRESSURE: f64 = 10e5;

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            value_column: "force_n".into(),
            nominal_length: None,
            p_atm: 1e5,
            max_gauge_pressure: MAX_GAUGE_PRESSURE,
        }
    }
}

/// The number in the cell `text` of `column` on line `line` of the file, `None` if empty.
fn parse(line: u64, column: &str, text: &str) -> Result<Option<f64>, String> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(None);
    }
    let v: f64 = t
        .parse()
        .map_err(|_| format!("line {line}: {column} = \"{t}\" is not a number"))?;
    if !v.is_finite() {
        return Err(format!("line {line}: {column} = {t} is not finite"));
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
    if let Some(l0) = options.nominal_length {
        // A NaN length is refused like a non-positive one.
        if !(l0.is_finite() && l0 > 0.0) {
            return Err(format!("--nominal-length {l0} m: must be greater than 0 m"));
        }
    }
    if options.nominal_length.is_some() && !is_length {
        return Err(format!(
            "--nominal-length turns lengths into contractions, and the file gives {} (no length_m column)",
            &headers[geometry_column]
        ));
    }
    let mut nominal = options.nominal_length.map(|l0| (l0, "--nominal-length"));
    let mut points = Vec::new();
    let mut skipped = 0;
    for record in reader.records() {
        let record = record.map_err(|e| format!("malformed CSV: {}", describe_csv_error(&e)))?;
        let line = record.position().map_or(0, |p| p.line());
        let cell = |k: usize| record.get(k).unwrap_or("");
        let geometry_name = &headers[geometry_column];
        let pressure_name = &headers[pressure_column];
        let geometry = parse(line, geometry_name, cell(geometry_column))?
            .ok_or_else(|| format!("line {line}: {geometry_name} is empty"))?;
        let pressure = parse(line, pressure_name, cell(pressure_column))?
            .ok_or_else(|| format!("line {line}: {pressure_name} is empty"))?;
        let contraction = if is_length {
            if geometry <= 0.0 {
                return Err(format!(
                    "line {line}: {geometry_name} = {geometry} m: a length must be greater than 0 m"
                ));
            }
            let (l0, source) = *nominal.get_or_insert((geometry, "the first length in the file"));
            if geometry > l0 {
                return Err(format!(
                    "line {line}: {geometry_name} = {geometry} m is longer than the nominal length {l0} m ({source}): \
                     the force law holds for a muscle at or below its nominal length (contraction at least 0)"
                ));
            }
            l0 - geometry
        } else {
            if geometry < 0.0 {
                return Err(format!(
                    "line {line}: {geometry_name} = {geometry} m: must be at least 0 m (a muscle at or below its nominal length)"
                ));
            }
            geometry
        };
        let gauge_pressure = if is_gauge { pressure } else { pressure - options.p_atm };
        if !(-options.p_atm..=options.max_gauge_pressure).contains(&gauge_pressure) {
            let (low, high, kind) = if is_gauge {
                (-options.p_atm, options.max_gauge_pressure, "gauge")
            } else {
                (0.0, options.max_gauge_pressure + options.p_atm, "absolute")
            };
            return Err(format!(
                "line {line}: {pressure_name} = {pressure} Pa: must be in [{low}, {high}] Pa {kind} \
                 (from vacuum to {} bar gauge, above what a pneumatic muscle is run at: a wrong unit?)",
                options.max_gauge_pressure / 1e5
            ));
        }
        match parse(line, &options.value_column, cell(value_column))? {
            Some(v) if v < 0.0 => {
                return Err(format!(
                    "line {line}: {} = {v}: must be at least 0 (a muscle only pulls and holds a volume; 0 or empty: not measured)",
                    options.value_column
                ))
            }
            Some(v) if v != 0.0 => points.push(BenchPoint {
                contraction,
                gauge_pressure,
                value: v,
            }),
            _ => skipped += 1,
        }
    }
    Ok(BenchData {
        points,
        skipped_unmeasured: skipped,
        nominal_length: if is_length { nominal.map(|(l0, _)| l0) } else { None },
    })
}

/// The csv crate's error with the line in this module's words (the file's 1-based line number,
/// header and comment lines included) rather than its "record N (line: L, byte: B)".
fn describe_csv_error(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths { pos, expected_len, len } => {
            let line = pos.as_ref().map_or(0, |p| p.line());
            format!("line {line} has {len} cells, the header {expected_len}")
        }
        _ => e.to_string(),
    }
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
