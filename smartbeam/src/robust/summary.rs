//! What a robust run leaves behind, typed: [`RobustSummary`] (the document
//! `robust_summary.json` holds) and the controller files of its D-K and reduced
//! controllers ([`RobustRun::dk_controller_file`],
//! [`RobustRun::reduced_controller_file`]). The CLI and the demo print and write
//! these; they build none of it themselves.

use fmu_controller::{ControllerFile, Provenance};
use lti::mu::Block;
use serde::Serialize;

use super::analysis::{RobustReport, SampleCheck};
use super::workflow::RobustRun;
use super::DStep;
use crate::config::Config;
use crate::export::controller::{beam_hash, designed_controller_file};
use crate::export::ExportError;
use lti::musyn::DkIteration;

/// `robust_summary.json`: the numbers of one run. Written with sorted keys
/// (through [`serde_json::Value`]).
#[derive(Debug, Clone, Serialize)]
pub struct RobustSummary {
    /// Points of the μ grid.
    pub grid_points: usize,
    /// The LFT every μ bound, the vertex search and the D-K iteration use.
    pub uncertain_plant: UncertainPlantSummary,
    /// The uncertainty blocks, in the order of Δ.
    pub blocks: Vec<BlockSummary>,
    /// The analysis of the starting (H∞ or given) controller.
    pub hinf: RobustReport,
    /// Its sampled check.
    pub hinf_samples: SampleCheck,
    /// The D-K iteration, when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dk: Option<DkSummary>,
    /// The reduction, when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reduced: Option<ReducedSummary>,
    /// Wall time of the whole command \[s\].
    pub wall_time_s: f64,
    /// Wall seconds per stage, in order.
    pub stage_seconds: Vec<(String, f64)>,
}

/// The size of the uncertain plant.
#[derive(Debug, Clone, Serialize)]
pub struct UncertainPlantSummary {
    /// Which beam model it is built from: `full` (every FE mode) or
    /// `design_modes` (the design model's modes and the cover of the others).
    pub model: &'static str,
    /// Modes of the FE model `P_Δ` perturbs exactly.
    pub modes_kept: usize,
    /// Modes of the FE model.
    pub modes_total: usize,
    /// States of `P_Δ`.
    pub states: usize,
    /// Size of w_Δ (the parameter and unmodelled channels).
    pub uncertainty_channels: usize,
    /// The cover of the left-out modes, with `design_modes`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cover: Option<CoverSummary>,
}

/// The full complex block that covers the modes a design-mode `P_Δ` leaves out.
#[derive(Debug, Clone, Serialize)]
pub struct CoverSummary {
    /// Its inputs `[η_r; u; d]` (z rows).
    pub inputs: usize,
    /// Its outputs `[p_f; p_o]` (w columns: N plus one per distinct station).
    pub outputs: usize,
    /// The lowest left-out natural frequency \[Hz\].
    pub first_left_out_hz: f64,
    /// The lowest frequency a left-out mode can reach under the uncertainty
    /// \[Hz\]: the μ grid must stay below it.
    pub valid_below_hz: f64,
}

/// One uncertainty block.
#[derive(Debug, Clone, Serialize)]
pub struct BlockSummary {
    /// What it stands for (`density`, …, `unmodelled`).
    pub name: String,
    /// Its structure.
    pub block: Block,
    /// Its relative range r.
    pub relative: f64,
}

/// The D-K iteration of a run.
#[derive(Debug, Clone, Serialize)]
pub struct DkSummary {
    /// Every iteration (0: the starting controller).
    pub iterations: Vec<DkIteration>,
    /// The iteration whose controller is kept.
    pub best: usize,
    /// Its μ objective peak.
    pub objective_mu_peak: f64,
    /// Where that peak is \[Hz\].
    pub objective_mu_peak_hz: f64,
    /// The D-step's μ (`[uncertainty.dk] d_step`).
    pub d_step: DStep,
    /// The fresh analysis of the D-K controller (`null` when interrupted).
    pub report: Option<RobustReport>,
    /// Its sampled check (`null` when interrupted).
    pub samples: Option<SampleCheck>,
    /// Whether the iteration was cut short.
    pub interrupted: bool,
}

/// The balanced truncation of a run.
#[derive(Debug, Clone, Serialize)]
pub struct ReducedSummary {
    /// Order of the reduced controller.
    pub order: usize,
    /// The a-priori bound 2·Σ(discarded Hankel singular values).
    pub error_bound: f64,
    /// The actual ‖K − K_r‖∞.
    pub error: f64,
    /// Hankel singular values of the controller that was reduced.
    pub hankel_singular_values: Vec<f64>,
    /// Whether the reduced controller stabilizes the nominal plant.
    pub nominally_stable: bool,
    /// Nominal weighted performance of the reduced controller.
    pub nominal_perf: f64,
    /// The same of the full controller.
    pub nominal_perf_full: f64,
    /// The fresh analysis of the reduced loop (`null` when unstable).
    pub report: Option<RobustReport>,
    /// The sampled check of the reduced controller (`null` when unstable).
    pub samples: Option<SampleCheck>,
}

impl RobustSummary {
    /// The document, with sorted keys.
    pub fn to_json_string(&self) -> String {
        let value = serde_json::to_value(self).expect("a robust summary serializes");
        serde_json::to_string_pretty(&value).expect("a JSON value serializes")
    }
}

