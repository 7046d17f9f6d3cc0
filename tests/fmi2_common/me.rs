//! A native Model Exchange importer for the tests, through the exported C functions (the safe
//! ME methods of [`Fmu`]): an adaptive Dormand–Prince 5(4) integrator over fmi2SetTime,
//! fmi2SetContinuousStates and fmi2GetDerivatives that
//! - stops at every time event the FMU announces (`nextEventTime`),
//! - watches the event indicators after each accepted step and locates a sign change by
//!   bisection (to [`MeDriver::event_tolerance`], 1e-10 s), stopping just after it,
//! - runs the event iteration of FMI 2.0 §3.2.3 at each event (fmi2EnterEventMode, then
//!   fmi2NewDiscreteStates until no new discrete states are needed, then
//!   fmi2EnterContinuousTimeMode), and calls fmi2CompletedIntegratorStep after every step.
//!
//! By default every step starts from a fresh derivative at its start. With
//! [`Restart::OnlyWhenTold`] it reuses the last stage of the previous step (Dormand–Prince is
//! "first same as last") across an event unless the FMU reports
//! `valuesOfContinuousStatesChanged`, as importers do that restart their solver only when told
//! (the reference FMUs' fmusim resets CVODE only then).

use super::Fmu;
use pneumatic_robot::fmi2::types::fmi2Status::fmi2OK;
use pneumatic_robot::fmi2::types::*;

/// Why the integration stopped for an event.
#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    /// The event iteration after fmi2ExitInitializationMode.
    Initial,
    /// A time event announced by `nextEventTime`.
    Time,
    /// The indicators (by index) whose sign changed.
    State(Vec<usize>),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub time: f64,
    pub kind: EventKind,
    /// The event indicators just before the event (at the left end of the bisection interval).
    pub z_before: Vec<f64>,
    /// The event indicators after the event iteration.
    pub z_after: Vec<f64>,
}

/// When the driver takes a fresh derivative instead of the previous step's last stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Restart {
    /// At every step (as if the solver were restarted at every event and step).
    EveryStep,
    /// Only at an event that reports `valuesOfContinuousStatesChanged` (fmusim's rule).
    OnlyWhenTold,
    /// Never (an importer that ignores the flag: what [`Restart::OnlyWhenTold`] would do with
    /// an FMU that never reports it).
    Never,
}

/// The state of an ME simulation of one instance in continuous-time mode.
#[derive(Clone)]
pub struct MeDriver<'a> {
    pub fmu: &'a Fmu,
    pub t: f64,
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    atol: Vec<f64>,
    pub rtol: f64,
    /// The step size the error control proposes next.
    h: f64,
    pub next_time_event: Option<f64>,
    pub events: Vec<Event>,
    /// Accepted and rejected steps.
    pub steps: usize,
    pub rejected: usize,
    /// Width of the time interval a state event is located in.
    pub event_tolerance: f64,
    /// The `nextEventTime` values the FMU announced, in order (with the time they were given at).
    pub announced: Vec<(f64, f64)>,
    pub restart: Restart,
    /// The derivative at (t, x) kept from the last stage of the previous step, if it may be reused.
    kept_derivative: Option<Vec<f64>>,
    /// How many events reported `valuesOfContinuousStatesChanged`.
    pub restarts_requested: usize,
}

// Dormand–Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];

/// The 5th-order weights are the last row of A ("first same as last"); the seventh stage has none.
const B5: [f64; 7] = [A[6][0], A[6][1], A[6][2], A[6][3], A[6][4], A[6][5], 0.0];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Indicators whose sign differs between `a` and `b` (positive against not positive).
fn crossings(a: &[f64], b: &[f64]) -> Vec<usize> {
    (0..a.len()).filter(|&i| (a[i] > 0.0) != (b[i] > 0.0)).collect()
}

impl<'a> MeDriver<'a> {
    /// fmi2SetupExperiment at `t0`, the start values, initialisation, the first event
    /// iteration, and continuous-time mode.
    pub fn start(fmu: &'a Fmu, t0: f64, start_values: &[(&str, f64)], rtol: f64) -> Self {
        assert_eq!(fmu.setup_experiment(Some(rtol), t0, None), fmi2OK);
        for (name, v) in start_values {
            fmu.set_any(name, *v);
        }
        assert_eq!(fmu.enter_initialization_mode(), fmi2OK, "{:?}", fmu.errors());
        assert_eq!(fmu.exit_initialization_mode(), fmi2OK, "{:?}", fmu.errors());
        let mut nominal = vec![f64::NAN; fmu.nx()];
        assert_eq!(fmu.get_nominals(&mut nominal), fmi2OK);
        let mut d = MeDriver {
            fmu,
            t: t0,
            x: Vec::new(),
            z: Vec::new(),
            atol: nominal.iter().map(|n| rtol * n).collect(),
            rtol,
            h: 1e-5,
            next_time_event: None,
            events: Vec::new(),
            steps: 0,
            rejected: 0,
            event_tolerance: 1e-10,
            announced: Vec::new(),
            restart: Restart::EveryStep,
            kept_derivative: None,
            restarts_requested: 0,
        };
        d.event(EventKind::Initial, Vec::new(), false);
        d
    }

