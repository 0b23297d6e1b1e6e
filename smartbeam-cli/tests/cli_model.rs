//! `smartbeam config` and `smartbeam model` as a user runs them: exit codes,
//! messages, and the `model.json` contents.

use crate::common;
use common::smartbeam;

#[test]
fn config_prints_parseable_defaults() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let out = smartbeam(&["config"], dir.path());
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("[beam]") && text.contains("Table I"),
        "{text}"
    );
    let parsed = smartbeam::config::Config::from_toml_str(&text, "stdout").unwrap();
    assert_eq!(parsed, smartbeam::config::Config::default());
}

#[test]
fn model_writes_model_json() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let out = smartbeam(&["model", "--out", "res"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("12.08"), "{stdout}");
    let text = std::fs::read_to_string(dir.path().join("res/model.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["format"], "smartbeam-model");
    assert_eq!(v["version"], 1);
    let shape = |k: &str| {
        let m = v[k].as_array().unwrap_or_else(|| panic!("{k}"));
        (m.len(), m[0].as_array().unwrap().len())
    };
    // Default beam: n = 4 free nodes, 8 DOFs, 16 states, 4 actuators.
    assert_eq!(shape("M"), (8, 8));
    assert_eq!(shape("K"), (8, 8));
    assert_eq!(shape("D"), (8, 8));
    assert_eq!(shape("A"), (16, 16));
    assert_eq!(shape("B"), (16, 4));
    assert_eq!(shape("G"), (16, 8));
    assert_eq!(shape("C"), (4, 16));
    assert_eq!(shape("J"), (4, 16));
    assert_eq!(shape("B_wind"), (16, 1));
    assert_eq!(shape("B_base"), (16, 1));
    let f: Vec<f64> = serde_json::from_value(v["frequencies_hz"].clone()).unwrap();
    assert_eq!(f.len(), 8);
    assert!((f[0] - 12.0897).abs() < 1e-3, "{f:?}");
    let x: Vec<f64> = serde_json::from_value(v["node_x"].clone()).unwrap();
    assert_eq!(x, vec![0.25, 0.5, 0.75, 1.0]);
    let plant = &v["plant"];
    assert_eq!(plant["inputs"].as_array().unwrap().len(), 4 + 1 + 8 + 1);
    assert_eq!(plant["outputs"].as_array().unwrap().len(), 4 + 4 + 4 + 2);
    assert_eq!(plant["outputs"][13], "base_moment");
    // The embedded config is the whole Config and reads back to the defaults.
    let cfg: smartbeam::config::Config = serde_json::from_value(v["config"].clone()).unwrap();
    assert_eq!(cfg, smartbeam::config::Config::default());
    // M in the file equals the library's (JSON floats round-trip exactly).
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let m: Vec<Vec<f64>> = serde_json::from_value(v["M"].clone()).unwrap();
    assert_eq!(m, lti::matrix_io::to_rows(&beam.mass()));
    // No temporary file left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path().join("res"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn model_with_custom_config() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    std::fs::write(
        dir.path().join("b.toml"),
        "[beam]\nelements = 8\npatches = []\n",
    )
    .unwrap();
    let out = smartbeam(&["model", "--config", "b.toml", "--out", "o"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("o/model.json")).unwrap())
            .unwrap();
    assert_eq!(v["A"].as_array().unwrap().len(), 32);
    assert_eq!(v["B"][0].as_array().map(|r| r.len()), Some(0));
}

fn assert_fails_naming(toml: &str, parts: &[&str]) {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    std::fs::write(dir.path().join("bad.toml"), toml).unwrap();
    let out = smartbeam(&["model", "--config", "bad.toml", "--out", "o"], dir.path());
    assert!(!out.status.success(), "accepted {toml}");
    let err = String::from_utf8_lossy(&out.stderr);
    for p in parts {
        assert!(err.contains(p), "stderr `{err}` lacks `{p}`");
    }
    assert!(!dir.path().join("o/model.json").exists());
}

#[test]
fn model_config_errors() {
    assert_fails_naming(
        "[beam]\nlength = -1.0\n",
        &["bad.toml", "beam.length", "-1"],
    );
    assert_fails_naming(
        "[beam]\nelements = 0\n",
        &["bad.toml", "beam.elements", "0"],
    );
    assert_fails_naming("[beam]\nwidht = 0.1\n", &["bad.toml", "widht"]);
    assert_fails_naming("[beam]\nelements = \"4\"\n", &["bad.toml", "elements"]);
    assert_fails_naming(
        "[beam]\n[[beam.patches]]\nstart = 0.0\nend = 0.6\n",
        &["bad.toml", "beam.patches[0].end", "0.6"],
    );
}

#[test]
fn model_missing_config_file() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let out = smartbeam(&["model", "--config", "nope.toml"], dir.path());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.toml"));
}
