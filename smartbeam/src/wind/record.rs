//! Measured wind records: a CSV of (time, speed), read with its header
//! variants and units, checked, and resampled to a uniform step.
//!
//! Accepted:
//! - delimiters `,` `;` tab or whitespace; `#` comment lines; a decimal comma
//!   when the delimiter is `;`;
//! - an optional header naming the columns (`time`, `t`, `timestamp`, ... and
//!   `speed`, `v`, `u`, `wind_speed`, `velocity`, ...) with units in brackets,
//!   parentheses or as a suffix: time in s, ms, min, h; speed in m/s, km/h,
//!   knots, mph. Without a header: column 1 is time [s], column 2 speed [m/s];
//! - times as numbers or ISO 8601 timestamps (`2020-05-01T12:00:00.5`);
//! - irregular sampling (linearly interpolated onto the uniform grid).
//!
//! Refused with an error naming file and line: non-increasing time, negative
//! or non-numeric speed, a gap longer than `max_gap`, fewer than two samples,
//! an unknown unit. Rows whose speed is empty / `NaN` / `NA` are dropped and
//! then count as a gap.

use super::{WindError, WindSeries};
use crate::columns::{
    data_lines, header_columns, require_cells, require_increasing, resample_linear, Dialect,
};
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq)]
enum TimeUnit {
    Seconds,
    Millis,
    Minutes,
    Hours,
}

impl TimeUnit {
    fn factor(self) -> f64 {
        match self {
            TimeUnit::Seconds => 1.0,
            TimeUnit::Millis => 1e-3,
            TimeUnit::Minutes => 60.0,
            TimeUnit::Hours => 3600.0,
        }
    }
}

/// Header-name suffixes that carry a unit (`speed_kmh`, `time_s`).
const UNIT_SUFFIXES: &[&str] = &[
    "_m/s", "_ms", "_mps", "_kmh", "_kph", "_km/h", "_kn", "_knots", "_kt", "_mph", "_s", "_sec",
    "_min", "_h", "_hr",
];

fn speed_factor(unit: &str) -> Option<f64> {
    match unit.replace(' ', "").as_str() {
        "m/s" | "ms" | "mps" | "m s-1" | "ms-1" | "m.s-1" => Some(1.0),
        "km/h" | "kmh" | "kph" | "kmph" => Some(1.0 / 3.6),
        "kn" | "knot" | "knots" | "kt" | "kts" => Some(1852.0 / 3600.0),
        "mph" => Some(0.44704),
        _ => None,
    }
}

fn time_unit(unit: &str) -> Option<TimeUnit> {
    match unit.trim() {
        "s" | "sec" | "secs" | "second" | "seconds" => Some(TimeUnit::Seconds),
        "ms" | "msec" => Some(TimeUnit::Millis),
        "min" | "mins" | "minute" | "minutes" => Some(TimeUnit::Minutes),
        "h" | "hr" | "hour" | "hours" => Some(TimeUnit::Hours),
        _ => None,
    }
}

const TIME_NAMES: &[&str] = &[
    "time",
    "t",
    "timestamp",
    "date",
    "datetime",
    "date_time",
    "elapsed",
];
const SPEED_NAMES: &[&str] = &[
    "speed",
    "v",
    "u",
    "wind",
    "wind_speed",
    "windspeed",
    "velocity",
    "ws",
    "wind speed",
    "vel",
];

fn parse_timestamp(s: &str) -> Option<f64> {
    let s = s.trim().trim_matches('"');
    for fmt in [
        "%Y-%m-%dT%H:%M:%S%.f",
        "%Y-%m-%d %H:%M:%S%.f",
        "%Y-%m-%dT%H:%M:%S",
        "%Y-%m-%d %H:%M:%S",
        "%Y-%m-%dT%H:%M",
        "%Y-%m-%d %H:%M",
    ] {
        if let Ok(t) = chrono::NaiveDateTime::parse_from_str(s, fmt) {
            return Some(t.and_utc().timestamp_micros() as f64 * 1e-6);
        }
    }
    None
}

/// Reads a measured wind record and resamples it at `sample_time` over its
/// whole span (linear interpolation), starting at t = 0 (the first sample).
pub fn read_record(path: &Path, sample_time: f64, max_gap: f64) -> Result<WindSeries, WindError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| WindError::Io {
        path: shown.clone(),
        source: e,
    })?;
    parse_record(&text, &shown, sample_time, max_gap)
}

