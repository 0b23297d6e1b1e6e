//! The demo's robust comparison: the tip and voltage figures of each run.

use smartbeam::cosim::CosimResult;
use smartbeam_cli::demo::robust::{compare, tip_stats};

/// A result with `time`, `w[2]` = A sin(2π f t) and `u[1]`, `u[2]`.
fn result(amp: f64, volts: (f64, f64)) -> CosimResult {
    let columns: Vec<String> = ["time", "w[2]", "u[1]", "u[2]"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    // 10 full periods of 5 Hz sampled at 1 kHz (rows 0..=2000)
    let rows = 2001;
    let mut data = Vec::with_capacity(rows * 4);
    for k in 0..rows {
        let t = k as f64 * 1e-3;
        let s = (2.0 * std::f64::consts::PI * 5.0 * t).sin();
        data.extend([t, amp * s, volts.0 * s, -volts.1 * s.abs()]);
    }
    CosimResult {
        columns,
        data,
        rows,
        loop_seconds: 0.0,
    }
}

/// Peak and RMS of a sampled sine: the peak is A (t = 1/20 s is a
/// sample), the RMS over whole periods (200 samples each: Σ sin² = 100
/// exactly) A/√2 up to the one extra zero end sample (relative 1/4002);
/// the peak voltage is the larger of the actuators' amplitudes.
#[test]
fn comparison_rows_are_the_tip_peaks_and_rms_of_each_run() {
    let (open_n, open_w) = (result(4e-3, (0.0, 0.0)), result(6e-3, (0.0, 0.0)));
    let (h_n, h_w) = (result(1e-3, (200.0, 100.0)), result(5e-3, (500.0, 300.0)));
    let (d_n, d_w) = (result(1.5e-3, (150.0, 180.0)), result(2e-3, (250.0, 50.0)));
    let (on, ow, rows) = compare(
        &open_n,
        &open_w,
        &[
            ("H-inf", 36, 1.29, &h_n, &h_w),
            ("D-K (reduced)", 40, 0.49, &d_n, &d_w),
        ],
        "w[2]",
        2,
    )
    .unwrap();
    let close = |a: f64, b: f64, tol: f64| (a / b - 1.0).abs() < tol;
    assert!(close(on, 4e-3, 1e-12) && close(ow, 6e-3, 1e-12));
    let want = [(1e-3, 200.0, 5e-3, 500.0), (1.5e-3, 180.0, 2e-3, 250.0)];
    for (r, (np, nv, wp, wv)) in rows.iter().zip(want) {
        assert!(close(r.nominal_tip_peak, np, 1e-12), "{r:?}");
        assert!(close(r.worst_tip_peak, wp, 1e-12), "{r:?}");
        assert!(close(r.nominal_peak_voltage, nv, 1e-12), "{r:?}");
        assert!(close(r.worst_peak_voltage, wv, 1e-12), "{r:?}");
        assert!(close(r.nominal_tip_rms, np / 2f64.sqrt(), 1e-3), "{r:?}");
        assert!(close(r.worst_tip_rms, wp / 2f64.sqrt(), 1e-3), "{r:?}");
    }
    assert_eq!((rows[0].order, rows[1].order), (36, 40));
    assert!(tip_stats(&h_n, "w[9]", 2).is_err());
}
