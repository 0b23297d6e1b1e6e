//! A user's path through the tool: `synth --config` → `export` → `cosim`. A controller
//! carries the beam it was designed for, so an export beside it packs that beam, and
//! every mistake on the way is refused with a message naming the fix.

use std::path::Path;
use std::process::Output;

use crate::common;
use common::smartbeam;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn names(dir: &Path) -> Vec<String> {
    smartbeam::output::entry_names(dir).unwrap_or_default()
}

/// `smartbeam ARGS` must succeed; returns its output.
fn ok(args: &[&str], cwd: &Path) -> Output {
    let o = smartbeam(args, cwd);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// `smartbeam ARGS` must fail; returns its stderr.
fn fails(args: &[&str], cwd: &Path) -> String {
    let o = smartbeam(args, cwd);
    assert!(!o.status.success(), "{args:?} succeeded: {}", stdout(&o));
    stderr(&o)
}

/// A scratch directory with `my.toml` (8 elements) and `d1/controller.json`
/// synthesized for it.
fn eight_element_design() -> smartbeam::output::ScratchDir {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    std::fs::write(dir.path().join("my.toml"), "[beam]\nelements = 8\n").unwrap();
    ok(&["synth", "--config", "my.toml", "--out", "d1"], dir.path());
    dir
}

fn hash_of(toml: &str) -> String {
    let beam = smartbeam::config::Config::from_toml_str(toml, "test")
        .unwrap()
        .beam;
    smartbeam::export::controller::beam_hash(&beam)
}

#[test]
fn export_all_packs_the_beam_the_controller_was_designed_for() {
    let dir = eight_element_design();
    let k = std::fs::read_to_string(dir.path().join("d1/controller.json")).unwrap();
    assert!(k.contains("\"beam\""), "controller.json embeds no beam");
    let o = ok(
        &[
            "export",
            "all",
            "--controller",
            "d1/controller.json",
            "--platform",
            "linux64",
            "--out",
            "d1",
        ],
        dir.path(),
    );
    assert!(stderr(&o).contains("designed for"), "{}", stderr(&o));
    // The pair couples: the cosim of the exported FMUs runs.
    ok(
        &[
            "cosim",
            "--plant",
            "d1/SmartBeamPlant.fmu",
            "--controller",
            "d1/SmartBeamController.fmu",
            "--duration",
            "0.01",
            "--out",
            "c1",
        ],
        dir.path(),
    );
    // `export plant --controller` exports the same beam.
    ok(
        &[
            "export",
            "plant",
            "--controller",
            "d1/controller.json",
            "--platform",
            "linux64",
            "--out",
            "p1",
        ],
        dir.path(),
    );
    // It couples with the controller designed for 8 elements.
    ok(
        &[
            "cosim",
            "--plant",
            "p1/SmartBeamPlant.fmu",
            "--controller",
            "d1/SmartBeamController.fmu",
            "--duration",
            "0.01",
            "--out",
            "c2",
        ],
        dir.path(),
    );
}

#[test]
fn a_config_whose_beam_differs_is_refused_unless_allowed() {
    let dir = eight_element_design();
    std::fs::write(dir.path().join("other.toml"), "[beam]\nelements = 4\n").unwrap();
    let args = [
        "export",
        "all",
        "--controller",
        "d1/controller.json",
        "--config",
        "other.toml",
        "--platform",
        "linux64",
        "--out",
        "x",
    ];
    let msg = fails(&args, dir.path());
    let designed = hash_of("[beam]\nelements = 8\n");
    let given = hash_of("[beam]\nelements = 4\n");
    assert!(
        msg.contains(&designed) && msg.contains(&given),
        "both hashes: {msg}"
    );
    assert!(
        msg.contains("other.toml")
            && msg.contains("--allow-mismatch")
            && msg.contains("omit --config"),
        "{msg}"
    );
    assert!(!dir.path().join("x").exists(), "{:?}", names(dir.path()));
    // The same config as the design's is accepted.
    let mut same = args;
    same[5] = "my.toml";
    ok(&same, dir.path());
    // Allowed explicitly: exported, with a warning naming both hashes.
    let mut allowed = args.to_vec();
    allowed.push("--allow-mismatch");
    let o = ok(&allowed, dir.path());
    let warn = stderr(&o);
    assert!(warn.contains("warning") && warn.contains(&given), "{warn}");
}

#[test]
fn a_controller_without_its_beam_needs_the_config() {
    let dir = eight_element_design();
    let path = dir.path().join("d1/controller.json");
    let mut k: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    k["provenance"].as_object_mut().unwrap().remove("beam");
    std::fs::write(dir.path().join("old.json"), k.to_string()).unwrap();
    let msg = fails(
        &[
            "export",
            "all",
            "--controller",
            "old.json",
            "--platform",
            "linux64",
            "--out",
            "x",
        ],
        dir.path(),
    );
    assert!(
        msg.contains("embeds no beam") && msg.contains("--config"),
        "{msg}"
    );
    assert!(!dir.path().join("x").exists());
    ok(
        &[
            "export",
            "all",
            "--controller",
            "old.json",
            "--config",
            "my.toml",
            "--platform",
            "linux64",
            "--out",
            "x",
        ],
        dir.path(),
    );
}

#[test]
fn a_controller_that_names_no_plant_is_exported_beside_the_given_beam() {
    let dir = eight_element_design();
    let path = dir.path().join("d1/controller.json");
    let mut k: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let prov = k["provenance"].as_object_mut().unwrap();
    prov.remove("beam");
    prov.insert("plant_config_hash".into(), "".into());
    std::fs::write(dir.path().join("ext.json"), k.to_string()).unwrap();
    let o = ok(
        &[
            "export",
            "all",
            "--controller",
            "ext.json",
            "--config",
            "my.toml",
            "--platform",
            "linux64",
            "--out",
            "x",
        ],
        dir.path(),
    );
    assert!(stderr(&o).contains("names no plant"), "{}", stderr(&o));
}

#[test]
fn export_all_writes_nothing_when_the_controller_is_bad() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    std::fs::write(dir.path().join("bad.json"), "{}").unwrap();
    std::fs::create_dir(dir.path().join("out")).unwrap();
    let msg = fails(
        &[
            "export",
            "all",
            "--controller",
            "bad.json",
            "--platform",
            "linux64",
            "--out",
            "out",
        ],
        dir.path(),
    );
    assert!(msg.contains("bad.json"), "{msg}");
    assert!(
        names(&dir.path().join("out")).is_empty(),
        "{:?}",
        names(&dir.path().join("out"))
    );
}

