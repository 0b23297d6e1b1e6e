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

use crate::report::{Figure, NodeStats};
use anyhow::Context;
use smartbeam::config::Config;
use smartbeam::cosim::summary::{peak_rms, RunSummary};
use smartbeam::cosim::{self, CosimResult, CosimSpec};
use smartbeam::output::write_atomic;
use smartbeam::wind::WindSeries;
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

/// The progress spinner and the wall-clock time of each stage of the demo.
struct StageLog {
    quiet: bool,
    timing: Vec<(String, f64)>,
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
}

impl StageLog {
    fn new(quiet: bool) -> StageLog {
        StageLog {
            quiet,
            timing: Vec::new(),
            bar: None,
            start: Instant::now(),
        }
    }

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

    /// Runs the stage `name`: times `work` and, when it succeeds, shows `detail` of
    /// its result.
    fn stage<T>(
        &mut self,
        name: &str,
        work: impl FnOnce() -> anyhow::Result<T>,
        detail: impl FnOnce(&T) -> String,
    ) -> anyhow::Result<T> {
        self.begin(name);
        let value = work()?;
        self.end(&detail(&value));
        Ok(value)
    }
}

/// The column `name` of a co-simulation result; its absence is an error.
pub(crate) fn column(r: &CosimResult, name: &str) -> anyhow::Result<Vec<f64>> {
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

/// The FE model of the configured beam (written to `model.json`).
struct BeamModel {
    beam: fmu_plant::Beam,
    /// Natural frequencies \[Hz\].
    frequencies_hz: Vec<f64>,
}

/// Builds the beam of `cfg.beam` and writes `model.json` into `out`.
fn build_model(cfg: &Config, out: &Path) -> anyhow::Result<BeamModel> {
    let beam = fmu_plant::Beam::from_config(&cfg.beam)?;
    let modes = beam.modes();
    write_atomic(
        &out.join("model.json"),
        serde_json::to_string(&smartbeam::model::model_json(cfg, &beam))?.as_bytes(),
    )?;
    Ok(BeamModel {
        frequencies_hz: modes.frequencies_hz.clone(),
        beam,
    })
}

/// The H∞ design and what the demo draws of it.
struct Synthesis {
    design: smartbeam::design::Design,
    /// The controller as `controller.json` holds it (bound to the beam).
    controller_file: fmu_controller::ControllerFile,
    /// σ̄ of the weighted closed loop (fig. 14).
    weighted: smartbeam::design::WeightedLoopSigma,
    /// σ̄ of the unweighted maps (fig. 16).
    disturbance: Option<smartbeam::design::DisturbanceSigma>,
    /// Bode magnitudes of the weights (fig. 15).
    bode: smartbeam::design::WeightsBode,
}

/// Synthesizes the H∞ controller of `cfg.control` for `beam` and writes the design's
/// files (`controller.json`, the σ̄ CSVs, `weights.csv`) into `out`.
fn synthesize(cfg: &Config, beam: &fmu_plant::Beam, out: &Path) -> anyhow::Result<Synthesis> {
    let design = smartbeam::design::synthesize(&cfg.control, beam)?;
    let grid = cfg.control.freq_grid_hz();
    let files = crate::cli::write_design_files(
        &design,
        cfg,
        &format!("sha256:{}", cfg.beam.config_hash()),
        &grid,
        out,
        Some(&cfg.beam),
    )?;
    // The weights the synthesis expanded for this beam (the same as
    // `design::weights_bode` would rebuild).
    let bode = design
        .weights
        .as_ref()
        .context("a config synthesis keeps its weights")?
        .bode(&grid);
    write_atomic(&out.join("weights.csv"), bode.to_csv().as_bytes())?;
    Ok(Synthesis {
        design,
        controller_file: files.controller,
        weighted: files.weighted_loop_sigma,
        disturbance: files.disturbance_sigma,
        bode,
    })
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
    out: &Path,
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

/// The wind the beam is co-simulated under.
struct Wind {
    /// The speed record (written to `wind.csv`).
    speed: WindSeries,
    /// The pressure it puts on the beam, faded in.
    pressure: cosim::WindPressure,
    /// The co-simulated duration \[s\]: the record's length or the shorter one asked for.
    duration: f64,
}

/// Loads (or generates) the wind of `cfg.wind`, writes `wind.csv` into `out`, and
/// turns it into the pressure faded in over `ramp` seconds; `duration` shortens the
/// co-simulated span.
fn load_wind(cfg: &Config, ramp: f64, duration: Option<f64>, out: &Path) -> anyhow::Result<Wind> {
    let speed = smartbeam::wind::load(&cfg.wind)?;
    speed.write_csv(&out.join("wind.csv"), &cfg.wind)?;
    let mut pressure = cosim::WindPressure::from_speed(&speed, &cfg.wind);
    pressure.fade_in(ramp);
    let record_length = speed.len() as f64 * speed.dt;
    Ok(Wind {
        duration: duration.unwrap_or(record_length).min(record_length),
        speed,
        pressure,
    })
}

/// The uncontrolled and the controlled co-simulation.
struct Runs {
    open: CosimResult,
    closed: CosimResult,
}

/// Co-simulates the plant FMU under `wind` at the step `step`, without and with the
/// controller FMU, and writes `cosim_open.csv` and `cosim_closed.csv` into `out`.
fn cosimulate(fmus: &ExportedFmus, wind: &Wind, step: f64, out: &Path) -> anyhow::Result<Runs> {
    let spec = |controller: Option<PathBuf>| CosimSpec {
        wind: Some(wind.pressure.clone()),
        step,
        duration: wind.duration,
        ..CosimSpec::new(fmus.plant.clone(), controller)
    };
    let plant = cosim::open_fmu(&fmus.plant)?;
    let controller = cosim::open_fmu(&fmus.controller)?;
    let open = cosim::run_opened(&plant, None, &spec(None))?;
    let closed = cosim::run_opened(
        &plant,
        Some(&controller),
        &spec(Some(fmus.controller.clone())),
    )?;
    open.write_csv(&out.join("cosim_open.csv"))?;
    closed.write_csv(&out.join("cosim_closed.csv"))?;
    Ok(Runs { open, closed })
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
            let (peak_open, rms_open) = peak_rms(&column(open, &name)?);
            let (peak_closed, rms_closed) = peak_rms(&column(closed, &name)?);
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

/// What the earlier stages produced, for the figures, the summary and the robust part.
struct Stages<'a> {
    opts: &'a DemoOptions,
    model: &'a BeamModel,
    synthesis: &'a Synthesis,
    fmus: &'a ExportedFmus,
    wind: &'a Wind,
    runs: &'a Runs,
    analysis: &'a smartbeam::analysis::LoopAnalysis,
}

/// Draws every figure into the output directory.
fn draw_figures(s: &Stages<'_>) -> anyhow::Result<Vec<Figure>> {
    let cfg = &s.opts.config;
    figures::write_all(&figures::FigureData {
        out: &s.opts.out,
        wind: &s.wind.speed,
        wind_source: wind_source(&cfg.wind),
        pressure: &s.wind.pressure.pressure,
        ramp: s.opts.ramp,
        open: &s.runs.open,
        closed: &s.runs.closed,
        node_x: s.model.beam.node_positions(),
        patches: cfg.beam.patches.iter().map(|p| (p.start, p.end)).collect(),
        u_max: cfg.control.u_max,
        weighted: &s.synthesis.weighted,
        disturbance: s.synthesis.disturbance.as_ref(),
        bode: &s.synthesis.bode,
        analysis: s.analysis,
    })
}

/// The demo's numbers, without the timing and the robust part.
fn summarize(s: &Stages<'_>, nodes: Vec<NodeStats>) -> DemoSummary {
    let cfg = &s.opts.config;
    let design = &s.synthesis.design;
    let v = &design.verification;
    let (h, u_max) = (cfg.simulation.step, cfg.control.u_max);
    let open_run = RunSummary::of(&s.runs.open, h, u_max);
    let closed_run = RunSummary::of(&s.runs.closed, h, u_max);
    DemoSummary {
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
        frequencies_hz: s.model.frequencies_hz.clone(),
        step: h,
        duration: s.wind.duration,
        wind_ramp: s.opts.ramp,
        nodes,
        node_x: s.model.beam.node_positions(),
        open_run,
        closed_run,
        loop_analysis: s.analysis.clone(),
        peak_voltage: closed_run.peak_voltage,
        u_max,
        saturation_time: closed_run.saturation_time,
        saturation_count: closed_run.saturation_count,
        timing: Vec::new(),
        fmu_libraries: s.fmus.libraries.clone(),
        fmu_platforms: s
            .fmus
            .platforms
            .iter()
            .map(|p| p.fmi2_dir().to_string())
            .collect(),
        robust: None,
    }
}

/// Designs the reduced D-K controller of order `order` and co-simulates it beside the
/// H∞ one ([`robust::run`]).
fn robust_comparison(s: &Stages<'_>, order: usize) -> anyhow::Result<robust::RobustComparison> {
    let beam = &s.model.beam;
    robust::run(
        &robust::DemoContext {
            config: &s.opts.config,
            out: &s.opts.out,
            hinf: &s.synthesis.design.controller,
            plant_fmu: &s.fmus.plant,
            platforms: &s.fmus.platforms,
            open: &s.runs.open,
            closed: &s.runs.closed,
            wind: &s.wind.pressure,
            step: s.opts.config.simulation.step,
            duration: s.wind.duration,
            tip: format!("w[{}]", beam.n_nodes()),
            actuators: beam.n_actuators(),
        },
        order,
    )
}

/// Writes `report.html` and `demo_summary.json` into `opts.out`.
fn write_report(
    opts: &DemoOptions,
    summary: &DemoSummary,
    figures: Vec<Figure>,
) -> anyhow::Result<()> {
    let out = &opts.out;
    page::report(
        summary,
        &opts.config,
        opts.config_name.as_deref(),
        figures,
        out,
    )
    .write(&out.join("report.html"))?;
    write_atomic(
        &out.join("demo_summary.json"),
        serde_json::to_string_pretty(summary)?.as_bytes(),
    )?;
    Ok(())
}

/// Runs the demo; returns its summary.
pub fn run(opts: &DemoOptions) -> anyhow::Result<DemoSummary> {
    let cfg = &opts.config;
    let out = &opts.out;
    // Every option is checked before any work (the config was validated when loaded).
    if !(opts.ramp.is_finite() && opts.ramp >= 0.0) {
        anyhow::bail!("ramp = {} s must be finite and >= 0", opts.ramp);
    }
    let _out_dir = smartbeam::output::OutputDir::create(out)?;
    let mut st = StageLog::new(opts.quiet);
    // The wind record first: a bad record is refused before any work, and the output
    // directory, still empty, is removed again.
    let wind = st.stage(
        "wind",
        || load_wind(cfg, opts.ramp, opts.duration, out),
        |w| {
            format!(
                "{} samples, mean {:.2} m/s",
                w.speed.len(),
                w.speed.speed.iter().sum::<f64>() / w.speed.len() as f64
            )
        },
    )?;
    let model = st.stage(
        "model",
        || build_model(cfg, out),
        |m| {
            format!(
                "{} elements, f1 = {:.2} Hz",
                cfg.beam.elements,
                m.frequencies_hz.first().copied().unwrap_or(f64::NAN)
            )
        },
    )?;
    let synthesis = st.stage(
        "synthesis",
        || synthesize(cfg, &model.beam, out),
        |s| {
            format!(
                "gamma = {:.4}, order {}",
                s.design.verification.gamma,
                s.design.controller.nstates()
            )
        },
    )?;
    let fmus = st.stage(
        "export",
        || export_fmus(cfg, &synthesis.controller_file, out),
        |_| "SmartBeamPlant.fmu, SmartBeamController.fmu".into(),
    )?;
    let runs = st.stage(
        "co-simulation",
        || cosimulate(&fmus, &wind, cfg.simulation.step, out),
        |r| format!("2 x {} steps", r.open.rows.saturating_sub(1)),
    )?;
    let analysis = st.stage(
        "loop analysis",
        || {
            Ok(smartbeam::analysis::analyze(
                &model.beam,
                &cfg.control,
                &synthesis.design.controller,
            )?)
        },
        |a| {
            format!(
                "{} modes, {} amplification band(s)",
                a.modes.len(),
                a.amplification.len()
            )
        },
    )?;
    let stages = Stages {
        opts,
        model: &model,
        synthesis: &synthesis,
        fmus: &fmus,
        wind: &wind,
        runs: &runs,
        analysis: &analysis,
    };
    let (mut summary, figures) = st.stage(
        "plots and report",
        || {
            let nodes = node_stats(model.beam.n_nodes(), &runs.open, &runs.closed)?;
            let figures = draw_figures(&stages)?;
            Ok((summarize(&stages, nodes), figures))
        },
        |(_, figures)| format!("{} figures", figures.len()),
    )?;
    if let Some(order) = opts.robust_order {
        summary.robust = Some(st.stage(
            "robust controller (D-K) and its co-simulations",
            || robust_comparison(&stages, order),
            |_| format!("order {order}, 4 co-simulations"),
        )?);
    }
    summary.timing = st.timing.clone();
    write_report(opts, &summary, figures)?;
    Ok(summary)
}
