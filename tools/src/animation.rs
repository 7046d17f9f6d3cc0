//! The 3D animation of a recorded run: a result CSV (time, the joint angles, optionally the
//! reference angles and the muscle pressures) turned into one self-contained HTML page.
//!
//! Every point the page draws is computed here by the model's own kinematics
//! ([`pneumatic_robot::physics::kinematics`]): the attachment points `a_i` and `d_i`, the joint
//! centre `o` and the rotation `R = Rx(phi1)·Ry(phi2)` (paper eq. 1), the muscle contractions of
//! eqs. 8–11 and the potentiometer points of eqs. 21–26, with the geometry read from the FMU's
//! `plant.*` parameters. The page's script (`web/src/scene.js`, three.js bundled by esbuild)
//! only places meshes at these points.

use nalgebra::Vector3;
use pneumatic_robot::models::parameters::{Access, PHYSICAL_PARAMETERS};
use pneumatic_robot::physics::kinematics::{Attachments, Rotation};
use pneumatic_robot::physics::PlantParameters;
use std::collections::BTreeMap;
use std::path::Path;

/// The page around the scene data and the script (placeholders `{{…}}`).
const TEMPLATE: &str = include_str!("../../web/animation.html.in");

/// The shortest time between two frames the page keeps, s: 200 frames per second of the run,
/// fine enough for playback at 1/100 of real time with the page's linear interpolation, and
/// it keeps a 5 s run at about 1 MB.
pub const FRAME_INTERVAL: f64 = 5e-3;

/// Drawn radius of an uncontracted muscle, m (the DMSP-10 muscle has a 10 mm inner diameter).
const MUSCLE_RADIUS: f64 = 0.006;

/// Length of the needle drawn along the plate's axis, m.
const PLATE_AXIS_LENGTH: f64 = 0.07;

/// Positions are written to 10 µm, angles to 1e-6 rad, pressures to 1 mbar: far below what a
/// screen shows, and it keeps the page small.
const POSITION_DIGITS: f64 = 1e5;
const ANGLE_DIGITS: f64 = 1e6;
const PRESSURE_DIGITS: f64 = 1e3;

/// A recorded run, as read from a result CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    pub time: Vec<f64>,
    /// `phi[1]`, `phi[2]`, rad.
    pub phi: [Vec<f64>; 2],
    /// `phi_des[1]`, `phi_des[2]` (the closed loop's reference), rad.
    pub phi_des: Option<[Vec<f64>; 2]>,
    /// `p[1]` … `p[3]`, absolute, Pa.
    pub pressure: Option<[Vec<f64>; 3]>,
}

/// The columns of a CSV: one vector per variable element, found by its FMI 2 scalar name
/// (`phi[1]`) or as element `k` of an FMI 3 array column (`phi`, the cell holding the
/// elements separated by spaces, as fmpy's `write_csv` writes arrays).
struct Columns {
    names: Vec<String>,
    rows: Vec<Vec<String>>,
    /// The file's line number of each row, 1-based with the header as line 1, for messages.
    lines: Vec<u64>,
}

/// The 1-based line of `text` (the header being line 1) on which the record at byte `byte`
/// starts. Counted from the byte offset, as the csv crate gives the first record after a
/// blank line the blank line's line number and position (rust-csv issue #208): the line ends
/// at the position are skipped.
fn line_at(text: &str, byte: u64) -> u64 {
    let bytes = text.as_bytes();
    let mut start = (byte as usize).min(bytes.len());
    while start < bytes.len() && matches!(bytes[start], b'\n' | b'\r') {
        start += 1;
    }
    1 + bytes[..start].iter().filter(|&&b| b == b'\n').count() as u64
}

