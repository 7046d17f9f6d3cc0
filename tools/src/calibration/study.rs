//! The recovery and controller tables of docs/calibration.md (`cargo xtask calibrate --study`):
//! recordings made with the project's plant, parameters moved from the defaults, calibrated
//! from the defaults; and the controller's S1 metrics with its model at the defaults and at
//! the calibration of a recording of the moved plant.

use super::columns::ColumnMap;
use super::experiment::{closed_loop_recording, excitation_trajectory, open_loop_recording, FlowExcitation};
use super::output_error::{calibrate, Calibration, CalibrationOptions, Drive, POOR_FIT_RATIO};
use super::recording::Recording;
use super::{Group, Parameter};
use crate::tuning::{run_case, Case, Metrics, Scenario};
use pneumatic_robot::control::controller::ControllerSettings;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use std::fmt::Write as _;

/// The recovery tolerances: inertia 2 %, `m·d_c` 5 %, viscous friction 5 %, Coulomb friction
/// 10 %, `bV0` 2 %; the others are reported without one.
pub fn tolerance(p: Parameter) -> Option<f64> {
    match p {
        Parameter::I1 | Parameter::I2 => Some(0.02),
        Parameter::GravityMoment => Some(0.05),
        Parameter::Viscous => Some(0.05),
        Parameter::Coulomb => Some(0.10),
        Parameter::VolumeB0 => Some(0.02),
        _ => None,
    }
}

/// The re-simulated potentiometer lengths must match the recording within this many times
/// the sensor noise (RMS).
pub const LENGTH_RESIDUAL_LIMIT: f64 = 1.2;

/// Length of the study's recordings, s.
pub const STUDY_DURATION: f64 = 20.0;
/// Row interval of the open-loop recordings (the plant FMU's communication step), s.
pub const OPEN_LOOP_STEP: f64 = 1e-3;

/// How a study plant's run reaches the calibration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Logged {
    /// As recorded: open loop at 1 ms, closed loop at every controller sample (0.1 ms).
    AsRecorded,
    /// Every n-th row: a logger slower than the controller (one flow sample of n per row).
    EveryNth(usize),
    /// Positions and pressures only, no flows.
    WithoutFlows,
    /// A lab's log: its own column names, time in ms, lengths in mm, pressures in bar, read
    /// back through the column mapping of `--column` and `--time`.
    LabLog,
}

/// The mapping of [`lab_log`]'s columns, as `--column` and `--time` arguments.
pub const LAB_LOG_MAPPING: [&str; 9] = [
    "dX10_meas=pot_x:mm",
    "dX11_meas=pot_y:mm",
    "p_meas[1]=P1:bar",
    "p_meas[2]=P2:bar",
    "p_meas[3]=P3:bar",
    "mdot[1]=Q1:g/s",
    "mdot[2]=Q2:g/s",
    "mdot[3]=Q3:g/s",
    "t:ms",
];

/// `rec` as a lab logs it (see [`Logged::LabLog`]).
pub fn lab_log(rec: &Recording) -> String {
    let mut out = String::from("t,pot_x,pot_y,P1,P2,P3,Q1,Q2,Q3\n");
    for k in 0..rec.len() {
        let (dx, p, m) = (rec.dx[k], rec.p[k], rec.mdot[k]);
        let _ = writeln!(
            out,
            "{},{:e},{:e},{},{},{},{:e},{:e},{:e}",
            1e3 * rec.time[k],
            1e3 * dx[0],
            1e3 * dx[1],
            1e-5 * p[0],
            1e-5 * p[1],
            1e-5 * p[2],
            1e3 * m[0],
            1e3 * m[1],
            1e3 * m[2]
        );
    }
    out
}

/// Reads [`lab_log`]'s text through [`LAB_LOG_MAPPING`].
pub fn read_lab_log(text: &str, params: &PlantParameters) -> Result<Recording, String> {
    let mut map = ColumnMap::default();
    for (k, m) in LAB_LOG_MAPPING.iter().enumerate() {
        if k + 1 == LAB_LOG_MAPPING.len() {
            map.add_time(m)?;
        } else {
            map.add_column(m)?;
        }
    }
    Recording::from_csv_mapped(text, &params.geometry, &map, params.force.p_atm).map(|(r, _)| r)
}

