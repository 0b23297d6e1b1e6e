//! `smartbeam export plant|controller|all|ssp [--config FILE] [--platform P]… --out DIR`:
//! package the FMUs, or both FMUs wired together in an SSP archive.

use anyhow::Context;
use smartbeam::export::Platform;
use std::path::PathBuf;

/// A platform an exported FMU carries a binary for (`--platform`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlatformArg {
    /// 64-bit Linux: binaries/linux64/<id>.so.
    Linux64,
    /// 64-bit Windows: binaries/win64/<id>.dll.
    Win64,
}

impl From<PlatformArg> for Platform {
    fn from(p: PlatformArg) -> Platform {
        match p {
            PlatformArg::Linux64 => Platform::Linux64,
            PlatformArg::Win64 => Platform::Win64,
        }
    }
}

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
    /// A platform whose binary the FMUs carry (repeatable); default: every platform the
    /// product build makes (linux64 and win64). A platform whose library is missing is
    /// an error; `--platform linux64` exports where the Windows libraries were not built.
    #[arg(long = "platform", value_enum)]
    pub platforms: Vec<PlatformArg>,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

impl Args {
    /// The platforms to pack, in archive order, each once.
    fn platforms(&self) -> Vec<Platform> {
        if self.platforms.is_empty() {
            return Platform::ALL.to_vec();
        }
        let mut v: Vec<Platform> = self.platforms.iter().map(|&p| p.into()).collect();
        v.sort();
        v.dedup();
        v
    }
}

/// Runs `smartbeam export`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = smartbeam::config::Config::load(args.config.as_deref())?;
    let platforms = args.platforms();
    match args.what {
        What::Plant => {
            let p = smartbeam::export::export_plant(&config.beam, &platforms, &args.out)
                .context("exporting the plant FMU")?;
            println!("wrote {}", p.display());
            Ok(())
        }
        What::Ssp => {
            let k = args
                .controller
                .as_deref()
                .context("`smartbeam export ssp` needs --controller FILE (a controller.json)")?;
            let p = smartbeam::export::ssp::export_ssp(&config, k, &platforms, &args.out)
                .with_context(|| format!("exporting the SSP with {}", k.display()))?;
            println!("wrote {}", p.display());
            Ok(())
        }
        What::Controller | What::All => {
            let k = args.controller.as_deref().context(
                "`smartbeam export controller|all` needs --controller FILE (a controller.json)",
            )?;
            if args.what == What::All {
                let p = smartbeam::export::export_plant(&config.beam, &platforms, &args.out)
                    .context("exporting the plant FMU")?;
                println!("wrote {}", p.display());
            }
            let p = smartbeam::export::controller::export_controller(k, &platforms, &args.out)
                .with_context(|| format!("exporting the controller FMU from {}", k.display()))?;
            println!("wrote {}", p.display());
            Ok(())
        }
    }
}
