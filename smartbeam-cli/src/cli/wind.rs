//! `smartbeam wind`: writes a synthetic turbulent wind-speed record (Kaimal
//! spectrum), or a measured record resampled, as `time [s],speed [m/s],pressure [Pa]`.

use anyhow::Context;

/// Arguments of `smartbeam wind`; options override the config's `[wind]` section.
#[derive(clap::Args, Debug)]
#[command(
    allow_negative_numbers = true,
    mut_arg("record", |a| a.help("A measured record (CSV: time, speed) to resample instead")),
    mut_arg("config", |a| a.help(
        "Config file (TOML). Read: [wind] only. Without it the default [wind] section is used, \
         not the one of a config you edited"
    ))
)]
pub struct Args {
    /// Config file and output CSV.
    #[command(flatten)]
    pub io: super::SignalOutput,
    /// Mean wind speed U [m/s].
    #[arg(long)]
    pub mean_speed: Option<f64>,
    /// Turbulence intensity sigma/U [-].
    #[arg(long)]
    pub turbulence_intensity: Option<f64>,
    /// Kaimal length scale L_u \[m\].
    #[arg(long)]
    pub length_scale: Option<f64>,
    /// Duration, sample time, seed and record.
    #[command(flatten)]
    pub sampling: super::Sampling,
}

/// Runs `smartbeam wind`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (all, source) = super::config_with_options(args.io.config.as_deref(), |all| {
        let cfg = &mut all.wind;
        super::set_given([
            (&mut cfg.mean_speed, args.mean_speed),
            (&mut cfg.turbulence_intensity, args.turbulence_intensity),
            (&mut cfg.length_scale, args.length_scale),
        ]);
        args.sampling.apply(cfg);
    })?;
    let cfg = &all.wind;
    if args.io.config.is_none() {
        eprintln!("note: no --config: the default [wind] section with the options given");
    }
    // A record's errors name the record; only the synthetic record's name the config.
    let series = match cfg.record {
        Some(_) => smartbeam::wind::load(cfg)?,
        None => smartbeam::wind::load(cfg).with_context(|| format!("config file `{source}`"))?,
    };
    series.write_csv(&args.io.out, cfg)?;
    let n = series.len() as f64;
    let mean = series.speed.iter().sum::<f64>() / n;
    let std = (series.speed.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let p = series.pressure(cfg);
    let pmax = p.iter().cloned().fold(f64::MIN, f64::max);
    println!(
        "wrote {} ({} samples, {:.3} s): mean speed {:.3} m/s, std {:.3} m/s, peak pressure {:.2} Pa",
        args.io.out.display(),
        series.len(),
        series.duration(),
        mean,
        std,
        pmax
    );
    Ok(())
}