/// A plant for the recovery study: the defaults with the calibrated parameters scaled.
#[derive(Clone, Debug)]
pub struct MovedPlant {
    pub name: &'static str,
    pub factors: Vec<(Parameter, f64)>,
    /// Closed loop (the controller with its default model drives the multi-sine) or open-loop
    /// flows.
    pub closed_loop: bool,
    pub seed: u64,
    pub logged: Logged,
}

impl MovedPlant {
    pub fn truth(&self) -> PlantParameters {
        let mut p = PlantParameters::default();
        for (q, f) in &self.factors {
            let v = q.get(&p);
            q.set(&mut p, v * f);
        }
        p
    }

    pub fn sensors(&self) -> SensorParameters {
        SensorParameters {
            seed: self.seed,
            ..SensorParameters::default()
        }
    }

    /// The recording of this plant (open loop: 1 ms rows; closed loop: one row per
    /// controller sample).
    pub fn record(&self, duration: f64) -> Result<Recording, String> {
        let rec = self.record_every_sample(duration)?;
        Ok(match self.logged {
            Logged::AsRecorded => rec,
            Logged::EveryNth(n) => rec.every(n),
            Logged::WithoutFlows => rec.without_flows(),
            Logged::LabLog => read_lab_log(&lab_log(&rec), &PlantParameters::default())?,
        })
    }

    fn record_every_sample(&self, duration: f64) -> Result<Recording, String> {
        let truth = self.truth();
        if self.closed_loop {
            closed_loop_recording(
                &truth,
                &PlantParameters::default(),
                &self.sensors(),
                &excitation_trajectory(),
                duration,
            )
        } else {
            let rows = (duration / OPEN_LOOP_STEP).round() as usize + 1;
            let flows = FlowExcitation {
                seed: self.seed,
                ..FlowExcitation::default()
            }
            .flows(&truth, OPEN_LOOP_STEP, rows);
            open_loop_recording(&truth, &self.sensors(), &flows, OPEN_LOOP_STEP)
        }
    }
}

/// The study's plants: three open-loop plants with every calibrated parameter moved between
/// −30 % and +40 %, and the first of them recorded in closed loop.
pub fn study_plants() -> Vec<MovedPlant> {
    use Parameter::*;
    let a = vec![
        (I1, 1.3),
        (I2, 0.75),
        (GravityMoment, 1.4),
        (Viscous, 0.7),
        (Coulomb, 1.35),
        (VolumeB0, 1.2),
        (VolumeB1, 0.8),
    ];
    let mut plants = vec![
        MovedPlant {
            name: "A (open loop)",
            factors: a.clone(),
            closed_loop: false,
            seed: 11,
            logged: Logged::AsRecorded,
        },
        MovedPlant {
            name: "B (open loop)",
            factors: vec![
                (I1, 0.7),
                (I2, 1.4),
                (GravityMoment, 0.7),
                (Viscous, 1.4),
                (Coulomb, 0.7),
                (VolumeB0, 0.85),
                (VolumeB1, 1.25),
                (FlowLimit, 0.8),
            ],
            closed_loop: false,
            seed: 12,
            logged: Logged::AsRecorded,
        },
        MovedPlant {
            name: "C (open loop)",
            factors: vec![
                (I1, 1.4),
                (I2, 1.1),
                (GravityMoment, 0.8),
                (Viscous, 1.2),
                (Coulomb, 1.4),
                (VolumeB0, 1.35),
                (VolumeB1, 1.1),
                (FlowLimit, 1.15),
            ],
            closed_loop: false,
            seed: 13,
            logged: Logged::AsRecorded,
        },
        MovedPlant {
            name: "A (closed loop)",
            factors: a.clone(),
            closed_loop: true,
            seed: 14,
            logged: Logged::AsRecorded,
        },
    ];
    // The logs a lab has: the closed loop logged slower than its controller, plant B without
    // flows and as a lab's log in its own names and units.
    let b = plants[1].clone();
    plants.extend([
        MovedPlant {
            name: "A (closed loop, logged at 1 ms)",
            logged: Logged::EveryNth(10),
            ..plants[3].clone()
        },
        MovedPlant {
            name: "A (closed loop, logged at 5 ms)",
            logged: Logged::EveryNth(50),
            ..plants[3].clone()
        },
        MovedPlant {
            name: "B (positions and pressures only)",
            logged: Logged::WithoutFlows,
            ..b.clone()
        },
        MovedPlant {
            name: "B (lab log: own names, bar, mm, ms)",
            logged: Logged::LabLog,
            ..b
        },
    ]);
    plants
}

