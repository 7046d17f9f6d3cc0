//! The simulated plant: parameters, continuous state, integrator and sensors, advanced
//! between communication points or controller samples (docs/model.md §3.3–§3.5). No FMI here: the FMUs
//! in `crate::models` wire this to their variables.

use super::equilibrium::equilibrium_pressures;
use super::sensors::SensorChain;
use crate::numerics::embedded_rk::{AcceptedStep, EmbeddedRk, RightHandSide, StepObserver, Tolerances};
use crate::numerics::fixed_step::{FixedStepMethod, StageFunction};
use crate::numerics::isa::Isa;
use crate::physics::kinematics::{sensor_lengths, sensor_zero_lengths, Rotation};
use crate::physics::plant::{Evaluation, Plant, StateVector, STATE_DIM};
use crate::physics::sensors::{Sample, SensorParameters};
use crate::physics::PlantParameters;
use serde::{Deserialize, Serialize};

/// Settings of the plant FMU that are not physics: initial state and integrator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantSetup {
    pub phi_start: [f64; 2],
    pub equilibrium_start: bool,
    pub equilibrium_mean_force: f64,
    pub p_start: [f64; 3],
    pub rtol: f64,
    pub integrator: Integrator,
}

impl PlantSetup {
    /// The closed loop's defaults: as the plant's, with one fixed step per controller sample
    /// (its length, `ctrl.Ts`, is set when the loop is put together).
    pub fn closed_loop() -> Self {
        let mut setup = Self::default();
        setup.integrator.fixed_step = true;
        setup
    }
}

/// How [`PlantSimulation::advance`] integrates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Integrator {
    /// false: Dormand–Prince 5(4) with error control at `rtol` (the plant FMU: its inputs are
    /// held over a communication step that may span many time constants). true: `method` in
    /// equal steps of at most `max_step`, ending at every sensor sample and at the end of
    /// every advance (the closed loop: one step per controller sample; its input changes at
    /// every sample, so no adaptive step could be longer).
    pub fixed_step: bool,
    pub method: FixedStepMethod,
    /// Longest fixed step, s (the closed loop sets it to `ctrl.Ts`).
    pub max_step: f64,
}

impl Default for Integrator {
    fn default() -> Self {
        Self {
            fixed_step: false,
            method: FixedStepMethod::Ralston3,
            max_step: f64::INFINITY,
        }
    }
}

impl Default for PlantSetup {
    fn default() -> Self {
        Self {
            phi_start: [0.0; 2],
            equilibrium_start: true,
            equilibrium_mean_force: 50.0,
            p_start: [1e5; 3],
            rtol: 1e-6,
            integrator: Integrator::default(),
        }
    }
}

/// An error unless every start pressure lies in the range the valves can reach (docs/model.md
/// §3.3, SPEC §7): from the exhaust `plant.p_min` (the atmosphere the valves vent to) to the supply
/// `plant.p_max`. A start outside it is numerically fine but physically impossible: above the
/// supply no valve could have filled the muscle, and the forces it gives drive the plate through
/// its end stops. `message(i, p, bound)` words the error for muscle `i + 1` at pressure `p`,
/// `bound` saying which limit it crosses.
fn check_start_pressures(
    params: &PlantParameters,
    pressures: &[f64; 3],
    message: impl Fn(usize, f64, String) -> String,
) -> Result<(), String> {
    let (low, high) = (params.valve.p_min, params.valve.p_max);
    for (i, &p) in pressures.iter().enumerate() {
        let bound = if !p.is_finite() {
            "not a finite pressure".to_string()
        } else if p < low {
            format!(
                "below the exhaust (atmospheric) pressure plant.p_min = {}, the lowest a vented muscle reaches",
                pressure_text(low)
            )
        } else if p > high {
            format!(
                "above the supply pressure plant.p_max = {}, the highest the valve can fill a muscle to",
                pressure_text(high)
            )
        } else {
            continue;
        };
        return Err(message(i, p, bound));
    }
    Ok(())
}

