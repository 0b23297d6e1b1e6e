//! `smartbeam export plant|controller|all|ssp [--config FILE] --out DIR`: package the
//! FMUs, or both FMUs wired together in an SSP archive.

use anyhow::Context;
use std::path::PathBuf;

/// Which FMU(s) to export.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum What {
    /// The beam plant, `SmartBeamPlant.fmu`.
    Plant,
    /// The controller, `SmartBeamController.fmu`.
    Controller,
    /// Both.
    All,
    /// Both, wired together in an SSP 1.0 archive, `SmartBeamSystem.ssp`.
    Ssp,
}

/// Arguments of `smartbeam export`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which FMU to package.
    #[arg(value_enum)]
    pub what: What,
    /// smartbeam TOML config (its `[beam]` section goes into the plant's resources);
    /// defaults if omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The controller file (controller.json) packed into the controller FMU
    /// (`controller`, `all` and `ssp`).
    #[arg(long)]
    pub controller: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `smartbeam export`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = smartbeam::config::Config::load(args.config.as_deref())?;
    match args.what {
        What::Plant => {
            let p = smartbeam::export::export_plant(&config.beam, &args.out)
                .context("exporting the plant FMU")?;
            println!("wrote {}", p.display());
            Ok(())
        }
        What::Ssp => {
            let k = args
                .controller
                .as_deref()
                .context("`smartbeam export ssp` needs --controller FILE (a controller.json)")?;
            let p = smartbeam::export::ssp::export_ssp(&config, k, &args.out)
                .with_context(|| format!("exporting the SSP with {}", k.display()))?;
            println!("wrote {}", p.display());
            Ok(())
        }
        What::Controller | What::All => {
            let k = args.controller.as_deref().context(
                "`smartbeam export controller|all` needs --controller FILE (a controller.json)",
            )?;
            if args.what == What::All {
                let p = smartbeam::export::export_plant(&config.beam, &args.out)
                    .context("exporting the plant FMU")?;
                println!("wrote {}", p.display());
            }
            let p = smartbeam::export::controller::export_controller(k, &args.out)
                .with_context(|| format!("exporting the controller FMU from {}", k.display()))?;
            println!("wrote {}", p.display());
            Ok(())
        }
    }
}
