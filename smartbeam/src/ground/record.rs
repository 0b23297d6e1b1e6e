//! Recorded ground motions: PEER NGA `.AT2` files and time/acceleration CSV.
//!
//! # PEER `.AT2`
//! The layout the PEER ground-motion database distributes records in:
//!
//! ```text
//! PEER NGA STRONG MOTION DATABASE RECORD                   (title)
//! IMPERIAL VALLEY 10/15/79 2316, EL CENTRO ARRAY #6, 230   (event, station, component)
//! ACCELERATION TIME SERIES IN UNITS OF G                   (quantity and unit)
//! NPTS=  3930, DT=   .0100 SEC                             (count and step)
//!   .2422E-03  .2609E-03  .2786E-03  .2858E-03  .2810E-03  (values, any number per line)
//! ```
//!
//! The count/step line is also accepted in the older PEER spelling
//! `  3930    .01000    NPTS, DT`. It is looked for in the first
//! [`AT2_HEADER_SEARCH`] lines; the units come from an `UNITS OF …` header
//! line (`G`; `CM/S/S`, `CM/SEC/SEC`, `CM/S^2`, `GAL`; `M/S/S`, `M/S^2`),
//! g when none says. A velocity or displacement file (`.VT2`, `.DT2`) is refused.
//! Values may use a Fortran `D` exponent. Exactly NPTS values must follow.
//!
//! # CSV
//! Two columns, time and acceleration, in the dialects of [`crate::columns`];
//! an optional header names them (`time`/`t` and `acceleration`/`acc`/`accel`/
//! `a`/`ag`/`a_g`) with units (`s`, `ms`; `m/s^2`, `g`, `gal`, `cm/s^2`);
//! without one, time [s] and acceleration [m/s²]. The times must increase;
//! uniformly spaced times (to 1e-6 of the step) are kept, otherwise the record
//! is linearly interpolated onto the `sample_time` grid. The record is shifted
//! to start at t = 0.
//!
//! Every refusal names the file and, where one is to blame, the line and the
//! offending value.

use super::{GroundMotion, GroundMotionError, STANDARD_GRAVITY};
use crate::columns::{
    data_lines, header_columns, require_cells, require_increasing, resample_linear, Dialect,
};
use std::path::Path;

/// How many leading lines of an `.AT2` file are searched for `NPTS`/`DT`.
pub const AT2_HEADER_SEARCH: usize = 10;

/// Reads a recorded motion: PEER `.AT2` when the file name ends in `.at2`
/// (any case), else CSV (irregular CSV times resampled at `sample_time`).
pub fn read_record(path: &Path, sample_time: f64) -> Result<GroundMotion, GroundMotionError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| GroundMotionError::Io {
        path: shown.clone(),
        error: e,
    })?;
    let is_at2 = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("at2"));
    if is_at2 {
        parse_at2(&text, &shown)
    } else {
        parse_csv(&text, &shown, sample_time)
    }
}

fn record_error(source: &str, line: Option<usize>, message: String) -> GroundMotionError {
    GroundMotionError::Record {
        path: source.to_string(),
        line,
        message,
    }
}

/// A number in Fortran or C notation (`.2422E-03`, `0.24D-03`).
fn fortran_number(s: &str) -> Option<f64> {
    s.replace(['D', 'd'], "E").parse::<f64>().ok()
}

/// Meters per second squared per unit named in an AT2 `UNITS OF …` phrase.
fn at2_unit(unit: &str) -> Option<f64> {
    let u: String = unit
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect::<String>()
        .to_ascii_uppercase();
    match u.trim_end_matches('.') {
        "G" => Some(STANDARD_GRAVITY),
        "CM/S/S" | "CM/SEC/SEC" | "CM/S^2" | "CM/S2" | "CM/SEC2" | "CM/SEC^2" | "GAL" => Some(0.01),
        "M/S/S" | "M/SEC/SEC" | "M/S^2" | "M/S2" => Some(1.0),
        _ => None,
    }
}

