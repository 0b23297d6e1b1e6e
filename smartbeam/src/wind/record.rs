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

/// Where a record's rows hold the time and the speed, and their units.
#[derive(Clone, Copy, Debug)]
struct Layout {
    time_col: usize,
    speed_col: usize,
    time_unit: TimeUnit,
    /// m/s per unit of the speed column.
    speed_factor: f64,
}

impl Layout {
    /// Without a header: time \[s\] in column 1, speed \[m/s\] in column 2.
    const HEADERLESS: Layout = Layout {
        time_col: 0,
        speed_col: 1,
        time_unit: TimeUnit::Seconds,
        speed_factor: 1.0,
    };

    /// The layout the header row `cells` names (see the module docs).
    fn of_header(cells: &[&str]) -> Result<Layout, String> {
        let columns = header_columns(cells, UNIT_SUFFIXES, TIME_NAMES, SPEED_NAMES, "speed")?;
        let mut layout = Layout {
            time_col: columns.time,
            speed_col: columns.value,
            ..Layout::HEADERLESS
        };
        if let Some(u) = &columns.time_unit {
            layout.time_unit =
                time_unit(u).ok_or_else(|| format!("unknown time unit `{u}` (s, ms, min, h)"))?;
        }
        if let Some(u) = &columns.value_unit {
            layout.speed_factor = speed_factor(u)
                .ok_or_else(|| format!("unknown speed unit `{u}` (m/s, km/h, knots, mph)"))?;
        }
        Ok(layout)
    }

    /// The time \[s\] and speed \[m/s\] of one data row; the speed `None` when the cell
    /// says it is missing (empty, `NaN`, `NA`, …).
    fn sample(&self, dialect: &Dialect, cells: &[&str]) -> Result<(f64, Option<f64>), String> {
        require_cells(cells, self.time_col.max(self.speed_col) + 1)?;
        let tc = cells[self.time_col];
        let time = match dialect.number(tc) {
            Some(x) => x * self.time_unit.factor(),
            None => parse_timestamp(tc).ok_or_else(|| {
                format!("time `{tc}` is neither a number nor an ISO 8601 timestamp")
            })?,
        };
        if !time.is_finite() {
            return Err(format!("time `{tc}` is not finite"));
        }
        let vc = cells[self.speed_col];
        let missing = matches!(
            vc.trim().to_ascii_lowercase().as_str(),
            "" | "nan" | "na" | "n/a" | "null" | "-"
        );
        if missing {
            return Ok((time, None));
        }
        let speed = dialect
            .number(vc)
            .ok_or_else(|| format!("speed `{vc}` is not a number"))?
            * self.speed_factor;
        if !speed.is_finite() || speed < 0.0 {
            return Err(format!("speed {speed} m/s is not a non-negative number"));
        }
        if speed > crate::limits::MAX_WIND_SPEED {
            return Err(format!(
                "speed `{vc}` ({speed:.4e} m/s) is above the plausible maximum of {} m/s (a unit or column mix-up?)",
                crate::limits::MAX_WIND_SPEED
            ));
        }
        Ok((time, Some(speed)))
    }
}

/// The samples of a record in file order, each after the previous one by at most
/// `max_gap` seconds.
struct Samples {
    t: Vec<f64>,
    v: Vec<f64>,
    /// The file line of each sample.
    line_of: Vec<usize>,
    max_gap: f64,
}

impl Samples {
    fn with_capacity(n: usize, max_gap: f64) -> Samples {
        Samples {
            t: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
            line_of: Vec::with_capacity(n),
            max_gap,
        }
    }

    /// Appends the sample of file line `no`; an error when its time does not increase
    /// or leaves a gap longer than `max_gap`.
    fn push(&mut self, no: usize, time: f64, speed: f64) -> Result<(), String> {
        require_increasing(self.t.last().copied(), time)?;
        if let Some(&prev) = self.t.last() {
            if time - prev > self.max_gap {
                let prev_line = *self.line_of.last().unwrap_or(&0);
                return Err(format!(
                    "gap of {} s between t = {prev} s (line {prev_line}) and t = {time} s exceeds wind.max_gap = {} s",
                    time - prev,
                    self.max_gap
                ));
            }
        }
        self.t.push(time);
        self.v.push(speed);
        self.line_of.push(no);
        Ok(())
    }

    /// The samples resampled at `sample_time` over their whole span, from the first.
    fn resample(&self, sample_time: f64) -> Result<WindSeries, String> {
        let t = &self.t;
        if t.len() < 2 {
            return Err(format!("needs at least 2 valid samples, found {}", t.len()));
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
        .map_err(|e| e.to_string())?;
        Ok(WindSeries {
            dt: sample_time,
            speed: resample_linear(t, &self.v, sample_time, samples as usize),
        })
    }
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
    let cells = dialect.split(first);
    let is_header = cells
        .iter()
        .any(|c| dialect.number(c).is_none() && parse_timestamp(c).is_none());
    let (layout, data) = if is_header {
        let layout = Layout::of_header(&cells).map_err(|m| err(Some(first_no), m))?;
        (layout, &lines[1..])
    } else {
        (Layout::HEADERLESS, &lines[..])
    };
    let mut samples = Samples::with_capacity(data.len(), max_gap);
    for &(no, line) in data {
        let (time, speed) = layout
            .sample(&dialect, &dialect.split(line))
            .map_err(|m| err(Some(no), m))?;
        if let Some(speed) = speed {
            samples
                .push(no, time, speed)
                .map_err(|m| err(Some(no), m))?;
        }
    }
    samples.resample(sample_time).map_err(|m| err(None, m))
}
