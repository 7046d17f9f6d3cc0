//! Muscle identification (docs/model.md §6): against the published DMSP-10-250 map, batch least
//! squares, synthetic benches with known truth, bad input files, and the FMU start values of an
//! identification.

mod common;

use pneumatic_robot::physics::params::{ForceCharacteristic, VolumeCharacteristic};
use pneumatic_robot_tools::commands::identify::start_values_json;
use pneumatic_robot_tools::identification::bench::{read_csv, BenchPoint, ReadOptions, SyntheticBench};
use pneumatic_robot_tools::identification::fit::{batch, identify, Characteristic, FitOptions, Identification};

const DMSP_MAP: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/dmsp10-250_force_map.csv"));

fn measured_points() -> Vec<BenchPoint> {
    read_csv(DMSP_MAP, &ReadOptions::default()).unwrap().points
}

#[test]
fn the_published_map_reproduces_the_default_force_law() {
    let data = read_csv(DMSP_MAP, &ReadOptions::default()).unwrap();
    assert_eq!(data.points.len(), 40, "the 40 rows with a measured force");
    assert_eq!(data.nominal_length, Some(0.250));
    let id = identify(&data.points, FitOptions::default()).unwrap();
    let defaults = ForceCharacteristic::default();
    let mut worst: f64 = 0.0;
    for p in &data.points {
        let ours = id.predict(p.contraction, p.gauge_pressure);
        let spec = defaults.force(p.contraction, defaults.p_atm + p.gauge_pressure);
        worst = worst.max((ours - spec).abs());
    }
    eprintln!(
        "DMSP-10-250: a = {:?}, b = {:?}, residual RMS {:.3} N, max {:.3} N, {} points; worst difference to the defaults {worst:.2e} N",
        id.pressure_coefficients, id.offset_coefficients, id.residual_rms, id.residual_max, id.points_used
    );
    // docs/model.md §6 asks for 0.1 N; the fit reaches 0.02 N (the defaults are rounded to five digits).
    assert!(worst < 0.03, "{worst}");
    // docs/model.md §3.2 quotes RMS 1.1 N and max 4.2 N for this fit.
    assert!((id.residual_rms - 1.1).abs() < 0.05 && (id.residual_max - 4.2).abs() < 0.05);
}

#[test]
fn rls_without_forgetting_equals_batch_least_squares() {
    let points = measured_points();
    let options = FitOptions::default();
    let id = identify(&points, options).unwrap();
    let (a, b) = batch(&points, options);
    let batch_prediction = |p: &BenchPoint| {
        let pressure: f64 = (0..4).map(|m| a[m] * p.contraction.powi(m as i32)).sum::<f64>() * p.gauge_pressure;
        let offset: f64 = (0..4).map(|n| b[n] * p.contraction.powi(n as i32)).sum();
        pressure - offset
    };
    for p in &points {
        let d = (id.predict(p.contraction, p.gauge_pressure) - batch_prediction(p)).abs();
        // RLS starts from the prior covariance 1e8 (scaled units), i.e. a ridge term of 1e-8;
        // that and rounding leave differences of a few µN on forces of up to 500 N.
        assert!(d < 1e-4, "{d}");
    }
}

fn true_force(truth: &ForceCharacteristic, dl: f64, p_gauge: f64) -> Option<f64> {
    let f = truth.force(dl, truth.p_atm + p_gauge);
    (f > 0.0).then_some(f)
}

/// RMS of the prediction error against `truth` over the measurable part of the bench range.
fn error_against_truth(
    id: &pneumatic_robot_tools::identification::fit::Identification,
    truth: &ForceCharacteristic,
) -> f64 {
    let bench = SyntheticBench::default();
    let (mut sum, mut n) = (0.0, 0);
    for &p in &bench.pressures {
        for k in 0..=50 {
            let dl = bench.max_contraction * k as f64 / 50.0;
            if let Some(f) = true_force(truth, dl, p) {
                sum += (id.predict(dl, p) - f).powi(2);
                n += 1;
            }
        }
    }
    (sum / n as f64).sqrt()
}

#[test]
fn a_noisy_synthetic_bench_run_recovers_the_true_characteristic() {
    let truth = ForceCharacteristic::default();
    let bench = SyntheticBench {
        noise_sigma: 2.0,
        ..Default::default()
    };
    let points = bench.generate(|dl, p, _| true_force(&truth, dl, p));
    assert_eq!(points.len(), 20_000);
    let id = identify(&points, FitOptions::default()).unwrap();
    let error = error_against_truth(&id, &truth);
    eprintln!(
        "synthetic bench, sigma 2 N: residual RMS {:.3} N, prediction error against the truth RMS {error:.4} N",
        id.residual_rms
    );
    assert!(error < 0.3, "{error}");
    assert!(
        (id.residual_rms - 2.0).abs() < 0.1,
        "residuals should be the noise: {}",
        id.residual_rms
    );
}

