//! Recorded ground motions: PEER `.AT2` files in their header spellings and units,
//! time/acceleration CSV in its layouts and units, and the refusals naming line and
//! value.

use smartbeam::ground::{parse_at2, parse_csv, read_record};

/// A record in the published NGA-West2 layout: 4 header lines, then five
/// values per line in E format (g), the last line short.
fn at2_text(values: &[f64], dt: f64, npts_line: &str) -> String {
    let mut s = String::from(
        "PEER NGA STRONG MOTION DATABASE RECORD\n\
         TEST EVENT 01/01/2000, SYNTHETIC STATION, 090\n\
         ACCELERATION TIME SERIES IN UNITS OF G\n",
    );
    s.push_str(
        &npts_line
            .replace("{n}", &values.len().to_string())
            .replace("{dt}", &format!("{dt:.4}")),
    );
    s.push('\n');
    for chunk in values.chunks(5) {
        for v in chunk {
            s.push_str(&format!("  {v:.7E}"));
        }
        s.push('\n');
    }
    s
}

fn values(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.1 * ((k as f64) * 0.37).sin() - 0.003 * k as f64)
        .collect()
}

#[test]
fn at2_both_header_spellings() {
    let v = values(13);
    for header in [
        "NPTS=   {n}, DT=   {dt} SEC",
        "NPTS={n},DT={dt}",
        "   {n}   {dt}   NPTS, DT",
    ] {
        let text = at2_text(&v, 0.005, header);
        let g = parse_at2(&text, "rec.AT2").unwrap_or_else(|e| panic!("{header}: {e}"));
        assert_eq!(g.dt, 0.005, "{header}");
        assert_eq!(g.len(), 13);
        for (a, b) in g.accel.iter().zip(&v) {
            // {:.7E} keeps 8 significant digits: at most 5e-8 of the value.
            let want = b * 9.80665;
            assert!(
                (a - want).abs() <= 5e-8 * want.abs() * 1.01,
                "{a} vs {want}"
            );
        }
    }
    // Older spelling with DT first, a Fortran D exponent and .-leading numbers.
    let text = "PEER STRONG MOTION DATABASE RECORD\nX\nACCELERATION TIME HISTORY IN UNITS OF G\n\
                .0200 3 DT, NPTS\n .1D-01 -.2E-01\n 0.3\n";
    let g = parse_at2(text, "old.at2").unwrap();
    assert_eq!(g.dt, 0.02);
    assert_eq!(g.accel.len(), 3);
    assert!((g.accel[0] - 0.01 * 9.80665).abs() < 1e-15);
    assert!((g.accel[1] + 0.02 * 9.80665).abs() < 1e-15);
    // Units other than g.
    let cm = "T\nX\nACCELERATION TIME SERIES IN UNITS OF CM/S/S\nNPTS= 2, DT= .01 SEC\n 100. 50.\n";
    assert_eq!(parse_at2(cm, "c.at2").unwrap().accel, vec![1.0, 0.5]);
}

#[test]
fn at2_refusals_name_line_and_value() {
    let v = values(7);
    let good = at2_text(&v, 0.01, "NPTS=   {n}, DT=   {dt} SEC");
    // (replace, by, the line the error names, what it says)
    #[rustfmt::skip]
    let edits = [
        ("NPTS=   7", "NPTS=   9", "", "NPTS = 9 (line 4) but the file has 7 values"),
        ("NPTS=   7", "NPTS=   5", "line 6", "more values than NPTS = 5"),
        ("NPTS=   7", "NPTS=   x7", "line 4", "NPTS `x7` is not an integer"),
        ("DT=   0.0100", "DT=   -0.0100", "line 4", "DT `-0.0100` is not a positive"),
        ("DT=   0.0100", "DT=   zero", "line 4", "DT `zero`"),
        ("UNITS OF G", "UNITS OF FURLONG/FORTNIGHT", "line 3", "unknown units `FURLONG/FORTNIGHT`"),
        ("ACCELERATION TIME SERIES IN UNITS OF G", "VELOCITY TIME SERIES IN UNITS OF CM/S",
         "line 3", "not an acceleration record"),
        ("NPTS=   7, DT=   0.0100 SEC", "SEVEN POINTS", "", "no `NPTS= n, DT= dt SEC`"),
    ];
    let mut cases: Vec<(String, &str, &str)> = edits
        .iter()
        .map(|&(from, to, line, what)| (good.replace(from, to), line, what))
        .collect();
    let mut bad_value = good.clone();
    let tail = bad_value.rfind("  ").unwrap();
    bad_value.replace_range(tail.., "  1.2.3\n");
    cases.push((bad_value, "line 6", "value `1.2.3` is not a number"));
    for (text, line, what) in cases {
        let msg = parse_at2(&text, "rec.AT2").unwrap_err().to_string();
        assert!(
            msg.contains("ground-motion record `rec.AT2`")
                && msg.contains(line)
                && msg.contains(what),
            "{what:?} -> {msg}"
        );
    }
    // A non-finite value names its line.
    let nan = good.replacen("\n  ", "\n  NaN  ", 1);
    let msg = parse_at2(&nan, "rec.AT2").unwrap_err().to_string();
    assert!(
        msg.contains("line 5") && msg.contains("`NaN` is not finite"),
        "{msg}"
    );
}

