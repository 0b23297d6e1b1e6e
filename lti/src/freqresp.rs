//! Frequency response `G(jω) = C (jωI − A)⁻¹ B + D` and its largest singular
//! value σ̄(G(jω)) on a frequency grid.
//!
//! Method: balance the realization ([`StateSpace::balance`]: an exact diagonal
//! similarity of powers of two), then
//! reduce it once to upper Hessenberg form `H = Qᵀ T⁻¹ A T Q` (O(n³)). Then for
//! each ω the shifted system `(jωI − H) X = Qᵀ T⁻¹ B` is Hessenberg, solved by
//! Gaussian elimination with adjacent-row partial pivoting in O(n²) per right
//! hand side, and `G(jω) = (C T Q) X + D`. For 230 states × 500 frequencies
//! this is ~ 500·n² complex flops instead of 500·n³.
//!
//! The elimination is backward stable for the balanced matrix (growth is at
//! most linear for Hessenberg matrices with partial pivoting), so the error in
//! `G(jω)` is ~ n·eps·cond(jωI − H)·‖G‖.

use crate::dense;
use crate::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// `n` logarithmically spaced points from `10^lo` to `10^hi` (both ends
/// included), as MATLAB/numpy `logspace`.
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    log_grid(10f64.powf(lo), 10f64.powf(hi), n)
}

/// `n` points from `lo` to `hi` (both > 0, ends included), equally spaced in
/// log: the one frequency grid of the workspace (μ sweeps, Fig. 14–16, the
/// weights' Bode plots). `n = 0` gives no point, `n = 1` gives `lo`.
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![lo],
        _ => {
            let (a, b) = (lo.ln(), hi.ln());
            (0..n)
                .map(|k| (a + (b - a) * k as f64 / (n - 1) as f64).exp())
                .collect()
        }
    }
}

/// A system prepared for repeated frequency-response evaluation (the
/// Hessenberg form is computed once in [`FreqEvaluator::new`]).
#[derive(Debug, Clone)]
pub struct FreqEvaluator {
    h: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl FreqEvaluator {
    /// Balances and reduces `sys.a` to Hessenberg form (O(n³), once).
    pub fn new(sys: &StateSpace) -> Self {
        let n = sys.nstates();
        if n == 0 {
            return FreqEvaluator {
                h: sys.a.clone(),
                b: sys.b.clone(),
                c: sys.c.clone(),
                d: sys.d.clone(),
            };
        }
        let (bal, _) = sys.balance();
        let StateSpace { a, b, c, .. } = bal;
        let hess = a.hessenberg();
        let (q, h) = hess.unpack();
        let mut h = h;
        // Clean the exact zeros below the subdiagonal.
        for j in 0..n {
            for i in (j + 2)..n {
                h[(i, j)] = 0.0;
            }
        }
        FreqEvaluator {
            h,
            b: q.transpose() * b,
            c: c * q,
            d: sys.d.clone(),
        }
    }

    /// `G(s)` at a complex point `s` (not an eigenvalue of `A`); used with
    /// `s = jω`. Returns a p×m complex matrix; non-finite entries if `s` is a
    /// pole.
    pub fn eval_at(&self, s: Complex64) -> DMatrix<Complex64> {
        let n = self.h.nrows();
        let m = self.b.ncols();
        let p = self.c.nrows();
        let mut g = DMatrix::from_fn(p, m, |i, j| Complex64::new(self.d[(i, j)], 0.0));
        if n == 0 {
            return g;
        }
        // M = sI − H (upper Hessenberg), X = B (n×m), eliminate in place.
        let mut mm = DMatrix::from_fn(n, n, |i, j| {
            let v = Complex64::new(-self.h[(i, j)], 0.0);
            if i == j {
                v + s
            } else {
                v
            }
        });
        let mut x = DMatrix::from_fn(n, m, |i, j| Complex64::new(self.b[(i, j)], 0.0));
        for k in 0..n.saturating_sub(1) {
            if mm[(k + 1, k)].norm() > mm[(k, k)].norm() {
                mm.swap_rows(k, k + 1);
                x.swap_rows(k, k + 1);
            }
            let piv = mm[(k, k)];
            let sub = mm[(k + 1, k)];
            if sub != Complex64::new(0.0, 0.0) {
                let l = sub / piv;
                mm[(k + 1, k)] = Complex64::new(0.0, 0.0);
                for j in (k + 1)..n {
                    let v = mm[(k, j)];
                    mm[(k + 1, j)] -= l * v;
                }
                for j in 0..m {
                    let v = x[(k, j)];
                    x[(k + 1, j)] -= l * v;
                }
            }
        }
        // Back substitution with the upper triangle.
        for j in 0..m {
            for i in (0..n).rev() {
                let mut acc = x[(i, j)];
                for k in (i + 1)..n {
                    acc -= mm[(i, k)] * x[(k, j)];
                }
                x[(i, j)] = acc / mm[(i, i)];
            }
        }
        for i in 0..p {
            for j in 0..m {
                let mut acc = Complex64::new(0.0, 0.0);
                for k in 0..n {
                    acc += x[(k, j)] * self.c[(i, k)];
                }
                g[(i, j)] += acc;
            }
        }
        g
    }

    /// `G(s)`, or `None` where it is not finite (`s` is numerically a pole).
    pub fn try_eval_at(&self, s: Complex64) -> Option<DMatrix<Complex64>> {
        Some(self.eval_at(s)).filter(|g| g.iter().all(|z| z.re.is_finite() && z.im.is_finite()))
    }

    /// `G(jω)`.
    pub fn eval(&self, omega: f64) -> DMatrix<Complex64> {
        self.eval_at(Complex64::new(0.0, omega))
    }

    /// σ̄(G(jω)), the largest singular value (infinite at a pole on the axis).
    pub fn sigma_max(&self, omega: f64) -> f64 {
        self.try_eval_at(Complex64::new(0.0, omega))
            .map_or(f64::INFINITY, |g| dense::sigma_max_c(&g))
    }
}

/// `G(jω_k)` for every frequency of `omegas` (rad/s).
pub fn freqresp(sys: &StateSpace, omegas: &[f64]) -> Vec<DMatrix<Complex64>> {
    let ev = FreqEvaluator::new(sys);
    omegas.iter().map(|&w| ev.eval(w)).collect()
}

/// σ̄(G(jω_k)) for every frequency of `omegas` (rad/s): the curve of the
/// paper's Fig. 14/16.
pub fn sigma_max(sys: &StateSpace, omegas: &[f64]) -> Vec<f64> {
    let ev = FreqEvaluator::new(sys);
    omegas.iter().map(|&w| ev.sigma_max(w)).collect()
}
