//! `smartbeam synth`: build the beam model and the weighted generalized plant,
//! synthesize the H∞ controller, verify it, and write the results.

use anyhow::Context;
use sha2::Digest;
use std::path::{Path, PathBuf};

/// Arguments of `smartbeam synth`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config file (TOML). Read: [beam] (the plant, embedded in controller.json),
    /// [control] (the design) and [simulation] step (the controller FMU's sampling);
    /// defaults when omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Synthesize for this generalized plant (plant_generalized.json) instead
    /// of building one from the config (no Fig. 16 data then).
    #[arg(long)]
    pub plant: Option<PathBuf>,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    /// Only build and write plant_generalized.json (for external tools).
    #[arg(long, conflicts_with = "plant")]
    pub plant_only: bool,
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    Ok(smartbeam::output::write_atomic(path, text.as_bytes())?)
}

/// Runs `smartbeam synth`: writes `plant_generalized.json`, `controller.json`,
/// `synth_summary.json`, `fig14_sigma_weighted.csv` and (config mode)
/// `fig16_sigma.csv` into `--out`, and prints a summary.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cfg = smartbeam::config::Config::load(args.config.as_deref())?;
    let in_config = || {
        format!(
            "config file `{}`",
            smartbeam::config::source_name(args.config.as_deref())
        )
    };
    let grid = cfg.control.freq_grid_hz();
    if args.plant_only {
        let beam = fmu_plant::Beam::from_config(&cfg.beam).with_context(in_config)?;
        let (_, _, p) =
            smartbeam::design::generalized_plant(&cfg.control, &beam).with_context(in_config)?;
        let _out_dir = smartbeam::output::OutputDir::create(&args.out)?;
        let path = args.out.join("plant_generalized.json");
        write(&path, &serde_json::to_string(&p.to_file())?)?;
        println!(
            "wrote {} ({} states, blocks {:?})",
            path.display(),
            p.nstates(),
            p.blocks
        );
        return Ok(());
    }
    let (design, plant_hash, source) = match &args.plant {
        Some(pf) => {
            let text = std::fs::read_to_string(pf)
                .with_context(|| format!("reading `{}`", pf.display()))?;
            let p =
                smartbeam::design::GeneralizedPlant::from_json(&text, &pf.display().to_string())?;
            let hash = format!("sha256:{:x}", sha2::Sha256::digest(text.as_bytes()));
            let d = smartbeam::design::synthesize_plant(&p, cfg.control.gamma_tol, &grid)?;
            (d, hash, format!("plant file {}", pf.display()))
        }
        None => {
            let beam = fmu_plant::Beam::from_config(&cfg.beam).with_context(in_config)?;
            let d = smartbeam::design::synthesize(&cfg.control, &beam).with_context(in_config)?;
            (
                d,
                format!("sha256:{}", cfg.beam.config_hash()),
                "config".to_string(),
            )
        }
    };
    let v = &design.verification;
    let _out_dir = smartbeam::output::OutputDir::create(&args.out)?;
    write(
        &args.out.join("plant_generalized.json"),
        &serde_json::to_string(&design.plant.to_file())?,
    )?;
    let files = super::write_design_files(
        &design,
        &cfg,
        &plant_hash,
        &grid,
        &args.out,
        args.plant.is_none().then_some(&cfg.beam),
    )?;
    let summary = SynthSummary {
        source,
        plant_states: design.plant.nstates(),
        plant_blocks: design.plant.blocks,
        controller_order: design.controller.nstates(),
        verification: v.clone(),
        fig16_peaks: files.disturbance_sigma.as_ref().map(Fig16Peaks::of),
    };
    // sorted keys, through serde_json::Value
    write(
        &args.out.join("synth_summary.json"),
        &serde_json::to_string_pretty(&serde_json::to_value(&summary)?)?,
    )?;
    print_summary(&summary, design.model.as_ref());
    println!("  wrote {}", args.out.display());
    Ok(())
}

/// `synth_summary.json`.
#[derive(serde::Serialize)]
struct SynthSummary {
    /// `config` or `plant file <path>`.
    source: String,
    plant_states: usize,
    plant_blocks: smartbeam::design::generalized::StateBlocks,
    controller_order: usize,
    verification: smartbeam::design::Verification,
    /// The peaks of the Fig. 16 maps (`null` without a beam model).
    fig16_peaks: Option<Fig16Peaks>,
}

/// The largest σ̄ of each Fig. 16 map.
#[derive(serde::Serialize)]
struct Fig16Peaks {
    d_to_e_open: f64,
    d_to_e_closed: f64,
    n_to_e_closed: f64,
    d_to_u_closed: f64,
}

impl Fig16Peaks {
    fn of(f: &smartbeam::design::DisturbanceSigma) -> Self {
        let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
        Fig16Peaks {
            d_to_e_open: max(&f.d_to_e_open),
            d_to_e_closed: max(&f.d_to_e_closed),
            n_to_e_closed: max(&f.n_to_e_closed),
            d_to_u_closed: max(&f.d_to_u_closed),
        }
    }
}

/// The terminal summary of a synthesis; `model` is the beam realization it was
/// designed on (`None` for a plant file).
fn print_summary(s: &SynthSummary, model: Option<&smartbeam::design::BeamRealization>) {
    let v = &s.verification;
    println!("H-infinity synthesis ({})", s.source);
    println!("  generalized plant states  {}", s.plant_states);
    println!("  gamma                     {:.6}", v.gamma);
    println!(
        "  verified ||F_l(P,K)||_inf {:.6} (upper bound {:.6}, peak at {:.3} Hz)",
        v.closed_loop_norm, v.closed_loop_norm_upper, v.peak_frequency_hz
    );
    println!("  controller order          {}", s.controller_order);
    println!(
        "  closed-loop min damping   {:.4e} (max Re pole {:.4e})",
        v.min_damping, v.max_real_pole
    );
    println!(
        "  Riccati residuals X, Y    {:.3e}, {:.3e}",
        v.riccati_residual_x, v.riccati_residual_y
    );
    match (&v.full_plant, model) {
        (Some(f), _) => {
            println!(
                "  design model              {} of {} modes (+ static flexibility of the rest)",
                f.modes_kept, f.modes_total
            );
            println!(
                "  on the full model         ||F_l||_inf {:.6} (upper {:.6}, peak at {:.3} Hz), \
                 max Re pole {:.4e}",
                f.closed_loop_norm, f.closed_loop_norm_upper, f.peak_frequency_hz, f.max_real_pole
            );
            println!(
                "  spillover margin          {:.4e} at {:.3} Hz (> 1: the left-out modes cannot \
                 destabilize the loop)",
                f.spillover_margin, f.spillover_frequency_hz
            );
        }
        (None, Some(m)) => println!(
            "  design model              every mode of the FE model ({})",
            m.modes_total
        ),
        (None, None) => {}
    }
    println!("  synthesis time            {:.3} s", v.synthesis_time_s);
    if let Some(p) = &s.fig16_peaks {
        println!(
            "  peak sigma d->e open/closed {:.4e} / {:.4e}",
            p.d_to_e_open, p.d_to_e_closed
        );
    }
}
