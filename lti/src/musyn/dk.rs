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
//! minimum-phase `d_c(s)` ([`super::rational_fit`]), weighted by μ(ω)/μ_peak so the fit
//! is tight where the bound is active. The scaled plant is
//!
//! ```text
//! P_D = diag(D_z(s), I_z, I_y) · P_Δ · diag(D_w(s)⁻¹, I_w, I_u)
//! ```
//!
//! and the K-step is `crate::hinfsyn` on `P_D` (its γ bounds
//! `sup_ω σ̄(D N D⁻¹) ≥ μ`). With [`DStep::Mixed`] the D-step is the mixed
//! bound with diagonal D and G ([`UpperScalings::DiagonalMixed`]), each real
//! channel's odd `g(ω)` is fitted as well, and the K-step's plant carries it
//! at the level β₀ of the μ peak ([`scaled_plant`], [`super::g_scaling`]).
//! With [`DStep::MixedFullG`] the D fits are the complex step's, and on each
//! repeated real block a full matrix G is added: the G that is best with
//! those fitted D at each grid point ([`crate::mu::mu_upper_fixed_d`]), fitted
//! as a [`MatrixGFit`] and refined against the scaled bound
//! ([`super::g_refinement`]); the objective is the peak of that bound. The iteration
//! stops when the best objective of the last `patience` iterations is not
//! `min_improvement` below the best before them, or after `max_iterations`
//! K-steps. The order of
//! each new controller is that of `P_D`: plant + Σ (fit orders of the z- and
//! w-side scalings).

use crate::mu::{mu_sweep_responses, Block, MuOptions, MuSweep, SweepControl, UpperScalings};
use crate::statespace::StateSpace;
use nalgebra::DMatrix;
use serde::Serialize;

use super::d_refinement;
use super::g_refinement;
use super::g_scaling::{self, GFit, MatrixGFit};
use super::rational_fit::{corner_bounds, fit_magnitude_weighted, from_parameters, inverse};
use super::{DkObserver, MusynError, UncertainLft};

/// Options of [`dk_iteration`].
#[derive(Debug, Clone, PartialEq)]
pub struct DkOptions {
    /// Maximum number of K-steps after the starting controller.
    pub max_iterations: usize,
    /// Order of each D fit.
    pub fit_order: usize,
    /// Relative μ-peak improvement below which the iteration stops.
    pub min_improvement: f64,
    /// The iteration stops when the best objective of the last `patience`
    /// iterations is not `min_improvement` below the best before them (1:
    /// stop at the first step that does not improve; 2 lets one step that
    /// makes the loop worse be followed by another from its scalings).
    pub patience: usize,
    /// μ grid [rad/s].
    pub omega: Vec<f64>,
    /// Relative γ tolerance of each synthesis.
    pub gamma_tol: f64,
    /// μ options of the D-step.
    pub mu: MuOptions,
    /// Which μ upper bound the D-step fits: complex (D only) or mixed (D and,
    /// on the real channels, G per channel or as a matrix per block).
    pub d_step: DStep,
    /// Largest number of bumps in each channel's G fit ([`DStep::Mixed`]),
    /// or of poles beside the constant in each block's matrix G
    /// ([`DStep::MixedFullG`]; 0 = a constant G, no states).
    pub g_fit_order: usize,
}

/// The μ upper bound a D-step computes and fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DStep {
    /// Real blocks treated as complex, real diagonal D per channel
    /// ([`UpperScalings::Diagonal`]): the classical D-K iteration.
    #[default]
    Complex,
    /// Mixed real/complex bound with real diagonal D and, on the channels of
    /// the real blocks, real diagonal G ([`UpperScalings::DiagonalMixed`]):
    /// the D,G-K iteration. Each K-step certifies `μ < β₀` (β₀ the D-step's
    /// μ peak) when its scaled γ is below 1; see [`super::g_scaling`].
    Mixed,
    /// Mixed bound with real diagonal D and a full Hermitian G on each
    /// repeated real block ([`UpperScalings::DiagonalDFullG`]), G fitted as a
    /// matrix ([`MatrixGFit`]): the off-diagonal, imaginary part of G, which
    /// is all a real system's G has at low frequency, reaches the K-step.
    MixedFullG,
}

/// One iteration's numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DkIteration {
    /// 0 for the starting controller, then 1, 2, … per K-step.
    pub iteration: usize,
    /// γ of the K-step on the scaled plant (for iteration 0: the γ the
    /// starting controller achieves on the unscaled nominal plant, ‖F_l(P, K₀)‖∞).
    /// In a mixed step it is β₀·γ_K, β₀ the level of [`scaled_plant`]:
    /// below β₀ it certifies μ < β₀; with G = 0 it is the complex γ.
    pub gamma: f64,
    /// Peak of the D-step's μ upper bound of the closed loop (the D-K
    /// objective, by [`DkOptions::d_step`]: complex with diagonal D, mixed
    /// with diagonal D and G, or for [`DStep::MixedFullG`] the mixed bound of
    /// the fitted D with the best full G at each point; the full mixed μ of
    /// the result is reported by the analysis).
    pub mu_peak: f64,
    /// Frequency \[Hz\] of that peak, on the D-step's grid (the μ grid
    /// extended two decades each way, so it can lie outside the analysis).
    pub mu_peak_hz: f64,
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
    /// Frequency \[Hz\] where the scaled closed loop ‖F_l(P_D, K)‖∞ peaks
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
    static_gain(DMatrix::identity(k, k))
}

/// The static system `y = k u`.
fn static_gain(k: DMatrix<f64>) -> StateSpace {
    let (p, m) = k.shape();
    StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, m),
        DMatrix::zeros(p, 0),
        k,
    )
    .expect("consistent shapes")
}

