//! The tuning cost: a case's `J_c` from its metrics, the cases it averages over, and their
//! mean (the definitions are in the documentation of the tuning module).

use super::metrics::Metrics;
use super::runner::{run_case, Case, Scenario};
use pneumatic_robot::control::controller::ControllerSettings;
use rayon::prelude::*;

/// The S1 target of the angle error RMS with noise and delay on (docs/model.md §5), rad: the unit of
/// the cost.
pub const ANGLE_TARGET: f64 = 2e-4;
/// Admissible pressure range (docs/model.md §5), Pa.
pub const PRESSURE_RANGE: (f64, f64) = (1e5, 8e5);
/// Cost weight per bar outside [`PRESSURE_RANGE`].
pub const PRESSURE_WEIGHT: f64 = 10.0;
/// Cost weight per unit fraction of 1 ms samples with a slack muscle (S3: after 0.1 s).
pub const SLACK_WEIGHT: f64 = 100.0;
/// Cost weight per unit fraction of the window's controller samples at the valve limit.
pub const VALVE_LIMIT_WEIGHT: f64 = 10.0;
/// Cost of a run that failed or produced non-finite values.
pub const FAILED_COST: f64 = 1e3;

impl Metrics {
    /// The case cost `J_c` of the module documentation.
    pub fn cost(&self) -> f64 {
        if !self.is_finite() {
            return FAILED_COST;
        }
        let outside_bar = ((PRESSURE_RANGE.0 - self.p_min).max(0.0) + (self.p_max - PRESSURE_RANGE.1).max(0.0)) / 1e5;
        let cost = self.angle_rms / ANGLE_TARGET
            + PRESSURE_WEIGHT * outside_bar
            + SLACK_WEIGHT * self.slack_fraction
            + VALVE_LIMIT_WEIGHT * self.valve_limit_fraction;
        cost.min(FAILED_COST)
    }
}

/// The case cost of a run result: [`Metrics::cost`], or [`FAILED_COST`] for a failed run.
pub fn case_cost(result: &Result<Metrics, String>) -> f64 {
    match result {
        Ok(m) => m.cost(),
        Err(_) => FAILED_COST,
    }
}

/// Which cases the tuning cost averages over.
#[derive(Clone, Debug, PartialEq)]
pub struct CostOptions {
    /// Scenarios with noise and delay on: S1 (over `horizon`), S2 (full length) or both.
    pub scenarios: Vec<Scenario>,
    /// Also run every scenario with the controller's model off by +10 % (see [`Case::with_model_error`]).
    pub model_error: bool,
    /// Length of S1, s.
    pub horizon: f64,
    /// With `Some(r)`: penalise a chattering measure above `r` times that of the paper's law
    /// (flatness at 225 and 1100 1/s) on the same case (see [`CostCase::cost`]).
    pub chattering_limit: Option<f64>,
    /// Add the stability check: clean S1 over 2 s on a frictionless plate (no joint damping),
    /// whose `J_c` is added to the cost without counting as a case (a stable loop tracks it to
    /// about 1e-7 rad, so it costs next to nothing; a loop without margin diverges there).
    pub stability_check: bool,
}

impl Default for CostOptions {
    fn default() -> Self {
        Self {
            scenarios: vec![Scenario::S1],
            model_error: false,
            horizon: Scenario::S1.duration(),
            chattering_limit: None,
            stability_check: false,
        }
    }
}

impl CostOptions {
    /// The cases of the cost.
    pub fn cases(&self) -> Vec<Case> {
        let mut cases = Vec::new();
        for &scenario in &self.scenarios {
            let mut case = Case::nominal(scenario, true);
            if scenario == Scenario::S1 {
                case = case.with_stop_time(self.horizon);
            }
            if self.model_error {
                cases.push(case.clone().with_model_error());
            }
            cases.push(case);
        }
        cases
    }

    /// The cases with what the cost compares their chattering with: the paper's law on each
    /// case, run once here (in parallel) when a chattering limit is set.
    pub fn cost_cases(&self) -> Vec<CostCase> {
        let mut cases = self.cases();
        let counted = cases.len();
        if self.stability_check {
            let mut undamped = Case::nominal(Scenario::S1, false).with_stop_time(2.0);
            undamped.plant.friction.viscous = 0.0;
            undamped.plant.friction.coulomb = 0.0;
            cases.push(undamped);
        }
        cases
            .into_par_iter()
            .enumerate()
            .map(|(k, case)| {
                let counts = k < counted;
                let reference = self.chattering_limit.filter(|_| counts).map(|limit| {
                    let paper = run_case(&ControllerSettings::default(), &case).map_or(f64::NAN, |m| m.chattering);
                    (paper, limit)
                });
                CostCase {
                    case,
                    reference,
                    counts,
                }
            })
            .collect()
    }
}

/// Cost weight per unit of the paper law's chattering measure above the limit.
pub const CHATTERING_WEIGHT: f64 = 10.0;

