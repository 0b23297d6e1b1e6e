//! `smartbeam model [--config FILE] [--out DIR]`: builds the beam model, prints
//! its natural frequencies and writes `DIR/model.json` (format: [`crate::model`]).

use anyhow::Context;
use fmu_plant::Beam;
use std::path::PathBuf;

/// Arguments of `smartbeam model`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Configuration file (TOML); the defaults when omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

/// Runs `smartbeam model`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = crate::config::Config::load(args.config.as_deref())?;
    let source = args
        .config
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "<defaults>".into());
    let beam =
        Beam::from_config(&config.beam).with_context(|| format!("config file `{source}`"))?;
    let f = &beam.modes().frequencies_hz;
    println!(
        "smart beam: {} elements, {} actuator/sensor pairs, {} states",
        beam.n_nodes(),
        beam.n_actuators(),
        beam.n_states()
    );
    println!("natural frequencies [Hz]:");
    for (i, fi) in f.iter().enumerate() {
        println!("  mode {:>2}: {fi:12.4}", i + 1);
    }
    let text = serde_json::to_string(&crate::model::model_json(&config, &beam))?;
    let out = crate::output::OutputDir::create(&args.out)?;
    let path = out.join("model.json");
    crate::output::write_atomic(&path, text.as_bytes())?;
    println!("wrote {}", path.display());
    Ok(())
}
