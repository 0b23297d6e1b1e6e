//! PNG plots (plotters, bitmap backend) in the manner of the paper's figures:
//! titled, labelled axes with units, legends, log axes where the paper has them.
//!
//! The font (DejaVu Sans, free licence in `smartbeam-cli/assets/`) is embedded, so
//! plotting needs no system font library.

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn ensure_font() {
    REGISTER.call_once(|| {
        // The embedded font is a valid TTF; failure here would be a build defect.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Error writing a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (e.g. the file cannot be written).
    #[error("plot `{path}`: {message}")]
    Draw {
        /// Output file.
        path: String,
        /// Backend message.
        message: String,
    },
    /// The data cannot be drawn (empty, non-finite, or non-positive on a log axis).
    #[error("plot `{path}`: {message}")]
    Data {
        /// Output file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LineStyle {
    /// Solid line.
    Solid,
    /// Dashed line (limits, open-loop references).
    Dashed,
}

/// One named curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Colour index into the palette.
    pub color: usize,
    /// Line style.
    pub style: LineStyle,
}

impl Series {
    /// A solid series with the given colour index.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: usize) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            color,
            style: LineStyle::Solid,
        }
    }

    /// The same series drawn dashed.
    pub fn dashed(mut self) -> Self {
        self.style = LineStyle::Dashed;
        self
    }
}

/// One panel: axes, labels and curves.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Logarithmic x axis.
    pub x_log: bool,
    /// Logarithmic y axis.
    pub y_log: bool,
    /// Curves.
    pub series: Vec<Series>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

