//! Continuous algebraic Riccati equations (CARE), general and LQR forms.
//!
//! General form, as needed by H∞ synthesis (G may be indefinite):
//!
//! ```text
//! Aᵀ X + X A − X G X + Q = 0,    G = Gᵀ, Q = Qᵀ,
//! ```
//!
//! for the *stabilizing* solution X = Xᵀ (A − G X stable). With the Hamiltonian
//! H = [[A, −G], [−Q, −Aᵀ]], the columns of [U1; U2] spanning its stable invariant
//! subspace give X = U2 U1⁻¹ (Laub 1979). Steps:
//!
//! 1. **Symplectic diagonal scaling.** Osborne balancing (`crate::balance`) of H
//!    gives scales s (2n); with d_i = 2^round(log₂ √(s_i / s_{n+i})), the similarity
//!    diag(D⁻¹, D) H diag(D, D⁻¹) stays Hamiltonian: Ã = D⁻¹AD, G̃ = D⁻¹GD⁻¹,
//!    Q̃ = DQD, X̃ = D X D (exact in floating point, powers of two).
//! 2. **Ordered real Schur** of H̃ (`crate::schur::ordered_schur`), stable
//!    eigenvalues first. Before that every eigenvalue is checked against the
//!    imaginary axis *relative to its own modulus*, |Re λ| ≤ tol·|λ| + floor with
//!    floor = 1e3·eps·‖H̃‖ only for λ ≈ 0 — never relative to ‖H‖, which would flag
//!    slow weight poles when ‖H‖ ≈ 1e10.
//! 3. X̃ = U2 U1⁻¹ (U1 must be invertible; its reciprocal condition is reported),
//!    symmetrized.
//! 4. **Newton–Kleinman refinement** on the scaled equation: with Ac = Ã − G̃X̃,
//!    solve Acᵀ Δ + Δ Ac = −R(X̃) (Bartels–Stewart, `crate::lyapunov`) and accept
//!    X̃ + Δ while the relative residual decreases (at most 8 steps). Newton
//!    converges quadratically from a stabilizing start, so the Schur solution's
//!    accuracy, limited by the conditioning of U1, is recovered to round-off.
//! 5. X = D⁻¹X̃D⁻¹; the relative residual
//!    ‖AᵀX + XA − XGX + Q‖_F / (‖Q‖_F + 2‖AᵀX‖_F + ‖XGX‖_F) is reported on the
//!    *unscaled* data, with the eigenvalues of A − GX.
//!
//! LQR form (`care`): Aᵀ X + X A − (X B + S) R⁻¹ (Bᵀ X + Sᵀ) + Q = 0 is reduced to the
//! general form with A − B R⁻¹ Sᵀ, G = B R⁻¹ Bᵀ, Q − S R⁻¹ Sᵀ; gain K = R⁻¹(BᵀX + Sᵀ).

use nalgebra::{stack, DMatrix};
use num_complex::Complex64;

use crate::balance::balance_matrix;
use crate::lyapunov::{lyap_t, LyapunovError};
use crate::schur::{ordered_schur, SchurError};
use crate::shape::{expect_shape, ShapeMismatch};

