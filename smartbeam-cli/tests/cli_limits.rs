//! Hostile sizes and values on the command line and in the config are refused with
//! an error naming the config file, the key, the value and (for sizes) the limit:
//! exit code 1, never an allocation abort (134) or a panic (101). Every command
//! validates the whole config, whichever sections it uses.

use std::path::Path;

use crate::common;
use common::smartbeam;

/// Runs a command that must be refused; returns its stderr after checking the exit
/// code, that every `needle` is in the message and that nothing was written.
fn refused(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let before = std::fs::read_dir(dir).unwrap().count();
    let o = smartbeam(args, dir);
    let msg = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{args:?}: {msg}");
    for n in needles {
        assert!(msg.contains(n), "{args:?}: `{n}` not in: {msg}");
    }
    assert_eq!(
        std::fs::read_dir(dir).unwrap().count(),
        before,
        "{args:?} wrote something"
    );
    msg
}

fn config(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

#[test]
fn sizes_over_their_limits_are_refused_by_key() {
    let d = smartbeam::output::ScratchDir::new("test").unwrap();
    let dir = d.path();
    for (name, n) in [("e1.toml", "100000"), ("e2.toml", "9223372036854775807")] {
        config(
            dir,
            name,
            &format!("[beam]\nelements = {n}\npatches = []\n"),
        );
        refused(
            dir,
            &["model", "--config", name, "--out", "o"],
            &[name, "beam.elements", n],
        );
    }
    config(dir, "f.toml", "[control]\nfreq_points = 100000000\n");
    refused(
        dir,
        &["weights", "--config", "f.toml", "--out", "o"],
        &["f.toml", "control.freq_points = 100000000", "100000"],
    );
    refused(
        dir,
        &[
            "wind",
            "--duration",
            "1e12",
            "--sample-time",
            "0.5",
            "--out",
            "w.csv",
        ],
        &["<defaults>", "wind.duration = 1000000000000", "100000000"],
    );
    config(
        dir,
        "w.toml",
        "[wind]\nduration = 1e6\nsample_time = 0.001\n",
    );
    refused(
        dir,
        &["wind", "--config", "w.toml", "--out", "w.csv"],
        &["w.toml", "wind.duration = 1000000", "100000000"],
    );
    // The record's resampling is sized before it is allocated.
    std::fs::write(dir.join("r.csv"), "time,speed\n0,5\n1,6\n").unwrap();
    let msg = refused(
        dir,
        &[
            "wind",
            "--record",
            "r.csv",
            "--sample-time",
            "1e-12",
            "--out",
            "w.csv",
        ],
        &["r.csv", "wind.sample_time", "100000000"],
    );
    assert!(!msg.contains("memory allocation"), "{msg}");
    refused(
        dir,
        &[
            "cosim",
            "--plant",
            "none.fmu",
            "--duration",
            "1e6",
            "--out",
            "c",
        ],
        &[
            "simulation.duration = 1000000",
            "1000000000 steps",
            "100000000",
        ],
    );
}

#[test]
fn every_command_validates_the_whole_config() {
    let d = smartbeam::output::ScratchDir::new("test").unwrap();
    let dir = d.path();
    config(dir, "s.toml", "[simulation]\nstep = nan\n");
    refused(
        dir,
        &["model", "--config", "s.toml", "--out", "o"],
        &["s.toml", "simulation.step = NaN"],
    );
    config(dir, "u.toml", "[control]\nu_max = -5.0\n");
    refused(
        dir,
        &["model", "--config", "u.toml", "--out", "o"],
        &["u.toml", "control.u_max", "-5"],
    );
    config(dir, "g.toml", "[wind]\nmax_gap = nan\n");
    refused(
        dir,
        &[
            "cosim", "--plant", "p.fmu", "--config", "g.toml", "--out", "c",
        ],
        &["g.toml", "wind.max_gap = NaN"],
    );
    config(dir, "a.toml", "[wind]\nair_density = nan\n");
    refused(
        dir,
        &[
            "cosim", "--plant", "p.fmu", "--config", "a.toml", "--out", "c",
        ],
        &["a.toml", "wind.air_density = NaN"],
    );
    refused(
        dir,
        &["cosim", "--plant", "p.fmu", "--step", "nan", "--out", "c"],
        &[
            "<defaults> with the command-line options",
            "simulation.step = NaN",
        ],
    );
    // A list under [control.weights] is per channel: three entries for four
    // regulated outputs is an error, not a shaping filter read positionally.
    config(dir, "e.toml", "[control.weights]\ne = [1.0, 2.0, 3.0]\n");
    refused(
        dir,
        &["weights", "--config", "e.toml", "--out", "o"],
        &["e.toml", "control.weights.e", "3 entries", "4 channels"],
    );
}

#[test]
fn a_design_error_names_the_config_file() {
    let d = smartbeam::output::ScratchDir::new("test").unwrap();
    // Node 5 does not exist on the default 4-element beam: only known once the
    // beam is built, and still reported with the file.
    config(
        d.path(),
        "m.toml",
        "[control]\nmeasured = { nodes = [5] }\n",
    );
    for cmd in ["synth", "weights"] {
        refused(
            d.path(),
            &[cmd, "--config", "m.toml", "--out", "o"],
            &["m.toml", "control.measured", "node 5"],
        );
    }
}

#[test]
fn a_list_weight_is_per_channel() {
    use smartbeam::design::{WeightEntry, WeightSpec};
    let cfg = smartbeam::config::Config::from_toml_str(
        "[control.weights]\ne = [1.0, 2.0, 3.0, 4.0]\n",
        "e.toml",
    )
    .unwrap();
    assert_eq!(
        cfg.control.weights.e,
        WeightSpec::PerChannel(
            [1.0, 2.0, 3.0, 4.0]
                .into_iter()
                .map(WeightEntry::Constant)
                .collect()
        )
    );
}

#[test]
fn a_plant_file_with_an_unknown_key_is_refused() {
    let d = smartbeam::output::ScratchDir::new("test").unwrap();
    let dir = d.path();
    let o = smartbeam(&["synth", "--plant-only", "--out", "p"], dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("p/plant_generalized.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["B3"] = serde_json::json!([[1.0]]);
    std::fs::write(dir.join("bad.json"), v.to_string()).unwrap();
    refused(
        dir,
        &["synth", "--plant", "bad.json", "--out", "s"],
        &["bad.json", "B3"],
    );
}

#[test]
fn a_missing_file_shows_the_os_error_once() {
    let d = smartbeam::output::ScratchDir::new("test").unwrap();
    let msg = refused(
        d.path(),
        &["wind", "--record", "missing.csv", "--out", "w.csv"],
        &["missing.csv", "(os error 2)"],
    );
    assert_eq!(msg.matches("(os error 2)").count(), 1, "{msg}");
}
