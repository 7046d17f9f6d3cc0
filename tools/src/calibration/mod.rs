//! Calibration of the plant from a recording of a run (output-error identification): which
//! parameters a recording can determine, a start from equation-error least squares on
//! smoothed derivatives, and Levenberg–Marquardt refinement of the simulated potentiometer
//! lengths and pressures against the recording, with standard errors and correlations from
//! the Jacobian at the optimum. Nothing in here knows about FMI: the simulation is the
//! project's own plant ([`pneumatic_robot::simulation::plant::PlantSimulation`]), the code
//! the plant FMU runs.
//!
//! * [`recording`] — the recording and its CSV reader,
//! * [`columns`] — a log's own column names and units,
//! * [`smoothing`] — Savitzky–Golay values and derivatives on the recording's grid,
//! * [`equation_error`] — the linear least-squares start and the excitation checks,
//! * [`output_error`] — the simulation of a recording and the refinement,
//! * [`pressure_driven`] — the plate alone, driven by the recorded pressures,
//! * [`decimation`] — whether each row's flow is the flow that acted over the row,
//! * [`experiment`] — excitation runs to record, and synthetic recordings,
//! * [`report`] — start values, tables and the CSVs of the plots,
//! * [`study`] — the recovery and controller tables of docs/calibration.md.

pub mod columns;
pub mod decimation;
pub mod equation_error;
pub mod experiment;
pub mod output_error;
pub mod pressure_driven;
pub mod recording;
pub mod report;
pub mod smoothing;
pub mod study;

use pneumatic_robot::physics::PlantParameters;
use std::fmt;

/// The parameter groups of `cargo xtask calibrate --fit`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Group {
    /// Axis inertias `I1`, `I2` and the gravity moment `m·d_c`.
    Inertia,
    /// Viscous `b` and Coulomb `tau_R` friction of eq. 39 (`eps` stays: see docs/calibration.md).
    Friction,
    /// The zero-gauge volume `bV0` and its slope `bV1` of the volume law (eq. 35).
    Volume,
    /// The valve's flow limit `mdot_max`.
    Valve,
    /// The force law's effective area `a0` and elastic stiffness `b1` (eqs. 3–6), a cross-check of
    /// bench identification (`b0`, the same force in every muscle, nearly cancels in the torques).
    Muscle,
}

impl Group {
    pub const ALL: [Group; 5] = [
        Group::Inertia,
        Group::Friction,
        Group::Volume,
        Group::Valve,
        Group::Muscle,
    ];

    /// The groups a calibration fits by default, those of them the recording excites: all but
    /// `muscle` (the force law and the inertias scale the equations of motion together; see
    /// docs/calibration.md).
    pub const DEFAULT: [Group; 4] = [Group::Inertia, Group::Friction, Group::Volume, Group::Valve];

    pub fn name(self) -> &'static str {
        match self {
            Group::Inertia => "inertia",
            Group::Friction => "friction",
            Group::Volume => "volume",
            Group::Valve => "valve",
            Group::Muscle => "muscle",
        }
    }

    pub fn parse(text: &str) -> Result<Group, String> {
        Group::ALL.into_iter().find(|g| g.name() == text.trim()).ok_or_else(|| {
            format!(
                "unknown group \"{text}\": the groups are {}",
                Group::ALL.map(|g| g.name()).join(", ")
            )
        })
    }

    /// Parses a comma-separated list such as `inertia,friction`.
    pub fn parse_list(text: &str) -> Result<Vec<Group>, String> {
        let mut groups = Vec::new();
        for part in text.split(',').filter(|s| !s.trim().is_empty()) {
            let g = Group::parse(part)?;
            if !groups.contains(&g) {
                groups.push(g);
            }
        }
        if groups.is_empty() {
            return Err("--fit names no group".into());
        }
        groups.sort();
        Ok(groups)
    }

    pub fn parameters(self) -> &'static [Parameter] {
        match self {
            Group::Inertia => &[Parameter::I1, Parameter::I2, Parameter::GravityMoment],
            Group::Friction => &[Parameter::Viscous, Parameter::Coulomb],
            Group::Volume => &[Parameter::VolumeB0, Parameter::VolumeB1],
            Group::Valve => &[Parameter::FlowLimit],
            Group::Muscle => &[Parameter::ForceA0, Parameter::ForceB1],
        }
    }
}

/// A calibrated parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Parameter {
    I1,
    I2,
    /// `m·d_c`, kg m: the gravity torque is `m g d_c` times a function of the angles, so the
    /// recording determines the product; it is written back as `d_c` at the plate's mass `m`.
    GravityMoment,
    Viscous,
    Coulomb,
    VolumeB0,
    VolumeB1,
    FlowLimit,
    ForceA0,
    ForceB1,
}

