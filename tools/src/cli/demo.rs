//! `smartbeam demo`: the end-to-end demo (see `smartbeam::demo`).

use crate::config::Config;
use std::path::PathBuf;

/// Arguments of `smartbeam demo`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config file (TOML); defaults when omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Co-simulate only this many seconds of the wind record.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Fade the wind pressure in over this many seconds (raised cosine; 0 = step onset).
    #[arg(long, default_value_t = crate::demo::DEFAULT_RAMP)]
    pub ramp: f64,
    /// A measured wind record (CSV: time, speed) instead of the synthetic one.
    #[arg(long)]
    pub wind: Option<PathBuf>,
    /// No progress output (for scripts).
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `smartbeam demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut config = Config::load(args.config.as_deref())?;
    if args.wind.is_some() {
        config.wind.record = args.wind;
        config.validate(&crate::config::source_with_options(args.config.as_deref()))?;
    }
    let opts = crate::demo::DemoOptions {
        config,
        out: args.out.clone(),
        duration: args.duration,
        ramp: args.ramp,
        quiet: args.quiet,
    };
    let s = crate::demo::run(&opts)?;
    if !args.quiet {
        println!(
            "smartbeam demo: gamma = {:.4}, controller order {}",
            s.gamma, s.controller_order
        );
        for n in &s.nodes {
            println!(
                "  {}: peak {:.3e} -> {:.3e} m ({:.1} % less), RMS {:.3e} -> {:.3e} m",
                n.name,
                n.peak_open,
                n.peak_closed,
                100.0 * (1.0 - n.peak_closed / n.peak_open),
                n.rms_open,
                n.rms_closed
            );
        }
        println!(
            "  peak voltage {:.1} V (limit {} V), saturated {:.3} s",
            s.peak_voltage, s.u_max, s.saturation_time
        );
        let total: f64 = s.timing.iter().map(|t| t.1).sum();
        let split: Vec<String> = s
            .timing
            .iter()
            .map(|(k, v)| format!("{k} {v:.2} s"))
            .collect();
        println!("  time {:.2} s: {}", total, split.join(", "));
        println!("  report: {}", args.out.join("report.html").display());
    }
    Ok(())
}