/// One fitted scaling per channel of each uncertainty block: `ds[i][c]` for
/// the c-th z/w channel of block i (a full block has a single entry used for
/// all its channels).
pub type ChannelScalings = Vec<Vec<StateSpace>>;

/// `omega` plus 8 log-spaced points over the two decades below its lowest
/// and above its highest frequency: the D-step's grid. Public so that the
/// integration tests can sweep a result on the grid the D-K iteration used.
pub fn extended_grid(omega: &[f64]) -> Vec<f64> {
    let (lo, hi) = omega
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    let mut g = omega.to_vec();
    g.extend(
        crate::freqresp::log_grid(lo / 100.0, lo, 9)
            .into_iter()
            .take(8),
    );
    g.extend(
        crate::freqresp::log_grid(hi, hi * 100.0, 9)
            .into_iter()
            .skip(1),
    );
    g.sort_by(f64::total_cmp);
    g
}

/// The fit parameters `θ` ([`super::rational_fit::DFit::theta`]) of every channel,
/// laid out as [`ChannelScalings`].
type ChannelParameters = Vec<Vec<Vec<f64>>>;

/// Number of scaled channels of a block: one per z/w channel, one for a
/// full block.
fn channel_count(block: &Block) -> usize {
    match block {
        Block::Full { .. } => 1,
        _ => block.z_dim(),
    }
}

/// Channel `c` of block `i`'s sampled scaling magnitudes over the grid,
/// clamped: scalings far from the active range only matter where the weight
/// is tiny, and the clamp keeps the fit well conditioned.
fn channel_magnitudes(mags: &[Vec<Vec<f64>>], i: usize, c: usize) -> Vec<f64> {
    mags.iter().map(|mk| mk[i][c].clamp(1e-6, 1e6)).collect()
}

/// The largest log error of fitted scalings against the sampled magnitudes,
/// weighted by `base` (μ(ω)/μ_peak: comparable across passes and iterations).
fn fit_log_error(ds: &ChannelScalings, mags: &[Vec<Vec<f64>>], omega: &[f64], base: &[f64]) -> f64 {
    let mut err: f64 = 0.0;
    for (i, d) in ds.iter().enumerate() {
        for (c, f) in d.iter().enumerate() {
            let m = channel_magnitudes(mags, i, c);
            for ((&w, &mk), &g) in omega.iter().zip(&m).zip(base) {
                if let Ok(v) = crate::mu::freq_response(f, w) {
                    err = err.max(g * (v[(0, 0)].norm() / mk).ln().abs());
                }
            }
        }
    }
    err
}

/// Fits every channel's scaling magnitude over the grid with frequency
/// weights `weights`; returns the scalings and their parameters.
fn fit_channels(
    up: &UncertainLft,
    mags: &[Vec<Vec<f64>>],
    omega: &[f64],
    weights: &[f64],
    order: usize,
) -> (ChannelScalings, ChannelParameters) {
    use rayon::prelude::*;
    // every channel's fit on its own (the order of the results is the
    // channels', whatever the thread that computed them)
    up.blocks
        .par_iter()
        .enumerate()
        .map(|(i, b)| {
            (0..channel_count(b))
                .into_par_iter()
                .map(|c| {
                    let m = channel_magnitudes(mags, i, c);
                    let f = fit_magnitude_weighted(omega, &m, weights, order);
                    (f.system, f.theta)
                })
                .unzip()
        })
        .unzip()
}

/// L-BFGS steps per temperature of the D-fit refinement.
const D_REFINE_ITERS: usize = 60;
/// Its relative temperatures (a third, 1e-3, gains under 0.5 % on the
/// default beam and costs a third more time).
const D_REFINE_TEMPERATURES: [f64; 2] = [1e-1, 1e-2];
/// The per-point scale of both fit refinements is the point's bound floored
/// at this fraction of the peak: close to the pointwise optimum where the
/// bound is large, merely below the floor elsewhere. The floor should lie
/// below the μ the next loop reaches, where the K-step's γ will be decided:
/// later D-K steps lower the peak by under 20 %.
const REFINE_SCALE_FLOOR: f64 = 0.5;
/// The floor of the first D-step's D-fit refinement, from the starting
/// controller: the first K-step typically halves the μ peak (the default
/// beam's H∞ loop: 2.26 → 0.93), so its fits must follow the pointwise
/// optimum further down (measured on the default beam: γ/μ of the first
/// K-step 1.12 with the floor at 0.5, 1.07 at 0.3, 1.09 at 0.25).
const FIRST_REFINE_SCALE_FLOOR: f64 = 0.3;

/// Refines complex D fits against the loops they scale
/// ([`d_refinement::refine_d_fits`], each point's scale the sweep's μ upper bound
/// floored at `floor` times its peak). Returns the refined scalings.
fn refine_complex_fits(
    up: &UncertainLft,
    theta: &ChannelParameters,
    (responses, omega): (&[crate::mu::CMatrix], &[f64]),
    upper: &[f64],
    floor: f64,
) -> ChannelScalings {
    let peak = upper.iter().cloned().fold(0.0, f64::max);
    let mut chans = Vec::new();
    let (mut zoff, mut woff) = (0, 0);
    for (b, th) in up.blocks.iter().zip(theta) {
        let (zd, wd) = (b.z_dim(), b.w_dim());
        match *b {
            Block::Full { .. } => chans.push(d_refinement::ScaledChannel {
                rows: (zoff..zoff + zd).collect(),
                cols: (woff..woff + wd).collect(),
                theta: th[0].clone(),
            }),
            _ => chans.extend(
                th.iter()
                    .enumerate()
                    .map(|(c, t)| d_refinement::ScaledChannel {
                        rows: vec![zoff + c],
                        cols: vec![woff + c],
                        theta: t.clone(),
                    }),
            ),
        }
        zoff += zd;
        woff += wd;
    }
    let points: Vec<d_refinement::DPoint> = omega
        .iter()
        .zip(responses)
        .zip(upper)
        .map(|((&w, n), &u)| d_refinement::DPoint {
            omega: w,
            n: n.clone(),
            scale: u.max(floor * peak).max(1e-300).powi(2),
        })
        .collect();
    d_refinement::refine_d_fits(
        &points,
        &mut chans,
        corner_bounds(omega),
        (&D_REFINE_TEMPERATURES, D_REFINE_ITERS),
    );
    let mut it = chans.into_iter();
    theta
        .iter()
        .map(|th| {
            th.iter()
                .map(|_| from_parameters(&it.next().expect("one channel per fit").theta))
                .collect()
        })
        .collect()
}