/// Parses the count/step line in either spelling; `None` when the line is not one.
fn at2_npts_dt(line: &str) -> Option<(Result<usize, String>, Result<f64, String>)> {
    let up = line.to_ascii_uppercase();
    if !(up.contains("NPTS") && up.contains("DT")) {
        return None;
    }
    let tokens: Vec<&str> = line
        .split(|c: char| c == ',' || c == '=' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .collect();
    let is = |t: &str, key: &str| t.eq_ignore_ascii_case(key);
    let (npts, dt) = if tokens.first().is_some_and(|t| is(t, "NPTS")) {
        // NGA-West2: `NPTS=  3930, DT=   .0100 SEC`: each value after its keyword.
        let after = |key: &str| {
            tokens
                .iter()
                .position(|t| is(t, key))
                .and_then(|i| tokens.get(i + 1))
                .copied()
                .unwrap_or("")
        };
        (after("NPTS"), after("DT"))
    } else {
        // Older PEER: `3930   .01000   NPTS, DT`: values first, in the keywords' order.
        let values: Vec<&str> = tokens
            .iter()
            .copied()
            .take_while(|t| !is(t, "NPTS") && !is(t, "DT"))
            .collect();
        let npts_first = up.find("NPTS") < up.find("DT");
        match (values.first(), values.get(1)) {
            (Some(&a), Some(&b)) if npts_first => (a, b),
            (Some(&a), Some(&b)) => (b, a),
            _ => ("", ""),
        }
    };
    let npts = npts
        .parse::<usize>()
        .ok()
        .filter(|&n| n >= 2)
        .ok_or_else(|| format!("NPTS `{npts}` is not an integer >= 2"));
    let dt = fortran_number(dt)
        .filter(|d| d.is_finite() && *d > 0.0)
        .ok_or_else(|| format!("DT `{dt}` is not a positive number of seconds"));
    Some((npts, dt))
}

/// Parses PEER NGA `.AT2` text (see the module docs); `source` names it in errors.
pub fn parse_at2(text: &str, source: &str) -> Result<GroundMotion, GroundMotionError> {
    let err = |line: Option<usize>, message: String| record_error(source, line, message);
    let lines: Vec<&str> = text.lines().collect();
    let mut found = None;
    let mut factor = STANDARD_GRAVITY;
    for (i, line) in lines.iter().enumerate().take(AT2_HEADER_SEARCH) {
        let no = i + 1;
        let up = line.to_ascii_uppercase();
        if let Some(pos) = up.find("UNITS OF") {
            if up.contains("VELOCITY") || up.contains("DISPLACEMENT") {
                return Err(err(
                    Some(no),
                    format!("`{}`: not an acceleration record", line.trim()),
                ));
            }
            let unit = up[pos + "UNITS OF".len()..].trim();
            factor = at2_unit(unit).ok_or_else(|| {
                err(
                    Some(no),
                    format!("unknown units `{unit}` (G, CM/S/S, GAL, M/S/S)"),
                )
            })?;
        }
        if let Some((npts, dt)) = at2_npts_dt(line) {
            let npts = npts.map_err(|m| err(Some(no), m))?;
            let dt = dt.map_err(|m| err(Some(no), m))?;
            found = Some((no, npts, dt));
            break;
        }
    }
    let (header_no, npts, dt) = found.ok_or_else(|| {
        err(
            None,
            format!(
                "no `NPTS= n, DT= dt SEC` (or `n dt NPTS, DT`) line in the first {AT2_HEADER_SEARCH} lines: not a PEER .AT2 file"
            ),
        )
    })?;
    let mut accel = Vec::with_capacity(npts);
    for (i, line) in lines.iter().enumerate().skip(header_no) {
        let no = i + 1;
        for tok in line.split_whitespace() {
            let v = fortran_number(tok)
                .ok_or_else(|| err(Some(no), format!("value `{tok}` is not a number")))?;
            if !v.is_finite() {
                return Err(err(Some(no), format!("value `{tok}` is not finite")));
            }
            if accel.len() == npts {
                return Err(err(
                    Some(no),
                    format!(
                        "more values than NPTS = {npts} (line {header_no}); `{tok}` is value {}",
                        npts + 1
                    ),
                ));
            }
            accel.push(v * factor);
        }
    }
    if accel.len() < npts {
        return Err(err(
            None,
            format!(
                "NPTS = {npts} (line {header_no}) but the file has {} values",
                accel.len()
            ),
        ));
    }
    Ok(GroundMotion { dt, accel })
}

const TIME_NAMES: &[&str] = &["time", "t"];
const ACCEL_NAMES: &[&str] = &[
    "acceleration",
    "acc",
    "accel",
    "a",
    "ag",
    "a_g",
    "ground_acceleration",
];
const UNIT_SUFFIXES: &[&str] = &["_m/s^2", "_m/s2", "_g", "_gal", "_s", "_sec"];

fn accel_factor(unit: &str) -> Option<f64> {
    match unit.replace(' ', "").as_str() {
        "m/s^2" | "m/s2" | "m/s/s" | "ms-2" | "m.s-2" | "m/s²" => Some(1.0),
        "g" => Some(STANDARD_GRAVITY),
        "gal" | "cm/s^2" | "cm/s2" | "cm/s/s" | "cm/s²" => Some(0.01),
        "mm/s^2" | "mm/s2" | "mm/s²" => Some(0.001),
        _ => None,
    }
}

fn time_factor(unit: &str) -> Option<f64> {
    match unit.trim() {
        "s" | "sec" | "second" | "seconds" => Some(1.0),
        "ms" | "msec" => Some(1e-3),
        _ => None,
    }
}

/// Parses a time/acceleration CSV (see the module docs); `source` names it in
/// errors; an irregular record is resampled at `sample_time`.
pub fn parse_csv(
    text: &str,
    source: &str,
    sample_time: f64,
) -> Result<GroundMotion, GroundMotionError> {
    let err = |line: Option<usize>, message: String| record_error(source, line, message);
    let lines = data_lines(text);
    let Some(&(first_no, first)) = lines.first() else {
        return Err(err(None, "no data".into()));
    };
    let dialect = Dialect::sniff(first);
    let cells = dialect.split(first);
    let is_header = cells.iter().any(|c| dialect.number(c).is_none());
    let (mut t_col, mut a_col, mut t_factor, mut a_factor) = (0usize, 1usize, 1.0, 1.0);
    let data = if is_header {
        let columns = header_columns(
            &cells,
            UNIT_SUFFIXES,
            TIME_NAMES,
            ACCEL_NAMES,
            "acceleration",
        )
        .map_err(|m| err(Some(first_no), m))?;
        (t_col, a_col) = (columns.time, columns.value);
        if let Some(u) = &columns.time_unit {
            t_factor = time_factor(u)
                .ok_or_else(|| err(Some(first_no), format!("unknown time unit `{u}` (s, ms)")))?;
        }
        if let Some(u) = &columns.value_unit {
            a_factor = accel_factor(u).ok_or_else(|| {
                err(
                    Some(first_no),
                    format!("unknown acceleration unit `{u}` (m/s^2, g, gal, cm/s^2, mm/s^2)"),
                )
            })?;
        }
        &lines[1..]
    } else {
        &lines[..]
    };
    let mut t: Vec<f64> = Vec::with_capacity(data.len());
    let mut a: Vec<f64> = Vec::with_capacity(data.len());
    for &(no, line) in data {
        let cells = dialect.split(line);
        require_cells(&cells, t_col.max(a_col) + 1).map_err(|m| err(Some(no), m))?;
        let (tc, ac) = (cells[t_col], cells[a_col]);
        let time = dialect
            .number(tc)
            .filter(|v| v.is_finite())
            .ok_or_else(|| err(Some(no), format!("time `{tc}` is not a finite number")))?
            * t_factor;
        let acc = dialect
            .number(ac)
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                err(
                    Some(no),
                    format!("acceleration `{ac}` is not a finite number"),
                )
            })?
            * a_factor;
        require_increasing(t.last().copied(), time).map_err(|m| err(Some(no), m))?;
        t.push(time);
        a.push(acc);
    }
    if t.len() < 2 {
        return Err(err(
            None,
            format!("needs at least 2 samples, found {}", t.len()),
        ));
    }
    let n = t.len();
    let span = t[n - 1] - t[0];
    let mean = span / (n - 1) as f64;
    let uniform = t
        .windows(2)
        .all(|w| ((w[1] - w[0]) - mean).abs() <= 1e-6 * mean);
    if uniform {
        return Ok(GroundMotion { dt: mean, accel: a });
    }
    let m = (span / sample_time * (1.0 + 1e-12)).floor() as usize + 1;
    let out = resample_linear(&t, &a, sample_time, m);
    Ok(GroundMotion {
        dt: sample_time,
        accel: out,
    })
}