/// An absolute pressure as the messages give it: in Pa as set, and in bar for the reader.
fn pressure_text(p: f64) -> String {
    format!("{p} Pa ({:.3} bar)", p / 1e5)
}

/// Nominal magnitudes of the states; the absolute tolerance of each is `rtol` times this, so
/// one relative tolerance sets the accuracy of angles, rates and pressures alike.
pub const STATE_NOMINAL: StateVector = [0.01, 0.01, 1.0, 1.0, 1e5, 1e5, 1e5];

/// The simulated plant: parameters, continuous state, integrator and sensors.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlantSimulation {
    /// The physics with its parameters.
    pub model: Plant,
    pub setup: PlantSetup,
    pub time: f64,
    pub state: StateVector,
    pub solver: EmbeddedRk<STATE_DIM>,
    pub sensors: SensorChain,
    /// Potentiometer lengths at phi = 0, the zero of `dX`.
    sensor_zero: [f64; 2],
    /// The model evaluated at the current state (the integrator's last, first-same-as-last
    /// evaluation), reused to restart the next step and for the outputs. Part of the FMU state
    /// so a restored state continues bit-identically.
    last_evaluation: Option<LastEvaluation>,
}

/// An evaluation and where it was made (and with which rotation at the state's angles: the
/// integrator's comes from a nearby one, see [`Rotation::near`], and the next step and the
/// sensor outputs start from it).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct LastEvaluation {
    x: StateVector,
    mdot: [f64; 3],
    rotation: Rotation,
    evaluation: Evaluation,
}

impl LastEvaluation {
    /// A new evaluation at `x` for the flows `mdot` (`avx`: as for [`evaluation`]).
    #[inline(always)]
    fn new(avx: bool, model: &Plant, x: &StateVector, mdot: [f64; 3]) -> Self {
        let rotation = Rotation::new([x[0], x[1]]);
        let mut fresh = Self {
            x: *x,
            mdot,
            rotation,
            evaluation: Evaluation::default(),
        };
        evaluation(&mut fresh.evaluation, avx, model, &rotation, x, &mdot);
        fresh
    }
}

impl PlantSimulation {
    /// A plant at `start_time` in the initial state of docs/model.md §3.5.
    pub fn new(
        params: PlantParameters,
        sensor_params: SensorParameters,
        setup: PlantSetup,
        start_time: f64,
    ) -> Result<Self, String> {
        params.validate()?;
        sensor_params.validate()?;
        if !(setup.rtol.is_finite() && setup.rtol > 0.0 && setup.rtol < 1.0) {
            return Err(format!("plant.solver.rtol = {} must lie in (0, 1)", setup.rtol));
        }
        let integrator = setup.integrator;
        if integrator.fixed_step && !(integrator.max_step.is_finite() && integrator.max_step > 0.0) {
            return Err(format!(
                "fixed integration step {} s must be positive",
                integrator.max_step
            ));
        }
        if setup
            .phi_start
            .iter()
            .any(|p| !p.is_finite() || p.abs() > params.stop.phi_stop)
        {
            return Err(format!(
                "plant.phi_start = {:?} must lie within the end stops ±{}",
                setup.phi_start, params.stop.phi_stop
            ));
        }
        let pressures = if setup.equilibrium_start {
            if !(setup.equilibrium_mean_force.is_finite() && setup.equilibrium_mean_force > 0.0) {
                return Err(format!(
                    "plant.init.F_mean = {} must be positive",
                    setup.equilibrium_mean_force
                ));
            }
            let pressures = equilibrium_pressures(&params, setup.phi_start, setup.equilibrium_mean_force)?;
            check_start_pressures(&params, &pressures, |i, p, bound| {
                format!(
                    "plant.init.F_mean = {} N: holding plant.phi_start = {:?} rad at rest needs p[{}] = {}, {bound}; \
                     lower plant.init.F_mean, or start from plant.p_start with plant.init.equilibrium = false",
                    setup.equilibrium_mean_force,
                    setup.phi_start,
                    i + 1,
                    pressure_text(p)
                )
            })?;
            pressures
        } else {
            check_start_pressures(&params, &setup.p_start, |i, p, bound| {
                format!("plant.p_start[{}] = {}: {bound}", i + 1, pressure_text(p))
            })?;
            setup.p_start
        };
        let state = [
            setup.phi_start[0],
            setup.phi_start[1],
            0.0,
            0.0,
            pressures[0],
            pressures[1],
            pressures[2],
        ];
        let tolerances = Tolerances {
            rtol: setup.rtol,
            atol: STATE_NOMINAL.map(|n| n * setup.rtol),
        };
        let sensor_zero = sensor_zero_lengths(&params.geometry);
        let mut plant = Self {
            sensors: SensorChain::new(sensor_params, start_time),
            model: Plant::new(params),
            setup,
            time: start_time,
            state,
            solver: EmbeddedRk::new(tolerances),
            sensor_zero,
            last_evaluation: None,
        };
        if plant.sensors.is_continuous() {
            // Nothing sampled: the measured values are the true ones at every instant.
        } else if plant
            .sensors
            .grid()
            .same_instant(plant.sensors.next_sample_time(), start_time)
        {
            plant.sample(&state);
        } else {
            plant.sensors.seed_initial_reading(
                start_time,
                plant.true_sensor_values(&state),
                [state[4], state[5], state[6]],
            );
        }
        Ok(plant)
    }