/// The G fits of one block in a mixed D-step (at the D-step's level β₀).
#[derive(Debug, Clone, PartialEq)]
pub enum BlockG {
    /// Per channel, the fitted odd `g(ω)` of Young's form (`None`: no G on
    /// that channel, as on full blocks and where G is negligible).
    Channels(Vec<Option<GFit>>),
    /// A full Hermitian `Γ(ω)` on a repeated real block ([`DStep::MixedFullG`];
    /// `None`: negligible).
    Matrix(Option<MatrixGFit>),
}

/// The G fits of a D-step, one [`BlockG`] per uncertainty block (every
/// channel `None` in a complex D-step).
pub type GScalings = Vec<BlockG>;

/// `(I + Γ²)^{-1/2}` of a Hermitian `Γ` (its eigendecomposition).
fn inverse_sqrt_one_plus_square(g: &crate::mu::CMatrix) -> crate::mu::CMatrix {
    let e = g.clone().symmetric_eigen();
    let mut v = e.eigenvectors.clone();
    for (j, &l) in e.eigenvalues.iter().enumerate() {
        let f = 1.0 / (1.0 + l * l).sqrt();
        v.column_mut(j).scale_mut(f);
    }
    v * e.eigenvectors.adjoint()
}

/// `D(jω) N D(jω)⁻¹/β` for the fitted per-channel scalings `ds` (the
/// performance channels unscaled). Public so that the integration tests can
/// compare [`scaled_plant`] with it.
pub fn d_scaled(
    up: &UncertainLft,
    ds: &ChannelScalings,
    w: f64,
    n: &crate::mu::CMatrix,
    beta: f64,
) -> crate::mu::CMatrix {
    let nan = num_complex::Complex64::new(f64::NAN, 0.0);
    let mut dz = Vec::with_capacity(n.nrows());
    let mut dw = Vec::with_capacity(n.ncols());
    for (b, d) in up.blocks.iter().zip(ds) {
        let at = |sys: &StateSpace| crate::mu::freq_response(sys, w).map(|m| m[(0, 0)]);
        match *b {
            Block::Full { z_dim, w_dim } => {
                let v = at(&d[0]).unwrap_or(nan);
                dz.extend(std::iter::repeat_n(v, z_dim));
                dw.extend(std::iter::repeat_n(v, w_dim));
            }
            _ => {
                for dc in d {
                    let v = at(dc).unwrap_or(nan);
                    dz.push(v);
                    dw.push(v);
                }
            }
        }
    }
    let one = num_complex::Complex64::new(1.0, 0.0);
    dz.resize(n.nrows(), one);
    dw.resize(n.ncols(), one);
    crate::mu::CMatrix::from_fn(n.nrows(), n.ncols(), |i, j| {
        dz[i] * n[(i, j)] / dw[j] / beta
    })
}

