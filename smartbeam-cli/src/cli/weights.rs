//! `smartbeam weights`: Bode magnitudes of the H∞ weights (paper Fig. 15).

use anyhow::Context;
use smartbeam::output::write_atomic;
use std::path::PathBuf;

/// Arguments of `smartbeam weights`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config file (TOML). Read: [beam] (the model the weights are scaled to) and
    /// [control] (the weights and the frequency grid); defaults when omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory (created): weights.csv and weights.json.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `smartbeam weights`: writes `DIR/weights.csv` (freq_hz, |W| per
/// diagonal entry) and `DIR/weights.json` (the same data plus the config).
pub fn run(args: Args) -> anyhow::Result<()> {
    let cfg = smartbeam::config::Config::load(args.config.as_deref())?;
    let source = smartbeam::config::source_name(args.config.as_deref());
    let beam = fmu_plant::Beam::from_config(&cfg.beam)
        .with_context(|| format!("config file `{source}`"))?;
    let bode = smartbeam::design::weights_bode(&cfg.control, &beam)
        .with_context(|| format!("config file `{source}`"))?;
    let out = smartbeam::output::OutputDir::create(&args.out)?;
    let csv = out.join("weights.csv");
    let json = out.join("weights.json");
    let doc = serde_json::json!({
        "description": "Bode magnitudes of the diagonal H-infinity weights (paper Fig. 15)",
        "weights": cfg.control.weights,
        "freq_hz": bode.freq_hz,
        "names": bode.names,
        "magnitude": bode.mag,
    });
    write_atomic(&csv, bode.to_csv().as_bytes())?;
    write_atomic(&json, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    println!(
        "wrote {} and {} ({} weight entries, {} frequencies)",
        csv.display(),
        json.display(),
        bode.names.len(),
        bode.freq_hz.len()
    );
    Ok(())
}
