//! `cargo xtask tune`: the particle-swarm search of a control law's gains (docs/model.md §4.1) with
//! the cost of [`crate::tuning`], candidates evaluated in parallel (rayon), a
//! progress bar, and the gains and scenario metrics before and after.

use super::{check_argument, check_count, Result};
use crate::tuning::{
    evaluate, law_gains, run_case, settings_for_law, tune, Case, CostCase, CostOptions, Gain, Metrics, Scenario,
    SwarmOptions, WINDOW_START,
};
use indicatif::{ProgressBar, ProgressStyle};
use pneumatic_robot::control::controller::{ControlLaw, ControllerSettings};
use std::ops::Bound;
use std::time::Instant;

/// The longest `--horizon`, s: twelve times S1's 5 s. The cost simulates every case over the
/// horizon for each of the swarm's evaluations, so the search's time grows with it; S1 is a
/// 1 Hz sine, so a minute already repeats its period sixty times.
pub const MAX_HORIZON: f64 = 60.0;

/// The swarm's sizes allowed: at least 2 particles (argmin's swarm moves each towards the
/// others' best) and 1 iteration; the maxima bound the evaluations (particles × (iterations +
/// 1), each simulating every case) to about 100,000, 500 times the default search.
pub const MIN_PARTICLES: u64 = 2;
pub const MAX_PARTICLES: u64 = 200;
pub const MAX_ITERATIONS: u64 = 500;

/// The document whose comparison table `cargo xtask compare` writes.
pub const COMPARISON_DOCUMENT: &str = "docs/control_laws.md";

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ScenarioChoice {
    S1,
    S2,
    Both,
}

#[derive(clap::Args)]
pub struct TuneArgs {
    /// Control law (`ctrl.law`): 0 flatness (the paper), 1 sliding mode, 2 backstepping.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub law: i32,
    /// Scenarios of the cost, noise and delay on: S1 over --horizon, S2 (4.5 s), or both.
    #[arg(long, value_enum, default_value_t = ScenarioChoice::S1)]
    pub scenario: ScenarioChoice,
    /// Also run every scenario with the controller's model 10 % off (`ctrl.model.I1/I2` and
    /// the force coefficients `ctrl.model.muscle.a*/b*` at 1.1× the plant's); the cost averages
    /// the nominal and the wrong-model runs.
    #[arg(long)]
    pub model_error: bool,
    /// Iterations of the particle swarm (after the initial swarm), in [1, 500].
    #[arg(long, default_value_t = 15)]
    pub iterations: u64,
    /// Particles of the swarm (the first starts at the current gains), in [2, 200].
    #[arg(long, default_value_t = 12)]
    pub particles: usize,
    /// Length of S1 in the cost, s, in (0.5, 60] (the metrics use [0.5 s, horizon]).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub horizon: f64,
    /// Seed of the swarm's initial positions and random pulls.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Penalise a chattering measure (RMS of the change of mdot per sample) above this multiple
    /// of the paper's law's on the same case (see the cost below).
    #[arg(long, value_name = "RATIO", allow_negative_numbers = true)]
    pub chattering_limit: Option<f64>,
    /// Add the stability check to the cost: clean S1 over 2 s on a frictionless plate (no
    /// joint damping), added without counting as a case.
    #[arg(long)]
    pub stability_check: bool,
    /// Starting value of a gain, e.g. `--start ctrl.lambda_phi=60` (repeatable; default: the
    /// law's defaults).
    #[arg(long, value_name = "NAME=VALUE")]
    pub start: Vec<String>,
}

/// The cost of the tuner, for `--help`.
pub const COST_HELP: &str = "\
Cost: for each case c (noisy S1 over --horizon with the default noise seed, so the cost is
deterministic; with --scenario also S2; with --model-error each scenario also with the
controller's model +10 % in inertia and force coefficients):
  J_c = e_rms / 2e-4 rad + 10 * (bar outside [1, 8] bar) + 100 * (fraction of 1 ms samples
        with a muscle slack or within 5 N of it, F < 5 N; S3 after its 0.1 s start-up) + 10 * (fraction of the controller samples on
        [0.5 s, end] with a flow at the valve limit)
