//! Small dense-matrix helpers shared by the H∞ modules and, through
//! [`eigenvalues`], by every crate that needs a spectrum (`freqresp`, `hinfnorm`,
//! `hinfsyn`): conversion to faer for its fast eigenvalue and LU kernels.
//!
//! [`eigenvalues`] balances first, with the workspace's one balancer
//! ([`crate::balance`]): a diagonal similarity `T = diag(2^k)` that is exact in
//! floating point, so eigenvalues are unchanged while the backward error of the
//! following QR algorithm, ~ eps·‖T⁻¹MT‖, can drop by many orders of magnitude on
//! plants whose states range from 1e-6 m to 1e4 rad/s.

use nalgebra::DMatrix;
use num_complex::Complex64;

/// Converts an nalgebra matrix to a faer matrix.
pub(crate) fn to_faer(m: &DMatrix<f64>) -> faer::Mat<f64> {
    faer::Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Converts a faer matrix to an nalgebra matrix.
pub(crate) fn from_faer(m: faer::MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Eigenvalues of a real square matrix (faer's Hessenberg QR, LAPACK-grade
/// shifts and deflation), after an exact diagonal balancing. `None` when the QR
/// iteration does not converge. The one eigenvalue routine of the workspace:
/// nalgebra's unbounded Schur iteration can loop forever on badly scaled
/// closed loops (seen on the default beam's 72-state F_l(P, K)).
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex64>> {
    if m.nrows() == 0 {
        return Some(Vec::new());
    }
    to_faer(&crate::balance::balance_matrix(m).a)
        .eigenvalues()
        .ok()
}

/// Eigenvalues of a complex square matrix (faer's complex Schur QR). `None`
/// when the QR iteration does not converge. Used by the μ bounds, whose
/// power iterations call it thousands of times per frequency sweep.
pub fn eigenvalues_complex(m: &DMatrix<Complex64>) -> Option<Vec<Complex64>> {
    if m.nrows() == 0 {
        return Some(Vec::new());
    }
    faer::Mat::<Complex64>::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
        .eigenvalues()
        .ok()
}

/// Eigenvalues of a real symmetric matrix (ascending). The input is
/// symmetrized first, `(M + Mᵀ)/2`.
pub(crate) fn sym_eigenvalues(m: &DMatrix<f64>) -> Option<Vec<f64>> {
    if m.nrows() == 0 {
        return Some(Vec::new());
    }
    let s = (m + m.transpose()) * 0.5;
    to_faer(&s).self_adjoint_eigenvalues(faer::Side::Lower).ok()
}

/// Matrix product through faer (much faster than nalgebra's for n ≳ 100).
pub(crate) fn matmul(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let fa = to_faer(a);
    let fb = to_faer(b);
    let p = &fa * &fb;
    from_faer(p.as_ref())
}

/// Largest singular value of a complex matrix (0 for an empty one).
pub(crate) fn sigma_max_c(m: &DMatrix<Complex64>) -> f64 {
    if m.nrows() == 0 || m.ncols() == 0 {
        return 0.0;
    }
    m.singular_values().iter().cloned().fold(0.0, f64::max)
}

/// Largest singular value of a real matrix (0 for an empty one).
pub(crate) fn sigma_max(m: &DMatrix<f64>) -> f64 {
    if m.nrows() == 0 || m.ncols() == 0 {
        return 0.0;
    }
    m.singular_values().iter().cloned().fold(0.0, f64::max)
}
