//! The engineer's commands (`cargo xtask workspace | linearize | identify | tune`) refuse bad
//! arguments before any work, naming the argument, its value and what is allowed, and write
//! nothing then; the data errors of `identify` name the file and its 1-based line number.
//! The commands are called in-process with arguments parsed as on the command line; the exit
//! status, the order against the work and the relative paths are xtask's tests
//! (xtask/tests/tool_arguments.rs).

use clap::Parser;
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot::simulation::equilibrium::equilibrium_pressures;
use pneumatic_robot_tools::commands::identify::{identify_command, IdentifyArgs};
use pneumatic_robot_tools::commands::linearize::{linearize_command, LinearizeArgs};
use pneumatic_robot_tools::commands::tune::{tune_command, TuneArgs};
use pneumatic_robot_tools::commands::workspace::{workspace_command, WorkspaceArgs};
use pneumatic_robot_tools::workspace::{map, WorkspaceLimits};
use std::path::{Path, PathBuf};

/// One command's arguments as clap parses them from a command line.
#[derive(Parser)]
struct CommandLine<A: clap::Args> {
    #[command(flatten)]
    args: A,
}

fn parse<A: clap::Args>(words: &[&str]) -> A {
    CommandLine::<A>::try_parse_from(std::iter::once("tool").chain(words.iter().copied()))
        .unwrap_or_else(|e| panic!("{words:?}: {e}"))
        .args
}

/// The repository, where the defaults lie.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// Asserts that `result` is an error whose message contains every one of `words`.
fn assert_refused<T: std::fmt::Debug>(result: Result<T, String>, words: &[&str]) -> String {
    let message = result.expect_err("accepted");
    for word in words {
        assert!(message.contains(word), "{message:?} lacks {word:?}");
    }
    message
}

fn out_arg(dir: &Path) -> String {
    dir.to_str().unwrap().to_string()
}

