//! What a calibration writes: the FMU start values of the calibrated parameters for the plant
//! and the controller's model, the text report, and the CSVs of the plots (recording against
//! simulation before and after).

use super::output_error::{poor_fits, Calibration, Drive, Simulated, POOR_FIT_ADVICE};
use super::recording::Recording;
use super::Parameter;
use std::fmt::Write as _;

/// The key of start_values.json that marks a poor fit accepted with --accept-poor-fit.
pub const POOR_FIT_KEY: &str = "calibration.poor_fit";

/// "undetermined" for a standard error or correlation the recording does not determine.
fn or_undetermined(value: f64, format: impl Fn(f64) -> String) -> String {
    if value.is_finite() {
        format(value)
    } else {
        "undetermined".into()
    }
}

/// Start values for the plant FMU (`plant.*`) and the controller's model (`ctrl.model.*`) of
/// every calibrated parameter; friction only for the plant (the controller estimates the
/// friction torque with its Kalman filter, paper eqs. 40–42, and has no friction law).
pub fn start_values(cal: &Calibration) -> serde_json::Value {
    let mut map = serde_json::Map::new();
    let poor = poor_fits(cal);
    if !poor.is_empty() {
        // Written only with --accept-poor-fit: the file says so itself (an FMU refuses the
        // key, so the values are not used by mistake; remove it to use them).
        map.insert(POOR_FIT_KEY.into(), serde_json::json!(poor.join("; ")));
    }
    for e in cal.estimates.iter().filter(|e| e.withheld.is_none()) {
        let (names, in_controller) = e.parameter.fmu_names();
        for name in names {
            let value = if e.parameter == Parameter::GravityMoment {
                cal.calibrated.body.com_height
            } else {
                e.value
            };
            map.insert(format!("plant.{name}"), serde_json::json!(value));
            if in_controller {
                map.insert(format!("ctrl.model.{name}"), serde_json::json!(value));
            }
        }
    }
    serde_json::Value::Object(map)
}

/// Whether every signal of the calibrated simulation is within the poor-fit limits.
pub fn poor_fit_free(cal: &Calibration) -> bool {
    poor_fits(cal).is_empty()
}

/// The calibration as text: parameters with standard errors, warnings, fit per signal.
pub fn text(cal: &Calibration) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "simulation: {}", cal.drive_reason);
    let _ = writeln!(
        out,
        "groups fitted: {}",
        cal.groups.iter().map(|g| g.name()).collect::<Vec<_>>().join(", ")
    );
    for (g, reason) in &cal.skipped {
        let _ = writeln!(out, "group {} left at its start values: {reason}", g.name());
    }
    let _ = writeln!(
        out,
        "\n| parameter | unit | start | equation error | calibrated | std. error | change |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    for e in &cal.estimates {
        let ee = e.equation_error.map_or("-".to_string(), |v| format!("{v:.5e}"));
        let se = e.determined_std_error().map_or("undetermined".to_string(), |se| {
            format!("{se:.2e} ({:.2} %)", 100.0 * se / e.value.abs())
        });
        let calibrated = if e.from_pressure_equation {
            format!("{:.5e} (pressure equation)", e.value)
        } else {
            format!("{:.5e}", e.value)
        };
        let _ = writeln!(
            out,
            "| {} | {} | {:.5e} | {ee} | {calibrated} | {se} | {:+.1} % |",
            e.parameter.name(),
            e.parameter.unit(),
            e.start,
            100.0 * (e.value / e.start - 1.0)
        );
    }
    let _ = writeln!(
        out,
        "\ninitial pressures {}: {:.0} Pa, {:.0} Pa, {:.0} Pa",
        match cal.drive {
            Drive::Flows => "fitted",
            Drive::Pressures => "(recorded, the input)",
        },
        cal.initial_pressures[0],
        cal.initial_pressures[1],
        cal.initial_pressures[2]
    );
    if cal.estimates.len() > 1 {
        let _ = writeln!(out, "\ncorrelations:");
        let _ = write!(out, "{:>16}", "");
        for e in &cal.estimates {
            let _ = write!(out, "{:>16}", e.parameter.name());
        }
        let _ = writeln!(out);
        for (a, e) in cal.estimates.iter().enumerate() {
            let _ = write!(out, "{:>16}", e.parameter.name());
            for b in 0..cal.estimates.len() {
                let _ = write!(
                    out,
                    "{:>16}",
                    or_undetermined(cal.correlations[a][b], |c| format!("{c:.3}"))
                );
            }
            let _ = writeln!(out);
        }
    }
    for e in cal.estimates.iter().filter(|e| e.withheld.is_some()) {
        let _ = writeln!(
            out,
            "not written: {}: {}",
            e.parameter.name(),
            e.withheld.as_deref().unwrap_or("")
        );
    }
    for w in &cal.warnings {
        let _ = writeln!(out, "warning: {w}");
    }
    let _ = writeln!(
        out,
        "\n| signal | RMS residual, start values | RMS residual, calibrated | noise level (from the recording) | calibrated / noise |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    for f in &cal.fits {
        let _ = writeln!(
            out,
            "| {} | {:.3e} {} | {:.3e} {} | {:.3e} {} | {:.3} |",
            f.name,
            f.rms_start,
            f.unit,
            f.rms_calibrated,
            f.unit,
            f.noise,
            f.unit,
            f.ratio()
        );
    }
    if cal.drive == Drive::Pressures {
        let _ = writeln!(out, "| p_meas[1..3] | the input of the simulation | | | |");
    }
    let poor = poor_fits(cal);
    if poor.is_empty() {
        let _ = writeln!(out, "\nfit: every signal within the noise level's limit.");
    } else {
        let _ = writeln!(out, "\nPOOR FIT:");
        for p in &poor {
            let _ = writeln!(out, "  {p}");
        }
        let _ = writeln!(out, "{POOR_FIT_ADVICE}");
    }
    let _ = writeln!(
        out,
        "\n{} iterations, {} simulations, {:.1} s",
        cal.iterations, cal.simulations, cal.seconds
    );
    out
}

