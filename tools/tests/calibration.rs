//! Calibration of the plant from recordings: recovery of known parameters from a synthetic
//! recording of the project's plant (the truth is known), the reader, the noise estimate and
//! the errors for bad recordings.

mod common;

use pneumatic_robot::physics::kinematics::sensor_length_changes;
use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot_tools::calibration::output_error::noise_level;
use pneumatic_robot_tools::calibration::recording::{angles_from_lengths, AngleSource, Recording};
use pneumatic_robot_tools::calibration::study::{recover, study_plants};
use pneumatic_robot_tools::calibration::{calibrate, report, CalibrationError, CalibrationOptions, Group, Parameter};
use rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

/// The tolerances, written out here (not taken from the study module).
fn tolerance(p: Parameter) -> Option<f64> {
    match p {
        Parameter::I1 | Parameter::I2 => Some(0.02),
        Parameter::GravityMoment | Parameter::Viscous => Some(0.05),
        Parameter::Coulomb => Some(0.10),
        Parameter::VolumeB0 => Some(0.02),
        _ => None,
    }
}

#[test]
fn a_plant_moved_by_minus_30_to_plus_40_percent_is_recovered_within_the_tolerances() {
    // Plant B: every calibrated parameter moved, from −30 % (I1, m·d_c, tau_R) to +40 % (I2,
    // b), the valve's limit −20 %; 20 s of open-loop flows at 1 ms, sensor noise on.
    let plant = study_plants().into_iter().find(|p| p.name.starts_with('B')).unwrap();
    let truth = plant.truth();
    let result = recover(&plant, 20.0).unwrap();
    let cal = result.calibration.as_ref().unwrap();
    let fitted: Vec<Parameter> = cal.estimates.iter().map(|e| e.parameter).collect();
    for p in [
        Parameter::I1,
        Parameter::I2,
        Parameter::GravityMoment,
        Parameter::Viscous,
        Parameter::Coulomb,
        Parameter::VolumeB0,
        Parameter::FlowLimit,
    ] {
        assert!(fitted.contains(&p), "{} not fitted: {fitted:?}", p.name());
    }
    for e in &cal.estimates {
        let truth_value = e.parameter.get(&truth);
        let error = e.value / truth_value - 1.0;
        // The start (the defaults) was off by the plant's factor.
        assert!((e.start / truth_value - 1.0).abs() > 0.1, "{}", e.parameter.name());
        if let Some(t) = tolerance(e.parameter) {
            assert!(
                error.abs() <= t,
                "{}: {:.5e} against the truth {truth_value:.5e} ({:+.2} %, tolerance {} %)",
                e.parameter.name(),
                e.value,
                100.0 * error,
                100.0 * t
            );
        }
        // The standard error is the right size: the truth lies within 4 of them.
        assert!(
            (e.value - truth_value).abs() <= 4.0 * e.std_error + 1e-3 * truth_value.abs(),
            "{}: error {:.3e}, standard error {:.3e}",
            e.parameter.name(),
            e.value - truth_value,
            e.std_error
        );
    }
    // The potentiometers' noise is 1e-5 m (the default sensor chain): the calibrated
    // simulation is within 1.2 times of it, the default parameters far off.
    let sigma = SensorParameters::default().sigma_x;
    for f in &cal.fits[..2] {
        assert!(
            f.rms_calibrated <= 1.2 * sigma,
            "{}: {:.3e} m",
            f.name,
            f.rms_calibrated
        );
        assert!(f.rms_start > 5.0 * sigma, "{}: {:.3e} m", f.name, f.rms_start);
    }
    // The noise estimate from the recording finds the sensor chain's noise levels.
    assert!((cal.fits[0].noise / sigma - 1.0).abs() < 0.05, "{}", cal.fits[0].noise);
    assert!((cal.fits[2].noise / 500.0 - 1.0).abs() < 0.05, "{}", cal.fits[2].noise);
    // Every start value is a parameter of the closed-loop FMU, and the plant's d_c is m·d_c
    // over the plate's mass.
    let json = report::start_values(cal);
    common::assert_parameters_of_the_closed_loop(&json);
    let d_c = json["plant.d_c"].as_f64().unwrap();
    let moment = cal.estimate(Parameter::GravityMoment).unwrap().value;
    assert!((d_c * truth.body.mass - moment).abs() < 1e-12);
    assert_eq!(json["ctrl.model.I1"], json["plant.I1"]);
    assert!(
        json.get("ctrl.model.friction.b").is_none(),
        "the controller has no friction law"
    );
}

