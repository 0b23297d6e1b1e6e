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

use lti::mu::{mu_sweep_responses, Block, MuOptions, MuSweep, SweepControl, UpperScalings};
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
    /// Peak of `σ̄(D N D⁻¹)` of the previous loop with the fitted scalings:
    /// what the K-step starts from, so `gamma` is at most about this (0 for
    /// iteration 0).
    pub fit_scaled_peak: f64,
    /// Reweighting passes of the D fit (0 for iteration 0).
    pub fit_passes: usize,
    /// Frequency [Hz] where the scaled closed loop ‖F_l(P_D, K)‖∞ peaks
    /// (None for iteration 0): far from the μ peak, the fit misleads the K-step.
    pub scaled_peak_hz: Option<f64>,
    /// Wall seconds of this iteration's parts: the D fits, the K-step
    /// synthesis (with the scaled loop's peak) and the μ sweep of the result.
    pub seconds: DkSeconds,
}

/// Where one D-K iteration's time went (wall seconds).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct DkSeconds {
    /// Fitting the D-scalings.
    pub fit: f64,
    /// The K-step (H∞ synthesis on the scaled plant, its peak frequency).
    pub synthesis: f64,
    /// The D-step's μ sweep of the new closed loop.
    pub mu: f64,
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

/// Fits every channel's scaling magnitude over the grid with frequency
/// weights `weights`; returns the scalings and the largest log error
/// weighted by `base`.
fn fit_channels(
    up: &UncertainPlant,
    mags: &[Vec<Vec<f64>>],
    omega: &[f64],
    (weights, base): (&[f64], &[f64]),
    order: usize,
) -> (ChannelScalings, f64) {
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
                    let f = fit_magnitude_weighted(omega, &m, weights, order);
                    // the error in the base weights μ(ω)/μ_peak (comparable
                    // across passes and iterations)
                    for ((&w, &mk), &g) in omega.iter().zip(&m).zip(base) {
                        if let Ok(v) = lti::mu::freq_response(&f.system, w) {
                            err = err.max(g * (v[(0, 0)].norm() / mk).ln().abs());
                        }
                    }
                    f.system
                })
                .collect()
        })
        .collect();
    (ds, err)
}

/// `σ̄(D(jω) N(jω) D(jω)⁻¹)` at every grid point for fitted scalings `ds`
/// (the performance block unscaled): with the controller that produced `N`,
/// this is the scaled closed loop the K-step starts from, so its peak bounds
/// the K-step's γ from above (up to the synthesis tolerance).
pub fn scaled_sigma(
    up: &UncertainPlant,
    ds: &ChannelScalings,
    responses: &[lti::mu::CMatrix],
    omega: &[f64],
) -> Vec<f64> {
    use rayon::prelude::*;
    omega
        .par_iter()
        .zip(responses)
        .map(|(&w, n)| {
            let mut dz = Vec::with_capacity(n.nrows());
            let mut dw = Vec::with_capacity(n.ncols());
            for (b, d) in up.blocks.iter().zip(ds) {
                let at = |sys: &StateSpace| lti::mu::freq_response(sys, w).map(|m| m[(0, 0)]);
                match b.block {
                    Block::Full { z_dim, w_dim } => {
                        let v = at(&d[0]).unwrap_or(num_complex::Complex64::new(f64::NAN, 0.0));
                        dz.extend(std::iter::repeat_n(v, z_dim));
                        dw.extend(std::iter::repeat_n(v, w_dim));
                    }
                    _ => {
                        for dc in d {
                            let v = at(dc).unwrap_or(num_complex::Complex64::new(f64::NAN, 0.0));
                            dz.push(v);
                            dw.push(v);
                        }
                    }
                }
            }
            let one = num_complex::Complex64::new(1.0, 0.0);
            dz.resize(n.nrows(), one);
            dw.resize(n.ncols(), one);
            let a =
                lti::mu::CMatrix::from_fn(n.nrows(), n.ncols(), |i, j| dz[i] * n[(i, j)] / dw[j]);
            lti::mu::sigma_max(&a)
        })
        .collect()
}

/// The D fits of one D-step and what they promise.
struct DStep {
    scalings: ChannelScalings,
    /// Largest log error of the fits, weighted by μ(ω)/μ_peak.
    log_error: f64,
    /// Peak over the grid of the current loop scaled by the fits.
    scaled_peak: f64,
    /// Reweighting passes used.
    passes: usize,
}

/// Relative excess over the μ peak that the fitted scaled loop may have
/// before the D-step reweights the fit (the K-step's γ then stays within
/// about this much of the μ peak it starts from).
const FIT_SLACK: f64 = 0.05;
/// Reweighting passes of a D-step.
const FIT_PASSES: usize = 6;

