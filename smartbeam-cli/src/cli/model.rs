//! `smartbeam model [--config FILE] [--out DIR]`: builds the beam model, prints
//! its natural frequencies and writes `DIR/model.json` (format: [`smartbeam::model`]).

use anyhow::Context;
use fmu_plant::Beam;

/// Arguments of `smartbeam model`.
#[derive(clap::Args, Debug)]
#[command(mut_arg("config", |a| a.help(
    "Config file (TOML). Read: [beam] only; defaults when omitted"
)))]
pub struct Args {
    /// Config file and output directory.
    #[command(flatten)]
    pub io: super::ResultsDir,
}

/// Runs `smartbeam model`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = smartbeam::config::Config::load(args.io.config.as_deref())?;
    let source = smartbeam::config::source_name(args.io.config.as_deref());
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
    let text = serde_json::to_string(&smartbeam::model::model_json(&config, &beam))?;
    let out = smartbeam::output::OutputDir::create(&args.io.out)?;
    let path = out.join("model.json");
    smartbeam::output::write_atomic(&path, text.as_bytes())?;
    println!("wrote {}", path.display());
    Ok(())
}