/// A case of the cost and, with a chattering limit, the paper law's chattering measure on it
/// and the limit as a multiple of that.
#[derive(Clone, Debug)]
pub struct CostCase {
    pub case: Case,
    pub reference: Option<(f64, f64)>,
    /// Whether the case counts in the mean (the stability check does not).
    pub counts: bool,
}

/// The cost of `results` on `cases`: the sum of the case costs over the number of cases that
/// count.
pub fn total_cost(cases: &[CostCase], results: &[Result<Metrics, String>]) -> f64 {
    let counted = cases.iter().filter(|c| c.counts).count().max(1) as f64;
    cases.iter().zip(results).map(|(c, r)| c.cost(r)).sum::<f64>() / counted
}

impl CostCase {
    /// [`case_cost`], plus with a chattering limit `r` and the paper law's measure `χ_0`:
    /// `10 · max(0, χ − r·χ_0) / χ_0` (exceeding the limit by a tenth of `χ_0` costs as much
    /// as the S1 target).
    pub fn cost(&self, result: &Result<Metrics, String>) -> f64 {
        let base = case_cost(result);
        match (self.reference, result) {
            (Some((paper, limit)), Ok(m)) if base < FAILED_COST => {
                if !(paper.is_finite() && paper > 0.0) {
                    return FAILED_COST;
                }
                (base + CHATTERING_WEIGHT * (m.chattering - limit * paper).max(0.0) / paper).min(FAILED_COST)
            }
            _ => base,
        }
    }
}

/// The evaluation of one set of gains: per case its result and cost, and the mean cost.
#[derive(Clone, Debug)]
pub struct Evaluation {
    pub cost: f64,
    pub cases: Vec<(Case, Result<Metrics, String>)>,
}

/// Runs every case with `settings` (the cases in parallel) and returns the cost.
pub fn evaluate(settings: &ControllerSettings, cases: &[CostCase]) -> Evaluation {
    let results: Vec<_> = cases.par_iter().map(|c| run_case(settings, &c.case)).collect();
    let cost = total_cost(cases, &results);
    Evaluation {
        cost,
        cases: cases.iter().map(|c| c.case.clone()).zip(results).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clean_metrics() -> Metrics {
        Metrics {
            angle_rms: 2e-4,
            angle_max: 5e-4,
            force_rms: 0.1,
            friction_ratio: 0.08,
            p_min: 3e5,
            p_max: 5e5,
            force_min: 40.0,
            slack_fraction: 0.0,
            valve_limit_fraction: 0.0,
            chattering: 1e-3,
        }
    }

    #[test]
    fn the_cost_adds_the_documented_penalties() {
        // On the S1 target alone the cost is 1.
        assert!((clean_metrics().cost() - 1.0).abs() < 1e-12);
        // 0.1 bar above 8 bar, 1 % of the time slack, 10 % at the valve limit: each as much as
        // the target, so 1 + 1 + 1 + 1.
        let m = Metrics {
            p_max: 8.1e5,
            slack_fraction: 0.01,
            valve_limit_fraction: 0.1,
            ..clean_metrics()
        };
        assert!((m.cost() - 4.0).abs() < 1e-9, "{}", m.cost());
        // 0.1 bar below 1 bar costs the same as above 8.
        let low = Metrics {
            p_min: 0.9e5,
            ..clean_metrics()
        };
        assert!((low.cost() - 2.0).abs() < 1e-9, "{}", low.cost());
        // A non-finite metric is a failed run.
        let broken = Metrics {
            angle_rms: f64::NAN,
            ..clean_metrics()
        };
        assert_eq!(broken.cost(), FAILED_COST);
        assert_eq!(case_cost(&Err("stopped".into())), FAILED_COST);
    }

    #[test]
    fn the_chattering_limit_charges_ten_per_paper_measure_above_it() {
        let case = CostCase {
            case: Case::nominal(Scenario::S1, true),
            reference: Some((1e-3, 1.15)),
            counts: true,
        };
        // 1.3 times the paper's measure against a limit of 1.15: 10 · 0.15 on top of the 1.0.
        let over = Ok(Metrics {
            chattering: 1.3e-3,
            ..clean_metrics()
        });
        assert!((case.cost(&over) - 2.5).abs() < 1e-9, "{}", case.cost(&over));
        // Below the limit nothing is added.
        let under = Ok(Metrics {
            chattering: 1.1e-3,
            ..clean_metrics()
        });
        assert!((case.cost(&under) - 1.0).abs() < 1e-12);
        // A check case adds its cost without counting in the mean: (1 + 1 + 0.5) / 2.
        let check = CostCase {
            counts: false,
            reference: None,
            ..case.clone()
        };
        let plain = CostCase {
            reference: None,
            ..case.clone()
        };
        let half = Ok(Metrics {
            angle_rms: 1e-4,
            ..clean_metrics()
        });
        let total = total_cost(&[plain.clone(), plain, check], &[under.clone(), under, half]);
        assert!((total - 1.25).abs() < 1e-9, "{total}");
    }
}