impl Columns {
    fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let names = reader
            .headers()
            .map_err(|e| format!("{}: no header row: {e}", path.display()))?
            .iter()
            .map(|n| n.trim_matches('"').to_string())
            .collect();
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| line_at(&text, p.byte()));
                format!("{}: line {line}: {e}", path.display())
            })?;
            lines.push(record.position().map_or(0, |p| line_at(&text, p.byte())));
            rows.push(record.iter().map(str::to_string).collect());
        }
        Ok(Self { names, rows, lines })
    }

    /// The values of `name[index]` (1-based), or `None` when the CSV has no such column.
    fn element(&self, name: &str, index: usize) -> Result<Option<Vec<f64>>, String> {
        let scalar = format!("{name}[{index}]");
        let (column, part) = if let Some(c) = self.names.iter().position(|n| *n == scalar) {
            (c, None)
        } else if let Some(c) = self.names.iter().position(|n| n == name) {
            (c, Some(index - 1))
        } else {
            return Ok(None);
        };
        let mut out = Vec::with_capacity(self.rows.len());
        for (k, row) in self.rows.iter().enumerate() {
            let cell = row.get(column).map(String::as_str).unwrap_or("");
            let text = match part {
                None => Some(cell),
                Some(p) => cell.split_whitespace().nth(p),
            };
            let value = text.and_then(|t| t.parse::<f64>().ok()).filter(|x| x.is_finite());
            match value {
                Some(x) => out.push(x),
                None => {
                    return Err(format!(
                        "line {}: column {} has no finite number for {scalar}: {cell:?}",
                        self.lines[k], self.names[column]
                    ))
                }
            }
        }
        Ok(Some(out))
    }

    fn time(&self) -> Result<Vec<f64>, String> {
        let column = self
            .names
            .iter()
            .position(|n| n.eq_ignore_ascii_case("time"))
            .ok_or("no time column (a result CSV starts with \"time\")")?;
        self.rows
            .iter()
            .enumerate()
            .map(|(k, row)| {
                row.get(column)
                    .and_then(|t| t.parse::<f64>().ok())
                    .filter(|t| t.is_finite())
                    .ok_or_else(|| format!("line {}: the time is not a finite number", self.lines[k]))
            })
            .collect()
    }

    fn vector<const N: usize>(&self, name: &str) -> Result<Option<[Vec<f64>; N]>, String> {
        let mut parts = Vec::with_capacity(N);
        for i in 1..=N {
            match self.element(name, i)? {
                Some(v) => parts.push(v),
                None if i == 1 => return Ok(None),
                None => return Err(format!("the CSV has {name}[1] but not {name}[{i}]")),
            }
        }
        Ok(parts.try_into().ok())
    }
}

impl Recording {
    /// Reads a result CSV written by fmpy (or any importer) from the plant or closed-loop FMU,
    /// FMI 2 (`phi[1]`) or FMI 3 (`phi` with both elements in one cell).
    pub fn read(path: &Path) -> Result<Self, String> {
        let columns = Columns::read(path)?;
        let line = |k: usize| columns.lines[k];
        let with_path = |e: String| format!("{}: {e}", path.display());
        let time = columns.time().map_err(with_path)?;
        if time.len() < 2 {
            return Err(format!(
                "{}: a run needs at least two rows, it has {}",
                path.display(),
                time.len()
            ));
        }
        if let Some(k) = time.windows(2).position(|w| w[1] < w[0]) {
            return Err(format!(
                "{}: the time decreases at line {}",
                path.display(),
                line(k + 1)
            ));
        }
        let phi = columns.vector::<2>("phi").map_err(with_path)?.ok_or_else(|| {
            format!(
                "{}: no joint angles (columns phi[1], phi[2] or phi): record the outputs of the plant or closed-loop FMU",
                path.display()
            )
        })?;
        Ok(Self {
            time,
            phi,
            phi_des: columns.vector::<2>("phi_des").map_err(with_path)?,
            pressure: columns.vector::<3>("p").map_err(with_path)?,
        })
    }
}

/// One `--set NAME=VALUE` of `animate`: a physical parameter of the plant the run changed.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The FMI 2 scalar name, `plant.r_t`.
    pub name: String,
    pub value: f64,
    /// The argument as given, for messages and the page's footer.
    pub text: String,
}