where e_rms is the angle error RMS of both axes on [0.5 s, end] (1 ms grid, docs/model.md §5); with
--chattering-limit r also + 10 * max(0, chi - r chi0) / chi0, chi the RMS of the change of mdot
per controller sample on [0.5 s, end] and chi0 that of the paper's flatness law (225, 1100 1/s)
on the same case. The cost is the mean of J_c over the cases; a failed run costs 1000. With
--stability-check the J_c of clean S1 over 2 s on a frictionless plate is added (not counted
as a case): a loop without stability margin diverges there. 1.0 is the S1 target on the
angle alone. The search is argmin's particle swarm in the logarithms of the gains within
each gain's bounds, the candidates of an iteration evaluated in parallel.";

fn scenarios(choice: ScenarioChoice) -> Vec<Scenario> {
    match choice {
        ScenarioChoice::S1 => vec![Scenario::S1],
        ScenarioChoice::S2 => vec![Scenario::S2],
        ScenarioChoice::Both => vec![Scenario::S1, Scenario::S2],
    }
}

/// Applies `--start NAME=VALUE` to the settings; a value outside the gain's search bounds is
/// refused.
fn apply_starts(settings: &mut ControllerSettings, gains: &[Gain], starts: &[String]) -> Result<()> {
    for start in starts {
        let (name, value) = start
            .split_once('=')
            .ok_or_else(|| format!("--start {start}: expected NAME=VALUE"))?;
        let value: f64 = value.trim().parse().map_err(|e| format!("--start {start}: {e}"))?;
        let gain = gains.iter().find(|g| g.name == name.trim()).ok_or_else(|| {
            let names: Vec<_> = gains.iter().map(|g| g.name).collect();
            format!("--start {start}: not a gain of this law ({})", names.join(", "))
        })?;
        // The swarm searches within the bounds and would move a start outside them onto them.
        check_argument(
            &format!("--start {}", gain.name),
            value,
            gain.unit(),
            gain.lower..=gain.upper,
            "the search bounds of this gain",
        )?;
        (gain.set)(settings, value);
    }
    Ok(())
}

fn case_label(case: &Case) -> String {
    let mut label = format!(
        "{} {:.1} s{}",
        case.scenario.name(),
        case.stop_time,
        if case.sensors.noise_enabled { " noisy" } else { " clean" }
    );
    if case.controller_model.body.inertia != case.plant.body.inertia {
        label.push_str(", model +10 %");
    }
    if case.plant.friction.viscous == 0.0 && case.plant.friction.coulomb == 0.0 {
        label.push_str(", frictionless");
    }
    label
}

fn metrics_line(m: &Metrics) -> String {
    format!(
        "angle RMS {:.3e} rad, force RMS {:.3e} N, friction {:.1} %, p [{:.2}, {:.2}] bar, slack {:.1} %, valve limit {:.2} %, chattering {:.3e} kg/s, cost {:.4}",
        m.angle_rms,
        m.force_rms,
        100.0 * m.friction_ratio,
        m.p_min / 1e5,
        m.p_max / 1e5,
        100.0 * m.slack_fraction,
        100.0 * m.valve_limit_fraction,
        m.chattering,
        m.cost()
    )
}

/// Prints the gains, the cost and the metrics of every cost case and of S1 without noise.
fn report(
    title: &str,
    settings: &ControllerSettings,
    gains: &[Gain],
    options: &CostOptions,
    cases: &[CostCase],
) -> f64 {
    println!("{title}:");
    for g in gains {
        println!("  {} = {:.6} {}", g.name, (g.get)(settings), g.unit());
    }
    let evaluation = evaluate(settings, cases);
    for (case, result) in &evaluation.cases {
        match result {
            Ok(m) => println!("  {:<28} {}", case_label(case), metrics_line(m)),
            Err(e) => println!("  {:<28} failed: {e}", case_label(case)),
        }
    }
    let clean = Case::nominal(Scenario::S1, false).with_stop_time(options.horizon);
    match run_case(settings, &clean) {
        Ok(m) => println!("  {:<28} {}", case_label(&clean), metrics_line(&m)),
        Err(e) => println!("  {:<28} failed: {e}", case_label(&clean)),
    }
    println!("  cost {:.5}", evaluation.cost);
    evaluation.cost
}

