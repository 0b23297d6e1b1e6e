//! `smartbeam robust`: μ-analysis (robust stability / robust performance) of a
//! given or freshly synthesized controller on the uncertain beam, a sampled
//! check with perturbed beam models, D-K iteration (`--dk`) and balanced
//! truncation of the controller (`--order N`).

use anyhow::Context;
use std::path::{Path, PathBuf};

use crate::robust::analysis::{
    analysis_mu_options, analyze, nominal_norm, sample_check, RobustReport,
};
use crate::robust::{dk_iteration, lft, DkOptions};

/// Arguments of `smartbeam robust`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config file (TOML); defaults when omitted.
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
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing `{}`", path.display()))
}

fn provenance(
    method: &str,
    order: usize,
    notes: String,
    extra: serde_json::Value,
    hash: &str,
) -> fmu_controller::Provenance {
    let mut map = serde_json::Map::new();
    if let serde_json::Value::Object(m) = extra {
        map = m;
    }
    fmu_controller::Provenance {
        gamma: None,
        method: method.into(),
        created: chrono::Utc::now().format("%Y-%m-%dT%H:%M:%SZ").to_string(),
        plant_config_hash: hash.to_string(),
        order,
        notes,
        extra: map,
    }
}

fn report_line(name: &str, r: &RobustReport) -> String {
    let mut s = format!(
        "{name:<10} order {:>3}  nominal perf {:.4}  RS mu in [{:.4}, {:.4}] (margin >= {:.3})  RP mu in [{:.4}, {:.4}] (margin >= {:.3})",
        r.controller_order, r.nominal_performance, r.rs.peak_lower, r.rs.peak_upper, r.rs.margin_lower, r.rp.peak_lower, r.rp.peak_upper, r.rp.margin_lower
    );
    if let Some(d) = &r.destabilizer {
        s += &format!(
            "\n{:<10} destabilizing vertex delta {:?} at {:.4} x the modelled range ({:.2} Hz): RS mu >= {:.4}",
            "", d.deltas, d.alpha, d.frequency_hz, d.mu_lower
        );
    }
    s
}