    pub fn params(&self) -> &PlantParameters {
        &self.model.params
    }

    pub fn true_sensor_values(&self, x: &StateVector) -> [f64; 2] {
        sensor_changes(self.params(), &self.sensor_zero, x)
    }

    fn sample(&mut self, x: &StateVector) {
        let dx = self.true_sensor_values(x);
        self.sensors.take_sample(dx, [x[4], x[5], x[6]]);
    }

    /// Integrates from the current time to `t_end` with the flows `mdot` held constant,
    /// sampling the sensors at every `t_k` passed on the way.
    pub fn advance(&mut self, t_end: f64, mdot: [f64; 3]) -> Result<(), String> {
        self.advance_with(Isa::Detected, t_end, mdot)
    }

    /// [`Self::advance`] with the compilation of the integration chosen (see
    /// [`crate::numerics::isa`]; the results are the same).
    pub fn advance_with(&mut self, isa: Isa, t_end: f64, mdot: [f64; 3]) -> Result<(), String> {
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Detected && crate::numerics::isa::has_avx() {
            // SAFETY: the processor has AVX, checked just above.
            return unsafe { self.advance_avx(t_end, mdot) };
        }
        self.advance_inline(t_end, mdot, false)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn advance_avx(&mut self, t_end: f64, mdot: [f64; 3]) -> Result<(), String> {
        self.advance_inline(t_end, mdot, true)
    }

    /// [`Self::advance`] compiled into its caller (the closed loop's AVX compilation); `avx`:
    /// whether the caller runs the AVX compilation, whose model evaluation it then calls.
    #[inline(always)]
    pub(crate) fn advance_inline(&mut self, t_end: f64, mdot: [f64; 3], avx: bool) -> Result<(), String> {
        // An interval below rounding of the time itself (sample instants k·Ts against the
        // master's sums of steps) is already reached. (Not the sample grid's "same instant":
        // this asks whether there is an interval to integrate at all.)
        if t_end - self.time <= 1e-12 * self.time.abs().max(1.0) {
            self.time = self.time.max(t_end);
            return Ok(());
        }
        let integrator = self.setup.integrator;
        if integrator.fixed_step {
            self.advance_fixed_step(t_end, mdot, integrator.method, integrator.max_step, avx);
            return Ok(());
        }
        let Self {
            model,
            solver,
            sensors,
            state,
            sensor_zero,
            last_evaluation,
            ..
        } = self;
        let sampled = !sensors.is_continuous();
        if sampled {
            sensors.skip_unobservable(t_end);
        }
        // The derivative at the start: the last evaluation, brought to the new flows in place
        // (no copy: an evaluation is 60 numbers), or a new one.
        if !last_evaluation.as_ref().is_some_and(|c| c.x == *state) {
            *last_evaluation = None;
        }
        let cache = last_evaluation.get_or_insert_with(|| LastEvaluation::new(avx, model, state, mdot));
        if cache.mdot != mdot {
            model.update_flows(&mut cache.evaluation, state, &mdot);
            cache.mdot = mdot;
        }
        let start_derivative = cache.evaluation.derivative;
        let (base, base_rotation) = ([state[0], state[1]], cache.rotation);
        let mut rhs = RecordingRhs {
            model,
            mdot,
            avx,
            base,
            base_rotation,
            latest: cache,
        };
        solver
            .integrate_from(
                self.time,
                t_end,
                state,
                Some(start_derivative),
                &mut rhs,
                SensorSampler {
                    model,
                    sensors,
                    sensor_zero,
                    sampled,
                    base,
                    base_rotation,
                },
            )
            .map_err(|e| format!("plant integration failed: {e}"))?;
        // The integrator's last evaluation is the first-same-as-last one at the final state
        // (the cache says where it was made, so it is never taken for another state).
        self.time = t_end;
        Ok(())
    }

    /// [`Self::advance`] with a fixed-step method: each interval between sensor samples (or
    /// to `t_end`) in the fewest equal steps of at most `max_step`.
    #[inline(always)]
    fn advance_fixed_step(&mut self, t_end: f64, mdot: [f64; 3], method: FixedStepMethod, max_step: f64, avx: bool) {
        let Self {
            model,
            sensors,
            state,
            sensor_zero,
            last_evaluation,
            time,
            solver,
            ..
        } = self;
        let sampled = !sensors.is_continuous();
        if sampled {
            sensors.skip_unobservable(t_end);
        }
        let mut t = *time;
        while t < t_end {
            // The next sensor sample within (t, t_end), or t_end.
            let next_sample = sensors.next_sample_time();
            let t_next = if sampled && sensors.grid().before(next_sample, t_end) && next_sample > t {
                next_sample
            } else {
                t_end
            };
            let interval = t_next - t;
            // A millionth of a step of rounding in the ratio does not cost a step.
            let steps = ((interval / max_step) * (1.0 - 1e-6)).ceil().max(1.0);
            let h = interval / steps;
            let mut base = [state[0], state[1]];
            let mut base_rotation = Rotation::new(base);
            for step in 0..steps as u64 {
                if step > 0 {
                    base = [state[0], state[1]];
                    base_rotation = Rotation::new(base);
                }
                let mut f = Stage {
                    avx,
                    model,
                    base,
                    base_rotation,
                    mdot,
                };
                *state = method.step(&mut f, state, h);
                // The same counters as the adaptive integrator's, for benchmarks.
                solver.statistics.rhs_evaluations += u64::from(method.stages());
                solver.statistics.accepted_steps += 1;
            }
            t = t_next;
            if sampled && !sensors.grid().before(t, sensors.next_sample_time()) {
                let rotation = base_rotation.near(base, [state[0], state[1]]);
                let lengths = sensor_lengths(&model.params.geometry, &rotation);
                let dx = [lengths[0] - sensor_zero[0], lengths[1] - sensor_zero[1]];
                while !sensors.grid().before(t, sensors.next_sample_time()) {
                    sensors.take_sample(dx, [state[4], state[5], state[6]]);
                }
            }
        }
        *last_evaluation = None;
        *time = t_end;
    }

    /// The model evaluated at the current state for the flows `mdot`: the last evaluation when
    /// it was made there with these flows, otherwise a new one, kept for the next request
    /// (a Model Exchange solver asks for derivatives, event indicators and outputs at the
    /// same point).
    pub fn evaluation(&mut self, mdot: &[f64; 3]) -> &Evaluation {
        let Self {
            model,
            state,
            last_evaluation,
            ..
        } = self;
        if !last_evaluation
            .as_ref()
            .is_some_and(|c| c.x == *state && c.mdot == *mdot)
        {
            *last_evaluation = None;
        }
        &last_evaluation
            .get_or_insert_with(|| LastEvaluation::new(false, model, state, *mdot))
            .evaluation
    }

    /// [`Self::true_sensor_values`] at the current state, from the rotation of the last
    /// evaluation when it was made there.
    #[inline(always)]
    pub fn current_sensor_values(&self) -> [f64; 2] {
        let x = &self.state;
        let rotation = match &self.last_evaluation {
            Some(c) if c.x == *x => c.rotation,
            _ => Rotation::new([x[0], x[1]]),
        };
        let lengths = sensor_lengths(&self.model.params.geometry, &rotation);
        [lengths[0] - self.sensor_zero[0], lengths[1] - self.sensor_zero[1]]
    }

    /// What the sensors show at `t` (the current time, or a sample instant within its
    /// rounding): the sampled, noisy, delayed values, or for continuous sensors the true values
    /// at the current state.
    #[inline(always)]
    pub fn measured_at(&self, t: f64) -> Sample {
        if self.sensors.is_continuous() {
            let x = &self.state;
            Sample {
                time: self.time,
                dx: self.current_sensor_values(),
                p: [x[4], x[5], x[6]],
            }
        } else {
            self.sensors.measured(t)
        }
    }

    /// Model Exchange (docs/model.md §9): takes the sensor samples due at the current time from the
    /// current state, which the importer's solver has brought to this time event.
    pub fn take_due_samples(&mut self) {
        if self.sensors.is_continuous() {
            return;
        }
        let state = self.state;
        while !self.sensors.grid().before(self.time, self.sensors.next_sample_time()) {
            self.sample(&state);
        }
    }

    /// Model Exchange: the next time event of the sensors (none for continuous sensors).
    pub fn next_sensor_event(&self) -> Option<f64> {
        (!self.sensors.is_continuous()).then(|| self.sensors.next_event_after(self.time))
    }

    /// Replaces the physical parameters (tunable ones changed between steps).
    pub fn set_params(&mut self, params: PlantParameters) {
        self.model = Plant::new(params);
        self.last_evaluation = None;
    }
}

/// The adaptive integrator's right-hand side: the model with the flows held, keeping its
/// latest evaluation (at the end of the last step: first same as last). The stages' angles
/// lie within h·|omega| of the advance's start, so their rotations come from the start's by
/// the addition theorems ([`Rotation::near`]); farther than that allows, the base moves.
struct RecordingRhs<'a> {
    avx: bool,
    model: &'a Plant,
    mdot: [f64; 3],
    base: [f64; 2],
    base_rotation: Rotation,
    /// The latest evaluation and where it was made (written in place: a copy of the
    /// evaluation per stage cost a tenth of the evaluation itself).
    latest: &'a mut LastEvaluation,
}

