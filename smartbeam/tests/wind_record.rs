//! Measured wind records: headerless and header layouts with their units, irregular
//! sampling, and the refusals naming file and line.

use smartbeam::output::ScratchDir;
use smartbeam::wind::{read_record, WindSeries};

/// Reads `text` as the record file `name` at `sample_time` with `max_gap`; the error
/// is the reader's message with the file's directory left out, so it names the file
/// as `name`.
fn parse_record(
    text: &str,
    name: &str,
    sample_time: f64,
    max_gap: f64,
) -> Result<WindSeries, String> {
    let dir = ScratchDir::new("wind-record").unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    let shown_dir = format!("{}/", dir.path().display());
    read_record(&path, sample_time, max_gap).map_err(|e| e.to_string().replace(&shown_dir, ""))
}

fn parse(text: &str) -> Result<WindSeries, String> {
    parse_record(text, "rec.csv", 0.5, 2.0)
}

#[test]
fn implausible_speed_and_huge_resampling_are_refused() {
    let e = parse("0,5\n1,1e200\n").unwrap_err().to_string();
    assert!(
        e.contains("rec.csv") && e.contains("line 2") && e.contains("1e200") && e.contains("150"),
        "{e}"
    );
    let e = parse_record("0,5\n1,6\n", "rec.csv", 1e-12, 2.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("wind.sample_time = 0.000000000001") && e.contains("100000000"),
        "{e}"
    );
    // A spreadsheet's byte-order mark before the header is no problem.
    let s = parse("\u{feff}time,speed\n0,5\n1,7\n").unwrap();
    assert_eq!(s.speed, vec![5.0, 6.0, 7.0]);
}

#[test]
fn headerless_two_columns() {
    let s = parse("0,5\n1,7\n2,6\n").unwrap();
    assert_eq!(s.speed, vec![5.0, 6.0, 7.0, 6.5, 6.0]);
}

#[test]
fn header_variants_and_units() {
    let a = parse("Time [s],Speed [km/h]\n0,36\n1,72\n").unwrap();
    assert!((a.speed[0] - 10.0).abs() < 1e-12 && (a.speed[2] - 20.0).abs() < 1e-12);
    // Decimal comma with `;`, minutes and knots: 0.01 min = 0.6 s.
    let c = parse_record(
        "# logger 3\nt(min);wind_speed(kn)\n0;10\n0,01;20\n",
        "r",
        0.3,
        2.0,
    )
    .unwrap();
    assert!((c.speed[0] - 10.0 * 1852.0 / 3600.0).abs() < 1e-12);
    assert_eq!(c.len(), 3);
    let d = parse("time\tv_mph\n0\t10\n1\t10\n").unwrap();
    assert!((d.speed[0] - 4.4704).abs() < 1e-12);
    let e = parse("timestamp speed\n2020-05-01T12:00:00 4\n2020-05-01T12:00:01.0 6\n").unwrap();
    assert_eq!(e.speed, vec![4.0, 5.0, 6.0]);
}

#[test]
fn irregular_sampling_interpolated() {
    let s = parse("time,speed\n0,0\n0.3,3\n1.5,3\n").unwrap();
    // grid 0, 0.5, 1.0, 1.5
    assert_eq!(s.len(), 4);
    assert!((s.speed[1] - 3.0).abs() < 1e-12 && (s.speed[3] - 3.0).abs() < 1e-12);
    let t = parse("time,speed\n0,0\n0.3,3\n0.4,4\n").unwrap();
    assert!((t.speed[0]).abs() < 1e-12);
}

#[test]
fn refusals_name_the_line() {
    let cases = [
        ("time,speed\n0,1\n0,2\n", "line 3", "does not increase"),
        ("time,speed\n0,1\n5,2\n", "line 3", "gap of 5 s"),
        ("time,speed\n0,1\n1,-2\n", "line 3", "non-negative"),
        ("time,speed\n0,1\n1,abc\n", "line 3", "not a number"),
        (
            "time,speed [furlong/s]\n0,1\n",
            "line 1",
            "unknown speed unit",
        ),
        ("when,speed\n0,1\n", "line 1", "no time column"),
        ("time,speed\n0,1\n", "", "at least 2 valid samples"),
        ("time,speed\n0,1\n1,\n4,2\n", "line 4", "gap of 4 s"),
    ];
    for (text, line, what) in cases {
        let msg = parse(text).unwrap_err().to_string();
        assert!(
            msg.contains("rec.csv") && msg.contains(line) && msg.contains(what),
            "{text:?} -> {msg}"
        );
    }
}
