//! HTML report of the end-to-end demo: one self-contained page that a structural
//! engineer can hand on. It opens with where the numbers come from (tool version,
//! date, configuration hash), the results at a glance and every input, then the
//! tables (deflections in mm, support reactions, modes open and closed loop, the
//! bands where control amplifies), the figures with titles that say what they show,
//! the files, and an appendix (timing, FMU libraries). Images are linked by relative
//! path so the report and its PNGs travel together; no absolute path appears.
//!
//! The page is built from [`Section`]s of [`Block`]s; every table carries an `id` so
//! that tests (and scripts) can read it back.

use smartbeam::export::docs::esc;
use std::fmt::Write as _;
use std::path::Path;

/// One row of the per-node deflection table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NodeStats {
    /// Node label, e.g. `w[4]` (tip).
    pub name: String,
    /// Peak |w| without control \[m\].
    pub peak_open: f64,
    /// Peak |w| with control \[m\].
    pub peak_closed: f64,
    /// RMS w without control \[m\].
    pub rms_open: f64,
    /// RMS w with control \[m\].
    pub rms_closed: f64,
}

impl NodeStats {
    /// Peak reduction in percent, 100 (1 - peak_closed / peak_open).
    pub fn peak_reduction_pct(&self) -> f64 {
        reduction_pct(self.peak_open, self.peak_closed)
    }

    /// RMS reduction in percent.
    pub fn rms_reduction_pct(&self) -> f64 {
        reduction_pct(self.rms_open, self.rms_closed)
    }
}

/// 100 (1 − closed / open): how much less the closed loop gives, in percent.
pub fn reduction_pct(open: f64, closed: f64) -> f64 {
    100.0 * (1.0 - closed / open)
}

/// `v` with `digits` significant digits in fixed-point notation (`0.01523`, `204.7`,
/// `12.09`); no exponent, so a column of such numbers reads at a glance.
pub fn sig(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { v.to_string() };
    }
    let digits = digits.max(1) as i32;
    let magnitude = v.abs().log10().floor() as i32;
    let decimals = |m: i32| (digits - 1 - m).max(0) as usize;
    let s = format!("{v:.*}", decimals(magnitude));
    // Rounding can carry into the next power of ten (9.99996 → 10.000): one decimal less.
    let rounded: f64 = s.parse().unwrap_or(v);
    if rounded.abs() >= 10f64.powi(magnitude + 1) {
        format!("{v:.*}", decimals(magnitude + 1))
    } else {
        s
    }
}

/// A length given in metres, shown in millimetres with 4 significant digits.
pub fn mm(metres: f64) -> String {
    sig(metres * 1e3, 4)
}

/// A table: a header row and rows of cells (plain text, escaped when rendered).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// The `id` of the `<table>` element.
    pub id: String,
    /// Column headings.
    pub head: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

/// One piece of a section.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A sub-heading.
    Heading(String),
    /// A paragraph of plain text.
    Text(String),
    /// A two-column table of (quantity, value), headings in the first column.
    KeyValue {
        /// The `id` of the `<table>` element.
        id: String,
        /// (quantity, value) rows.
        rows: Vec<(String, String)>,
    },
    /// A table with a header row.
    Table(Table),
}

/// A titled part of the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Heading.
    pub title: String,
    /// Content, in order.
    pub blocks: Vec<Block>,
}

/// One figure: its PNG (relative path), a title that says what it shows and a caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Relative path of the PNG.
    pub src: String,
    /// What the figure shows.
    pub title: String,
    /// How to read it (and which figure of the paper it corresponds to).
    pub caption: String,
}

