//! Lower bound of μ: a structured `Δ` that makes `I − MΔ` singular.
//!
//! Any `Q` in the structure with `σ̄(Qᵢ) ≤ 1` and a real positive eigenvalue
//! `λ` of `M Q` gives `Δ = Q/λ` with `det(I − MΔ) = 0` (`MQx = λx` ⇒
//! `(I − MΔ)x = 0`) and `σ̄(Δ) = 1/λ`, so `μ(M) ≥ λ`. Every reported bound
//! carries its `Δ`, and `σ_min(I − MΔ)` is returned as the check.
//!
//! Candidates `Q` come from the Packard–Fan–Doyle power iteration:
//! alternating right and left eigenvector updates `a = M b`, `z = M* w`,
//! `b = Q a`, `w = Q* z` with the alignment that maximises `Re z* M Q a`
//! blockwise: `Qᵢ = zᵢ aᵢ*/(|zᵢ||aᵢ|)` for a full block and the unit phase of
//! `aᵢ* zᵢ` for a scalar block. At a fixed point, `λ = |z* M Q a|` is an
//! eigenvalue of `MQ`. For complex structures the eigenvalue of largest
//! modulus of `MQ` is rotated onto the positive real axis by a common phase
//! (a complex `Q` times a phase is still in the structure).
//!
//! With real blocks the real scalars must stay real: they are projected to
//! `±1` and only the common phase `θ` of the complex blocks moves. An
//! eigenvalue `λ(θ)` of `M Q(θ)` that crosses the positive real axis as θ
//! sweeps the circle is located by false position on `Im λ(θ)`; the largest
//! such `λ` is the bound. These eigenproblems are solved at the numerical
//! rank of `M` (`M = XY`, so `MQ` and `YQX` share their nonzero
//! eigenvalues), which for parametric uncertainty is a fraction of the
//! channel count. (A verified local search, simpler than Young–Doyle's
//! mixed power iteration; real μ is discontinuous in `M`, so a destabilizing
//! Δ of the real blocks is often found better by a state-space search, as the
//! beam analysis does.)

use nalgebra::DVector;
use num_complex::Complex64;

use super::deflation::Deflation;
use super::structure::{eigenvalues, sigma_min, Block, BlockStructure, CMatrix, MuError};
use super::MuOptions;
use crate::rank::LowRank;

/// A lower bound with the destabilizing perturbation.
#[derive(Debug, Clone, PartialEq)]
pub struct LowerBound {
    /// The bound `μ(M) ≥ value` (0 if no destabilizing Δ was found).
    pub value: f64,
    /// `Δ` (w_dim × z_dim) in the structure with `σ̄(Δ) = 1/value` and
    /// `det(I − MΔ) ≈ 0`; empty (0×0) when `value == 0`.
    pub delta: CMatrix,
    /// `σ_min(I − MΔ)`, the check of the singularity (≈ round-off).
    pub residual: f64,
}

/// `M Q` for a padded block-diagonal `Q` (`M` with the padded column count,
/// any row count): each block of columns times its block (a column scaling
/// for scalar blocks).
fn mul_block_diag(s: &BlockStructure, mp: &CMatrix, q: &CMatrix) -> CMatrix {
    let mut out = CMatrix::zeros(mp.nrows(), mp.ncols());
    for (b, o) in s.blocks().iter().zip(s.padded_offsets()) {
        let k = b.padded();
        if b.is_full() {
            let cols = mp.columns(o, k) * q.view((o, o), (k, k));
            out.columns_mut(o, k).copy_from(&cols);
        } else {
            for j in 0..k {
                let d = q[(o + j, o + j)];
                out.column_mut(o + j).copy_from(&(mp.column(o + j) * d));
            }
        }
    }
    out
}

