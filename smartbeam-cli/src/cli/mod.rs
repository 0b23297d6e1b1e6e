//! One module per `smartbeam` subcommand: an `Args` struct (clap) and a `run()`.
//!
//! The doc comments of the `Args` fields are the `--help` text clap prints, written
//! for a terminal: there `[beam]` names a config section and `<id>` a placeholder,
//! not an intra-doc link or an HTML tag.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

pub mod config;
pub mod cosim;
pub mod demo;
pub mod export;
pub mod ground_motion;
pub mod model;
pub mod robust;
pub mod synth;
pub mod weights;
pub mod wind;

use smartbeam::config::{source_with_options, Config};
use std::path::{Path, PathBuf};

/// The options every signal generator (`wind`, `ground-motion`) starts with.
#[derive(clap::Args, Debug)]
pub struct SignalOutput {
    /// Config file (TOML); defaults when omitted (each command names the section it
    /// reads, `mut_arg`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output CSV file.
    #[arg(long)]
    pub out: PathBuf,
}

/// The options of the commands that write a directory of results (`model`, `demo`).
#[derive(clap::Args, Debug)]
pub struct ResultsDir {
    /// Config file (TOML); defaults when omitted (each command names the sections it
    /// reads, `mut_arg`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

/// The options every signal generator ends with: the synthetic record's length, step
/// and seed, or a recorded signal instead; they override its config section's
/// `duration`, `sample_time`, `seed` and `record`. Each command words `--record`'s help
/// for its own formats (`mut_arg`).
#[derive(clap::Args, Debug)]
pub struct Sampling {
    /// Duration \[s\].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Sample time \[s\].
    #[arg(long)]
    pub sample_time: Option<f64>,
    /// Random seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// A recorded signal to use instead of the synthetic one.
    #[arg(long)]
    pub record: Option<PathBuf>,
}

impl Sampling {
    /// Puts the given options into the section's `duration`, `sample_time`, `seed` and
    /// `record`.
    pub fn apply(self, section: &mut impl SignalSection) {
        let (duration, sample_time, seed, record) = section.sampling_mut();
        set_given([(duration, self.duration), (sample_time, self.sample_time)]);
        set_given([(seed, self.seed)]);
        if self.record.is_some() {
            *record = self.record;
        }
    }
}

/// A config section with the settings [`Sampling`] overrides, under the same names.
pub trait SignalSection {
    /// Its `(duration, sample_time, seed, record)`.
    fn sampling_mut(&mut self) -> (&mut f64, &mut f64, &mut u64, &mut Option<PathBuf>);
}

/// Implements [`SignalSection`] for sections whose fields carry its names.
macro_rules! signal_sections {
    ($($section:ty),*) => {$(
        impl SignalSection for $section {
            fn sampling_mut(&mut self) -> (&mut f64, &mut f64, &mut u64, &mut Option<PathBuf>) {
                (&mut self.duration, &mut self.sample_time, &mut self.seed, &mut self.record)
            }
        }
    )*};
}
signal_sections!(
    smartbeam::wind::WindConfig,
    smartbeam::ground::GroundMotionConfig
);

/// Overwrites each field whose command-line option was given (`Some`).
pub fn set_given<'a, T: 'a>(overrides: impl IntoIterator<Item = (&'a mut T, Option<T>)>) {
    for (field, value) in overrides {
        if let Some(v) = value {
            *field = v;
        }
    }
}

/// Loads the config file `path` (defaults when `None`), lets `apply` put the
/// command-line options into it and validates the result. Returns the config
/// and the name errors give it ([`source_with_options`]).
pub fn config_with_options(
    path: Option<&Path>,
    apply: impl FnOnce(&mut Config),
) -> anyhow::Result<(Config, String)> {
    let mut config = Config::load(path)?;
    apply(&mut config);
    let source = source_with_options(path);
    config.validate(&source)?;
    Ok((config, source))
}

/// What [`write_design_files`] wrote besides the controller file.
pub struct DesignFiles {
    /// The controller, as written to `controller.json`.
    pub controller: fmu_controller::ControllerFile,
    /// σ̄ of the weighted closed loop (`fig14_sigma_weighted.csv`).
    pub weighted_loop_sigma: smartbeam::design::WeightedLoopSigma,
    /// σ̄ of the disturbance maps (`fig16_sigma.csv`; `None` without a beam model).
    pub disturbance_sigma: Option<smartbeam::design::DisturbanceSigma>,
}

/// Writes a synthesis' `controller.json`, `fig14_sigma_weighted.csv` and (with a beam
/// model) `fig16_sigma.csv` into `out`, on the frequency grid `grid_hz`: what `synth`
/// and `demo` both write. With `beam`, the controller file carries the beam it was
/// designed for ([`smartbeam::export::controller::bind_to_beam`]).
pub fn write_design_files(
    design: &smartbeam::design::Design,
    cfg: &Config,
    plant_hash: &str,
    grid_hz: &[f64],
    out: &std::path::Path,
    beam: Option<&fmu_plant::config::BeamConfig>,
) -> anyhow::Result<DesignFiles> {
    use smartbeam::output::write_atomic;
    let mut controller =
        design.controller_file(cfg.control.u_max, plant_hash, cfg.simulation.step)?;
    if let Some(beam) = beam {
        smartbeam::export::controller::bind_to_beam(&mut controller, beam);
    }
    smartbeam::export::controller::save_controller_file(&controller, &out.join("controller.json"))?;
    let weighted_loop_sigma = design.weighted_loop_sigma(grid_hz);
    write_atomic(
        &out.join("fig14_sigma_weighted.csv"),
        weighted_loop_sigma.to_csv().as_bytes(),
    )?;
    let disturbance_sigma = design.disturbance_sigma(grid_hz).transpose()?;
    if let Some(f) = &disturbance_sigma {
        write_atomic(&out.join("fig16_sigma.csv"), f.to_csv().as_bytes())?;
    }
    Ok(DesignFiles {
        controller,
        weighted_loop_sigma,
        disturbance_sigma,
    })
}

/// A command stopped by Ctrl-C after saying what it kept: `main` exits with status 130
/// and prints nothing more.
#[derive(Debug, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;

/// The message of an error and its causes, `outer: cause: …`, leaving out a cause
/// whose text the message already ends with (error types that print their source
/// in their own message, as `std::io::Error` wrappers do, would otherwise show the
/// OS error twice).
pub fn error_chain(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.is_empty() {
            msg = text;
        } else if !msg.ends_with(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
    }
    msg
}
