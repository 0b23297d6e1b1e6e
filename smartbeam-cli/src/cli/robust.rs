//! `smartbeam robust`: parses, calls [`smartbeam::robust::run`], prints and
//! writes. Outputs: `uncertain_plant.json`, `mu.csv`, `robust_summary.json`
//! and, as requested, `controller_dk.json`, `mu_dk.csv`,
//! `controller_reduced.json`, `mu_reduced.csv`, each written atomically.
//!
//! Ctrl-C stops the run at the next frequency point or iteration; files
//! already written stay, nothing is half-written, and the interrupted stage
//! writes nothing, except that `--keep-best-on-interrupt` writes the best
//! D-K controller of the finished iterations to `controller_dk.json` (its
//! provenance says so). The exit code is 130 after an interrupt.

use anyhow::Context;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use lti::musyn::DkObserver;
use smartbeam::export::controller::save_controller_file;
use smartbeam::output::write_atomic;
use smartbeam::robust::analysis::RobustReport;
use smartbeam::robust::{DkIteration, RobustError, RobustObserver, RobustRequest};

/// Arguments of `smartbeam robust`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config file (TOML). Read: [beam], [control], [uncertainty] and [simulation]
    /// step (the sampling the controllers written are designed for); defaults when
    /// omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Analyse this controller (controller.json) instead of synthesizing one.
    #[arg(long)]
    pub controller: Option<PathBuf>,
    /// Run the D-K iteration and write controller_dk.json.
    #[arg(long)]
    pub dk: bool,
    /// Reduce the (D-K if --dk, else H∞) controller to this order by balanced
    /// truncation and write controller_reduced.json.
    #[arg(long, conflicts_with = "error_bound")]
    pub order: Option<usize>,
    /// Reduce to the smallest order whose a-priori bound 2·Σ(discarded
    /// Hankel singular values) on ‖K − K_r‖∞ is at most this value.
    #[arg(long)]
    pub error_bound: Option<f64>,
    /// On Ctrl-C during D-K, write the best controller so far to
    /// controller_dk.json (not analysed; its provenance says interrupted).
    #[arg(long)]
    pub keep_best_on_interrupt: bool,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
}

impl Args {
    /// The reduction `--order` or `--error-bound` asks for.
    fn reduction_target(&self) -> Option<lti::reduction::Target> {
        match (self.order, self.error_bound) {
            (Some(n), _) => Some(lti::reduction::Target::Order(n)),
            (None, Some(e)) => Some(lti::reduction::Target::ErrorBound(e)),
            (None, None) => None,
        }
    }
}

fn report_line(name: &str, r: &RobustReport) -> String {
    let mut s = format!(
        "{name:<10} order {:>3}  nominal perf {:.4}  RS mu in [{:.4}, {:.4}] (margin >= {:.3})  RP mu in [{:.4}, {:.4}] (margin >= {:.3})",
        r.controller_order, r.nominal_performance, r.rs.peak_lower, r.rs.peak_upper, r.rs.margin_lower, r.rp.peak_lower, r.rp.peak_upper, r.rp.margin_lower
    );
    s += &format!(
        "\n{:<10} analysis time: vertex search {:.1} s, RP sweep {:.1} s, RS sweep {:.1} s",
        "", r.seconds.vertex_search, r.seconds.rp_sweep, r.seconds.rs_sweep
    );
    if let Some(d) = &r.destabilizer {
        s += &format!(
            "\n{:<10} destabilizing vertex delta {:?} at {:.4} x the modelled range ({:.2} Hz): RS mu >= {:.4}",
            "", d.deltas, d.alpha, d.frequency_hz, d.mu_lower
        );
    }
    s
}

fn dk_line(it: &DkIteration) -> String {
    format!(
        "D-K iteration {}: gamma {:.4}  mu peak {:.4} at {:.3} Hz  controller order {}  fit log-error {:.3}, scaled peak {:.4} ({} passes)  ({:.1} s fit, {:.1} s K-step, {:.1} s mu)",
        it.iteration, it.gamma, it.mu_peak, it.mu_peak_hz, it.controller_order, it.fit_log_error, it.fit_scaled_peak, it.fit_passes,
        it.seconds.fit, it.seconds.synthesis, it.seconds.mu
    )
}

