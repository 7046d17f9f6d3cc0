//! Desired trajectories (paper §5): an external reference smoothed by a prefilter, sines,
//! multi-sines, and point-to-point polynomial moves through waypoints.

use super::flatness::AxisReference;
use crate::physics::kinematics::sin_cos_reduced;
use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Number of components of a multi-sine, per axis.
pub const MULTISINE_COMPONENTS: usize = 3;
/// Largest number of waypoints the FMU declares.
pub const MAX_WAYPOINTS: usize = 8;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrajectoryMode {
    External = 0,
    Sine = 1,
    MultiSine = 2,
    Waypoints = 3,
}

impl TrajectoryMode {
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(Self::External),
            1 => Some(Self::Sine),
            2 => Some(Self::MultiSine),
            3 => Some(Self::Waypoints),
            _ => None,
        }
    }
}

/// All trajectory settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySettings {
    pub mode: TrajectoryMode,
    /// Pole of the third-order critically damped prefilter of external references, 1/s.
    pub prefilter_pole: f64,
    pub amplitude: [f64; 2],
    pub frequency: [f64; 2],
    pub phase: [f64; 2],
    pub offset: [f64; 2],
    /// Multi-sine amplitudes and frequencies per axis.
    pub ms_amplitude: [[f64; MULTISINE_COMPONENTS]; 2],
    pub ms_frequency: [[f64; MULTISINE_COMPONENTS]; 2],
    /// Waypoints: number used, their angles, the hold before the first move, and the duration
    /// of each move and of the hold after it.
    pub waypoint_count: usize,
    pub waypoints: [[f64; 2]; MAX_WAYPOINTS],
    pub waypoint_start: f64,
    pub move_time: f64,
    pub hold_time: f64,
    /// References are clamped to ±this, rad.
    pub phi_limit: f64,
}

impl Default for TrajectorySettings {
    fn default() -> Self {
        let mut waypoints = [[0.0; 2]; MAX_WAYPOINTS];
        // Scenario S2 (docs/model.md §5).
        waypoints[..4].copy_from_slice(&[[0.15, -0.1], [-0.1, 0.12], [0.05, 0.05], [0.0, 0.0]]);
        Self {
            mode: TrajectoryMode::Sine,
            prefilter_pole: 50.0,
            amplitude: [0.2, 0.15],
            frequency: [1.0, 1.0],
            phase: [0.0, PI / 2.0],
            offset: [0.0, 0.0],
            ms_amplitude: [[0.1, 0.05, 0.02], [0.08, 0.04, 0.02]],
            ms_frequency: [[0.5, 1.3, 2.9], [0.7, 1.7, 3.1]],
            waypoint_count: 4,
            waypoints,
            waypoint_start: 0.5,
            move_time: 0.5,
            hold_time: 0.5,
            phi_limit: 0.3,
        }
    }
}

impl TrajectorySettings {
    pub fn validate(&self) -> Result<(), String> {
        let all = self
            .amplitude
            .iter()
            .chain(&self.frequency)
            .chain(&self.phase)
            .chain(&self.offset)
            .chain(self.ms_amplitude.iter().flatten())
            .chain(self.ms_frequency.iter().flatten())
            .chain(self.waypoints.iter().flatten());
        for v in all {
            if !v.is_finite() {
                return Err(format!("trajectory parameter {v} is not finite"));
            }
        }
        if !(self.prefilter_pole.is_finite() && self.prefilter_pole > 0.0) {
            return Err(format!(
                "ctrl.traj.prefilter_pole = {} must be positive",
                self.prefilter_pole
            ));
        }
        if self.waypoint_count > MAX_WAYPOINTS {
            return Err(format!(
                "ctrl.traj.wp.count = {} exceeds {MAX_WAYPOINTS}",
                self.waypoint_count
            ));
        }
        if !(self.move_time > 0.0 && self.move_time.is_finite() && self.hold_time >= 0.0 && self.waypoint_start >= 0.0)
        {
            return Err("ctrl.traj.wp.move_time must be positive, hold_time and start not negative".into());
        }
        if !(self.phi_limit > 0.0 && self.phi_limit.is_finite()) {
            return Err(format!("ctrl.traj.phi_limit = {} must be positive", self.phi_limit));
        }
        Ok(())
    }
}

