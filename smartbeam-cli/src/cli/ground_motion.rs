//! `smartbeam ground-motion`: writes a synthetic accelerogram (Clough–Penzien /
//! Kanai–Tajimi filtered white noise with an envelope), or a recorded one
//! (PEER `.AT2`, CSV) converted, as `time [s],acceleration [m/s^2]`.

use anyhow::Context;
use smartbeam::ground::{GroundMotion, STANDARD_GRAVITY};

/// Arguments of `smartbeam ground-motion`; options override the config's
/// `[ground_motion]` section.
#[derive(clap::Args, Debug)]
#[command(
    allow_negative_numbers = true,
    mut_arg("record", |a| a.help("A recorded motion (PEER .AT2 or CSV) to convert instead")),
    mut_arg("config", |a| a.help(
        "Config file (TOML). Read: [ground_motion] only. Without it the default \
         [ground_motion] section is used, not the one of a config you edited"
    ))
)]
pub struct Args {
    /// Config file and output CSV.
    #[command(flatten)]
    pub io: super::SignalOutput,
    /// Peak ground acceleration \[g\].
    #[arg(long)]
    pub pga_g: Option<f64>,
    /// Kanai-Tajimi site frequency \[Hz\].
    #[arg(long)]
    pub site_frequency: Option<f64>,
    /// Kanai-Tajimi site damping [-].
    #[arg(long)]
    pub site_damping: Option<f64>,
    /// Duration, sample time, seed and record.
    #[command(flatten)]
    pub sampling: super::Sampling,
}

/// Runs `smartbeam ground-motion`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (all, source) = super::config_with_options(args.io.config.as_deref(), |all| {
        let cfg = &mut all.ground_motion;
        super::set_given([
            (&mut cfg.pga_g, args.pga_g),
            (&mut cfg.site_frequency, args.site_frequency),
            (&mut cfg.site_damping, args.site_damping),
        ]);
        args.sampling.apply(cfg);
    })?;
    if args.io.config.is_none() {
        eprintln!("note: no --config: the default [ground_motion] section with the options given");
    }
    // A record's errors name the record; only the synthetic motion's name the config.
    let motion: GroundMotion = match all.ground_motion.record {
        Some(_) => smartbeam::ground::load(&all.ground_motion)?,
        None => smartbeam::ground::load(&all.ground_motion)
            .with_context(|| format!("config file `{source}`"))?,
    };
    motion.write_csv(&args.io.out)?;
    println!(
        "wrote {} ({} samples, dt {} s, {:.3} s): PGA {:.4} g ({:.4} m/s^2), RMS {:.4} m/s^2, Arias intensity {:.4} m/s",
        args.io.out.display(),
        motion.len(),
        motion.dt,
        motion.duration(),
        motion.pga() / STANDARD_GRAVITY,
        motion.pga(),
        motion.rms(),
        motion.arias_intensity()
    );
    Ok(())
}
