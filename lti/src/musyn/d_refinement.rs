//! D fits refined against the scaled loop they produce.
//!
//! The D-step fits each channel's scaling magnitude by least squares in log
//! magnitude ([`super::rational_fit`]). What the K-step sees, though, is the previous
//! loop scaled by the fits, `B_ω = D(jω) N(jω) D(jω)⁻¹`, whose peak bounds
//! its γ: a log error where the loop does not care costs nothing, a small one
//! where it is sensitive costs a lot, and a channel's optimal scaling can be
//! steep and ill-determined where the loop barely uses it. So the fits'
//! parameters `θ_c = (ln k, ln z_i, ln p_i)` are refined, poles and zeros
//! kept real and inside their bounds (stable, minimum phase), against the
//! soft maximum over the grid of `λ_i(B_ω* B_ω)/c_ω²` ([`crate::minimax`]),
//! with `c_ω` the point's μ upper bound floored at half the peak (the fitted
//! loop is pushed towards the pointwise optimum where μ is large and merely
//! below it elsewhere, as the matrix-G refinement does).
//!
//! For a diagonal positive `D` (the phase of a scalar `d(jω)` cancels between
//! the rows and columns it scales) and a singular triple `B v = σ u`,
//! `∂σ²/∂ln|d_c| = 2σ²(‖u_{rows(c)}‖² − ‖v_{cols(c)}‖²)`, and the chain rule
//! through [`super::rational_fit::log_magnitude_gradient`] gives `∂/∂θ_c`. The loop
//! is factored once per point (`N = L R`, its numerical rank), so each
//! evaluation needs only a QR of `D_z L` and an r×r eigenproblem.

use faer::{c64, Mat, Side};
use rayon::prelude::*;

use super::rational_fit::{log_magnitude, log_magnitude_gradient};
use crate::minimax::{minimize_peak, soft_max, sum_gradients, Evaluation};
use crate::rank::LowRank;

/// One grid point of [`refine_d_fits`].
#[derive(Debug, Clone)]
pub struct DPoint {
    /// Frequency [rad/s].
    pub omega: f64,
    /// The unscaled closed loop `N(jω)` (rows z, columns w).
    pub n: crate::mu::CMatrix,
    /// The scale `c_ω² > 0` the point's eigenvalues are divided by.
    pub scale: f64,
}

/// One scaled channel: the rows (z) and columns (w) of `N` its scaling
/// `d(s)` multiplies resp. divides, and the parameters of its fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledChannel {
    /// Row indices of `N` scaled by `|d|`.
    pub rows: Vec<usize>,
    /// Column indices of `N` scaled by `1/|d|`.
    pub cols: Vec<usize>,
    /// `(ln k, ln z₁..ₙ, ln p₁..ₙ)` of the fit ([`super::rational_fit::from_parameters`]).
    pub theta: Vec<f64>,
}

/// A point's loop in factored form `N = L R` ([`crate::rank::LowRank`],
/// truncated at relative 1e-13: the beam's loop has rank ~20 of ~50, and
/// `B = D_z L R D_w⁻¹` then has its singular values from an r×r problem).
/// Public, with [`prepare`], [`pack`], [`unpack`] and [`evaluate`], so that
/// the integration tests can check the objective's gradient against finite
/// differences.
pub struct Prepared {
    omega: f64,
    loop_: LowRank,
    inv_scale: f64,
}

/// The factored loops of `points`.
pub fn prepare(points: &[DPoint]) -> Vec<Prepared> {
    points
        .par_iter()
        .map(|p| {
            let n = Mat::<c64>::from_fn(p.n.nrows(), p.n.ncols(), |i, j| {
                c64::new(p.n[(i, j)].re, p.n[(i, j)].im)
            });
            Prepared {
                omega: p.omega,
                loop_: LowRank::new(n.as_ref(), 1e-13).expect("SVD of the loop response"),
                inv_scale: 1.0 / p.scale,
            }
        })
        .collect()
}

/// The parameters of every channel's fit, in channel order.
pub fn pack(channels: &[ScaledChannel]) -> Vec<f64> {
    channels
        .iter()
        .flat_map(|c| c.theta.iter().copied())
        .collect()
}

/// Writes the parameters `x` (laid out as by [`pack`]) into the channels' fits.
pub fn unpack(x: &[f64], channels: &mut [ScaledChannel]) {
    let mut at = 0;
    for c in channels {
        let k = c.theta.len();
        c.theta.copy_from_slice(&x[at..at + k]);
        at += k;
    }
}

/// At one point for log magnitudes `ell` per channel: `B = D N D⁻¹ = Q C`
/// with `Q` (orthonormal columns) from the QR of `D_z L` and `C = R₁ R D_w⁻¹`.
fn factored(p: &Prepared, channels: &[ScaledChannel], ell: &[f64]) -> (Mat<c64>, Mat<c64>) {
    let (nz, nw) = (p.loop_.rows(), p.loop_.cols());
    let mut dz = vec![1.0; nz];
    let mut dw = vec![1.0; nw];
    for (c, &l) in channels.iter().zip(ell) {
        let m = l.exp();
        c.rows.iter().for_each(|&r| dz[r] = m);
        c.cols.iter().for_each(|&k| dw[k] = 1.0 / m);
    }
    let (qr, c) = p.loop_.scaled(&dz, &dw);
    (qr.compute_thin_Q(), c)
}

