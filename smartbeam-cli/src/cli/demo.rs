//! `smartbeam demo`: the end-to-end demo (see `smartbeam::demo`).

use smartbeam::config::Config;
use std::path::PathBuf;

/// Arguments of `smartbeam demo`.
#[derive(clap::Args, Debug)]
#[command(
    allow_negative_numbers = true,
    mut_arg("config", |a| a.help(
        "Config file (TOML). Read: every section ([beam], [control], [uncertainty] with \
         --robust, [wind], [simulation]; not [ground_motion]); defaults when omitted"
    ))
)]
pub struct Args {
    /// Config file and output directory.
    #[command(flatten)]
    pub io: super::ResultsDir,
    /// Co-simulate only this many seconds of the wind record.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Fade the wind pressure in over this many seconds (raised cosine; 0 = step onset).
    #[arg(long, default_value_t = smartbeam::cosim::DEFAULT_RAMP)]
    pub ramp: f64,
    /// A measured wind record (CSV: time, speed) instead of the synthetic one.
    #[arg(long)]
    pub wind: Option<PathBuf>,
    /// No progress output (for scripts).
    #[arg(long)]
    pub quiet: bool,
    /// Also design the robust D-K controller (reduced to --robust-order
    /// states) and co-simulate it beside the H∞ one, on the nominal and the
    /// worst sampled beam (takes minutes: a full `smartbeam robust --dk`).
    #[arg(long)]
    pub robust: bool,
    /// Order of the reduced D-K controller of --robust.
    #[arg(long, default_value_t = 40, requires = "robust")]
    pub robust_order: usize,
}

/// Runs `smartbeam demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut config = Config::load(args.io.config.as_deref())?;
    if args.wind.is_some() {
        config.wind.record = args.wind;
        config.validate(&smartbeam::config::source_with_options(
            args.io.config.as_deref(),
        ))?;
    }
    let opts = crate::demo::DemoOptions {
        config,
        out: args.io.out.clone(),
        duration: args.duration,
        ramp: args.ramp,
        quiet: args.quiet,
        robust_order: args.robust.then_some(args.robust_order),
        config_name: args
            .io
            .config
            .as_deref()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned()),
    };
    let s = crate::demo::run(&opts)?;
    if !args.quiet {
        println!(
            "smartbeam demo: gamma = {:.4}, controller order {}",
            s.gamma, s.controller_order
        );
        for n in &s.nodes {
            println!(
                "  {}: peak {} -> {} mm ({:.1} % less), RMS {} -> {} mm",
                n.name,
                crate::report::mm(n.peak_open),
                crate::report::mm(n.peak_closed),
                n.peak_reduction_pct(),
                crate::report::mm(n.rms_open),
                crate::report::mm(n.rms_closed)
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
        if let Some(r) = &s.robust {
            for k in &r.controllers {
                println!(
                    "  {} (order {}, RP mu <= {:.4}): tip peak nominal {:.3e} m, worst sampled beam {:.3e} m (open {:.3e} / {:.3e} m)",
                    k.name, k.order, k.rp_mu_upper, k.nominal_tip_peak, k.worst_tip_peak,
                    r.open_nominal_tip_peak, r.open_worst_tip_peak
                );
            }
        }
        println!("  time {:.2} s: {}", total, split.join(", "));
        println!("  report: {}", args.io.out.join("report.html").display());
    }
    Ok(())
}