/// The 7th-order point-to-point polynomial `s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷` on τ ∈ [0, 1]
/// and its first three derivatives: zero velocity, acceleration and jerk at both ends.
pub fn smoothstep7(tau: f64) -> [f64; 4] {
    if tau <= 0.0 {
        return [0.0; 4];
    }
    if tau >= 1.0 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let t = tau;
    let t3 = t * t * t;
    [
        t3 * t * (35.0 + t * (-84.0 + t * (70.0 - 20.0 * t))),
        t3 * (140.0 + t * (-420.0 + t * (420.0 - 140.0 * t))),
        t * t * (420.0 + t * (-1680.0 + t * (2100.0 - 840.0 * t))),
        t * (840.0 + t * (-5040.0 + t * (8400.0 - 4200.0 * t))),
    ]
}

/// Exact zero-order-hold discretisation of the prefilter `y''' = p³(r − y) − 3p² y' − 3p y''`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Prefilter {
    phi: Matrix3<f64>,
    gamma: Vector3<f64>,
    /// `[y, y', y'']` per axis.
    state: [Vector3<f64>; 2],
    /// The pole `p`, for the jerk `y''' = p³(r − y) − 3p² y' − 3p y''`.
    pole: f64,
}

impl Prefilter {
    pub fn new(pole: f64, ts: f64, initial: [f64; 2]) -> Self {
        let p = pole;
        let mut a = Matrix4::zeros();
        a[(0, 1)] = 1.0;
        a[(1, 2)] = 1.0;
        a[(2, 0)] = -p * p * p;
        a[(2, 1)] = -3.0 * p * p;
        a[(2, 2)] = -3.0 * p;
        a[(2, 3)] = p * p * p;
        let e = (a * ts).exp();
        Self {
            phi: e.fixed_view::<3, 3>(0, 0).into_owned(),
            gamma: e.fixed_view::<3, 1>(0, 3).into_owned(),
            state: initial.map(|y| Vector3::new(y, 0.0, 0.0)),
            pole,
        }
    }

    /// The filter's present output (after a sample: its value one period later). The jerk
    /// needs the input and is left 0 (only the desired angle is read from here).
    pub fn current(&self) -> [AxisReference; 2] {
        self.state.map(|x| AxisReference {
            phi: x[0],
            rate: x[1],
            acceleration: x[2],
            jerk: 0.0,
        })
    }

    /// The smoothed reference at this sample; then advances by one period with `input` held.
    pub fn sample(&mut self, input: [f64; 2]) -> [AxisReference; 2] {
        let p = self.pole;
        std::array::from_fn(|j| {
            let x = self.state[j];
            self.state[j] = self.phi * x + self.gamma * input[j];
            AxisReference {
                phi: x[0],
                rate: x[1],
                acceleration: x[2],
                jerk: p * p * p * (input[j] - x[0]) - 3.0 * p * p * x[1] - 3.0 * p * x[2],
            }
        })
    }
}

/// The reference generator with its memory (the prefilter).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    pub settings: TrajectorySettings,
    prefilter: Prefilter,
    /// Whether the last reference had to be clamped (so a warning is given once per episode).
    pub clamped: bool,
}

impl Trajectory {
    pub fn new(settings: TrajectorySettings, ts: f64, initial_external: [f64; 2]) -> Self {
        let prefilter = Prefilter::new(settings.prefilter_pole, ts, initial_external);
        Self {
            settings,
            prefilter,
            clamped: false,
        }
    }

    /// The reference at time `t` (`external` is the `phi_ref` input, used in mode 0, whose
    /// prefilter advances by one sample per call). Returns the reference and whether it was
    /// clamped to the limit.
    #[inline(always)]
    pub fn reference(&mut self, t: f64, external: [f64; 2]) -> ([AxisReference; 2], bool) {
        let refs = match analytic_reference(&self.settings, t) {
            Some(r) => r,
            None => self.prefilter.sample(external),
        };
        clamp(refs, self.settings.phi_limit)
    }

    /// The desired angles at time `t` without advancing anything: the analytic trajectories at
    /// `t`; for the external reference, the prefilter's state, which after a sample at `t_k`
    /// is its value at `t_k + Ts` (exact at communication points on the sample grid).
    pub fn desired_at(&self, t: f64) -> [f64; 2] {
        let refs = analytic_reference(&self.settings, t).unwrap_or_else(|| self.prefilter.current());
        clamp(refs, self.settings.phi_limit).0.map(|r| r.phi)
    }
}

