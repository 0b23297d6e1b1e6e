//! The end-to-end demo (paper §VI): model → H∞ synthesis → both FMUs → wind →
//! co-simulation through the two FMUs (native master), uncontrolled and
//! controlled → the open- vs closed-loop analysis ([`smartbeam::analysis`]) →
//! plots ([`figures`]) → HTML report ([`page`]).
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

pub mod figures;
pub mod page;
pub mod robust;

use crate::report::NodeStats;
use anyhow::Context;
use smartbeam::config::Config;
use smartbeam::cosim::summary::{peak_rms, RunSummary};
use smartbeam::cosim::{self, CosimResult, CosimSpec};
use smartbeam::output::write_atomic;
use std::path::PathBuf;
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
    /// The configuration file's name (no directory), for the report; `None` for the
    /// defaults.
    pub config_name: Option<String>,
}

/// The demo's numbers (also in `demo_summary.json` and the report).
#[derive(Debug, Clone, serde::Serialize)]
pub struct DemoSummary {
    /// The tool's version (`smartbeam --version`).
    pub tool_version: String,
    /// When the demo ran, UTC (RFC 3339).
    pub date: String,
    /// `sha256:` content hash of the whole configuration
    /// ([`smartbeam::config::Config::config_hash`]).
    pub config_hash: String,
    /// `sha256:` content hash of the `[beam]` section: controller.json's
    /// `plant_config_hash`.
    pub beam_hash: String,
    /// The H∞ bound γ of the synthesized controller.
    pub gamma: f64,
    /// The independently verified ‖F_l(P,K)‖∞.
    pub verified_norm: f64,
    /// Modes the design model keeps, of the FE model's total.
    pub design_modes: [usize; 2],
    /// The controller on the full FE model (`None` when the design model keeps
    /// every mode).
    pub full_plant: Option<smartbeam::design::synth::FullPlantCheck>,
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
    /// Positions of the nodes `w[1]` … `w[n]` \[m\].
    pub node_x: Vec<f64>,
    /// The uncontrolled run's summary (tip, support reactions).
    pub open_run: RunSummary,
    /// The controlled run's summary (tip, voltages, saturation, support reactions).
    pub closed_run: RunSummary,
    /// Open- against closed-loop modes and the amplification bands.
    pub loop_analysis: smartbeam::analysis::LoopAnalysis,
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
    /// The platforms whose binaries both FMUs carry (`linux64`, `win64`).
    pub fmu_platforms: Vec<String>,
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

/// How the wind record is named in the report: the synthetic spectrum and its seed,
/// or the measured record's file name.
fn wind_source(w: &smartbeam::wind::WindConfig) -> String {
    match &w.record {
        Some(p) => format!(
            "measured record {}",
            p.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        ),
        None => format!("Kaimal spectrum, seed {}", w.seed),
    }
}

/// The demo's two FMUs and what they were packaged from.
struct ExportedFmus {
    plant: PathBuf,
    controller: PathBuf,
    /// The platforms both carry binaries for.
    platforms: Vec<smartbeam::export::Platform>,
    /// The host library of each FMU (model identifier, path).
    libraries: Vec<(String, String)>,
}

/// Exports the plant of `cfg.beam` and the controller `kf` into `out` for every
/// platform whose libraries are installed.
fn export_fmus(
    cfg: &Config,
    kf: &fmu_controller::ControllerFile,
    out: &std::path::Path,
) -> anyhow::Result<ExportedFmus> {
    let identities = [fmu_plant::fmu::IDENTITY, fmu_controller::fmu::IDENTITY];
    let mut libraries = Vec::new();
    for id in identities {
        let so = smartbeam::export::library::locate(&id, smartbeam::export::Platform::HOST)?;
        libraries.push((id.model_identifier.to_string(), so.display().to_string()));
    }
    let platforms = smartbeam::export::library::available_platforms(&identities);
    Ok(ExportedFmus {
        plant: smartbeam::export::export_plant(&cfg.beam, &platforms, out)?,
        controller: smartbeam::export::controller::export_controller_file(kf, &platforms, out)?,
        platforms,
        libraries,
    })
}

/// Peak and RMS of every node's deflection `w[1]` … `w[n]`, open and closed loop.
fn node_stats(
    n: usize,
    open: &CosimResult,
    closed: &CosimResult,
) -> anyhow::Result<Vec<NodeStats>> {
    (1..=n)
        .map(|i| {
            let name = format!("w[{i}]");
            let (peak_open, rms_open) = peak_rms(&col(open, &name)?);
            let (peak_closed, rms_closed) = peak_rms(&col(closed, &name)?);
            Ok(NodeStats {
                name,
                peak_open,
                peak_closed,
                rms_open,
                rms_closed,
            })
        })
        .collect()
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
    let fmus = export_fmus(cfg, &kf, out)?;
    let (plant_fmu, ctrl_fmu, platforms) = (&fmus.plant, &fmus.controller, &fmus.platforms);
    st.end("SmartBeamPlant.fmu, SmartBeamController.fmu");

    st.begin("wind");
    let wind = smartbeam::wind::load(&cfg.wind)?;
    wind.write_csv(&out.join("wind.csv"), &cfg.wind)?;
    let mut wind_series = cosim::WindPressure::from_speed(&wind, &cfg.wind);
    wind_series.fade_in(opts.ramp);
    let pressure = wind_series.pressure.clone();
    let h = cfg.simulation.step;
    let record_length = wind.len() as f64 * wind.dt;
    let duration = opts.duration.unwrap_or(record_length).min(record_length);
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
    let plant = cosim::open_fmu(plant_fmu)?;
    let controller = cosim::open_fmu(ctrl_fmu)?;
    let open = cosim::run_opened(&plant, None, &spec(None))?;
    let closed = cosim::run_opened(&plant, Some(&controller), &spec(Some(ctrl_fmu.clone())))?;
    open.write_csv(&out.join("cosim_open.csv"))?;
    closed.write_csv(&out.join("cosim_closed.csv"))?;
    st.end(&format!("2 x {} steps", open.rows.saturating_sub(1)));

    st.begin("loop analysis");
    let loop_analysis = smartbeam::analysis::analyze(&beam, &cfg.control, &design.controller)?;
    st.end(&format!(
        "{} modes, {} amplification band(s)",
        loop_analysis.modes.len(),
        loop_analysis.amplification.len()
    ));

    st.begin("plots and report");
    let n = beam.n_nodes();
    let na = beam.n_actuators();
    let nodes = node_stats(n, &open, &closed)?;
    let u_max = cfg.control.u_max;
    let open_summary = RunSummary::of(&open, h, u_max);
    let closed_summary = RunSummary::of(&closed, h, u_max);
    let figures = figures::write_all(&figures::FigureData {
        out,
        wind: &wind,
        wind_source: wind_source(&cfg.wind),
        pressure: &pressure,
        ramp: opts.ramp,
        open: &open,
        closed: &closed,
        node_x: beam.node_positions(),
        patches: cfg.beam.patches.iter().map(|p| (p.start, p.end)).collect(),
        u_max,
        weighted: &fig14,
        disturbance: fig16.as_ref(),
        bode: &bode,
        analysis: &loop_analysis,
    })?;
    let summary = DemoSummary {
        tool_version: env!("CARGO_PKG_VERSION").to_string(),
        date: chrono::Utc::now().format("%Y-%m-%dT%H:%M:%SZ").to_string(),
        config_hash: format!("sha256:{}", cfg.config_hash()),
        beam_hash: format!("sha256:{}", cfg.beam.config_hash()),
        gamma: v.gamma,
        verified_norm: v.closed_loop_norm,
        design_modes: design
            .model
            .as_ref()
            .map_or([0, 0], |m| [m.modes_kept, m.modes_total]),
        full_plant: v.full_plant.clone(),
        controller_order: design.controller.nstates(),
        plant_states: design.plant.nstates(),
        frequencies_hz: freqs,
        step: h,
        duration,
        wind_ramp: opts.ramp,
        nodes,
        node_x: beam.node_positions(),
        open_run: open_summary,
        closed_run: closed_summary,
        loop_analysis,
        peak_voltage: closed_summary.peak_voltage,
        u_max,
        saturation_time: closed_summary.saturation_time,
        saturation_count: closed_summary.saturation_count,
        timing: Vec::new(),
        fmu_libraries: fmus.libraries.clone(),
        fmu_platforms: platforms.iter().map(|p| p.fmi2_dir().to_string()).collect(),
        robust: None,
    };
    st.end(&format!("{} figures", figures.len()));
    let mut summary = summary;
    if let Some(order) = opts.robust_order {
        st.begin("robust controller (D-K) and its co-simulations");
        let ctx = robust::DemoContext {
            config: cfg,
            out,
            hinf: &design.controller,
            plant_fmu,
            platforms,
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
    page::report(&summary, cfg, opts.config_name.as_deref(), figures, out)
        .write(&out.join("report.html"))?;
    write_atomic(
        &out.join("demo_summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    Ok(summary)
}
