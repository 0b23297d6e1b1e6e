//! `smartbeam cosim`: native co-simulation of the plant FMU and the controller
//! FMU (see [`smartbeam::cosim`] for the loop), writing `DIR/cosim.csv` and the run's
//! summary, `DIR/cosim_summary.json`.

use std::path::PathBuf;

use anyhow::Context;

use smartbeam::cosim::summary::RunSummary;
use smartbeam::cosim::{self, CosimSpec, WindPressure};

/// Arguments of `smartbeam cosim`.
#[derive(clap::Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The plant FMU (SmartBeamPlant.fmu).
    #[arg(long)]
    pub plant: PathBuf,
    /// The controller FMU (SmartBeamController.fmu); omit for the uncontrolled beam (u = 0).
    #[arg(long)]
    pub controller: Option<PathBuf>,
    /// Wind-speed record: a CSV of time and speed in any layout the wind record reader
    /// accepts (e.g. `smartbeam wind`'s output), linearly interpolated at the
    /// communication points and turned into pressure with the config's `[wind]`
    /// air_density and pressure_coefficient; omit for no wind.
    #[arg(long)]
    pub wind: Option<PathBuf>,
    /// Fade the wind pressure in over this many seconds, ½(1 − cos(π t / T_r)), so its
    /// onset is no step (the demo fades in over 1 s); 0 = no fade-in.
    #[arg(long, default_value_t = 0.0)]
    pub ramp: f64,
    /// Ground-motion record driving the plant's base acceleration `a_base`: a PEER
    /// `.AT2` file or a CSV of time and acceleration (e.g. `smartbeam ground-motion`'s
    /// output), linearly interpolated at the communication points; omit for a fixed base.
    #[arg(long)]
    pub ground_motion: Option<PathBuf>,
    /// Hold the last value of a wind or ground-motion record that ends before the
    /// duration (without it such a record is refused).
    #[arg(long)]
    pub hold_last: bool,
    /// Communication step h \[s\] (default: `[simulation]` step, 1 ms).
    #[arg(long)]
    pub step: Option<f64>,
    /// Duration T \[s\] (default: `[simulation]` duration, 10 s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Config file. Read: `[simulation]` (the step and duration defaults) and `[wind]`
    /// (air_density and pressure_coefficient of the pressure formula, max_gap of a wind
    /// record); no other section.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Set a Real start value / parameter of the plant before initialization: NAME=VALUE.
    #[arg(long = "plant-set", value_name = "NAME=VALUE")]
    pub plant_set: Vec<String>,
    /// Set a Real start value / parameter of the controller (e.g. u_max=100): NAME=VALUE.
    #[arg(long = "controller-set", value_name = "NAME=VALUE")]
    pub controller_set: Vec<String>,
    /// Echo every FMU log message to stderr.
    #[arg(long)]
    pub verbose: bool,
    /// Also time (best of three) the loop, the loop without doStep (the get/set
    /// exchange) and bare fmi2DoStep calls of each FMU, and print them as one JSON line
    /// on stdout (steps/s, seconds per step, ratios).
    #[arg(long)]
    pub bench: bool,
    /// Output directory (cosim.csv and cosim_summary.json are written there).
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_set(items: &[String]) -> anyhow::Result<Vec<(String, f64)>> {
    items
        .iter()
        .map(|s| {
            let (name, value) = s
                .split_once('=')
                .with_context(|| format!("`{s}`: expected NAME=VALUE"))?;
            let v: f64 = value
                .trim()
                .parse()
                .with_context(|| format!("`{s}`: `{value}` is not a number"))?;
            Ok((name.trim().to_string(), v))
        })
        .collect()
}

/// The co-simulation `args` ask for, with the step and duration of `cfg`, its records
/// read and checked against the duration (every check before an FMU is opened).
fn spec(args: &Args, cfg: &smartbeam::config::Config) -> anyhow::Result<CosimSpec> {
    let sim = &cfg.simulation;
    if sim.duration <= 0.0 {
        anyhow::bail!(
            "duration = {} s: the co-simulation needs a duration > 0",
            sim.duration
        );
    }
    if !(args.ramp.is_finite() && args.ramp >= 0.0) {
        anyhow::bail!("--ramp {} must be finite and >= 0", args.ramp);
    }
    let mut spec = CosimSpec::new(&args.plant, args.controller.clone());
    spec.step = sim.step;
    spec.duration = sim.duration;
    spec.plant_start = parse_set(&args.plant_set)?;
    spec.controller_start = parse_set(&args.controller_set)?;
    spec.verbose = args.verbose;
    if let Some(w) = &args.wind {
        let mut p = WindPressure::read(w, spec.step, &cfg.wind)
            .with_context(|| format!("--wind `{}`", w.display()))?;
        p.fade_in(args.ramp);
        spec.wind = Some(p);
    }
    if let Some(g) = &args.ground_motion {
        spec.ground = Some(
            cosim::read_base_acceleration(g, spec.step)
                .with_context(|| format!("--ground-motion `{}`", g.display()))?,
        );
    }
    if !args.hold_last {
        spec.check_records_cover()?;
    }
    spec.n_steps()?;
    Ok(spec)
}

/// The actuator voltage limit of the summary's saturation figures: `--controller-set
/// u_max=…`, else the controller FMU's start value, else none.
fn voltage_limit(spec: &CosimSpec, controller: Option<&cosim::Fmu>) -> f64 {
    spec.controller_start
        .iter()
        .find(|(k, _)| k == "u_max")
        .map(|(_, v)| *v)
        .or_else(|| controller.and_then(|c| cosim::real_start(c, "u_max")))
        .unwrap_or(f64::INFINITY)
}