    /// [`Self::start`] with the restart rule `restart`.
    pub fn start_with(fmu: &'a Fmu, t0: f64, start_values: &[(&str, f64)], rtol: f64, restart: Restart) -> Self {
        let mut d = Self::start(fmu, t0, start_values, rtol);
        d.restart = restart;
        d
    }

    /// The same driver state for another instance (one restored from an FMU state of this one).
    pub fn rebind<'b>(&self, fmu: &'b Fmu) -> MeDriver<'b> {
        MeDriver {
            fmu,
            t: self.t,
            x: self.x.clone(),
            z: self.z.clone(),
            atol: self.atol.clone(),
            rtol: self.rtol,
            h: self.h,
            next_time_event: self.next_time_event,
            events: self.events.clone(),
            steps: self.steps,
            rejected: self.rejected,
            event_tolerance: self.event_tolerance,
            announced: self.announced.clone(),
            restart: self.restart,
            kept_derivative: self.kept_derivative.clone(),
            restarts_requested: self.restarts_requested,
        }
    }

    /// The event iteration (already in event mode unless `enter`), then continuous-time mode.
    pub fn event(&mut self, kind: EventKind, z_before: Vec<f64>, enter: bool) {
        let fmu = self.fmu;
        if enter {
            assert_eq!(fmu.enter_event_mode(), fmi2OK, "{:?}", fmu.errors());
        }
        let mut iterations = 0;
        loop {
            let (status, info) = fmu.new_discrete_states();
            assert_eq!(status, fmi2OK, "event at {}: {:?}", self.t, fmu.errors());
            assert_eq!(info.terminateSimulation, fmi2False);
            assert_eq!(info.nominalsOfContinuousStatesChanged, fmi2False);
            self.next_time_event = (info.nextEventTimeDefined != fmi2False).then_some(info.nextEventTime);
            if info.valuesOfContinuousStatesChanged != fmi2False {
                self.restarts_requested += 1;
                if self.restart == Restart::OnlyWhenTold {
                    self.kept_derivative = None;
                }
            }
            if let Some(te) = self.next_time_event {
                assert!(te > self.t, "the next time event {te} is not after t = {}", self.t);
                self.announced.push((self.t, te));
            }
            iterations += 1;
            assert!(iterations < 100, "the event iteration does not settle");
            if info.newDiscreteStatesNeeded == fmi2False {
                break;
            }
        }
        assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK, "{:?}", fmu.errors());
        self.x = fmu.states();
        self.z = fmu.indicators();
        self.events.push(Event {
            time: self.t,
            kind,
            z_before,
            z_after: self.z.clone(),
        });
    }

    /// The derivatives at (t, x), through the FMU.
    fn f(&self, t: f64, x: &[f64]) -> Vec<f64> {
        assert_eq!(self.fmu.set_time(t), fmi2OK, "{:?}", self.fmu.errors());
        if !x.is_empty() {
            assert_eq!(self.fmu.set_continuous_states(x), fmi2OK, "{:?}", self.fmu.errors());
        }
        self.fmu.derivatives()
    }

    /// One Dormand–Prince step of size h from (t, x) with k1 = f(t, x): the 5th-order
    /// solution, the error estimate (5th minus 4th order) and the last stage, f(t + h, x5).
    fn rk45(&self, t: f64, x: &[f64], h: f64, k1: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = x.len();
        let mut k: Vec<Vec<f64>> = vec![k1.to_vec()];
        for s in 1..7 {
            let xs: Vec<f64> = (0..n)
                .map(|i| x[i] + h * (0..s).map(|j| A[s][j] * k[j][i]).sum::<f64>())
                .collect();
            k.push(self.f(t + C[s] * h, &xs));
        }
        let x5: Vec<f64> = (0..n)
            .map(|i| x[i] + h * (0..7).map(|j| B5[j] * k[j][i]).sum::<f64>())
            .collect();
        let err: Vec<f64> = (0..n)
            .map(|i| h * (0..7).map(|j| (B5[j] - B4[j]) * k[j][i]).sum::<f64>())
            .collect();
        // The last row of A is B5: the seventh stage is the derivative at the step's end.
        let last = k.pop().unwrap_or_default();
        (x5, err, last)
    }

    /// The event indicators at (t, x).
    fn indicators_at(&self, t: f64, x: &[f64]) -> Vec<f64> {
        assert_eq!(self.fmu.set_time(t), fmi2OK);
        if !x.is_empty() {
            assert_eq!(self.fmu.set_continuous_states(x), fmi2OK);
        }
        self.fmu.indicators()
    }

    /// Leaves the FMU at the driver's (t, x), e.g. for reading outputs.
    fn sync(&self) {
        assert_eq!(self.fmu.set_time(self.t), fmi2OK);
        if !self.x.is_empty() {
            assert_eq!(self.fmu.set_continuous_states(&self.x), fmi2OK);
        }
    }

    /// Integrates to `t_end`, handling every event on the way (a time event at `t_end`
    /// included); the FMU is left at `t_end` in continuous-time mode.
    pub fn advance_to(&mut self, t_end: f64) {
        let scale = |t: f64| 1e-12 * t.abs().max(1.0);
        while self.t < t_end - scale(t_end) {
            let (t_stop, time_event) = match self.next_time_event {
                Some(te) if te <= t_end + scale(t_end) => (te, true),
                _ => (t_end, false),
            };
            if t_stop - self.t <= scale(t_stop) {
                // A time event at the current time (within rounding).
                self.t = self.t.max(t_stop);
                self.sync();
                self.event(EventKind::Time, self.z.clone(), true);
                continue;
            }
            self.step_towards(t_stop, time_event);
        }
        self.t = self.t.max(t_end);
        // A time event exactly at t_end is handled now, so the outputs are those after it.
        if let Some(te) = self.next_time_event {
            if (te - self.t).abs() <= scale(te) {
                self.sync();
                self.event(EventKind::Time, self.z.clone(), true);
            }
        }
        self.sync();
    }

    /// One accepted step towards `t_stop` (reached exactly when the step gets there), or a
    /// rejected one; a state event ends the step at the located event.
    fn step_towards(&mut self, t_stop: f64, time_event: bool) {
        let n = self.x.len();
        let remaining = t_stop - self.t;
        let reaches = self.h >= remaining;
        let h = if reaches { remaining } else { self.h };
        let k1 = match (&self.kept_derivative, self.restart) {
            (Some(k), Restart::OnlyWhenTold | Restart::Never) => k.clone(),
            _ => self.f(self.t, &self.x),
        };
        let (x1, err, last) = if n == 0 {
            (Vec::new(), Vec::new(), Vec::new())
        } else {
            self.rk45(self.t, &self.x, h, &k1)
        };
        let norm = (0..n)
            .map(|i| err[i].abs() / (self.atol[i] + self.rtol * self.x[i].abs().max(x1[i].abs())))
            .fold(0.0, f64::max);
        let factor = if norm == 0.0 {
            5.0
        } else {
            (0.9 * norm.powf(-0.2)).clamp(0.2, 5.0)
        };
        if norm > 1.0 {
            self.rejected += 1;
            self.h = h * factor;
            assert!(self.h > 1e-14, "step size underflow at t = {}", self.t);
            return;
        }
        self.steps += 1;
        if !reaches || factor < 1.0 {
            self.h = h * factor;
        }
        let t1 = if reaches { t_stop } else { self.t + h };
        let z1 = self.indicators_at(t1, &x1);
        let crossed = crossings(&self.z, &z1);
        if !crossed.is_empty() {
            // Bisection on the step length: x(θ) is one step of length θ from (t, x).
            let (mut lo, mut hi) = (0.0, h);
            let mut z_lo = self.z.clone();
            let (mut x_hi, mut z_hi) = (x1, z1);
            while hi - lo > self.event_tolerance {
                let mid = 0.5 * (lo + hi);
                let (xm, _, _) = self.rk45(self.t, &self.x, mid, &k1);
                let zm = self.indicators_at(self.t + mid, &xm);
                if crossings(&self.z, &zm).is_empty() {
                    (lo, z_lo) = (mid, zm);
                } else {
                    (hi, x_hi, z_hi) = (mid, xm, zm);
                }
            }
            let which = crossings(&self.z, &z_hi);
            self.t += hi;
            self.x = x_hi;
            // A located state event always restarts (the step was cut).
            self.kept_derivative = None;
            self.sync();
            let (status, enter, terminate) = self.fmu.completed_integrator_step();
            assert_eq!((status, terminate), (fmi2OK, fmi2False));
            let _ = enter; // the state event is entered anyway
            self.event(EventKind::State(which), z_lo, true);
            return;
        }
        self.t = t1;
        self.x = x1;
        self.z = z1;
        self.kept_derivative = (n > 0).then_some(last);
        self.sync();
        let (status, enter, terminate) = self.fmu.completed_integrator_step();
        assert_eq!((status, enter, terminate), (fmi2OK, fmi2False, fmi2False));
        if reaches && time_event {
            self.event(EventKind::Time, self.z.clone(), true);
        }
    }

    /// The events of a kind.
    pub fn state_events(&self) -> Vec<&Event> {
        self.events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::State(_)))
            .collect()
    }
}
