//! The end-to-end demo (paper §VI): model → H∞ synthesis → both FMUs → wind →
//! co-simulation through the two FMUs (native master), uncontrolled and
//! controlled → plots (Figs. 10–16) → HTML report.
//!
//! Everything is written into one output directory; `demo_summary.json`
//! carries the report's numbers in machine-readable form.
//!
//! The beam starts at rest. So that the comparison is about the response to
//! turbulence and not to a wind switched on in one step, the pressure is faded
//! in over the first [`DemoOptions::ramp`] seconds with a raised cosine
//! ½(1 − cos(π t / T_r)) (both runs see the same load; `--ramp 0` gives the step).
//! The FMUs are packaged from the prebuilt libraries next to the program
//! ([`smartbeam::export::library`]): the demo never compiles anything.

pub mod robust;

use crate::plots::{self, Panel, Series};
use crate::report::{NodeStats, Report};
use anyhow::Context;
use smartbeam::config::Config;
use smartbeam::cosim::summary::{peak_rms, RunSummary};
use smartbeam::cosim::{self, CosimResult, CosimSpec};
use smartbeam::output::write_atomic;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the demo runs.
#[derive(Debug, Clone)]
pub struct DemoOptions {
    /// The configuration (beam, control, wind, simulation).
    pub config: Config,
    /// Output directory.
    pub out: PathBuf,
    /// Overrides the co-simulated duration (default: the wind record's length).
    pub duration: Option<f64>,
    /// Duration T_r \[s\] of the raised-cosine fade-in of the wind pressure (0 = none).
    pub ramp: f64,
    /// No progress output.
    pub quiet: bool,
    /// Also deploy the reduced D-K controller of this order beside the H∞
    /// one ([`robust`]; `smartbeam demo --robust`).
    pub robust_order: Option<usize>,
}

/// The demo's numbers (also in `demo_summary.json` and the report).
#[derive(Debug, Clone, serde::Serialize)]
pub struct DemoSummary {
    /// The H∞ bound γ of the synthesized controller.
    pub gamma: f64,
    /// The independently verified ‖F_l(P,K)‖∞.
    pub verified_norm: f64,
    /// Controller order.
    pub controller_order: usize,
    /// Generalized-plant order.
    pub plant_states: usize,
    /// Natural frequencies of the beam \[Hz\].
    pub frequencies_hz: Vec<f64>,
    /// Communication step \[s\].
    pub step: f64,
    /// Co-simulated duration \[s\].
    pub duration: f64,
    /// Fade-in of the wind pressure \[s\].
    pub wind_ramp: f64,
    /// Per-node deflection statistics, `w[1]` … `w[n]` (tip last).
    pub nodes: Vec<NodeStats>,
    /// Peak |u| over all actuators \[V\].
    pub peak_voltage: f64,
    /// Saturation limit \[V\].
    pub u_max: f64,
    /// Time during which at least one actuator sat at the limit \[s\].
    pub saturation_time: f64,
    /// The controller FMU's saturation count at the end.
    pub saturation_count: f64,
    /// Wall-clock seconds per stage.
    pub timing: Vec<(String, f64)>,
    /// The prebuilt library each FMU was packaged from (model identifier, path).
    pub fmu_libraries: Vec<(String, String)>,
    /// The H∞ vs reduced D-K comparison (`--robust` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<robust::RobustComparison>,
}

struct StageLog {
    quiet: bool,
    timing: Vec<(String, f64)>,
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
}

impl StageLog {
    fn begin(&mut self, name: &str) {
        self.start = Instant::now();
        if !self.quiet {
            let bar = indicatif::ProgressBar::new_spinner();
            bar.set_message(format!("{name} ..."));
            bar.enable_steady_tick(std::time::Duration::from_millis(120));
            self.bar = Some(bar);
        }
        self.timing.push((name.to_string(), 0.0));
    }

    fn end(&mut self, detail: &str) {
        let secs = self.start.elapsed().as_secs_f64();
        if let Some(last) = self.timing.last_mut() {
            last.1 = secs;
        }
        if let Some(bar) = self.bar.take() {
            let name = self.timing.last().map(|t| t.0.clone()).unwrap_or_default();
            bar.finish_with_message(format!("{name}: {detail} ({secs:.2} s)"));
        }
    }
}

