//! The particle-swarm search (argmin) over one law's gains, in their logarithms.

use super::cost::{total_cost, CostCase, CostOptions, FAILED_COST};
use super::gains::{settings_at, Gain};
use super::runner::run_case;
use argmin::core::{CostFunction, Executor, PopulationState, State};
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use pneumatic_robot::control::controller::ControllerSettings;
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;

/// The cost as argmin sees it: parameters are the logarithms of the gains.
struct TuningProblem<'a> {
    base: &'a ControllerSettings,
    gains: &'a [Gain],
    cases: &'a [CostCase],
    on_evaluation: &'a (dyn Fn() + Sync),
}

impl CostFunction for TuningProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, log_position: &Self::Param) -> Result<f64, argmin::core::Error> {
        let settings = settings_at(self.base, self.gains, log_position);
        // The cases of one candidate run one after the other: argmin's bulk_cost (the rayon
        // feature) already spreads the swarm's candidates over the cores.
        let results: Vec<_> = self.cases.iter().map(|c| run_case(&settings, &c.case)).collect();
        let cost = total_cost(self.cases, &results);
        (self.on_evaluation)();
        Ok(cost)
    }
}

/// Settings of the particle swarm.
#[derive(Clone, Debug, PartialEq)]
pub struct SwarmOptions {
    pub particles: usize,
    pub iterations: u64,
    /// Seed of the swarm's initial positions and its random pulls.
    pub seed: u64,
}

impl Default for SwarmOptions {
    fn default() -> Self {
        Self {
            particles: 12,
            iterations: 15,
            seed: 1,
        }
    }
}

impl SwarmOptions {
    /// Cost evaluations of a search: the initial swarm and one per particle and iteration.
    pub fn evaluations(&self) -> u64 {
        self.particles as u64 * (self.iterations + 1)
    }
}

/// The result of a search.
#[derive(Clone, Debug)]
pub struct Tuned {
    pub settings: ControllerSettings,
    pub cost: f64,
    pub start_cost: f64,
    pub evaluations: u64,
}

/// Searches `gains` of `start` for the least cost of `options` with argmin's particle swarm
/// in the logarithms of the gains within their bounds. The swarm's first particle sits at
/// `start` (clamped to the bounds), so the result is never worse than the starting point;
/// the others are spread uniformly (in the logarithms) from `swarm.seed`. `on_evaluation` is
/// called after each cost evaluation (a progress bar).
pub fn tune(
    start: &ControllerSettings,
    gains: &[Gain],
    options: &CostOptions,
    swarm: &SwarmOptions,
    on_evaluation: &(dyn Fn() + Sync),
) -> Result<Tuned, String> {
    if swarm.particles < 2 {
        return Err(format!("a swarm needs at least 2 particles, not {}", swarm.particles));
    }
    for g in gains {
        if !(g.lower > 0.0 && g.upper > g.lower) {
            return Err(format!("{g:?}: bounds must be positive and increasing"));
        }
    }
    let lower: Vec<f64> = gains.iter().map(|g| g.lower.ln()).collect();
    let upper: Vec<f64> = gains.iter().map(|g| g.upper.ln()).collect();
    let cases = options.cost_cases();
    let problem = TuningProblem {
        base: start,
        gains,
        cases: &cases,
        on_evaluation,
    };
    // Initial swarm: the starting point, then uniform draws in the box; velocities uniform
    // in ±1/4 of the box (SPSO 2011 draws them within the box's extent; a quarter keeps the
    // first moves local enough for a swarm this small).
    let mut rng = Pcg64::seed_from_u64(swarm.seed);
    let mut uniform = |a: f64, b: f64| a + (b - a) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let start_position: Vec<f64> = gains
        .iter()
        .zip(lower.iter().zip(&upper))
        .map(|(g, (&lo, &hi))| (g.get)(start).ln().clamp(lo, hi))
        .collect();
    let mut positions = vec![start_position];
    let mut velocities = Vec::new();
    for k in 0..swarm.particles {
        if k > 0 {
            positions.push(lower.iter().zip(&upper).map(|(&lo, &hi)| uniform(lo, hi)).collect());
        }
        velocities.push(
            lower
                .iter()
                .zip(&upper)
                .map(|(&lo, &hi)| uniform(-(hi - lo) / 4.0, (hi - lo) / 4.0))
                .collect::<Vec<f64>>(),
        );
    }
    let costs: Vec<f64> = positions
        .par_iter()
        .map(|p| problem.cost(p).unwrap_or(FAILED_COST))
        .collect();
    let start_cost = costs[0];
    let population: Vec<Particle<Vec<f64>, f64>> = positions
        .into_iter()
        .zip(velocities)
        .zip(costs)
        .map(|((p, v), c)| Particle::new(p, c, v))
        .collect();
    let solver = ParticleSwarm::new((lower, upper), swarm.particles)
        .with_rng_generator(Pcg64::seed_from_u64(swarm.seed.wrapping_add(1)));
    let result = Executor::new(problem, solver)
        .configure(|state: PopulationState<Particle<Vec<f64>, f64>, f64>| {
            state.population(population).max_iters(swarm.iterations)
        })
        .run()
        .map_err(|e| format!("particle swarm: {e}"))?;
    let state = result.state();
    let best = state.get_best_param().ok_or("particle swarm: no best particle")?;
    Ok(Tuned {
        settings: settings_at(start, gains, &best.position),
        cost: state.get_best_cost(),
        start_cost,
        evaluations: swarm.evaluations(),
    })
}
