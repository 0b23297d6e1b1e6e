//! D-K iteration (paper §IV): alternate an H∞ synthesis on the D-scaled plant
//! (K-step) and a frequency-wise μ upper bound of the closed loop (D-step).
//!
//! It starts from the given (nominal H∞) controller, iteration 0, so the D-K
//! result can only be as good or better than it: the best controller seen is
//! kept. The D-step uses the complex μ bound (real blocks treated as complex,
//! the scalings a rational fit can carry) with real positive *diagonal* D, one
//! magnitude `d_c(ω)` per channel c of each repeated block and one per full
//! block ([`UpperScalings::Diagonal`]; any invertible matrix commutes with a
//! repeated scalar `δI`, so a diagonal one does too). They are normalised so the
//! performance block has `d = 1`. Each `|d_c(jω)|` is fitted by a stable
//! minimum-phase `d_c(s)` ([`super::fit`]), weighted by μ(ω)/μ_peak so the fit
//! is tight where the bound is active. The scaled plant is
//!
//! ```text
//! P_D = diag(D_z(s), I_z, I_y) · P_Δ · diag(D_w(s)⁻¹, I_w, I_u)
//! ```
//!
//! and the K-step is `lti::hinfsyn` on `P_D` (its γ bounds
//! `sup_ω σ̄(D N D⁻¹) ≥ μ`). The iteration stops when the μ peak improves by
//! less than `min_improvement` or after `max_iterations` K-steps. The order of
//! each new controller is that of `P_D`: plant + Σ (fit orders of the z- and
//! w-side scalings).

use lti::mu::{mu_sweep, Block, MuOptions, MuSweep, SweepControl, UpperScalings};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use serde::Serialize;

use super::analysis::{closed_loop, nominal_norm};
use super::fit::{fit_magnitude_weighted, inverse};
use super::lft::UncertainPlant;
use super::RobustError;

/// Options of [`dk_iteration`].
#[derive(Debug, Clone, PartialEq)]
pub struct DkOptions {
    /// Maximum number of K-steps after the starting controller.
    pub max_iterations: usize,
    /// Order of each D fit.
    pub fit_order: usize,
    /// Relative μ-peak improvement below which the iteration stops.
    pub min_improvement: f64,
    /// μ grid [rad/s].
    pub omega: Vec<f64>,
    /// Relative γ tolerance of each synthesis.
    pub gamma_tol: f64,
    /// μ options of the D-step.
    pub mu: MuOptions,
}

/// One iteration's numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DkIteration {
    /// 0 for the starting controller, then 1, 2, … per K-step.
    pub iteration: usize,
    /// γ of the K-step on the scaled plant (for iteration 0: the γ the
    /// starting controller achieves on the unscaled nominal plant, ‖F_l(P, K₀)‖∞).
    pub gamma: f64,
    /// Peak of the complex diagonal-D μ upper bound of the closed loop (the
    /// D-K objective; the mixed real/complex μ of the result is reported by
    /// the analysis).
    pub mu_peak: f64,
    /// Controller order.
    pub controller_order: usize,
    /// Largest log-magnitude error of the D fits used for this K-step.
    pub fit_log_error: f64,
    /// Frequency [Hz] where the scaled closed loop ‖F_l(P_D, K)‖∞ peaks
    /// (None for iteration 0): far from the μ peak, the fit misleads the K-step.
    pub scaled_peak_hz: Option<f64>,
}

/// Result of the D-K iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct DkResult {
    /// The controller with the lowest μ peak.
    pub controller: StateSpace,
    /// Its μ peak.
    pub mu_peak: f64,
    /// Iteration number of the best controller (0: the starting one).
    pub best: usize,
    /// Every iteration.
    pub iterations: Vec<DkIteration>,
}

fn identity(k: usize) -> StateSpace {
    StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, k),
        DMatrix::zeros(k, 0),
        DMatrix::identity(k, k),
    )
    .unwrap()
}

/// One fitted scaling per channel of each uncertainty block: `ds[i][c]` for
/// the c-th z/w channel of block i (a full block has a single entry used for
/// all its channels).
pub type ChannelScalings = Vec<Vec<StateSpace>>;

/// The scaled plant `P_D` for per-channel scalings.
pub fn scaled_plant(up: &UncertainPlant, ds: &ChannelScalings) -> Result<StateSpace, RobustError> {
    let mut left = identity(0);
    let mut right = identity(0);
    for (b, d) in up.blocks.iter().zip(ds) {
        match b.block {
            Block::Full { z_dim, w_dim } => {
                for _ in 0..z_dim {
                    left = left.append(&d[0]);
                }
                let inv = inverse(&d[0]);
                for _ in 0..w_dim {
                    right = right.append(&inv);
                }
            }
            _ => {
                for dc in d {
                    left = left.append(dc);
                    right = right.append(&inverse(dc));
                }
            }
        }
    }
    let left = left.append(&identity(up.nz + up.ny));
    let right = right.append(&identity(up.nw + up.nu));
    Ok(right.series(&up.system)?.series(&left)?)
}

/// `omega` plus 8 log-spaced points over the two decades below its lowest
/// and above its highest frequency.
fn extended_grid(omega: &[f64]) -> Vec<f64> {
    let (lo, hi) = omega
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    let mut g = omega.to_vec();
    g.extend(
        lti::freqresp::log_grid(lo / 100.0, lo, 9)
            .into_iter()
            .take(8),
    );
    g.extend(
        lti::freqresp::log_grid(hi, hi * 100.0, 9)
            .into_iter()
            .skip(1),
    );
    g.sort_by(f64::total_cmp);
    g
}

