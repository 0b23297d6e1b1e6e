//! Matrix G fits refined against the bound they must certify.
//!
//! A least-squares fit of the pointwise optimal `G(ω)` ([`super::g_scaling::fit_hermitian`]) is
//! a poor K-step start: the optimal G is large and steep where channels are
//! nearly unused, an error there costs nothing, and a small error where the
//! bound is active costs a lot. What the K-step needs is the *scaled loop*:
//! with `A_ω = D(jω) N(jω) D(jω)⁻¹` (the fitted D) and Young's form at the
//! level β,
//!
//! ```text
//! σ̄((A_ω/β − jΓ(ω))(I + Γ²)^{-1/2}) ≤ 1  ⇔  H_ω = A_ω*A_ω + jβ(Γ A_ω − A_ω*Γ) ≤ β² I.
//! ```
//!
//! `H_ω` is affine in the fit's coefficients `(S_k, Q_k)` (poles fixed), so
//! `λ_max(H_ω)` is convex in them, and so is its maximum over the grid. We
//! minimise the soft maximum over the grid of `λ_max(H_ω)/c_ω`, with `c_ω` a
//! per-point scale (the best bound any G reaches there with this D, floored
//! at half the peak: the fit is pushed to be uniformly close to the best it
//! can be where the bound is large, and merely below it elsewhere), by
//! L-BFGS at decreasing temperatures. With `H = V Λ V*` and soft-max weights
//! `π` over all points and eigenvalues, `W_ω = V diag(π) V*/c_ω` and
//!
//! ```text
//! ∂/∂Γ_ω = Z_ω = jβ(A_ω W_ω − W_ω A_ω*)   (Hermitian; its block-diagonal parts),
//! ∂/∂S_k = Σ_ω b_k(ω) Re Z_ω,   ∂/∂Q_k = Σ_ω e_k(ω) Im Z_ω,   ∂/∂Q₀ = Σ_ω Im Z_ω,
//! ```
//!
//! `b_k = 2p_kω/(p_k² + ω²)`, `e_k = 2p_k²/(p_k² + ω²)` the fit's basis.

use faer::{c64, Mat, Side};
use nalgebra::DMatrix;
use rayon::prelude::*;

use super::g_scaling::MatrixGFit;
use crate::minimax::{minimize_peak, soft_max, sum_gradients, Evaluation};

/// One grid point of [`refine_matrix_g`].
#[derive(Debug, Clone)]
pub struct GridPoint {
    /// Frequency [rad/s].
    pub omega: f64,
    /// The D-scaled closed loop `A_ω` (rows z, columns w; blocks with G at
    /// equal row and column offsets).
    pub a: crate::mu::CMatrix,
    /// The scale `c_ω > 0` the point's `λ_max(H_ω)` is divided by.
    pub scale: f64,
}

/// Precomputed data of one point: square-padded `A`, `A*A`. Public, with
/// [`pack`], [`unpack`] and [`evaluate`], so that the integration tests can
/// check the objective's gradient against finite differences.
pub struct Prepared {
    /// Frequency [rad/s].
    pub omega: f64,
    /// `A_ω`, padded with zeros to a square.
    pub a: Mat<c64>,
    /// `A*A`.
    pub ata: Mat<c64>,
    /// `1/c_ω`.
    pub inv_scale: f64,
}

/// Coefficient layout: per block `Q₀`, then per pole `S_k` and `Q_k`, n²
/// each (full matrices; the gradient stays symmetric resp. antisymmetric, so
/// the iterates do too).
pub fn pack(fits: &[(usize, MatrixGFit)]) -> Vec<f64> {
    let mut x = Vec::new();
    for (_, f) in fits {
        x.extend(f.skew0.iter());
        for (s, q) in f.sym.iter().zip(&f.skew) {
            x.extend(s.iter());
            x.extend(q.iter());
        }
    }
    x
}

/// Writes the coefficients `x` (laid out as by [`pack`]) into `fits`.
pub fn unpack(x: &[f64], fits: &mut [(usize, MatrixGFit)]) {
    let mut at = 0;
    for (_, f) in fits.iter_mut() {
        let n = f.size();
        f.skew0 = DMatrix::from_column_slice(n, n, &x[at..at + n * n]);
        at += n * n;
        for (s, q) in f.sym.iter_mut().zip(f.skew.iter_mut()) {
            *s = DMatrix::from_column_slice(n, n, &x[at..at + n * n]);
            at += n * n;
            *q = DMatrix::from_column_slice(n, n, &x[at..at + n * n]);
            at += n * n;
        }
    }
}

