//! D-K iteration (paper §IV): alternate an H∞ synthesis on the D-scaled plant
//! (K-step) and a frequency-wise μ upper bound of the closed loop (D-step).
//!
//! The D-step uses the complex μ bound with one scalar `dᵢ(ω)` per block
//! (real blocks treated as complex: the scalings a rational fit can carry;
//! `MuOptions::scalar_d_only`), normalised so the performance block has
//! `d = 1`. Each `|dᵢ(jω)|` is fitted by a stable minimum-phase `dᵢ(s)`
//! ([`super::fit`]); the scaled plant is
//!
//! ```text
//! P_D = diag(dᵢ(s) I_{zᵢ}, I_z, I_y) · P_Δ · diag(dᵢ(s)⁻¹ I_{wᵢ}, I_w, I_u)
//! ```
//!
//! and the K-step is `lti::hinfsyn` on `P_D` (its γ bounds
//! `sup_ω σ̄(D N D⁻¹) ≥ μ`). The iteration stops when the μ peak improves by
//! less than `min_improvement` or after `max_iterations`; the controller
//! with the lowest μ peak is kept. The order of each controller is that of
//! `P_D`: plant + Σ fit_order·(zᵢ + wᵢ).

use lti::mu::{mu_sweep, MuOptions};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use serde::Serialize;

use super::analysis::closed_loop;
use super::fit::{fit_magnitude, inverse};
use super::lft::UncertainPlant;
use super::RobustError;

/// Options of [`dk_iteration`].
#[derive(Debug, Clone, PartialEq)]
pub struct DkOptions {
    /// Maximum number of iterations (K-steps).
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
    /// 1-based.
    pub iteration: usize,
    /// γ of the K-step on the scaled plant.
    pub gamma: f64,
    /// Peak of the (complex, scalar-D) μ upper bound of the closed loop.
    pub mu_peak: f64,
    /// Controller order.
    pub controller_order: usize,
    /// Largest log-magnitude error of the D fits used for this K-step.
    pub fit_log_error: f64,
}

/// Result of the D-K iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct DkResult {
    /// The controller with the lowest μ peak.
    pub controller: StateSpace,
    /// Its μ peak.
    pub mu_peak: f64,
    /// Index (0-based) of the best iteration.
    pub best: usize,
    /// Every iteration.
    pub iterations: Vec<DkIteration>,
}

fn repeated(d: &StateSpace, k: usize) -> StateSpace {
    let mut s = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 0),
    )
    .unwrap();
    for _ in 0..k {
        s = s.append(d);
    }
    s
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

/// The scaled plant for one SISO scaling per uncertainty block.
pub fn scaled_plant(up: &UncertainPlant, ds: &[StateSpace]) -> Result<StateSpace, RobustError> {
    let mut left = identity(0);
    let mut right = identity(0);
    for (b, d) in up.blocks.iter().zip(ds) {
        left = left.append(&repeated(d, b.block.z_dim()));
        right = right.append(&repeated(&inverse(d), b.block.w_dim()));
    }
    let left = left.append(&identity(up.nz + up.ny));
    let right = right.append(&identity(up.nw + up.nu));
    Ok(right.series(&up.system)?.series(&left)?)
}

/// Runs the D-K iteration from D = I (the first K-step is the H∞ design of
/// `P_Δ` with unit scalings).
pub fn dk_iteration(up: &UncertainPlant, opts: &DkOptions) -> Result<DkResult, RobustError> {
    let structure = up.rp_structure()?.complexified();
    let mu = MuOptions {
        scalar_d_only: true,
        ..opts.mu.clone()
    };
    let nb = up.blocks.len();
    let one = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(1, 0),
        DMatrix::from_element(1, 1, 1.0),
    )
    .unwrap();
    let mut ds: Vec<StateSpace> = vec![one; nb];
    let mut fit_err = 0.0;
    let mut iterations = Vec::new();
    let mut best: Option<(f64, StateSpace, usize)> = None;
    for it in 0..opts.max_iterations.max(1) {
        let pd = scaled_plant(up, &ds)?;
        let hopts = lti::hinfsyn::HinfOptions {
            gamma_rel_tol: opts.gamma_tol,
            ..Default::default()
        };
        let syn = lti::hinfsyn::hinfsyn(&pd, up.ny, up.nu, &hopts).map_err(|e| {
            RobustError::Synthesis {
                iteration: it + 1,
                message: e.to_string(),
            }
        })?;
        let k = syn.controller;
        let n = closed_loop(up, &k)?;
        let sw = mu_sweep(&n, &structure, &opts.omega, &mu)?;
        let peak = sw.peak_upper();
        iterations.push(DkIteration {
            iteration: it + 1,
            gamma: syn.gamma,
            mu_peak: peak,
            controller_order: k.nstates(),
            fit_log_error: fit_err,
        });
        let improved = match &best {
            None => true,
            Some((bp, _, _)) => peak < *bp * (1.0 - opts.min_improvement),
        };
        if best.as_ref().is_none_or(|(bp, _, _)| peak < *bp) {
            best = Some((peak, k.clone(), it));
        }
        if !improved || it + 1 == opts.max_iterations {
            break;
        }
        // D-step: per-block magnitudes (performance block last, normalised to 1).
        fit_err = 0.0;
        let mut next = Vec::with_capacity(nb);
        for i in 0..nb {
            let mags: Vec<f64> = sw
                .scalings
                .iter()
                .map(|s| s.block_magnitudes()[i])
                .collect();
            let f = fit_magnitude(&opts.omega, &mags, opts.fit_order);
            fit_err = f64::max(fit_err, f.max_log_error);
            next.push(f.system);
        }
        ds = next;
    }
    let (mu_peak, controller, best) = best.expect("at least one iteration");
    Ok(DkResult {
        controller,
        mu_peak,
        best,
        iterations,
    })
}
