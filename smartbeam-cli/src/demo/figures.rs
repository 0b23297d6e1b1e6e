//! The demo's figures: one function per PNG, each drawing its panels and returning
//! the report's [`Figure`] (file, a title that says what it shows, a caption naming
//! the paper's figure it corresponds to), so that a plot and its description are
//! written in one place.

use super::column;
use crate::plots::{self, Panel, Series};
use crate::report::Figure;
use smartbeam::analysis::LoopAnalysis;
use smartbeam::cosim::CosimResult;
use smartbeam::design::{DisturbanceSigma, WeightedLoopSigma, WeightsBode};
use smartbeam::wind::WindSeries;
use std::path::Path;

/// What the figures are drawn from.
pub struct FigureData<'a> {
    /// Output directory.
    pub out: &'a Path,
    /// The wind speed record.
    pub wind: &'a WindSeries,
    /// Where the wind record comes from (`Kaimal spectrum, seed 42`, a file name).
    pub wind_source: String,
    /// The wind pressure applied to the beam, per wind sample \[Pa\].
    pub pressure: &'a [f64],
    /// Fade-in of the pressure \[s\].
    pub ramp: f64,
    /// The uncontrolled co-simulation.
    pub open: &'a CosimResult,
    /// The controlled co-simulation.
    pub closed: &'a CosimResult,
    /// Positions of the free nodes \[m\].
    pub node_x: Vec<f64>,
    /// Each actuator's span along the beam \[m\].
    pub patches: Vec<(f64, f64)>,
    /// The actuator voltage limit \[V\].
    pub u_max: f64,
    /// σ̄ of the weighted closed loop and γ.
    pub weighted: &'a WeightedLoopSigma,
    /// σ̄ of the unweighted maps, open and closed loop (when the design has a beam).
    pub disturbance: Option<&'a DisturbanceSigma>,
    /// Bode magnitudes of the weights.
    pub bode: &'a WeightsBode,
    /// The open- vs closed-loop analysis.
    pub analysis: &'a LoopAnalysis,
}

fn scaled(r: &CosimResult, name: &str, s: f64) -> anyhow::Result<Vec<f64>> {
    Ok(column(r, name)?.into_iter().map(|v| v * s).collect())
}

fn panel(title: String, x: &str, y: &str, series: Vec<Series>) -> Panel {
    Panel {
        title,
        x_label: x.into(),
        y_label: y.into(),
        series,
        ..Panel::default()
    }
}

fn log_panel(title: &str, y: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        x_label: "frequency [Hz]".into(),
        y_label: y.into(),
        x_log: true,
        y_log: true,
        series,
    }
}

fn figure(src: &str, title: impl Into<String>, caption: impl Into<String>) -> Figure {
    Figure {
        src: src.into(),
        title: title.into(),
        caption: caption.into(),
    }
}

/// Draws every figure; returns them in the report's order.
pub fn write_all(d: &FigureData<'_>) -> anyhow::Result<Vec<Figure>> {
    let mut figures = vec![
        wind(d)?,
        deflections(d)?,
        rotations(d)?,
        voltages(d)?,
        amplification(d)?,
    ];
    if let Some(f) = disturbance(d)? {
        figures.push(f);
    }
    figures.push(weighted_loop(d)?);
    figures.push(weights(d)?);
    Ok(figures)
}

/// The wind speed and the pressure it puts on the beam.
fn wind(d: &FigureData<'_>) -> anyhow::Result<Figure> {
    let src = "fig10_wind.png";
    let tw: Vec<f64> = (0..d.wind.len()).map(|k| d.wind.time(k)).collect();
    let faded = if d.ramp > 0.0 {
        format!(", faded in over {} s", d.ramp)
    } else {
        String::new()
    };
    plots::write_png(
        &d.out.join(src),
        &[
            panel(
                format!("Wind speed V(t) ({})", d.wind_source),
                "time [s]",
                "V [m/s]",
                vec![Series::new("V(t)", tw.clone(), d.wind.speed.clone(), 0)],
            ),
            panel(
                "Wind pressure on the beam, p = ½ ρ C_u V²".into(),
                "time [s]",
                "p [Pa]",
                vec![Series::new(
                    format!("p(t){faded}"),
                    tw,
                    d.pressure.to_vec(),
                    1,
                )],
            ),
        ],
        1,
    )?;
    Ok(figure(
        src,
        "Wind speed and the pressure it puts on the beam",
        format!(
            "Top: the wind speed record ({}). Bottom: the pressure applied uniformly along \
             the beam{faded}; both runs see the same load. Corresponds to Fig. 10 of the paper.",
            d.wind_source
        ),
    ))
}

