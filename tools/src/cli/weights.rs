//! `smartbeam weights`: Bode magnitudes of the H∞ weights (paper Fig. 15).

use anyhow::Context;
use std::path::PathBuf;

/// Arguments of `smartbeam weights`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config file (TOML); defaults when omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory (created): weights.csv and weights.json.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `smartbeam weights`: writes `DIR/weights.csv` (freq_hz, |W| per
/// diagonal entry) and `DIR/weights.json` (the same data plus the config).
pub fn run(args: Args) -> anyhow::Result<()> {
    let cfg = crate::config::Config::load(args.config.as_deref())?;
    let bode = crate::design::weights_bode(&cfg)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating `{}`", args.out.display()))?;
    let csv = args.out.join("weights.csv");
    std::fs::write(&csv, bode.to_csv()).with_context(|| format!("writing `{}`", csv.display()))?;
    let json = args.out.join("weights.json");
    let doc = serde_json::json!({
        "description": "Bode magnitudes of the diagonal H-infinity weights (paper Fig. 15)",
        "weights": cfg.control.weights,
        "freq_hz": bode.freq_hz,
        "names": bode.names,
        "magnitude": bode.mag,
    });
    std::fs::write(&json, serde_json::to_string_pretty(&doc)?)
        .with_context(|| format!("writing `{}`", json.display()))?;
    println!(
        "wrote {} and {} ({} weight entries, {} frequencies)",
        csv.display(),
        json.display(),
        bode.names.len(),
        bode.freq_hz.len()
    );
    Ok(())
}
