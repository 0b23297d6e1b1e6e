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

/// [`fmu_controller::Provenance::new`] of a controller this command designs.
fn provenance(
    method: &str,
    order: usize,
    notes: String,
    extra: serde_json::Value,
    hash: &str,
    communication_step: f64,
) -> fmu_controller::Provenance {
    let map = match extra {
        serde_json::Value::Object(m) => m,
        _ => serde_json::Map::new(),
    };
    fmu_controller::Provenance::new(
        method,
        None,
        order,
        hash.to_string(),
        communication_step,
        notes,
        map,
    )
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
    let hash = format!("sha256:{}", cfg.beam.config_hash());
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
        reduce: match (args.order, args.error_bound) {
            (Some(n), _) => Some(lti::reduction::Target::Order(n)),
            (None, Some(e)) => Some(lti::reduction::Target::ErrorBound(e)),
            (None, None) => None,
        },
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
    let mut summary = serde_json::json!({
        "grid_points": out.grid_hz.len(),
        // The LFT every mu bound, the vertex search and the D-K iteration use: the full FE model.
        "uncertain_plant": {"model": "full", "states": up.lft.system.nstates(), "uncertainty_channels": up.lft.uncertainty_inputs()},
        "blocks": up.blocks.iter().map(|b| serde_json::json!({"name": b.name, "block": b.block, "relative": b.relative})).collect::<Vec<_>>(),
        "hinf": rep,
        "hinf_samples": s,
    });
    if let Some(dk) = &out.dk {
        let mut extra =
            serde_json::json!({"iterations": dk.result.iterations, "interrupted": dk.interrupted});
        if let Some(r) = &dk.report {
            println!("{}", report_line("D-K", r));
            let kind = match cfg.uncertainty.dk.d_step {
                smartbeam::robust::DStep::Complex => "complex mu, diagonal D",
                smartbeam::robust::DStep::Mixed => "mixed mu, diagonal D and G",
                smartbeam::robust::DStep::MixedFullG => "mixed mu, diagonal D, full G",
            };
            let at_hz = dk.result.iterations[dk.result.best].mu_peak_hz;
            let (lo, hi) = (cfg.uncertainty.freq_min_hz, cfg.uncertainty.freq_max_hz);
            if (lo..=hi).contains(&at_hz) {
                println!(
                    "{:<10} D-K objective ({kind}) peak {:.4} at {at_hz:.2} Hz; mixed real/complex RP mu <= {:.4} of the same loop ({:.2}x less conservative)",
                    "",
                    dk.result.mu_peak,
                    r.rp.peak_upper,
                    dk.result.mu_peak / r.rp.peak_upper
                );
            } else {
                // the D-step looks beyond the grid (for its fits): a peak
                // there is one the analysis above does not see
                println!(
                    "{:<10} D-K objective ({kind}) peak {:.4} at {at_hz:.3} Hz, outside the analysis grid ({lo}-{hi} Hz: widen [uncertainty] freq_min_hz/freq_max_hz to analyse it); mixed real/complex RP mu on the grid <= {:.4}",
                    "",
                    dk.result.mu_peak,
                    r.rp.peak_upper,
                );
            }
            extra["objective_mu_peak_hz"] = at_hz.into();
            // the D-K objective: complex or per-channel mixed μ (`d_step`)
            extra["objective_mu_peak"] = dk.result.mu_peak.into();
            extra["d_step"] = serde_json::to_value(cfg.uncertainty.dk.d_step)?;
            write(args.out.join("mu_dk.csv"), &r.to_csv())?;
            extra["mu_rp_upper"] = r.rp.peak_upper.into();
            extra["mu_rs_upper"] = r.rs.peak_upper.into();
        }
        if let Some(sdk) = &dk.samples {
            println!(
                "sampled check (D-K): {} unstable of {}",
                sdk.unstable, sdk.samples
            );
        }
        let k = &dk.result.controller;
        let notes = if dk.interrupted {
            format!(
                "D-K iteration interrupted after {} K-steps: best so far (#{}, 0 = starting controller), not analysed",
                dk.result.iterations.len() - 1,
                dk.result.best
            )
        } else {
            format!(
                "D-K iteration: best of the starting controller and {} K-steps (#{}, 0 = starting controller)",
                dk.result.iterations.len() - 1,
                dk.result.best
            )
        };
        fmu_controller::ControllerFile::new(
            k,
            cfg.control.u_max,
            provenance(
                "dk-iteration",
                k.nstates(),
                notes,
                extra,
                &hash,
                cfg.simulation.step,
            ),
        )
        .map_err(anyhow::Error::from)
        .and_then(|mut f| {
            smartbeam::export::controller::bind_to_beam(&mut f, &cfg.beam);
            smartbeam::export::controller::bind_measured(&mut f, &cfg.control, &cfg.beam)?;
            Ok(save_controller_file(
                &f,
                &args.out.join("controller_dk.json"),
            )?)
        })?;
        summary["dk"] = serde_json::json!({"iterations": dk.result.iterations, "best": dk.result.best, "objective_mu_peak": dk.result.mu_peak, "objective_mu_peak_hz": dk.result.iterations[dk.result.best].mu_peak_hz, "d_step": cfg.uncertainty.dk.d_step, "report": dk.report, "samples": dk.samples, "interrupted": dk.interrupted});
        if dk.interrupted {
            write(
                args.out.join("robust_summary.json"),
                &serde_json::to_string_pretty(&summary)?,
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
        fmu_controller::ControllerFile::new(
            &r.system,
            cfg.control.u_max,
            provenance(
                "balanced-truncation",
                r.system.nstates(),
                format!("balanced truncation of a order-{} controller", red.full_order),
                serde_json::json!({"hankel_singular_values": r.hankel_singular_values, "error_bound": r.error_bound, "nominal_perf": red.nominal_perf, "nominal_perf_full": red.nominal_perf_full}),
                &hash,
                cfg.simulation.step,
            ),
        )
        .map_err(anyhow::Error::from)
        .and_then(|mut f| {
            smartbeam::export::controller::bind_to_beam(&mut f, &cfg.beam);
            smartbeam::export::controller::bind_measured(&mut f, &cfg.control, &cfg.beam)?;
            Ok(save_controller_file(&f, &args.out.join("controller_reduced.json"))?)
        })?;
        summary["reduced"] = serde_json::json!({
            "order": r.system.nstates(), "error_bound": r.error_bound, "error": red.error,
            "hankel_singular_values": r.hankel_singular_values,
            "nominally_stable": red.nominally_stable, "nominal_perf": red.nominal_perf, "nominal_perf_full": red.nominal_perf_full,
            "report": red.report,
        });
    }
    summary["wall_time_s"] = t0.elapsed().as_secs_f64().into();
    summary["stage_seconds"] = serde_json::json!(out.timing);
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
        &serde_json::to_string_pretty(&summary)?,
    )?;
    println!(
        "wrote {} ({:.1} s)",
        args.out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
