//! `smartbeam demo --robust`: the reduced D-K controller deployed in the
//! co-simulation beside the H∞ one.
//!
//! [`run`] designs the robust controller with the library workflow
//! ([`smartbeam::robust::run`]: D-K iteration from the demo's H∞ controller,
//! balanced truncation to the requested order, a fresh μ analysis of the
//! reduced loop), packs it as a second controller FMU and co-simulates, with
//! the demo's wind record,
//!
//! * the nominal beam with the D-K controller (the H∞ run is the demo's own),
//! * the **worst sampled beam** without control, with H∞ and with D-K
//!   control: among the perturbed beams of the H∞ controller's sampled check
//!   (the vertices of the parameter box first), the one whose closed loop has
//!   the largest real pole, exported as its own plant FMU.
//!
//! [`compare`] turns the four co-simulations into the peak/RMS table the
//! report shows; it is separate from the design so that it can be checked on
//! any pair of controllers.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use serde::Serialize;

use crate::report::mm;
use smartbeam::config::Config;
use smartbeam::cosim::summary::TipPeaks;
use smartbeam::cosim::{self, CosimResult, CosimSpec, WindPressure};

/// One controller's numbers in the comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerPeaks {
    /// `H-inf` or `D-K (reduced)`.
    pub name: String,
    /// Controller order.
    pub order: usize,
    /// Upper bound of the robust-performance μ peak (mixed μ, fresh analysis).
    pub rp_mu_upper: f64,
    /// Tip peak |w| on the nominal beam \[m\].
    pub nominal_tip_peak: f64,
    /// Tip RMS on the nominal beam \[m\].
    pub nominal_tip_rms: f64,
    /// Peak |u| on the nominal beam \[V\].
    pub nominal_peak_voltage: f64,
    /// Tip peak |w| on the worst sampled beam \[m\].
    pub worst_tip_peak: f64,
    /// Tip RMS on the worst sampled beam \[m\].
    pub worst_tip_rms: f64,
    /// Peak |u| on the worst sampled beam \[V\].
    pub worst_peak_voltage: f64,
}

/// The robust part of the demo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustComparison {
    /// δ per uncertainty block of the worst sampled beam (parameter
    /// `p₀(1 + δ r)`), in the order of `blocks`.
    pub worst_deltas: Vec<f64>,
    /// The uncertainty blocks' names.
    pub blocks: Vec<String>,
    /// Largest closed-loop pole real part of the H∞ loop on that beam
    /// (≥ 0: the H∞ loop is unstable there).
    pub worst_hinf_max_real_pole: f64,
    /// Tip peak without control, nominal beam \[m\].
    pub open_nominal_tip_peak: f64,
    /// Tip peak without control, worst sampled beam \[m\].
    pub open_worst_tip_peak: f64,
    /// H∞ first, then the reduced D-K controller.
    pub controllers: Vec<ControllerPeaks>,
    /// Order of the D-K controller before truncation.
    pub dk_full_order: usize,
    /// RP μ upper bound of the full-order D-K controller.
    pub dk_full_rp_mu_upper: f64,
    /// Voltage limit of the controller FMUs \[V\].
    pub u_max: f64,
}

/// Tip peak, tip RMS and peak |u| over `na` actuators of one co-simulation
/// (the columns `tip` and `u[1]` … `u[na]`; a missing actuator column is
/// skipped, a missing tip column is an error).
pub fn tip_stats(r: &CosimResult, tip: &str, na: usize) -> anyhow::Result<TipPeaks> {
    let w = super::column(r, tip)?;
    let u: Vec<Vec<f64>> = (1..=na)
        .filter_map(|i| r.column(&format!("u[{i}]")))
        .collect();
    Ok(TipPeaks::of(&w, &u))
}

