//! The engineer's commands behind `cargo xtask identify | workspace | linearize | tune |
//! compare`: each module holds its command-line arguments (clap) and the command itself, so
//! xtask only parses and dispatches.
//!
//! Every command checks all its arguments before any work starts (SPEC §7: what is numerically
//! fine but physically impossible is refused as clearly as NaN): the message names the
//! argument, its value and what is allowed ([`check_argument`]). A relative path given on the
//! command line is taken from the directory the user ran the command in: `cargo xtask` is the
//! alias `cargo run --package xtask --`, and `cargo run` starts the program in the caller's
//! current directory, so the operating system resolves such a path as the user expects. Only
//! the defaults lie in the repository ([`given_or_default`]).

pub mod identify;
pub mod linearize;
pub mod tune;
pub mod workspace;

use std::fs;
use std::ops::{Bound, RangeBounds};
use std::path::{Path, PathBuf};

/// The commands' errors: a message for the user.
pub type Result<T> = std::result::Result<T, String>;

fn write(path: &Path, text: &str) -> Result<()> {
    fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The interval `allowed` in words, with its `unit`: "at least 0 N", "in (0, 0.1] rad" (Rust
/// prints a whole number without a decimal point: "0", "1000000000").
fn describe(allowed: &(Bound<f64>, Bound<f64>), unit: &str) -> String {
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    match *allowed {
        (Bound::Included(low), Bound::Unbounded) => format!("at least {low}{unit}"),
        (Bound::Excluded(low), Bound::Unbounded) => format!("greater than {low}{unit}"),
        (Bound::Unbounded, Bound::Included(high)) => format!("at most {high}{unit}"),
        (Bound::Unbounded, Bound::Excluded(high)) => format!("less than {high}{unit}"),
        (Bound::Unbounded, Bound::Unbounded) => "a finite number".into(),
        (low, high) => {
            let low = match low {
                Bound::Included(v) => format!("[{v}"),
                Bound::Excluded(v) => format!("({v}"),
                Bound::Unbounded => "(-inf".into(),
            };
            let high = match high {
                Bound::Included(v) => format!("{v}]"),
                Bound::Excluded(v) => format!("{v})"),
                Bound::Unbounded => "inf)".into(),
            };
            format!("in {low}, {high}{unit}")
        }
    }
}

/// `Err` naming the command-line `argument`, its `value` (in `unit`) and the `allowed`
/// interval unless the value is finite and lies in it; `why` (may be empty) says where the
/// limit comes from.
pub fn check_argument(argument: &str, value: f64, unit: &str, allowed: impl RangeBounds<f64>, why: &str) -> Result<()> {
    let allowed = (allowed.start_bound().cloned(), allowed.end_bound().cloned());
    if value.is_finite() && allowed.contains(&value) {
        return Ok(());
    }
    let shown = if unit.is_empty() {
        value.to_string()
    } else {
        format!("{value} {unit}")
    };
    let why = if why.is_empty() {
        String::new()
    } else {
        format!(" ({why})")
    };
    Err(format!("{argument} {shown}: must be {}{why}", describe(&allowed, unit)))
}

/// [`check_argument`] for a count (particles, iterations, a degree): `Err` naming the
/// argument, its value and the allowed range `[low, high]` unless the value lies in it.
pub fn check_count(argument: &str, value: u64, low: u64, high: u64, why: &str) -> Result<()> {
    if (low..=high).contains(&value) {
        return Ok(());
    }
    let why = if why.is_empty() {
        String::new()
    } else {
        format!(" ({why})")
    };
    Err(format!("{argument} {value}: must be in [{low}, {high}]{why}"))
}

/// The path a command uses: the one given on the command line (a relative one from the current
/// directory, see the module's comment), or else `default` inside the repository `root`.
pub fn given_or_default(root: &Path, given: Option<&Path>, default: &str) -> PathBuf {
    given.map_or_else(|| root.join(default), Path::to_path_buf)
}

/// `Err` naming the path if `dir`, the `--out` of a command, or the nearest of its parents
/// that exists is not a directory: checked before any work, so that nothing is computed for a
/// place that cannot take it.
pub fn check_output_directory(dir: &Path) -> Result<()> {
    let existing = dir.ancestors().find(|a| !a.as_os_str().is_empty() && a.exists());
    match existing {
        Some(a) if !a.is_dir() => {
            let what = if a == dir {
                "exists".to_string()
            } else {
                format!("lies below {}, which exists", a.display())
            };
            Err(format!(
                "--out {}: {what} and is not a directory (give a new or an existing directory)",
                dir.display()
            ))
        }
        _ => Ok(()),
    }
}

/// Creates the output directory `dir` (and its parents); the error names it.
fn create_output_directory(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir).map_err(|e| format!("cannot create the output directory {}: {e}", dir.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refused_argument_is_named_with_its_value_and_the_interval() {
        let err = check_argument("--step", 0.5, "rad", (Bound::Excluded(0.0), Bound::Included(0.1)), "").unwrap_err();
        assert_eq!(err, "--step 0.5 rad: must be in (0, 0.1] rad");
        let err = check_argument("--floor", f64::NAN, "N", 0.0.., "").unwrap_err();
        assert_eq!(err, "--floor NaN N: must be at least 0 N");
        let err = check_argument("--noise", -1.0, "N", 0.0.., "a deviation").unwrap_err();
        assert_eq!(err, "--noise -1 N: must be at least 0 N (a deviation)");
        assert!(check_argument("--x", f64::INFINITY, "", .., "")
            .unwrap_err()
            .contains("a finite number"));
        assert!(check_argument("--x", 0.1, "rad", 0.0..=0.1, "").is_ok());
        assert_eq!(
            check_count("--particles", 0, 2, 200, "").unwrap_err(),
            "--particles 0: must be in [2, 200]"
        );
        assert!(check_count("--particles", 2, 2, 200, "").is_ok());
    }
}
