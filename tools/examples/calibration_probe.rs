use pneumatic_robot::physics::sensors::SensorParameters;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot_tools::calibration::experiment::*;
use pneumatic_robot_tools::calibration::*;
fn main() {
    let step: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(1e-3);
    let dur: f64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(10.0);
    let closed = std::env::args().nth(3).is_some();
    let mut truth = PlantParameters::default();
    for (p, f) in [(Parameter::I1, 1.3), (Parameter::I2, 0.75), (Parameter::GravityMoment, 1.4), (Parameter::Viscous, 0.7), (Parameter::Coulomb, 1.35), (Parameter::VolumeB0, 1.2), (Parameter::VolumeB1, 0.8)] {
        let v = p.get(&truth); p.set(&mut truth, v * f);
    }
    let sensors = SensorParameters::default();
    let t = std::time::Instant::now();
    let rec = if closed {
        closed_loop_recording(&truth, &PlantParameters::default(), &sensors, &excitation_trajectory(), dur).unwrap()
    } else {
        let rows = (dur / step).round() as usize;
        let mut fe = FlowExcitation::default(); if std::env::var("NOPULSE").is_ok() { fe.pulse_factor = 0.0; }
        let flows = fe.flows(&truth, step, rows);
        open_loop_recording(&truth, &sensors, &flows, step).unwrap()
    };
    eprintln!("recording {} rows in {:.2}s", rec.len(), t.elapsed().as_secs_f64());
    let pmin = rec.p.iter().flatten().fold(f64::INFINITY, |a, b| a.min(*b));
    let pmax = rec.p.iter().flatten().fold(0.0f64, |a, b| a.max(*b));
    let dmax = rec.dx.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
    eprintln!("p in [{pmin:.0}, {pmax:.0}], |dx| max {dmax:.4e}");
    {
        use pneumatic_robot_tools::calibration::output_error::*;
        use pneumatic_robot_tools::calibration::equation_error::smooth;
        let s = smooth(&rec, &truth).unwrap();
        let init = InitialState::from_smoothed(&s);
        let sim = simulate(&truth, &sensors, &rec, &init).unwrap();
        for f in signal_fits(&rec, &sim, &sim) { eprintln!("truth sim: {} rms {:.3e} noise {:.3e}", f.name, f.rms_start, f.noise); }
        let mut init2 = init; init2.p = rec.p[0]; init2.row = 0; init2.phi = [0.0;2]; init2.omega=[0.0;2];
        let mut st = truth.clone();
        let sim = simulate(&truth, &sensors, &rec, &init2).unwrap();
        for f in signal_fits(&rec, &sim, &sim) { eprintln!("truth sim exact start: {} rms {:.3e}", f.name, f.rms_start); }
        let _ = &mut st;
    }
    let opts = CalibrationOptions { verbose: true, ..Default::default() };
    match calibrate(&rec, &opts) {
        Ok(cal) => {
            println!("{}", report::text(&cal));
            for e in &cal.estimates { println!("{} truth {:.5e} err {:+.2} %", e.parameter.name(), e.parameter.get(&truth), 100.0*(e.value/e.parameter.get(&truth)-1.0)); }
        }
        Err(e) => println!("error: {e}"),
    }
}