#[test]
fn at2_file_written_and_read_through_read_record() {
    let dir = smartbeam::output::ScratchDir::new("ground-test").unwrap();
    let p = dir.path().join("RSN0_TEST_090.AT2");
    let v = values(11);
    std::fs::write(&p, at2_text(&v, 0.01, "NPTS=   {n}, DT=   {dt} SEC")).unwrap();
    let g = read_record(&p, 0.005).unwrap();
    assert_eq!((g.len(), g.dt), (11, 0.01));
    let e = read_record(&dir.path().join("none.AT2"), 0.01)
        .unwrap_err()
        .to_string();
    assert!(e.contains("none.AT2"), "{e}");
}

#[test]
fn csv_layouts_and_units() {
    let g = parse_csv("0,1\n0.01,2\n0.02,3\n", "r.csv", 0.005).unwrap();
    assert_eq!((g.dt, g.accel.clone()), (0.01, vec![1.0, 2.0, 3.0]));
    let g = parse_csv("time [s],acceleration [g]\n0,1\n0.5,0\n", "r.csv", 0.1).unwrap();
    assert_eq!(g.accel, vec![9.80665, 0.0]);
    let g = parse_csv("# lab\nt(ms);acc(gal)\n0;100\n10;50,5\n", "r.csv", 0.1).unwrap();
    assert_eq!(g.dt, 0.01);
    assert_eq!(g.accel, vec![1.0, 0.505]);
    let g = parse_csv("t a_g\n5 0\n6 1\n", "r.csv", 0.5).unwrap();
    assert_eq!(g.dt, 1.0); // shifted to start at 0 implicitly (uniform)
                           // Irregular times: resampled by linear interpolation at sample_time.
    let g = parse_csv("time,acc\n0,0\n0.3,3\n1.0,3\n", "r.csv", 0.25).unwrap();
    assert_eq!(g.dt, 0.25);
    assert_eq!(g.len(), 5);
    assert!((g.accel[1] - 2.5).abs() < 1e-12 && (g.accel[4] - 3.0).abs() < 1e-12);
}

#[test]
fn csv_refusals_name_line_and_value() {
    let cases = [
        (
            "time,acc\n0,1\n0,2\n",
            "line 3",
            "time 0 s does not increase",
        ),
        (
            "time,acc\n0,1\n1,abc\n",
            "line 3",
            "acceleration `abc` is not a finite number",
        ),
        (
            "time,acc\n0,1\nx,1\n",
            "line 3",
            "time `x` is not a finite number",
        ),
        ("time,acc\n0,1\n1,inf\n", "line 3", "acceleration `inf`"),
        (
            "time,acc\n0,1\n1\n",
            "line 3",
            "expected at least 2 columns, found 1",
        ),
        (
            "time,acc [furlong/s^2]\n0,1\n",
            "line 1",
            "unknown acceleration unit `furlong/s^2`",
        ),
        ("time [h],acc\n0,1\n", "line 1", "unknown time unit `h`"),
        ("when,acc\n0,1\n", "line 1", "no time column"),
        ("time,speed\n0,1\n", "line 1", "no acceleration column"),
        ("time,acc\n0,1\n", "", "at least 2 samples, found 1"),
        ("# only a comment\n", "", "no data"),
    ];
    for (text, line, what) in cases {
        let msg = parse_csv(text, "gm.csv", 0.01).unwrap_err().to_string();
        assert!(
            msg.contains("ground-motion record `gm.csv`")
                && msg.contains(line)
                && msg.contains(what),
            "{text:?} -> {msg}"
        );
    }
}