impl RecordingRhs<'_> {
    #[inline(always)]
    fn rotation(&mut self, phi: [f64; 2]) -> Rotation {
        match self.base_rotation.try_near(self.base, phi) {
            Some(rotation) => rotation,
            None => {
                self.base = phi;
                self.base_rotation = Rotation::new(phi);
                self.base_rotation
            }
        }
    }
}

impl RightHandSide<STATE_DIM> for &mut RecordingRhs<'_> {
    /// A stage: the derivative alone (writing out a whole evaluation per stage cost 50
    /// instructions, a tenth of it).
    #[inline(always)]
    fn derivative(&mut self, _t: f64, x: &StateVector) -> StateVector {
        let rotation = self.rotation([x[0], x[1]]);
        derivative(self.avx, self.model, &rotation, x, &self.mdot)
    }

    /// A step's end: the whole evaluation, kept.
    #[inline(always)]
    fn end_derivative(&mut self, _t: f64, x: &StateVector) -> StateVector {
        let rotation = self.rotation([x[0], x[1]]);
        let latest = &mut *self.latest;
        evaluation(&mut latest.evaluation, self.avx, self.model, &rotation, x, &self.mdot);
        latest.x = *x;
        latest.rotation = rotation;
        latest.evaluation.derivative
    }
}

