//! Model order reduction by balanced truncation (square-root method), with the
//! unstable part kept.
//!
//! 1. **Stable/unstable split.** The matrix sign function `S = sign(A)`
//!    (scaled Newton iteration `Z ← (Z/c + c Z⁻¹)/2`, `c = |det Z|^{1/n}`)
//!    gives the spectral projectors `(I ∓ S)/2` onto the stable and the
//!    unstable invariant subspaces. With orthonormal bases `V_s`, `V_u` of their
//!    ranges, `T = [V_s V_u]` block-diagonalizes `A`, so
//!    `G = G_s + G_u` (additive decomposition). `G_u` is kept whole.
//! 2. **Gramians** of `G_s = (A_s, B_s, C_s)`:
//!    `A_s P + P A_sᵀ + B_s B_sᵀ = 0`, `A_sᵀ Q + Q A_s + C_sᵀ C_s = 0`, solved
//!    by Bartels–Stewart on the complex Schur form `A_s = U T U*`
//!    (column-by-column triangular solves).
//! 3. **Square root.** Factors `P = L_c L_cᵀ`, `Q = L_o L_oᵀ` (from the
//!    symmetric eigendecompositions, robust to semi-definiteness), the SVD
//!    `L_oᵀ L_c = U Σ Vᵀ` gives the Hankel singular values `σᵢ = Σᵢᵢ`, and
//!    for order r: `T_r = L_c V_r Σ_r^{-1/2}`, `T_l = Σ_r^{-1/2} U_rᵀ L_oᵀ`,
//!    `(A_r, B_r, C_r) = (T_l A_s T_r, T_l B_s, C_s T_r)`.
//! 4. The a-priori bound `‖G − G_r‖∞ ≤ 2 Σ_{i>r} σᵢ` (Glover/Enns) holds for
//!    the stable part; since `G_u` is kept exactly, it holds for `G`.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::statespace::StateSpace;

/// Errors of the reduction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReductionError {
    /// A pole lies on (or numerically at) the imaginary axis: no stable/unstable split.
    #[error(
        "reduction: a pole lies on the imaginary axis (sign-function iteration did not converge)"
    )]
    ImaginaryAxisPole,
    /// The requested order is below the number of unstable poles (which are kept).
    #[error("reduction: requested order {requested} is below the {unstable} unstable poles that must be kept")]
    OrderBelowUnstable {
        /// Order requested.
        requested: usize,
        /// Unstable poles.
        unstable: usize,
    },
    /// The requested order exceeds the system order.
    #[error("reduction: requested order {requested} exceeds the system order {order}")]
    OrderTooLarge {
        /// Order requested.
        requested: usize,
        /// Order of the system.
        order: usize,
    },
    /// An error bound that is not a positive finite number.
    #[error("reduction: error bound must be positive and finite, got {0}")]
    BadBound(f64),
    /// A linear-algebra step failed.
    #[error("reduction: numerical failure in {0}")]
    Numerical(&'static str),
}

/// What to reduce to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// Total order of the result (unstable part included).
    Order(usize),
    /// Smallest order whose a-priori bound `2 Σ_{i>r} σᵢ` is ≤ the value.
    ErrorBound(f64),
}

/// The result of a balanced truncation.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduced {
    /// The reduced system (stable part balanced, then the unstable part).
    pub system: StateSpace,
    /// Hankel singular values of the stable part, decreasing.
    pub hankel_singular_values: Vec<f64>,
    /// Number of unstable poles kept.
    pub unstable: usize,
    /// Order of the kept stable part.
    pub stable_order: usize,
    /// A-priori bound `2 Σ` of the discarded Hankel singular values.
    pub error_bound: f64,
}

/// Matrix sign function by the determinant-scaled Newton iteration.
fn sign_function(a: &DMatrix<f64>) -> Result<DMatrix<f64>, ReductionError> {
    let n = a.nrows();
    let mut z = a.clone();
    for it in 0..100 {
        let lu = z.clone().lu();
        let det = lu.determinant();
        let zi = lu.try_inverse().ok_or(ReductionError::ImaginaryAxisPole)?;
        let c = if it < 20 && det.is_finite() && det != 0.0 {
            det.abs().powf(1.0 / n as f64)
        } else {
            1.0
        };
        let znew = (&z / c + &zi * c) * 0.5;
        let diff = (&znew - &z).norm() / znew.norm();
        z = znew;
        if !diff.is_finite() {
            return Err(ReductionError::ImaginaryAxisPole);
        }
        if diff < 1e-13 {
            return Ok(z);
        }
    }
    Err(ReductionError::ImaginaryAxisPole)
}

