//! The tools as the user runs them (the xtask binary that `cargo xtask` runs, started the way
//! `cargo run` starts it: in the caller's current directory): a bad argument exits non-zero
//! with the argument, its value and the limit before any work, and a relative path is taken
//! from the directory the command was run in. The in-process checks of every argument are in
//! tools/tests/commands.rs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// Runs `cargo xtask <args>` as from the directory `cwd`.
fn xtask(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Asserts a non-zero exit whose standard error holds every one of `words`; returns stdout.
fn assert_refused(output: &Output, words: &[&str]) -> String {
    let (stdout, stderr) = (text(&output.stdout), text(&output.stderr));
    assert!(!output.status.success(), "accepted:\n{stdout}\n{stderr}");
    for word in words {
        assert!(stderr.contains(word), "{stderr:?} lacks {word:?}");
    }
    stdout
}

#[test]
fn bad_arguments_exit_non_zero_before_any_work() {
    let temp = tempfile::tempdir().unwrap();
    let cwd = temp.path();
    // tune prints "Before:" when it starts evaluating the starting gains (5 s of simulation).
    for (args, words) in [
        (&["tune", "--particles", "0"][..], &["--particles 0", "[2, 200]"][..]),
        (
            &["tune", "--horizon", "1e9"][..],
            &["--horizon 1000000000 s", "(0.5, 60] s"][..],
        ),
    ] {
        let stdout = assert_refused(&xtask(cwd, args), words);
        assert!(!stdout.contains("Before"), "{args:?} worked before refusing:\n{stdout}");
    }
    assert_refused(
        &xtask(cwd, &["workspace", "--mean-force", "nan", "--out", "ws"]),
        &["--mean-force NaN N"],
    );
    assert_refused(
        &xtask(cwd, &["linearize", "--F-mean", "1e6", "--out", "lin"]),
        &["--F-mean 1000000 N", "[1, 8] bar"],
    );
    assert_refused(
        &xtask(cwd, &["identify", "--synthetic", "--noise", "-1", "--out", "id"]),
        &["--noise -1 N"],
    );
    let left: Vec<_> = std::fs::read_dir(cwd).unwrap().collect();
    assert!(left.is_empty(), "refused commands wrote {left:?}");
}

#[test]
fn relative_paths_are_taken_from_the_directory_the_command_was_run_in() {
    // As `cd docs && cargo xtask identify --data ../data/…`: the data one level up, the
    // output below the current directory.
    let temp = tempfile::tempdir().unwrap();
    let cwd = temp.path().join("sub");
    std::fs::create_dir(&cwd).unwrap();
    std::fs::copy(
        root().join("data/dmsp10-250_force_map.csv"),
        temp.path().join("bench.csv"),
    )
    .unwrap();
    let ran = |args: &[&str]| {
        let output = xtask(&cwd, args);
        assert!(output.status.success(), "{args:?}: {}", text(&output.stderr));
    };
    ran(&["identify", "--data", "../bench.csv", "--out", "id", "--no-plots"]);
    assert!(cwd.join("id/fit_points.csv").is_file());
    ran(&[
        "workspace",
        "--step",
        "0.1",
        "--mean-force",
        "50",
        "--out",
        "ws",
        "--no-plots",
    ]);
    assert!(cwd.join("ws/workspace_50N.csv").is_file());
    ran(&["linearize", "--out", "../lin"]);
    assert!(temp.path().join("lin/A.csv").is_file());
    // calibrate reads the recording from the current directory: one with a header only is
    // found there (its message names what it lacks), and --out is refused below a file.
    std::fs::write(temp.path().join("empty_recording.csv"), "time,dX10_meas\n").unwrap();
    let output = xtask(
        &cwd,
        &["calibrate", "../empty_recording.csv", "--out", "cal", "--no-plots"],
    );
    let message = text(&output.stderr);
    assert!(
        !output.status.success() && message.contains("../empty_recording.csv"),
        "{message}"
    );
    assert!(
        !message.contains("cannot read"),
        "the recording was looked for elsewhere: {message}"
    );
    assert_refused(
        &xtask(
            &cwd,
            &[
                "calibrate",
                "../empty_recording.csv",
                "--out",
                "../empty_recording.csv/cal",
            ],
        ),
        &["--out ../empty_recording.csv/cal", "not a directory"],
    );
    // Nothing of it landed in the repository.
    for name in ["id", "ws", "lin", "sub", "cal"] {
        assert!(!root().join(name).exists(), "{name} written to the repository");
    }
}