// The model evaluation, compiled once per instruction set and called from every stage: inlined
// into each of an integrator step's stages it made the library 1 MB larger.

/// The full evaluation (outputs included), for the adaptive integrator's cache.
#[inline(always)]
fn evaluation(out: &mut Evaluation, avx: bool, model: &Plant, rotation: &Rotation, x: &StateVector, mdot: &[f64; 3]) {
    #[cfg(target_arch = "x86_64")]
    if avx {
        // SAFETY: `avx` is true only inside the AVX compilation, entered after detection.
        return unsafe { evaluation_avx(out, model, rotation, x, mdot) };
    }
    let _ = avx;
    evaluation_baseline(out, model, rotation, x, mdot)
}

#[inline(never)]
fn evaluation_baseline(out: &mut Evaluation, model: &Plant, rotation: &Rotation, x: &StateVector, mdot: &[f64; 3]) {
    *out = model.evaluate_at(rotation, x, mdot);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline(never)]
unsafe fn evaluation_avx(out: &mut Evaluation, model: &Plant, rotation: &Rotation, x: &StateVector, mdot: &[f64; 3]) {
    *out = model.evaluate_at(rotation, x, mdot);
}

/// The derivative alone (the outputs it does not need are not computed), for fixed steps.
#[inline(always)]
fn derivative(avx: bool, model: &Plant, rotation: &Rotation, x: &StateVector, mdot: &[f64; 3]) -> StateVector {
    #[cfg(target_arch = "x86_64")]
    if avx {
        // SAFETY: as for `evaluation`.
        return unsafe { derivative_avx(model, rotation, x, mdot) };
    }
    let _ = avx;
    derivative_baseline(model, rotation, x, mdot)
}