/// Orthonormal basis of the range of a projector of known rank.
fn range_basis(p: &DMatrix<f64>, rank: usize) -> DMatrix<f64> {
    let svd = p.clone().svd(true, false);
    let u = svd.u.expect("u requested");
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    DMatrix::from_fn(p.nrows(), rank, |i, j| u[(i, idx[j])])
}

/// Additive stable/unstable decomposition: `(G_s, G_u)` with `G = G_s + G_u`
/// (the feedthrough stays with `G_s`).
pub fn stable_unstable_split(sys: &StateSpace) -> Result<(StateSpace, StateSpace), ReductionError> {
    let n = sys.nstates();
    let (p, m) = (sys.noutputs(), sys.ninputs());
    if n == 0 {
        return Ok((
            sys.clone(),
            StateSpace::new(
                DMatrix::zeros(0, 0),
                DMatrix::zeros(0, m),
                DMatrix::zeros(p, 0),
                DMatrix::zeros(p, m),
            )
            .unwrap(),
        ));
    }
    let s = sign_function(&sys.a)?;
    let ps = (DMatrix::identity(n, n) - &s) * 0.5;
    let ns = ps.trace().round().clamp(0.0, n as f64) as usize;
    let nu = n - ns;
    let mut t = DMatrix::zeros(n, n);
    if ns > 0 {
        t.view_mut((0, 0), (n, ns)).copy_from(&range_basis(&ps, ns));
    }
    if nu > 0 {
        let pu = (DMatrix::identity(n, n) + &s) * 0.5;
        t.view_mut((0, ns), (n, nu))
            .copy_from(&range_basis(&pu, nu));
    }
    let ti = t
        .clone()
        .try_inverse()
        .ok_or(ReductionError::Numerical("stable/unstable basis"))?;
    let a = &ti * &sys.a * &t;
    let b = &ti * &sys.b;
    let c = &sys.c * &t;
    let gs = StateSpace::new(
        a.view((0, 0), (ns, ns)).into_owned(),
        b.rows(0, ns).into_owned(),
        c.columns(0, ns).into_owned(),
        sys.d.clone(),
    )
    .map_err(|_| ReductionError::Numerical("split shapes"))?;
    let gu = StateSpace::new(
        a.view((ns, ns), (nu, nu)).into_owned(),
        b.rows(ns, nu).into_owned(),
        c.columns(ns, nu).into_owned(),
        DMatrix::zeros(p, m),
    )
    .map_err(|_| ReductionError::Numerical("split shapes"))?;
    Ok((gs, gu))
}

