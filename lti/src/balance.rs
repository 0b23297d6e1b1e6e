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
    let mut m = a.clone();
    let mut d = DVector::from_element(n, 1.0);
    if n != a.ncols() || n < 2 || !a.iter().all(|v| v.is_finite()) {
        return Balanced { a: m, scale: d };
    }
    // Bounds on the accumulated scale factors so that nothing over/underflows.
    const SMAX: f64 = 1e150;
    const SMIN: f64 = 1e-150;
    for _sweep in 0..200 {
        let mut changed = false;
        for i in 0..n {
            let mut c2 = 0.0;
            let mut r2 = 0.0;
            for k in 0..n {
                if k != i {
                    c2 += m[(k, i)] * m[(k, i)];
                    r2 += m[(i, k)] * m[(i, k)];
                }
            }
            let c = c2.sqrt();
            let r = r2.sqrt();
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut cc = c;
            let mut rr = r;
            // Grow f while the column is too small relative to the row.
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
        }
        if !changed {
            break;
        }
    }
    Balanced { a: m, scale: d }
}

/// Matrix 1-norm (largest absolute column sum).
pub fn norm1(a: &DMatrix<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balancing_undoes_a_diagonal_scaling() {
        // A well-balanced matrix, spoiled by T = diag(1e-6, 1, 1e4): the balanced
        // result must have a much smaller norm and be exactly similar to the input.
        let a0 = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.5, -3.0, -0.2, 1.0, 0.7, -1.5, -2.0]);
        let t = DVector::from_vec(vec![1e-6, 1.0, 1e4]);
        let a = DMatrix::from_fn(3, 3, |i, j| a0[(i, j)] * t[j] / t[i]);
        let b = balance_matrix(&a);
        assert!(
            norm1(&b.a) < 10.0 * norm1(&a0),
            "balanced norm {}",
            norm1(&b.a)
        );
        assert!(norm1(&a) > 1e9);
        // Exact similarity: Â = D⁻¹ A D entry by entry (powers of two: no round-off).
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(b.a[(i, j)], a[(i, j)] * b.scale[j] / b.scale[i]);
            }
            assert_eq!(b.scale[i].log2().fract(), 0.0);
        }
    }

    #[test]
    fn triangular_and_tiny_inputs_are_left_alone() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 5.0, 0.0, 2.0]);
        let b = balance_matrix(&a);
        assert_eq!(b.a, a);
        let e = balance_matrix(&DMatrix::zeros(0, 0));
        assert_eq!(e.scale.len(), 0);
    }
}
