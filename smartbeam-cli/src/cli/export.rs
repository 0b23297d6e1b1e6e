//! `smartbeam export plant|controller|all|ssp [--config FILE] [--controller FILE]
//! [--fmi 2|3] [--platform P]… --out DIR`: package the FMUs as FMI 2.0 or FMI 3.0, or
//! both FMI 2.0 FMUs wired together in an SSP archive; the plant beside a controller is
//! the beam it was designed for.

use anyhow::Context;
use clap::ValueEnum;
use fmu_plant::config::BeamConfig;
use smartbeam::config::Config;
use smartbeam::export::controller::{self, BeamOrigin};
use smartbeam::export::{FmiVersion, Platform};
use std::path::{Path, PathBuf};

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

/// The FMI version of the exported FMUs (`--fmi`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiArg {
    /// FMI 2.0: Co-Simulation (and Model Exchange for the plant), binaries/linux64, win64.
    #[value(name = "2")]
    Fmi2,
    /// FMI 3.0: Co-Simulation (and Model Exchange for the plant) with array variables,
    /// binaries/x86_64-linux, x86_64-windows.
    #[value(name = "3")]
    Fmi3,
}

impl From<FmiArg> for FmiVersion {
    fn from(v: FmiArg) -> FmiVersion {
        match v {
            FmiArg::Fmi2 => FmiVersion::Fmi2,
            FmiArg::Fmi3 => FmiVersion::Fmi3,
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
    /// smartbeam TOML config. Read: `[beam]` (the plant packed; with --controller it
    /// must be the beam the controller was designed for) and, for `ssp`,
    /// `[simulation] duration` (the system's default experiment). Default with
    /// --controller: the beam the controller embeds; else the default config.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The controller file (controller.json) packed into the controller FMU
    /// (`controller`, `all`, `ssp`); for `plant`, the plant exported is the beam it was
    /// designed for.
    #[arg(long)]
    pub controller: Option<PathBuf>,
    /// Export a --config beam that is not the one the controller was designed for.
    #[arg(long)]
    pub allow_mismatch: bool,
    /// The FMI version of the FMUs: 2 (FMI 2.0) or 3 (FMI 3.0, array variables). Both
    /// offer Co-Simulation, the plant also Model Exchange. `ssp` packs FMI 2.0 FMUs only.
    #[arg(long = "fmi", value_enum, default_value = "2")]
    pub fmi: FmiArg,
    /// A platform whose binary the FMUs carry (repeatable); default: every platform the
    /// product build makes (linux64 and win64; in an FMI 3.0 FMU binaries/x86_64-linux
    /// and x86_64-windows). A platform whose library is missing is an error;
    /// `--platform linux64` exports where the Windows libraries were not built.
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

/// The controller file of `--controller` and the beam to export beside it
/// ([`controller::beam_for_controller`]), with a note on stderr where the beam is not
/// the one the user named.
fn controller_and_beam(
    args: &Args,
    config: &Config,
) -> anyhow::Result<Option<(fmu_controller::ControllerFile, BeamConfig)>> {
    let Some(path) = args.controller.as_deref() else {
        return Ok(None);
    };
    let k = fmu_controller::ControllerFile::load(path)?;
    let shown = path.display().to_string();
    let given = args.config.as_deref().map(|c| c.display().to_string());
    let (beam, origin) = controller::beam_for_controller(
        &k,
        &shown,
        given.as_deref().map(|name| (&config.beam, name)),
        args.allow_mismatch,
    )?;
    match origin {
        BeamOrigin::Controller => {
            eprintln!("note: the plant is the beam {shown} was designed for (embedded in it)")
        }
        BeamOrigin::Mismatch => eprintln!(
            "warning: --allow-mismatch: the plant ({}) is not the beam {shown} was designed \
             for ({})",
            controller::beam_hash(&beam),
            k.provenance().plant_config_hash
        ),
        BeamOrigin::Unbound => eprintln!(
            "note: {shown} names no plant (empty plant_config_hash): exporting the beam {} \
             ({}) beside it unchecked",
            controller::beam_hash(&beam),
            if args.config.is_some() {
                "of --config"
            } else {
                "the default"
            }
        ),
        BeamOrigin::Config | BeamOrigin::Default => {}
    }
    Ok(Some((k, beam)))
}

/// Runs `smartbeam export`. Every input is read and checked before anything is written.
pub fn run(args: Args) -> anyhow::Result<()> {
    let version = FmiVersion::from(args.fmi);
    if args.what == What::Ssp && version != FmiVersion::Fmi2 {
        anyhow::bail!(
            "`smartbeam export ssp` packs FMI 2.0 FMUs only: drop `--fmi 3`, or export the \
             FMI 3.0 FMUs with `smartbeam export all --fmi 3`"
        );
    }
    let mut config = Config::load(args.config.as_deref())?;
    let platforms = args.platforms();
    let bound = controller_and_beam(&args, &config)?;
    if args.allow_mismatch && bound.is_none() {
        anyhow::bail!("--allow-mismatch needs --controller FILE (a controller.json)");
    }
    let Some((k, beam)) = bound else {
        if args.what == What::Plant {
            let p = smartbeam::export::export_plant_version(
                &config.beam,
                version,
                &platforms,
                &args.out,
            )
            .context("exporting the plant FMU")?;
            println!("wrote {}", p.display());
            return Ok(());
        }
        anyhow::bail!(
            "`smartbeam export {}` needs --controller FILE (a controller.json)",
            args.what
                .to_possible_value()
                .map(|v| v.get_name().to_string())
                .unwrap_or_default()
        );
    };
    let k_path = args.controller.as_deref().unwrap_or(Path::new(""));
    let wrote = match args.what {
        What::Plant => {
            vec![
                smartbeam::export::export_plant_version(&beam, version, &platforms, &args.out)
                    .context("exporting the plant FMU")?,
            ]
        }
        What::Controller => {
            vec![
                controller::export_controller_file_version(&k, version, &platforms, &args.out)
                    .with_context(|| {
                        format!("exporting the controller FMU from {}", k_path.display())
                    })?,
            ]
        }
        What::All => {
            let (p, c) = controller::export_pair(&beam, &k, version, &platforms, &args.out)
                .with_context(|| format!("exporting the FMUs of {}", k_path.display()))?;
            vec![p, c]
        }
        What::Ssp => {
            config.beam = beam;
            vec![
                smartbeam::export::ssp::export_ssp(&config, k_path, &platforms, &args.out)
                    .with_context(|| format!("exporting the SSP with {}", k_path.display()))?,
            ]
        }
    };
    for p in wrote {
        println!("wrote {}", p.display());
    }
    Ok(())
}
