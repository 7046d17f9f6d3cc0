//! A recording of a run: the time, the potentiometer lengths (or the angles), the measured
//! pressures and the commanded mass flows, read from CSV under the FMU's output names.

use super::columns::{ColumnMap, QUANTITIES};
use pneumatic_robot::physics::kinematics::{sensor_length_changes, sensor_lengths_with_jacobian, Rotation};
use pneumatic_robot::physics::params::Geometry;
use std::fmt::Write as _;

/// Shortest run the calibration accepts, s: the slowest plate mode (about 1 Hz with the
/// default muscles) has to show a few periods.
pub const MIN_DURATION: f64 = 2.0;
/// Fewest rows the calibration accepts (the smoothing windows of the equation-error start
/// need several hundred samples to have an interior).
pub const MIN_ROWS: usize = 500;

/// A recorded run, one row per sample; `dx` are the potentiometer length changes from their
/// length at `phi = 0` (the FMU's `dX10_meas`, `dX11_meas`), `p` the absolute pressures
/// (`p_meas[i]`), `mdot` the commanded flows (`mdot[i]`), held from each row to the next, or
/// empty: a recording without flows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    pub time: Vec<f64>,
    pub dx: Vec<[f64; 2]>,
    pub p: Vec<[f64; 3]>,
    pub mdot: Vec<[f64; 3]>,
}

/// The pressure no muscle goes below, Pa: the exhaust is the atmosphere (about 1e5 Pa).
pub const ATMOSPHERE: f64 = 1.0e5;
/// Absolute pressures below this are taken for gauge pressures, Pa: well below the
/// atmosphere, beyond the sensor noise and the exhaust's dip.
pub const GAUGE_LOOKING_BELOW: f64 = 0.8 * ATMOSPHERE;

/// The line of the CSV file that holds row `k` (0-based) of the recording: the file's line
/// numbers, 1-based, the header line 1 (the one convention of the project's messages).
pub fn line_of_row(k: usize) -> usize {
    k + 2
}

/// What [`Recording::from_csv_mapped`] read: where the angles came from, and per quantity
/// the column, its unit and the range of its values (for the report).
#[derive(Clone, Debug, PartialEq)]
pub struct ReadSummary {
    pub source: AngleSource,
    pub lines: Vec<String>,
}

/// Which columns carried the angles: the potentiometers or the angles themselves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleSource {
    Potentiometers,
    Angles,
}

/// The accepted spellings of element `i` (1-based) of array `base`: FMI 2 scalar names
/// `base[i]`, and what CSV writers make of FMI 3 arrays (`base_i`, `base.i`, `base(i)`, `base i`).
fn element_names(base: &str, i: usize) -> Vec<String> {
    vec![
        format!("{base}[{i}]"),
        format!("{base}_{i}"),
        format!("{base}.{i}"),
        format!("{base}({i})"),
        format!("{base} {i}"),
    ]
}

fn find_column(header: &[String], names: &[String]) -> Option<usize> {
    header.iter().position(|h| names.iter().any(|n| h == n))
}

