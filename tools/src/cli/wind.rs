//! `smartbeam wind`: writes a synthetic turbulent wind-speed record (Kaimal
//! spectrum), or a measured record resampled, as `time [s],speed [m/s],pressure [Pa]`.

use crate::config::Config;
use anyhow::Context;
use std::path::PathBuf;

/// Arguments of `smartbeam wind`; options override the config's `[wind]` section.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config file (TOML); defaults when omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output CSV file.
    #[arg(long)]
    pub out: PathBuf,
    /// Mean wind speed U [m/s].
    #[arg(long)]
    pub mean_speed: Option<f64>,
    /// Turbulence intensity sigma/U [-].
    #[arg(long)]
    pub turbulence_intensity: Option<f64>,
    /// Kaimal length scale L_u [m].
    #[arg(long)]
    pub length_scale: Option<f64>,
    /// Duration [s].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Sample time [s].
    #[arg(long)]
    pub sample_time: Option<f64>,
    /// Random seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// A measured record (CSV: time, speed) to resample instead.
    #[arg(long)]
    pub record: Option<PathBuf>,
}

/// Runs `smartbeam wind`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut all = Config::load(args.config.as_deref())?;
    let cfg = &mut all.wind;
    if let Some(v) = args.mean_speed {
        cfg.mean_speed = v;
    }
    if let Some(v) = args.turbulence_intensity {
        cfg.turbulence_intensity = v;
    }
    if let Some(v) = args.length_scale {
        cfg.length_scale = v;
    }
    if let Some(v) = args.duration {
        cfg.duration = v;
    }
    if let Some(v) = args.sample_time {
        cfg.sample_time = v;
    }
    if let Some(v) = args.seed {
        cfg.seed = v;
    }
    if args.record.is_some() {
        cfg.record = args.record;
    }
    let source = crate::config::source_with_options(args.config.as_deref());
    all.validate(&source)?;
    let cfg = &all.wind;
    let series = crate::wind::load(cfg).with_context(|| format!("config file `{source}`"))?;
    series.write_csv(&args.out, cfg)?;
    let n = series.len() as f64;
    let mean = series.speed.iter().sum::<f64>() / n;
    let std = (series.speed.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let p = series.pressure(cfg);
    let pmax = p.iter().cloned().fold(f64::MIN, f64::max);
    println!(
        "wrote {} ({} samples, {:.3} s): mean speed {:.3} m/s, std {:.3} m/s, peak pressure {:.2} Pa",
        args.out.display(),
        series.len(),
        series.duration(),
        mean,
        std,
        pmax
    );
    Ok(())
}