/// Reads `NAME=VALUE`. NAME must be a physical parameter of the plant as the FMUs name it
/// (`plant.r_t`, `plant.gamma[1]`): the page is drawn from these alone, so any other name
/// would be ignored. VALUE must be a number; for an Integer code, an integer in its declared
/// range. Whether the number is physically possible is [`run_parameters`]' check.
pub fn parse_setting(item: &str) -> Result<Setting, String> {
    let (name, text) = item
        .split_once('=')
        .ok_or_else(|| format!("--set {item:?}: expected NAME=VALUE, e.g. plant.r_t=0.06"))?;
    let name = name.trim();
    let text = text.trim();
    let spec = name
        .strip_prefix("plant.")
        .and_then(|short| PHYSICAL_PARAMETERS.iter().find(|s| s.name == short))
        .ok_or_else(|| {
            let known: Vec<&str> = PHYSICAL_PARAMETERS.iter().map(|s| s.name).collect();
            format!(
                "--set {item}: {name} is not a physical parameter of the plant, and the page is drawn from \
                 these alone; allowed: plant.NAME with NAME one of {}",
                known.join(", ")
            )
        })?;
    let value = match (&spec.access, text) {
        (Access::Boolean(_), "true") => 1.0,
        (Access::Boolean(_), "false") => 0.0,
        _ => text
            .parse::<f64>()
            .map_err(|_| format!("--set {item}: {text:?} is not a number"))?,
    };
    match spec.access {
        Access::Integer { range: (lo, hi), .. }
            if !(value.fract() == 0.0 && (lo as f64..=hi as f64).contains(&value)) =>
        {
            return Err(format!(
                "--set {item}: {name} = {text} is not an integer in [{lo}, {hi}]"
            ));
        }
        Access::Boolean(_) if value != 0.0 && value != 1.0 => {
            return Err(format!(
                "--set {item}: {name} = {text} is not a Boolean (true, false, 1 or 0)"
            ));
        }
        _ => {}
    }
    Ok(Setting {
        name: name.to_string(),
        value,
        text: format!("{name}={text}"),
    })
}

/// The physical parameters of a run: `start` (an FMU's start values by FMI 2 scalar name;
/// empty for the model's defaults) with `settings` applied over them in order. Each step is
/// checked by the model's own parameter check ([`PlantParameters::validate`], which the FMUs
/// run at initialisation), so a value the FMU would refuse (`plant.r_t = -1`, NaN) is refused
/// here, naming the `--set` that brought it.
pub fn run_parameters(start: &BTreeMap<String, f64>, settings: &[Setting]) -> Result<PlantParameters, String> {
    plant_parameters(start)
        .validate()
        .map_err(|e| format!("the start values are refused by the model: {e}"))?;
    let mut values = start.clone();
    for setting in settings {
        values.insert(setting.name.clone(), setting.value);
        plant_parameters(&values)
            .validate()
            .map_err(|e| format!("--set {} is refused by the model's parameter check: {e}", setting.text))?;
    }
    Ok(plant_parameters(&values))
}

/// The page footer's account of its geometry: "the model's defaults" (or the FMU's start
/// values) and, when the run changed any, the `--set` values over them.
pub fn geometry_source(fmu: Option<&str>, settings: &[Setting]) -> String {
    let base = match fmu {
        Some(name) => format!("the start values of {name}"),
        None => "the model's defaults".to_string(),
    };
    if settings.is_empty() {
        return format!("geometry: {base}");
    }
    let changed: Vec<&str> = settings.iter().map(|s| s.text.as_str()).collect();
    format!("geometry: --set {} over {base}", changed.join(", "))
}

/// The physical parameters with the given `plant.*` values (FMI 2 scalar names, such as
/// `plant.gamma[1]`) applied over the model's defaults, which are the FMUs' start values.
/// Names of other variables are ignored.
pub fn plant_parameters(values: &BTreeMap<String, f64>) -> PlantParameters {
    let mut params = PlantParameters::default();
    for spec in PHYSICAL_PARAMETERS {
        let Some(&value) = values.get(&format!("plant.{}", spec.name)) else {
            continue;
        };
        match &spec.access {
            Access::Real(field) => *field(&mut params) = value,
            Access::Integer { set, .. } => set(&mut params, value as i32),
            Access::Boolean(field) => *field(&mut params) = value != 0.0,
        }
    }
    params
}

