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

/// One data line: its 1-based line number in the file and its trimmed text.
pub(crate) type Line<'a> = (usize, &'a str);

/// The non-blank, non-comment lines of `text`, trimmed, with their line numbers.
pub(crate) fn data_lines(text: &str) -> Vec<Line<'_>> {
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
pub(crate) struct Dialect {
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
pub(crate) fn name_and_unit(cell: &str, suffixes: &[&str]) -> (String, Option<String>) {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
