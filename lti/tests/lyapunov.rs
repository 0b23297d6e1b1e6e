//! Sylvester and Lyapunov solves against a Kronecker-product solve and a
//! diagonal closed form, and the singular and shape errors.

use crate::common::random_matrix;
use lti::lyapunov::{lyap, lyap_t, sylvester, LyapunovError};
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const EPS: f64 = f64::EPSILON;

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
        let a = random_matrix(&mut rng, m, m) + DMatrix::identity(m, m) * 3.0;
        let b = random_matrix(&mut rng, n, n) + DMatrix::identity(n, n) * 2.0;
        let c = random_matrix(&mut rng, m, n);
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
    let r = random_matrix(&mut rng, 4, 4);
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
        let a = random_matrix(&mut rng, n, n) - DMatrix::identity(n, n) * 2.0;
        let r = random_matrix(&mut rng, n, n);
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