/// Checks the numeric arguments before any work (the "before" evaluation alone simulates
/// every case over the horizon).
fn check(args: &TuneArgs) -> Result<()> {
    check_argument(
        "--horizon",
        args.horizon,
        "s",
        (Bound::Excluded(WINDOW_START), Bound::Included(MAX_HORIZON)),
        "after the metrics' window start, at most twelve times S1",
    )?;
    check_count("--particles", args.particles as u64, MIN_PARTICLES, MAX_PARTICLES, "")?;
    check_count("--iterations", args.iterations, 1, MAX_ITERATIONS, "")?;
    if let Some(r) = args.chattering_limit {
        check_argument(
            "--chattering-limit",
            r,
            "",
            (Bound::Excluded(0.0), Bound::Unbounded),
            "a multiple of the paper's law's chattering",
        )?;
    }
    Ok(())
}

/// Runs the command: checks the arguments, evaluates the starting gains, searches, and prints
/// the gains and metrics before and after.
pub fn tune_command(args: &TuneArgs) -> Result<()> {
    let law = ControlLaw::try_from(args.law).map_err(|e| format!("--law {}: {e}", args.law))?;
    check(args)?;
    let gains = law_gains(law);
    let mut start = settings_for_law(&ControllerSettings::default(), law);
    apply_starts(&mut start, gains, &args.start)?;
    let options = CostOptions {
        scenarios: scenarios(args.scenario),
        model_error: args.model_error,
        horizon: args.horizon,
        chattering_limit: args.chattering_limit,
        stability_check: args.stability_check,
    };
    let cases = options.cost_cases();
    for c in &cases {
        if let Some((paper, limit)) = c.reference {
            println!(
                "{}: chattering limit {limit} x {paper:.4e} kg/s (the paper's law)",
                case_label(&c.case)
            );
        }
    }
    let swarm = SwarmOptions {
        particles: args.particles,
        iterations: args.iterations,
        seed: args.seed,
    };
    let before = report("Before", &start, gains, &options, &cases);
    let bar = ProgressBar::new(swarm.evaluations());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} evaluations, {elapsed} elapsed, ETA {eta}")
            .map_err(|e| e.to_string())?,
    );
    let started = Instant::now();
    let tuned = tune(&start, gains, &options, &swarm, &|| bar.inc(1))?;
    bar.finish();
    let elapsed = started.elapsed();
    let after = report("After", &tuned.settings, gains, &options, &cases);
    println!(
        "Tuning: {} evaluations of {} case(s) in {:.1} s on {} cores; cost {:.5} -> {:.5}",
        tuned.evaluations,
        options.cases().len(),
        elapsed.as_secs_f64(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        before,
        after
    );
    let assignments: Vec<String> = gains
        .iter()
        .map(|g| format!("{}={:.4}", g.name, (g.get)(&tuned.settings)))
        .collect();
    println!("Tuned gains: {}", assignments.join(" "));
    Ok(())
}

#[derive(clap::Args)]
pub struct CompareArgs {
    /// Print the table only; leave docs/control_laws.md as it is.
    #[arg(long)]
    pub no_write: bool,
}

/// `cargo xtask compare`: every law with and without the full model on the comparison's rows,
/// natively; prints the table and writes it into [`COMPARISON_DOCUMENT`] between its markers.
pub fn compare_command(root: &std::path::Path, args: &CompareArgs) -> Result<()> {
    use crate::comparison::{measure, replace_table, table, CONFIGURATIONS, TABLE_BEGIN, TABLE_END};
    let started = Instant::now();
    let bar = ProgressBar::new(CONFIGURATIONS.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} configurations, {elapsed} elapsed")
            .map_err(|e| e.to_string())?,
    );
    let mut measured = Vec::new();
    for configuration in CONFIGURATIONS {
        measured.extend(measure(configuration));
        bar.inc(1);
    }
    bar.finish();
    let text = table(&measured);
    println!("{text}");
    println!("Measured in {:.1} s", started.elapsed().as_secs_f64());
    if args.no_write {
        return Ok(());
    }
    let document = root.join(COMPARISON_DOCUMENT);
    let old = std::fs::read_to_string(&document).map_err(|e| format!("cannot read {}: {e}", document.display()))?;
    let new = replace_table(&old, &text)
        .ok_or_else(|| format!("{} has no lines {TABLE_BEGIN} … {TABLE_END}", document.display()))?;
    std::fs::write(&document, new).map_err(|e| format!("cannot write {}: {e}", document.display()))?;
    println!("Wrote the table into {}", document.display());
    Ok(())
}
