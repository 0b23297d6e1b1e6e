//! Diagonal balancing of a square matrix (Osborne's iteration, as in LAPACK `gebal`
//! with job = 'S', no permutation).
//!
//! For a square A we look for a diagonal D = diag(d_1 … d_n), every d_i a power of 2,
//! such that the balanced matrix
//!
//! ```text
//! Â = D⁻¹ A D,    â_ij = a_ij · d_j / d_i
//! ```
//!
//! has, for every i, the 2-norm of its off-diagonal column i close to that of its
//! off-diagonal row i. Â has the same eigenvalues as A, and for the badly scaled
//! matrices of a beam model (states from 1e-6 m to 1e4 rad/s) its norm is often orders
//! of magnitude smaller, which helps the exponential (fewer squarings), Schur-based
//! solvers and eigenvalue accuracy. Powers of 2 keep the transformation exact in
//! floating point.
//!
//! Algorithm (Osborne 1960; Parlett & Reinsch 1969; James, Langou & Lowery 2014, the
//! LAPACK 3.5 2-norm variant): sweep i = 1 … n; with c = ‖Â(:, i)‖₂ and r = ‖Â(i, :)‖₂
//! (diagonal excluded), find f = 2^k with c·f ≈ r/f; apply it only if it reduces c + r
//! by at least 5 %. Repeat sweeps until none changes anything.

use nalgebra::{DMatrix, DVector};

/// Result of [`balance_matrix`]: Â = D⁻¹ A D with D = diag(`scale`).
#[derive(Debug, Clone, PartialEq)]
pub struct Balanced {
    /// The balanced matrix Â = D⁻¹ A D.
    pub a: DMatrix<f64>,
    /// The diagonal of D (powers of 2).
    pub scale: DVector<f64>,
}

/// Balances a square matrix by a diagonal similarity of powers of 2 (see module doc).
///
/// Non-square input is returned unchanged with unit scaling (callers check shape).
pub fn balance_matrix(a: &DMatrix<f64>) -> Balanced {
    let n = a.nrows();
    if !a.is_square() {
        return Balanced {
            a: a.clone(),
            scale: DVector::from_element(n, 1.0),
        };
    }
    let empty_b = DMatrix::zeros(n, 0);
    let empty_c = DMatrix::zeros(0, a.ncols());
    let scale = balance_scaling(a, &empty_b, &empty_c);
    let am = DMatrix::from_fn(n, a.ncols(), |i, j| a[(i, j)] * scale[j] / scale[i]);
    Balanced { a: am, scale }
}

/// Diagonal state scaling D (powers of 2) for a system (A, B, C), in the spirit of
/// SLICOT `TB01ID`: Osborne's iteration on the system matrix [[A, B]; [C, 0]] with
/// only the state rows/columns scaled, so that for every state i the 2-norm of
/// (off-diagonal column i of A; column i of C) matches that of (off-diagonal row i
/// of A, row i of B). The scaled system is (D⁻¹AD, D⁻¹B, CD). Pass empty B (n×0)
/// and C (0×n) to balance A alone. Inconsistent shapes or non-finite entries give
/// unit scaling.
pub fn balance_scaling(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>) -> DVector<f64> {
    let n = a.nrows();
    let mut d = DVector::from_element(n, 1.0);
    let consistent = a.ncols() == n && b.nrows() == n && c.ncols() == n;
    let finite = a
        .iter()
        .chain(b.iter())
        .chain(c.iter())
        .all(|v| v.is_finite());
    if !consistent || !finite || n == 0 {
        return d;
    }
    let mut m = a.clone();
    // Squared norms of B's rows and C's columns, updated as d changes.
    let mut brow: Vec<f64> = (0..n).map(|i| b.row(i).norm_squared()).collect();
    let mut ccol: Vec<f64> = (0..n).map(|j| c.column(j).norm_squared()).collect();
    // Bounds on the accumulated scale factors so that nothing over/underflows.
    const SMAX: f64 = 1e150;
    const SMIN: f64 = 1e-150;
    for _sweep in 0..200 {
        let mut changed = false;
        for i in 0..n {
            let mut c2 = ccol[i];
            let mut r2 = brow[i];
            for k in 0..n {
                if k != i {
                    c2 += m[(k, i)] * m[(k, i)];
                    r2 += m[(i, k)] * m[(i, k)];
                }
            }
            let cn = c2.sqrt();
            let rn = r2.sqrt();
            if cn == 0.0 || rn == 0.0 || !cn.is_finite() || !rn.is_finite() {
                continue;
            }
            let s = cn + rn;
            let mut f = 1.0;
            let mut cc = cn;
            let mut rr = rn;
            // Grow f while the column is too small relative to the row, and back.
            while cc < rr / 2.0 && d[i] * f * 2.0 < SMAX {
                f *= 2.0;
                cc *= 2.0;
                rr /= 2.0;
            }
            while cc >= rr * 2.0 && d[i] * f / 2.0 > SMIN {
                f /= 2.0;
                cc /= 2.0;
                rr *= 2.0;
            }
            if f == 1.0 || cc + rr >= 0.95 * s {
                continue;
            }
            changed = true;
            d[i] *= f;
            for k in 0..n {
                m[(k, i)] *= f;
                m[(i, k)] /= f;
            }
            ccol[i] *= f * f;
            brow[i] /= f * f;
        }
        if !changed {
            break;
        }
    }
    d
}

/// Matrix 1-norm (largest absolute column sum).
pub fn norm1(a: &DMatrix<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}