/// The four co-simulations of each controller and the open loops, as the
/// comparison table: `runs[c] = (name, order, rp_mu, nominal, worst)`.
pub fn compare(
    open_nominal: &CosimResult,
    open_worst: &CosimResult,
    runs: &[(&str, usize, f64, &CosimResult, &CosimResult)],
    tip: &str,
    na: usize,
) -> anyhow::Result<(f64, f64, Vec<ControllerPeaks>)> {
    let on = tip_stats(open_nominal, tip, na)?.tip_peak;
    let ow = tip_stats(open_worst, tip, na)?.tip_peak;
    let rows = runs
        .iter()
        .map(|&(name, order, rp, nom, worst)| {
            let n = tip_stats(nom, tip, na)?;
            let w = tip_stats(worst, tip, na)?;
            Ok(ControllerPeaks {
                name: name.to_string(),
                order,
                rp_mu_upper: rp,
                nominal_tip_peak: n.tip_peak,
                nominal_tip_rms: n.tip_rms,
                nominal_peak_voltage: n.peak_voltage,
                worst_tip_peak: w.tip_peak,
                worst_tip_rms: w.tip_rms,
                worst_peak_voltage: w.peak_voltage,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok((on, ow, rows))
}

/// What [`run`] needs from the demo.
pub struct DemoContext<'a> {
    /// The configuration.
    pub config: &'a Config,
    /// The demo's output directory (the robust files go to `out/robust/`).
    pub out: &'a Path,
    /// The demo's H∞ controller.
    pub hinf: &'a lti::statespace::StateSpace,
    /// The nominal plant FMU.
    pub plant_fmu: &'a Path,
    /// The platforms the demo's FMUs carry binaries for.
    pub platforms: &'a [smartbeam::export::Platform],
    /// The demo's open- and closed-loop (H∞) co-simulations.
    pub open: &'a CosimResult,
    /// See `open`.
    pub closed: &'a CosimResult,
    /// The wind pressure, the communication step and the duration.
    pub wind: &'a WindPressure,
    /// Communication step \[s\].
    pub step: f64,
    /// Co-simulated duration \[s\].
    pub duration: f64,
    /// Tip signal name, `w[n]`.
    pub tip: String,
    /// Number of actuators.
    pub actuators: usize,
}

/// Designs the reduced D-K controller of `order` states and co-simulates it
/// beside the H∞ one (see the module doc). Writes `out/robust/`:
/// `controller_robust.json`, `SmartBeamController.fmu` (the D-K one) and
/// `worst_beam/SmartBeamPlant.fmu`.
pub fn run(ctx: &DemoContext<'_>, order: usize) -> anyhow::Result<RobustComparison> {
    let cfg = ctx.config;
    let dir = ctx.out.join("robust");
    smartbeam::output::create_dir(&dir)?;
    let request = smartbeam::robust::RobustRequest {
        dk: true,
        reduce: Some(lti::reduction::Target::Order(order)),
        keep_best_on_interrupt: false,
    };
    let never = AtomicBool::new(false);
    let r = smartbeam::robust::run(
        &cfg.beam,
        &cfg.control,
        &cfg.uncertainty,
        Some(ctx.hinf.clone()),
        &request,
        &smartbeam::robust::Silent,
        &never,
    )?;
    let dk = r.dk.as_ref().context("D-K iteration did not run")?;
    let red = r.reduced.as_ref().context("reduction did not run")?;
    let red_report = red
        .report
        .as_ref()
        .context("the reduced D-K controller does not stabilize the nominal plant")?;
    let k_r = &red.reduction.system;
    let kf = smartbeam::export::controller::designed_controller_file(
        k_r,
        cfg.control.u_max,
        fmu_controller::Provenance::new(
            "dk-iteration+balanced-truncation",
            None,
            k_r.nstates(),
            smartbeam::export::controller::beam_hash(&cfg.beam),
            ctx.step,
            format!(
                "smartbeam demo --robust: D-K controller (order {}) truncated to {} states; RP mu <= {:.4}",
                red.full_order,
                k_r.nstates(),
                red_report.rp.peak_upper
            ),
            Default::default(),
        ),
        &cfg.control,
        &cfg.beam,
    )?;
    smartbeam::export::controller::save_controller_file(&kf, &dir.join("controller_robust.json"))?;
    let dk_fmu = smartbeam::export::controller::export_controller_file(&kf, ctx.platforms, &dir)?;
    let worst_deltas = r.samples.worst_delta.clone();
    let worst_cfg =
        smartbeam::robust::lft::perturbed_beam_config(&cfg.beam, &r.uncertain, &worst_deltas);
    let worst_dir = dir.join("worst_beam");
    smartbeam::output::create_dir(&worst_dir)?;
    let worst_plant = smartbeam::export::export_plant(&worst_cfg, ctx.platforms, &worst_dir)?;
    let spec = |plant: &Path, controller: Option<PathBuf>| CosimSpec {
        wind: Some(ctx.wind.clone()),
        step: ctx.step,
        duration: ctx.duration,
        ..CosimSpec::new(plant.to_path_buf(), controller)
    };
    let hinf_fmu = ctx.out.join("SmartBeamController.fmu");
    let dk_nominal = cosim::run(&spec(ctx.plant_fmu, Some(dk_fmu.clone())))?;
    let open_worst = cosim::run(&spec(&worst_plant, None))?;
    let hinf_worst = cosim::run(&spec(&worst_plant, Some(hinf_fmu)))?;
    let dk_worst = cosim::run(&spec(&worst_plant, Some(dk_fmu)))?;
    let (open_nominal_tip_peak, open_worst_tip_peak, controllers) = compare(
        ctx.open,
        &open_worst,
        &[
            (
                "H-inf",
                ctx.hinf.nstates(),
                r.report.rp.peak_upper,
                ctx.closed,
                &hinf_worst,
            ),
            (
                "D-K (reduced)",
                k_r.nstates(),
                red_report.rp.peak_upper,
                &dk_nominal,
                &dk_worst,
            ),
        ],
        &ctx.tip,
        ctx.actuators,
    )?;
    Ok(RobustComparison {
        worst_deltas,
        blocks: r.uncertain.blocks.iter().map(|b| b.name.clone()).collect(),
        worst_hinf_max_real_pole: r.samples.max_real_pole,
        open_nominal_tip_peak,
        open_worst_tip_peak,
        controllers,
        dk_full_order: red.full_order,
        dk_full_rp_mu_upper: dk.report.as_ref().map_or(f64::NAN, |rep| rep.rp.peak_upper),
        u_max: cfg.control.u_max,
    })
}

/// The report's summary rows of the comparison.
pub fn report_rows(c: &RobustComparison) -> Vec<(String, String)> {
    let mut rows = vec![(
        "worst sampled beam (delta per block)".to_string(),
        c.blocks
            .iter()
            .zip(&c.worst_deltas)
            .map(|(b, d)| format!("{b} {d:+.2}"))
            .collect::<Vec<_>>()
            .join(", ")
            + &format!(
                "; H-inf loop max Re pole {:.3e}{}",
                c.worst_hinf_max_real_pole,
                if c.worst_hinf_max_real_pole >= 0.0 {
                    " (unstable)"
                } else {
                    ""
                }
            ),
    )];
    rows.push((
        "tip peak without control: nominal / worst beam [mm]".to_string(),
        format!(
            "{} / {}",
            mm(c.open_nominal_tip_peak),
            mm(c.open_worst_tip_peak)
        ),
    ));
    for k in &c.controllers {
        let less = crate::report::reduction_pct;
        let per_controller = [
            (
                "order, RP mu upper bound",
                format!("{}, {:.4}", k.order, k.rp_mu_upper),
            ),
            (
                "tip peak nominal / worst beam [mm]",
                format!(
                    "{} ({:.1} % less) / {} ({:.1} % less)",
                    mm(k.nominal_tip_peak),
                    less(c.open_nominal_tip_peak, k.nominal_tip_peak),
                    mm(k.worst_tip_peak),
                    less(c.open_worst_tip_peak, k.worst_tip_peak)
                ),
            ),
            (
                "tip RMS nominal / worst beam [mm]",
                format!("{} / {}", mm(k.nominal_tip_rms), mm(k.worst_tip_rms)),
            ),
            (
                "peak voltage nominal / worst beam [V]",
                format!(
                    "{:.1} / {:.1} (limit {})",
                    k.nominal_peak_voltage, k.worst_peak_voltage, c.u_max
                ),
            ),
        ];
        rows.extend(
            per_controller
                .into_iter()
                .map(|(what, value)| (format!("{}: {what}", k.name), value)),
        );
    }
    rows.push((
        "D-K controller before truncation: order, RP mu upper bound".to_string(),
        format!("{}, {:.4}", c.dk_full_order, c.dk_full_rp_mu_upper),
    ));
    rows
}
