//! The lexical rules of column-oriented records: dialects, header cells, the
//! byte-order mark, line numbers, header columns by name and linear resampling.

use smartbeam::columns::{data_lines, header_columns, name_and_unit, resample_linear, Dialect};

#[test]
fn dialects() {
    // The first data line decides: `;` there means decimal commas after it.
    let d = Dialect::sniff("t;a");
    assert_eq!(d.split("0;1,5"), vec!["0", "1,5"]);
    assert_eq!(d.number("1,5"), Some(1.5));
    let w = Dialect::sniff("0  1.5");
    assert_eq!(w.delimiter, None);
    assert_eq!(w.split(" 0   1.5 "), vec!["0", "1.5"]);
    assert_eq!(Dialect::sniff("a\tb").delimiter, Some('\t'));
    assert_eq!(Dialect::sniff("0,1").number("\"2.5\""), Some(2.5));
    assert_eq!(Dialect::sniff("0,1").number("x"), None);
}

#[test]
fn header_cells() {
    let s = ["_kmh", "_g"];
    assert_eq!(
        name_and_unit(" Speed [km/h] ", &s),
        ("speed".into(), Some("km/h".into()))
    );
    assert_eq!(
        name_and_unit("acc(g)", &s),
        ("acc".into(), Some("g".into()))
    );
    assert_eq!(
        name_and_unit("speed_kmh", &s),
        ("speed".into(), Some("kmh".into()))
    );
    assert_eq!(name_and_unit("_g", &s), ("_g".into(), None));
    assert_eq!(name_and_unit("time", &s), ("time".into(), None));
}

#[test]
fn a_byte_order_mark_is_ignored() {
    let lines = data_lines("\u{feff}time,speed\n0,1\n");
    assert_eq!(lines, vec![(1, "time,speed"), (2, "0,1")]);
}

#[test]
fn data_lines_keep_file_line_numbers() {
    let l = data_lines("# c\n\n a,b \n1,2\n");
    assert_eq!(l, vec![(3, "a,b"), (4, "1,2")]);
}

#[test]
fn linear_resampling_matches_a_straight_line() {
    // Samples of v = 2 t at irregular times: any grid point inside the span
    // interpolates exactly (to rounding) onto the same line.
    let t = [0.0, 0.3, 1.1, 2.0];
    let v: Vec<f64> = t.iter().map(|x| 2.0 * x).collect();
    let r = resample_linear(&t, &v, 0.25, 9);
    for (k, x) in r.iter().enumerate() {
        assert!((x - 0.5 * k as f64).abs() < 1e-12, "{k}: {x}");
    }
}

#[test]
fn header_columns_by_name_with_units() {
    let c = header_columns(&["v [km/h]", "t(s)"], &[], &["t"], &["v"], "speed").unwrap();
    assert_eq!((c.time, c.value), (1, 0));
    assert_eq!(c.value_unit.as_deref(), Some("km/h"));
    let e = header_columns(&["t", "x"], &[], &["t"], &["v"], "speed").unwrap_err();
    assert!(e.contains("no speed column"), "{e}");
}