/// The D-K objective's peak beside the mixed RP μ of the same loop, with a hint
/// when the peak lies outside the analysis grid.
fn dk_objective_line(
    dk: &smartbeam::robust::workflow::DkOutcome,
    r: &RobustReport,
    uncertainty: &smartbeam::robust::UncertaintyConfig,
) -> String {
    let kind = match uncertainty.dk.d_step {
        smartbeam::robust::DStep::Complex => "complex mu, diagonal D",
        smartbeam::robust::DStep::Mixed => "mixed mu, diagonal D and G",
        smartbeam::robust::DStep::MixedFullG => "mixed mu, diagonal D, full G",
    };
    let at_hz = dk.result.iterations[dk.result.best].mu_peak_hz;
    let (lo, hi) = (uncertainty.freq_min_hz, uncertainty.freq_max_hz);
    if (lo..=hi).contains(&at_hz) {
        format!(
            "{:<10} D-K objective ({kind}) peak {:.4} at {at_hz:.2} Hz; mixed real/complex RP mu <= {:.4} of the same loop ({:.2}x less conservative)",
            "",
            dk.result.mu_peak,
            r.rp.peak_upper,
            dk.result.mu_peak / r.rp.peak_upper
        )
    } else {
        // the D-step looks beyond the grid (for its fits): a peak there is one the
        // analysis above does not see
        format!(
            "{:<10} D-K objective ({kind}) peak {:.4} at {at_hz:.3} Hz, outside the analysis grid ({lo}-{hi} Hz: widen [uncertainty] freq_min_hz/freq_max_hz to analyse it); mixed real/complex RP mu on the grid <= {:.4}",
            "",
            dk.result.mu_peak,
            r.rp.peak_upper,
        )
    }
}

/// indicatif bars: one per stage (frequency points), D-K iterations printed
/// above the bar as they finish.
struct Bars {
    quiet: bool,
    bar: Mutex<Option<indicatif::ProgressBar>>,
}

impl Bars {
    fn finish(&self) {
        if let Some(b) = self.bar.lock().expect("bar lock").take() {
            b.finish_and_clear();
        }
    }
}

impl RobustObserver for Bars {
    fn stage(&self, name: &str, ticks: u64) {
        self.finish();
        if self.quiet {
            return;
        }
        let bar = if ticks > 0 {
            let b = indicatif::ProgressBar::new(ticks);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{msg:<28} [{bar:30}] {percent:>3}% {elapsed_precise} (eta {eta})",
                )
                .expect("template")
                .progress_chars("=> "),
            );
            b
        } else {
            let b = indicatif::ProgressBar::new_spinner();
            b.enable_steady_tick(std::time::Duration::from_millis(120));
            b
        };
        bar.set_message(name.to_string());
        *self.bar.lock().expect("bar lock") = Some(bar);
    }
    fn tick(&self) {
        if let Some(b) = self.bar.lock().expect("bar lock").as_ref() {
            b.inc(1);
        }
    }
}

impl DkObserver for Bars {
    fn dk_iteration(&self, it: &DkIteration) {
        match self.bar.lock().expect("bar lock").as_ref() {
            Some(b) => b.println(dk_line(it)),
            None => println!("{}", dk_line(it)),
        }
    }
}

fn write(path: PathBuf, text: &str) -> anyhow::Result<()> {
    Ok(write_atomic(&path, text.as_bytes())?)
}

/// Runs `smartbeam robust`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cfg = smartbeam::config::Config::load(args.config.as_deref())?;
    // Removed again if the run fails before writing anything into it.
    let _out_dir = smartbeam::output::OutputDir::create(&args.out)?;
    let controller = match &args.controller {
        Some(p) => Some(
            fmu_controller::ControllerFile::load(p)
                .with_context(|| format!("loading `{}`", p.display()))?
                .state_space(),
        ),
        None => None,
    };
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let c = cancel.clone();
        // A second Ctrl-C while the first is being honoured changes nothing.
        ctrlc::set_handler(move || c.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let request = RobustRequest {
        dk: args.dk,
        reduce: args.reduction_target(),
        keep_best_on_interrupt: args.keep_best_on_interrupt,
    };
    let bars = Bars {
        quiet: args.quiet,
        bar: Mutex::new(None),
    };
    let t0 = std::time::Instant::now();
    let result = smartbeam::robust::run(
        &cfg.beam,
        &cfg.control,
        &cfg.uncertainty,
        controller,
        &request,
        &bars,
        &cancel,
    );
    bars.finish();
    let out = match result {
        Ok(r) => r,
        Err(RobustError::Cancelled) => {
            eprintln!("interrupted: nothing of the interrupted stage was written");
            return Err(super::Interrupted.into());
        }
        Err(e) => return Err(e.into()),
    };
    write_outcome(&args, &cfg, &out, t0)
}

