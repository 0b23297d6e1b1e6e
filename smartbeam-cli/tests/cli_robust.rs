//! `smartbeam robust --dk --order N` as a user runs it, on a reduced grid
//! (modes below 30 Hz only) so it stays quick: the files it writes, their
//! agreement with each other, and that every controller file is one the
//! controller FMU's reader accepts with the order it claims.

use std::process::Command;

const CONFIG: &str = r#"
[uncertainty]
freq_min_hz = 1.0
freq_max_hz = 30.0
freq_points = 4
mode_points = 3
samples = 16
# the parameter list is the default: E, rho, damping, d31 at +-25 %

[uncertainty.dk]
max_iterations = 1
fit_order = 1
"#;

#[test]
fn robust_dk_and_reduction_write_consistent_files() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    std::fs::write(dir.path().join("cfg.toml"), CONFIG).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_smartbeam"))
        .args([
            "robust", "--config", "cfg.toml", "--dk", "--order", "30", "--out", "res",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let res = dir.path().join("res");
    for f in [
        "mu.csv",
        "mu_dk.csv",
        "mu_reduced.csv",
        "robust_summary.json",
    ] {
        assert!(res.join(f).is_file(), "{f} missing:\n{stdout}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("robust_summary.json")).unwrap())
            .unwrap();
    // mu.csv's peak is the summary's RP upper peak.
    let csv = std::fs::read_to_string(res.join("mu.csv")).unwrap();
    let peak = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    let rp = summary["hinf"]["rp"]["peak_upper"].as_f64().unwrap();
    assert!((peak / rp - 1.0).abs() < 1e-5, "csv {peak} vs summary {rp}");
    // D-K: iteration 0 is the H∞ controller, the best is kept.
    let its = summary["dk"]["iterations"].as_array().unwrap();
    assert_eq!(its[0]["iteration"], 0);
    let best = summary["dk"]["best"].as_u64().unwrap() as usize;
    let min = its
        .iter()
        .map(|i| i["mu_peak"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(its[best]["mu_peak"].as_f64().unwrap(), min);
    // The complex-vs-mixed comparison reports the kept iteration's D-K
    // objective (complex μ by default) beside the D-K analysis' mixed RP bound.
    assert_eq!(summary["dk"]["objective_mu_peak"].as_f64().unwrap(), min);
    // with where it peaks: on the D-step's grid, which can extend below and
    // above the analysis grid
    let hz = summary["dk"]["objective_mu_peak_hz"].as_f64().unwrap();
    assert_eq!(its[best]["mu_peak_hz"].as_f64().unwrap(), hz);
    assert!(hz.is_finite() && hz > 0.0);
    assert_eq!(summary["dk"]["d_step"], "complex");
    assert!(
        summary["dk"]["report"]["rp"]["peak_upper"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    // Every stage's time is recorded, D-K included.
    let stages = summary["stage_seconds"].as_array().unwrap();
    assert!(stages.iter().any(|s| s[0] == "D-K iteration"), "{stages:?}");
    let dk = fmu_controller::ControllerFile::load(res.join("controller_dk.json")).unwrap();
    assert_eq!(
        dk.state_space().nstates() as u64,
        its[best]["controller_order"].as_u64().unwrap()
    );
    // Reduction: the order asked for, the a-priori bound holds.
    let red = fmu_controller::ControllerFile::load(res.join("controller_reduced.json")).unwrap();
    assert_eq!(
        red.state_space().nstates(),
        30.min(dk.state_space().nstates())
    );
    let r = &summary["reduced"];
    assert_eq!(r["samples"]["samples"].as_u64().unwrap(), 16, "{r}");
    let (err, bound) = (
        r["error"].as_f64().unwrap(),
        r["error_bound"].as_f64().unwrap(),
    );
    assert!(
        err <= bound * (1.0 + 1e-6),
        "||K-Kr|| {err} > bound {bound}"
    );
    let hsv = r["hankel_singular_values"].as_array().unwrap();
    assert!(
        err >= hsv[30].as_f64().unwrap() * (1.0 - 1e-3),
        "error below sigma_31"
    );
}

/// `--order N` at or above the controller's order (the H∞ controller here,
/// as when D-K keeps its start) keeps the controller whole instead of
/// refusing after the analysis: the reduced file is the controller, with
/// error and a-priori bound zero.
#[test]
fn order_above_the_controllers_keeps_it_whole() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    std::fs::write(dir.path().join("cfg.toml"), CONFIG).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_smartbeam"))
        .args([
            "robust", "--config", "cfg.toml", "--order", "50", "--quiet", "--out", "res",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let res = dir.path().join("res");
    let red = fmu_controller::ControllerFile::load(res.join("controller_reduced.json")).unwrap();
    let hinf = smartbeam::robust::workflow::hinf_controller(
        &smartbeam::config::Config::default().beam,
        &smartbeam::config::Config::default().control,
    )
    .unwrap();
    assert_eq!(red.state_space(), hinf);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("robust_summary.json")).unwrap())
            .unwrap();
    let r = &summary["reduced"];
    assert_eq!(r["error_bound"].as_f64().unwrap(), 0.0, "{r}");
    assert_eq!(r["error"].as_f64().unwrap(), 0.0, "{r}");
    assert_eq!(r["order"].as_u64().unwrap(), 36, "{r}");
    // The kept controller is the H∞ one, so its own sampled check (the same
    // seeded beams, run again on the reduced loop) finds what the H∞ check found.
    assert_eq!(r["samples"], summary["hinf_samples"], "{r}");
    assert_eq!(r["samples"]["samples"].as_u64().unwrap(), 16, "{r}");
}
