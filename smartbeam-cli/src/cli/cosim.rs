//! `smartbeam cosim`: native co-simulation of the plant FMU and the controller
//! FMU (see [`smartbeam::cosim`] for the loop), writing `DIR/cosim.csv`.

use std::path::PathBuf;

use anyhow::Context;

use smartbeam::cosim::{self, CosimSpec, WindPressure};

/// Arguments of `smartbeam cosim`.
#[derive(clap::Args, Debug)]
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
    /// Communication step h \[s\] (default: `[simulation]` step, 1 ms).
    #[arg(long)]
    pub step: Option<f64>,
    /// Duration T \[s\] (default: `[simulation]` duration, 10 s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Config file: its `[simulation]` section gives the step and duration defaults, its
    /// `[wind]` section the pressure formula and the largest gap in a wind record.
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
    /// Output directory (cosim.csv is written there).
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

/// Runs `smartbeam cosim`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (cfg, source) = super::config_with_options(args.config.as_deref(), |cfg| {
        super::set_given([
            (&mut cfg.simulation.step, args.step),
            (&mut cfg.simulation.duration, args.duration),
        ]);
    })?;
    let sim = &cfg.simulation;
    let mut spec = CosimSpec::new(&args.plant, args.controller.clone());
    spec.step = sim.step;
    spec.duration = sim.duration;
    spec.plant_start = parse_set(&args.plant_set)?;
    spec.controller_start = parse_set(&args.controller_set)?;
    spec.verbose = args.verbose;
    if let Some(w) = &args.wind {
        spec.wind = Some(
            WindPressure::read(w, spec.step, &cfg.wind)
                .with_context(|| format!("config file `{source}`"))?,
        );
    }
    // Removed again if the run fails before cosim.csv is in place.
    let out = smartbeam::output::OutputDir::create(&args.out)?;
    let csv = out.join("cosim.csv");
    let result = cosim::run_to_csv(&spec, &csv)?;
    let steps = result.rows.saturating_sub(1);
    eprintln!(
        "cosim: {steps} steps of {} s in {:.3} s ({:.0} steps/s) -> {}",
        spec.step,
        result.loop_seconds,
        steps as f64 / result.loop_seconds.max(1e-12),
        csv.display()
    );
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
