//! The experiment and its communication steps: the experiment's start and stop times and the
//! checks a communication step passes before the model advances (each standard's boundary
//! maps its own calls onto these).

use super::instance::{first_non_finite, fmt_real, Instance};
use super::logging::ModelLogAdapter;
use crate::fmi::model::FmuModel;

/// Relative tolerance on the communication point: masters that add up step sizes carry
/// rounding error, which is accepted; a real mismatch is refused.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Largest communication step accepted (s). The controller and the closed loop run every
/// `ctrl.Ts` sample inside a step, so an absurd step (1e300 s) would never return; 1000 s are
/// 1e7 samples, a few seconds of the controller and about 20 s of the closed loop, which is the
/// most one call should cost.
pub const MAX_COMMUNICATION_STEP: f64 = 1e3;

/// Checks a step from the master's `t` by `h` against the instance's time `now` and the stop
/// time; returns the step's end.
fn checked_step_end(now: f64, t: f64, h: f64, stop_time: Option<f64>) -> Result<f64, String> {
    if !(h.is_finite() && h > 0.0) {
        return Err(format!(
            "communication step size {} must be positive and finite",
            fmt_real(h)
        ));
    }
    if h > MAX_COMMUNICATION_STEP {
        return Err(format!(
            "communication step size {} s exceeds the largest supported step of {MAX_COMMUNICATION_STEP} s",
            fmt_real(h)
        ));
    }
    if !t.is_finite() || (t - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
        return Err(format!(
            "communication point {} does not match the instance's time {} (the FMU cannot go back or skip time without restoring an FMU state)",
            fmt_real(t),
            fmt_real(now)
        ));
    }
    let end = t + h;
    if end <= t {
        return Err(format!(
            "communication step size {} is too small to advance the time {}",
            fmt_real(h),
            fmt_real(t)
        ));
    }
    if let Some(stop) = stop_time {
        if end > stop + TIME_TOLERANCE * stop.abs().max(end.abs()).max(1.0) {
            return Err(format!(
                "the step to t = {end} goes past the stop time {stop} of the experiment"
            ));
        }
    }
    Ok(end)
}

impl<M: FmuModel> Instance<M> {
    /// The experiment's start and (optional) stop time.
    pub(super) fn setup(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<(), String> {
        if !start_time.is_finite() {
            return Err(format!("start time {start_time} is not finite"));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return Err(format!(
                    "stop time {stop} must be finite and not before the start time {start_time}"
                ));
            }
        }
        let sim = &mut self.data;
        sim.start_time = start_time;
        sim.stop_time = stop_time;
        sim.time = start_time;
        sim.earliest_settable_time = start_time;
        sim.last_completed_step_time = start_time;
        sim.needs_initialization = true;
        Ok(())
    }

    /// A communication step from `t` by `h`, with the inputs held.
    pub(super) fn step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let end = checked_step_end(self.data.time, t, h, self.data.stop_time)?;
        if self.data.needs_initialization {
            self.initialize()?;
        }
        let sim = &mut self.data;
        // Outputs that depend on inputs set since the last step are rewritten by the step
        // itself: nothing to bring up to date first.
        sim.inputs_changed = false;
        let model = sim.model.as_mut().ok_or("the model is not initialised")?;
        model
            .do_step(&mut sim.values, t, h, &mut ModelLogAdapter(&self.logger))
            .map_err(|e| e.to_string())?;
        sim.time = end;
        if let Some(v) = first_non_finite(M::declaration(), &sim.values) {
            return Err(format!("{} became non-finite at t = {}", v.name, sim.time));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_of_the_communication_point_is_accepted_and_real_mismatches_are_not() {
        // A master's sum of 1000 steps of 1e-3 s is 1.0000000000000007, not 1.
        let summed: f64 = (0..1000).map(|_| 1e-3).sum();
        assert_eq!(checked_step_end(1.0, summed, 1e-3, None), Ok(summed + 1e-3));
        assert!(checked_step_end(1.0, 1.0 + 1e-6, 1e-3, None).is_err());
        assert!(checked_step_end(0.0, 0.0, 0.0, None).is_err());
        assert!(checked_step_end(0.0, 0.0, f64::NAN, None).is_err());
        assert!(checked_step_end(0.0, 0.0, 2e3, None).is_err());
        assert!(checked_step_end(1e17, 1e17, 1.0, None).is_err(), "1e17 + 1 == 1e17");
        assert!(checked_step_end(0.0, 0.0, 1.0, Some(0.5)).is_err());
        assert_eq!(checked_step_end(0.0, 0.0, 0.5, Some(0.5)), Ok(0.5));
    }
}
