//! Column-oriented text records (a wind-speed or ground-acceleration CSV): the
//! lexical rules both record readers share, so they accept the same layouts.
//!
//! - a UTF-8 byte-order mark at the start (spreadsheets write one) is ignored;
//! - blank lines and `#` comment lines are skipped; line numbers stay 1-based
//!   file line numbers for the error messages;
//! - the delimiter is the first of `,` `;` tab found in the first data line,
//!   else runs of whitespace;
//! - with `;` as delimiter a decimal comma is accepted (`0,01`);
//! - a header cell is split into a lower-case name and an optional unit:
//!   `Speed [km/h]`, `acc(g)`, or a known suffix such as `speed_kmh`.
//!
//! The readers ([`crate::wind::read_record`], [`crate::ground::read_record`]) are
//! its users; the rules are public so that the crate's tests check them on their own.

/// One data line: its 1-based line number in the file and its trimmed text.
pub type Line<'a> = (usize, &'a str);

/// The non-blank, non-comment lines of `text`, trimmed, with their line numbers.
pub fn data_lines(text: &str) -> Vec<Line<'_>> {
    text.strip_prefix('\u{feff}')
        .unwrap_or(text)
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
        .collect()
}

/// How the cells of a record are separated and how its numbers are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dialect {
    /// `Some(d)`: cells split at `d`; `None`: at runs of whitespace.
    pub delimiter: Option<char>,
    /// Numbers use a decimal comma (only with `;` as delimiter).
    pub decimal_comma: bool,
}

impl Dialect {
    /// The dialect of a record whose first data line is `first`.
    pub fn sniff(first: &str) -> Dialect {
        let delimiter = [',', ';', '\t'].into_iter().find(|d| first.contains(*d));
        Dialect {
            delimiter,
            decimal_comma: delimiter == Some(';'),
        }
    }

    /// The trimmed cells of a line.
    pub fn split<'a>(&self, line: &'a str) -> Vec<&'a str> {
        match self.delimiter {
            Some(d) => line.split(d).map(str::trim).collect(),
            None => line.split_whitespace().collect(),
        }
    }

    /// A cell as a number (quotes stripped; decimal comma when the dialect has one).
    pub fn number(&self, cell: &str) -> Option<f64> {
        let s = cell.trim().trim_matches('"');
        if self.decimal_comma {
            s.replace(',', ".").parse::<f64>().ok()
        } else {
            s.parse::<f64>().ok()
        }
    }
}

/// Splits a header cell into (lower-case name, unit): `speed [km/h]`,
/// `speed(m/s)`, or `speed_kmh` when `_kmh` is one of `suffixes` (given with
/// their leading underscore; the unit is the suffix without it).
pub fn name_and_unit(cell: &str, suffixes: &[&str]) -> (String, Option<String>) {
    let c = cell.trim().trim_matches('"').to_ascii_lowercase();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let (Some(a), Some(b)) = (c.find(open), c.rfind(close)) {
            if a < b {
                return (
                    c[..a].trim().to_string(),
                    Some(c[a + 1..b].trim().to_string()),
                );
            }
        }
    }
    for suffix in suffixes {
        if let Some(stem) = c.strip_suffix(suffix) {
            if !stem.is_empty() {
                return (stem.to_string(), Some(suffix[1..].to_string()));
            }
        }
    }
    (c, None)
}

/// Where a record's time and value columns stand, and the units their header
/// cells name (`None`: no unit given, the reader's default applies).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TwoColumns {
    /// 0-based index of the time column.
    pub time: usize,
    /// 0-based index of the value column.
    pub value: usize,
    /// The time column's unit as written.
    pub time_unit: Option<String>,
    /// The value column's unit as written.
    pub value_unit: Option<String>,
}

/// Finds the time and value columns in header `cells` by name (see
/// [`name_and_unit`] for `suffixes`); `value_what` names the value in the error
/// ("speed", "acceleration"). The error is the message only: the caller adds
/// the file and line.
pub fn header_columns(
    cells: &[&str],
    suffixes: &[&str],
    time_names: &[&str],
    value_names: &[&str],
    value_what: &str,
) -> Result<TwoColumns, String> {
    let parsed: Vec<(String, Option<String>)> =
        cells.iter().map(|c| name_and_unit(c, suffixes)).collect();
    let find = |names: &[&str]| parsed.iter().position(|(n, _)| names.contains(&n.as_str()));
    let time = find(time_names).ok_or_else(|| {
        format!("header {cells:?} has no time column (expected one of {time_names:?})")
    })?;
    let value = find(value_names).ok_or_else(|| {
        format!("header {cells:?} has no {value_what} column (expected one of {value_names:?})")
    })?;
    Ok(TwoColumns {
        time,
        value,
        time_unit: parsed[time].1.clone(),
        value_unit: parsed[value].1.clone(),
    })
}

/// Checks that a data line has at least `need` cells (message only).
pub(crate) fn require_cells(cells: &[&str], need: usize) -> Result<(), String> {
    if cells.len() < need {
        return Err(format!(
            "expected at least {need} columns, found {}",
            cells.len()
        ));
    }
    Ok(())
}

/// Checks that `time` [s] comes after the previous sample's, if any (message only).
pub(crate) fn require_increasing(previous: Option<f64>, time: f64) -> Result<(), String> {
    match previous {
        Some(prev) if time <= prev => Err(format!(
            "time {time} s does not increase (previous sample at {prev} s)"
        )),
        _ => Ok(()),
    }
}

/// Linear interpolation of the samples (`t` increasing, at least two) onto the
/// `n`-point grid `t[0] + k sample_time`; grid points past the last sample
/// hold its value.
pub fn resample_linear(t: &[f64], v: &[f64], sample_time: f64, n: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(n);
    let mut j = 0;
    for k in 0..n {
        let tk = t[0] + k as f64 * sample_time;
        while j + 2 < t.len() && t[j + 1] < tk {
            j += 1;
        }
        let w = ((tk - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
        out.push(v[j] + w * (v[j + 1] - v[j]));
    }
    out
}