/// Errors of the Riccati solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// A matrix has the wrong shape.
    #[error("care: {0}")]
    DimensionMismatch(#[from] ShapeMismatch),
    /// A matrix has NaN or infinite entries.
    #[error("care: matrix `{name}` has non-finite entries")]
    NotFinite {
        /// Which matrix.
        name: &'static str,
    },
    /// G, Q or R is not symmetric.
    #[error("care: matrix `{name}` is not symmetric (‖M − Mᵀ‖/‖M‖ = {asymmetry:e})")]
    NotSymmetric {
        /// Which matrix.
        name: &'static str,
        /// Relative asymmetry.
        asymmetry: f64,
    },
    /// R is not positive definite (LQR form).
    #[error("care: R is not positive definite")]
    RNotPositiveDefinite,
    /// The Hamiltonian has eigenvalues on (or numerically at) the imaginary axis.
    #[error(
        "care: Hamiltonian has {count} eigenvalue(s) on the imaginary axis \
         (worst {worst}, |Re λ|/|λ| = {ratio:e}); no stabilizing solution"
    )]
    EigenvaluesOnImaginaryAxis {
        /// How many eigenvalues failed the test.
        count: usize,
        /// The eigenvalue closest to the axis (relative to its modulus).
        worst: Complex64,
        /// Its |Re λ| / |λ|.
        ratio: f64,
    },
    /// No stabilizing solution (e.g. U1 singular, or the result does not stabilize).
    #[error("care: no stabilizing solution: {reason}")]
    NoStabilizingSolution {
        /// Why.
        reason: String,
    },
    /// The Schur decomposition or reordering failed.
    #[error(transparent)]
    Schur(#[from] SchurError),
    /// A Newton step's Lyapunov solve failed.
    #[error(transparent)]
    Lyapunov(#[from] LyapunovError),
}

/// Options of [`solve_care`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CareOptions {
    /// Eigenvalues with |Re λ| ≤ `axis_tol`·|λ| (+ an absolute floor for λ ≈ 0)
    /// count as on the imaginary axis.
    pub axis_tol: f64,
    /// Maximum Newton–Kleinman refinement steps (0 disables refinement).
    pub max_newton: usize,
}

impl Default for CareOptions {
    fn default() -> Self {
        CareOptions {
            axis_tol: 1e-10,
            max_newton: 8,
        }
    }
}

/// The stabilizing solution of a CARE with diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// The stabilizing solution X = Xᵀ.
    pub x: DMatrix<f64>,
    /// Relative residual (see module doc), on the unscaled equation.
    pub residual_rel: f64,
    /// Eigenvalues of the closed-loop matrix A − G X (all Re < 0).
    pub closed_loop_eigs: Vec<Complex64>,
    /// Reciprocal 1-norm condition number of U1 (small ⇒ X ill-determined).
    pub rcond: f64,
    /// Newton–Kleinman steps accepted.
    pub newton_steps: usize,
}

/// LQR solution: the CARE solution plus the optimal gain K = R⁻¹(BᵀX + Sᵀ) (u = −Kx).
#[derive(Debug, Clone, PartialEq)]
pub struct LqrSolution {
    /// The Riccati solution and diagnostics (G = B R⁻¹ Bᵀ form).
    pub care: CareSolution,
    /// The gain K.
    pub k: DMatrix<f64>,
}

fn check_shape(
    name: &'static str,
    m: &DMatrix<f64>,
    r: usize,
    c: usize,
) -> Result<(), RiccatiError> {
    expect_shape(name, m, r, c)?;
    if !m.iter().all(|v| v.is_finite()) {
        return Err(RiccatiError::NotFinite { name });
    }
    Ok(())
}

fn symmetrized(name: &'static str, m: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let nrm = m.norm();
    let asym = (m - m.transpose()).norm();
    // Symmetric up to a few ulps of its entries (round-off of its construction).
    if asym > 1e-10 * nrm {
        return Err(RiccatiError::NotSymmetric {
            name,
            asymmetry: asym / nrm,
        });
    }
    Ok((m + m.transpose()) * 0.5)
}

/// Relative CARE residual of X (see module doc).
pub fn care_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    let atx = a.transpose() * x;
    let xgx = x * g * x;
    let r = &atx + atx.transpose() - &xgx + q;
    let den = q.norm() + 2.0 * atx.norm() + xgx.norm();
    if den == 0.0 {
        0.0
    } else {
        r.norm() / den
    }
}