#[test]
fn allow_mismatch_without_a_controller_is_an_error() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let msg = fails(
        &[
            "export",
            "plant",
            "--allow-mismatch",
            "--platform",
            "linux64",
            "--out",
            "x",
        ],
        dir.path(),
    );
    assert!(msg.contains("--allow-mismatch needs --controller"), "{msg}");
}

/// A scratch directory with the default beam's `k/controller.json` and both FMUs in
/// `k/`, a 0.5 s wind record `w.csv` and a 0.5 s accelerogram `g.csv` (1 m/s² at 12 Hz).
fn default_fmus() -> smartbeam::output::ScratchDir {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    ok(&["synth", "--out", "k"], dir.path());
    ok(
        &[
            "export",
            "all",
            "--controller",
            "k/controller.json",
            "--platform",
            "linux64",
            "--out",
            "k",
        ],
        dir.path(),
    );
    ok(&["wind", "--duration", "0.5", "--out", "w.csv"], dir.path());
    let mut g = String::from("time [s],acceleration [m/s^2]\n");
    for k in 0..=500 {
        let t = k as f64 * 1e-3;
        g.push_str(&format!(
            "{t},{}\n",
            (std::f64::consts::TAU * 12.0 * t).sin()
        ));
    }
    std::fs::write(dir.path().join("g.csv"), g).unwrap();
    dir
}

const PLANT: &str = "k/SmartBeamPlant.fmu";
const CONTROLLER: &str = "k/SmartBeamController.fmu";

fn summary(dir: &Path, out: &str) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(dir.join(out).join("cosim_summary.json")).unwrap(),
    )
    .unwrap()
}