/// A recording of made-up signals (not a simulation): the angles, pressures and flows given,
/// the potentiometer lengths from the default geometry, on a 1 ms grid.
fn synthetic(duration: f64, phi: impl Fn(f64) -> [f64; 2], p: impl Fn(f64) -> [f64; 3]) -> Recording {
    let geometry = PlantParameters::default().geometry;
    let mut rec = Recording::default();
    let rows = (duration / 1e-3).round() as usize + 1;
    for k in 0..rows {
        let t = k as f64 * 1e-3;
        rec.time.push(t);
        rec.dx.push(sensor_length_changes(&geometry, phi(t)));
        rec.p.push(p(t));
        rec.mdot
            .push([1e-4 * (2.0 * PI * t).sin(), 0.0, -1e-4 * (2.0 * PI * t).sin()]);
    }
    rec
}

fn moving_pressures(t: f64) -> [f64; 3] {
    [
        4e5 + 1e5 * (2.0 * PI * 0.5 * t).sin(),
        4e5 + 0.8e5 * (2.0 * PI * 0.7 * t).cos(),
        4e5 - 1e5 * (2.0 * PI * 0.3 * t).sin(),
    ]
}

fn not_excited(rec: &Recording, group: Group) -> String {
    let options = CalibrationOptions {
        groups: Some(vec![group]),
        ..Default::default()
    };
    match calibrate(rec, &options) {
        Err(CalibrationError::NotExcited { group: g, reason }) => {
            assert_eq!(g, group);
            let message = CalibrationError::NotExcited {
                group: g,
                reason: reason.clone(),
            }
            .to_string();
            assert!(message.starts_with(group.name()), "{message}");
            reason
        }
        other => panic!("expected {group:?} not to be excited, got {other:?}"),
    }
}

#[test]
fn a_group_the_recording_does_not_excite_is_named_with_the_reason() {
    // Axis 2 creeps one way (0.03 rad over 3 s, at 0.01 rad/s) and never reverses; axis 1
    // swings.
    let rec = synthetic(3.0, |t| [0.1 * (2.0 * PI * t).sin(), 0.01 * t], moving_pressures);
    let reason = not_excited(&rec, Group::Friction);
    assert!(reason.contains("never reverses axis 2"), "{reason}");
    // Axis 2 held still: no inertia about it.
    let still = synthetic(3.0, |t| [0.1 * (2.0 * PI * t).sin(), 0.05], moving_pressures);
    let reason = not_excited(&still, Group::Inertia);
    assert!(reason.contains("axis 2") && reason.contains("over only"), "{reason}");
    // Constant pressure in muscle 3: no volume law.
    let flat = synthetic(
        3.0,
        |t| [0.1 * (2.0 * PI * t).sin(), 0.05 * (2.0 * PI * t).cos()],
        |t| {
            let p = moving_pressures(t);
            [p[0], p[1], 3e5]
        },
    );
    let reason = not_excited(&flat, Group::Volume);
    assert!(reason.contains("muscle 3"), "{reason}");
    // Flows far below the valve's limit: no flow limit.
    let reason = not_excited(&rec, Group::Valve);
    assert!(reason.contains("never saturates the valve"), "{reason}");
}

fn csv_of(rec: &Recording) -> String {
    rec.to_csv()
}

fn read(text: &str) -> Result<Recording, String> {
    Recording::from_csv(text, &PlantParameters::default().geometry).map(|(r, _)| r)
}

#[test]
fn bad_recordings_are_refused_with_what_is_wrong() {
    let rec = synthetic(3.0, |t| [0.1 * (2.0 * PI * t).sin(), 0.05], moving_pressures);
    let good = csv_of(&rec);
    assert_eq!(read(&good).unwrap().len(), rec.len());

    // A missing column is named, with the columns that were found.
    let without_p3: String = good
        .lines()
        .map(|l| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(5);
            cells.join(",") + "\n"
        })
        .collect();
    let e = read(&without_p3).unwrap_err();
    assert!(e.contains("no column p_meas[3]") && e.contains("columns found"), "{e}");

    // Time going backwards: lines 102 and 103 of the file (header = line 1) swapped.
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    lines.swap(101, 102);
    let e = read(&(lines.join("\n") + "\n")).unwrap_err();
    assert!(e.contains("time is not increasing") && e.contains("line 103"), "{e}");

    // A NaN.
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[50].split(',').map(String::from).collect();
    cells[1] = "NaN".into();
    lines[50] = cells.join(",");
    let e = read(&(lines.join("\n") + "\n")).unwrap_err();
    assert!(e.contains("line 51") && e.contains("dX10_meas is NaN"), "{e}");

    // Too short: one second.
    let short: String = good.lines().take(1001).map(|l| format!("{l}\n")).collect();
    let e = read(&short).unwrap_err();
    assert!(e.contains("too short"), "{e}");

    // Gauge instead of absolute pressures somewhere.
    let mut gauge = rec.clone();
    gauge.p[10][1] = -2e4;
    let e = calibrate(&gauge, &CalibrationOptions::default()).unwrap_err();
    assert!(
        matches!(e, CalibrationError::Recording(_)) && e.to_string().contains("absolute"),
        "{e}"
    );
}

