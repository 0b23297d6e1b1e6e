//! HTML report of the end-to-end demo: the numbers (γ, controller order,
//! peak and RMS deflection reduction per node, peak voltage, saturation time,
//! timing split) beside the plots. One self-contained file; images are linked
//! by relative path so the report and its PNGs travel together.

use smartbeam::export::docs::esc;
use std::fmt::Write as _;
use std::path::Path;

/// One row of the per-node performance table.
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
        100.0 * (1.0 - self.peak_closed / self.peak_open)
    }

    /// RMS reduction in percent.
    pub fn rms_reduction_pct(&self) -> f64 {
        100.0 * (1.0 - self.rms_closed / self.rms_open)
    }
}

/// Everything the report shows.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Page title.
    pub title: String,
    /// Key–value summary lines (γ, order, ...), in display order.
    pub summary: Vec<(String, String)>,
    /// Per-node deflection statistics.
    pub nodes: Vec<NodeStats>,
    /// Timing split: (stage, seconds).
    pub timing: Vec<(String, f64)>,
    /// Figures: (relative PNG path, caption).
    pub figures: Vec<(String, String)>,
    /// Files written, relative to the report (name, description).
    pub files: Vec<(String, String)>,
}

impl Report {
    /// Renders the report as a standalone HTML page.
    pub fn to_html(&self) -> String {
        let mut h = String::new();
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>body{{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}}table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:4px 10px;text-align:right}}th{{background:#eee}}td:first-child,th:first-child{{text-align:left}}figure{{margin:1.5em 0}}img{{max-width:100%;border:1px solid #ddd}}figcaption{{color:#555}}</style></head><body>\n<h1>{t}</h1>\n",
            t = esc(&self.title)
        );
        h.push_str("<h2>Summary</h2>\n<table id=\"summary\">\n");
        for (k, v) in &self.summary {
            let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", esc(k), esc(v));
        }
        h.push_str("</table>\n");
        if !self.nodes.is_empty() {
            h.push_str("<h2>Deflections: open vs closed loop</h2>\n<table id=\"nodes\">\n<tr><th>node</th><th>peak open [m]</th><th>peak closed [m]</th><th>peak reduction [%]</th><th>RMS open [m]</th><th>RMS closed [m]</th><th>RMS reduction [%]</th></tr>\n");
            for n in &self.nodes {
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{:.6e}</td><td>{:.6e}</td><td>{:.2}</td><td>{:.6e}</td><td>{:.6e}</td><td>{:.2}</td></tr>",
                    esc(&n.name),
                    n.peak_open,
                    n.peak_closed,
                    n.peak_reduction_pct(),
                    n.rms_open,
                    n.rms_closed,
                    n.rms_reduction_pct()
                );
            }
            h.push_str("</table>\n");
        }
        if !self.timing.is_empty() {
            h.push_str("<h2>Timing</h2>\n<table id=\"timing\">\n<tr><th>stage</th><th>time [s]</th></tr>\n");
            let total: f64 = self.timing.iter().map(|(_, s)| s).sum();
            for (k, s) in &self.timing {
                let _ = writeln!(h, "<tr><td>{}</td><td>{:.3}</td></tr>", esc(k), s);
            }
            let _ = writeln!(h, "<tr><th>total</th><th>{total:.3}</th></tr>\n</table>");
        }
        h.push_str("<h2>Figures</h2>\n");
        for (src, cap) in &self.figures {
            let _ = writeln!(
                h,
                "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
                esc(src),
                esc(cap),
                esc(cap)
            );
        }
        if !self.files.is_empty() {
            h.push_str("<h2>Files</h2>\n<ul>\n");
            for (f, d) in &self.files {
                let _ = writeln!(h, "<li><a href=\"{0}\">{0}</a>: {1}</li>", esc(f), esc(d));
            }
            h.push_str("</ul>\n");
        }
        h.push_str("</body></html>\n");
        h
    }

    /// Writes the report atomically to `path` ([`smartbeam::output::write_atomic`]).
    pub fn write(&self, path: &Path) -> Result<(), smartbeam::output::OutputError> {
        smartbeam::output::write_atomic(path, self.to_html().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn html_escapes_and_has_tables() {
        let r = Report {
            title: "a<b".into(),
            summary: vec![("γ".into(), "0.5".into())],
            nodes: vec![NodeStats {
                name: "w[1]".into(),
                peak_open: 2.0,
                peak_closed: 0.5,
                rms_open: 1.0,
                rms_closed: 0.25,
            }],
            timing: vec![("synthesis".into(), 1.5)],
            figures: vec![("f.png".into(), "fig".into())],
            files: vec![],
        };
        let h = r.to_html();
        assert!(h.contains("a&lt;b") && h.contains("<td>75.00</td>") && h.contains("f.png"));
        assert_eq!(r.nodes[0].rms_reduction_pct(), 75.0);
    }
}