#[inline(never)]
fn derivative_baseline(model: &Plant, rotation: &Rotation, x: &StateVector, mdot: &[f64; 3]) -> StateVector {
    model.evaluate_at(rotation, x, mdot).derivative
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline(never)]
unsafe fn derivative_avx(model: &Plant, rotation: &Rotation, x: &StateVector, mdot: &[f64; 3]) -> StateVector {
    model.evaluate_at(rotation, x, mdot).derivative
}

/// Takes the sensor samples that fall inside an accepted step (the same instant as its end
/// included), interpolated between the step's ends; their rotations come from the advance's
/// start, as the stages' do.
struct SensorSampler<'a> {
    model: &'a Plant,
    sensors: &'a mut SensorChain,
    sensor_zero: &'a [f64; 2],
    sampled: bool,
    base: [f64; 2],
    base_rotation: Rotation,
}

impl StepObserver<STATE_DIM> for SensorSampler<'_> {
    #[inline(always)]
    fn accepted(&mut self, step: &AcceptedStep<'_, STATE_DIM>) {
        let sensors = &mut *self.sensors;
        while self.sampled && !sensors.grid().before(step.t1, sensors.next_sample_time()) {
            let t_k = sensors.next_sample_time();
            let x = if sensors.grid().same_instant(t_k, step.t1) {
                *step.x1
            } else {
                step.interpolate(t_k)
            };
            let rotation = self.base_rotation.near(self.base, [x[0], x[1]]);
            let lengths = sensor_lengths(&self.model.params.geometry, &rotation);
            let dx = [lengths[0] - self.sensor_zero[0], lengths[1] - self.sensor_zero[1]];
            sensors.take_sample(dx, [x[4], x[5], x[6]]);
        }
    }
}