/// One row of the recovery table.
#[derive(Clone, Debug)]
pub struct Recovery {
    pub plant: MovedPlant,
    pub rows: usize,
    /// The recording's row interval, s.
    pub interval: f64,
    /// The calibration, or why the calibration refused the recording.
    pub calibration: Result<Calibration, String>,
}

impl Recovery {
    /// Relative error of each calibrated parameter against the truth, its relative standard
    /// error, and whether it was written (not withheld).
    pub fn errors(&self) -> Vec<(Parameter, f64, f64, bool)> {
        let truth = self.plant.truth();
        self.calibration.as_ref().map_or(Vec::new(), |cal| {
            cal.estimates
                .iter()
                .map(|e| {
                    (
                        e.parameter,
                        e.value / e.parameter.get(&truth) - 1.0,
                        e.std_error / e.value.abs(),
                        e.withheld.is_none(),
                    )
                })
                .collect()
        })
    }

    /// RMS residual of the potentiometer lengths over the true sensor noise, per sensor.
    pub fn length_residuals(&self) -> Option<[f64; 2]> {
        let sigma = self.plant.sensors().sigma_x;
        self.calibration
            .as_ref()
            .ok()
            .map(|cal| [cal.fits[0].rms_calibrated / sigma, cal.fits[1].rms_calibrated / sigma])
    }

    /// Whether every written parameter is within its tolerance and the lengths fit, or the
    /// calibration refused the recording (saying why).
    pub fn passes(&self) -> bool {
        self.calibration.is_err()
            || (self
                .errors()
                .iter()
                .all(|(p, e, _, written)| !written || tolerance(*p).is_none_or(|t| e.abs() <= t))
                && self
                    .length_residuals()
                    .is_some_and(|r| r.iter().all(|r| *r <= self.length_residual_limit())))
    }

    /// [`LENGTH_RESIDUAL_LIMIT`] with the flows driving the plant; driven by the pressures,
    /// the pressure sensors' noise moves the simulated plate too, and the poor-fit limit holds.
    pub fn length_residual_limit(&self) -> f64 {
        match self.calibration.as_ref().map(|c| c.drive) {
            Ok(Drive::Pressures) => POOR_FIT_RATIO,
            _ => LENGTH_RESIDUAL_LIMIT,
        }
    }
}

/// Records and calibrates `plant` from the defaults; a refusal is a result too.
pub fn recover(plant: &MovedPlant, duration: f64) -> Result<Recovery, String> {
    let rec = plant.record(duration)?;
    let options = CalibrationOptions {
        sensors: plant.sensors(),
        ..CalibrationOptions::default()
    };
    let calibration = calibrate(&rec, &options).map_err(|e| e.to_string());
    Ok(Recovery {
        plant: plant.clone(),
        rows: rec.len(),
        interval: rec.step(),
        calibration,
    })
}