impl Parameter {
    pub fn name(self) -> &'static str {
        match self {
            Parameter::I1 => "I1",
            Parameter::I2 => "I2",
            Parameter::GravityMoment => "m*d_c",
            Parameter::Viscous => "friction.b",
            Parameter::Coulomb => "friction.tau_R",
            Parameter::VolumeB0 => "volume.bV0",
            Parameter::VolumeB1 => "volume.bV1",
            Parameter::FlowLimit => "valve.mdot_max",
            Parameter::ForceA0 => "muscle.a0",
            Parameter::ForceB1 => "muscle.b1",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Parameter::I1 | Parameter::I2 => "kg.m2",
            Parameter::GravityMoment => "kg.m",
            Parameter::Viscous => "N.m.s/rad",
            Parameter::Coulomb => "N.m",
            Parameter::VolumeB0 => "m3",
            Parameter::VolumeB1 => "m2",
            Parameter::FlowLimit => "kg/s",
            Parameter::ForceA0 => "m2",
            Parameter::ForceB1 => "N/m",
        }
    }

    pub fn group(self) -> Group {
        match self {
            Parameter::I1 | Parameter::I2 | Parameter::GravityMoment => Group::Inertia,
            Parameter::Viscous | Parameter::Coulomb => Group::Friction,
            Parameter::VolumeB0 | Parameter::VolumeB1 => Group::Volume,
            Parameter::FlowLimit => Group::Valve,
            Parameter::ForceA0 | Parameter::ForceB1 => Group::Muscle,
        }
    }

    pub fn get(self, p: &PlantParameters) -> f64 {
        match self {
            Parameter::I1 => p.body.inertia[0],
            Parameter::I2 => p.body.inertia[1],
            Parameter::GravityMoment => p.body.mass * p.body.com_height,
            Parameter::Viscous => p.friction.viscous,
            Parameter::Coulomb => p.friction.coulomb,
            Parameter::VolumeB0 => p.volume.b_v[0],
            Parameter::VolumeB1 => p.volume.b_v[1],
            Parameter::FlowLimit => p.valve.mdot_max,
            Parameter::ForceA0 => p.force.a[0],
            Parameter::ForceB1 => p.force.b[1],
        }
    }

    pub fn set(self, p: &mut PlantParameters, value: f64) {
        match self {
            Parameter::I1 => p.body.inertia[0] = value,
            Parameter::I2 => p.body.inertia[1] = value,
            Parameter::GravityMoment => p.body.com_height = value / p.body.mass,
            Parameter::Viscous => p.friction.viscous = value,
            Parameter::Coulomb => p.friction.coulomb = value,
            Parameter::VolumeB0 => p.volume.b_v[0] = value,
            Parameter::VolumeB1 => p.volume.b_v[1] = value,
            Parameter::FlowLimit => p.valve.mdot_max = value,
            Parameter::ForceA0 => p.force.a[0] = value,
            Parameter::ForceB1 => p.force.b[1] = value,
        }
    }

    /// The FMU parameters (without the `plant.` / `ctrl.model.` prefix) this parameter
    /// writes, and whether the controller's model has them (friction is the Kalman filter's
    /// estimate there, not a law; the valve's limit is the controller's saturation).
    pub fn fmu_names(self) -> (&'static [&'static str], bool) {
        match self {
            Parameter::I1 => (&["I1"], true),
            Parameter::I2 => (&["I2"], true),
            Parameter::GravityMoment => (&["d_c"], true),
            Parameter::Viscous => (&["friction.b"], false),
            Parameter::Coulomb => (&["friction.tau_R"], false),
            Parameter::VolumeB0 => (&["volume.bV0"], true),
            Parameter::VolumeB1 => (&["volume.bV1"], true),
            Parameter::FlowLimit => (&["valve.mdot_max"], true),
            Parameter::ForceA0 => (&["muscle.a0"], true),
            Parameter::ForceB1 => (&["muscle.b1"], true),
        }
    }
}

/// Why a calibration could not be done.
#[derive(Clone, Debug, PartialEq)]
pub enum CalibrationError {
    /// The recording is unreadable or fails a check (message says where).
    Recording(String),
    /// A group asked for with `--fit` that the recording does not excite.
    NotExcited { group: Group, reason: String },
    /// The simulation or the fit failed.
    Fit(String),
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CalibrationError::Recording(m) => write!(f, "bad recording: {m}"),
            CalibrationError::NotExcited { group, reason } => write!(
                f,
                "{}: {reason}, so the recording cannot determine this group (record the run of `cargo xtask calibrate --experiment`, or leave the group out of --fit)",
                group.name()
            ),
            CalibrationError::Fit(m) => write!(f, "calibration failed: {m}"),
        }
    }
}

impl std::error::Error for CalibrationError {}

pub use output_error::{
    calibrate, poor_fits, Calibration, CalibrationOptions, Drive, FlowTiming, ParameterEstimate, POOR_FIT_ADVICE,
};