/// The soft maximum of `λ_i(B_ω* B_ω)/c_ω²` over the points and eigenvalues
/// at temperature `tau`, with its gradient in the parameters when `want_grad`.
pub fn evaluate(
    pts: &[Prepared],
    channels: &[ScaledChannel],
    tau: f64,
    want_grad: bool,
) -> Evaluation {
    // per point: eigenvalues of C C* / c² (those of B B*) and vectors, Q, C
    type PointEig = (Vec<f64>, Mat<c64>, (Mat<c64>, Mat<c64>));
    let eig: Vec<PointEig> = pts
        .par_iter()
        .map(|p| {
            let ell: Vec<f64> = channels
                .iter()
                .map(|c| log_magnitude(&c.theta, p.omega))
                .collect();
            let (q, c) = factored(p, channels, &ell);
            let cc = &c * c.adjoint();
            let e = cc
                .self_adjoint_eigen(Side::Lower)
                .expect("Hermitian eigendecomposition");
            let lam: Vec<f64> = (0..cc.nrows())
                .map(|i| e.S()[i].re.max(0.0) * p.inv_scale)
                .collect();
            (lam, e.U().to_owned(), (q, c))
        })
        .collect();
    let lams: Vec<Vec<f64>> = eig.iter().map(|(l, _, _)| l.clone()).collect();
    let (peak, soft, sum) = soft_max(&lams, tau);
    if !want_grad {
        return Evaluation::without_gradient(soft, peak);
    }
    let nparams: usize = channels.iter().map(|c| c.theta.len()).sum();
    let per_point: Vec<Vec<f64>> = pts
        .par_iter()
        .zip(&eig)
        .map(|(p, (l, y, (q, c)))| {
            let mut g = vec![0.0; nparams];
            // ∂soft/∂ln|d_c| at this point: with u = Q y and σv = C* y,
            // ∂λ/∂ln|d_c| = 2(λ‖u_rows‖² − ‖(C* y)_cols‖²)
            let mut dl = vec![0.0; channels.len()];
            for (j, &lj) in l.iter().enumerate() {
                let pi = ((lj - peak) / tau).exp() / sum;
                if pi < 1e-16 {
                    continue;
                }
                let yj = y.as_ref().col(j);
                let u = q * yj;
                let cy = c.adjoint() * yj;
                let lam = lj / p.inv_scale;
                for (k, ch) in channels.iter().enumerate() {
                    let rows: f64 = ch.rows.iter().map(|&r| u[r].norm_sqr()).sum();
                    let cols: f64 = ch.cols.iter().map(|&i| cy[i].norm_sqr()).sum();
                    dl[k] += pi * p.inv_scale * 2.0 * (lam * rows - cols);
                }
            }
            let mut at = 0;
            for (ch, d) in channels.iter().zip(&dl) {
                let row = log_magnitude_gradient(&ch.theta, p.omega);
                for (gi, ri) in g[at..at + row.len()].iter_mut().zip(&row) {
                    *gi += d * ri;
                }
                at += row.len();
            }
            g
        })
        .collect();
    Evaluation {
        soft,
        peak,
        grad: sum_gradients(per_point, nparams),
    }
}

/// Refines the D fits `channels` against the loops `points` (see the module
/// doc), at most `iters` L-BFGS steps at each relative temperature of
/// `temperatures` ([`minimize_peak`]), each corner's log kept in `corners`
/// (the fit's [`super::rational_fit::corner_bounds`]). Returns the
/// exact `max_ω λ_max(B_ω*B_ω)/c_ω²` before and after; `channels` hold the
/// best parameters seen.
pub fn refine_d_fits(
    points: &[DPoint],
    channels: &mut [ScaledChannel],
    corners: (f64, f64),
    (temperatures, iters): (&[f64], usize),
) -> (f64, f64) {
    let pts = prepare(points);
    let layout: Vec<usize> = channels.iter().map(|c| c.theta.len()).collect();
    let eval = |x: &[f64], tau: f64, want_grad: bool| {
        let mut work = channels.to_vec();
        unpack(x, &mut work);
        evaluate(&pts, &work, tau, want_grad)
    };
    // corners inside their bounds; the gains are free
    let project = |x: &mut [f64]| {
        let mut at = 0;
        for &k in &layout {
            for v in &mut x[at + 1..at + k] {
                *v = v.clamp(corners.0, corners.1);
            }
            at += k;
        }
    };
    let (start, best, best_x) = minimize_peak(pack(channels), (temperatures, iters), eval, project);
    unpack(&best_x, channels);
    (start, best)
}