#[test]
fn workspace_refuses_impossible_forces_steps_and_floors_and_writes_nothing() {
    let temp = tempfile::tempdir().unwrap();
    let out = temp.path().join("ws");
    let out = out_arg(&out);
    let run = |extra: &[&str]| {
        let mut words = vec!["--out", out.as_str()];
        words.extend_from_slice(extra);
        workspace_command(&root(), &parse::<WorkspaceArgs>(&words))
    };
    // The largest mean force: one muscle at 8 bar absolute and zero contraction, by the force
    // law F = f1(0)(p - p_atm) - f2(0) of docs/model.md §3.2 with its coefficients a0 and b0.
    let force = PlantParameters::default().force;
    let one_muscle_at_supply = (force.a[0] * (8e5 - force.p_atm) - force.b[0]).floor();
    let limit = format!("(0, {one_muscle_at_supply}] N");
    for value in ["-5", "0", "nan", "1e9"] {
        let shown = value.parse::<f64>().unwrap().to_string();
        assert_refused(
            run(&["--mean-force", value]),
            &["--mean-force", &format!("{shown} N"), &limit],
        );
    }
    assert_refused(
        run(&["--mean-force", "50", "--mean-force", "50"]),
        &["--mean-force 50 N", "twice"],
    );
    for value in ["nan", "-1"] {
        let shown = value.parse::<f64>().unwrap().to_string();
        assert_refused(run(&["--floor", value]), &[&format!("--floor {shown} N"), "[0, 15) N"]);
    }
    // A floor at the mean force: the three forces average the mean, so none is above it.
    assert_refused(
        run(&["--mean-force", "50", "--floor", "50"]),
        &["--floor 50 N", "[0, 50) N"],
    );
    for value in ["0", "0.5", "nan", "1e-9"] {
        let shown = value.parse::<f64>().unwrap().to_string();
        assert_refused(
            run(&["--step", value]),
            &[&format!("--step {shown} rad"), "[0.001, 0.1] rad"],
        );
    }
    assert!(!Path::new(&out).exists(), "a refused command created {out}");
    // An existing file as the output directory: named before any work.
    let file = temp.path().join("a_file");
    std::fs::write(&file, "keep me").unwrap();
    let words = ["--out", file.to_str().unwrap()];
    assert_refused(
        workspace_command(&root(), &parse::<WorkspaceArgs>(&words)),
        &[file.to_str().unwrap(), "not a directory"],
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
    let below_the_file = file.join("maps");
    let words = ["--out", below_the_file.to_str().unwrap()];
    assert_refused(
        workspace_command(&root(), &parse::<WorkspaceArgs>(&words)),
        &[below_the_file.to_str().unwrap(), "not a directory"],
    );
}

#[test]
fn the_largest_mean_force_is_where_the_workspace_ends() {
    // Just above the limit no pose of the end stops' square can be held, well below it the
    // centre can: the limit refuses only what the map would show empty.
    let params = PlantParameters::default();
    let limit = pneumatic_robot_tools::commands::workspace::max_mean_force(&params);
    let reachable = |mean: f64| {
        map(&params, &WorkspaceLimits::new(&params, mean), params.stop.phi_stop, 41)
            .iter()
            .filter(|p| p.verdict.is_reachable())
            .count()
    };
    assert_eq!(reachable(limit + 1.0), 0);
    assert!(reachable(0.5 * limit) > 0);
}

#[test]
fn workspace_names_its_maps_by_their_mean_force() {
    let temp = tempfile::tempdir().unwrap();
    let out = out_arg(temp.path());
    let args = parse::<WorkspaceArgs>(&[
        "--out",
        &out,
        "--step",
        "0.1",
        "--mean-force",
        "15",
        "--mean-force",
        "62.5",
    ]);
    let files = workspace_command(&root(), &args).unwrap();
    let names: Vec<_> = files.iter().map(|f| f.file_name().unwrap().to_str().unwrap()).collect();
    assert_eq!(names, ["workspace_15N.csv", "workspace_62.5N.csv"]);
    assert!(files.iter().all(|f| f.parent() == Some(temp.path())));
    // Several forces after one --mean-force, as docs/tools.md writes it.
    let args = parse::<WorkspaceArgs>(&["--out", &out, "--mean-force", "15", "62.5"]);
    assert_eq!(args.mean_forces, [15.0, 62.5]);
}

#[test]
fn linearize_refuses_poses_beyond_the_end_stops_and_pressures_outside_the_supply() {
    let temp = tempfile::tempdir().unwrap();
    let out = temp.path().join("lin");
    let out = out_arg(&out);
    let run = |extra: &[&str]| {
        let mut words = vec!["--out", out.as_str()];
        words.extend_from_slice(extra);
        linearize_command(&root(), &parse::<LinearizeArgs>(&words))
    };
    assert_refused(
        run(&["--phi1", "0.5"]),
        &["--phi1 0.5 rad", "[-0.35, 0.35] rad", "end stops"],
    );
    assert_refused(run(&["--phi2", "-0.4"]), &["--phi2 -0.4 rad", "[-0.35, 0.35] rad"]);
    assert_refused(run(&["--phi1", "nan"]), &["--phi1 NaN rad"]);
    assert_refused(run(&["--F-mean", "-1"]), &["--F-mean -1 N", "greater than 0 N"]);
    // 1e6 N: the 14,069 bar (plant.init.F_mean = 1e6 in the FMU).
    let message = assert_refused(
        run(&["--F-mean", "1e6"]),
        &["--F-mean 1000000 N", "[1, 8] bar", "smaller --F-mean"],
    );
    let bar: f64 = message
        .split(" bar absolute")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no pressure in {message:?}"));
    assert!((bar - 14069.0).abs() < 1.0, "{message}");
    // Inside the stops, a pose whose equilibrium (computed here, not by the command) needs
    // less than the atmosphere's pressure in one muscle.
    let params = PlantParameters::default();
    let below_atmosphere = (0..=35).rev().find_map(|k| {
        let phi = -k as f64 / 100.0;
        [0.5, 1.0, 2.0, 5.0].into_iter().find_map(|force| {
            let p = equilibrium_pressures(&params, [phi, phi], force).ok()?;
            p.iter().any(|&p| p < params.valve.p_min).then_some((phi, force))
        })
    });
    let (phi, force) = below_atmosphere.expect("no pose within the stops needs less than 1 bar");
    let (phi, force) = (phi.to_string(), force.to_string());
    assert_refused(
        run(&["--phi1", &phi, "--phi2", &phi, "--F-mean", &force]),
        &[
            &format!("--phi1 {phi} rad"),
            &format!("--F-mean {force} N"),
            "[1, 8] bar",
            "larger --F-mean",
        ],
    );
    assert!(!Path::new(&out).exists());
    // The defaults are accepted and write the matrices.
    assert_eq!(run(&[]).unwrap().len(), 5);
}

/// The published bench file, with line `line` (1-based, as an editor counts) replaced by `row`,
/// written to `dir`.
fn bench_file_with(dir: &Path, line: usize, row: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("data/dmsp10-250_force_map.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[line - 1].starts_with("0."),
        "line {line} is a data row: {}",
        lines[line - 1]
    );
    lines[line - 1] = row;
    let path = dir.join("bench.csv");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    path
}

#[test]
fn identify_refuses_impossible_rows_naming_file_and_line() {
    let temp = tempfile::tempdir().unwrap();
    let out = temp.path().join("id");
    let out = out_arg(&out);
    let run = |data: &Path, extra: &[&str]| {
        let mut words = vec!["--out", out.as_str(), "--data", data.to_str().unwrap()];
        words.extend_from_slice(extra);
        identify_command(&root(), &parse::<IdentifyArgs>(&words))
    };
    // The file has three comment lines and the header before its first row (line 5): line 10
    // is the tenth line of the file.
    let cases = [
        (
            "-0.234,300000,20",
            vec!["line 10", "length_m = -0.234 m", "greater than 0 m"],
        ),
        ("0.234,300000,-20", vec!["line 10", "force_n = -20", "at least 0"]),
        (
            "0.234,6.9e9,20",
            vec![
                "line 10",
                "pressure_gauge_pa = 6900000000 Pa",
                "[-100000, 1000000] Pa gauge",
            ],
        ),
        ("0.234,300000", vec!["line 10", "2 cells"]),
        ("0.234,abc,20", vec!["line 10", "not a number"]),
        (
            "0.260,300000,20",
            vec![
                "line 10",
                "longer than the nominal length 0.25 m",
                "the first length in the file",
            ],
        ),
    ];
    for (row, words) in cases {
        let data = bench_file_with(temp.path(), 10, row);
        let mut words = words;
        let path = data.display().to_string();
        words.push(&path);
        assert_refused(run(&data, &[]), &words);
    }
    // A nominal length shorter than every measured length (0.198 to 0.250 m).
    let published = root().join("data/dmsp10-250_force_map.csv");
    assert_refused(
        run(&published, &["--nominal-length", "0.1"]),
        &[
            "line 5",
            "length_m = 0.25 m",
            "longer than the nominal length 0.1 m",
            "--nominal-length",
        ],
    );
    assert_refused(
        run(&published, &["--nominal-length", "-1"]),
        &["--nominal-length -1 m", "greater than 0 m"],
    );
    let synthetic = |words: &[&str]| identify_command(&root(), &parse::<IdentifyArgs>(words));
    assert_refused(
        synthetic(&["--out", &out, "--synthetic", "--noise", "-1"]),
        &["--noise -1 N", "at least 0 N"],
    );
    // What only one source of data uses is refused with the other (clap's message names both).
    for words in [
        &["--noise", "1"][..],
        &["--seed", "2"],
        &["--synthetic", "--data", "x.csv"],
        &["--synthetic", "--nominal-length", "0.25"],
    ] {
        let message =
            CommandLine::<IdentifyArgs>::try_parse_from(std::iter::once("identify").chain(words.iter().copied()))
                .err()
                .unwrap_or_else(|| panic!("{words:?} accepted"))
                .to_string();
        let other = words
            .iter()
            .find(|w| w.starts_with("--") && **w != "--synthetic")
            .unwrap();
        assert!(message.contains("--synthetic") && message.contains(other), "{message}");
    }
    let contractions = temp.path().join("contractions.csv");
    std::fs::write(
        &contractions,
        "contraction_m,pressure_gauge_pa,force_n\n0.01,300000,20\n",
    )
    .unwrap();
    assert_refused(
        run(&contractions, &["--nominal-length", "0.25"]),
        &["--nominal-length", "contraction_m"],
    );
    assert_refused(
        run(&published, &["--forgetting", "1.5"]),
        &["--forgetting 1.5", "(0, 1]"],
    );
    assert_refused(run(&published, &["--degree-f1", "9"]), &["--degree-f1 9", "[0, 8]"]);
    assert!(!Path::new(&out).exists());
    // The published file itself is accepted.
    assert_eq!(run(&published, &[]).unwrap().len(), 3);
}

#[test]
fn tune_refuses_unbounded_searches_and_starts_outside_the_bounds() {
    let run = |words: &[&str]| tune_command(&parse::<TuneArgs>(words));
    for value in ["1e9", "nan", "0.5", "-1"] {
        let shown = value.parse::<f64>().unwrap().to_string();
        assert_refused(
            run(&["--horizon", value]),
            &[&format!("--horizon {shown} s"), "(0.5, 60] s"],
        );
    }
    for value in ["0", "1", "100000"] {
        assert_refused(
            run(&["--particles", value]),
            &[&format!("--particles {value}"), "[2, 200]"],
        );
    }
    assert_refused(run(&["--iterations", "0"]), &["--iterations 0", "[1, 500]"]);
    assert_refused(
        run(&["--chattering-limit", "-1"]),
        &["--chattering-limit -1", "greater than 0"],
    );
    assert_refused(run(&["--law", "7"]), &["--law 7", "not a control law"]);
    // ctrl.lambda_phi is searched within [20, 2000] 1/s (tools/src/tuning/gains.rs).
    assert_refused(
        run(&["--start", "ctrl.lambda_phi=5"]),
        &["ctrl.lambda_phi 5", "[20, 2000]"],
    );
    assert_refused(run(&["--start", "ctrl.bogus=5"]), &["ctrl.bogus", "not a gain"]);
}

/// The long `--help` of one command's arguments.
fn help<A: clap::Args>() -> String {
    use clap::CommandFactory;
    CommandLine::<A>::command().render_long_help().to_string()
}

#[test]
fn the_help_states_the_limits_the_commands_check() {
    use pneumatic_robot_tools::commands::{tune, workspace};
    let params = PlantParameters::default();
    let (p_min, p_max) = (params.valve.p_min / 1e5, params.valve.p_max / 1e5);
    let stops = format!("±{} rad", params.stop.phi_stop);
    let linearize = help::<LinearizeArgs>();
    for stated in [stops.as_str(), &format!("[{p_min}, {p_max}] bar")] {
        assert!(linearize.contains(stated), "{stated} not in\n{linearize}");
    }
    let workspace = help::<WorkspaceArgs>();
    let steps = format!("[{}, {}]", workspace::MIN_STEP, workspace::MAX_STEP);
    assert!(workspace.contains(&steps), "{steps} not in\n{workspace}");
    let identify = help::<IdentifyArgs>();
    let degrees = format!("at most {}", pneumatic_robot_tools::identification::fit::MAX_DEGREE);
    assert!(identify.contains(&degrees), "{degrees} not in\n{identify}");
    let tune = help::<TuneArgs>();
    for stated in [
        format!("[{}, {}]", tune::MIN_PARTICLES, tune::MAX_PARTICLES),
        format!("[1, {}]", tune::MAX_ITERATIONS),
        format!(
            "({}, {}]",
            pneumatic_robot_tools::tuning::WINDOW_START,
            tune::MAX_HORIZON
        ),
    ] {
        assert!(tune.contains(&stated), "{stated} not in\n{tune}");
    }
}

#[test]
fn docs_tools_md_states_the_pressure_limit_of_a_bench_row() {
    let guide = std::fs::read_to_string(root().join("docs/tools.md")).unwrap();
    let limit = pneumatic_robot_tools::identification::bench::MAX_GAUGE_PRESSURE / 1e5;
    let stated = format!("between vacuum and {limit} bar gauge");
    assert!(guide.contains(&stated), "docs/tools.md lacks {stated:?}");
}
