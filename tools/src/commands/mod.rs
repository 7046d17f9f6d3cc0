//! The engineer's commands behind `cargo xtask identify | workspace | linearize | tune |
//! compare`: each module holds its command-line arguments (clap) and the command itself, so
//! xtask only parses and dispatches.

pub mod identify;
pub mod linearize;
pub mod tune;
pub mod workspace;

use std::fs;
use std::path::Path;

/// The commands' errors: a message for the user.
pub type Result<T> = std::result::Result<T, String>;

fn write(path: &Path, text: &str) -> Result<()> {
    fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}
