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
    let scaled = ScaledCare::new(a, &g, &q);
    let (at, gt, qt, d) = (&scaled.a, &scaled.g, &scaled.q, &scaled.d);
    let ht = stack![at, -gt; -qt, -at.transpose()];

    // 2. Ordered Schur, stable first, with the own-modulus imaginary-axis test.
    let (sch, k) = ordered_schur(&ht, |l| l.re < 0.0)?;
    let eigs = sch.eigenvalues();
    check_dichotomy(&eigs, 1e3 * f64::EPSILON * ht.norm(), opts.axis_tol)?;
    if k != n {
        return Err(RiccatiError::NoStabilizingSolution {
            reason: format!("Hamiltonian has {k} stable eigenvalues, expected {n}"),
        });
    }
    // 3. X̃ = U2 U1⁻¹ via U1ᵀ X̃ = U2ᵀ.
    let (xt, rcond) = stable_subspace_solution(&sch.z, n)?;

    // 4. Newton–Kleinman refinement on the scaled equation.
    let (xt, steps) = newton_refine(at, gt, qt, xt, opts.max_newton);

    // 5. Unscale and verify.
    let x = DMatrix::from_fn(n, n, |i, j| xt[(i, j)] / (d[i] * d[j]));
    let residual_rel = care_residual(a, &g, &q, &x);
    let acl = at - gt * &xt;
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

/// The Hamiltonian's symplectic diagonal scaling `x = D x̃` (powers of 2, so
/// exact): `Ã = D⁻¹ A D`, `G̃ = D⁻¹ G D⁻¹`, `Q̃ = D Q D`, from the balancing
/// of the Hamiltonian.
struct ScaledCare {
    a: DMatrix<f64>,
    g: DMatrix<f64>,
    q: DMatrix<f64>,
    d: Vec<f64>,
}

impl ScaledCare {
    // clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
    #[allow(clippy::toplevel_ref_arg)]
    fn new(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> ScaledCare {
        let n = a.nrows();
        let h = stack![a, -g; -q, -a.transpose()];
        let s = balance_matrix(&h).scale;
        let d: Vec<f64> = (0..n)
            .map(|i| 2f64.powi((0.5 * (s[i] / s[n + i]).log2()).round() as i32))
            .collect();
        ScaledCare {
            a: DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]),
            g: DMatrix::from_fn(n, n, |i, j| g[(i, j)] / (d[i] * d[j])),
            q: DMatrix::from_fn(n, n, |i, j| q[(i, j)] * d[i] * d[j]),
            d,
        }
    }
}

/// No Hamiltonian eigenvalue on the imaginary axis: `|Re λ| ≤ axis_tol·|λ| +
/// floor` is refused, naming the count and the eigenvalue closest to the axis
/// relative to its modulus.
fn check_dichotomy(eigs: &[Complex64], floor: f64, axis_tol: f64) -> Result<(), RiccatiError> {
    let mut count = 0;
    let mut worst = (f64::INFINITY, Complex64::new(0.0, 0.0));
    for l in eigs {
        let m = l.norm();
        let ratio = if m == 0.0 { 0.0 } else { l.re.abs() / m };
        if l.re.abs() <= axis_tol * m + floor {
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
    Ok(())
}

/// `X = U₂ U₁⁻¹` (symmetrized) from the Schur vectors `z` whose first `n`
/// columns span the stable subspace, with the reciprocal 1-norm condition of
/// `U₁` (refused when it is singular to working precision).
fn stable_subspace_solution(
    z: &DMatrix<f64>,
    n: usize,
) -> Result<(DMatrix<f64>, f64), RiccatiError> {
    let u1 = z.view((0, 0), (n, n)).clone_owned();
    let u2 = z.view((n, 0), (n, n)).clone_owned();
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
    Ok(((&xt + xt.transpose()) * 0.5, rcond))
}

/// Newton–Kleinman steps on `Aᵀ X + X A − X G X + Q = 0` from `x`, at most
/// `max_steps`, each kept only while it lowers the relative residual by 10 %;
/// returns the refined `X` and the steps kept.
fn newton_refine(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    mut x: DMatrix<f64>,
    max_steps: usize,
) -> (DMatrix<f64>, usize) {
    let mut res = care_residual(a, g, q, &x);
    let mut steps = 0;
    for _ in 0..max_steps {
        if res < 4.0 * f64::EPSILON {
            break;
        }
        let ac = a - g * &x;
        let r = residual_matrix(a, g, q, &x);
        let delta = match lyap_t(&ac, &r) {
            Ok(dx) => dx,
            Err(_) => break,
        };
        let cand = &x + delta;
        let cand = (&cand + cand.transpose()) * 0.5;
        let cres = care_residual(a, g, q, &cand);
        if cres.is_finite() && cres < 0.9 * res {
            x = cand;
            res = cres;
            steps += 1;
        } else {
            break;
        }
    }
    (x, steps)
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
