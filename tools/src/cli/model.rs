//! `smartbeam model [--config FILE] [--out DIR]`: builds the beam model, prints
//! its natural frequencies and writes `DIR/model.json`.
//!
//! # `model.json` (public format, version 1)
//! All matrices are row-major nested arrays in SI units; x = [q; q̇] with
//! q = [w₁, ψ₁, …, wₙ, ψₙ] on the free nodes (the clamped node 0 removed).
//!
//! | key | what |
//! |---|---|
//! | `format`, `version` | `"smartbeam-model"`, `1` |
//! | `M`, `K`, `D` | mass, stiffness, damping on q (2n × 2n) |
//! | `A`, `B`, `G`, `C`, `J` | Eq. 15–18/30: state matrix (4n × 4n), actuators per volt (4n × n_a), generalized nodal forces (4n × 2n), deflections (n × 4n), regulated outputs (n × 4n) |
//! | `B_wind`, `B_base` | input columns of the wind pressure [Pa] and the base acceleration [m/s²] (4n × 1) |
//! | `frequencies_hz` | undamped natural frequencies, ascending |
//! | `node_x` | free-node positions x₁…xₙ [m] |
//! | `plant` | the plant FMU's system `{A, B, C, D, inputs, outputs}` (see `fmu_plant::Beam::plant_system`) |
//! | `config` | the complete configuration that produced the file |
//!
//! The file is written atomically (temporary file + rename), so a failed run
//! never leaves a half-written `model.json`.

use anyhow::Context;
use fmu_plant::Beam;
use lti::matrix_io::to_rows;
use serde_json::json;
use std::path::{Path, PathBuf};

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

/// Builds the `model.json` document for a configuration's beam.
pub fn model_json(config: &crate::config::Config, beam: &Beam) -> serde_json::Value {
    let ss = beam.state_space();
    let plant = beam.plant_system();
    json!({
        "format": "smartbeam-model",
        "version": 1,
        "M": to_rows(&beam.mass()),
        "K": to_rows(&beam.stiffness()),
        "D": to_rows(&beam.damping()),
        "A": to_rows(&ss.a),
        "B": to_rows(&ss.b),
        "G": to_rows(&ss.g),
        "C": to_rows(&ss.c),
        "J": to_rows(&ss.j),
        "B_wind": to_rows(&ss.b_wind),
        "B_base": to_rows(&ss.b_base),
        "frequencies_hz": beam.modes().frequencies_hz,
        "node_x": beam.node_positions(),
        "plant": {
            "A": to_rows(&plant.a),
            "B": to_rows(&plant.b),
            "C": to_rows(&plant.c),
            "D": to_rows(&plant.d),
            "inputs": beam.plant_input_names(),
            "outputs": beam.plant_output_names(),
        },
        "config": config,
    })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// directory, then a rename over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes)
        .with_context(|| format!("cannot write `{}`", tmp.display()))
        .and_then(|_| {
            std::fs::rename(&tmp, path)
                .with_context(|| format!("cannot move `{}` to `{}`", tmp.display(), path.display()))
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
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
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output directory `{}`", args.out.display()))?;
    let path = args.out.join("model.json");
    let text = serde_json::to_string(&model_json(&config, &beam))?;
    write_atomic(&path, text.as_bytes())?;
    println!("wrote {}", path.display());
    Ok(())
}