/// One integration step's right-hand side: the model with the flows held. The stages' angles
/// lie within h·|omega| of the step's start, so their rotations come from the start's by the
/// addition theorems ([`Rotation::near`]).
struct Stage<'a> {
    avx: bool,
    model: &'a Plant,
    base: [f64; 2],
    base_rotation: Rotation,
    mdot: [f64; 3],
}

impl StageFunction<STATE_DIM> for Stage<'_> {
    #[inline(always)]
    fn derivative(&mut self, x: &StateVector) -> StateVector {
        let rotation = self.base_rotation.near(self.base, [x[0], x[1]]);
        derivative(self.avx, self.model, &rotation, x, &self.mdot)
    }
}

#[inline(always)]
fn sensor_changes(params: &PlantParameters, zero: &[f64; 2], x: &StateVector) -> [f64; 2] {
    let lengths = sensor_lengths(&params.geometry, &Rotation::new([x[0], x[1]]));
    [lengths[0] - zero[0], lengths[1] - zero[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// After every advance, what the plant reports is the model evaluated at the final state:
    /// bit for bit with the kept rotation (so the kept evaluation is the end-of-step one, not
    /// a stage's, which would be off by O(h)), and that rotation is the angles' own to a few
    /// ulp, so against `Rotation::new` the outputs agree to rounding amplified by the model's
    /// conditioning (the force characteristic's slope, 1/inertia), far below O(h).
    #[test]
    fn the_kept_evaluation_is_the_model_at_the_final_state() {
        let mut plant = PlantSimulation::new(
            PlantParameters::default(),
            SensorParameters::default(),
            PlantSetup::default(),
            0.0,
        )
        .unwrap();
        let mut saturated = 0;
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            // Filling and exhausting in turn, so the plate swings and the valves saturate.
            let phase = [0.0, 2.1, 4.2].map(|p: f64| (12.0 * t + p).sin());
            let mdot = phase.map(|s| 4e-3 * s);
            let mut baseline = plant.clone();
            baseline.advance_with(Isa::Baseline, t + 1e-3, mdot).unwrap();
            plant.advance_with(Isa::Detected, t + 1e-3, mdot).unwrap();
            assert_eq!(baseline.state, plant.state, "AVX and baseline at step {k}");
            let x = plant.state;
            let kept = *plant.evaluation(&mdot);
            let Some(cache) = &plant.last_evaluation else {
                panic!("no kept evaluation after step {k}");
            };
            assert_eq!(cache.x, x);
            let exact = plant.model.evaluate_at(&cache.rotation, &x, &mdot);
            assert_eq!(kept, exact, "step {k}");
            let new = Rotation::new([x[0], x[1]]);
            for j in 0..2 {
                assert!((cache.rotation.sin[j] - new.sin[j]).abs() <= 4.0 * f64::EPSILON);
                assert!((cache.rotation.cos[j] - new.cos[j]).abs() <= 4.0 * f64::EPSILON);
            }
            let fresh = plant.model.evaluate(&x, &mdot);
            for group in [0..2, 2..4, 4..7] {
                let scale = fresh.derivative[group.clone()]
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                for i in group {
                    let error = (kept.derivative[i] - fresh.derivative[i]).abs();
                    assert!(error <= 1e-9 * scale, "step {k}, der {i}: {error:e} of {scale:e}");
                }
            }
            let sensors = plant.current_sensor_values();
            let fresh_sensors = plant.true_sensor_values(&x);
            for j in 0..2 {
                assert!((sensors[j] - fresh_sensors[j]).abs() <= 1e-15, "step {k}, sensor {j}");
            }
            saturated += kept
                .outputs
                .mdot_effective
                .iter()
                .zip(&mdot)
                .filter(|(e, m)| e != m)
                .count();
        }
        // The test saw a valve limit (or the supply) cut a commanded flow.
        assert!(saturated > 0);
    }
}