/// Runs `smartbeam robust`; writes `mu.csv`, `robust_summary.json` and, as
/// requested, `controller_dk.json`, `mu_dk.csv`, `controller_reduced.json`,
/// `mu_reduced.csv`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cfg = crate::config::Config::load(args.config.as_deref())?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating `{}`", args.out.display()))?;
    let up = lft::build(&cfg)?;
    let hash = format!("sha256:{}", cfg.beam.config_hash());
    let k = match &args.controller {
        Some(p) => fmu_controller::ControllerFile::load(p)
            .with_context(|| format!("loading `{}`", p.display()))?
            .state_space(),
        None => crate::design::synthesize(&cfg)?.controller,
    };
    let beam = fmu_plant::Beam::from_config(&cfg.beam)?;
    let u = &cfg.uncertainty;
    let grid = u.mu_grid_hz(&beam.modes().frequencies_hz);
    let mu_opts = analysis_mu_options();
    println!(
        "uncertain plant: {} states, blocks {}",
        up.system.nstates(),
        up.blocks
            .iter()
            .map(|b| format!("{}:{:?}", b.name, b.block))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let rep = analyze(&up, &k, &grid, &mu_opts)?;
    write(&args.out.join("mu.csv"), &rep.to_csv())?;
    let samples = sample_check(&cfg, &up, &k, u.samples, u.seed)?;
    println!("{}", report_line("H-inf", &rep));
    println!(
        "sampled check: {} perturbed beams, {} unstable, max Re pole {:.4e}",
        samples.samples, samples.unstable, samples.max_real_pole
    );
    let mut summary = serde_json::json!({
        "grid_points": grid.len(),
        "blocks": up.blocks.iter().map(|b| serde_json::json!({"name": b.name, "block": b.block, "relative": b.relative})).collect::<Vec<_>>(),
        "hinf": rep,
        "hinf_samples": samples,
    });
    let mut final_k = k.clone();
    if args.dk {
        let dko = DkOptions {
            max_iterations: u.dk.max_iterations,
            fit_order: u.dk.fit_order,
            min_improvement: u.dk.min_improvement,
            omega: grid
                .iter()
                .map(|f| 2.0 * std::f64::consts::PI * f)
                .collect(),
            gamma_tol: cfg.control.gamma_tol.max(1e-3),
            mu: mu_opts.clone(),
        };
        let dk = dk_iteration(&up, &k, &dko)?;
        for it in &dk.iterations {
            println!(
                "D-K iteration {}: gamma {:.4}  mu peak {:.4}  controller order {}  fit log-error {:.3}",
                it.iteration, it.gamma, it.mu_peak, it.controller_order, it.fit_log_error
            );
        }
        let rdk = analyze(&up, &dk.controller, &grid, &mu_opts)?;
        write(&args.out.join("mu_dk.csv"), &rdk.to_csv())?;
        let sdk = sample_check(&cfg, &up, &dk.controller, u.samples, u.seed)?;
        println!("{}", report_line("D-K", &rdk));
        println!(
            "sampled check (D-K): {} unstable of {}",
            sdk.unstable, sdk.samples
        );
        let kf = fmu_controller::ControllerFile::new(
            &dk.controller,
            cfg.control.u_max,
            provenance(
                "dk-iteration",
                dk.controller.nstates(),
                format!(
                    "D-K iteration: best of the starting controller and {} K-steps (#{}, 0 = starting controller)",
                    dk.iterations.len() - 1,
                    dk.best
                ),
                serde_json::json!({"mu_rp_upper": rdk.rp.peak_upper, "mu_rs_upper": rdk.rs.peak_upper, "iterations": dk.iterations}),
                &hash,
            ),
        )?;
        kf.save(args.out.join("controller_dk.json"))?;
        summary["dk"] = serde_json::json!({"iterations": dk.iterations, "best": dk.best, "report": rdk, "samples": sdk});
        final_k = dk.controller;
    }
    let target = match (args.order, args.error_bound) {
        (Some(n), _) => Some(lti::reduction::Target::Order(n)),
        (None, Some(e)) => Some(lti::reduction::Target::ErrorBound(e)),
        (None, None) => None,
    };
    if let Some(target) = target {
        let red = lti::reduction::balanced_truncation(&final_k, target)?;
        let (stable, norm) = nominal_norm(&up, &red.system)?;
        let (_, norm_full) = nominal_norm(&up, &final_k)?;
        // The actual ‖K − K_r‖∞ beside its a-priori bound (stable part only
        // is truncated, so the difference is stable).
        let error = lti::hinfnorm::hinfnorm(&final_k.difference(&red.system)?)
            .map(|h| h.value)
            .unwrap_or(f64::NAN);
        println!(
            "reduced controller: order {} -> {} (unstable kept {}), ||K - K_r||inf {:.3e} (a-priori bound {:.3e}), nominal perf {:.4} (full {:.4}), stable {}",
            final_k.nstates(),
            red.system.nstates(),
            red.unstable,
            error,
            red.error_bound,
            norm,
            norm_full,
            stable
        );
        let rred = if stable {
            Some(analyze(&up, &red.system, &grid, &mu_opts)?)
        } else {
            None
        };
        if let Some(r) = &rred {
            println!("{}", report_line("reduced", r));
            write(&args.out.join("mu_reduced.csv"), &r.to_csv())?;
        }
        let kf = fmu_controller::ControllerFile::new(
            &red.system,
            cfg.control.u_max,
            provenance(
                "balanced-truncation",
                red.system.nstates(),
                format!(
                    "balanced truncation of a order-{} controller",
                    final_k.nstates()
                ),
                serde_json::json!({"hankel_singular_values": red.hankel_singular_values, "error_bound": red.error_bound, "nominal_perf": norm, "nominal_perf_full": norm_full}),
                &hash,
            ),
        )?;
        kf.save(args.out.join("controller_reduced.json"))?;
        summary["reduced"] = serde_json::json!({
            "order": red.system.nstates(), "error_bound": red.error_bound, "error": error,
            "hankel_singular_values": red.hankel_singular_values,
            "nominally_stable": stable, "nominal_perf": norm, "nominal_perf_full": norm_full,
            "report": rred,
        });
    }
    write(
        &args.out.join("robust_summary.json"),
        &serde_json::to_string_pretty(&summary)?,
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