#[test]
fn angle_columns_and_fmi3_names_are_read_as_potentiometer_lengths() {
    let geometry = PlantParameters::default().geometry;
    let rec = synthetic(
        2.5,
        |t| [0.2 * (2.0 * PI * t).sin(), -0.1 * (2.0 * PI * t).cos()],
        moving_pressures,
    );
    // FMI 3 arrays as a CSV writer flattens them, the angles instead of the lengths, extra
    // columns, quoted names.
    let mut text = String::from("\"time\",\"phi_1\",\"phi_2\",\"omega_1\",\"p_meas_1\",\"p_meas_2\",\"p_meas_3\",\"mdot_1\",\"mdot_2\",\"mdot_3\"\n");
    for k in 0..rec.len() {
        let t = rec.time[k];
        let phi = [0.2 * (2.0 * PI * t).sin(), -0.1 * (2.0 * PI * t).cos()];
        let (p, m) = (rec.p[k], rec.mdot[k]);
        text += &format!(
            "{t},{},{},0,{},{},{},{},{},{}\n",
            phi[0], phi[1], p[0], p[1], p[2], m[0], m[1], m[2]
        );
    }
    let (read_back, source) = Recording::from_csv(&text, &geometry).unwrap();
    assert_eq!(source, AngleSource::Angles);
    for k in [0, 700, rec.len() - 1] {
        for j in 0..2 {
            assert!((read_back.dx[k][j] - rec.dx[k][j]).abs() < 1e-15);
        }
    }
    // And back: the inverse kinematics of the potentiometers gives the angles.
    let phi = angles_from_lengths(&geometry, rec.dx[700], [0.0, 0.0]).unwrap();
    let t = rec.time[700];
    assert!((phi[0] - 0.2 * (2.0 * PI * t).sin()).abs() < 1e-10);
    assert!((phi[1] + 0.1 * (2.0 * PI * t).cos()).abs() < 1e-10);
}

#[test]
fn the_noise_level_of_white_noise_on_a_slow_signal_is_its_deviation() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let sigma = 3e-5;
    let values: Vec<f64> = (0..20000)
        .map(|k| {
            let z: f64 = StandardNormal.sample(&mut rng);
            0.01 * (2.0 * PI * k as f64 * 1e-3).sin() + sigma * z
        })
        .collect();
    let estimate = noise_level(values.into_iter());
    assert!((estimate / sigma - 1.0).abs() < 0.03, "{estimate}");
}

#[test]
fn fit_groups_parse_and_unknown_ones_are_refused() {
    assert_eq!(
        Group::parse_list("volume, inertia,volume").unwrap(),
        vec![Group::Inertia, Group::Volume]
    );
    let e = Group::parse_list("inertia,mass").unwrap_err();
    assert!(e.contains("mass") && e.contains("friction"), "{e}");
}