/// Solves `A X + X Aᵀ + W = 0` for stable `A`: the workspace's one Lyapunov
/// solver ([`crate::lyapunov::lyap`], Bartels–Stewart on the real Schur form
/// of [`crate::schur`]; nalgebra's Schur iteration, used here before, failed
/// to converge on D-K controllers whose states span orders of magnitude).
pub fn lyap_stable(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>, ReductionError> {
    crate::lyapunov::lyap(a, w).map_err(|_| ReductionError::Numerical("Lyapunov equation"))
}

/// A factor `L` with `X ≈ L Lᵀ` of a symmetric positive semi-definite matrix.
fn psd_factor(x: &DMatrix<f64>) -> DMatrix<f64> {
    let e = SymmetricEigen::new(x.clone());
    let n = x.nrows();
    DMatrix::from_fn(n, n, |i, j| {
        e.eigenvectors[(i, j)] * e.eigenvalues[j].max(0.0).sqrt()
    })
}

/// Hankel singular values of the stable part of `sys`, decreasing.
pub fn hankel_singular_values(sys: &StateSpace) -> Result<Vec<f64>, ReductionError> {
    let (gs, _) = stable_unstable_split(sys)?;
    Ok(square_root_factors(&gs)?.2)
}

/// Cholesky-type factors of the two Gramians and the Hankel singular values.
type SquareRootFactors = (DMatrix<f64>, DMatrix<f64>, Vec<f64>);

fn square_root_factors(gs: &StateSpace) -> Result<SquareRootFactors, ReductionError> {
    let p = lyap_stable(&gs.a, &(&gs.b * gs.b.transpose()))?;
    let q = lyap_stable(&gs.a.transpose(), &(gs.c.transpose() * &gs.c))?;
    let lc = psd_factor(&p);
    let lo = psd_factor(&q);
    let svd = (lo.transpose() * &lc).svd(true, true);
    let (u, vt) = (
        svd.u.ok_or(ReductionError::Numerical("SVD"))?,
        svd.v_t.ok_or(ReductionError::Numerical("SVD"))?,
    );
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let sv: Vec<f64> = idx.iter().map(|&i| svd.singular_values[i]).collect();
    let n = gs.nstates();
    let us = DMatrix::from_fn(n, n, |i, j| u[(i, idx[j])]);
    let vs = DMatrix::from_fn(n, n, |i, j| vt[(idx[j], i)]);
    // T_r columns and T_l rows for all orders (scaled by Σ^{-1/2} later).
    let tr = &lc * vs;
    let tl = us.transpose() * lo.transpose();
    Ok((tr, tl, sv))
}

/// Balanced truncation of `sys` to the target, keeping every unstable pole.
pub fn balanced_truncation(sys: &StateSpace, target: Target) -> Result<Reduced, ReductionError> {
    let (gs, gu) = stable_unstable_split(sys)?;
    let nu = gu.nstates();
    let ns = gs.nstates();
    let (tr, tl, hsv) = if ns > 0 {
        square_root_factors(&gs)?
    } else {
        (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0), vec![])
    };
    // numerical rank of the stable part: states with σᵢ below round-off carry nothing
    let smax = hsv.first().cloned().unwrap_or(0.0);
    let rank = hsv
        .iter()
        .filter(|&&s| s > smax * 1e-13 * ns.max(1) as f64)
        .count();
    let tail = |r: usize| 2.0 * hsv[r.min(hsv.len())..].iter().sum::<f64>();
    let r = match target {
        Target::Order(k) => {
            if k > sys.nstates() {
                return Err(ReductionError::OrderTooLarge {
                    requested: k,
                    order: sys.nstates(),
                });
            }
            if k < nu {
                return Err(ReductionError::OrderBelowUnstable {
                    requested: k,
                    unstable: nu,
                });
            }
            (k - nu).min(rank)
        }
        Target::ErrorBound(e) => {
            if !(e.is_finite() && e > 0.0) {
                return Err(ReductionError::BadBound(e));
            }
            (0..=rank).find(|&r| tail(r) <= e).unwrap_or(rank)
        }
    };
    let scale: Vec<f64> = hsv[..r].iter().map(|s| 1.0 / s.sqrt()).collect();
    let trr = DMatrix::from_fn(ns, r, |i, j| tr[(i, j)] * scale[j]);
    let tlr = DMatrix::from_fn(r, ns, |i, j| tl[(i, j)] * scale[i]);
    let ar = &tlr * &gs.a * &trr;
    let br = &tlr * &gs.b;
    let cr = &gs.c * &trr;
    let n = r + nu;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (r, r)).copy_from(&ar);
    a.view_mut((r, r), (nu, nu)).copy_from(&gu.a);
    let mut b = DMatrix::zeros(n, sys.ninputs());
    b.rows_mut(0, r).copy_from(&br);
    b.rows_mut(r, nu).copy_from(&gu.b);
    let mut c = DMatrix::zeros(sys.noutputs(), n);
    c.columns_mut(0, r).copy_from(&cr);
    c.columns_mut(r, nu).copy_from(&gu.c);
    let system = StateSpace::new(a, b, c, sys.d.clone())
        .map_err(|_| ReductionError::Numerical("assembly"))?;
    Ok(Reduced {
        system,
        error_bound: tail(r),
        hankel_singular_values: hsv,
        unstable: nu,
        stable_order: r,
    })
}

/// The actual error `‖G − G_r‖∞` of a truncation `red` of `sys`. The
/// unstable part is kept exactly, so it cancels in the transfer function, but
/// not in a state-space difference (whose unstable modes would make the H∞
/// norm undefined): the error is that of the stable parts, `sys`'s stable
/// part against `red`'s leading `stable_order` states (its balanced stable
/// part, block diagonal from the unstable one).
pub fn truncation_error(sys: &StateSpace, red: &Reduced) -> Result<f64, ReductionError> {
    let (gs, _) = stable_unstable_split(sys)?;
    let r = red.stable_order;
    let s = &red.system;
    let grs = StateSpace::new(
        s.a.view((0, 0), (r, r)).into_owned(),
        s.b.rows(0, r).into_owned(),
        s.c.columns(0, r).into_owned(),
        s.d.clone(),
    )
    .map_err(|_| ReductionError::Numerical("stable part of the reduced system"))?;
    let diff = gs
        .difference(&grs)
        .map_err(|_| ReductionError::Numerical("difference of the stable parts"))?;
    crate::hinfnorm::hinfnorm(&diff)
        .map(|h| h.value)
        .map_err(|_| ReductionError::Numerical("H-infinity norm of the error"))
}