/// Open- and closed-loop time histories of one signal per node, one panel per node.
fn per_node(
    d: &FigureData<'_>,
    signal: &str,
    what: &str,
    unit: &str,
) -> anyhow::Result<Vec<Panel>> {
    let t = column(d.closed, "time")?;
    let mut panels = Vec::new();
    for (i, x) in d.node_x.iter().enumerate() {
        let name = format!("{signal}[{}]", i + 1);
        panels.push(panel(
            format!(
                "{what} of node {} at x = {} m",
                i + 1,
                crate::report::sig(*x, 3)
            ),
            "time [s]",
            unit,
            vec![
                Series::new("without control", t.clone(), scaled(d.open, &name, 1e3)?, 5),
                Series::new(
                    "with H-infinity control",
                    t.clone(),
                    scaled(d.closed, &name, 1e3)?,
                    1,
                ),
            ],
        ));
    }
    Ok(panels)
}

/// The deflection of every node, without and with control.
fn deflections(d: &FigureData<'_>) -> anyhow::Result<Figure> {
    let src = "fig11_deflections.png";
    plots::write_png(
        &d.out.join(src),
        &per_node(d, "w", "Deflection", "w [mm]")?,
        2,
    )?;
    Ok(figure(
        src,
        "Deflection of each node in the wind, without and with H∞ control",
        "Grey: uncontrolled beam; red: with the H∞ controller. The last node is the tip. \
         Corresponds to Fig. 11 of the paper.",
    ))
}

/// The rotation of every node, without and with control.
fn rotations(d: &FigureData<'_>) -> anyhow::Result<Figure> {
    let src = "fig12_rotations.png";
    plots::write_png(
        &d.out.join(src),
        &per_node(d, "psi", "Rotation", "ψ [mrad]")?,
        2,
    )?;
    Ok(figure(
        src,
        "Rotation (slope) of each node, without and with H∞ control",
        "Grey: uncontrolled beam; red: with the H∞ controller. Corresponds to Fig. 12 of \
         the paper.",
    ))
}

/// The actuator voltages against their limit.
fn voltages(d: &FigureData<'_>) -> anyhow::Result<Figure> {
    let src = "fig13_voltages.png";
    let t = column(d.closed, "time")?;
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let u_max = d.u_max;
    let mut panels = Vec::new();
    for (i, (a, b)) in d.patches.iter().enumerate() {
        panels.push(panel(
            format!(
                "Actuator {} (patch {}–{} m)",
                i + 1,
                crate::report::sig(*a, 3),
                crate::report::sig(*b, 3)
            ),
            "time [s]",
            "u [V]",
            vec![
                Series::new(
                    format!("u[{}]", i + 1),
                    t.clone(),
                    column(d.closed, &format!("u[{}]", i + 1))?,
                    0,
                ),
                Series::new(
                    format!("±{u_max} V limit"),
                    vec![t0, t1],
                    vec![u_max, u_max],
                    1,
                )
                .dashed(),
                Series::new("", vec![t0, t1], vec![-u_max, -u_max], 1).dashed(),
            ],
        ));
    }
    plots::write_png(&d.out.join(src), &panels, 2)?;
    Ok(figure(
        src,
        "Voltage each actuator applies, against the ±u_max limit",
        format!(
            "The controller FMU clips its outputs at ±{u_max} V. Corresponds to Fig. 13 of \
             the paper."
        ),
    ))
}

/// The ratio of the closed- to the open-loop tip response to the wind over the whole
/// band and, beside it, around the amplification bands in detail; the bands' edges
/// dashed.
fn amplification(d: &FigureData<'_>) -> anyhow::Result<Figure> {
    let src = "amplification.png";
    let a = d.analysis;
    let edges = |lo: f64, hi: f64| -> Vec<Series> {
        let mut out = Vec::new();
        for (k, b) in a.amplification.iter().enumerate() {
            for (m, edge) in [b.low_hz, b.high_hz].into_iter().enumerate() {
                let label = if k == 0 && m == 0 {
                    "amplification band edges"
                } else {
                    ""
                };
                out.push(Series::new(label, vec![edge, edge], vec![lo, hi], 1).dashed());
            }
        }
        out
    };
    let range = |r: &[f64]| {
        r.iter()
            .filter(|v| v.is_finite() && **v > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)))
    };
    let f = &a.freq_hz;
    let (lo, hi) = range(&a.tip_ratio);
    let mut whole = vec![
        Series::new("with / without control", f.clone(), a.tip_ratio.clone(), 0),
        Series::new("ratio 1", vec![f[0], f[f.len() - 1]], vec![1.0, 1.0], 5).dashed(),
    ];
    whole.extend(edges(lo, hi));
    let mut panels = vec![log_panel("(a) the whole design band", "ratio [-]", whole)];
    if let (Some(first), Some(last)) = (a.amplification.first(), a.amplification.last()) {
        // the bands on a linear axis, sampled densely (the design grid is 2.9 % apart)
        let (f0, f1) = (first.low_hz / 2.0, last.high_hz * 1.5);
        let fz: Vec<f64> = (0..=600)
            .map(|k| f0 + (f1 - f0) * k as f64 / 600.0)
            .collect();
        let rz: Vec<f64> = fz.iter().map(|&x| a.ratio.at(x)).collect();
        let (zlo, zhi) = range(&rz);
        let mut zoom = vec![
            Series::new("with / without control", fz.clone(), rz, 0),
            Series::new("ratio 1", vec![f0, f1], vec![1.0, 1.0], 5).dashed(),
        ];
        zoom.extend(edges(zlo.min(1.0), zhi));
        panels.push(Panel {
            x_log: false,
            y_log: false,
            ..log_panel(
                &format!(
                    "(b) {}–{} Hz in detail",
                    crate::report::sig(f0, 2),
                    crate::report::sig(f1, 2)
                ),
                "ratio [-]",
                zoom,
            )
        });
    }
    let cols = panels.len();
    plots::write_png(&d.out.join(src), &panels, cols)?;
    Ok(figure(
        src,
        "Where control reduces and where it amplifies the tip's response to wind",
        "The magnitude of the tip deflection's response to the wind pressure with the \
         controller (continuous time, no saturation) over that without: (a) on the design's \
         frequency grid, (b) around the bands where it exceeds 1 (dashed edges; see the \
         amplification table). Below 1 the controller reduces the response.",
    ))
}