/// The page's data: the fixed points and, per frame, every moving point, in the base frame
/// (system 1), m. Field names are the script's.
#[derive(serde::Serialize, Debug, Clone, PartialEq)]
pub struct Scene {
    pub t: Vec<f64>,
    /// Muscle base points `a_i`, 3 × 3.
    pub base: Vec<f64>,
    pub joint_centre: [f64; 3],
    pub base_radius: f64,
    pub muscle_radius: f64,
    /// Potentiometer base points `b_j`, 2 × 3.
    pub sensor_base: Vec<f64>,
    /// Per frame, the top attachment points `o + R d_i`, 3 × 3.
    pub top: Vec<f64>,
    /// Per frame, the top points at the reference angles, 3 × 3.
    pub ref_top: Option<Vec<f64>>,
    /// Per frame, the potentiometer top points `o + R t_j`, 2 × 3.
    pub sensor_top: Vec<f64>,
    /// Per frame, the tip of the plate's axis `o + R (0, 0, PLATE_AXIS_LENGTH)`: a needle
    /// that shows the tilt.
    pub axis_tip: Vec<f64>,
    /// Per frame, the muscles' relative contraction `dl_i / L0` (eqs. 8–11).
    pub contraction: Vec<f64>,
    pub phi: Vec<f64>,
    pub phi_des: Option<Vec<f64>>,
    /// Per frame, gauge pressures `p_i − p_atm`, bar.
    pub pressure_bar: Option<Vec<f64>>,
    /// The colour scale of the muscles, gauge bar: the run's lowest and highest pressure,
    /// rounded out to [`PRESSURE_SCALE_STEP`] and within 0 … `p_max − p_atm` (the supply), so
    /// that the colours tell the muscles apart in a run that stays within a few bar.
    pub pressure_range_bar: [f64; 2],
}

fn rounded(x: f64, digits: f64) -> f64 {
    (x * digits).round() / digits
}

fn push_point(out: &mut Vec<f64>, p: &Vector3<f64>) {
    out.extend(p.iter().map(|&x| rounded(x, POSITION_DIGITS)));
}

/// The rows of `time` the page keeps: the first, then each one at least [`FRAME_INTERVAL`]
/// after the last kept, and the last.
pub fn frame_rows(time: &[f64]) -> Vec<usize> {
    let mut rows = Vec::new();
    let mut next = f64::NEG_INFINITY;
    for (k, &t) in time.iter().enumerate() {
        if t >= next - 1e-9 * FRAME_INTERVAL {
            rows.push(k);
            next = t + FRAME_INTERVAL;
        }
    }
    if rows.last() != Some(&(time.len() - 1)) && !time.is_empty() {
        rows.push(time.len() - 1);
    }
    rows
}

/// The top attachment points at the angles `phi`: `o + R(phi) d_i`.
fn top_points(at: &Attachments, phi: [f64; 2]) -> [Vector3<f64>; 3] {
    let rot = Rotation::new(phi);
    at.top.map(|d| at.joint_centre + rot.rotate(&d))
}

