//! The closed loop of plant and controller: the controller samples at `t_k = k·ctrl.Ts` with
//! the plant's sampled, noisy, delayed measurements and holds its mass flows until the next
//! sample; the plant is integrated between samples. No FMI here.

use super::plant::{PlantSetup, PlantSimulation};
use crate::control::controller::{Controller, ControllerOutputs, ControllerSettings, Measurements};
use crate::control::trajectory::TrajectorySettings;
use crate::numerics::isa::{self, Isa};
use crate::numerics::sample_grid::SampleGrid;
use crate::physics::sensors::SensorParameters;
use crate::physics::PlantParameters;
use serde::{Deserialize, Serialize};

/// Plant and controller coupled by sampling, with no FMI in sight (also used by native drivers
/// and benchmarks).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ClosedLoopSimulation {
    pub plant: PlantSimulation,
    pub controller: Controller,
    /// Index k of the next controller sample at `k·Ts`.
    next_sample: u64,
    /// Flows commanded by the last sample.
    pub mdot: [f64; 3],
}

impl ClosedLoopSimulation {
    pub fn new(plant: PlantSimulation, controller: Controller) -> Self {
        let next_sample = SampleGrid::new(controller.settings.ts).first_at_or_after(plant.time);
        Self {
            plant,
            controller,
            next_sample,
            mdot: [0.0; 3],
        }
    }

    /// A closed loop started at `start_time` from its parts' settings: the plant in its
    /// initial state (with [`PlantSetup::closed_loop`], the FMU's one fixed step per sample),
    /// the controller initialised on the plant's first measurement (with `phi_ref = 0`). For native drivers, tests and tools; the FMU does the same from its
    /// variables.
    pub fn from_settings(
        plant: (PlantParameters, SensorParameters, PlantSetup),
        controller: (PlantParameters, ControllerSettings, TrajectorySettings),
        start_time: f64,
    ) -> Result<Self, String> {
        let (params, sensors, mut setup) = plant;
        let (model, settings, trajectory) = controller;
        // A fixed step is one controller sample long (as in the FMU), unless given.
        if !setup.integrator.max_step.is_finite() {
            setup.integrator.max_step = settings.ts;
        }
        let plant = PlantSimulation::new(params, sensors, setup, start_time)?;
        let m = plant.measured_at(start_time);
        let first = Measurements {
            dx: m.dx,
            p: m.p,
            phi_ref: [0.0; 2],
        };
        let controller = Controller::new(model, settings, trajectory, &first)?;
        Ok(Self::new(plant, controller))
    }

    /// The controller's sampling instants (ctrl.Ts is tunable only before initialisation).
    fn grid(&self) -> SampleGrid {
        SampleGrid::new(self.controller.settings.ts)
    }

    fn sample_time(&self) -> f64 {
        self.grid().time(self.next_sample)
    }

    /// What the controller sees at `t`: the plant's measured signals and the reference input.
    pub fn measurements(&self, t: f64, phi_ref: [f64; 2]) -> Measurements {
        let s = self.plant.measured_at(t);
        Measurements {
            dx: s.dx,
            p: s.p,
            phi_ref,
        }
    }

    /// Runs the controller samples due at the plant's current time (`k·Ts` within rounding of
    /// it) on the measurements at their instants, and holds the flows they command.
    #[inline(always)]
    fn sample_if_due(&mut self, phi_ref: [f64; 2], on_sample: &mut impl FnMut(f64, &ControllerOutputs)) {
        while !self.grid().before(self.plant.time, self.sample_time()) {
            let t = self.sample_time();
            let m = self.measurements(t, phi_ref);
            let out = self.controller.sample(t, &m);
            self.mdot = out.mdot;
            on_sample(t, &out);
            self.next_sample += 1;
        }
    }

    /// Model Exchange (docs/model.md §9): at a time event, the sensor samples due now, then the
    /// controller samples due now (the order of the co-simulation loop, so both interfaces
    /// sample at the same instants on the same values).
    pub fn update_discrete_states(&mut self, phi_ref: [f64; 2], mut on_sample: impl FnMut(f64, &ControllerOutputs)) {
        self.plant.take_due_samples();
        self.sample_if_due(phi_ref, &mut on_sample);
    }

    /// Model Exchange: the next time event (a sensor sample or a controller sample).
    pub fn next_event_time(&self) -> f64 {
        let controller = self.sample_time();
        match self.plant.next_sensor_event() {
            Some(sensor) if self.grid().before(sensor, controller) => sensor,
            _ => controller,
        }
    }

    /// Runs the loop to `t_end`; `on_sample` sees every controller sample (for logging).
    pub fn advance(
        &mut self,
        t_end: f64,
        phi_ref: [f64; 2],
        on_sample: impl FnMut(f64, &ControllerOutputs),
    ) -> Result<(), String> {
        self.advance_with(Isa::Detected, t_end, phi_ref, on_sample)
    }

    /// [`Self::advance`] with the compilation of the loop chosen (see [`crate::numerics::isa`];
    /// the results are the same).
    pub fn advance_with(
        &mut self,
        isa: Isa,
        t_end: f64,
        phi_ref: [f64; 2],
        on_sample: impl FnMut(f64, &ControllerOutputs),
    ) -> Result<(), String> {
        let mut on_sample = on_sample;
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Detected && isa::has_avx() {
            // SAFETY: the processor has AVX, checked just above.
            return unsafe { self.advance_avx(t_end, phi_ref, &mut on_sample) };
        }
        self.advance_inline(t_end, phi_ref, &mut on_sample, false)
    }

    /// The loop compiled for AVX (see [`crate::numerics::isa`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn advance_avx(
        &mut self,
        t_end: f64,
        phi_ref: [f64; 2],
        on_sample: &mut dyn FnMut(f64, &ControllerOutputs),
    ) -> Result<(), String> {
        self.advance_inline(t_end, phi_ref, on_sample, true)
    }

    /// The loop; `avx`: whether this is the AVX compilation (the plant's evaluation is then
    /// called in its AVX form).
    #[inline(always)]
    fn advance_inline(
        &mut self,
        t_end: f64,
        phi_ref: [f64; 2],
        mut on_sample: impl FnMut(f64, &ControllerOutputs),
        avx: bool,
    ) -> Result<(), String> {
        let ts = self.controller.settings.ts;
        if ts.is_nan() || ts < 1e-6 {
            return Err(format!("ctrl.Ts = {ts} s is below 1e-6 s"));
        }
        // Sample instants k·Ts and the master's times differ by rounding that grows with t.
        let grid = self.grid();
        while grid.before(self.plant.time, t_end) {
            self.sample_if_due(phi_ref, &mut on_sample);
            let target = self.sample_time().min(t_end);
            self.plant.advance_inline(target, self.mdot, avx)?;
        }
        // The loop stops within the grid's tolerance of t_end; what is left is integrated (or,
        // below rounding, just reached), so the plant ends exactly at t_end.
        self.plant.advance_inline(t_end, self.mdot, avx)
    }
}
