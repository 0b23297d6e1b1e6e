//! Every command writes its outputs atomically: a run that fails midway (here: the
//! file-size limit `ulimit -f 8`, 8 KiB, with SIGXFSZ ignored so that `write` fails
//! with EFBIG as on a full disk) leaves an existing output exactly as it was, no
//! temporary file, and no output directory it created itself.

use std::path::Path;
use std::process::{Command, Output};

use crate::common;
use common::smartbeam;

/// Runs `smartbeam ARGS` in `cwd` under a file-size limit of 8 KiB.
fn smartbeam_limited(args: &[&str], cwd: &Path) -> Output {
    Command::new("bash")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 8; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_smartbeam"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run smartbeam")
}

fn names(dir: &Path) -> Vec<String> {
    smartbeam::output::entry_names(dir).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The command fails under the limit, names the file, shows the OS error once, and
/// leaves the previous outputs (written without the limit) byte for byte.
fn check_failed_run_keeps_old_outputs(args: &[&str], out_dir: &str, files: &[&str]) {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let ok = smartbeam(args, dir.path());
    assert!(ok.status.success(), "{}", stderr(&ok));
    let out = dir.path().join(out_dir);
    let before: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    assert!(
        before.iter().any(|b| b.len() > 8192),
        "the test needs an output above the limit"
    );
    let listing = names(&out);
    let failed = smartbeam_limited(args, dir.path());
    assert!(!failed.status.success(), "ran despite the limit");
    let msg = stderr(&failed);
    assert!(msg.contains("File too large"), "{msg}");
    assert_eq!(msg.matches("File too large").count(), 1, "{msg}");
    for (f, b) in files.iter().zip(&before) {
        assert!(
            std::fs::read(out.join(f)).unwrap() == *b,
            "{f} changed by the failed run"
        );
    }
    assert_eq!(names(&out), listing, "temporary files left behind");
}

#[test]
fn weights_keeps_old_outputs_when_a_write_fails() {
    check_failed_run_keeps_old_outputs(
        &["weights", "--out", "w"],
        "w",
        &["weights.csv", "weights.json"],
    );
}

#[test]
fn synth_plant_only_keeps_old_plant_file_when_the_write_fails() {
    check_failed_run_keeps_old_outputs(
        &["synth", "--plant-only", "--out", "s"],
        "s",
        &["plant_generalized.json"],
    );
}

#[test]
fn wind_keeps_old_record_and_leaves_no_partial_file() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    std::fs::create_dir(dir.path().join("o")).unwrap();
    let args = [
        "wind",
        "--duration",
        "20",
        "--sample-time",
        "0.01",
        "--out",
        "o/iwd.csv",
    ];
    let ok = smartbeam(&args, dir.path());
    assert!(ok.status.success(), "{}", stderr(&ok));
    let before = std::fs::read(dir.path().join("o/iwd.csv")).unwrap();
    assert!(before.len() > 8192);
    let failed = smartbeam_limited(&args, dir.path());
    assert!(!failed.status.success());
    let msg = stderr(&failed);
    assert!(
        msg.contains("iwd.csv") && !msg.contains("wind record"),
        "{msg}"
    );
    assert_eq!(std::fs::read(dir.path().join("o/iwd.csv")).unwrap(), before);
    assert_eq!(names(&dir.path().join("o")), ["iwd.csv"]);
}

#[test]
fn a_failed_run_creates_no_output_directory() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let failed = smartbeam_limited(&["weights", "--out", "new/w"], dir.path());
    assert!(!failed.status.success());
    assert!(
        stderr(&failed).contains("weights.csv"),
        "{}",
        stderr(&failed)
    );
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
}

#[test]
fn a_failed_export_creates_no_output_directory() {
    // With the product build's libraries next to the binary the archive write hits
    // the limit; without them export fails earlier. Either way no directory stays.
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let failed = smartbeam_limited(&["export", "plant", "--out", "new/f"], dir.path());
    assert!(!failed.status.success());
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
}

#[test]
fn ground_motion_keeps_old_record_when_the_write_fails() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let args = ["ground-motion", "--out", "g.csv"];
    let ok = smartbeam(&args, dir.path());
    assert!(ok.status.success(), "{}", stderr(&ok));
    let before = std::fs::read(dir.path().join("g.csv")).unwrap();
    assert!(before.len() > 8192);
    let failed = smartbeam_limited(&args, dir.path());
    assert!(!failed.status.success());
    assert!(stderr(&failed).contains("g.csv"), "{}", stderr(&failed));
    assert_eq!(std::fs::read(dir.path().join("g.csv")).unwrap(), before);
    assert_eq!(names(dir.path()), ["g.csv"]);
}