impl Recording {
    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    pub fn duration(&self) -> f64 {
        match (self.time.first(), self.time.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Reads a recording from CSV text under the FMU's names in SI units. `geometry` turns
    /// angle columns (`phi[1]`, `phi[2]`) into potentiometer lengths where the file has no
    /// `dX10_meas`, `dX11_meas`.
    pub fn from_csv(text: &str, geometry: &Geometry) -> Result<(Self, AngleSource), String> {
        Self::from_csv_mapped(text, geometry, &ColumnMap::default(), ATMOSPHERE).map(|(r, s)| (r, s.source))
    }

    /// [`Self::from_csv`] with a log's own column names and units (`map`); gauge pressures
    /// get `atmosphere` added. The summary echoes the mapping and the ranges read.
    pub fn from_csv_mapped(
        text: &str,
        geometry: &Geometry,
        map: &ColumnMap,
        atmosphere: f64,
    ) -> Result<(Self, ReadSummary), String> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(false)
            .from_reader(text.as_bytes());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| format!("cannot read the header line: {e}"))?
            .iter()
            .map(|h| h.trim_start_matches('#').trim().to_string())
            .collect();
        // A mapped quantity is found under its log name only; the others under their own.
        let mut mapping_errors = Vec::new();
        let column_of = |quantity: &str, names: Vec<String>, errors: &mut Vec<String>| -> Option<usize> {
            match map.get(quantity) {
                Some(m) => {
                    let found = header.iter().position(|h| *h == m.column);
                    if found.is_none() {
                        errors.push(format!(
                            "{quantity}={}: the recording has no column \"{}\"",
                            m.column, m.column
                        ));
                    }
                    found
                }
                None => find_column(&header, &names),
            }
        };
        let mut missing = Vec::new();
        let time = column_of(
            "time",
            vec!["time".into(), "Time".into(), "t".into()],
            &mut mapping_errors,
        );
        if time.is_none() {
            missing.push("time".to_string());
        }
        let dx_cols = [
            column_of("dX10_meas", vec!["dX10_meas".into()], &mut mapping_errors),
            column_of("dX11_meas", vec!["dX11_meas".into()], &mut mapping_errors),
        ];
        let phi_cols = [
            column_of("phi[1]", element_names("phi", 1), &mut mapping_errors),
            column_of("phi[2]", element_names("phi", 2), &mut mapping_errors),
        ];
        let source = if dx_cols.iter().all(Option::is_some) {
            AngleSource::Potentiometers
        } else if phi_cols.iter().all(Option::is_some) {
            AngleSource::Angles
        } else {
            missing.push("dX10_meas and dX11_meas (or phi[1] and phi[2])".into());
            AngleSource::Potentiometers
        };
        let p_cols: Vec<Option<usize>> = (1..=3)
            .map(|i| column_of(&format!("p_meas[{i}]"), element_names("p_meas", i), &mut mapping_errors))
            .collect();
        let mdot_cols: Vec<Option<usize>> = (1..=3)
            .map(|i| column_of(&format!("mdot[{i}]"), element_names("mdot", i), &mut mapping_errors))
            .collect();
        if !mapping_errors.is_empty() {
            return Err(format!(
                "--column: {} (columns found: {})",
                mapping_errors.join("; "),
                header.join(", ")
            ));
        }
        for (i, c) in p_cols.iter().enumerate() {
            if c.is_none() {
                missing.push(format!("p_meas[{}]", i + 1));
            }
        }
        // No flow column at all is a recording of a robot whose valves are driven by a voltage
        // (nobody measures the mass flow): the mechanics calibrate from the pressures. Some
        // of them but not all is a mistake.
        let has_flows = mdot_cols.iter().any(Option::is_some);
        if has_flows {
            for (i, c) in mdot_cols.iter().enumerate() {
                if c.is_none() {
                    missing.push(format!("mdot[{}]", i + 1));
                }
            }
        }
        if !missing.is_empty() {
            return Err(format!(
                "the recording has no column {} (columns found: {}; map a log's own names with --column QUANTITY=COLUMN:UNIT)",
                missing.join(", "),
                header.join(", ")
            ));
        }
        // The columns read: quantity, column index.
        let mut used: Vec<(String, usize)> = vec![("time".into(), time.unwrap_or(0))];
        match source {
            AngleSource::Potentiometers => {
                used.push(("dX10_meas".into(), dx_cols[0].unwrap_or(0)));
                used.push(("dX11_meas".into(), dx_cols[1].unwrap_or(0)));
            }
            AngleSource::Angles => {
                used.push(("phi[1]".into(), phi_cols[0].unwrap_or(0)));
                used.push(("phi[2]".into(), phi_cols[1].unwrap_or(0)));
            }
        }
        for (i, c) in p_cols.iter().enumerate() {
            used.push((format!("p_meas[{}]", i + 1), c.unwrap_or(0)));
        }
        if has_flows {
            for (i, c) in mdot_cols.iter().enumerate() {
                used.push((format!("mdot[{}]", i + 1), c.unwrap_or(0)));
            }
        }
        let conversions: Vec<(f64, f64)> = used.iter().map(|(q, _)| map.conversion(q, atmosphere)).collect();
        let mut ranges = vec![(f64::INFINITY, f64::NEG_INFINITY); used.len()];
        let mut rec = Recording::default();
        for (k, row) in reader.records().enumerate() {
            let line = line_of_row(k);
            let row = row.map_err(|e| format!("line {line}: {e}"))?;
            let mut values = [0.0; 11];
            for (slot, (_, c)) in used.iter().enumerate() {
                let name = &header[*c];
                let text = row.get(*c).unwrap_or("");
                let v: f64 = text
                    .parse()
                    .map_err(|_| format!("line {line}: {name} = \"{text}\" is not a number"))?;
                if !v.is_finite() {
                    return Err(format!(
                        "line {line}: {name} is {text} (the recording must be finite everywhere)"
                    ));
                }
                ranges[slot] = (ranges[slot].0.min(v), ranges[slot].1.max(v));
                let (factor, offset) = conversions[slot];
                values[slot] = factor * v + offset;
            }
            let angles = [values[1], values[2]];
            let dx = match source {
                AngleSource::Potentiometers => angles,
                AngleSource::Angles => sensor_length_changes(geometry, angles),
            };
            rec.time.push(values[0]);
            rec.dx.push(dx);
            rec.p.push([values[3], values[4], values[5]]);
            if has_flows {
                rec.mdot.push([values[6], values[7], values[8]]);
            }
        }
        let lines = used
            .iter()
            .zip(&ranges)
            .zip(&conversions)
            .map(|(((quantity, c), (lo, hi)), (factor, offset))| {
                let si = QUANTITIES
                    .iter()
                    .find(|(q, _)| q == quantity)
                    .map_or("", |(_, u)| u[0].name);
                format!(
                    "{quantity} <- column \"{}\" in {}: {lo:.6e} .. {hi:.6e}, read as {:.6e} .. {:.6e} {si}",
                    header[*c],
                    map.unit_name(quantity),
                    factor * lo + offset,
                    factor * hi + offset
                )
            })
            .collect();
        rec.check()?;
        Ok((rec, ReadSummary { source, lines }))
    }