/// Everything the report shows.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Page title.
    pub title: String,
    /// Where the numbers come from (tool version, date, configuration hash), shown
    /// under the title.
    pub provenance: Vec<(String, String)>,
    /// The main body, in order.
    pub sections: Vec<Section>,
    /// The figures.
    pub figures: Vec<Figure>,
    /// Files written, relative to the report (name, description).
    pub files: Vec<(String, String)>,
    /// The appendix, after the files.
    pub appendix: Vec<Section>,
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.4}\
h1{font-size:1.6em}h2{margin-top:1.8em;border-bottom:1px solid #ccc}h3{margin-bottom:.3em}\
table{border-collapse:collapse;margin:.6em 0 1em}td,th{border:1px solid #bbb;padding:3px 9px;text-align:right}\
th{background:#eee;font-weight:600}td:first-child,th:first-child,td.t{text-align:left}\
table.kv th{text-align:left;font-weight:normal}table.kv td{text-align:left}\
table.provenance{font-size:.9em}table.provenance th,table.provenance td{border:none;background:none;padding:1px 12px 1px 0;text-align:left}\
figure{margin:1em 0 2em}img{max-width:100%;border:1px solid #ddd}figcaption{color:#555;margin-top:.3em}\
p.note{color:#444;font-size:.95em}section.inputs{display:flex;flex-wrap:wrap;gap:0 2.5em}";

fn key_value(h: &mut String, id: &str, class: &str, rows: &[(String, String)]) {
    let _ = writeln!(h, "<table id=\"{}\" class=\"{class}\">", esc(id));
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", esc(k), esc(v));
    }
    h.push_str("</table>\n");
}

fn table(h: &mut String, t: &Table) {
    let _ = writeln!(h, "<table id=\"{}\">", esc(&t.id));
    if !t.head.is_empty() {
        h.push_str("<tr>");
        for c in &t.head {
            let _ = write!(h, "<th>{}</th>", esc(c));
        }
        h.push_str("</tr>\n");
    }
    for r in &t.rows {
        h.push_str("<tr>");
        for c in r {
            // numbers right-aligned (the default), words left-aligned
            let numeric = c
                .trim_start_matches(['≤', '≥', ' ', '-', '+'])
                .starts_with(|ch: char| ch.is_ascii_digit());
            let class = if numeric { "" } else { " class=\"t\"" };
            let _ = write!(h, "<td{class}>{}</td>", esc(c));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

fn section(h: &mut String, s: &Section) {
    let _ = writeln!(h, "<h2>{}</h2>", esc(&s.title));
    for b in &s.blocks {
        match b {
            Block::Heading(t) => {
                let _ = writeln!(h, "<h3>{}</h3>", esc(t));
            }
            Block::Text(t) => {
                let _ = writeln!(h, "<p class=\"note\">{}</p>", esc(t));
            }
            Block::KeyValue { id, rows } => key_value(h, id, "kv", rows),
            Block::Table(t) => table(h, t),
        }
    }
}

impl Report {
    /// Renders the report as a standalone HTML page.
    pub fn to_html(&self) -> String {
        let mut h = String::new();
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>{STYLE}</style></head><body>\n<h1>{t}</h1>\n",
            t = esc(&self.title)
        );
        if !self.provenance.is_empty() {
            key_value(&mut h, "provenance", "provenance", &self.provenance);
        }
        for s in &self.sections {
            section(&mut h, s);
        }
        if !self.figures.is_empty() {
            h.push_str("<h2>Figures</h2>\n");
            for f in &self.figures {
                let _ = writeln!(
                    h,
                    "<figure><h3>{t}</h3><img src=\"{src}\" alt=\"{t}\"><figcaption>{c}</figcaption></figure>",
                    t = esc(&f.title),
                    src = esc(&f.src),
                    c = esc(&f.caption)
                );
            }
        }
        if !self.files.is_empty() {
            h.push_str("<h2>Files</h2>\n<ul>\n");
            for (f, d) in &self.files {
                let _ = writeln!(h, "<li><a href=\"{0}\">{0}</a>: {1}</li>", esc(f), esc(d));
            }
            h.push_str("</ul>\n");
        }
        for (k, s) in self.appendix.iter().enumerate() {
            let titled = Section {
                title: format!("Appendix {}: {}", (b'A' + k as u8) as char, s.title),
                blocks: s.blocks.clone(),
            };
            section(&mut h, &titled);
        }
        h.push_str("</body></html>\n");
        h
    }

    /// Writes the report atomically to `path` ([`smartbeam::output::write_atomic`]).
    pub fn write(&self, path: &Path) -> Result<(), smartbeam::output::OutputError> {
        smartbeam::output::write_atomic(path, self.to_html().as_bytes())
    }
}
