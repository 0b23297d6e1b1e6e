//! `smartbeam`, the command-line tool over the `smartbeam` library: parses arguments,
//! dispatches to the subcommands of [`smartbeam_cli::cli`] and maps errors to exit
//! codes.
#![forbid(unsafe_code)]

use clap::{Parser, Subcommand};

use smartbeam_cli::cli;

/// smartbeam: model, control and export a piezo-laminated smart cantilever beam.
#[derive(Parser)]
#[command(name = "smartbeam", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the default configuration (TOML, commented).
    Config(cli::config::Args),
    /// Build the beam model: print natural frequencies, write model.json.
    Model(cli::model::Args),
    /// Write the Bode magnitudes of the H-infinity weights (weights.csv, weights.json).
    Weights(cli::weights::Args),
    /// Synthesize and verify the H-infinity controller.
    Synth(cli::synth::Args),
    /// mu-analysis, D-K iteration and controller order reduction.
    Robust(cli::robust::Args),
    /// Package the plant and/or controller as FMI 2.0 Co-Simulation FMUs.
    Export(cli::export::Args),
    /// Generate a synthetic turbulent wind-speed record (Kaimal spectrum).
    Wind(cli::wind::Args),
    /// Generate a synthetic accelerogram (Kanai-Tajimi / Clough-Penzien) or convert a record.
    GroundMotion(cli::ground_motion::Args),
    /// Co-simulate the plant FMU and the controller FMU (native master).
    Cosim(cli::cosim::Args),
    /// End-to-end demo: model, synthesis, FMUs, wind, co-simulation, plots, report.
    Demo(cli::demo::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Config(a) => cli::config::run(a),
        Command::Model(a) => cli::model::run(a),
        Command::Weights(a) => cli::weights::run(a),
        Command::Synth(a) => cli::synth::run(a),
        Command::Robust(a) => cli::robust::run(a),
        Command::Export(a) => cli::export::run(a),
        Command::Wind(a) => cli::wind::run(a),
        Command::GroundMotion(a) => cli::ground_motion::run(a),
        Command::Cosim(a) => cli::cosim::run(a),
        Command::Demo(a) => cli::demo::run(a),
    };
    if let Err(e) = result {
        if e.is::<cli::Interrupted>() {
            std::process::exit(130);
        }
        eprintln!("error: {}", cli::error_chain(&e));
        std::process::exit(1);
    }
}