/// The recovery table in Markdown.
pub fn recovery_table(results: &[Recovery]) -> String {
    let mut out = String::new();
    // A column for each parameter a default calibration may fit.
    let all: Vec<Parameter> = Group::DEFAULT.iter().flat_map(|g| g.parameters()).copied().collect();
    let _ = write!(out, "| plant (recording) |");
    for &p in &all {
        let tol = tolerance(p).map_or(String::new(), |t| format!(" (±{:.0} %)", 100.0 * t));
        let _ = write!(out, " {}{tol} |", p.name());
    }
    let _ = writeln!(
        out,
        " dX10, dX11 RMS / noise (≤ {LENGTH_RESIDUAL_LIMIT} driven by the flows, ≤ {POOR_FIT_RATIO} by the pressures) | time |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(all.len() + 3));
    let mut refusals = Vec::new();
    for r in results {
        let kind = format!("{} rows at {} ms", r.rows, 1e3 * (r.interval * 1e4).round() / 1e4);
        let _ = write!(out, "| {} ({kind}) |", r.plant.name);
        let errors = r.errors();
        for &p in &all {
            let factor = r.plant.factors.iter().find(|(q, _)| *q == p).map_or(1.0, |(_, f)| *f);
            match (&r.calibration, errors.iter().find(|(q, _, _, _)| *q == p)) {
                (Err(_), _) => {
                    let _ = write!(out, " refused (below) |");
                }
                (Ok(_), Some((_, e, se, written))) => {
                    let se = if se.is_finite() {
                        format!("s.e. {:.2} %", 100.0 * se)
                    } else {
                        "s.e. undetermined".into()
                    };
                    let _ = write!(
                        out,
                        " moved {:+.0} %: error {:+.2} % ({se}){} |",
                        100.0 * (factor - 1.0),
                        100.0 * e,
                        if *written { "" } else { ", not written" }
                    );
                }
                (Ok(cal), None) => {
                    let _ = write!(
                        out,
                        " {} |",
                        if cal.skipped.iter().any(|(g, _)| *g == p.group()) {
                            "refused (below)"
                        } else {
                            "not fitted"
                        }
                    );
                }
            }
        }
        match (&r.calibration, r.length_residuals()) {
            (Ok(cal), Some([a, b])) => {
                let _ = writeln!(out, " {a:.3}, {b:.3} | {:.1} s |", cal.seconds);
                for (g, reason) in &cal.skipped {
                    refusals.push(format!("{}, {}: {reason}", r.plant.name, g.name()));
                }
            }
            (Err(e), _) => {
                let _ = writeln!(out, " - | - |");
                refusals.push(format!("{}: {}", r.plant.name, e));
            }
            _ => {
                let _ = writeln!(out, " - | - |");
            }
        }
    }
    if !refusals.is_empty() {
        let _ = writeln!(out, "\nRefused, with the calibration's reasons:\n");
        for r in refusals {
            let _ = writeln!(out, "* {r}");
        }
    }
    out
}

/// The README's summary of the recovery table: the largest error per parameter over the
/// open-loop recordings and over the closed-loop ones.
pub fn recovery_summary(results: &[Recovery]) -> String {
    let columns = [
        (&[Parameter::I1, Parameter::I2][..], "inertia (±2 %)"),
        (&[Parameter::GravityMoment][..], "m·d_c (±5 %)"),
        (&[Parameter::Viscous][..], "b (±5 %)"),
        (&[Parameter::Coulomb][..], "tau_R (±10 %)"),
        (&[Parameter::VolumeB0][..], "bV0 (±2 %)"),
    ];
    let mut out = String::from("| recordings of 20 s, largest error |");
    for (_, name) in columns {
        let _ = write!(out, " {name} |");
    }
    let _ = writeln!(
        out,
        " dX RMS / noise (≤ {LENGTH_RESIDUAL_LIMIT}; ≤ {POOR_FIT_RATIO} driven by the pressures) |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(columns.len() + 2));
    for closed in [false, true] {
        let rows: Vec<&Recovery> = results
            .iter()
            .filter(|r| r.plant.closed_loop == closed && r.plant.logged == Logged::AsRecorded)
            .collect();
        if rows.is_empty() {
            continue;
        }
        let names: Vec<&str> = rows
            .iter()
            .map(|r| r.plant.name.split(' ').next().unwrap_or(""))
            .collect();
        let kind = if closed {
            "closed loop at 0.1 ms"
        } else {
            "open-loop flows at 1 ms"
        };
        let _ = write!(
            out,
            "| plant{} {}, {kind} |",
            if names.len() > 1 { "s" } else { "" },
            names.join(", ")
        );
        for (params, _) in columns {
            let worst = rows
                .iter()
                .flat_map(|r| r.errors())
                .filter(|(p, _, _, _)| params.contains(p))
                .fold(0.0f64, |m, (_, e, _, _)| m.max(e.abs()));
            let _ = write!(out, " {:.2} % |", 100.0 * worst);
        }
        let residual = rows
            .iter()
            .filter_map(|r| r.length_residuals())
            .flatten()
            .fold(0.0f64, f64::max);
        let _ = writeln!(out, " {residual:.3} |");
    }
    // The logs a lab has, a row each: the largest error of what was written, or what was not.
    for r in results.iter().filter(|r| r.plant.logged != Logged::AsRecorded) {
        let _ = write!(out, "| plant {} |", r.plant.name);
        let errors = r.errors();
        for (params, _) in columns {
            let cell = match &r.calibration {
                Err(_) => "refused".to_string(),
                Ok(cal) => {
                    let of_column: Vec<_> = errors.iter().filter(|(p, _, _, _)| params.contains(p)).collect();
                    if of_column.is_empty() {
                        if cal.skipped.iter().any(|(g, _)| params.iter().any(|p| p.group() == *g)) {
                            "refused".to_string()
                        } else {
                            "not fitted".to_string()
                        }
                    } else if of_column.iter().all(|(_, _, _, written)| !written) {
                        "not written".to_string()
                    } else {
                        let worst = of_column.iter().fold(0.0f64, |m, (_, e, _, _)| m.max(e.abs()));
                        format!("{:.2} %", 100.0 * worst)
                    }
                }
            };
            let _ = write!(out, " {cell} |");
        }
        let residual = r
            .length_residuals()
            .map_or("-".to_string(), |[a, b]| format!("{:.3}", a.max(b)));
        let _ = writeln!(out, " {residual} |");
    }
    out
}

/// The controller study's moved plant: +20 % inertia, +30 % friction, and +25 % zero-gauge
/// volume `bV0` (longer hoses between valve and muscle add dead volume).
pub fn controller_study_plant() -> MovedPlant {
    MovedPlant {
        name: "+20 % I1, I2; +30 % b, tau_R; +25 % bV0",
        factors: vec![
            (Parameter::I1, 1.2),
            (Parameter::I2, 1.2),
            (Parameter::Viscous, 1.3),
            (Parameter::Coulomb, 1.3),
            (Parameter::VolumeB0, 1.25),
        ],
        closed_loop: true,
        seed: 21,
        logged: Logged::AsRecorded,
    }
}

/// The controller table's rows: S1 (noise and delay on) with (nominal plant, default model),
/// (moved plant, default model), (moved plant, calibrated model).
pub struct ControllerStudy {
    pub nominal: Metrics,
    pub moved_default_model: Metrics,
    pub moved_calibrated_model: Metrics,
    pub calibration: Calibration,
}

/// Runs the controller study: calibrates a closed-loop recording of the moved plant (made with
/// the default model) and runs S1 with the calibrated `ctrl.model.*`.
pub fn controller_study(duration: f64) -> Result<ControllerStudy, String> {
    let plant = controller_study_plant();
    let truth = plant.truth();
    let rec = plant.record(duration)?;
    let options = CalibrationOptions {
        sensors: plant.sensors(),
        ..CalibrationOptions::default()
    };
    let calibration = calibrate(&rec, &options).map_err(|e| e.to_string())?;
    let settings = ControllerSettings::default();
    let nominal = run_case(&settings, &Case::nominal(Scenario::S1, true))?;
    let moved = Case {
        plant: truth.clone(),
        ..Case::nominal(Scenario::S1, true)
    };
    let moved_default_model = run_case(&settings, &moved)?;
    let calibrated = Case {
        controller_model: calibration.calibrated.clone(),
        ..moved
    };
    let moved_calibrated_model = run_case(&settings, &calibrated)?;
    Ok(ControllerStudy {
        nominal,
        moved_default_model,
        moved_calibrated_model,
        calibration,
    })
}

pub fn controller_table(s: &ControllerStudy) -> String {
    let mut out = String::from(
        "| S1, noise and delay on | angle error RMS | force error RMS | friction estimate error (RMS ratio) |\n|---|---|---|---|\n",
    );
    for (name, m) in [
        ("nominal plant, ctrl.model at the defaults", &s.nominal),
        ("moved plant, ctrl.model at the defaults", &s.moved_default_model),
        (
            "moved plant, ctrl.model from the calibration",
            &s.moved_calibrated_model,
        ),
    ] {
        let _ = writeln!(
            out,
            "| {name} | {:.3e} rad | {:.3} N | {:.1} % |",
            m.angle_rms,
            m.force_rms,
            100.0 * m.friction_ratio
        );
    }
    out
}