/// Recording against simulation, one row per recorded sample from the first simulated one.
pub fn traces_csv(rec: &Recording, before: &Simulated, after: &Simulated) -> String {
    let mut out = String::from("time");
    for s in ["dX10", "dX11", "p1", "p2", "p3"] {
        let _ = write!(out, ",{s}_recorded,{s}_start,{s}_calibrated");
    }
    out.push('\n');
    for k in 0..after.dx.len() {
        let row = after.first_row + k;
        let _ = write!(out, "{}", rec.time[row]);
        for j in 0..2 {
            let _ = write!(out, ",{:e},{:e},{:e}", rec.dx[row][j], before.dx[k][j], after.dx[k][j]);
        }
        for i in 0..3 {
            // Pressures that were the input have no simulated trace (NaN: no line drawn).
            let simulated = |s: &Simulated| s.p.get(k).map_or("nan".to_string(), |p| p[i].to_string());
            let _ = write!(out, ",{},{},{}", rec.p[row][i], simulated(before), simulated(after));
        }
        out.push('\n');
    }
    out
}

/// The parameters as CSV (name, unit, start, equation error, calibrated, standard error).
pub fn parameters_csv(cal: &Calibration) -> String {
    let mut out = String::from("parameter,unit,start,equation_error,calibrated,std_error\n");
    for e in &cal.estimates {
        let _ = writeln!(
            out,
            "{},{},{:e},{},{:e},{}",
            e.parameter.name(),
            e.parameter.unit(),
            e.start,
            e.equation_error.map_or(String::new(), |v| format!("{v:e}")),
            e.value,
            e.determined_std_error()
                .map_or("undetermined".to_string(), |v| format!("{v:e}"))
        );
    }
    out
}

/// Applies FMU start values (`plant.*` keys, as `cargo xtask identify` and `cargo xtask
/// calibrate` write them) to the start parameters and the recording's sensor settings; other
/// keys (`ctrl.*`) are ignored. Unknown `plant.` names and non-numbers are errors.
pub fn apply_start_values(
    json: &serde_json::Value,
    params: &mut pneumatic_robot::physics::PlantParameters,
    sensors: &mut pneumatic_robot::physics::sensors::SensorParameters,
) -> Result<usize, String> {
    use pneumatic_robot::models::parameters::{Access, PHYSICAL_PARAMETERS};
    let map = json
        .as_object()
        .ok_or("the start values must be a JSON object of \"plant.NAME\": value")?;
    let mut applied = 0;
    for (key, value) in map {
        let Some(name) = key.strip_prefix("plant.") else {
            continue;
        };
        let number = value
            .as_f64()
            .or_else(|| value.as_bool().map(|b| if b { 1.0 } else { 0.0 }))
            .ok_or_else(|| format!("{key} = {value} is not a number"))?;
        let sensor: Option<&mut f64> = match name {
            "sensor.Ts" => Some(&mut sensors.sample_period),
            "sensor.delay" => Some(&mut sensors.delay),
            "noise.sigma_X" => Some(&mut sensors.sigma_x),
            "noise.sigma_p" => Some(&mut sensors.sigma_p),
            _ => None,
        };
        if let Some(field) = sensor {
            *field = number;
            applied += 1;
            continue;
        }
        let spec = PHYSICAL_PARAMETERS
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| format!("{key} is not a physical parameter of the plant FMU"))?;
        match &spec.access {
            Access::Real(field) => *field(params) = number,
            Access::Integer { set, .. } => set(params, number as i32),
            Access::Boolean(field) => *field(params) = number != 0.0,
        }
        applied += 1;
    }
    params.validate().map_err(|e| format!("the start values: {e}"))?;
    sensors.validate().map_err(|e| format!("the start values: {e}"))?;
    Ok(applied)
}