fn residual_matrix(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> DMatrix<f64> {
    let atx = a.transpose() * x;
    let r = &atx + atx.transpose() - x * g * x + q;
    (&r + r.transpose()) * 0.5
}

/// Stabilizing solution of Aᵀ X + X A − X G X + Q = 0 with default options.
pub fn solve_care(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<CareSolution, RiccatiError> {
    solve_care_with(a, g, q, &CareOptions::default())
}

/// Stabilizing solution of Aᵀ X + X A − X G X + Q = 0 (see module doc).
// clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
#[allow(clippy::toplevel_ref_arg)]
pub fn solve_care_with(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    opts: &CareOptions,
) -> Result<CareSolution, RiccatiError> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("G", g, n, n)?;
    check_shape("Q", q, n, n)?;
    let g = symmetrized("G", g)?;
    let q = symmetrized("Q", q)?;
    if n == 0 {
        return Ok(CareSolution {
            x: DMatrix::zeros(0, 0),
            residual_rel: 0.0,
            closed_loop_eigs: Vec::new(),
            rcond: 1.0,
            newton_steps: 0,
        });
    }
    // 1. Hamiltonian and its symplectic diagonal scaling.
    let h = stack![a, -&g; -&q, -a.transpose()];
    let s = balance_matrix(&h).scale;
    let d: Vec<f64> = (0..n)
        .map(|i| 2f64.powi((0.5 * (s[i] / s[n + i]).log2()).round() as i32))
        .collect();
    let at = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let gt = DMatrix::from_fn(n, n, |i, j| g[(i, j)] / (d[i] * d[j]));
    let qt = DMatrix::from_fn(n, n, |i, j| q[(i, j)] * d[i] * d[j]);
    let ht = stack![at, -&gt; -&qt, -at.transpose()];

    // 2. Ordered Schur, stable first, with the own-modulus imaginary-axis test.
    let (sch, k) = ordered_schur(&ht, |l| l.re < 0.0)?;
    let eigs = sch.eigenvalues();
    let floor = 1e3 * f64::EPSILON * ht.norm();
    let mut count = 0;
    let mut worst = (f64::INFINITY, Complex64::new(0.0, 0.0));
    for l in &eigs {
        let m = l.norm();
        let ratio = if m == 0.0 { 0.0 } else { l.re.abs() / m };
        if l.re.abs() <= opts.axis_tol * m + floor {
            count += 1;
        }
        if ratio < worst.0 {
            worst = (ratio, *l);
        }
    }
    if count > 0 {
        return Err(RiccatiError::EigenvaluesOnImaginaryAxis {
            count,
            worst: worst.1,
            ratio: worst.0,
        });
    }
    if k != n {
        return Err(RiccatiError::NoStabilizingSolution {
            reason: format!("Hamiltonian has {k} stable eigenvalues, expected {n}"),
        });
    }
    // 3. X̃ = U2 U1⁻¹ via U1ᵀ X̃ = U2ᵀ.
    let u1 = sch.z.view((0, 0), (n, n)).clone_owned();
    let u2 = sch.z.view((n, 0), (n, n)).clone_owned();
    let lu = u1.clone().lu();
    let u1inv = lu
        .try_inverse()
        .ok_or_else(|| RiccatiError::NoStabilizingSolution {
            reason: "U1 is singular (stable subspace not complementary to [0; I])".into(),
        })?;
    let rcond = 1.0 / (crate::balance::norm1(&u1) * crate::balance::norm1(&u1inv));
    if rcond.is_nan() || rcond <= f64::EPSILON {
        return Err(RiccatiError::NoStabilizingSolution {
            reason: format!("U1 is numerically singular (rcond = {rcond:e})"),
        });
    }
    let xt = &u2 * &u1inv;
    let mut xt = (&xt + xt.transpose()) * 0.5;

    // 4. Newton–Kleinman refinement on the scaled equation.
    let mut res = care_residual(&at, &gt, &qt, &xt);
    let mut steps = 0;
    for _ in 0..opts.max_newton {
        if res < 4.0 * f64::EPSILON {
            break;
        }
        let ac = &at - &gt * &xt;
        let r = residual_matrix(&at, &gt, &qt, &xt);
        let delta = match lyap_t(&ac, &r) {
            Ok(dx) => dx,
            Err(_) => break,
        };
        let cand = &xt + delta;
        let cand = (&cand + cand.transpose()) * 0.5;
        let cres = care_residual(&at, &gt, &qt, &cand);
        if cres.is_finite() && cres < 0.9 * res {
            xt = cand;
            res = cres;
            steps += 1;
        } else {
            break;
        }
    }

    // 5. Unscale and verify.
    let x = DMatrix::from_fn(n, n, |i, j| xt[(i, j)] / (d[i] * d[j]));
    let residual_rel = care_residual(a, &g, &q, &x);
    let acl = &at - &gt * &xt;
    let closed_loop_eigs: Vec<Complex64> = if steps == 0 {
        eigs[..n].to_vec()
    } else {
        crate::dense::eigenvalues(&acl).ok_or_else(|| RiccatiError::NoStabilizingSolution {
            reason: "eigenvalues of A − G X did not converge".into(),
        })?
    };
    if let Some(l) = closed_loop_eigs.iter().find(|l| l.re >= 0.0) {
        return Err(RiccatiError::NoStabilizingSolution {
            reason: format!("A − G X has the eigenvalue {l} with Re ≥ 0"),
        });
    }
    Ok(CareSolution {
        x,
        residual_rel,
        closed_loop_eigs,
        rcond,
        newton_steps: steps,
    })
}

/// LQR Riccati equation Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0 (python-control `care`).
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<LqrSolution, RiccatiError> {
    let s = DMatrix::zeros(a.nrows(), b.ncols());
    care_cross(a, b, q, r, &s)
}

/// LQR Riccati equation with cross term:
/// Aᵀ X + X A − (X B + S) R⁻¹ (Bᵀ X + Sᵀ) + Q = 0.
pub fn care_cross(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &DMatrix<f64>,
) -> Result<LqrSolution, RiccatiError> {
    let n = a.nrows();
    let m = b.ncols();
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, m)?;
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    check_shape("S", s, n, m)?;
    let r = symmetrized("R", r)?;
    let chol = r
        .clone()
        .cholesky()
        .ok_or(RiccatiError::RNotPositiveDefinite)?;
    let rinv_bt = chol.solve(&b.transpose());
    let rinv_st = chol.solve(&s.transpose());
    let abar = a - b * &rinv_st;
    let g = b * &rinv_bt;
    let qbar = q - s * &rinv_st;
    let g = (&g + g.transpose()) * 0.5;
    let qbar = (&qbar + qbar.transpose()) * 0.5;
    let sol = solve_care(&abar, &g, &qbar)?;
    let k = chol.solve(&(b.transpose() * &sol.x + s.transpose()));
    Ok(LqrSolution { care: sol, k })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    #[test]
    fn scalar_closed_form() {
        // 2 a x − g x² + q = 0, stabilizing root x = (a + √(a² + g q))/g, a − g x < 0.
        for &(a, g, q) in &[
            (1.0, 1.0, 1.0),
            (-2.0, 0.5, 3.0),
            (1e3, 1e-6, 1e2),
            (-1e-3, 4.0, 1e-8),
        ] {
            let s = solve_care(&m(1, 1, &[a]), &m(1, 1, &[g]), &m(1, 1, &[q])).unwrap();
            let want = (a + (a * a + g * q).sqrt()) / g;
            assert!(
                (s.x[(0, 0)] - want).abs() < 1e-13 * want.abs(),
                "{} vs {want}",
                s.x[(0, 0)]
            );
            assert!(s.closed_loop_eigs[0].re < 0.0);
            assert!(s.residual_rel < 1e-14);
        }
    }

    #[test]
    fn double_integrator_lqr_hand_case() {
        // ẍ = u, Q = I, R = 1: X = [[√3, 1], [1, √3]], K = [1, √3] (by hand from the
        // three scalar equations x12² = 1, x11 = x12 x22, 2 x12 + 1 = x22²).
        let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = m(2, 1, &[0.0, 1.0]);
        let sol = care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[1.0])).unwrap();
        let r3 = 3f64.sqrt();
        let want = m(2, 2, &[r3, 1.0, 1.0, r3]);
        assert!((&sol.care.x - want).norm() < 1e-14);
        assert!((&sol.k - m(1, 2, &[1.0, r3])).norm() < 1e-14);
    }

    #[test]
    fn scipy_golden_value_with_cross_term() {
        // Golden values computed once with the project venv:
        // python -c "import numpy as np, scipy.linalg as sl; A=np.array([[0.,1.],[-2.,-0.3]]);
        //   B=np.array([[0.],[1.]]); Q=np.array([[2.,0.5],[0.5,1.]]); R=np.array([[0.7]]);
        //   S=np.array([[0.1],[0.2]]); np.set_printoptions(precision=17);
        //   print(sl.solve_continuous_are(A,B,Q,R,s=S).ravel().tolist())"
        let a = m(2, 2, &[0.0, 1.0, -2.0, -0.3]);
        let b = m(2, 1, &[0.0, 1.0]);
        let q = m(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let r = m(1, 1, &[0.7]);
        let s = m(2, 1, &[0.1, 0.2]);
        let sol = care_cross(&a, &b, &q, &r, &s).unwrap();
        let golden = m(2, 2, &GOLDEN_CROSS);
        // scipy's own accuracy is ~1e-15 relative on this well-conditioned case.
        assert!(
            (&sol.care.x - &golden).norm() < 1e-12 * golden.norm(),
            "{}",
            sol.care.x
        );
    }

    const GOLDEN_CROSS: [f64; 4] = [
        1.8739006482012568,
        0.407878402833892,
        0.407878402833892,
        0.7728481576125694,
    ];

    /// Modal beam-like system: oscillators ω_k with damping ζ, seen through the state
    /// scaling T (deflections in 1e-6 m, velocities 1e4).
    fn beam_like(
        ws: &[f64],
        zeta: f64,
        scaled: bool,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = 2 * ws.len();
        let t: Vec<f64> = (0..n)
            .map(|i| {
                if !scaled {
                    1.0
                } else if i % 2 == 0 {
                    1e-6
                } else {
                    1e4
                }
            })
            .collect();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        for (k, &w) in ws.iter().enumerate() {
            let (p, v) = (2 * k, 2 * k + 1);
            a[(p, v)] = t[v] / t[p];
            a[(v, p)] = -w * w * t[p] / t[v];
            a[(v, v)] = -2.0 * zeta * w;
            b[(v, 0)] = w / t[v];
            c[(0, p)] = w * t[p];
        }
        (a, b, c)
    }

    #[test]
    fn ill_conditioned_scaled_beam_residual() {
        // ‖A‖ ~ 1e10 in the scaled coordinates; the residual must still reach 1e-10.
        let (a, b, c) = beam_like(&[10.0, 60.0, 400.0, 3e3], 0.01, true);
        let q = c.transpose() * &c;
        let sol = care(&a, &b, &q, &m(1, 1, &[1e-2])).unwrap();
        assert!(a.norm() > 1e9);
        assert!(
            sol.care.residual_rel < 1e-10,
            "residual {}",
            sol.care.residual_rel
        );
        assert!(sol.care.closed_loop_eigs.iter().all(|l| l.re < 0.0));
        // Same problem in unscaled coordinates (x = T x_s): X_s = T X T exactly.
        let (a0, b0, c0) = beam_like(&[10.0, 60.0, 400.0, 3e3], 0.01, false);
        let sol0 = care(&a0, &b0, &(c0.transpose() * &c0), &m(1, 1, &[1e-2])).unwrap();
        let n = a.nrows();
        let t: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { 1e-6 } else { 1e4 })
            .collect();
        let back = DMatrix::from_fn(n, n, |i, j| sol.care.x[(i, j)] / (t[i] * t[j]));
        assert!((&back - &sol0.care.x).norm() < 1e-8 * sol0.care.x.norm());
    }

    #[test]
    fn near_imaginary_axis_lightly_damped() {
        // ζ = 1e-4 oscillators: A's eigenvalues have |Re λ|/|λ| = 1e-4; with a weak
        // control penalty the Hamiltonian eigenvalues stay close to the axis.
        let (a, b, c) = beam_like(&[1.0, 7.0, 40.0, 250.0, 1500.0], 1e-4, false);
        let q = c.transpose() * &c * 1e-4;
        let sol = care(&a, &b, &q, &m(1, 1, &[1.0])).unwrap();
        assert!(
            sol.care.residual_rel < 1e-10,
            "residual {}",
            sol.care.residual_rel
        );
        assert!(sol.care.closed_loop_eigs.iter().all(|l| l.re < 0.0));
        // A pure undamped oscillator with no state weight: H has eigenvalues ±j.
        let osc = m(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let err = solve_care(&osc, &DMatrix::identity(2, 2), &DMatrix::zeros(2, 2)).unwrap_err();
        assert!(
            matches!(
                err,
                RiccatiError::EigenvaluesOnImaginaryAxis { count: 4, .. }
            ),
            "{err}"
        );
    }

    #[test]
    fn slow_poles_are_not_flagged_when_the_hamiltonian_norm_is_huge() {
        // Block-diag of a fast mode (ω = 1e5) and a slow weight pole (−1e-3): ‖H‖ ~ 1e10
        // but the slow eigenvalue is far from the axis relative to its own modulus.
        let mut a = DMatrix::zeros(3, 3);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -1e10;
        a[(1, 1)] = -2.0 * 0.02 * 1e5;
        a[(2, 2)] = -1e-3;
        let g = DMatrix::identity(3, 3) * 1e-2;
        let q = DMatrix::identity(3, 3);
        let sol = solve_care(&a, &g, &q).unwrap();
        assert!(sol.residual_rel < 1e-10, "{}", sol.residual_rel);
        assert!(sol.closed_loop_eigs.iter().any(|l| l.norm() < 1.0));
    }

    #[test]
    fn indefinite_g_hinf_type_against_hamiltonian_eigenvectors() {
        // G = B2B2ᵀ − γ⁻² B1B1ᵀ (indefinite), the X-Riccati of H∞ state feedback.
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let n = 6;
        let a =
            DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0)) - DMatrix::identity(n, n) * 0.5;
        let b1 = DMatrix::from_fn(n, 2, |_, _| rng.gen_range(-1.0..1.0));
        let b2 = DMatrix::from_fn(n, 2, |_, _| rng.gen_range(-1.0..1.0));
        let c1 = DMatrix::from_fn(2, n, |_, _| rng.gen_range(-1.0..1.0));
        let gamma = 5.0;
        let g = &b2 * b2.transpose() - &b1 * b1.transpose() / (gamma * gamma);
        assert!(g.symmetric_eigenvalues().min() < 0.0 && g.symmetric_eigenvalues().max() > 0.0);
        let q = c1.transpose() * &c1;
        let sol = solve_care(&a, &g, &q).unwrap();
        assert!(sol.residual_rel < 1e-12, "{}", sol.residual_rel);
        // Second method, no Schur form involved: the stable eigenvectors
        // [V1; V2] of H = [A, −G; −Q, −Aᵀ] from faer's eigendecomposition give
        // X = V2 V1⁻¹ (complex arithmetic; the imaginary part is round-off).
        #[allow(clippy::toplevel_ref_arg)] // `stack!`: see `lti`'s crate doc
        let h = stack![a, -&g; -&q, -a.transpose()];
        let e = crate::dense::to_faer(&h).eigen().unwrap();
        let stable: Vec<usize> = (0..2 * n).filter(|&i| e.S()[i].re < 0.0).collect();
        assert_eq!(stable.len(), n);
        let v1 = nalgebra::DMatrix::from_fn(n, n, |i, j| e.U()[(i, stable[j])]);
        let v2 = nalgebra::DMatrix::from_fn(n, n, |i, j| e.U()[(n + i, stable[j])]);
        let xc = v2 * v1.try_inverse().unwrap();
        let xim = xc.map(|z| z.im).norm();
        let xre = xc.map(|z| z.re);
        assert!(xim < 1e-10 * xre.norm(), "imaginary part {xim:e}");
        // Both are accurate to ~cond·eps; the eigenvector basis is the weaker.
        assert!(
            (&xre - &sol.x).norm() < 1e-9 * sol.x.norm(),
            "{}",
            (&xre - &sol.x).norm()
        );
    }

    #[test]
    fn errors_name_the_problem() {
        let a = DMatrix::zeros(2, 2);
        let e = solve_care(
            &a,
            &m(2, 2, &[1.0, 2.0, 0.0, 1.0]),
            &DMatrix::identity(2, 2),
        );
        assert!(matches!(
            e,
            Err(RiccatiError::NotSymmetric { name: "G", .. })
        ));
        let e = solve_care(&a, &DMatrix::identity(3, 3), &DMatrix::identity(2, 2));
        assert!(matches!(
            e,
            Err(RiccatiError::DimensionMismatch(s)) if s.name == "G"
        ));
        let b = m(2, 1, &[0.0, 1.0]);
        let e = care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[-1.0]));
        assert!(matches!(e, Err(RiccatiError::RNotPositiveDefinite)));
        // Unstabilizable: A = diag(1, −1), B only acts on the stable state, Q = I.
        let a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let e = care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[1.0]));
        assert!(e.is_err(), "unstabilizable system must not give a solution");
    }
}