#[test]
fn with_the_inertias_known_the_muscle_group_finds_a_changed_force_law() {
    use pneumatic_robot_tools::calibration::experiment::{open_loop_recording, FlowExcitation};
    // The force law moved: effective area a0 +5 %, elastic stiffness b1 −10 %; everything else
    // at the defaults. 20 s of the open-loop excitation at 1 ms.
    let mut truth = PlantParameters::default();
    truth.force.a[0] *= 1.05;
    truth.force.b[1] *= 0.9;
    let flows = FlowExcitation::default().flows(&truth, 1e-3, 20_001);
    let rec = open_loop_recording(&truth, &SensorParameters::default(), &flows, 1e-3).unwrap();
    let options = CalibrationOptions {
        groups: Some(vec![Group::Friction, Group::Volume, Group::Muscle]),
        ..Default::default()
    };
    let cal = calibrate(&rec, &options).unwrap();
    let a0 = cal.estimate(Parameter::ForceA0).unwrap().value;
    let b1 = cal.estimate(Parameter::ForceB1).unwrap().value;
    assert!(
        (a0 / truth.force.a[0] - 1.0).abs() < 0.01,
        "a0 = {a0:e}, truth {:e}",
        truth.force.a[0]
    );
    assert!(
        (b1 / truth.force.b[1] - 1.0).abs() < 0.02,
        "b1 = {b1:e}, truth {:e}",
        truth.force.b[1]
    );
    let json = report::start_values(&cal);
    assert_eq!(json["plant.muscle.a0"], json["ctrl.model.muscle.a0"]);
}

#[test]
fn a_log_with_its_own_names_and_units_reads_as_the_recording() {
    use pneumatic_robot_tools::calibration::columns::ColumnMap;
    let geometry = PlantParameters::default().geometry;
    let rec = synthetic(2.5, |t| [0.1 * (2.0 * PI * t).sin(), 0.05], moving_pressures);
    // The same run as a lab logs it: time in ms, lengths in mm, gauge pressures in bar, flows
    // in g/s, under its own names.
    let mut text = String::from("t_ms,pot_a,pot_b,P1,P2,P3,F1,F2,F3\n");
    for k in 0..rec.len() {
        let (dx, p, m) = (rec.dx[k], rec.p[k], rec.mdot[k]);
        text += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            1e3 * rec.time[k],
            1e3 * dx[0],
            1e3 * dx[1],
            (p[0] - 1e5) / 1e5,
            (p[1] - 1e5) / 1e5,
            (p[2] - 1e5) / 1e5,
            1e3 * m[0],
            1e3 * m[1],
            1e3 * m[2]
        );
    }
    let mut map = ColumnMap::default();
    for c in [
        "dX10_meas=pot_a:mm",
        "dX11_meas=pot_b:mm",
        "p_meas[1]=P1:bar_gauge",
        "p_meas[2]=P2:bar_gauge",
        "p_meas[3]=P3:bar_gauge",
        "mdot[1]=F1:g/s",
        "mdot[2]=F2:g/s",
        "mdot[3]=F3:g/s",
    ] {
        map.add_column(c).unwrap();
    }
    map.add_time("t_ms:ms").unwrap();
    let (read, summary) = Recording::from_csv_mapped(&text, &geometry, &map, 1e5).unwrap();
    for k in [0, 1234, rec.len() - 1] {
        assert!((read.time[k] - rec.time[k]).abs() < 1e-12);
        for j in 0..2 {
            assert!((read.dx[k][j] - rec.dx[k][j]).abs() < 1e-12, "{k} {j}");
        }
        for i in 0..3 {
            assert!((read.p[k][i] - rec.p[k][i]).abs() < 1e-6 * rec.p[k][i]);
            assert!((read.mdot[k][i] - rec.mdot[k][i]).abs() < 1e-15);
        }
    }
    // The summary echoes the mapping and the ranges: 4 bar absolute ± 1 bar is 3 bar gauge ± 1.
    let p1 = summary.lines.iter().find(|l| l.starts_with("p_meas[1]")).unwrap();
    assert!(
        p1.contains("\"P1\"") && p1.contains("bar_gauge") && p1.contains("2.0") && p1.contains("4.0"),
        "{p1}"
    );
    // A gauge log of low pressures (1 to 3 bar absolute) read as absolute: gauge-looking
    // pressures are an error that says so; --gauge declares every pressure column gauge.
    let low = synthetic(
        2.5,
        |t| [0.1 * (2.0 * PI * t).sin(), 0.05],
        |t| moving_pressures(t).map(|p| p - 2.0e5),
    );
    let mut gauge_log = String::from("time,dX10_meas,dX11_meas,P1,P2,P3\n");
    for k in 0..low.len() {
        let (dx, p) = (low.dx[k], low.p[k]);
        gauge_log += &format!(
            "{},{},{},{},{},{}\n",
            low.time[k],
            dx[0],
            dx[1],
            p[0] - 1e5,
            p[1] - 1e5,
            p[2] - 1e5
        );
    }
    let mut undeclared = ColumnMap::default();
    for c in ["p_meas[1]=P1", "p_meas[2]=P2", "p_meas[3]=P3"] {
        undeclared.add_column(c).unwrap();
    }
    match Recording::from_csv_mapped(&gauge_log, &geometry, &undeclared, 1e5) {
        Err(e) => assert!(
            e.contains("below the atmosphere") && e.contains("gauge") && e.contains("line "),
            "{e}"
        ),
        Ok(_) => panic!("gauge pressures read as absolute without an error"),
    }
    undeclared.gauge = true;
    let (again, _) = Recording::from_csv_mapped(&gauge_log, &geometry, &undeclared, 1e5).unwrap();
    assert!((again.p[7][2] - low.p[7][2]).abs() < 1e-6 * low.p[7][2]);
    assert!(!again.has_flows());
}