/// σ̄ of the unweighted maps, open and closed loop.
fn disturbance(d: &FigureData<'_>) -> anyhow::Result<Option<Figure>> {
    let src = "fig16_sigma.png";
    let Some(f16) = d.disturbance else {
        return Ok(None);
    };
    let f = f16.freq_hz.clone();
    plots::write_png(
        &d.out.join(src),
        &[
            log_panel(
                "(a) disturbance d → deflections e",
                "σ_max [m/N]",
                vec![
                    Series::new("without control", f.clone(), f16.d_to_e_open.clone(), 5).dashed(),
                    Series::new("with control", f.clone(), f16.d_to_e_closed.clone(), 1),
                ],
            ),
            log_panel(
                "(b) sensor noise n → deflections e",
                "σ_max [m/m]",
                vec![Series::new(
                    "with control (0 without)",
                    f.clone(),
                    f16.n_to_e_closed.clone(),
                    2,
                )],
            ),
            log_panel(
                "(c) disturbance d → actuator voltages u",
                "σ_max [V/N]",
                vec![Series::new(
                    "with control (0 without)",
                    f.clone(),
                    f16.d_to_u_closed.clone(),
                    0,
                )],
            ),
        ],
        3,
    )?;
    Ok(Some(figure(
        src,
        "How disturbances and sensor noise reach the deflections and the voltages",
        "Largest singular value of the unweighted loop: (a) the design's disturbance \
         channels to the regulated deflections without (dashed) and with control, (b) sensor \
         noise to the deflections and (c) the disturbances to the actuator voltages, both \
         with control (0 without). Corresponds to Fig. 16 of the paper.",
    )))
}

/// The design check: σ̄ of the weighted closed loop against γ.
fn weighted_loop(d: &FigureData<'_>) -> anyhow::Result<Figure> {
    let src = "fig14_sigma_weighted.png";
    let w = d.weighted;
    let f = w.freq_hz.clone();
    plots::write_png(
        &d.out.join(src),
        &[log_panel(
            "Weighted closed loop σ_max against the bound γ",
            "σ_max [-]",
            vec![
                Series::new("σ_max(F_l(P,K)(j2πf))", f.clone(), w.sigma.clone(), 0),
                Series::new(
                    format!("γ = {:.4}", w.gamma),
                    vec![f[0], f[f.len() - 1]],
                    vec![w.gamma; 2],
                    1,
                )
                .dashed(),
            ],
        )],
        1,
    )?;
    Ok(figure(
        src,
        "Design check: the weighted closed loop stays below γ at every frequency",
        "The largest singular value of the weighted closed loop F_l(P, K) and the H∞ bound \
         γ the synthesis reports (γ < 1: the weighted specification is met). Corresponds to \
         Fig. 14 of the paper.",
    ))
}

/// The Bode magnitudes of the design weights.
fn weights(d: &FigureData<'_>) -> anyhow::Result<Figure> {
    let src = "fig15_weights.png";
    let b = d.bode;
    let series: Vec<Series> = b
        .names
        .iter()
        .zip(&b.mag)
        .filter(|(name, _)| name.ends_with("[0]"))
        .enumerate()
        .map(|(k, (name, m))| {
            Series::new(
                name.trim_end_matches("[0]"),
                b.freq_hz.clone(),
                m.clone(),
                k,
            )
        })
        .collect();
    plots::write_png(
        &d.out.join(src),
        &[log_panel(
            "Design weights (first channel of each)",
            "|W(j2πf)| [SI units]",
            series,
        )],
        1,
    )?;
    Ok(figure(
        src,
        "The design weights: what the controller was asked to do",
        "W_e (deflection error) is large where the wind has its energy, W_u (voltage) rises \
         at high frequency, W_n is the sensor noise level and W_d shapes the disturbance. \
         Corresponds to Fig. 15 of the paper.",
    ))
}