/// Parses record text (see the module docs); `source` names it in errors.
pub(crate) fn parse_record(
    text: &str,
    source: &str,
    sample_time: f64,
    max_gap: f64,
) -> Result<WindSeries, WindError> {
    let err = |line: Option<usize>, message: String| WindError::Record {
        path: source.to_string(),
        line,
        message,
    };
    let lines = data_lines(text);
    let Some(&(first_no, first)) = lines.first() else {
        return Err(err(None, "no data".into()));
    };
    let dialect = Dialect::sniff(first);
    let num = |s: &str| dialect.number(s);
    let cells = dialect.split(first);
    let is_header = cells
        .iter()
        .any(|c| num(c).is_none() && parse_timestamp(c).is_none());
    let (mut t_col, mut v_col, mut t_unit, mut v_factor) = (0usize, 1usize, TimeUnit::Seconds, 1.0);
    let data = if is_header {
        let columns = header_columns(&cells, UNIT_SUFFIXES, TIME_NAMES, SPEED_NAMES, "speed")
            .map_err(|m| err(Some(first_no), m))?;
        (t_col, v_col) = (columns.time, columns.value);
        if let Some(u) = &columns.time_unit {
            t_unit = time_unit(u).ok_or_else(|| {
                err(
                    Some(first_no),
                    format!("unknown time unit `{u}` (s, ms, min, h)"),
                )
            })?;
        }
        if let Some(u) = &columns.value_unit {
            v_factor = speed_factor(u).ok_or_else(|| {
                err(
                    Some(first_no),
                    format!("unknown speed unit `{u}` (m/s, km/h, knots, mph)"),
                )
            })?;
        }
        &lines[1..]
    } else {
        &lines[..]
    };
    let mut t: Vec<f64> = Vec::with_capacity(data.len());
    let mut v: Vec<f64> = Vec::with_capacity(data.len());
    let mut line_of: Vec<usize> = Vec::with_capacity(data.len());
    for &(no, line) in data {
        let cells = dialect.split(line);
        require_cells(&cells, t_col.max(v_col) + 1).map_err(|m| err(Some(no), m))?;
        let tc = cells[t_col];
        let time = match num(tc) {
            Some(x) => x * t_unit.factor(),
            None => parse_timestamp(tc).ok_or_else(|| {
                err(
                    Some(no),
                    format!("time `{tc}` is neither a number nor an ISO 8601 timestamp"),
                )
            })?,
        };
        if !time.is_finite() {
            return Err(err(Some(no), format!("time `{tc}` is not finite")));
        }
        let vc = cells[v_col];
        let missing = matches!(
            vc.trim().to_ascii_lowercase().as_str(),
            "" | "nan" | "na" | "n/a" | "null" | "-"
        );
        if missing {
            continue;
        }
        let speed = num(vc)
            .ok_or_else(|| err(Some(no), format!("speed `{vc}` is not a number")))?
            * v_factor;
        if !speed.is_finite() || speed < 0.0 {
            return Err(err(
                Some(no),
                format!("speed {speed} m/s is not a non-negative number"),
            ));
        }
        if speed > crate::limits::MAX_WIND_SPEED {
            return Err(err(
                Some(no),
                format!(
                    "speed `{vc}` ({speed:.4e} m/s) is above the plausible maximum of {} m/s (a unit or column mix-up?)",
                    crate::limits::MAX_WIND_SPEED
                ),
            ));
        }
        require_increasing(t.last().copied(), time).map_err(|m| err(Some(no), m))?;
        if let Some(&prev) = t.last() {
            if time - prev > max_gap {
                let prev_line = *line_of.last().unwrap_or(&0);
                return Err(err(
                    Some(no),
                    format!(
                        "gap of {} s between t = {prev} s (line {prev_line}) and t = {time} s exceeds wind.max_gap = {max_gap} s",
                        time - prev
                    ),
                ));
            }
        }
        t.push(time);
        v.push(speed);
        line_of.push(no);
    }
    if t.len() < 2 {
        return Err(err(
            None,
            format!("needs at least 2 valid samples, found {}", t.len()),
        ));
    }
    let t0 = t[0];
    let span = t[t.len() - 1] - t0;
    let samples = (span / sample_time).floor() + 1.0;
    crate::limits::check(
        "wind.sample_time",
        sample_time,
        samples,
        "samples over the record's span",
        crate::limits::MAX_RECORD_SAMPLES,
        crate::limits::RECORD_BYTES_PER_SAMPLE,
    )
    .map_err(|e| err(None, e.to_string()))?;
    let out = resample_linear(&t, &v, sample_time, samples as usize);
    Ok(WindSeries {
        dt: sample_time,
        speed: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<WindSeries, WindError> {
        parse_record(text, "rec.csv", 0.5, 2.0)
    }

    #[test]
    fn implausible_speed_and_huge_resampling_are_refused() {
        let e = parse("0,5\n1,1e200\n").unwrap_err().to_string();
        assert!(
            e.contains("rec.csv")
                && e.contains("line 2")
                && e.contains("1e200")
                && e.contains("150"),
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
}
