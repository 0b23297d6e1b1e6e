//! What the `cli_*` tests share: running the `smartbeam` binary cargo built for them.

use std::path::Path;
use std::process::{Command, Output};

/// Runs `smartbeam ARGS` in `cwd` and returns its exit status and output.
pub fn smartbeam(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_smartbeam"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run smartbeam")
}