/// `M` factored through its numerical rank for the eigenvalues of `M Q`:
/// with `M = X Y` (`X` n×r, `Y` r×n), the nonzero eigenvalues of `M Q =
/// X (Y Q)` are those of the r×r `Y Q X`. A closed loop's `N(jω)` seen
/// through parametric uncertainty is far from full rank (each repeated
/// parameter enters through the few states it acts on), so the phase search
/// of a mixed lower bound solves eigenproblems of the rank, not of the
/// channel count. Singular values below `tol · σ̄(M)` are dropped: the
/// eigenvalues move by at most that much of `σ̄(M)`, and every reported
/// bound is checked on the full `M` (`σ_min(I − MΔ)`). The same SVD gives
/// the power iteration its first start, the top singular pair.
struct Factored {
    /// `(X, Y) = (U_r Σ_r, V_r*)`; `None` when `M` has full numerical rank
    /// (then `M Q` itself is used).
    xy: Option<(CMatrix, CMatrix)>,
    /// The top singular pair `(u₁, v₁)`, `M v₁ = σ̄ u₁`.
    top: (DVector<Complex64>, DVector<Complex64>),
}

impl Factored {
    /// The factor of the padded `mp` at its numerical rank
    /// ([`crate::rank::LowRank`]), kept when the rank is below the channel
    /// count.
    fn new(mp: &CMatrix, tol: f64) -> Result<Factored, MuError> {
        let n = mp.nrows();
        let m = faer::Mat::<Complex64>::from_fn(n, n, |i, j| mp[(i, j)]);
        let lr = LowRank::new(m.as_ref(), tol).ok_or(MuError::NoConvergence {
            context: "SVD of the lower bound's matrix",
        })?;
        let (u, v) = lr.top_singular_vectors();
        let top = (DVector::from_vec(u), DVector::from_vec(v));
        let xy = (lr.rank() < n).then(|| {
            let (l, r) = lr.factors();
            (
                CMatrix::from_fn(l.nrows(), l.ncols(), |i, j| l[(i, j)]),
                CMatrix::from_fn(r.nrows(), r.ncols(), |i, j| r[(i, j)]),
            )
        });
        Ok(Factored { xy, top })
    }

    /// A matrix with the nonzero eigenvalues of `M Q`: `Y Q X`, or `M Q`.
    fn core(&self, s: &BlockStructure, mp: &CMatrix, q: &CMatrix) -> CMatrix {
        match &self.xy {
            Some((x, y)) => mul_block_diag(s, y, q) * x,
            None => mul_block_diag(s, mp, q),
        }
    }
}