#[test]
fn bad_column_mappings_name_the_argument_and_what_is_allowed() {
    use pneumatic_robot_tools::calibration::columns::ColumnMap;
    let mut map = ColumnMap::default();
    let e = map.add_column("dX10_meas=pot_a:inch").unwrap_err();
    assert!(
        e.contains("--column dX10_meas=pot_a:inch") && e.contains("\"inch\"") && e.contains("mm"),
        "{e}"
    );
    let e = map.add_column("height=pot_a:mm").unwrap_err();
    assert!(e.contains("\"height\"") && e.contains("p_meas[1]"), "{e}");
    let e = map.add_column("pot_a").unwrap_err();
    assert!(e.contains("QUANTITY=COLUMN"), "{e}");
    let e = map.add_time("t:min").unwrap_err();
    assert!(e.contains("--time t:min") && e.contains("ms"), "{e}");
    map.add_column("p_meas[1]=P1:bar").unwrap();
    let e = map.add_column("p_meas[1]=P2:bar").unwrap_err();
    assert!(e.contains("mapped twice"), "{e}");
    // A mapped column the log does not have.
    let rec = synthetic(2.5, |t| [0.1 * (2.0 * PI * t).sin(), 0.05], moving_pressures);
    match Recording::from_csv_mapped(&rec.to_csv(), &PlantParameters::default().geometry, &map, 1e5) {
        Err(e) => assert!(e.contains("no column \"P1\"") && e.contains("columns found"), "{e}"),
        Ok(_) => panic!("a mapped column the log does not have was accepted"),
    }
}

#[test]
fn closed_loop_flows_recorded_slower_than_the_controller_commands_are_detected_and_refused() {
    use pneumatic_robot_tools::calibration::decimation::flow_sampling;
    use pneumatic_robot_tools::calibration::experiment::{closed_loop_recording, excitation_trajectory};
    use pneumatic_robot_tools::calibration::FlowTiming;
    // The closed loop at every controller sample (0.1 ms), then every 10th and 50th row: the
    // flows of a 1 ms and a 5 ms logger, one sample of ten or fifty commands per row.
    let plant = study_plants().into_iter().find(|p| p.closed_loop).unwrap();
    let truth = plant.truth();
    let rec = closed_loop_recording(
        &truth,
        &PlantParameters::default(),
        &plant.sensors(),
        &excitation_trajectory(),
        10.0,
    )
    .unwrap();
    let defaults = PlantParameters::default();
    let every_sample = flow_sampling(&rec, &defaults, FlowTiming::ActedBefore).unwrap();
    assert!(!every_sample.decimated, "{every_sample:?}");
    for n in [10, 50] {
        let decimated = rec.every(n);
        let sampling = flow_sampling(&decimated, &defaults, FlowTiming::ActedBefore).unwrap();
        assert!(sampling.decimated, "every {n}: {sampling:?}");
        // Driven by the pressures, the gentle closed-loop motion cannot give the mechanics, nor
        // the pressure equation the volume law: every group refused with its reason.
        let e = calibrate(&decimated, &CalibrationOptions::default())
            .unwrap_err()
            .to_string();
        for needle in [
            "sampled slower than they change",
            "inertia: driven by the measured pressures",
            "volume: with the flows sampled slower",
            "valve: ",
        ] {
            assert!(e.contains(needle), "every {n}: {needle:?} not in {e}");
        }
    }
}