/// Says on stderr when the controller FMU is stepped at another step than the one it
/// was sampled for (its DefaultExperiment).
fn note_step_mismatch(controller: Option<&cosim::Fmu>, step: f64) {
    if let Some(designed) = controller.and_then(|c| c.md().default_experiment.as_ref()?.step_size) {
        if (designed - step).abs() > 1e-9 * designed.abs() {
            eprintln!(
                "note: the controller was sampled for a step of {designed} s (its \
                 DefaultExperiment); this run steps it at {step} s, so it is another \
                 discrete controller"
            );
        }
    }
}

/// Writes `cosim_summary.json` at `path`: the run's summary with its steps, step,
/// duration and loop time.
fn write_summary(
    path: &std::path::Path,
    summary: &RunSummary,
    spec: &CosimSpec,
    steps: usize,
    loop_seconds: f64,
) -> anyhow::Result<()> {
    let mut doc = serde_json::to_value(summary)?;
    doc["steps"] = serde_json::json!(steps);
    doc["step"] = serde_json::json!(spec.step);
    doc["duration"] = serde_json::json!(spec.duration);
    doc["loop_seconds"] = serde_json::json!(loop_seconds);
    smartbeam::output::write_atomic(
        path,
        (serde_json::to_string_pretty(&doc)? + "\n").as_bytes(),
    )?;
    Ok(())
}

/// The summary's numbers as one line, in mm, V, s and N.
fn summary_line(summary: &RunSummary) -> String {
    format!(
        "tip peak {:.4} mm, tip RMS {:.4} mm, peak voltage {:.2} V, saturated {:.3} s \
         (saturation_count {}), base shear peak {:.4} N (RMS {:.4} N), \
         base moment peak {:.4} N m (RMS {:.4} N m)",
        summary.tip_peak * 1e3,
        summary.tip_rms * 1e3,
        summary.peak_voltage,
        summary.saturation_time,
        summary.saturation_count,
        summary.base_shear_peak,
        summary.base_shear_rms,
        summary.base_moment_peak,
        summary.base_moment_rms
    )
}

/// Runs `smartbeam cosim`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (cfg, _) = super::config_with_options(args.config.as_deref(), |cfg| {
        super::set_given([
            (&mut cfg.simulation.step, args.step),
            (&mut cfg.simulation.duration, args.duration),
        ]);
    })?;
    let spec = spec(&args, &cfg)?;
    let plant = cosim::open_fmu(&args.plant)?;
    let controller = args.controller.as_ref().map(cosim::open_fmu).transpose()?;
    let u_max = voltage_limit(&spec, controller.as_ref());
    note_step_mismatch(controller.as_ref(), spec.step);
    // Removed again if the run fails before cosim.csv is in place.
    let out = smartbeam::output::OutputDir::create(&args.out)?;
    let csv = out.join("cosim.csv");
    let (result, summary) =
        cosim::run_opened_to_csv(&plant, controller.as_ref(), &spec, &csv, u_max)?;
    let steps = result.rows.saturating_sub(1);
    let json = out.join("cosim_summary.json");
    write_summary(&json, &summary, &spec, steps, result.loop_seconds)?;
    eprintln!(
        "cosim: {steps} steps of {} s in {:.3} s ({:.0} steps/s) -> {}, {}",
        spec.step,
        result.loop_seconds,
        steps as f64 / result.loop_seconds.max(1e-12),
        csv.display(),
        json.display()
    );
    println!("{}", summary_line(&summary));
    if args.bench {
        bench(&spec, result.loop_seconds, steps)?;
    }
    Ok(())
}

/// `--bench`: the best of three timings of the whole loop, of the loop without doStep
/// (the exchange), and of each FMU's bare doStep, as one JSON line on stdout.
fn bench(spec: &CosimSpec, first_loop_seconds: f64, steps: usize) -> anyhow::Result<()> {
    const REPEAT: usize = 3;
    let n = steps.max(1);
    let best = |f: &mut dyn FnMut() -> anyhow::Result<f64>| -> anyhow::Result<f64> {
        let mut b = f64::INFINITY;
        for _ in 0..REPEAT {
            b = b.min(f()?);
        }
        Ok(b)
    };
    let mut loop_s = first_loop_seconds / n as f64;
    for _ in 1..REPEAT {
        loop_s = loop_s.min(cosim::run(spec)?.loop_seconds / n as f64);
    }
    let exchange = best(&mut || Ok(cosim::exchange_only_seconds(spec)?))?;
    let plant = best(&mut || Ok(cosim::bare_do_step_seconds(&spec.plant, spec.step, n)?))?;
    let ctrl = match &spec.controller {
        Some(c) => best(&mut || Ok(cosim::bare_do_step_seconds(c, spec.step, n)?))?,
        None => 0.0,
    };
    let report = serde_json::json!({
        "steps": steps,
        "loop_seconds_per_step": loop_s,
        "steps_per_second": 1.0 / loop_s.max(1e-15),
        "plant_do_step_seconds": plant,
        "controller_do_step_seconds": ctrl,
        "exchange_seconds_per_step": exchange,
        // Loop time over the FMUs' own doStep cost alone, and over doStep + exchange.
        "do_step_ratio": loop_s / (plant + ctrl).max(1e-15),
        "overhead_ratio": loop_s / (plant + ctrl + exchange).max(1e-15),
    });
    println!("{report}");
    Ok(())
}
