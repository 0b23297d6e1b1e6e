//! The `[wind]` section and the wind record: the pressure of Eq. 48, the settings'
//! refusals and the CSV written atomically and read back.

use smartbeam::wind::{read_record, synthesize, WindConfig, WindSeries};

#[test]
fn pressure_is_eq_48() {
    let cfg = WindConfig::default();
    let s = WindSeries {
        dt: 1.0,
        speed: vec![0.0, 6.0, 10.0],
    };
    let p = s.pressure(&cfg);
    // 1/2 * 1.225 * 1.5 * V^2
    assert_eq!(p[0], 0.0);
    assert!((p[1] - 0.5 * 1.225 * 1.5 * 36.0).abs() < 1e-12);
    assert!((p[2] - 91.875).abs() < 1e-12);
}

#[test]
fn invalid_settings_are_named() {
    let cfg = WindConfig {
        sample_time: -1.0,
        ..WindConfig::default()
    };
    let msg = cfg.validate().unwrap_err().to_string();
    assert!(msg.contains("wind.sample_time = -1"), "{msg}");
    let cfg = WindConfig {
        turbulence_intensity: f64::NAN,
        ..WindConfig::default()
    };
    let msg = cfg.validate().unwrap_err().to_string();
    assert!(msg.contains("turbulence_intensity"), "{msg}");
}

#[test]
fn csv_written_atomically_and_readable() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let path = dir.path().join("w.csv");
    let cfg = WindConfig {
        duration: 2.0,
        sample_time: 0.01,
        ..WindConfig::default()
    };
    let s = synthesize(&cfg).unwrap();
    s.write_csv(&path, &cfg).unwrap();
    let names = smartbeam::output::entry_names(dir.path()).unwrap();
    assert_eq!(names, ["w.csv"], "no temporary file left");
    let back = read_record(&path, cfg.sample_time, cfg.max_gap).unwrap();
    assert_eq!(back.len(), s.len());
    for (a, b) in back.speed.iter().zip(&s.speed) {
        // Written with shortest round-trip formatting: exact up to the
        // resampling arithmetic (t = k dt recomputed), i.e. a few ulps.
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
    }
}
