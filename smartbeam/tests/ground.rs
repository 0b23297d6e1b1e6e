//! The `[ground_motion]` section and the ground-motion record: the defaults against
//! the printed section, the settings' refusals, the CSV written atomically and read
//! back, the Arias intensity.

use serde::Deserialize;
use smartbeam::ground::{
    read_record, synthesize, GroundMotion, GroundMotionConfig, DEFAULT_TOML, STANDARD_GRAVITY,
};

#[test]
fn defaults_are_valid_and_documented() {
    let cfg = GroundMotionConfig::default();
    cfg.validate().unwrap();
    // The printed section parses back to the defaults (the top-level
    // config test checks the whole file; this pins the section itself).
    #[derive(Deserialize)]
    struct Wrap {
        ground_motion: GroundMotionConfig,
    }
    let w: Wrap = toml::from_str(DEFAULT_TOML).unwrap();
    assert_eq!(w.ground_motion, cfg);
}

#[test]
fn invalid_settings_are_named() {
    let cases: Vec<(GroundMotionConfig, &str)> = vec![
        (
            GroundMotionConfig {
                pga_g: -0.1,
                ..Default::default()
            },
            "ground_motion.pga_g = -0.1: must be a positive number",
        ),
        (
            GroundMotionConfig {
                site_damping: f64::NAN,
                ..Default::default()
            },
            "ground_motion.site_damping = NaN",
        ),
        (
            GroundMotionConfig {
                sample_time: 0.5,
                ..Default::default()
            },
            "ground_motion.site_frequency = 2.5: must be below the Nyquist",
        ),
        (
            GroundMotionConfig {
                sample_time: 15.0,
                ..Default::default()
            },
            "ground_motion.sample_time = 15: must be at most half",
        ),
        (
            GroundMotionConfig {
                highpass_frequency: 3.0,
                ..Default::default()
            },
            "ground_motion.highpass_frequency = 3",
        ),
        (
            GroundMotionConfig {
                strong_motion_end: 1.0,
                ..Default::default()
            },
            "ground_motion.strong_motion_end = 1",
        ),
        (
            GroundMotionConfig {
                decay_rate: -1.0,
                ..Default::default()
            },
            "ground_motion.decay_rate = -1: must be a non-negative number",
        ),
        (
            GroundMotionConfig {
                rise_time: 30.0,
                strong_motion_end: 30.0,
                ..Default::default()
            },
            "ground_motion.rise_time = 30",
        ),
    ];
    for (cfg, want) in cases {
        let msg = cfg.validate().unwrap_err().to_string();
        assert!(msg.contains(want), "{msg} lacks {want}");
    }
}

#[test]
fn csv_is_atomic_and_reads_back_exactly() {
    let dir = smartbeam::output::ScratchDir::new("ground-test").unwrap();
    let path = dir.path().join("gm.csv");
    let cfg = GroundMotionConfig {
        duration: 2.0,
        rise_time: 0.5,
        strong_motion_end: 1.0,
        ..Default::default()
    };
    let g = synthesize(&cfg).unwrap();
    g.write_csv(&path).unwrap();
    let names = smartbeam::output::entry_names(dir.path()).unwrap();
    assert_eq!(names, ["gm.csv"]);
    let back = read_record(&path, cfg.sample_time).unwrap();
    assert_eq!(back.len(), g.len());
    // Shortest round-trip numbers: the values come back bit for bit; dt is
    // recomputed from the written times, (t_N − t_0)/N, so within ulps.
    assert_eq!(back.accel, g.accel);
    assert!((back.dt - g.dt).abs() < 1e-15, "{} vs {}", back.dt, g.dt);
    // Writing into a missing directory fails with the path, leaving nothing.
    let bad = dir.path().join("no/such/dir/gm.csv");
    let e = g.write_csv(&bad).unwrap_err().to_string();
    assert!(e.contains("no/such/dir"), "{e}");
}

#[test]
fn arias_intensity_of_a_sine() {
    // a = A sin(2 pi t / T) over whole periods: int a^2 = A^2 D / 2.
    let (amp, dt, n) = (2.0, 1e-3, 4001);
    let g = GroundMotion {
        dt,
        accel: (0..n)
            .map(|k| amp * (std::f64::consts::TAU * k as f64 * dt).sin())
            .collect(),
    };
    let want = std::f64::consts::PI / (2.0 * STANDARD_GRAVITY) * amp * amp * 4.0 / 2.0;
    // The trapezoidal rule on a periodic integrand over whole periods is
    // exact up to round-off.
    assert!((g.arias_intensity() - want).abs() < 1e-9 * want);
    assert!((g.rms() - amp / 2f64.sqrt()).abs() < 1e-3);
    assert_eq!(g.duration(), 4.0);
}
