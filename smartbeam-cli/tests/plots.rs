//! The plots: PNG output, tick labels, the min/max envelope of long series.

use smartbeam_cli::plots::*;

#[test]
fn writes_a_png_with_log_axes() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let path = dir.path().join("p.png");
    let f: Vec<f64> = (0..200)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 199.0))
        .collect();
    let mag: Vec<f64> = f.iter().map(|w| 1.0 / (1.0 + w * w).sqrt()).collect();
    let lin = Panel {
        title: "time".into(),
        x_label: "t [s]".into(),
        y_label: "w [m]".into(),
        series: vec![
            Series::new("a", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, -1.0], 0),
            Series::new("limit", vec![0.0, 2.0], vec![0.5, 0.5], 1).dashed(),
        ],
        ..Panel::default()
    };
    let log = Panel {
        title: "bode".into(),
        x_label: "f [Hz]".into(),
        y_label: "|W|".into(),
        x_log: true,
        y_log: true,
        series: vec![Series::new("W", f, mag, 2)],
    };
    write_png(&path, &[lin, log], 2).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let names = smartbeam::output::entry_names(dir.path()).unwrap();
    assert_eq!(names, ["p.png"], "no temporary file left");
}

#[test]
fn tick_labels_are_short_and_exact() {
    let cases = [
        (500.0, "500"),
        (-500.0, "-500"),
        (0.0, "0"),
        (0.25, "0.25"),
        (10.0, "10"),
        (1e-5, "1e-5"),
        (9.999999999999999e-5, "1e-4"),
        (2.5e6, "2.5e6"),
        (0.1 + 0.2, "0.3"),
        (-1e-12, "-1e-12"),
        (1234.5678, "1235"),
    ];
    for (v, want) in cases {
        assert_eq!(tick_label(v), want, "{v}");
    }
}

/// The envelope keeps each bucket's extrema (so the drawn band has the
/// signal's true min and max per column), stays in x order, and is short.
#[test]
fn envelope_keeps_extrema_in_order() {
    let n = 60_001;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            (t, (t * 75.0).sin() + 0.3 * (t * 1234.5).sin())
        })
        .collect();
    let e = envelope(&pts, 500);
    assert!(e.len() <= 4 * 500 && e.len() >= 2 * 500, "{}", e.len());
    assert!(e.windows(2).all(|w| w[0].0 <= w[1].0));
    assert_eq!(e.first(), pts.first());
    assert_eq!(e.last(), pts.last());
    let width = 60.0 / 500.0;
    for b in 0..500 {
        let inb = |x: f64| ((x / width) as usize).min(499) == b;
        let mx = |v: &[(f64, f64)], f: fn(f64, f64) -> f64, z: f64| {
            v.iter().filter(|p| inb(p.0)).map(|p| p.1).fold(z, f)
        };
        assert_eq!(
            mx(&e, f64::max, f64::MIN),
            mx(&pts, f64::max, f64::MIN),
            "bucket {b}"
        );
        assert_eq!(
            mx(&e, f64::min, f64::MAX),
            mx(&pts, f64::min, f64::MAX),
            "bucket {b}"
        );
    }
    assert_eq!(snap(-1.388e-17, -0.1, 0.4, false), 0.0);
    assert_eq!(snap(1e-11, 1e-11, 0.1, true), 1e-11);
    // short series pass through
    assert_eq!(envelope(&pts[..100], 500), pts[..100].to_vec());
}

#[test]
fn log_axis_without_positive_data_is_refused() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let path = dir.path().join("q.png");
    let p = Panel {
        title: "bad".into(),
        y_log: true,
        series: vec![Series::new("z", vec![1.0, 2.0], vec![0.0, -1.0], 0)],
        ..Panel::default()
    };
    let msg = write_png(&path, &[p], 1).unwrap_err().to_string();
    assert!(msg.contains("bad") && msg.contains("positive"), "{msg}");
    assert!(!path.exists());
}