fn col(r: &CosimResult, name: &str) -> anyhow::Result<Vec<f64>> {
    r.column(name)
        .with_context(|| format!("co-simulation result has no column `{name}`"))
}

/// Runs the demo; returns its summary.
pub fn run(opts: &DemoOptions) -> anyhow::Result<DemoSummary> {
    let cfg = &opts.config;
    let out = &opts.out;
    // Every option is checked before any work (the config was validated when loaded).
    if !(opts.ramp.is_finite() && opts.ramp >= 0.0) {
        anyhow::bail!("ramp = {} s must be finite and >= 0", opts.ramp);
    }
    // Removed again if the demo fails before writing anything into it.
    let _out_dir = smartbeam::output::OutputDir::create(out)?;
    let mut st = StageLog {
        quiet: opts.quiet,
        timing: Vec::new(),
        bar: None,
        start: Instant::now(),
    };

    st.begin("model");
    let beam = fmu_plant::Beam::from_config(&cfg.beam)?;
    let modes = beam.modes();
    write_atomic(
        &out.join("model.json"),
        serde_json::to_string(&smartbeam::model::model_json(cfg, &beam))?.as_bytes(),
    )?;
    let freqs: Vec<f64> = modes.frequencies_hz.clone();
    st.end(&format!(
        "{} elements, f1 = {:.2} Hz",
        cfg.beam.elements,
        freqs.first().copied().unwrap_or(f64::NAN)
    ));

    st.begin("synthesis");
    let design = smartbeam::design::synthesize(&cfg.control, &beam)?;
    let grid = cfg.control.freq_grid_hz();
    let files = crate::cli::write_design_files(
        &design,
        cfg,
        &format!("sha256:{}", cfg.beam.config_hash()),
        &grid,
        out,
        Some(&cfg.beam),
    )?;
    let (kf, fig14, fig16) = (
        files.controller,
        files.weighted_loop_sigma,
        files.disturbance_sigma,
    );
    // The weights the synthesis expanded for this beam (the same as
    // `design::weights_bode` would rebuild).
    let bode = design
        .weights
        .as_ref()
        .context("a config synthesis keeps its weights")?
        .bode(&grid);
    write_atomic(&out.join("weights.csv"), bode.to_csv().as_bytes())?;
    let v = design.verification.clone();
    st.end(&format!(
        "gamma = {:.4}, order {}",
        v.gamma,
        design.controller.nstates()
    ));

    st.begin("export");
    let identities = [fmu_plant::fmu::IDENTITY, fmu_controller::fmu::IDENTITY];
    let mut fmu_libraries = Vec::new();
    for id in identities {
        let so = smartbeam::export::library::locate(&id, smartbeam::export::Platform::HOST)?;
        fmu_libraries.push((id.model_identifier.to_string(), so.display().to_string()));
    }
    let platforms = smartbeam::export::library::available_platforms(&identities);
    let plant_fmu = smartbeam::export::export_plant(&cfg.beam, &platforms, out)?;
    let ctrl_fmu = smartbeam::export::controller::export_controller_file(&kf, &platforms, out)?;
    st.end("SmartBeamPlant.fmu, SmartBeamController.fmu");

    st.begin("wind");
    let wind = smartbeam::wind::load(&cfg.wind)?;
    wind.write_csv(&out.join("wind.csv"), &cfg.wind)?;
    let mut wind_series = cosim::WindPressure::from_speed(&wind, &cfg.wind);
    wind_series.fade_in(opts.ramp);
    let pressure = wind_series.pressure.clone();
    let h = cfg.simulation.step;
    let duration = opts
        .duration
        .unwrap_or(wind.len() as f64 * wind.dt)
        .min(wind.len() as f64 * wind.dt);
    st.end(&format!(
        "{} samples, mean {:.2} m/s",
        wind.len(),
        wind.speed.iter().sum::<f64>() / wind.len() as f64
    ));

    st.begin("co-simulation");
    let spec = |controller: Option<PathBuf>| CosimSpec {
        wind: Some(wind_series.clone()),
        step: h,
        duration,
        ..CosimSpec::new(plant_fmu.clone(), controller)
    };
    let plant = cosim::open_fmu(&plant_fmu)?;
    let controller = cosim::open_fmu(&ctrl_fmu)?;
    let open = cosim::run_opened(&plant, None, &spec(None))?;
    let closed = cosim::run_opened(&plant, Some(&controller), &spec(Some(ctrl_fmu.clone())))?;
    open.write_csv(&out.join("cosim_open.csv"))?;
    closed.write_csv(&out.join("cosim_closed.csv"))?;
    st.end(&format!("2 x {} steps", open.rows.saturating_sub(1)));

    st.begin("plots and report");
    let n = beam.n_nodes();
    let na = beam.n_actuators();
    let t = col(&closed, "time")?;
    let mut nodes = Vec::new();
    for i in 1..=n {
        let name = format!("w[{i}]");
        let (peak_open, rms_open) = peak_rms(&col(&open, &name)?);
        let (peak_closed, rms_closed) = peak_rms(&col(&closed, &name)?);
        nodes.push(NodeStats {
            name,
            peak_open,
            peak_closed,
            rms_open,
            rms_closed,
        });
    }
    let u_max = cfg.control.u_max;
    let closed_summary = RunSummary::of(&closed, h, u_max);
    write_plots(
        out,
        &t,
        &wind,
        &pressure,
        &open,
        &closed,
        n,
        na,
        u_max,
        opts.ramp,
        &fig14,
        fig16.as_ref(),
        &bode,
    )?;
    let summary = DemoSummary {
        gamma: v.gamma,
        verified_norm: v.closed_loop_norm,
        controller_order: design.controller.nstates(),
        plant_states: design.plant.nstates(),
        frequencies_hz: freqs,
        step: h,
        duration,
        wind_ramp: opts.ramp,
        nodes,
        peak_voltage: closed_summary.peak_voltage,
        u_max,
        saturation_time: closed_summary.saturation_time,
        saturation_count: closed_summary.saturation_count,
        timing: Vec::new(),
        fmu_libraries,
        robust: None,
    };
    st.end("7 figures");
    let mut summary = summary;
    if let Some(order) = opts.robust_order {
        st.begin("robust controller (D-K) and its co-simulations");
        let ctx = robust::DemoContext {
            config: cfg,
            out,
            hinf: &design.controller,
            plant_fmu: &plant_fmu,
            platforms: &platforms,
            open: &open,
            closed: &closed,
            wind: &wind_series,
            step: h,
            duration,
            tip: format!("w[{n}]"),
            actuators: na,
        };
        let c = robust::run(&ctx, order)?;
        st.end(&format!("order {order}, 4 co-simulations"));
        summary.robust = Some(c);
    }
    summary.timing = st.timing.clone();
    write_report(out, &summary)?;
    write_atomic(
        &out.join("demo_summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    Ok(summary)
}

#[allow(clippy::too_many_arguments)]
fn write_plots(
    out: &Path,
    t: &[f64],
    wind: &smartbeam::wind::WindSeries,
    pressure: &[f64],
    open: &CosimResult,
    closed: &CosimResult,
    n: usize,
    na: usize,
    u_max: f64,
    ramp: f64,
    fig14: &smartbeam::design::WeightedLoopSigma,
    fig16: Option<&smartbeam::design::DisturbanceSigma>,
    bode: &smartbeam::design::WeightsBode,
) -> anyhow::Result<()> {
    let tw: Vec<f64> = (0..wind.len()).map(|k| wind.time(k)).collect();
    let panel = |title: String, x: &str, y: &str, series: Vec<Series>| Panel {
        title,
        x_label: x.into(),
        y_label: y.into(),
        series,
        ..Panel::default()
    };
    plots::write_png(
        &out.join("fig10_wind.png"),
        &[
            panel(
                "Wind speed".into(),
                "time [s]",
                "V [m/s]",
                vec![Series::new("V(t)", tw.clone(), wind.speed.clone(), 0)],
            ),
            panel(
                "Wind load p = ½ ρ C_u V²".into(),
                "time [s]",
                "p [Pa]",
                vec![Series::new(
                    if ramp > 0.0 {
                        format!("p(t), faded in over {ramp} s")
                    } else {
                        "p(t)".to_string()
                    },
                    tw,
                    pressure.to_vec(),
                    1,
                )],
            ),
        ],
        1,
    )?;
    let scaled = |r: &CosimResult, name: &str, s: f64| -> anyhow::Result<Vec<f64>> {
        Ok(col(r, name)?.into_iter().map(|v| v * s).collect())
    };
    let mut defl = Vec::new();
    let mut rot = Vec::new();
    for i in 1..=n {
        let w = format!("w[{i}]");
        defl.push(panel(
            format!("Deflection of node {i}"),
            "time [s]",
            "w [mm]",
            vec![
                Series::new("without control", t.to_vec(), scaled(open, &w, 1e3)?, 5),
                Series::new(
                    "with H-infinity control",
                    t.to_vec(),
                    scaled(closed, &w, 1e3)?,
                    1,
                ),
            ],
        ));
        let p = format!("psi[{i}]");
        rot.push(panel(
            format!("Rotation of node {i}"),
            "time [s]",
            "ψ [mrad]",
            vec![
                Series::new("without control", t.to_vec(), scaled(open, &p, 1e3)?, 5),
                Series::new(
                    "with H-infinity control",
                    t.to_vec(),
                    scaled(closed, &p, 1e3)?,
                    1,
                ),
            ],
        ));
    }
    plots::write_png(&out.join("fig11_deflections.png"), &defl, 2)?;
    plots::write_png(&out.join("fig12_rotations.png"), &rot, 2)?;
    let mut volt = Vec::new();
    let (t0, t1) = (t[0], t[t.len() - 1]);
    for i in 1..=na {
        volt.push(panel(
            format!("Actuator {i} voltage"),
            "time [s]",
            "u [V]",
            vec![
                Series::new(
                    format!("u[{i}]"),
                    t.to_vec(),
                    col(closed, &format!("u[{i}]"))?,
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
    plots::write_png(&out.join("fig13_voltages.png"), &volt, 2)?;
    let f = fig14.freq_hz.clone();
    plots::write_png(
        &out.join("fig14_sigma_weighted.png"),
        &[Panel {
            title: "Largest singular value of the weighted closed loop".into(),
            x_label: "frequency [Hz]".into(),
            y_label: "σ_max [-]".into(),
            x_log: true,
            y_log: true,
            series: vec![
                Series::new("σ_max(F_l(P,K)(j2πf))", f.clone(), fig14.sigma.clone(), 0),
                Series::new(
                    format!("γ = {:.4}", fig14.gamma),
                    vec![f[0], f[f.len() - 1]],
                    vec![fig14.gamma; 2],
                    1,
                )
                .dashed(),
            ],
        }],
        1,
    )?;
    let wseries: Vec<Series> = bode
        .names
        .iter()
        .zip(&bode.mag)
        .filter(|(name, _)| name.ends_with("[0]"))
        .enumerate()
        .map(|(k, (name, m))| {
            Series::new(
                name.trim_end_matches("[0]"),
                bode.freq_hz.clone(),
                m.clone(),
                k,
            )
        })
        .collect();
    plots::write_png(
        &out.join("fig15_weights.png"),
        &[Panel {
            title: "Weights (first diagonal entry of each)".into(),
            x_label: "frequency [Hz]".into(),
            y_label: "|W(j2πf)| [SI units]".into(),
            x_log: true,
            y_log: true,
            series: wseries,
        }],
        1,
    )?;
    if let Some(f16) = fig16 {
        let f = f16.freq_hz.clone();
        let lg = |title: &str, y: &str, series| Panel {
            title: title.into(),
            x_label: "frequency [Hz]".into(),
            y_label: y.into(),
            x_log: true,
            y_log: true,
            series,
        };
        plots::write_png(
            &out.join("fig16_sigma.png"),
            &[
                lg(
                    "(a) disturbance d to error e",
                    "σ_max [m/N]",
                    vec![
                        Series::new("open loop", f.clone(), f16.d_to_e_open.clone(), 5).dashed(),
                        Series::new("closed loop", f.clone(), f16.d_to_e_closed.clone(), 1),
                    ],
                ),
                lg(
                    "(b) sensor noise n to error e",
                    "σ_max [m/m]",
                    vec![Series::new(
                        "closed loop (open loop: 0)",
                        f.clone(),
                        f16.n_to_e_closed.clone(),
                        2,
                    )],
                ),
                lg(
                    "(c) disturbance d to control u",
                    "σ_max [V/N]",
                    vec![Series::new(
                        "closed loop (open loop: 0)",
                        f.clone(),
                        f16.d_to_u_closed.clone(),
                        0,
                    )],
                ),
            ],
            3,
        )?;
    }
    Ok(())
}

fn write_report(out: &Path, s: &DemoSummary) -> anyhow::Result<()> {
    let tip = s.nodes.last();
    let mut summary = vec![
        (
            "gamma (H-infinity bound)".to_string(),
            format!("{:.6}", s.gamma),
        ),
        (
            "verified closed-loop norm".to_string(),
            format!("{:.6}", s.verified_norm),
        ),
        (
            "controller order".to_string(),
            s.controller_order.to_string(),
        ),
        (
            "generalized plant states".to_string(),
            s.plant_states.to_string(),
        ),
        (
            "natural frequencies [Hz]".to_string(),
            s.frequencies_hz
                .iter()
                .take(4)
                .map(|f| format!("{f:.2}"))
                .collect::<Vec<_>>()
                .join(", "),
        ),
        ("communication step [s]".to_string(), format!("{}", s.step)),
        ("duration [s]".to_string(), format!("{}", s.duration)),
        (
            "wind pressure fade-in [s]".to_string(),
            format!("{}", s.wind_ramp),
        ),
        (
            "peak actuator voltage [V]".to_string(),
            format!("{:.2}", s.peak_voltage),
        ),
        ("voltage limit [V]".to_string(), format!("{}", s.u_max)),
        (
            "saturation time [s]".to_string(),
            format!("{:.4}", s.saturation_time),
        ),
        (
            "saturation count (controller FMU)".to_string(),
            format!("{}", s.saturation_count),
        ),
    ];
    if let Some(t) = tip {
        summary.push((
            format!("tip {} peak reduction [%]", t.name),
            format!("{:.2}", 100.0 * (1.0 - t.peak_closed / t.peak_open)),
        ));
        summary.push((
            format!("tip {} RMS reduction [%]", t.name),
            format!("{:.2}", 100.0 * (1.0 - t.rms_closed / t.rms_open)),
        ));
    }
    for (m, so) in &s.fmu_libraries {
        summary.push((format!("{m} library"), so.clone()));
    }
    if let Some(r) = &s.robust {
        summary.extend(robust::report_rows(r));
    }
    let figures = [
        ("fig10_wind.png", "Fig. 10: wind speed and the wind load applied to the beam"),
        (
            "fig11_deflections.png",
            "Fig. 11: deflections of the nodes without and with H-infinity control",
        ),
        (
            "fig12_rotations.png",
            "Fig. 12: rotations of the nodes without and with H-infinity control",
        ),
        (
            "fig13_voltages.png",
            "Fig. 13: actuator voltages with the voltage limit",
        ),
        (
            "fig14_sigma_weighted.png",
            "Fig. 14: largest singular value of the weighted closed loop, with γ",
        ),
        (
            "fig15_weights.png",
            "Fig. 15: Bode magnitudes of the weights",
        ),
        (
            "fig16_sigma.png",
            "Fig. 16: largest singular values of d→e (open vs closed loop), n→e and d→u (closed loop; both are 0 without control)",
        ),
    ];
    let report = Report {
        title: "smartbeam demo: wind-excited smart beam, without and with H-infinity control"
            .into(),
        summary,
        nodes: s.nodes.clone(),
        timing: s.timing.clone(),
        figures: figures
            .iter()
            .filter(|(f, _)| out.join(f).exists())
            .map(|(f, c)| (f.to_string(), c.to_string()))
            .collect(),
        files: [
            (
                "model.json",
                "beam model (M, K, D, A, B, G, C, J, frequencies)",
            ),
            ("controller.json", "the synthesized controller"),
            ("SmartBeamPlant.fmu", "plant FMU (FMI 2.0 CS)"),
            ("SmartBeamController.fmu", "controller FMU (FMI 2.0 CS)"),
            ("wind.csv", "wind speed and pressure"),
            ("cosim_open.csv", "all signals, uncontrolled"),
            ("cosim_closed.csv", "all signals, controlled"),
            ("demo_summary.json", "the numbers of this report"),
        ]
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect(),
    };
    report.write(&out.join("report.html"))?;
    Ok(())
}