    /// The checks every recording must pass before any fit: increasing time on a uniform grid
    /// (the smoothing filters of the equation-error start assume one), finite values,
    /// positive pressures, and a run long enough to calibrate from.
    pub fn check(&self) -> Result<(), String> {
        let n = self.len();
        if self.dx.len() != n || self.p.len() != n || (self.has_flows() && self.mdot.len() != n) {
            return Err("the recording's columns have different lengths".into());
        }
        for (k, w) in self.time.windows(2).enumerate() {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(format!(
                    "time is not increasing at line {}: {} s after {} s",
                    line_of_row(k + 1),
                    w[1],
                    w[0]
                ));
            }
        }
        for k in 0..n {
            let flows = self.mdot.get(k).map_or(&[][..], |m| &m[..]);
            let values = self.dx[k].iter().chain(&self.p[k]).chain(flows);
            if values.clone().any(|v| !v.is_finite()) || !self.time[k].is_finite() {
                return Err(format!(
                    "line {} (t = {} s) has a value that is not finite",
                    line_of_row(k),
                    self.time[k]
                ));
            }
            if let Some((i, p)) = self.p[k].iter().enumerate().find(|(_, p)| **p < GAUGE_LOOKING_BELOW) {
                return Err(format!(
                    "line {} (t = {} s): p_meas[{}] = {p} Pa is below the atmosphere ({ATMOSPHERE} Pa), which no muscle reaches: gauge pressures? The calibration needs absolute pressures; declare gauge columns (`--column NAME=p_meas[{}]:bar_gauge`, or `--gauge` for every pressure column)",
                    line_of_row(k),
                    self.time[k],
                    i + 1,
                    i + 1
                ));
            }
        }
        if n < MIN_ROWS || self.duration() < MIN_DURATION {
            return Err(format!(
                "the recording is too short: {n} rows over {:.3} s; at least {MIN_ROWS} rows over {MIN_DURATION} s are needed (record 20 s, see `cargo xtask calibrate --experiment`)",
                self.duration()
            ));
        }
        let step = self.duration() / (n - 1) as f64;
        if let Some((k, w)) = self
            .time
            .windows(2)
            .enumerate()
            .find(|(_, w)| ((w[1] - w[0]) - step).abs() > 0.01 * step)
        {
            return Err(format!(
                "the time steps are not uniform: {} s before line {} against the mean {step} s (resample the recording to a fixed interval)",
                w[1] - w[0],
                line_of_row(k + 1)
            ));
        }
        Ok(())
    }

    /// Whether the recording has the commanded flows.
    pub fn has_flows(&self) -> bool {
        !self.mdot.is_empty()
    }

    /// Every `n`-th row from the first: the recording a logger at `n` times the interval
    /// would have written (each row's flow is still the one sample the row holds).
    pub fn every(&self, n: usize) -> Recording {
        let n = n.max(1);
        Recording {
            time: self.time.iter().step_by(n).copied().collect(),
            dx: self.dx.iter().step_by(n).copied().collect(),
            p: self.p.iter().step_by(n).copied().collect(),
            mdot: self.mdot.iter().step_by(n).copied().collect(),
        }
    }

    /// The recording without its flow columns.
    pub fn without_flows(&self) -> Recording {
        Recording {
            mdot: Vec::new(),
            ..self.clone()
        }
    }

    /// The sampling interval, s.
    pub fn step(&self) -> f64 {
        self.duration() / (self.len().max(2) - 1) as f64
    }

    /// The recording as CSV under the FMU's names (what [`Self::from_csv`] reads back).
    pub fn to_csv(&self) -> String {
        let mut out = String::from("time,dX10_meas,dX11_meas,p_meas[1],p_meas[2],p_meas[3]");
        out += if self.has_flows() {
            ",mdot[1],mdot[2],mdot[3]\n"
        } else {
            "\n"
        };
        for k in 0..self.len() {
            let (dx, p) = (self.dx[k], self.p[k]);
            let _ = write!(
                out,
                "{},{:e},{:e},{},{},{}",
                self.time[k], dx[0], dx[1], p[0], p[1], p[2]
            );
            if let Some(m) = self.mdot.get(k) {
                let _ = write!(out, ",{:e},{:e},{:e}", m[0], m[1], m[2]);
            }
            out.push('\n');
        }
        out
    }
}

/// The angles at which the potentiometers show `dx` (Newton's method on the sensor kinematics
/// from `guess`); `None` if it does not converge (lengths no pose produces).
pub fn angles_from_lengths(geometry: &Geometry, dx: [f64; 2], guess: [f64; 2]) -> Option<[f64; 2]> {
    let base = pneumatic_robot::physics::kinematics::sensor_zero_lengths(geometry);
    let mut phi = guess;
    for _ in 0..30 {
        let (lengths, jac) = sensor_lengths_with_jacobian(geometry, &Rotation::new(phi));
        let r = [lengths[0] - base[0] - dx[0], lengths[1] - base[1] - dx[1]];
        let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
        if det.abs() < 1e-12 {
            return None;
        }
        let d0 = (jac[1][1] * r[0] - jac[0][1] * r[1]) / det;
        let d1 = (-jac[1][0] * r[0] + jac[0][0] * r[1]) / det;
        phi = [phi[0] - d0, phi[1] - d1];
        if d0.abs().max(d1.abs()) < 1e-13 {
            return phi.iter().all(|v| v.is_finite()).then_some(phi);
        }
    }
    None
}