/// The G' consistent with fitted D's: at every grid point, the fixed-D
/// bound ([`crate::mu::mu_upper_fixed_d`]) of the D-scaled loop
/// `D(jω) N D(jω)⁻¹` (`scaled`, see [`d_scaled`]), warm-started along the
/// grid in two parallel halves. Returns per point the bound and its G' (None
/// where the solve failed: that point then gets no G target).
fn consistent_g(
    scaled: &[crate::mu::CMatrix],
    (structure, mu): (&crate::mu::BlockStructure, &MuOptions),
) -> Vec<Option<crate::mu::UpperBound>> {
    use rayon::prelude::*;
    let half = scaled.len().div_ceil(2).max(1);
    scaled
        .par_chunks(half)
        .flat_map_iter(|part| {
            let mut warm: Option<crate::mu::Scalings> = None;
            part.iter()
                .map(|a| {
                    let r = crate::mu::mu_upper_fixed_d(a, structure, mu, warm.as_ref()).ok();
                    warm = r.as_ref().map(|r| r.scalings.clone());
                    r
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// L-BFGS steps per temperature of [`refine_block_g`] (three temperatures;
/// about 5 s per D-step on the default beam).
const REFINE_ITERS: usize = 40;

/// Refines the matrix G fits of `gs` jointly against the scaled bound of the
/// D-scaled loop `scaled` at `level` ([`g_refinement::refine_matrix_g`]), each point
/// scaled by the best bound
/// any G reaches there with these D fits (`consistent`, floored at half its
/// peak).
fn refine_block_g(
    up: &UncertainLft,
    mut gs: GScalings,
    consistent: &[Option<crate::mu::UpperBound>],
    (scaled, omega): (&[crate::mu::CMatrix], &[f64]),
    level: f64,
) -> GScalings {
    let cpeak = consistent
        .iter()
        .flatten()
        .map(|r| r.value)
        .fold(0.0, f64::max);
    let mut fits = Vec::new();
    let mut off = 0;
    for (b, g) in up.blocks.iter().zip(&gs) {
        if let BlockG::Matrix(Some(f)) = g {
            fits.push((off, f.clone()));
        }
        off += b.w_dim();
    }
    if fits.is_empty() || cpeak <= 0.0 {
        return gs;
    }
    let points: Vec<g_refinement::GridPoint> = omega
        .iter()
        .zip(scaled)
        .zip(consistent)
        .map(|((&w, a), c)| g_refinement::GridPoint {
            omega: w,
            a: a.clone(),
            scale: c
                .as_ref()
                .map_or(cpeak, |c| c.value)
                .max(REFINE_SCALE_FLOOR * cpeak)
                .powi(2),
        })
        .collect();
    g_refinement::refine_matrix_g(&points, &mut fits, level, REFINE_ITERS);
    let mut it = fits.into_iter();
    for g in gs.iter_mut() {
        if let BlockG::Matrix(Some(f)) = g {
            *f = it.next().expect("one refined fit per matrix G").1;
        }
    }
    gs
}

/// `β·σ̄((D N D⁻¹/β − jG)(I + G²)^{-1/2})` at every grid point for fitted
/// scalings `ds`, `gs` at level `beta` (the performance block unscaled; for
/// `G = 0` this is `σ̄(D N D⁻¹)` whatever β). With the controller that
/// produced `N`, this is the scaled closed loop the K-step starts from, so
/// its peak bounds the K-step's `β·γ` from above (up to the synthesis
/// tolerance). A matrix G acts on its block's columns, with `jG` on the
/// block's diagonal rows and `(I + G²)^{-1/2}` its Hermitian inverse root.
pub fn scaled_sigma(
    up: &UncertainLft,
    (ds, gs): (&ChannelScalings, &GScalings),
    beta: f64,
    responses: &[crate::mu::CMatrix],
    omega: &[f64],
) -> Vec<f64> {
    use rayon::prelude::*;
    omega
        .par_iter()
        .zip(responses)
        .map(|(&w, n)| {
            let mut g = Vec::with_capacity(n.ncols());
            let mut mats = Vec::new();
            for (b, gb) in up.blocks.iter().zip(gs) {
                match (*b, gb) {
                    (Block::Full { w_dim, .. }, _) => g.extend(std::iter::repeat_n(None, w_dim)),
                    (_, BlockG::Channels(gc)) => {
                        g.extend(gc.iter().map(|f| f.as_ref().map(|f| f.value(w))))
                    }
                    (_, BlockG::Matrix(f)) => {
                        if let Some(f) = f {
                            mats.push((g.len(), f.value(w)));
                        }
                        g.extend(std::iter::repeat_n(None, b.w_dim()));
                    }
                }
            }
            g.resize(n.ncols(), None);
            let mut a = d_scaled(up, ds, w, n, beta);
            for (c, gc) in g.iter().enumerate() {
                if let Some(gv) = gc {
                    a[(c, c)] -= num_complex::Complex64::new(0.0, *gv);
                    let v = 1.0 / (1.0 + gv * gv).sqrt();
                    for i in 0..a.nrows() {
                        a[(i, c)] *= v;
                    }
                }
            }
            for (o, gm) in &mats {
                let k = gm.nrows();
                let mut cols = a.columns(*o, k).into_owned();
                let mut diag = cols.rows_mut(*o, k);
                diag -= gm * num_complex::Complex64::new(0.0, 1.0);
                a.columns_mut(*o, k)
                    .copy_from(&(cols * inverse_sqrt_one_plus_square(gm)));
            }
            beta * crate::mu::sigma_max(&a)
        })
        .collect()
}

/// The K-step's scaled plant for fitted scalings at level `beta`:
///
/// ```text
/// P_DG = diag(D_z(s)/β, I_z/β, I_y) · P_Δ · diag(D_w(s)⁻¹ G_h(s), I_w, I_u) − T(s)
/// ```
///
/// with `G_h`, `T` the per-channel `[g_h; T]` of [`GFit::realize`] (`T` from
/// a real channel's w to its own z; 1 and 0 on channels without G) or, for a
/// block with a matrix G, the block's `[M; N]` of [`MatrixGFit::realize`]
/// (`D_w⁻¹ M` on the block's w, `N` from the block's w to its z). Its H∞
/// norm with a controller K is `sup_ω σ̄((D N D⁻¹/β − jG)(I + G²)^{-1/2})`.
/// Without G and at β = 1 it is the complex step's `P_D` (bit for bit: the
/// added outputs are zero and the products are grouped the same way).
pub fn scaled_plant(
    up: &UncertainLft,
    (ds, gs): (&ChannelScalings, &GScalings),
    beta: f64,
) -> Result<StateSpace, MusynError> {
    let nwd = up.uncertainty_inputs();
    let ScalingColumns {
        left,
        right,
        labels,
    } = scaling_columns(up, ds, gs)?;
    let nzd = up.uncertainty_outputs();
    let left = left
        .append(&identity(up.nz))
        .series(&static_gain(
            DMatrix::identity(nzd + up.nz, nzd + up.nz) / beta,
        ))?
        .append(&identity(up.ny));
    let nin = up.nw + up.nu;
    let right = right
        .append(&identity(nin))
        .series(&static_gain(input_reorder(up, &labels)))?;
    // (right, then P, then left: the grouping of the complex step's products)
    Ok(right
        .series(&up.system.append(&identity(nwd)))?
        .series(&left.append(&identity(nwd)))?
        .series(&static_gain(t_into_z(up)))?)
}

/// The scaling systems of [`scaled_plant`] before β and the performance and
/// measurement channels: `left` (`D_z` on `z_Δ`) and `right` (the `w_Δ`
/// side), whose outputs `labels` names: `(channel, false)` its `w_Δ` input of
/// P, `(channel, true)` its additive term `t`.
fn scaling_columns(
    up: &UncertainLft,
    ds: &ChannelScalings,
    gs: &GScalings,
) -> Result<ScalingColumns, MusynError> {
    let nwd = up.uncertainty_inputs();
    // left: D_z/β on z_Δ, 1/β on z, 1 on y
    let mut left = identity(0);
    // right: the w_Δ side; `labels` says which output is which:
    // (channel, false) its w_Δ input of P, (channel, true) its additive term
    let mut right = identity(0);
    let mut labels: Vec<(usize, bool)> = Vec::with_capacity(2 * nwd);
    for ((b, d), gb) in up.blocks.iter().zip(ds).zip(gs) {
        let first = labels.len() / 2;
        let chans: Vec<(&StateSpace, Option<&GFit>)> = match *b {
            Block::Full { z_dim, w_dim } => {
                for _ in 0..z_dim {
                    left = left.append(&d[0]);
                }
                std::iter::repeat_n((&d[0], None), w_dim).collect()
            }
            _ => {
                for dc in d {
                    left = left.append(dc);
                }
                match gb {
                    BlockG::Channels(gc) => {
                        d.iter().zip(gc).map(|(dc, g)| (dc, g.as_ref())).collect()
                    }
                    BlockG::Matrix(None) => d.iter().map(|dc| (dc, None)).collect(),
                    BlockG::Matrix(Some(f)) => {
                        // [M; N] then diag(d_c⁻¹) on M's outputs, −1 on N's
                        let k = d.len();
                        let inv = d
                            .iter()
                            .fold(identity(0), |acc, dc| acc.append(&inverse(dc)));
                        let col = f
                            .realize()?
                            .series(&inv.append(&static_gain(-DMatrix::identity(k, k))))?;
                        right = right.append(&col);
                        labels.extend((0..k).map(|c| (first + c, false)));
                        labels.extend((0..k).map(|c| (first + c, true)));
                        continue;
                    }
                }
            }
        };
        for (c, (dc, g)) in chans.into_iter().enumerate() {
            let inv = inverse(dc);
            let col = match g {
                // [d⁻¹; 0]
                None => inv.series(&static_gain(DMatrix::from_column_slice(2, 1, &[1.0, 0.0])))?,
                // [d⁻¹ g_h; −T]
                Some(f) => f
                    .realize()?
                    .series(&inv.append(&static_gain(DMatrix::from_element(1, 1, -1.0))))?,
            };
            right = right.append(&col);
            labels.extend([(first + c, false), (first + c, true)]);
        }
    }
    Ok(ScalingColumns {
        left,
        right,
        labels,
    })
}

/// What [`scaling_columns`] builds.
struct ScalingColumns {
    left: StateSpace,
    right: StateSpace,
    labels: Vec<(usize, bool)>,
}

/// The permutation taking the outputs of `right ⊕ I_{w,u}`, `[labelled w_Δ and
/// t; w; u]`, to P's inputs then t: `[w_Δ; w; u; t]`.
fn input_reorder(up: &UncertainLft, labels: &[(usize, bool)]) -> DMatrix<f64> {
    let nwd = up.uncertainty_inputs();
    let nin = up.nw + up.nu;
    DMatrix::from_fn(2 * nwd + nin, 2 * nwd + nin, |i, j| {
        let hit = if i < nwd {
            j < 2 * nwd && labels[j] == (i, false)
        } else if i < nwd + nin {
            j == 2 * nwd + (i - nwd)
        } else {
            j < 2 * nwd && labels[j] == (i - nwd - nin, true)
        };
        if hit {
            1.0
        } else {
            0.0
        }
    })
}

/// `[scaled P outputs; t] → scaled P outputs` with t added to `z_Δ`: the t of
/// `w_Δ` channel c of a repeated block goes to that block's `z_Δ` channel c (a
/// full block's t is zero, and its z and w sides may differ in size).
fn t_into_z(up: &UncertainLft) -> DMatrix<f64> {
    let (nwd, nzd) = (up.uncertainty_inputs(), up.uncertainty_outputs());
    let mut t_row = Vec::with_capacity(nwd);
    let mut z_off = 0;
    for b in &up.blocks {
        match *b {
            Block::Full { .. } => t_row.extend(std::iter::repeat_n(None, b.w_dim())),
            _ => t_row.extend((0..b.w_dim()).map(|c| Some(z_off + c))),
        }
        z_off += b.z_dim();
    }
    let nout = nzd + up.nz + up.ny;
    DMatrix::from_fn(nout, nout + nwd, |i, j| {
        if i == j || (j >= nout && t_row[j - nout] == Some(i)) {
            1.0
        } else {
            0.0
        }
    })
}

/// The fits of one D-step and what they promise.
struct Fits {
    scalings: ChannelScalings,
    /// G fits (all `None` in a complex D-step).
    g: GScalings,
    /// The level β of [`scaled_sigma`] and [`scaled_plant`]: the μ peak in a
    /// mixed step, 1 in a complex one (whose γ bounds μ directly).
    level: f64,
    /// Largest log error of the D fits, weighted by μ(ω)/μ_peak.
    log_error: f64,
    /// Peak over the grid of the current loop scaled by the fits
    /// ([`scaled_sigma`]).
    scaled_peak: f64,
    /// Reweighting passes used.
    passes: usize,
    /// The D-K objective of the loop these fits were made for: the sweep's
    /// μ peak, or in a full-G step the peak of the bound its fitted D allows
    /// with the best G at each point (an upper bound of the mixed μ).
    objective: f64,
    /// Where the objective peaks [rad/s].
    objective_omega: f64,
}

/// Relative excess over the μ peak that the fitted scaled loop may have
/// before the D-step reweights the fit (the K-step's γ then stays within
/// about this much of the μ peak it starts from).
const FIT_SLACK: f64 = 0.05;
/// Reweighting passes of a D-step.
const FIT_PASSES: usize = 6;

/// Candidate G-bump centres: 3 per decade over the μ grid `omega`.
fn g_candidates(omega: &[f64]) -> Vec<f64> {
    let (lo, hi) = omega
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    let n = ((hi / lo).log10() * 3.0).ceil().max(1.0) as usize + 1;
    crate::freqresp::log_grid(lo, hi, n)
}

/// What a D-step works on: the previous loop's sweep and responses on the
/// D-step's grid, the G candidates, the real-block structure and μ options
/// of the consistent G, and whether the loop is the starting controller's.
#[derive(Clone, Copy)]
struct DStepInput<'a> {
    up: &'a UncertainLft,
    sw: &'a MuSweep,
    responses: &'a [crate::mu::CMatrix],
    omega: &'a [f64],
    candidates: &'a [f64],
    dstep_mu: (&'a crate::mu::BlockStructure, &'a MuOptions),
    /// The D-step on the starting controller's loop.
    first: bool,
}

/// D-step: fits every channel's scaling magnitude (and in a mixed step its
/// G), weighted by μ(ω)/μ_peak, then checks the fitted scaled loop
/// ([`scaled_sigma`] at level β₀ = μ peak) over the grid and, where it
/// exceeds the μ peak by more than [`FIT_SLACK`], multiplies the weight of
/// those frequencies by 10 and fits again (at most [`FIT_PASSES`] passes; the
/// fits with the lowest scaled peak are kept). A misfit where μ is small is
/// harmless until it lifts the scaled loop above the μ peak: that is what the
/// K-step's γ sees.
fn fit_scalings(input: &DStepInput<'_>, opts: &DkOptions) -> Fits {
    if opts.d_step == DStep::MixedFullG {
        return fit_scalings_full_g(input, opts);
    }
    let DStepInput {
        up,
        sw,
        responses,
        omega,
        candidates,
        first,
        ..
    } = *input;
    let peak = sw.peak_upper().max(1e-300);
    let level = match opts.d_step {
        DStep::Complex => 1.0,
        _ => peak,
    };
    let base: Vec<f64> = sw.upper.iter().map(|u| (u / peak).max(1e-3)).collect();
    let mut weights = base.clone();
    let mags: Vec<Vec<Vec<f64>>> = sw.scalings.iter().map(|s| s.channel_magnitudes()).collect();
    // Young's g at level β₀ is G'/β₀ (G' the certificate's, level-free)
    let gvals: Vec<Vec<Vec<f64>>> = sw.scalings.iter().map(|s| s.channel_g()).collect();
    let target = peak * (1.0 + FIT_SLACK);
    let mut best: Option<Fits> = None;
    let mut best_theta = Vec::new();
    for pass in 1..=FIT_PASSES {
        let (ds, theta) = fit_channels(up, &mags, omega, &weights, opts.fit_order);
        let err = fit_log_error(&ds, &mags, omega, &base);
        let gs: GScalings = up
            .blocks
            .iter()
            .enumerate()
            .map(|(i, b)| match (*b, opts.d_step) {
                (Block::Full { .. }, _) => BlockG::Channels(vec![None]),
                // (a full-G step's D fits are the complex step's; its G
                // comes after, in fit_scalings_full_g)
                (_, DStep::Complex | DStep::MixedFullG) => BlockG::Channels(vec![None; b.z_dim()]),
                (_, DStep::Mixed) => BlockG::Channels(
                    (0..b.z_dim())
                        .map(|c| {
                            let g: Vec<f64> = gvals.iter().map(|gk| gk[i][c] / peak).collect();
                            g_scaling::fit_odd(omega, &g, &weights, candidates, opts.g_fit_order)
                        })
                        .collect(),
                ),
            })
            .collect();
        let sig = scaled_sigma(up, (&ds, &gs), level, responses, omega);
        let scaled_peak = sig.iter().cloned().fold(0.0, f64::max);
        if best.as_ref().is_none_or(|b| scaled_peak < b.scaled_peak) {
            best_theta = theta;
            best = Some(Fits {
                scalings: ds,
                g: gs,
                level,
                log_error: err,
                scaled_peak,
                passes: pass,
                objective: peak,
                objective_omega: omega[sw.peak_index],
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
    let mut best = best.expect("at least one pass");
    if opts.d_step == DStep::Complex {
        let floor = match first {
            true => FIRST_REFINE_SCALE_FLOOR,
            false => REFINE_SCALE_FLOOR,
        };
        let ds = refine_complex_fits(up, &best_theta, (responses, omega), &sw.upper, floor);
        let sig = scaled_sigma(up, (&ds, &best.g), level, responses, omega);
        let scaled_peak = sig.iter().cloned().fold(0.0, f64::max);
        if scaled_peak < best.scaled_peak {
            best.log_error = fit_log_error(&ds, &mags, omega, &base);
            best.scalings = ds;
            best.scaled_peak = scaled_peak;
        }
    }
    best
}

/// The D-step of [`DStep::MixedFullG`]: the complex D-step's D fits
/// ([`fit_scalings`]), then on the real blocks the G that is best with those
/// D at each point ([`consistent_g`]). Its peak β_c is the step's objective
/// (an upper bound of the mixed μ that the fitted D certify, at most the
/// complex fitted peak since G = 0 is among the G's). The K-step's level is
/// β₁ = 1.01 β_c, where every point's consistent G is strictly feasible; the
/// matrix G of each real block is fitted to the consistent G'/β₁ by least
/// squares and then refined against the scaled bound itself
/// ([`refine_block_g`]).
fn fit_scalings_full_g(input: &DStepInput<'_>, opts: &DkOptions) -> Fits {
    let DStepInput {
        up,
        responses,
        omega,
        candidates,
        dstep_mu,
        ..
    } = *input;
    let complex = DkOptions {
        d_step: DStep::Complex,
        ..opts.clone()
    };
    let mut fits = fit_scalings(input, &complex);
    let scaled: Vec<crate::mu::CMatrix> = omega
        .iter()
        .zip(responses)
        .map(|(&w, n)| d_scaled(up, &fits.scalings, w, n, 1.0))
        .collect();
    let cons = consistent_g(&scaled, dstep_mu);
    let cpeak = cons.iter().flatten().map(|r| r.value).fold(0.0, f64::max);
    if cpeak <= 0.0 {
        return fits;
    }
    let level = 1.01 * cpeak;
    let weights: Vec<f64> = cons
        .iter()
        .map(|c| c.as_ref().map_or(1.0, |c| (c.value / cpeak).max(1e-3)))
        .collect();
    let gs: GScalings = up
        .blocks
        .iter()
        .enumerate()
        .map(|(i, b)| match *b {
            Block::Full { .. } => BlockG::Channels(vec![None]),
            _ => {
                let k = b.z_dim();
                let targets: Vec<crate::mu::CMatrix> = cons
                    .iter()
                    .map(|r| match r {
                        Some(r) => &r.scalings.g[i] / num_complex::Complex64::new(level, 0.0),
                        None => crate::mu::CMatrix::zeros(k, k),
                    })
                    .collect();
                BlockG::Matrix(g_scaling::fit_hermitian(
                    omega,
                    &targets,
                    &weights,
                    candidates,
                    opts.g_fit_order,
                ))
            }
        })
        .collect();
    let gs = refine_block_g(up, gs, &cons, (&scaled, omega), level);
    let sig = scaled_sigma(up, (&fits.scalings, &gs), level, responses, omega);
    fits.g = gs;
    fits.level = level;
    fits.scaled_peak = sig.iter().cloned().fold(0.0, f64::max);
    fits.objective = cpeak;
    fits.objective_omega = cons
        .iter()
        .zip(omega)
        .filter_map(|(c, &w)| c.as_ref().map(|c| (c.value, w)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(omega[0], |(_, w)| w);
    fits
}

/// Whether the iteration has stalled: the best objective of the last
/// `patience` iterations is not `min_improvement` below the best of the
/// iterations before them (never before `patience` K-steps). Public so that
/// the integration tests can check the stopping rule on its own.
pub fn stalled(iterations: &[DkIteration], patience: usize, min_improvement: f64) -> bool {
    let n = iterations.len();
    if n <= patience {
        return false;
    }
    let best = |its: &[DkIteration]| its.iter().map(|i| i.mu_peak).fold(f64::INFINITY, f64::min);
    best(&iterations[n - patience..]) >= best(&iterations[..n - patience]) * (1.0 - min_improvement)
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
/// (`interrupted`), otherwise [`MusynError::Cancelled`].
pub fn dk_iteration(
    up: &UncertainLft,
    k0: &StateSpace,
    opts: &DkOptions,
    observer: &dyn DkObserver,
    cancel: &std::sync::atomic::AtomicBool,
    keep_best: bool,
) -> Result<DkRun, MusynError> {
    let dk = DkSetup::new(up, opts, cancel)?;
    let finish = |best: (f64, StateSpace, usize), iterations: Vec<DkIteration>, interrupted| {
        let (mu_peak, controller, best) = best;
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
    let mut swept = dk.sweep(k0, true)?;
    let (peak0, peak0_w) = dk.objective(&swept);
    let mut iterations = vec![DkIteration {
        iteration: 0,
        gamma: up.nominal_norm(k0)?.1,
        mu_peak: peak0,
        mu_peak_hz: peak0_w / (2.0 * std::f64::consts::PI),
        controller_order: k0.nstates(),
        fit_log_error: 0.0,
        fit_scaled_peak: 0.0,
        fit_passes: 0,
        scaled_peak_hz: None,
        seconds: DkSeconds {
            mu: t_mu.elapsed().as_secs_f64(),
            ..Default::default()
        },
    }];
    observer.dk_iteration(&iterations[0]);
    let mut best = (peak0, k0.clone(), 0usize);
    for it in 1..=opts.max_iterations {
        let (record, k, next) = match dk.k_step(it, swept) {
            Ok(x) => x,
            Err(MusynError::Cancelled) if keep_best => return Ok(finish(best, iterations, true)),
            Err(e) => return Err(e),
        };
        let peak = record.mu_peak;
        observer.dk_iteration(&record);
        iterations.push(record);
        swept = next;
        if peak < best.0 {
            best = (peak, k, it);
        }
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            if keep_best {
                return Ok(finish(best, iterations, true));
            }
            return Err(MusynError::Cancelled);
        }
        if stalled(&iterations, opts.patience.max(1), opts.min_improvement) {
            break;
        }
    }
    Ok(finish(best, iterations, false))
}

/// One controller's loop as the iteration holds it: its μ sweep, the frequency
/// responses it was computed from and, for an eager (full-G) D-step, the fits of
/// that loop with their time.
struct Swept {
    sweep: MuSweep,
    responses: Vec<crate::mu::CMatrix>,
    dstep: Option<(Fits, f64)>,
}

/// What every step of one D-K iteration shares: the LFT, the options, the μ
/// structures and options of the sweeps and the D-step, the grids.
struct DkSetup<'a> {
    up: &'a UncertainLft,
    opts: &'a DkOptions,
    /// The mixed RP structure (what the full-G D-step certifies against).
    real_structure: crate::mu::BlockStructure,
    /// The structure of the sweeps: complexified for complex and full-G steps.
    structure: crate::mu::BlockStructure,
    /// The sweeps' μ options: the upper bound and its scalings only.
    mu: MuOptions,
    /// The D-step's own μ options (the mixed bound of a full-G step).
    g_mu: MuOptions,
    candidates: Vec<f64>,
    /// The analysis grid widened by two decades at each end.
    omega: Vec<f64>,
    cancel: &'a std::sync::atomic::AtomicBool,
    /// A full-G step's objective is the bound its own fits certify (the consistent G
    /// of the fitted D), so its D-step runs right after each sweep; the others fit at
    /// the start of the next K-step.
    eager: bool,
}

impl<'a> DkSetup<'a> {
    fn new(
        up: &'a UncertainLft,
        opts: &'a DkOptions,
        cancel: &'a std::sync::atomic::AtomicBool,
    ) -> Result<Self, MusynError> {
        // the sweep of a full-G step is the complex one (its D fits); the real
        // structure then carries the consistent G
        let real_structure = up.rp_structure()?;
        let structure = match opts.d_step {
            DStep::Complex | DStep::MixedFullG => real_structure.complexified(),
            DStep::Mixed => real_structure.clone(),
        };
        // the D-step needs only the upper bound and its scalings
        let mu = MuOptions {
            scalings: match opts.d_step {
                DStep::Complex | DStep::MixedFullG => UpperScalings::Diagonal,
                DStep::Mixed => UpperScalings::DiagonalMixed,
            },
            lower_bound: false,
            ..opts.mu.clone()
        };
        let g_mu = MuOptions {
            lower_bound: false,
            ..opts.mu.clone()
        };
        Ok(DkSetup {
            up,
            opts,
            real_structure,
            structure,
            mu,
            g_mu,
            candidates: g_candidates(&opts.omega),
            // The fitted scalings act at every frequency, so the D-step also looks
            // two decades beyond each end of the grid (4 points per decade): without
            // them the fits extrapolate, and the scaled plant's peak can sit at DC or
            // at ω → ∞ (the mass loop's feedthrough), far from the μ peak.
            omega: extended_grid(&opts.omega),
            cancel,
            eager: opts.d_step == DStep::MixedFullG,
        })
    }

    /// The D-step on a swept loop (`first`: the starting controller's), with its time.
    fn dstep(&self, sweep: &MuSweep, responses: &[crate::mu::CMatrix], first: bool) -> (Fits, f64) {
        let t = std::time::Instant::now();
        let input = DStepInput {
            up: self.up,
            sw: sweep,
            responses,
            omega: &self.omega,
            candidates: &self.candidates,
            dstep_mu: (&self.real_structure, &self.g_mu),
            first,
        };
        let f = fit_scalings(&input, self.opts);
        (f, t.elapsed().as_secs_f64())
    }

    /// The μ sweep of `k`'s loop, with the eager D-step (`first`: `k` is the
    /// starting controller).
    fn sweep(&self, k: &StateSpace, first: bool) -> Result<Swept, MusynError> {
        let ctl = SweepControl {
            progress: None,
            cancel: Some(self.cancel),
        };
        let responses = crate::mu::freq_responses(&self.up.closed_loop(k)?, &self.omega)?;
        let sweep = mu_sweep_responses(&responses, &self.omega, &self.structure, &self.mu, &ctl)?;
        let dstep = self.eager.then(|| self.dstep(&sweep, &responses, first));
        Ok(Swept {
            sweep,
            responses,
            dstep,
        })
    }

    /// The objective of a swept loop and where it peaks (rad/s): the fits' bound
    /// after an eager D-step, else the sweep's upper bound.
    fn objective(&self, s: &Swept) -> (f64, f64) {
        s.dstep.as_ref().map_or(
            (s.sweep.peak_upper(), self.omega[s.sweep.peak_index]),
            |d| (d.0.objective, d.0.objective_omega),
        )
    }

    /// K-step `it` from the loop `prev`: the D-step (unless eager), the H∞ synthesis
    /// on the scaled plant, and the sweep of the new controller's loop.
    fn k_step(
        &self,
        it: usize,
        prev: Swept,
    ) -> Result<(DkIteration, StateSpace, Swept), MusynError> {
        let up = self.up;
        let (dstep, fit_s) = match prev.dstep {
            Some(d) => d,
            None => self.dstep(&prev.sweep, &prev.responses, it == 1),
        };
        let ds = &dstep.scalings;
        let t = std::time::Instant::now();
        let level = dstep.level;
        let pd = scaled_plant(up, (ds, &dstep.g), level)?;
        // The scaled plants carry D fits spanning decades (and in a mixed step the G
        // filters), so their Riccati solutions are solved only to a relative residual
        // of ~1e-8 at γ near the optimum: the default acceptance of 1e-8 then rejects
        // feasible γ (measured: γ 1.81 returned where the previous controller already
        // reached 0.99). 1e-6 accepts them; every controller is still verified by its
        // closed-loop norm (`verify_tol`), which is what γ promises.
        let hopts = crate::hinfsyn::HinfOptions {
            gamma_rel_tol: self.opts.gamma_tol,
            riccati_tol: 1e-6,
            ..Default::default()
        };
        let syn = crate::hinfsyn::hinfsyn(&pd, up.ny, up.nu, &hopts).map_err(|e| {
            MusynError::Synthesis {
                iteration: it,
                source: e,
            }
        })?;
        // The synthesis verified ‖F_l(P_D, K)‖∞ itself: its peak is the scaled loop's.
        let scaled_peak_hz =
            Some(syn.info.closed_loop_norm.peak_frequency / (2.0 * std::f64::consts::PI));
        let k = syn.controller;
        let synthesis_s = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let next = self.sweep(&k, false)?;
        let (peak, peak_w) = self.objective(&next);
        let mu_s = t.elapsed().as_secs_f64();
        let record = DkIteration {
            iteration: it,
            gamma: syn.gamma * level,
            mu_peak: peak,
            mu_peak_hz: peak_w / (2.0 * std::f64::consts::PI),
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
        };
        Ok((record, k, next))
    }
}