/// A readable tick label: integers and short decimals as such (`500`, `0.25`),
/// very small or large magnitudes in exponent form (`1e-5`, `2.5e6`); no
/// round-off tails such as `9.999999e-5`.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { v.to_string() };
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        // Four significant digits, trailing zeros of the mantissa trimmed.
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        return format!("{m}e{e}");
    }
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Reduces a dense polyline to its min/max envelope over `buckets` equal
/// intervals of x (each interval keeps its first, smallest, largest and last
/// point in x order), so a 60 000-sample record draws as a solid band instead
/// of thousands of sub-pixel segments. Global extrema are always kept. Series
/// with at most `4 buckets` points, or whose x is not non-decreasing, are
/// returned unchanged.
pub fn envelope(pts: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if buckets == 0 || pts.len() <= 4 * buckets || pts.windows(2).any(|w| w[1].0 < w[0].0) {
        return pts.to_vec();
    }
    let (x0, x1) = (pts[0].0, pts[pts.len() - 1].0);
    let width = (x1 - x0) / buckets as f64;
    if width <= 0.0 {
        return pts.to_vec();
    }
    let mut out = Vec::with_capacity(4 * buckets + 4);
    let mut i = 0;
    while i < pts.len() {
        let b = (((pts[i].0 - x0) / width) as usize).min(buckets - 1);
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j < pts.len() && (((pts[j].0 - x0) / width) as usize).min(buckets - 1) == b {
            if pts[j].1 < pts[lo].1 {
                lo = j;
            }
            if pts[j].1 > pts[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let mut keep = [i, lo, hi, j - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(pts[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

/// On a linear axis from `lo` to `hi`, a tick within round-off of zero
/// (|v| < 1e-9 of the axis extent, e.g. -1.4e-17) is zero.
pub fn snap(v: f64, lo: f64, hi: f64, log: bool) -> f64 {
    if !log && v.abs() < 1e-9 * lo.abs().max(hi.abs()) {
        0.0
    } else {
        v
    }
}

fn range(vals: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in vals {
        if v.is_finite() && (!log || v > 0.0) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return None;
    }
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = ((h - l) * 0.05).max(0.05);
        Some((10f64.powf(l - pad), 10f64.powf(h + pad)))
    } else {
        let pad = ((hi - lo) * 0.05)
            .max(hi.abs().max(lo.abs()) * 1e-3)
            .max(1e-300);
        Some((lo - pad, hi + pad))
    }
}

/// The backend's error `e` while drawing the plot `path`.
fn draw_error(path: &str, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.to_string(),
        message: e.to_string(),
    }
}

/// The low and the high end of an axis.
type AxisSpan = (f64, f64);

/// The x and y ranges of `p`'s axes: the data's, padded, with room above the data
/// for the legend box; an error when the panel has no drawable data.
fn axis_ranges(p: &Panel, path: &str) -> Result<(AxisSpan, AxisSpan), PlotError> {
    let xr = range(p.series.iter().flat_map(|s| s.x.iter().copied()), p.x_log);
    let yr = range(p.series.iter().flat_map(|s| s.y.iter().copied()), p.y_log).map(|(lo, hi)| {
        // Room above the data for the legend box.
        let rows = p.series.iter().filter(|s| !s.label.is_empty()).count() as f64;
        if p.y_log {
            (
                lo,
                10f64.powf(hi.log10() + (hi.log10() - lo.log10()) * 0.07 * rows),
            )
        } else {
            (lo, hi + (hi - lo) * 0.07 * rows)
        }
    });
    match (xr, yr) {
        (Some(x), Some(y)) => Ok((x, y)),
        _ => Err(PlotError::Data {
            path: path.to_string(),
            message: format!(
                "panel `{}` has no drawable (finite{}) data",
                p.title,
                if p.x_log || p.y_log {
                    ", positive on log axes"
                } else {
                    ""
                }
            ),
        }),
    }
}

/// The points of `s` that `p`'s axes can show (finite, positive on a log axis), and
/// whether they are dense: more than four per pixel column of a plot `px` wide. A dense
/// series on a linear x axis is reduced to its [`envelope`] per pixel column.
fn drawable_points(s: &Series, p: &Panel, px: usize) -> (Vec<(f64, f64)>, bool) {
    let pts: Vec<(f64, f64)> =
        s.x.iter()
            .zip(&s.y)
            .filter(|(x, y)| {
                x.is_finite() && y.is_finite() && (!p.x_log || **x > 0.0) && (!p.y_log || **y > 0.0)
            })
            .map(|(x, y)| (*x, *y))
            .collect();
    let dense = pts.len() > 4 * px;
    let pts = if dense && !p.x_log {
        envelope(&pts, px)
    } else {
        pts
    };
    (pts, dense)
}

/// Draws `p`'s mesh (ticks on the axes `x` and `y`), its series and their legend into
/// `chart`, a plot `px` pixels wide, linear or logarithmic on either axis.
fn draw_chart<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    p: &Panel,
    (x0, x1): AxisSpan,
    (y0, y1): AxisSpan,
    px: usize,
    path: &str,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_label_formatter(&|v: &f64| tick_label(snap(*v, x0, x1, p.x_log)))
        .y_label_formatter(&|v: &f64| tick_label(snap(*v, y0, y1, p.y_log)))
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(|e| draw_error(path, e))?;
    for s in &p.series {
        let color = PALETTE[s.color % PALETTE.len()];
        // Dense records: envelope per pixel column, thin line.
        let (pts, dense) = drawable_points(s, p, px);
        let style = ShapeStyle::from(&color).stroke_width(if dense { 1 } else { 2 });
        let anno = match s.style {
            LineStyle::Solid => chart.draw_series(LineSeries::new(pts, style)),
            LineStyle::Dashed => chart.draw_series(DashedLineSeries::new(pts, 8, 5, style)),
        }
        .map_err(|e| draw_error(path, e))?;
        if !s.label.is_empty() {
            anno.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    ShapeStyle::from(&color).stroke_width(2),
                )
            });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| draw_error(path, e))
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
    path: &str,
) -> Result<(), PlotError> {
    let ((x0, x1), (y0, y1)) = axis_ranges(p, path)?;
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&p.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80);
    let px = area.dim_in_pixel().0 as usize;
    let (x, y) = ((x0, x1), (y0, y1));
    let built = |e| draw_error(path, e);
    match (p.x_log, p.y_log) {
        (false, false) => draw_chart(
            &mut builder.build_cartesian_2d(x0..x1, y0..y1).map_err(built)?,
            p,
            x,
            y,
            px,
            path,
        ),
        (true, false) => draw_chart(
            &mut builder
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(built)?,
            p,
            x,
            y,
            px,
            path,
        ),
        (false, true) => draw_chart(
            &mut builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(built)?,
            p,
            x,
            y,
            px,
            path,
        ),
        (true, true) => draw_chart(
            &mut builder
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(built)?,
            p,
            x,
            y,
            px,
            path,
        ),
    }
}

/// Draws `panels` stacked in a grid of `cols` columns into a PNG at `path`.
pub fn write_png(path: &Path, panels: &[Panel], cols: usize) -> Result<(), PlotError> {
    ensure_font();
    let shown = path.display().to_string();
    if panels.is_empty() {
        return Err(PlotError::Data {
            path: shown,
            message: "no panels".into(),
        });
    }
    let cols = cols.clamp(1, panels.len());
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (560 * cols as u32 + 40, 380 * rows as u32);
    // plotters draws into an RGB buffer; the png crate encodes it into the file
    // `write_atomic_with` streams, which is renamed into place only when complete.
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(&shown, e))?;
        let areas = root.split_evenly((rows, cols));
        for (area, p) in areas.iter().zip(panels) {
            draw_panel(area, p, &shown)?;
        }
        root.present().map_err(|e| draw_error(&shown, e))?;
    }
    smartbeam::output::write_atomic_with(path, |out| {
        let mut enc = png::Encoder::new(out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&rgb)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
    .map_err(|e| draw_error(&shown, e))
}