#[test]
fn forgetting_follows_a_drifting_characteristic() {
    // The effective area a0 grows by 10 % during the run (e.g. a warming, creeping muscle).
    let start = ForceCharacteristic::default();
    let at = |progress: f64| {
        let mut c = start.clone();
        c.a[0] *= 1.0 + 0.1 * progress;
        c
    };
    let bench = SyntheticBench {
        noise_sigma: 1.0,
        ..Default::default()
    };
    let points = bench.generate(|dl, p, progress| true_force(&at(progress), dl, p));
    let end = at(1.0);
    let remembering = identify(&points, FitOptions::default()).unwrap();
    let forgetting = identify(
        &points,
        FitOptions {
            forgetting: 0.998,
            ..Default::default()
        },
    )
    .unwrap();
    let (e_all, e_recent) = (
        error_against_truth(&remembering, &end),
        error_against_truth(&forgetting, &end),
    );
    eprintln!("drift: error against the final truth {e_all:.2} N without forgetting, {e_recent:.2} N with 0.998");
    assert!(e_recent < 0.25 * e_all, "{e_recent} vs {e_all}");
    assert!(e_recent < 3.0, "{e_recent}");
}

#[test]
fn the_volume_characteristic_is_identified_too() {
    let truth = VolumeCharacteristic {
        a_v: [2e-12, 1e-11, 0.0, 0.0],
        ..Default::default()
    };
    let bench = SyntheticBench {
        noise_sigma: 1e-8,
        ..Default::default()
    };
    let points = bench.generate(|dl, p, _| Some(truth.evaluate(dl, 1e5 + p, 1e5).volume));
    let id = identify(
        &points,
        FitOptions {
            characteristic: Characteristic::Volume,
            ..Default::default()
        },
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for &p in &bench.pressures {
        for k in 0..=20 {
            let dl = bench.max_contraction * k as f64 / 20.0;
            worst = worst.max((id.predict(dl, p) - truth.evaluate(dl, 1e5 + p, 1e5).volume).abs());
        }
    }
    assert!(worst < 5e-9, "{worst} m3");
}

#[test]
fn bad_files_get_a_clear_error() {
    let opts = ReadOptions::default();
    let err = read_csv("length_m,force_n\n0.25,10\n", &opts).unwrap_err();
    assert!(err.contains("missing column pressure_gauge_pa"), "{err}");
    let err = read_csv("length_m,pressure_gauge_pa\n0.25,1e5\n", &opts).unwrap_err();
    assert!(err.contains("missing column force_n"), "{err}");
    let err = read_csv("length_m,pressure_gauge_pa,force_n\n0.25,1e5,10\n0.24,abc,12\n", &opts).unwrap_err();
    assert!(err.contains("line 3") && err.contains("not a number"), "{err}");
    let err = read_csv("length_m,pressure_gauge_pa,force_n\n0.25,1e5,10\n0.24,2e5,inf\n", &opts).unwrap_err();
    assert!(err.contains("line 3") && err.contains("not finite"), "{err}");
    let err = read_csv("length_m,pressure_gauge_pa,force_n\n0.25,1e5,10\n0.24,2e5\n", &opts).unwrap_err();
    assert!(err.contains("malformed"), "{err}");
    // Too few points and undetermined coefficients are the fit's to report.
    let few = read_csv("length_m,pressure_gauge_pa,force_n\n0.25,1e5,10\n0.24,2e5,12\n", &opts).unwrap();
    let err = identify(&few.points, FitOptions::default()).unwrap_err().to_string();
    assert!(err.contains("too few points"), "{err}");
    let one_pressure: Vec<BenchPoint> = (0..50)
        .map(|k| BenchPoint {
            contraction: 0.001 * k as f64,
            gauge_pressure: 3e5,
            value: 100.0 + k as f64,
        })
        .collect();
    let err = identify(&one_pressure, FitOptions::default()).unwrap_err().to_string();
    assert!(err.contains("cannot determine"), "{err}");
}

#[test]
fn start_values_name_real_parameters_of_the_fmus() {
    let id = Identification {
        options: FitOptions::default(),
        pressure_coefficients: vec![1.0, 2.0, 3.0, 4.0],
        offset_coefficients: vec![5.0, 6.0],
        residual_rms: 0.0,
        residual_max: 0.0,
        points_used: 10,
    };
    let json: serde_json::Value = serde_json::from_str(&start_values_json(&id).unwrap()).unwrap();
    common::assert_parameters_of_the_closed_loop(&json);
    assert_eq!(json["plant.muscle.b3"], 0.0, "missing degrees are zero");
    assert_eq!(json["ctrl.model.muscle.a3"], 4.0);
}