/// Computes `ρ_R`-type candidates: the best verified lower bound from a `Q`.
fn lower_from_q(
    s: &BlockStructure,
    mp: &CMatrix,
    rank: &Factored,
    q: &CMatrix,
    floor: f64,
    phase_points: usize,
) -> Result<Option<(f64, CMatrix)>, MuError> {
    let q = &project_real_blocks(s, q);
    if !s.has_real() {
        return complex_bound(&rank.core(s, mp, q), q);
    }
    // Mixed: rotate complex blocks by a common phase θ, look for a real positive eigenvalue.
    let has_complex = s.blocks().iter().any(|b| !b.is_real());
    let nth = if has_complex { phase_points.max(2) } else { 1 };
    let mut best: Option<(f64, CMatrix)> = None;
    let consider = |val: f64, qq: CMatrix, best: &mut Option<(f64, CMatrix)>| {
        if val > 0.0 && best.as_ref().is_none_or(|(b, _)| val > *b) {
            *best = Some((val, qq));
        }
    };
    // The core of M Q(θ) is affine in e^{jθ}: its real-block part plus the
    // rotated complex-block part.
    let (q_real, q_complex) = split_real_complex(s, q);
    let (k_real, k_complex) = (rank.core(s, mp, &q_real), rank.core(s, mp, &q_complex));
    let eig_at = |theta: f64| -> Result<Vec<Complex64>, MuError> {
        eigenvalues(&(&k_real + &k_complex * Complex64::from_polar(1.0, theta)))
    };
    let mut prev: Option<(f64, Vec<Complex64>)> = None;
    for k in 0..=nth {
        let th = 2.0 * std::f64::consts::PI * k as f64 / nth as f64;
        let ev = eig_at(th)?;
        for l in &ev {
            if l.re > 0.0 && l.im.abs() <= 1e-10 * l.norm() {
                consider(l.re, rotate_complex_blocks(s, q, th), &mut best);
            }
        }
        if let Some((pth, pev)) = &prev {
            // Track each eigenvalue with positive real part to its nearest
            // successor; where its imaginary part changes sign, locate the
            // crossing. Only crossings whose modulus could beat the best
            // bound so far are refined (the modulus varies continuously
            // along the arc, so a crossing between |l0| and |l1| well below
            // the best cannot win).
            let floor = best.as_ref().map_or(floor, |(b, _)| b.max(floor));
            for l0 in pev.iter().filter(|l| l.re > 0.0) {
                let l1 = *ev
                    .iter()
                    .min_by(|a, b| (*a - l0).norm().total_cmp(&(*b - l0).norm()))
                    .unwrap();
                if l1.re <= 0.0
                    || l0.im.signum() == l1.im.signum()
                    || l0.norm().max(l1.norm()) < 0.9 * floor
                {
                    continue;
                }
                let thf = real_axis_crossing(&eig_at, (*pth, *l0), (th, l1))?;
                let qq = rotate_complex_blocks(s, q, thf);
                let ef = eig_at(thf)?;
                if let Some(l) = ef
                    .iter()
                    .filter(|l| l.re > 0.0 && l.im.abs() <= 1e-8 * l.norm())
                    .max_by(|x, y| x.re.total_cmp(&y.re))
                {
                    consider(l.re, qq, &mut best);
                }
            }
        }
        prev = Some((th, ev));
    }
    Ok(best)
}

/// `Q` with every real block projected to `±I` (the sign of its first diagonal
/// entry's real part): real blocks must hold real values in [−1, 1], and a
/// complex-relaxed iterate may carry a phase there.
fn project_real_blocks(s: &BlockStructure, q: &CMatrix) -> CMatrix {
    let mut q = q.clone();
    for (b, o) in s.blocks().iter().zip(s.padded_offsets()) {
        if b.is_real() {
            let sign = q[(o, o)].re.signum();
            for i in 0..b.padded() {
                q[(o + i, o + i)] = Complex64::new(sign, 0.0);
            }
        }
    }
    q
}

/// `Q = Q_real + Q_complex`: the real blocks alone and the complex blocks
/// alone (each zero elsewhere).
fn split_real_complex(s: &BlockStructure, q: &CMatrix) -> (CMatrix, CMatrix) {
    let (mut real, mut complex) = (q.clone(), q.clone());
    for (b, o) in s.blocks().iter().zip(s.padded_offsets()) {
        let k = b.padded();
        let zero = if b.is_real() { &mut complex } else { &mut real };
        zero.view_mut((o, o), (k, k)).fill(Complex64::new(0.0, 0.0));
    }
    (real, complex)
}

/// A purely complex structure: the eigenvalue of largest modulus of `MQ`
/// (of `mq`, a matrix with the same nonzero eigenvalues), rotated onto the
/// positive real axis by a common phase of `Q`.
fn complex_bound(mq: &CMatrix, q: &CMatrix) -> Result<Option<(f64, CMatrix)>, MuError> {
    let ev = eigenvalues(mq)?;
    let Some(l) = ev.into_iter().max_by(|a, b| a.norm().total_cmp(&b.norm())) else {
        return Ok(None);
    };
    if l.norm() <= 0.0 {
        return Ok(None);
    }
    let rot = Complex64::from_polar(1.0, -l.arg());
    Ok(Some((l.norm(), q * rot)))
}