/// The scene of a recording with the physical parameters `params`.
pub fn scene(rec: &Recording, params: &PlantParameters) -> Scene {
    let g = &params.geometry;
    let at = Attachments::new(g);
    let rows = frame_rows(&rec.time);
    let mut s = Scene {
        t: rows.iter().map(|&k| rec.time[k]).collect(),
        base: Vec::new(),
        joint_centre: at.joint_centre.into(),
        base_radius: 1.5 * g.r_base.max(g.r_top),
        muscle_radius: MUSCLE_RADIUS,
        sensor_base: g.sensor_base.iter().flatten().copied().collect(),
        top: Vec::with_capacity(9 * rows.len()),
        ref_top: rec.phi_des.as_ref().map(|_| Vec::with_capacity(9 * rows.len())),
        sensor_top: Vec::with_capacity(6 * rows.len()),
        axis_tip: Vec::with_capacity(3 * rows.len()),
        contraction: Vec::with_capacity(3 * rows.len()),
        phi: Vec::with_capacity(2 * rows.len()),
        phi_des: rec.phi_des.as_ref().map(|_| Vec::with_capacity(2 * rows.len())),
        pressure_bar: rec.pressure.as_ref().map(|_| Vec::with_capacity(3 * rows.len())),
        pressure_range_bar: [0.0, (params.valve.p_max - params.force.p_atm) / 1e5],
    };
    for p in &at.base {
        push_point(&mut s.base, p);
    }
    for &k in &rows {
        let phi = [rec.phi[0][k], rec.phi[1][k]];
        let rot = Rotation::new(phi);
        for p in top_points(&at, phi) {
            push_point(&mut s.top, &p);
        }
        for t in &g.sensor_top {
            push_point(&mut s.sensor_top, &(at.joint_centre + rot.rotate(&Vector3::from(*t))));
        }
        push_point(
            &mut s.axis_tip,
            &(at.joint_centre + rot.rotate(&Vector3::new(0.0, 0.0, PLATE_AXIS_LENGTH))),
        );
        let muscles = at.muscles(&rot);
        s.contraction.extend(
            muscles
                .contraction
                .map(|dl| rounded(dl / g.nominal_length, ANGLE_DIGITS)),
        );
        s.phi.extend(phi.map(|x| rounded(x, ANGLE_DIGITS)));
        if let (Some(des), Some(out), Some(ref_top)) = (&rec.phi_des, &mut s.phi_des, &mut s.ref_top) {
            let phi_des = [des[0][k], des[1][k]];
            out.extend(phi_des.map(|x| rounded(x, ANGLE_DIGITS)));
            for p in top_points(&at, phi_des) {
                push_point(ref_top, &p);
            }
        }
        if let (Some(p), Some(out)) = (&rec.pressure, &mut s.pressure_bar) {
            out.extend((0..3).map(|i| rounded((p[i][k] - params.force.p_atm) / 1e5, PRESSURE_DIGITS)));
        }
    }
    if let Some(p) = &s.pressure_bar {
        s.pressure_range_bar = colour_range(p, s.pressure_range_bar[1]);
    }
    s
}

/// Step the colour scale's ends are rounded to, bar.
pub const PRESSURE_SCALE_STEP: f64 = 0.5;

/// The colour scale for gauge pressures `p`: their range rounded out to
/// [`PRESSURE_SCALE_STEP`], within 0 … `supply`, at least one step wide.
fn colour_range(p: &[f64], supply: f64) -> [f64; 2] {
    let lo = p.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = p.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return [0.0, supply];
    }
    let step = PRESSURE_SCALE_STEP;
    let lo = ((lo / step).floor() * step).clamp(0.0, supply);
    let hi = ((hi / step).ceil() * step).clamp(0.0, supply).max(lo + step);
    [lo, hi]
}

fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The self-contained page: the scene as JSON and `script` (the bundled `web/src/scene.js`)
/// inline, so that it opens from disk with no network.
pub fn html(scene: &Scene, title: &str, source: &str, script: &str) -> Result<String, String> {
    let json = serde_json::to_string(scene).map_err(|e| format!("cannot write the scene data: {e}"))?;
    // Inside <script> only "</script" ends the element; JSON numbers and the names above never
    // hold it, and the bundled script's strings are escaped the same way.
    let json = json.replace("</", "<\\/");
    let script = script.replace("</script", "<\\/script");
    Ok(TEMPLATE
        .replace("{{title}}", &html_escape(title))
        .replace("{{source}}", &html_escape(source))
        .replace("{{pressure_low}}", &format!("{:.1}", scene.pressure_range_bar[0]))
        .replace("{{pressure_high}}", &format!("{:.1}", scene.pressure_range_bar[1]))
        .replace("{{scene_data}}", &json)
        .replace("{{script}}", &script))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    fn write_csv(text: &str) -> tempfile_path::TempCsv {
        tempfile_path::TempCsv::new(text)
    }

    /// A CSV in a file of its own, removed on drop.
    mod tempfile_path {
        pub struct TempCsv(pub std::path::PathBuf);
        impl TempCsv {
            pub fn new(text: &str) -> Self {
                use std::sync::atomic::{AtomicUsize, Ordering};
                static COUNT: AtomicUsize = AtomicUsize::new(0);
                let path = std::env::temp_dir().join(format!(
                    "animation_test_{}_{}.csv",
                    std::process::id(),
                    COUNT.fetch_add(1, Ordering::Relaxed)
                ));
                std::fs::write(&path, text).unwrap();
                Self(path)
            }
        }
        impl Drop for TempCsv {
            fn drop(&mut self) {
                let _ = std::fs::remove_file(&self.0);
            }
        }
    }

    #[test]
    fn reads_fmi2_names_and_fmi3_array_cells_alike() {
        let fmi2 = write_csv("\"time\",\"phi[1]\",\"phi[2]\",\"p[1]\",\"p[2]\",\"p[3]\"\n0,0.1,-0.2,2e5,3e5,4e5\n0.5,0.15,-0.25,2.5e5,3e5,4e5\n");
        let fmi3 = write_csv("\"time\",\"phi\",\"p\"\n0,0.1 -0.2,2e5 3e5 4e5\n0.5,0.15 -0.25,2.5e5 3e5 4e5\n");
        let a = Recording::read(&fmi2.0).unwrap();
        let b = Recording::read(&fmi3.0).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.phi[1], vec![-0.2, -0.25]);
        assert_eq!(a.pressure.as_ref().unwrap()[0], vec![2e5, 2.5e5]);
        assert!(a.phi_des.is_none());
    }

    #[test]
    fn bad_csv_gets_a_message_naming_the_problem() {
        let no_phi = write_csv("time,F[1]\n0,1\n1,2\n");
        let e = Recording::read(&no_phi.0).unwrap_err();
        assert!(e.contains("no joint angles"), "{e}");
        let half = write_csv("time,phi[1]\n0,1\n1,2\n");
        assert!(Recording::read(&half.0).unwrap_err().contains("phi[2]"));
        let text = write_csv("time,phi[1],phi[2]\n0,0,0\n1,x,0\n");
        // Messages give the file's line number, the header being line 1.
        let e = Recording::read(&text.0).unwrap_err();
        assert!(e.contains("line 3:"), "{e}");
        let backwards = write_csv("time,phi[1],phi[2]\n1,0,0\n2,0,0\n0,0,0\n");
        let e = Recording::read(&backwards.0).unwrap_err();
        assert!(e.contains("decreases at line 4"), "{e}");
        let bad_time = write_csv("time,phi[1],phi[2]\n0,0,0\n1,0,0\nnan,0,0\n");
        let e = Recording::read(&bad_time.0).unwrap_err();
        assert!(e.contains("line 4:") && e.contains("time"), "{e}");
        let gap = write_csv("time,phi[1],phi[2]\n0,0,0\n\n1,x,0\n");
        let e = Recording::read(&gap.0).unwrap_err();
        assert!(e.contains("line 4:"), "a blank line counts: {e}");
        let crlf = write_csv("time,phi[1],phi[2]\r\n0,0,0\r\n\r\n\r\n1,0,0\r\n2,y,0\r\n");
        let e = Recording::read(&crlf.0).unwrap_err();
        assert!(e.contains("line 6:"), "blank CRLF lines count: {e}");
        let ragged = write_csv("time,phi[1],phi[2]\n0,0,0\n1,0\n");
        let e = Recording::read(&ragged.0).unwrap_err();
        assert!(e.contains("line 3:"), "{e}");
        assert!(Recording::read(Path::new("/nonexistent/x.csv")).is_err());
    }

    fn refusal(items: &[&str]) -> String {
        let settings: Result<Vec<Setting>, String> = items.iter().map(|i| parse_setting(i)).collect();
        match settings {
            Err(e) => e,
            Ok(settings) => run_parameters(&BTreeMap::new(), &settings).unwrap_err(),
        }
    }

    #[test]
    fn settings_outside_the_plants_parameters_or_their_range_are_refused_by_name() {
        let e = refusal(&["plant.bogus=1"]);
        assert!(
            e.contains("--set plant.bogus=1") && e.contains("not a physical parameter"),
            "{e}"
        );
        // The message lists what is allowed.
        assert!(
            e.contains("r_t") && e.contains("gamma[1]") && e.contains("stop.d"),
            "{e}"
        );
        assert!(refusal(&["ctrl.Ts=1e-3"]).contains("ctrl.Ts is not a physical parameter"));
        assert!(refusal(&["plant.r_t"]).contains("expected NAME=VALUE"));
        assert!(refusal(&["plant.r_t=abc"]).contains("\"abc\" is not a number"));
        // Values the model's own check refuses: the argument, the value and the range.
        let e = refusal(&["plant.r_t=-1"]);
        assert!(
            e.contains("--set plant.r_t=-1") && e.contains("r_t = -1 must be positive"),
            "{e}"
        );
        let e = refusal(&["plant.r_t=nan"]);
        assert!(
            e.contains("--set plant.r_t=nan") && e.contains("r_t = NaN must be positive"),
            "{e}"
        );
        let e = refusal(&["plant.kappa0=1.5"]);
        assert!(e.contains("kappa0 = 1.5 must lie in [0, 1)"), "{e}");
        // The refusal names the setting that made the set inconsistent.
        let e = refusal(&["plant.p_max=7e5", "plant.p_min=8e5"]);
        assert!(
            e.starts_with("--set plant.p_min=8e5") && e.contains("must exceed p_min"),
            "{e}"
        );
        let e = refusal(&["plant.valve.model=2"]);
        assert!(e.contains("plant.valve.model = 2 is not an integer in [0, 1]"), "{e}");
        assert!(refusal(&["plant.valve.model=0.5"]).contains("not an integer"));
    }

    #[test]
    fn accepted_settings_reach_the_parameters_and_the_footer() {
        let settings = vec![
            parse_setting("plant.r_t = 0.06").unwrap(),
            parse_setting("plant.gamma[2]=3").unwrap(),
            parse_setting("plant.valve.model=1").unwrap(),
        ];
        let params = run_parameters(&BTreeMap::new(), &settings).unwrap();
        assert_eq!(params.geometry.r_top, 0.06);
        assert_eq!(params.geometry.gamma[1], 3.0);
        assert_eq!(
            params.valve.model,
            pneumatic_robot::physics::params::ValveModel::Iso6358
        );
        assert_eq!(
            geometry_source(None, &settings),
            "geometry: --set plant.r_t=0.06, plant.gamma[2]=3, plant.valve.model=1 over the model's defaults"
        );
        assert_eq!(geometry_source(None, &[]), "geometry: the model's defaults");
        assert_eq!(
            geometry_source(Some("X.fmu"), &settings[..1]),
            "geometry: --set plant.r_t=0.06 over the start values of X.fmu"
        );
        // An FMU's start values that the model refuses are named as such.
        let mut start = BTreeMap::new();
        start.insert("plant.L0".to_string(), 0.0);
        let e = run_parameters(&start, &[]).unwrap_err();
        assert!(
            e.contains("start values") && e.contains("L0 = 0 must be positive"),
            "{e}"
        );
    }

    #[test]
    fn frames_are_kept_at_the_frame_interval_with_the_last_row() {
        let time: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
        let rows = frame_rows(&time);
        assert_eq!(rows.len(), 201);
        assert!(rows.windows(2).all(|w| w[1] - w[0] == 5));
        let coarse: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        assert_eq!(frame_rows(&coarse).len(), 11);
        assert_eq!(*frame_rows(&[0.0, 0.001, 0.0021]).last().unwrap(), 2);
    }

    /// The plate points against an independent construction: `Rx(phi1) Ry(phi2)` as matrices,
    /// the attachment circle and the joint height `h = L0 (1 − kappa0) + l_c` of the geometry.
    #[test]
    fn plate_points_are_the_rotated_attachment_circle_about_the_joint_centre() {
        let mut values = BTreeMap::new();
        values.insert("plant.r_t".to_string(), 0.06);
        values.insert("plant.L0".to_string(), 0.3);
        values.insert("plant.gamma[1]".to_string(), 0.5);
        values.insert("plant.p_atm".to_string(), 101_325.0);
        let params = plant_parameters(&values);
        let phi = [0.21, -0.13];
        let rec = Recording {
            time: vec![0.0, 1.0],
            phi: [vec![0.0, phi[0]], vec![0.0, phi[1]]],
            phi_des: Some([vec![0.0, 0.0], vec![0.0, 0.0]]),
            pressure: Some([vec![1e5, 7e5], vec![1e5, 1e5], vec![4e5, 1e5]]),
        };
        let s = scene(&rec, &params);
        let (s1, c1) = phi[0].sin_cos();
        let (s2, c2) = phi[1].sin_cos();
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, c1, -s1, 0.0, s1, c1);
        let ry = Matrix3::new(c2, 0.0, s2, 0.0, 1.0, 0.0, -s2, 0.0, c2);
        let h = 0.3 * (1.0 - 0.07) + 0.04;
        let gammas = [0.5, 210f64.to_radians(), 330f64.to_radians()];
        for (i, gamma) in gammas.iter().enumerate() {
            let d = Vector3::new(0.06 * gamma.cos(), 0.06 * gamma.sin(), 0.0);
            let expected = Vector3::new(0.0, 0.0, h) + rx * ry * d;
            let got = Vector3::from_column_slice(&s.top[9 + 3 * i..9 + 3 * i + 3]);
            assert!((got - expected).norm() <= 1e-5, "muscle {}: {got} vs {expected}", i + 1);
            // The reference pose (0, 0) is the circle itself at height h.
            let reference = Vector3::from_column_slice(&s.ref_top.as_ref().unwrap()[9 + 3 * i..9 + 3 * i + 3]);
            assert!((reference - (Vector3::new(0.0, 0.0, h) + d)).norm() <= 1e-5);
        }
        // At phi = 0 each muscle spans the radial offset r_t − r_b = 1 cm and the height h:
        // contraction (L0 − (l − l_c)) / L0 with l = √(0.01² + h²).
        let kappa = (0.3 - ((0.01f64).hypot(h) - 0.04)) / 0.3;
        assert!(
            s.contraction[..3].iter().all(|&k| (k - kappa).abs() < 1e-6),
            "{:?}",
            s.contraction
        );
        // Gauge pressure in bar against the p_atm given.
        let p = s.pressure_bar.as_ref().unwrap();
        assert!((p[3] - (7e5 - 101_325.0) / 1e5).abs() < 1e-3, "{p:?}");
        assert_eq!(s.joint_centre, [0.0, 0.0, h]);
        // The needle is the rotated z axis: R e_z = (sin phi2, −sin phi1 cos phi2, cos phi1 cos phi2).
        let tip = Vector3::from_column_slice(&s.axis_tip[3..6]);
        let axis = Vector3::new(s2, -s1 * c2, c1 * c2);
        assert!(
            (tip - (Vector3::new(0.0, 0.0, h) + 0.07 * axis)).norm() <= 1e-5,
            "{tip}"
        );
        // Gauge pressures 0 … 5.99 bar: the colour scale 0 … 6 bar.
        assert_eq!(s.pressure_range_bar, [0.0, 6.0]);
    }

    #[test]
    fn colour_scale_is_the_runs_pressure_range_rounded_out_within_the_supply() {
        assert_eq!(colour_range(&[2.61, 4.09, 3.4], 7.0), [2.5, 4.5]);
        assert_eq!(colour_range(&[-0.2, 7.3], 7.0), [0.0, 7.0]);
        assert_eq!(colour_range(&[3.0, 3.0], 7.0), [3.0, 3.5]);
        assert_eq!(colour_range(&[], 7.0), [0.0, 7.0]);
    }

    #[test]
    fn page_holds_the_data_and_script_inline_and_escapes_the_title() {
        let rec = Recording {
            time: vec![0.0, 0.1],
            phi: [vec![0.0, 0.1], vec![0.0, 0.0]],
            phi_des: None,
            pressure: None,
        };
        let s = scene(&rec, &PlantParameters::default());
        let page = html(&s, "S1 <run>", "from x.csv", "console.log('</script>')").unwrap();
        assert!(page.contains("S1 &lt;run&gt;"));
        assert_eq!(page.matches("</script>").count(), 2, "only the two script elements end");
        assert!(page.contains("\"ref_top\":null"));
        assert!(!page.contains("{{"), "a placeholder was left");
    }
}
