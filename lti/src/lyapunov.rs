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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const EPS: f64 = f64::EPSILON;

    fn random(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0))
    }

    /// Kronecker solve of A X + X B = C: (I ⊗ A + Bᵀ ⊗ I) vec X = vec C.
    fn kron_solve(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
        let (m, n) = (a.nrows(), b.nrows());
        let mut k = DMatrix::zeros(m * n, m * n);
        for j in 0..n {
            for i in 0..m {
                for p in 0..m {
                    k[(j * m + i, j * m + p)] += a[(i, p)];
                }
                for q in 0..n {
                    k[(j * m + i, q * m + i)] += b[(q, j)];
                }
            }
        }
        let v = DMatrix::from_fn(m * n, 1, |r, _| c[(r % m, r / m)]);
        let x = k.lu().solve(&v).unwrap();
        DMatrix::from_fn(m, n, |i, j| x[(j * m + i, 0)])
    }

    #[test]
    fn sylvester_matches_kronecker_solve() {
        // Random m×n cases, A and B shifted so that sep(A, −B) ≥ ~1: the forward
        // error bound eps·‖C‖/sep times a modest growth factor; 1e4·eps is generous.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for &(m, n) in &[(1usize, 1usize), (2, 3), (5, 4), (7, 7), (3, 9)] {
            let a = random(&mut rng, m, m) + DMatrix::identity(m, m) * 3.0;
            let b = random(&mut rng, n, n) + DMatrix::identity(n, n) * 2.0;
            let c = random(&mut rng, m, n);
            let x = sylvester(&a, &b, &c).unwrap();
            let want = kron_solve(&a, &b, &c);
            assert!((&x - &want).norm() < 1e4 * EPS * want.norm(), "{m}x{n}");
            let res = (&a * &x + &x * &b - &c).norm() / c.norm();
            assert!(res < 1e3 * EPS * (m + n) as f64, "residual {res}");
        }
    }

    #[test]
    fn lyapunov_diagonal_closed_form_and_residuals() {
        // A = diag(a_i) stable: X_ij = −Q_ij/(a_i + a_j).
        let d = [-1.0, -2.5, -1e-3, -40.0];
        let a = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&d));
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let r = random(&mut rng, 4, 4);
        let q = &r * r.transpose();
        let x = lyap(&a, &q).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                let want = -q[(i, j)] / (d[i] + d[j]);
                assert!(
                    (x[(i, j)] - want).abs() < 1e2 * EPS * want.abs().max(1.0),
                    "({i},{j})"
                );
            }
        }
        // Random stable A with complex pairs; both forms, vs Kronecker.
        for &n in &[3usize, 6, 11] {
            let a = random(&mut rng, n, n) - DMatrix::identity(n, n) * 2.0;
            let r = random(&mut rng, n, n);
            let q = &r * r.transpose();
            let x = lyap(&a, &q).unwrap();
            let res = (&a * &x + &x * a.transpose() + &q).norm() / q.norm();
            assert!(res < 1e3 * EPS * n as f64, "lyap residual {res}");
            assert_eq!(x, x.transpose());
            let want = kron_solve(&a, &a.transpose(), &(-&q));
            assert!((&x - &want).norm() < 1e4 * EPS * want.norm());
            let xt = lyap_t(&a, &q).unwrap();
            let res_t = (a.transpose() * &xt + &xt * &a + &q).norm() / q.norm();
            assert!(res_t < 1e3 * EPS * n as f64, "lyap_t residual {res_t}");
            // Stable A and Q ≥ 0: the Gramian is positive semidefinite.
            assert!(x.symmetric_eigenvalues().min() > -1e-12 * x.norm());
        }
    }

    #[test]
    fn singular_and_shape_errors() {
        // λ(A) = 1, λ(B) = −1: λ_A + λ_B = 0.
        let a = DMatrix::from_element(1, 1, 1.0);
        let b = DMatrix::from_element(1, 1, -1.0);
        assert!(matches!(
            sylvester(&a, &b, &a),
            Err(LyapunovError::Singular { .. })
        ));
        // Eigenvalues ±j: λ + λ̄ = 0 for the Lyapunov operator.
        let osc = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        assert!(matches!(
            lyap(&osc, &DMatrix::identity(2, 2)),
            Err(LyapunovError::Singular { .. })
        ));
        assert!(matches!(
            lyap(&osc, &DMatrix::identity(3, 3)),
            Err(LyapunovError::DimensionMismatch { shape, .. }) if shape.name == "Q"
        ));
    }
}
