//! A complex matrix at its numerical rank, and its diagonal scalings.
//!
//! A closed loop seen through parametric uncertainty, `N(jω)`, is far from
//! full rank: each repeated parameter enters through the few states it acts
//! on (the beam's loop has rank 20 on 56 channels). With the thin SVD
//! truncated at `tol · σ̄`, `N = L R` (`L = U_r Σ_r`, n×r; `R = V_r*`, r×m),
//! and a diagonally scaled `D_z N D_w = Q C` with `D_z L = Q R₁` (thin QR,
//! `Q` n×r orthonormal) and `C = R₁ R D_w` (r×m): the nonzero singular
//! values of the scaled loop are those of `C`, its left singular vectors
//! `Q` times those of `C`, its right ones those of `C`. Every scaled
//! evaluation then costs O(n r²) instead of an n×n decomposition; the D-step
//! bound and the D-fit refinement both search over diagonal scalings of one
//! loop per frequency.

use faer::linalg::solvers::Qr;
use faer::{c64, Mat, MatRef};

/// `N = L R` at the numerical rank of `N`.
pub struct LowRank {
    l: Mat<c64>,
    r: Mat<c64>,
}

impl LowRank {
    /// The factor of `n`, dropping singular values at or below `tol · σ̄(N)`
    /// (at least one is kept); `None` when the SVD fails.
    pub fn new(n: MatRef<'_, c64>, tol: f64) -> Option<LowRank> {
        let svd = n.thin_svd().ok()?;
        let s: Vec<f64> = (0..svd.S().dim()).map(|i| svd.S()[i].re).collect();
        let top = s.iter().cloned().fold(0.0, f64::max);
        let rank = s.iter().filter(|&&v| v > tol * top).count().max(1);
        let l = Mat::<c64>::from_fn(n.nrows(), rank, |i, j| {
            svd.U()[(i, j)] * c64::new(s[j], 0.0)
        });
        let r = Mat::<c64>::from_fn(rank, n.ncols(), |i, j| svd.V()[(j, i)].conj());
        Some(LowRank { l, r })
    }

    /// The rank kept.
    pub fn rank(&self) -> usize {
        self.l.ncols()
    }

    /// The top singular pair `(u₁, v₁)` of `N` (`N v₁ = σ̄ u₁`): `L`'s first
    /// column over its norm σ̄, and `R`'s first row conjugated.
    pub fn top_singular_vectors(&self) -> (Vec<c64>, Vec<c64>) {
        let l0 = self.l.as_ref().col(0);
        let top = l0.norm_l2().max(f64::MIN_POSITIVE);
        let u = (0..self.l.nrows()).map(|i| l0[i] / top).collect();
        let v = (0..self.r.ncols()).map(|j| self.r[(0, j)].conj()).collect();
        (u, v)
    }

    /// `(L, R)`.
    pub fn factors(&self) -> (MatRef<'_, c64>, MatRef<'_, c64>) {
        (self.l.as_ref(), self.r.as_ref())
    }

    /// Rows of `N`.
    pub fn rows(&self) -> usize {
        self.l.nrows()
    }

    /// Columns of `N`.
    pub fn cols(&self) -> usize {
        self.r.ncols()
    }

    /// `D_z N D_w = Q C` for the diagonals `dz` (rows) and `dw` (columns):
    /// the QR of `D_z L` (its thin Q is `Q`) and `C = R₁ R D_w`.
    pub fn scaled(&self, dz: &[f64], dw: &[f64]) -> (Qr<c64>, Mat<c64>) {
        let lz = Mat::<c64>::from_fn(self.l.nrows(), self.l.ncols(), |i, j| {
            self.l[(i, j)] * c64::new(dz[i], 0.0)
        });
        let rw = Mat::<c64>::from_fn(self.r.nrows(), self.r.ncols(), |i, j| {
            self.r[(i, j)] * c64::new(dw[j], 0.0)
        });
        let qr = lz.qr();
        let c = qr.thin_R() * &rw;
        (qr, c)
    }
}
