//! Lyapunov and Sylvester equations by the Bartels–Stewart algorithm.
//!
//! * `sylvester(a, b, c)`: A X + X B = C (A m×m, B n×n, C m×n).
//! * `lyap(a, q)`: A X + X Aᵀ + Q = 0 (controllability form, python-control `lyap`).
//! * `lyap_t(a, q)`: Aᵀ X + X A + Q = 0 (observability / Newton–Kleinman form).
//!
//! Bartels & Stewart (Comm. ACM 15, 1972): with real Schur forms A = U S Uᵀ and
//! B = V R Vᵀ (S, R upper quasi-triangular, `crate::schur`), the equation becomes
//! S Y + Y R = F with F = Uᵀ C V and X = U Y Vᵀ. Partitioning S and R into their
//! 1×1/2×2 diagonal blocks, block (k, l) satisfies
//!
//! ```text
//! S_kk Y_kl + Y_kl R_ll = F_kl − Σ_{i>k} S_ki Y_il − Σ_{j<l} Y_kj R_jl,
//! ```
//!
//! solved for l increasing and k decreasing, each a ≤ 4×4 linear system (Kronecker
//! form, complete pivoting). A unique solution exists iff λ_i(A) + λ_j(B) ≠ 0 for all
//! i, j; a (near-)violation is reported as `Singular` with the smallest separation
//! found. The forward error is ≈ eps·‖C‖/sep(A, −B).

use nalgebra::DMatrix;

use crate::schur::{block_size, real_schur, schur_eigenvalues, small_sylvester, SchurError};
use crate::shape::{expect_shape, ShapeMismatch};

/// Errors of the Lyapunov/Sylvester solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LyapunovError {
    /// A matrix has the wrong shape.
    #[error("{op}: {shape}")]
    DimensionMismatch {
        /// The solver (`lyap`, `sylvester`).
        op: &'static str,
        /// Which matrix, and its shapes.
        shape: ShapeMismatch,
    },
    /// λ_i(A) + λ_j(B) ≈ 0 for some i, j: no unique solution.
    #[error("{op}: equation is (nearly) singular, min |λ_i(A) + λ_j(B)| = {separation:e}")]
    Singular {
        /// The solver.
        op: &'static str,
        /// The smallest |λ_i(A) + λ_j(B)| found.
        separation: f64,
    },
    /// The Schur decomposition failed.
    #[error(transparent)]
    Schur(#[from] SchurError),
}

fn shape(
    op: &'static str,
    name: &'static str,
    m: &DMatrix<f64>,
    r: usize,
    c: usize,
) -> Result<(), LyapunovError> {
    expect_shape(name, m, r, c).map_err(|shape| LyapunovError::DimensionMismatch { op, shape })
}

/// Block starts of a quasi-triangular matrix.
fn blocks(t: &DMatrix<f64>) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut j = 0;
    while j < t.nrows() {
        let b = block_size(t, j);
        out.push((j, b));
        j += b;
    }
    out
}

/// Solves S Y + Y R = F for upper quasi-triangular S (m×m) and R (n×n).
fn solve_quasi_triangular(s: &DMatrix<f64>, r: &DMatrix<f64>, f: &DMatrix<f64>) -> DMatrix<f64> {
    let (m, n) = (s.nrows(), r.nrows());
    let mut y = DMatrix::zeros(m, n);
    let sb = blocks(s);
    let rb = blocks(r);
    let scale = s.amax().max(r.amax()).max(f64::MIN_POSITIVE);
    let smin = f64::EPSILON * scale;
    for &(l0, lq) in &rb {
        for &(k0, kp) in sb.iter().rev() {
            let mut rhs = f.view((k0, l0), (kp, lq)).clone_owned();
            if k0 + kp < m {
                rhs -= s.view((k0, k0 + kp), (kp, m - k0 - kp))
                    * y.view((k0 + kp, l0), (m - k0 - kp, lq));
            }
            if l0 > 0 {
                rhs -= y.view((k0, 0), (kp, l0)) * r.view((0, l0), (l0, lq));
            }
            let skk = s.view((k0, k0), (kp, kp)).clone_owned();
            let rll = -r.view((l0, l0), (lq, lq)).clone_owned();
            let blk = small_sylvester(&skk, &rll, &rhs, smin);
            y.view_mut((k0, l0), (kp, lq)).copy_from(&blk);
        }
    }
    y
}

fn min_separation(sa: &DMatrix<f64>, sb: &DMatrix<f64>) -> f64 {
    let ea = schur_eigenvalues(sa);
    let eb = schur_eigenvalues(sb);
    let mut best = f64::INFINITY;
    for x in &ea {
        for y in &eb {
            best = best.min((x + y).norm());
        }
    }
    best
}

/// Solves the Sylvester equation A X + X B = C (see module doc).
pub fn sylvester(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<DMatrix<f64>, LyapunovError> {
    let op = "sylvester";
    let (m, n) = (a.nrows(), b.nrows());
    shape(op, "A", a, m, m)?;
    shape(op, "B", b, n, n)?;
    shape(op, "C", c, m, n)?;
    if m == 0 || n == 0 {
        return Ok(DMatrix::zeros(m, n));
    }
    let sa = real_schur(a)?;
    let sb = real_schur(b)?;
    let sep = min_separation(&sa.t, &sb.t);
    let scale = sa.t.amax().max(sb.t.amax());
    if sep <= 1e2 * f64::EPSILON * scale {
        return Err(LyapunovError::Singular {
            op,
            separation: sep,
        });
    }
    let f = sa.z.transpose() * c * &sb.z;
    let y = solve_quasi_triangular(&sa.t, &sb.t, &f);
    Ok(&sa.z * y * sb.z.transpose())
}

/// Solves A X + X Aᵀ + Q = 0; X is symmetric when Q is (one Schur form of A).
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
    let op = "lyap";
    let n = a.nrows();
    shape(op, "A", a, n, n)?;
    shape(op, "Q", q, n, n)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    // A = U S Uᵀ, Aᵀ = U Sᵀ Uᵀ: solve S Y + Y Sᵀ = −Uᵀ Q U. Sᵀ is lower
    // quasi-triangular; reverse the index order (P Sᵀ P is upper quasi-triangular,
    // P the reversal permutation) and solve for Y P.
    let s = real_schur(a)?;
    let sep = min_separation(&s.t, &s.t);
    if sep <= 1e2 * f64::EPSILON * s.t.amax() {
        return Err(LyapunovError::Singular {
            op,
            separation: sep,
        });
    }
    let f = -(s.z.transpose() * q * &s.z);
    let rev = |m: &DMatrix<f64>| DMatrix::from_fn(n, n, |i, j| m[(n - 1 - i, n - 1 - j)]);
    // R = P Sᵀ P is upper quasi-triangular (the 2×2 blocks keep the same pairs).
    let r = rev(&s.t.transpose());
    let fp = DMatrix::from_fn(n, n, |i, j| f[(i, n - 1 - j)]);
    let yp = solve_quasi_triangular(&s.t, &r, &fp);
    let y = DMatrix::from_fn(n, n, |i, j| yp[(i, n - 1 - j)]);
    let x = &s.z * y * s.z.transpose();
    // For symmetric Q the exact X is symmetric: remove the round-off skew part.
    if q == &q.transpose() {
        Ok((&x + x.transpose()) * 0.5)
    } else {
        Ok(x)
    }
}

/// Solves Aᵀ X + X A + Q = 0.
pub fn lyap_t(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
    lyap(&a.transpose(), q)
}