/// `Q` with its complex blocks rotated by the common phase `e^{jθ}`.
fn rotate_complex_blocks(s: &BlockStructure, q: &CMatrix, theta: f64) -> CMatrix {
    let mut qq = q.clone();
    let ph = Complex64::from_polar(1.0, theta);
    for (b, o) in s.blocks().iter().zip(s.padded_offsets()) {
        if !b.is_real() {
            let k = b.padded();
            let blk = qq.view((o, o), (k, k)) * ph;
            qq.view_mut((o, o), (k, k)).copy_from(&blk);
        }
    }
    qq
}

/// The phase θ between `a.0` and `b.0` where the eigenvalue `a.1` of
/// `eig_at(a.0)` (followed to its nearest successor at every trial) crosses
/// the real axis, `b.1` being its successor at `b.0` on the other side:
/// Illinois false position on `Im λ(θ)`.
fn real_axis_crossing(
    eig_at: &dyn Fn(f64) -> Result<Vec<Complex64>, MuError>,
    a: (f64, Complex64),
    b: (f64, Complex64),
) -> Result<f64, MuError> {
    let ((mut a, mut la), (mut b, lb)) = (a, b);
    let (mut fa, mut fb) = (la.im, lb.im);
    let mut side = 0i8;
    for _ in 0..40 {
        let mid = if (fb - fa).abs() > 0.0 {
            (a * fb - b * fa) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        let mid = if mid > a.min(b) && mid < a.max(b) {
            mid
        } else {
            0.5 * (a + b)
        };
        let em = eig_at(mid)?;
        let lm = *em
            .iter()
            .min_by(|x, y| (*x - la).norm().total_cmp(&(*y - la).norm()))
            .unwrap();
        if lm.im.abs() <= 1e-12 * lm.norm() || (b - a).abs() < 1e-13 {
            a = mid;
            b = mid;
            break;
        }
        if lm.im.signum() == la.im.signum() {
            a = mid;
            la = lm;
            fa = lm.im;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = mid;
            fb = lm.im;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    Ok(0.5 * (a + b))
}

/// Power-iteration alignment of `Q` from right vector `a` and left vector `z`.
fn align(
    s: &BlockStructure,
    a: &DVector<Complex64>,
    z: &DVector<Complex64>,
    real_projected: bool,
) -> CMatrix {
    let n = s.padded_dim();
    let mut q = CMatrix::zeros(n, n);
    for (b, o) in s.blocks().iter().zip(s.padded_offsets()) {
        let k = b.padded();
        let ai = a.rows(o, k);
        let zi = z.rows(o, k);
        let (na, nz) = (ai.norm(), zi.norm());
        match b {
            Block::Full { .. } => {
                if na > 0.0 && nz > 0.0 {
                    let blk = zi * ai.adjoint() / Complex64::new(na * nz, 0.0);
                    q.view_mut((o, o), (k, k)).copy_from(&blk);
                }
            }
            _ => {
                let c = ai.dotc(&zi); // a* z
                let ph = if c.norm() > 0.0 {
                    c / c.norm()
                } else {
                    Complex64::new(1.0, 0.0)
                };
                let ph = if b.is_real() && real_projected {
                    Complex64::new(if ph.re >= 0.0 { 1.0 } else { -1.0 }, 0.0)
                } else {
                    ph
                };
                for i in 0..k {
                    q[(o + i, o + i)] = ph;
                }
            }
        }
    }
    q
}

/// Each full block alone (every other block zero): `μ ≥ σ̄(M_ii)`, exactly,
/// with `Qᵢ = v u*` from the top singular pair (`M_ii v = σ u`, so `u` is an
/// eigenvector of `M Q` with eigenvalue `σ`). A floor the power iteration
/// must beat, and on RP the whole bound wherever the parameters cannot
/// destabilize.
fn full_block_candidates(s: &BlockStructure, mp: &CMatrix) -> Option<(f64, CMatrix)> {
    let n = mp.nrows();
    let mut best: Option<(f64, CMatrix)> = None;
    for (b, o) in s.blocks().iter().zip(s.padded_offsets()) {
        if !b.is_full() {
            continue;
        }
        let k = b.padded();
        let svd = mp.view((o, o), (k, k)).into_owned().svd(true, true);
        let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
            continue;
        };
        let imax = (0..svd.singular_values.len())
            .max_by(|&x, &y| svd.singular_values[x].total_cmp(&svd.singular_values[y]))?;
        let sv = svd.singular_values[imax];
        if sv > 0.0 && best.as_ref().is_none_or(|(v, _)| sv > *v) {
            let mut q = CMatrix::zeros(n, n);
            let blk = vt.row(imax).adjoint() * u.column(imax).adjoint();
            q.view_mut((o, o), (k, k)).copy_from(&blk);
            best = Some((sv, q));
        }
    }
    best
}

/// Lifts a padded `Q̃` of the deflated problem to the original padded
/// coordinates: a scalar block keeps its `δ` on every channel (the dropped
/// ones cannot see it), a full block `Q = R [Q̃ 0; 0 0] L*`.
fn lift(s: &BlockStructure, def: &Deflation, q: &CMatrix) -> CMatrix {
    let n = s.padded_dim();
    let mut out = CMatrix::zeros(n, n);
    let mut at = 0;
    for ((b, o), rot) in s
        .blocks()
        .iter()
        .zip(s.padded_offsets())
        .zip(&def.rotations)
    {
        let (k, r) = (b.padded(), rot.kept);
        if r == 0 {
            continue;
        }
        if b.is_full() {
            let mut qp = faer::Mat::<Complex64>::zeros(k, k);
            for i in 0..r {
                for j in 0..r {
                    qp[(i, j)] = q[(at + i, at + j)];
                }
            }
            let full = &rot.right * &qp * rot.left.adjoint();
            for i in 0..k {
                for j in 0..k {
                    out[(o + i, o + j)] = full[(i, j)];
                }
            }
        } else {
            let d = q[(at, at)];
            for i in 0..k {
                out[(o + i, o + i)] = d;
            }
        }
        at += r;
    }
    out
}

/// Lower bound of μ(M) with the destabilizing perturbation: the best of the
/// full-block candidates and the power iteration (on the deflated matrix
/// when channels can be dropped, see `mu::deflation`).
pub fn mu_lower(m: &CMatrix, s: &BlockStructure, opts: &MuOptions) -> Result<LowerBound, MuError> {
    mu_lower_hinted(m, s, opts, None)
}

/// [`mu_lower`] that also tries `hint`, a destabilizing `Δ` (w_dim × z_dim)
/// of a nearby matrix (e.g. the previous frequency's), scaled blockwise to
/// unit norm and re-aligned by the phase search.
pub fn mu_lower_hinted(
    m: &CMatrix,
    s: &BlockStructure,
    opts: &MuOptions,
    hint: Option<&CMatrix>,
) -> Result<LowerBound, MuError> {
    s.check(m)?;
    let mp = s.pad(m);
    let mut best = full_block_candidates(s, &mp);
    let floor = best.as_ref().map_or(0.0, |(v, _)| *v);
    let deflated = match (!opts.lower_undeflated)
        .then(|| Deflation::new(s, &mp, opts.deflation_tol))
        .flatten()
    {
        Some(def) => match &def.structure {
            Some(rs) => {
                let f = Factored::new(&def.matrix, opts.deflation_tol)?;
                power_iteration(&def.matrix, &f, rs, opts, floor)?
                    .map(|(v, q)| (v, lift(s, &def, &q)))
            }
            None => None,
        },
        None => None,
    };
    if let Some((v, q)) = deflated {
        if best.as_ref().is_none_or(|(bv, _)| v > *bv) {
            best = Some((v, q));
        }
    }
    let f = Factored::new(&mp, opts.deflation_tol)?;
    // The undeflated iteration instead (when asked): twice the cost, but its
    // iterates find real destabilizers the deflated one misses.
    if opts.lower_undeflated {
        let floor = best.as_ref().map_or(0.0, |(v, _)| *v);
        if let Some((v, q)) = power_iteration(&mp, &f, s, opts, floor)? {
            if best.as_ref().is_none_or(|(bv, _)| v > *bv) {
                best = Some((v, q));
            }
        }
    }
    // A perturbation that destabilized a nearby matrix, re-aligned here.
    if let Some(h) = hint.filter(|h| h.nrows() == s.w_dim() && h.ncols() == s.z_dim()) {
        let q = s.normalized_pad_delta(h);
        let floor = best.as_ref().map_or(0.0, |(v, _)| *v);
        if let Some((v, q)) = lower_from_q(s, &mp, &f, &q, floor, opts.phase_points)? {
            if best.as_ref().is_none_or(|(bv, _)| v > *bv) {
                best = Some((v, q));
            }
        }
    }
    match best {
        None => Ok(LowerBound {
            value: 0.0,
            delta: CMatrix::zeros(0, 0),
            residual: f64::NAN,
        }),
        Some((v, q)) => {
            let delta = s.unpad_delta(&q) / Complex64::new(v, 0.0);
            let i = CMatrix::identity(m.nrows(), m.nrows());
            let residual = sigma_min(&(i - m * &delta));
            Ok(LowerBound {
                value: v,
                delta,
                residual,
            })
        }
    }
}

/// The power iteration on a padded square `mp`; candidates must beat `floor`.
fn power_iteration(
    mp: &CMatrix,
    f: &Factored,
    s: &BlockStructure,
    opts: &MuOptions,
    floor: f64,
) -> Result<Option<(f64, CMatrix)>, MuError> {
    let n = mp.nrows();
    let mut best: Option<(f64, CMatrix)> = None;
    let (u1, v1) = &f.top;
    let mut starts: Vec<(DVector<Complex64>, DVector<Complex64>)> = vec![(v1.clone(), u1.clone())];
    // deterministic pseudo-random extra starts
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for _ in 1..opts.power_starts.max(1) {
        let b = DVector::from_fn(n, |_, _| Complex64::new(rnd(), rnd()));
        let w = DVector::from_fn(n, |_, _| Complex64::new(rnd(), rnd()));
        starts.push((b, w));
    }
    let variants: &[bool] = if s.has_real() {
        &[false, true]
    } else {
        &[false]
    };
    for (b0, w0) in starts {
        for &proj in variants {
            let (mut b, mut w) = (b0.clone(), w0.clone());
            for it in 0..opts.power_iters {
                let mut a = mp * &b;
                let mut z = mp.adjoint() * &w;
                let (na, nz) = (a.norm(), z.norm());
                if na == 0.0 || nz == 0.0 {
                    break;
                }
                a /= Complex64::new(na, 0.0);
                z /= Complex64::new(nz, 0.0);
                let q = align(s, &a, &z, proj);
                b = &q * &a;
                w = q.adjoint() * &z;
                // complex structures: cheap check every 10 iterations; mixed
                // ones (phase sweep, ~30 eigen-solves each) only at the end
                let check = if s.has_real() {
                    it + 1 == opts.power_iters
                } else {
                    it % 10 == 9
                };
                if check || it + 1 == opts.power_iters {
                    let fl = best.as_ref().map_or(floor, |(v, _)| v.max(floor));
                    if let Some((v, qq)) = lower_from_q(s, mp, f, &q, fl, opts.phase_points)? {
                        if v > fl {
                            best = Some((v, qq));
                        }
                    }
                }
            }
        }
    }
    Ok(best)
}
