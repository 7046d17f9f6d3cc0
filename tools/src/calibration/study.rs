//! The recovery and controller tables of docs/calibration.md (`cargo xtask calibrate --study`):
//! recordings made with the project's plant, parameters moved from the defaults, calibrated
//! from the defaults; and the controller's S1 metrics with its model at the defaults and at
//! the calibration of a recording of the moved plant.

use super::experiment::{closed_loop_recording, excitation_trajectory, open_loop_recording, FlowExcitation};
use super::output_error::{calibrate, Calibration, CalibrationOptions};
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

/// A plant for the recovery study: the defaults with the calibrated parameters scaled.
#[derive(Clone, Debug)]
pub struct MovedPlant {
    pub name: &'static str,
    pub factors: Vec<(Parameter, f64)>,
    /// Closed loop (the controller with its default model drives the multi-sine) or open-loop
    /// flows.
    pub closed_loop: bool,
    pub seed: u64,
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
    vec![
        MovedPlant {
            name: "A (open loop)",
            factors: a.clone(),
            closed_loop: false,
            seed: 11,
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
        },
        MovedPlant {
            name: "A (closed loop)",
            factors: a,
            closed_loop: true,
            seed: 14,
        },
    ]
}

/// One row of the recovery table.
#[derive(Clone, Debug)]
pub struct Recovery {
    pub plant: MovedPlant,
    pub rows: usize,
    pub calibration: Calibration,
}

impl Recovery {
    /// Relative error of each calibrated parameter against the truth.
    pub fn errors(&self) -> Vec<(Parameter, f64, f64)> {
        let truth = self.plant.truth();
        self.calibration
            .estimates
            .iter()
            .map(|e| {
                (
                    e.parameter,
                    e.value / e.parameter.get(&truth) - 1.0,
                    e.std_error / e.value.abs(),
                )
            })
            .collect()
    }

    /// RMS residual of the potentiometer lengths over the true sensor noise, per sensor.
    pub fn length_residuals(&self) -> [f64; 2] {
        let sigma = self.plant.sensors().sigma_x;
        [
            self.calibration.fits[0].rms_calibrated / sigma,
            self.calibration.fits[1].rms_calibrated / sigma,
        ]
    }

    /// Whether every tolerance holds.
    pub fn passes(&self) -> bool {
        self.errors()
            .iter()
            .all(|(p, e, _)| tolerance(*p).is_none_or(|t| e.abs() <= t))
            && self.length_residuals().iter().all(|r| *r <= LENGTH_RESIDUAL_LIMIT)
    }
}

/// Records and calibrates `plant` from the defaults.
pub fn recover(plant: &MovedPlant, duration: f64) -> Result<Recovery, String> {
    let rec = plant.record(duration)?;
    let options = CalibrationOptions {
        sensors: plant.sensors(),
        ..CalibrationOptions::default()
    };
    let calibration = calibrate(&rec, &options).map_err(|e| format!("{}: {e}", plant.name))?;
    Ok(Recovery {
        plant: plant.clone(),
        rows: rec.len(),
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
    let _ = writeln!(out, " dX10, dX11 RMS / noise (≤ {LENGTH_RESIDUAL_LIMIT}) | time |");
    let _ = writeln!(out, "|{}", "---|".repeat(all.len() + 3));
    for r in results {
        let kind = if r.plant.closed_loop {
            format!("{} rows at 0.1 ms", r.rows)
        } else {
            format!("{} rows at 1 ms", r.rows)
        };
        let _ = write!(out, "| {} ({kind}) |", r.plant.name);
        let errors = r.errors();
        for &p in &all {
            let factor = r.plant.factors.iter().find(|(q, _)| *q == p).map_or(1.0, |(_, f)| *f);
            match errors.iter().find(|(q, _, _)| *q == p) {
                Some((_, e, se)) => {
                    let _ = write!(
                        out,
                        " moved {:+.0} %: error {:+.2} % (s.e. {:.2} %) |",
                        100.0 * (factor - 1.0),
                        100.0 * e,
                        100.0 * se
                    );
                }
                None => {
                    let _ = write!(out, " not fitted |");
                }
            }
        }
        let [a, b] = r.length_residuals();
        let _ = writeln!(out, " {a:.3}, {b:.3} | {:.1} s |", r.calibration.seconds);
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
    let _ = writeln!(out, " dX RMS / noise (≤ {LENGTH_RESIDUAL_LIMIT}) |");
    let _ = writeln!(out, "|{}", "---|".repeat(columns.len() + 2));
    for closed in [false, true] {
        let rows: Vec<&Recovery> = results.iter().filter(|r| r.plant.closed_loop == closed).collect();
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
                .filter(|(p, _, _)| params.contains(p))
                .fold(0.0f64, |m, (_, e, _)| m.max(e.abs()));
            let _ = write!(out, " {:.2} % |", 100.0 * worst);
        }
        let residual = rows.iter().flat_map(|r| r.length_residuals()).fold(0.0f64, f64::max);
        let _ = writeln!(out, " {residual:.3} |");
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