fn clamp(mut refs: [AxisReference; 2], limit: f64) -> ([AxisReference; 2], bool) {
    let mut clamped = false;
    for r in refs.iter_mut() {
        if r.phi.abs() > limit {
            *r = AxisReference {
                phi: r.phi.clamp(-limit, limit),
                rate: 0.0,
                acceleration: 0.0,
                jerk: 0.0,
            };
            clamped = true;
        }
    }
    (refs, clamped)
}

/// The time-defined trajectories (modes 1–3); `None` for the external reference.
#[inline(always)]
fn analytic_reference(s: &TrajectorySettings, t: f64) -> Option<[AxisReference; 2]> {
    match s.mode {
        TrajectoryMode::External => None,
        TrajectoryMode::Sine => {
            // A plain loop, not `array::from_fn`: this runs every sample, and the combinator
            // costs more than the sine.
            let mut r = [AxisReference::default(); 2];
            for (j, axis) in r.iter_mut().enumerate() {
                let w = 2.0 * PI * s.frequency[j];
                let (sn, cs) = sin_cos_reduced(w * t + s.phase[j]);
                *axis = AxisReference {
                    phi: s.amplitude[j] * sn + s.offset[j],
                    rate: s.amplitude[j] * w * cs,
                    acceleration: -s.amplitude[j] * w * w * sn,
                    jerk: -s.amplitude[j] * w * w * w * cs,
                };
            }
            Some(r)
        }
        TrajectoryMode::MultiSine => Some(std::array::from_fn(|j| {
            let mut r = AxisReference {
                phi: s.offset[j],
                ..Default::default()
            };
            for k in 0..MULTISINE_COMPONENTS {
                let w = 2.0 * PI * s.ms_frequency[j][k];
                let a = s.ms_amplitude[j][k];
                let (sn, cs) = sin_cos_reduced(w * t);
                r.phi += a * sn;
                r.rate += a * w * cs;
                r.acceleration -= a * w * w * sn;
                r.jerk -= a * w * w * w * cs;
            }
            r
        })),
        TrajectoryMode::Waypoints => Some(waypoint_reference(s, t)),
    }
}