/// The soft maximum of `λ_i(H_ω)/c_ω` over the points and eigenvalues at
/// level `beta` and temperature `tau`, with its gradient in the coefficients
/// when `want_grad`.
pub fn evaluate(
    pts: &[Prepared],
    fits: &[(usize, MatrixGFit)],
    beta: f64,
    tau: f64,
    want_grad: bool,
) -> Evaluation {
    let nparams: usize = fits
        .iter()
        .map(|(_, f)| (1 + 2 * f.poles.len()) * f.size().pow(2))
        .sum();
    // per point: its eigenvalues / c and vectors
    let eig: Vec<(Vec<f64>, Mat<c64>)> = pts
        .par_iter()
        .map(|p| {
            let mut h = p.ata.clone();
            for (off, f) in fits {
                let n = f.size();
                let g = f.value(p.omega);
                let g = Mat::<c64>::from_fn(n, n, |i, j| c64::new(g[(i, j)].re, g[(i, j)].im));
                // jβ(Γ A − A* Γ) on the block's rows (Γ A) and columns (A* Γ)
                let ga = &g * p.a.as_ref().subrows(*off, n);
                let jb = c64::new(0.0, beta);
                for i in 0..n {
                    for j in 0..h.ncols() {
                        let v = jb * ga[(i, j)];
                        h[(off + i, j)] += v;
                        h[(j, off + i)] += v.conj();
                    }
                }
            }
            let e = h
                .self_adjoint_eigen(Side::Lower)
                .expect("Hermitian eigendecomposition");
            let lam: Vec<f64> = (0..h.nrows()).map(|i| e.S()[i].re * p.inv_scale).collect();
            (lam, e.U().to_owned())
        })
        .collect();
    let lams: Vec<Vec<f64>> = eig.iter().map(|(l, _)| l.clone()).collect();
    let (peak, soft, sum) = soft_max(&lams, tau);
    if !want_grad {
        return Evaluation::without_gradient(soft, peak);
    }
    let grads: Vec<Vec<f64>> = pts
        .par_iter()
        .zip(&eig)
        .map(|(p, (l, u))| {
            let mut g = vec![0.0; nparams];
            // W = U diag(π) U* / c, only the columns with weight
            let m = u.nrows();
            let mut uw = u.clone();
            for (j, &lj) in l.iter().enumerate() {
                let pi = ((lj - peak) / tau).exp() / sum * p.inv_scale;
                for i in 0..m {
                    uw[(i, j)] *= c64::new(pi, 0.0);
                }
            }
            let w = &uw * u.adjoint();
            let mut at = 0;
            for (off, f) in fits {
                let n = f.size();
                // Z = jβ(A W − W A*) on the block: rows and columns off..off+n
                let aw = p.a.as_ref().subrows(*off, n) * w.as_ref().subcols(*off, n);
                let jb = c64::new(0.0, beta);
                let z = Mat::<c64>::from_fn(n, n, |i, j| jb * (aw[(i, j)] - aw[(j, i)].conj()));
                for j in 0..n {
                    for i in 0..n {
                        g[at + i + j * n] += z[(i, j)].im;
                    }
                }
                at += n * n;
                for &pk in &f.poles {
                    let den = pk * pk + p.omega * p.omega;
                    let (b, e) = (2.0 * pk * p.omega / den, 2.0 * pk * pk / den);
                    for j in 0..n {
                        for i in 0..n {
                            g[at + i + j * n] += b * z[(i, j)].re;
                            g[at + n * n + i + j * n] += e * z[(i, j)].im;
                        }
                    }
                    at += 2 * n * n;
                }
            }
            g
        })
        .collect();
    Evaluation {
        soft,
        peak,
        grad: sum_gradients(grads, nparams),
    }
}

/// Refines the coefficients of the matrix G fits `fits` (each with the row
/// and column offset of its block in the points' `A`) at level `beta`, poles
/// fixed, by L-BFGS on the soft maximum of `λ_max(H_ω)/c_ω` at relative
/// temperatures 1e-1, 1e-2, 1e-3 (`iters` steps each). Keeps the best
/// coefficients seen by the exact maximum; returns that maximum
/// (`max_ω λ_max(H_ω)/c_ω`) before and after.
pub fn refine_matrix_g(
    points: &[GridPoint],
    fits: &mut [(usize, MatrixGFit)],
    beta: f64,
    iters: usize,
) -> (f64, f64) {
    let pts: Vec<Prepared> = points
        .iter()
        .map(|p| {
            let (r, c) = p.a.shape();
            let m = r.max(c);
            let a = Mat::<c64>::from_fn(m, m, |i, j| {
                if i < r && j < c {
                    let v = p.a[(i, j)];
                    c64::new(v.re, v.im)
                } else {
                    c64::new(0.0, 0.0)
                }
            });
            let ata = a.adjoint() * &a;
            Prepared {
                omega: p.omega,
                a,
                ata,
                inv_scale: 1.0 / p.scale,
            }
        })
        .collect();
    let eval = |x: &[f64], tau: f64, want_grad: bool| {
        let mut work = fits.to_vec();
        unpack(x, &mut work);
        evaluate(&pts, &work, beta, tau, want_grad)
    };
    let (start, best_peak, best_x) =
        minimize_peak(pack(fits), (&[1e-1, 1e-2, 1e-3], iters), eval, |_| ());
    unpack(&best_x, fits);
    (start, best_peak)
}