/// D-step: fits every channel's scaling magnitude over the grid, weighted by
/// μ(ω)/μ_peak. Returns the scalings and the largest weighted log error.
fn fit_scalings(
    up: &UncertainPlant,
    sw: &MuSweep,
    omega: &[f64],
    order: usize,
) -> (ChannelScalings, f64) {
    let peak = sw.peak_upper().max(1e-300);
    let weights: Vec<f64> = sw.upper.iter().map(|u| (u / peak).max(1e-3)).collect();
    let mags: Vec<Vec<Vec<f64>>> = sw.scalings.iter().map(|s| s.channel_magnitudes()).collect();
    let mut err: f64 = 0.0;
    let ds = up
        .blocks
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let nch = match b.block {
                Block::Full { .. } => 1,
                _ => b.block.z_dim(),
            };
            (0..nch)
                .map(|c| {
                    // scalings far from the active range only matter where the
                    // weight is tiny; clamp so the fit stays well conditioned
                    let m: Vec<f64> = mags.iter().map(|mk| mk[i][c].clamp(1e-6, 1e6)).collect();
                    let f = fit_magnitude_weighted(omega, &m, &weights, order);
                    err = err.max(f.max_log_error);
                    f.system
                })
                .collect()
        })
        .collect();
    (ds, err)
}

/// A D-K run: the result and whether cancellation cut it short.
#[derive(Debug, Clone)]
pub struct DkRun {
    /// The best controller so far and the iterations done.
    pub result: DkResult,
    /// True when `cancel` stopped the iteration (only returned with
    /// `keep_best`; otherwise cancellation is an error).
    pub interrupted: bool,
}

/// Runs the D-K iteration from controller `k0` (iteration 0), reporting each
/// iteration to `observer`. When `cancel` is raised the iteration stops: with
/// `keep_best` the best controller of the finished iterations is returned
/// (`interrupted`), otherwise [`RobustError::Cancelled`].
pub fn dk_iteration(
    up: &UncertainPlant,
    k0: &StateSpace,
    opts: &DkOptions,
    observer: &dyn super::workflow::RobustObserver,
    cancel: &std::sync::atomic::AtomicBool,
    keep_best: bool,
) -> Result<DkRun, RobustError> {
    let structure = up.rp_structure()?.complexified();
    let mu = MuOptions {
        scalings: UpperScalings::Diagonal,
        ..opts.mu.clone()
    };
    // The fitted scalings act at every frequency, so the D-step also looks
    // two decades beyond each end of the grid (4 points per decade): without
    // them the fits extrapolate, and the scaled plant's peak can sit at DC or
    // at ω → ∞ (the mass loop's feedthrough), far from the μ peak.
    let omega = extended_grid(&opts.omega);
    let ctl = SweepControl {
        progress: None,
        cancel: Some(cancel),
    };
    let sweep = |k: &StateSpace| -> Result<MuSweep, RobustError> {
        let n = closed_loop(up, k)?;
        Ok(mu_sweep(&n, &structure, &omega, &mu, &ctl)?)
    };
    let mut iterations = Vec::new();
    let finish =
        |best: Option<(f64, StateSpace, usize)>, iterations: Vec<DkIteration>, interrupted| {
            let (mu_peak, controller, best) = best.expect("iteration 0 ran");
            DkRun {
                result: DkResult {
                    controller,
                    mu_peak,
                    best,
                    iterations,
                },
                interrupted,
            }
        };
    let mut sw = sweep(k0)?;
    iterations.push(DkIteration {
        iteration: 0,
        gamma: nominal_norm(up, k0)?.1,
        mu_peak: sw.peak_upper(),
        controller_order: k0.nstates(),
        fit_log_error: 0.0,
        scaled_peak_hz: None,
    });
    observer.dk_iteration(&iterations[0]);
    let mut best = Some((sw.peak_upper(), k0.clone(), 0usize));
    let mut last_peak = sw.peak_upper();
    for it in 1..=opts.max_iterations {
        let step = || -> Result<(DkIteration, StateSpace, MuSweep), RobustError> {
            let (ds, fit_err) = fit_scalings(up, &sw, &omega, opts.fit_order);
            let pd = scaled_plant(up, &ds)?;
            let hopts = lti::hinfsyn::HinfOptions {
                gamma_rel_tol: opts.gamma_tol,
                ..Default::default()
            };
            let syn = lti::hinfsyn::hinfsyn(&pd, up.ny, up.nu, &hopts).map_err(|e| {
                RobustError::Synthesis {
                    iteration: it,
                    message: e.to_string(),
                }
            })?;
            let k = syn.controller;
            let scaled_peak_hz = lti::hinfnorm::hinfnorm(&pd.lft(&k, up.nu, up.ny)?)
                .ok()
                .map(|h| h.peak_frequency / (2.0 * std::f64::consts::PI));
            let nsw = sweep(&k)?;
            Ok((
                DkIteration {
                    iteration: it,
                    gamma: syn.gamma,
                    mu_peak: nsw.peak_upper(),
                    controller_order: k.nstates(),
                    fit_log_error: fit_err,
                    scaled_peak_hz,
                },
                k,
                nsw,
            ))
        };
        let (record, k, nsw) = match step() {
            Ok(x) => x,
            Err(RobustError::Cancelled) if keep_best => return Ok(finish(best, iterations, true)),
            Err(e) => return Err(e),
        };
        let peak = record.mu_peak;
        observer.dk_iteration(&record);
        iterations.push(record);
        sw = nsw;
        if best.as_ref().is_none_or(|(b, _, _)| peak < *b) {
            best = Some((peak, k, it));
        }
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            if keep_best {
                return Ok(finish(best, iterations, true));
            }
            return Err(RobustError::Cancelled);
        }
        if peak >= last_peak * (1.0 - opts.min_improvement) {
            break;
        }
        last_peak = peak;
    }
    Ok(finish(best, iterations, false))
}