#[test]
fn a_recording_without_flows_calibrates_the_mechanics_from_the_pressures() {
    // Plant B's open-loop run, its flow columns dropped: the inertias and the viscous friction
    // within the tolerances; m·d_c and tau_R fitted but not written; volume and valve refused
    // for want of the flows.
    let plant = study_plants().into_iter().find(|p| p.name.starts_with('B')).unwrap();
    let truth = plant.truth();
    let rec = plant.record(20.0).unwrap().without_flows();
    let options = CalibrationOptions {
        sensors: plant.sensors(),
        ..CalibrationOptions::default()
    };
    let cal = calibrate(&rec, &options).unwrap();
    assert_eq!(cal.groups, vec![Group::Inertia, Group::Friction]);
    for g in [Group::Volume, Group::Valve] {
        let (_, reason) = cal.skipped.iter().find(|(s, _)| *s == g).unwrap();
        assert!(reason.contains("needs the commanded flows"), "{reason}");
    }
    for e in cal.estimates.iter().filter(|e| e.withheld.is_none()) {
        let error = e.value / e.parameter.get(&truth) - 1.0;
        let t = tolerance(e.parameter).unwrap();
        assert!(error.abs() <= t, "{}: {:+.2} %", e.parameter.name(), 100.0 * error);
    }
    assert!(report::poor_fit_free(&cal), "{:?}", cal.fits);
    // The small torques are fitted but not written.
    let json = report::start_values(&cal);
    assert!(
        json.get("plant.I1").is_some() && json.get("plant.friction.b").is_some(),
        "{json}"
    );
    assert!(
        json.get("plant.d_c").is_none() && json.get("plant.friction.tau_R").is_none(),
        "{json}"
    );
    let text = report::text(&cal);
    assert!(
        text.contains("no flow columns") && text.contains("not written: friction.tau_R"),
        "{text}"
    );
    // The pressures were the input: only the lengths have a residual.
    assert_eq!(cal.fits.len(), 2);
}

#[test]
fn a_length_in_the_wrong_unit_ends_in_a_poor_fit_and_undetermined_errors_print_so() {
    // Plant B's lengths twice what they were: a wrong unit or scale that still gives
    // reachable poses (ten times, millimetres declared as centimetres, gives lengths no pose
    // has: an error before the fit, see the Python test).
    let plant = study_plants().into_iter().find(|p| p.name.starts_with('B')).unwrap();
    let mut rec = plant.record(20.0).unwrap();
    for dx in &mut rec.dx {
        *dx = [2.0 * dx[0], 2.0 * dx[1]];
    }
    let options = CalibrationOptions {
        sensors: plant.sensors(),
        groups: Some(vec![Group::Inertia, Group::Friction]),
        max_iterations: 8,
        ..CalibrationOptions::default()
    };
    let cal = calibrate(&rec, &options).unwrap();
    let poor = pneumatic_robot_tools::calibration::poor_fits(&cal);
    assert!(
        poor.iter()
            .any(|p| p.starts_with("dX10_meas") && p.contains("times the noise level")),
        "{poor:?}"
    );
    let text = report::text(&cal);
    assert!(text.contains("POOR FIT") && text.contains("wrong units"), "{text}");
    // Start values written with --accept-poor-fit say so.
    let json = report::start_values(&cal);
    assert!(json[report::POOR_FIT_KEY].as_str().unwrap().contains("dX10_meas"));
    // A covariance that is not determined prints as undetermined, never as 0.
    let mut undetermined = cal.clone();
    undetermined.estimates[0].std_error = f64::NAN;
    undetermined.correlations[0][1] = f64::NAN;
    let text = report::text(&undetermined);
    let row = text.lines().find(|l| l.starts_with("| I1 |")).unwrap();
    assert!(row.contains("undetermined") && !row.contains("0.00e0"), "{row}");
    assert!(report::parameters_csv(&undetermined)
        .lines()
        .nth(1)
        .unwrap()
        .ends_with(",undetermined"));
}

#[test]
fn gauge_pressures_given_as_absolute_are_refused_or_end_in_a_poor_fit() {
    // Plant B's run with the atmosphere taken off every pressure: never a silent answer.
    let plant = study_plants().into_iter().find(|p| p.name.starts_with('B')).unwrap();
    let mut rec = plant.record(20.0).unwrap();
    for p in &mut rec.p {
        *p = p.map(|v| v - 1e5);
    }
    let options = CalibrationOptions {
        sensors: plant.sensors(),
        max_iterations: 8,
        ..CalibrationOptions::default()
    };
    match calibrate(&rec, &options) {
        Err(e) => assert!(e.to_string().contains("gauge"), "{e}"),
        Ok(cal) => assert!(
            !pneumatic_robot_tools::calibration::poor_fits(&cal).is_empty(),
            "{:?}",
            cal.fits
        ),
    }
}
