//! A run's summary: peak and RMS of a sine, and the summary of a small record.

use smartbeam::cosim::summary::{peak_rms, RunSummary};
use smartbeam::cosim::CosimResult;

#[test]
fn peak_and_rms_of_a_sine() {
    let x: Vec<f64> = (0..1000)
        .map(|k| 2.0 * (std::f64::consts::TAU * k as f64 / 1000.0).sin())
        .collect();
    let (p, r) = peak_rms(&x);
    assert!((p - 2.0).abs() < 1e-12);
    // RMS of A sin over whole periods is A / sqrt(2) exactly (discrete orthogonality).
    assert!((r - 2.0 / 2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn summary_of_a_small_record() {
    // w[2] is the tip; u[1] hits the 10 V limit in rows 1 and 2.
    let columns = [
        "time",
        "p_wind",
        "w[1]",
        "w[2]",
        "base_shear",
        "base_moment",
        "u[1]",
        "saturation_count",
    ];
    let data = vec![
        0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0, //
        0.1, 0.0, 0.1, 3.0, -2.0, -1.0, 10.0, 1.0, //
        0.2, 0.0, 0.1, -4.0, 0.5, 0.25, -10.0, 2.0, //
        0.3, 0.0, 0.1, 0.0, 0.0, 3.0, 5.0, 2.0,
    ];
    let r = CosimResult {
        columns: columns.iter().map(|s| s.to_string()).collect(),
        data,
        rows: 4,
        loop_seconds: 0.0,
    };
    let s = RunSummary::of(&r, 0.1, 10.0);
    assert_eq!(s.tip_peak, 4.0);
    assert_eq!(s.tip_rms, (25.0f64 / 4.0).sqrt());
    assert_eq!(s.peak_voltage, 10.0);
    assert!((s.saturation_time - 0.2).abs() < 1e-15);
    assert_eq!(s.saturation_count, 2.0);
    assert_eq!(s.base_shear_peak, 2.0);
    assert_eq!(s.base_shear_rms, (5.25f64 / 4.0).sqrt());
    assert_eq!(s.base_moment_peak, 3.0);
    assert_eq!(s.base_moment_rms, (10.3125f64 / 4.0).sqrt());
}