/// D-step: fits every channel's scaling magnitude, weighted by μ(ω)/μ_peak,
/// then checks the fitted scaled loop `σ̄(D N D⁻¹)` over the grid and, where
/// it exceeds the μ peak by more than [`FIT_SLACK`], multiplies the weight
/// of those frequencies by 10 and fits again (at most [`FIT_PASSES`]
/// passes; the fits with the lowest scaled peak are kept). A misfit where μ
/// is small is harmless until it lifts the scaled loop above the μ peak:
/// that is what the K-step's γ sees.
fn fit_scalings(
    up: &UncertainPlant,
    sw: &MuSweep,
    responses: &[lti::mu::CMatrix],
    omega: &[f64],
    order: usize,
) -> DStep {
    let peak = sw.peak_upper().max(1e-300);
    let base: Vec<f64> = sw.upper.iter().map(|u| (u / peak).max(1e-3)).collect();
    let mut weights = base.clone();
    let mags: Vec<Vec<Vec<f64>>> = sw.scalings.iter().map(|s| s.channel_magnitudes()).collect();
    let target = peak * (1.0 + FIT_SLACK);
    let mut best: Option<DStep> = None;
    for pass in 1..=FIT_PASSES {
        let (ds, err) = fit_channels(up, &mags, omega, (&weights, &base), order);
        let sig = scaled_sigma(up, &ds, responses, omega);
        let scaled_peak = sig.iter().cloned().fold(0.0, f64::max);
        if best.as_ref().is_none_or(|b| scaled_peak < b.scaled_peak) {
            best = Some(DStep {
                scalings: ds,
                log_error: err,
                scaled_peak,
                passes: pass,
            });
        }
        if scaled_peak <= target {
            break;
        }
        for (w, s) in weights.iter_mut().zip(&sig) {
            if *s > target {
                *w *= 10.0;
            }
        }
    }
    best.expect("at least one pass")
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
    // the D-step needs only the upper bound and its scalings
    let mu = MuOptions {
        scalings: UpperScalings::Diagonal,
        lower_bound: false,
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
    let sweep = |k: &StateSpace| -> Result<(MuSweep, Vec<lti::mu::CMatrix>), RobustError> {
        let resp = lti::mu::freq_responses(&closed_loop(up, k)?, &omega)?;
        let sw = mu_sweep_responses(&resp, &omega, &structure, &mu, &ctl)?;
        Ok((sw, resp))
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
    let t_mu = std::time::Instant::now();
    let (mut sw, mut resp) = sweep(k0)?;
    iterations.push(DkIteration {
        iteration: 0,
        gamma: nominal_norm(up, k0)?.1,
        mu_peak: sw.peak_upper(),
        controller_order: k0.nstates(),
        fit_log_error: 0.0,
        fit_scaled_peak: 0.0,
        fit_passes: 0,
        scaled_peak_hz: None,
        seconds: DkSeconds {
            mu: t_mu.elapsed().as_secs_f64(),
            ..Default::default()
        },
    });
    observer.dk_iteration(&iterations[0]);
    let mut best = Some((sw.peak_upper(), k0.clone(), 0usize));
    let mut last_peak = sw.peak_upper();
    for it in 1..=opts.max_iterations {
        type Swept = (MuSweep, Vec<lti::mu::CMatrix>);
        let step = || -> Result<(DkIteration, StateSpace, Swept), RobustError> {
            let t = std::time::Instant::now();
            let dstep = fit_scalings(up, &sw, &resp, &omega, opts.fit_order);
            let ds = &dstep.scalings;
            let fit_s = t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            let pd = scaled_plant(up, ds)?;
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
            let synthesis_s = t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            let (nsw, nresp) = sweep(&k)?;
            let mu_s = t.elapsed().as_secs_f64();
            Ok((
                DkIteration {
                    iteration: it,
                    gamma: syn.gamma,
                    mu_peak: nsw.peak_upper(),
                    controller_order: k.nstates(),
                    fit_log_error: dstep.log_error,
                    fit_scaled_peak: dstep.scaled_peak,
                    fit_passes: dstep.passes,
                    scaled_peak_hz,
                    seconds: DkSeconds {
                        fit: fit_s,
                        synthesis: synthesis_s,
                        mu: mu_s,
                    },
                },
                k,
                (nsw, nresp),
            ))
        };
        let (record, k, (nsw, nresp)) = match step() {
            Ok(x) => x,
            Err(RobustError::Cancelled) if keep_best => return Ok(finish(best, iterations, true)),
            Err(e) => return Err(e),
        };
        let peak = record.mu_peak;
        observer.dk_iteration(&record);
        iterations.push(record);
        sw = nsw;
        resp = nresp;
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