impl RobustRun {
    /// The run's summary; `d_step` is the configured D-step, `wall_time_s` the
    /// command's time so far.
    pub fn summary(&self, d_step: DStep, wall_time_s: f64) -> RobustSummary {
        let up = &self.uncertain;
        RobustSummary {
            grid_points: self.grid_hz.len(),
            uncertain_plant: UncertainPlantSummary {
                model: if up.truncation.is_some() {
                    "design_modes"
                } else {
                    "full"
                },
                modes_kept: up
                    .truncation
                    .as_ref()
                    .map_or(up.nominal.blocks.plant / 2, |t| t.cover.kept),
                modes_total: up
                    .truncation
                    .as_ref()
                    .map_or(up.nominal.blocks.plant / 2, |t| t.cover.total),
                states: up.lft.system.nstates(),
                uncertainty_channels: up.lft.uncertainty_inputs(),
                cover: up.truncation.as_ref().map(|t| CoverSummary {
                    inputs: t.cover.inputs(),
                    outputs: t.cover.outputs(),
                    first_left_out_hz: t.cover.first_left_out_hz,
                    valid_below_hz: t.cover.lowest_reach_hz,
                }),
            },
            blocks: up
                .blocks
                .iter()
                .map(|b| BlockSummary {
                    name: b.name.clone(),
                    block: b.block,
                    relative: b.relative,
                })
                .collect(),
            hinf: self.report.clone(),
            hinf_samples: self.samples.clone(),
            dk: self.dk.as_ref().map(|dk| DkSummary {
                iterations: dk.result.iterations.clone(),
                best: dk.result.best,
                objective_mu_peak: dk.result.mu_peak,
                objective_mu_peak_hz: dk.result.iterations[dk.result.best].mu_peak_hz,
                d_step,
                report: dk.report.clone(),
                samples: dk.samples.clone(),
                interrupted: dk.interrupted,
            }),
            reduced: self.reduced.as_ref().map(|red| ReducedSummary {
                order: red.reduction.system.nstates(),
                error_bound: red.reduction.error_bound,
                error: red.error,
                hankel_singular_values: red.reduction.hankel_singular_values.clone(),
                nominally_stable: red.nominally_stable,
                nominal_perf: red.nominal_perf,
                nominal_perf_full: red.nominal_perf_full,
                report: red.report.clone(),
                samples: red.samples.clone(),
            }),
            wall_time_s,
            stage_seconds: self.timing.clone(),
        }
    }

    /// The D-K controller as a file designed for `cfg` (its provenance holds the
    /// iterations and, once analysed, the μ bounds); `None` without D-K.
    pub fn dk_controller_file(&self, cfg: &Config) -> Result<Option<ControllerFile>, ExportError> {
        let Some(dk) = &self.dk else {
            return Ok(None);
        };
        let mut extra = serde_json::Map::new();
        extra.insert("iterations".into(), json(&dk.result.iterations));
        extra.insert("interrupted".into(), dk.interrupted.into());
        if let Some(r) = &dk.report {
            extra.insert(
                "objective_mu_peak_hz".into(),
                dk.result.iterations[dk.result.best].mu_peak_hz.into(),
            );
            // the D-K objective: complex or per-channel mixed μ (`d_step`)
            extra.insert("objective_mu_peak".into(), dk.result.mu_peak.into());
            extra.insert("d_step".into(), json(&cfg.uncertainty.dk.d_step));
            extra.insert("mu_rp_upper".into(), r.rp.peak_upper.into());
            extra.insert("mu_rs_upper".into(), r.rs.peak_upper.into());
        }
        let k_steps = dk.result.iterations.len() - 1;
        let notes = if dk.interrupted {
            format!(
                "D-K iteration interrupted after {k_steps} K-steps: best so far (#{}, 0 = starting controller), not analysed",
                dk.result.best
            )
        } else {
            format!(
                "D-K iteration: best of the starting controller and {k_steps} K-steps (#{}, 0 = starting controller)",
                dk.result.best
            )
        };
        let k = &dk.result.controller;
        designed(cfg, k, "dk-iteration", notes, extra).map(Some)
    }

    /// The reduced controller as a file designed for `cfg` (its provenance holds
    /// the Hankel singular values, the error bound and the nominal performance);
    /// `None` without a reduction.
    pub fn reduced_controller_file(
        &self,
        cfg: &Config,
    ) -> Result<Option<ControllerFile>, ExportError> {
        let Some(red) = &self.reduced else {
            return Ok(None);
        };
        let r = &red.reduction;
        let mut extra = serde_json::Map::new();
        extra.insert(
            "hankel_singular_values".into(),
            json(&r.hankel_singular_values),
        );
        extra.insert("error_bound".into(), r.error_bound.into());
        extra.insert("nominal_perf".into(), red.nominal_perf.into());
        extra.insert("nominal_perf_full".into(), red.nominal_perf_full.into());
        let notes = format!(
            "balanced truncation of a order-{} controller",
            red.full_order
        );
        designed(cfg, &r.system, "balanced-truncation", notes, extra).map(Some)
    }
}

/// `value` as JSON (every type here serializes).
fn json(value: &impl Serialize) -> serde_json::Value {
    serde_json::to_value(value).expect("robust results serialize")
}

/// A controller designed by this workflow for `cfg`: `method`, no γ, the beam's hash,
/// the `[simulation] step`.
fn designed(
    cfg: &Config,
    k: &lti::statespace::StateSpace,
    method: &str,
    notes: String,
    extra: serde_json::Map<String, serde_json::Value>,
) -> Result<ControllerFile, ExportError> {
    let provenance = Provenance::new(
        method,
        None,
        k.nstates(),
        beam_hash(&cfg.beam),
        cfg.simulation.step,
        notes,
        extra,
    );
    designed_controller_file(k, cfg.control.u_max, provenance, &cfg.control, &cfg.beam)
}