/// Prints and writes what a finished (or, with `--keep-best-on-interrupt`, an
/// interrupted D-K) run computed; an interrupted one ends in [`super::Interrupted`].
fn write_outcome(
    args: &Args,
    cfg: &smartbeam::config::Config,
    out: &smartbeam::robust::RobustRun,
    t0: std::time::Instant,
) -> anyhow::Result<()> {
    let up = &out.uncertain;
    println!(
        "uncertain plant: {} states, blocks {}",
        up.lft.system.nstates(),
        up.blocks
            .iter()
            .map(|b| format!("{}:{:?}", b.name, b.block))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(tr) = &up.truncation {
        let c = &tr.cover;
        println!(
            "  on the design model's {} of {} modes; the others (from {:.1} Hz) and their coupling \
             covered by a {}x{} full complex block, valid below {:.1} Hz",
            c.kept,
            c.total,
            c.first_left_out_hz,
            c.outputs(),
            c.inputs(),
            c.lowest_reach_hz
        );
    }
    write(
        args.out.join("uncertain_plant.json"),
        &serde_json::to_string(&up.to_file(&out.grid_hz))?,
    )?;
    let rep = &out.report;
    write(args.out.join("mu.csv"), &rep.to_csv())?;
    println!("{}", report_line("H-inf", rep));
    let s = &out.samples;
    println!(
        "sampled check: {} perturbed beams (full plants, {} states), {} unstable, max Re pole {:.4e}",
        s.samples, s.plant_states, s.unstable, s.max_real_pole
    );
    let d_step = cfg.uncertainty.dk.d_step;
    if let Some(dk) = &out.dk {
        if let Some(r) = &dk.report {
            println!("{}", report_line("D-K", r));
            println!("{}", dk_objective_line(dk, r, &cfg.uncertainty));
            write(args.out.join("mu_dk.csv"), &r.to_csv())?;
        }
        if let Some(sdk) = &dk.samples {
            println!(
                "sampled check (D-K): {} unstable of {}",
                sdk.unstable, sdk.samples
            );
        }
        if let Some(file) = out.dk_controller_file(cfg)? {
            save_controller_file(&file, &args.out.join("controller_dk.json"))?;
        }
        if dk.interrupted {
            write(
                args.out.join("robust_summary.json"),
                &out.summary(d_step, t0.elapsed().as_secs_f64())
                    .to_json_string(),
            )?;
            eprintln!(
                "interrupted: wrote the best D-K controller so far to {}",
                args.out.join("controller_dk.json").display()
            );
            return Err(super::Interrupted.into());
        }
    }
    if let Some(red) = &out.reduced {
        let r = &red.reduction;
        println!(
            "reduced controller: order {} -> {} (unstable kept {}), ||K - K_r||inf {:.3e} (a-priori bound {:.3e}), nominal perf {:.4} (full {:.4}), stable {}",
            red.full_order,
            r.system.nstates(),
            r.unstable,
            red.error,
            r.error_bound,
            red.nominal_perf,
            red.nominal_perf_full,
            red.nominally_stable
        );
        if let Some(rr) = &red.report {
            println!("{}", report_line("reduced", rr));
            write(args.out.join("mu_reduced.csv"), &rr.to_csv())?;
        }
        if let Some(s) = &red.samples {
            println!(
                "sampled check (reduced): {} unstable of {}",
                s.unstable, s.samples
            );
        }
        if let Some(file) = out.reduced_controller_file(cfg)? {
            save_controller_file(&file, &args.out.join("controller_reduced.json"))?;
        }
    }
    println!(
        "time per stage: {}",
        out.timing
            .iter()
            .map(|(k, v)| format!("{k} {v:.1} s"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    write(
        args.out.join("robust_summary.json"),
        &out.summary(d_step, t0.elapsed().as_secs_f64())
            .to_json_string(),
    )?;
    println!(
        "wrote {} ({:.1} s)",
        args.out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