#[test]
fn cosim_reports_the_run_summary_and_takes_ramp_and_ground_motion() {
    let dir = default_fmus();
    let base = [
        "cosim",
        "--plant",
        PLANT,
        "--controller",
        CONTROLLER,
        "--duration",
        "0.3",
    ];
    let with = |extra: &[&'static str]| [&base[..], extra].concat();
    let o = ok(&with(&["--wind", "w.csv", "--out", "a"]), dir.path());
    assert!(stdout(&o).contains("tip peak"), "{}", stdout(&o));
    let step = summary(dir.path(), "a");
    for key in [
        "tip_peak",
        "tip_rms",
        "peak_voltage",
        "saturation_time",
        "saturation_count",
        "base_shear_peak",
        "steps",
    ] {
        assert!(step.get(key).is_some(), "{key} missing: {step}");
    }
    assert!(step["tip_peak"].as_f64().unwrap() > 0.0);
    assert_eq!(step["steps"], 300);
    // The fade-in loads the beam gently: a smaller peak than the step onset.
    ok(
        &with(&["--wind", "w.csv", "--ramp", "0.25", "--out", "b"]),
        dir.path(),
    );
    let ramped = summary(dir.path(), "b");
    assert!(
        ramped["tip_peak"].as_f64().unwrap() < step["tip_peak"].as_f64().unwrap(),
        "{ramped} vs {step}"
    );
    // The accelerogram drives a_base: the beam moves without wind.
    ok(
        &with(&["--ground-motion", "g.csv", "--out", "c"]),
        dir.path(),
    );
    let quake = summary(dir.path(), "c");
    assert!(quake["tip_peak"].as_f64().unwrap() > 0.0, "{quake}");
    let csv = std::fs::read_to_string(dir.path().join("c/cosim.csv")).unwrap();
    assert!(
        csv.lines().nth(100).unwrap().split(',').nth(1) == Some("0"),
        "no wind"
    );
    ok(&with(&["--out", "d"]), dir.path());
    assert_eq!(summary(dir.path(), "d")["tip_peak"], 0.0);
}

#[test]
fn cosim_refuses_short_records_and_zero_durations() {
    let dir = default_fmus();
    let base = [
        "cosim",
        "--plant",
        PLANT,
        "--controller",
        CONTROLLER,
        "--out",
        "x",
    ];
    let with = |extra: &[&'static str]| [&base[..], extra].concat();
    for input in ["--wind", "--ground-motion"] {
        let file = if input == "--wind" { "w.csv" } else { "g.csv" };
        let msg = fails(&with(&[input, file, "--duration", "1"]), dir.path());
        assert!(
            msg.contains("ends at") && msg.contains("--hold-last"),
            "{msg}"
        );
        ok(
            &with(&[input, file, "--duration", "1", "--hold-last"]),
            dir.path(),
        );
    }
    let msg = fails(&with(&["--duration", "0"]), dir.path());
    assert!(msg.contains("duration = 0"), "{msg}");
    // A negative value reaches the tool's own validation.
    let msg = fails(&with(&["--duration", "-2"]), dir.path());
    assert!(msg.contains("duration = -2"), "{msg}");
}

#[test]
fn cosim_notes_a_step_other_than_the_controllers() {
    let dir = default_fmus();
    let o = ok(
        &[
            "cosim",
            "--plant",
            PLANT,
            "--controller",
            CONTROLLER,
            "--duration",
            "0.02",
            "--step",
            "0.002",
            "--out",
            "x",
        ],
        dir.path(),
    );
    assert!(
        stderr(&o).contains("note:") && stderr(&o).contains("DefaultExperiment"),
        "{}",
        stderr(&o)
    );
    let o = ok(
        &[
            "cosim",
            "--plant",
            PLANT,
            "--controller",
            CONTROLLER,
            "--duration",
            "0.02",
            "--out",
            "y",
        ],
        dir.path(),
    );
    assert!(!stderr(&o).contains("note:"), "{}", stderr(&o));
}

#[test]
fn cosim_names_swapped_fmus_and_lists_parameter_names() {
    let dir = default_fmus();
    let msg = fails(
        &[
            "cosim",
            "--plant",
            CONTROLLER,
            "--controller",
            PLANT,
            "--duration",
            "0.01",
            "--out",
            "x",
        ],
        dir.path(),
    );
    assert!(
        msg.contains("--plant") && msg.contains("is a SmartBeamController FMU"),
        "{msg}"
    );
    let msg = fails(
        &[
            "cosim",
            "--plant",
            PLANT,
            "--plant-set",
            "youngs_modulus=1e11",
            "--duration",
            "0.01",
            "--out",
            "x",
        ],
        dir.path(),
    );
    assert!(
        msg.contains("youngs_modulus") && msg.contains("E, "),
        "{msg}"
    );
    let msg = fails(
        &[
            "cosim",
            "--plant",
            PLANT,
            "--plant-set",
            "E=-5",
            "--duration",
            "0.01",
            "--out",
            "x",
        ],
        dir.path(),
    );
    let first = msg.lines().next().unwrap_or_default().to_string();
    assert!(!first.is_empty(), "{msg}");
    assert_eq!(msg.matches(first.trim()).count(), 1, "printed twice: {msg}");
}

#[test]
fn record_errors_name_the_record_not_the_config() {
    let dir = default_fmus();
    std::fs::write(dir.path().join("bad.csv"), "time,speed\n0,1\n0,2\n").unwrap();
    let msg = fails(
        &[
            "cosim",
            "--plant",
            PLANT,
            "--wind",
            "bad.csv",
            "--duration",
            "0.01",
            "--out",
            "x",
        ],
        dir.path(),
    );
    assert!(
        msg.contains("bad.csv") && !msg.contains("config file"),
        "{msg}"
    );
    // the demo reads the record before any other work: it writes nothing
    let msg = fails(&["demo", "--wind", "bad.csv", "--out", "d"], dir.path());
    assert!(msg.contains("bad.csv"), "{msg}");
    assert!(
        !dir.path().join("d").exists(),
        "{:?}",
        names(&dir.path().join("d"))
    );
    let msg = fails(
        &["wind", "--record", "bad.csv", "--out", "w2.csv"],
        dir.path(),
    );
    assert!(
        msg.contains("bad.csv") && !msg.contains("config file"),
        "{msg}"
    );
    std::fs::write(dir.path().join("bad.AT2"), "nothing\n").unwrap();
    let msg = fails(
        &["ground-motion", "--record", "bad.AT2", "--out", "g2.csv"],
        dir.path(),
    );
    assert!(
        msg.contains("bad.AT2") && !msg.contains("config file"),
        "{msg}"
    );
    let msg = fails(
        &["ground-motion", "--pga-g", "-0.3", "--out", "g3.csv"],
        dir.path(),
    );
    assert!(msg.contains("pga_g"), "{msg}");
}