fn waypoint_reference(s: &TrajectorySettings, t: f64) -> [AxisReference; 2] {
    let mut from = [0.0, 0.0];
    let mut start = s.waypoint_start;
    for k in 0..s.waypoint_count {
        let to = s.waypoints[k];
        if t < start + s.move_time {
            let tau = (t - start) / s.move_time;
            let [pos, vel, acc, jerk] = smoothstep7(tau);
            return std::array::from_fn(|j| {
                let d = to[j] - from[j];
                AxisReference {
                    phi: from[j] + d * pos,
                    rate: d * vel / s.move_time,
                    acceleration: d * acc / (s.move_time * s.move_time),
                    jerk: d * jerk / (s.move_time * s.move_time * s.move_time),
                }
            });
        }
        from = to;
        start += s.move_time + s.hold_time;
    }
    from.map(|phi| AxisReference {
        phi,
        rate: 0.0,
        acceleration: 0.0,
        jerk: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_derivatives_match_finite_differences_and_vanish_at_the_ends() {
        let h = 1e-6;
        for &t in &[0.1, 0.37, 0.5, 0.81] {
            let s = smoothstep7(t);
            let (p, m) = (smoothstep7(t + h), smoothstep7(t - h));
            for k in 0..3 {
                assert!((s[k + 1] - (p[k] - m[k]) / (2.0 * h)).abs() < 1e-6, "order {k} at {t}");
            }
        }
        assert_eq!(smoothstep7(0.0), [0.0; 4]);
        assert!(smoothstep7(1.0 - 1e-12)[1..].iter().all(|d| d.abs() < 1e-6));
        assert!((smoothstep7(0.5)[0] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn scenario_s2_passes_its_waypoints() {
        let s = TrajectorySettings {
            mode: TrajectoryMode::Waypoints,
            ..Default::default()
        };
        let mut tr = Trajectory::new(s, 1e-4, [0.0; 2]);
        let at = |tr: &mut Trajectory, t: f64| tr.reference(t, [0.0; 2]).0.map(|r| r.phi);
        assert_eq!(at(&mut tr, 0.25), [0.0, 0.0]);
        assert_eq!(at(&mut tr, 1.2), [0.15, -0.1]);
        assert_eq!(at(&mut tr, 2.2), [-0.1, 0.12]);
        assert_eq!(at(&mut tr, 3.2), [0.05, 0.05]);
        assert_eq!(at(&mut tr, 4.4), [0.0, 0.0]);
    }

    #[test]
    fn sine_defaults_are_scenario_s1_and_derivatives_are_consistent() {
        let mut tr = Trajectory::new(TrajectorySettings::default(), 1e-4, [0.0; 2]);
        let t = 0.3;
        let r = tr.reference(t, [0.0; 2]).0;
        assert!((r[0].phi - 0.2 * (2.0 * PI * t).sin()).abs() < 1e-15);
        assert!((r[1].phi - 0.15 * (2.0 * PI * t).cos()).abs() < 1e-15);
        let h = 1e-6;
        let rp = tr.reference(t + h, [0.0; 2]).0;
        let rm = tr.reference(t - h, [0.0; 2]).0;
        for j in 0..2 {
            assert!((r[j].rate - (rp[j].phi - rm[j].phi) / (2.0 * h)).abs() < 1e-6);
            assert!((r[j].acceleration - (rp[j].rate - rm[j].rate) / (2.0 * h)).abs() < 1e-4);
            assert!((r[j].jerk - (rp[j].acceleration - rm[j].acceleration) / (2.0 * h)).abs() < 1e-3);
        }
    }

    #[test]
    fn the_jerk_is_the_derivative_of_the_acceleration_for_every_mode() {
        // Multi-sine and waypoint moves, and the prefilter's samples (its states are exact
        // samples of the continuous filter): central differences of the acceleration.
        let h = 1e-6;
        for mode in [TrajectoryMode::MultiSine, TrajectoryMode::Waypoints] {
            let mut tr = Trajectory::new(
                TrajectorySettings {
                    mode,
                    ..Default::default()
                },
                1e-4,
                [0.0; 2],
            );
            for &t in &[0.3, 0.71, 1.37, 2.05] {
                let r = tr.reference(t, [0.0; 2]).0;
                let (rp, rm) = (tr.reference(t + h, [0.0; 2]).0, tr.reference(t - h, [0.0; 2]).0);
                for j in 0..2 {
                    let fd = (rp[j].acceleration - rm[j].acceleration) / (2.0 * h);
                    assert!(
                        (r[j].jerk - fd).abs() < 1e-4 * (1.0 + fd.abs()),
                        "{mode:?} t = {t}: {} vs {fd}",
                        r[j].jerk
                    );
                }
            }
        }
        let ts = 1e-6;
        let mut tr = Trajectory::new(
            TrajectorySettings {
                mode: TrajectoryMode::External,
                ..Default::default()
            },
            ts,
            [0.0; 2],
        );
        let samples: Vec<_> = (0..20000)
            .map(|k| tr.reference(k as f64 * ts, [0.1, -0.05]).0)
            .collect();
        for (k, w) in samples.windows(3).enumerate() {
            for ((before, now), after) in w[0].iter().zip(&w[1]).zip(&w[2]) {
                let fd = (after.acceleration - before.acceleration) / (2.0 * ts);
                let jerk = now.jerk;
                assert!(
                    (jerk - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "sample {k}: {jerk} vs {fd}"
                );
            }
        }
    }

    #[test]
    fn prefilter_has_unit_gain_and_consistent_derivatives() {
        let s = TrajectorySettings {
            mode: TrajectoryMode::External,
            ..Default::default()
        };
        let ts = 1e-4;
        let mut tr = Trajectory::new(s, ts, [0.0; 2]);
        let mut prev = tr.reference(0.0, [0.1, -0.05]).0;
        let mut worst: f64 = 0.0;
        for k in 1..20000 {
            let r = tr.reference(k as f64 * ts, [0.1, -0.05]).0;
            // The derivative states integrate to the angle: trapezoidal check.
            let fd = (r[0].phi - prev[0].phi) / ts;
            worst = worst.max((fd - 0.5 * (r[0].rate + prev[0].rate)).abs());
            prev = r;
        }
        assert!((prev[0].phi - 0.1).abs() < 1e-9 && (prev[1].phi + 0.05).abs() < 1e-9);
        assert!(worst < 1e-4, "{worst}");
    }

    #[test]
    fn references_beyond_the_limit_are_clamped() {
        let s = TrajectorySettings {
            amplitude: [0.5, 0.0],
            ..Default::default()
        };
        let mut tr = Trajectory::new(s, 1e-4, [0.0; 2]);
        let (r, clamped) = tr.reference(0.25, [0.0; 2]);
        assert!(clamped);
        assert_eq!(r[0].phi, 0.3);
    }
}
