//! Upper bound of μ by D- and G-scaling (Fan–Tits–Doyle), minimised by a
//! quasi-Newton method on a smoothed maximum eigenvalue.
//!
//! **The bound.** For `D` commuting with the structure (per block: an
//! invertible `Dᵢ` for a repeated scalar, `dᵢ I` for a full block) and a
//! Hermitian `G'` supported on the repeated real blocks, with `A = D M D⁻¹`,
//!
//! ```text
//! H(D, G') = A*A + j(G'A − A*G'),     μ(M) ≤ sqrt(max(0, λ_max(H))).
//! ```
//!
//! (`λ_max(H) ≤ β²` is `σ̄((A/β − jG)(I + G²)^{-1/2}) ≤ 1` with `G' = βG`
//! expanded; for `G' = 0` it is the classical `σ̄(D M D⁻¹) ≥ μ`.) Every
//! `(D, G')` certifies its own bound, so the value returned is the exact
//! `λ_max` at the best point the search evaluated, never a smoothed or
//! extrapolated number. In `(X, Y) = (D*D, D*G'D)` the condition
//! `M*XM + j(YM − M*Y) ≤ β²X` is an LMI, so the minimum is a generalized
//! eigenvalue problem: quasi-convex, without spurious local minima.
//!
//! **Parameterisation.** `Dᵢ = exp(Sᵢ)` with `Sᵢ` Hermitian (`sᵢ I` on full
//! blocks), a vector space on which `D` is positive definite by construction
//! (a unitary factor of `D` can be absorbed into `G'`, so nothing is lost).
//! Restricted families ([`UpperScalings`]) make `Sᵢ` real diagonal or scalar
//! and drop or diagonalise `G'`.
//!
//! **Smoothing.** `λ_max` is not differentiable where eigenvalues coalesce,
//! which they do at the optimum. We minimise the soft maximum
//! `f_τ = τ log Σᵢ exp(λᵢ(H)/τ)` (`λ_max ≤ f_τ ≤ λ_max + τ log n`) with τ
//! decreasing through [`MuOptions::temperatures`] (relative to `λ_max`);
//! each stage starts from the previous one's end. With `H = V Λ V*` and
//! softmax weights `ωᵢ`, `∇_H f_τ = W = V diag(ω) V*`, and (`⟨X, Y⟩ = Re tr X*Y`)
//!
//! ```text
//! Z = 2 (A − jG') W
//! ∂f/∂D   = blockdiag(Z A* − A* Z) D⁻*          (from dA = dD D⁻¹ A − A dD D⁻¹)
//! ∂f/∂G'  = blockdiag_real(j (A W − W A*))       (Hermitian)
//! ∂f/∂S   = U (Φ ∘ (U* ∂f/∂D U)) U*,  S = U diag(σ) U*,
//!           Φ_pq = (e^{σ_p} − e^{σ_q})/(σ_p − σ_q)  (e^{σ_p} when equal)
//! ```
//!
//! the last being the Daleckii–Krein formula for the derivative of `exp` at a
//! Hermitian argument. Only the block-diagonal parts of the products are
//! formed. The search is L-BFGS with Armijo backtracking. A cold start first
//! minimises over `D` alone at the first temperature (at a large τ the
//! objective tends to `tr H / n`, linear and so unbounded in `G'`; its `D`
//! part is Osborne's Frobenius-norm balancing). A warm start takes a nearby
//! matrix's `D` (the neighbouring frequency's) and starts `G'` at zero, then
//! runs the warm temperatures: the optimal `D` is continuous in ω, but `G'`
//! answers the phase of the loop, which turns through π across each lightly
//! damped mode, and a neighbour's `G'` there starts the search far from this
//! matrix's optimum, where the last stage cannot get out in its steps.

use faer::{c64, Mat, MatRef, Side};
use serde::{Deserialize, Serialize};

use super::deflation::Deflation;
use super::structure::{Block, BlockStructure, CMatrix, MuError};
use super::MuOptions;
use crate::minimax::{dot, LbfgsHistory};
use crate::rank::LowRank;

/// The scaling family of the upper bound. Every family gives a valid bound;
/// the restricted ones are what a D-K iteration can carry into a K-step as
/// fitted rational functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpperScalings {
    /// A full Hermitian `Dᵢ` per scalar block, `dᵢ I` per full block, and a
    /// full Hermitian `G'ᵢ` on the real blocks: the tightest bound.
    Mixed,
    /// Real positive diagonal D and real diagonal G' on the real blocks: the
    /// scalings of a per-channel mixed-μ D-K step.
    DiagonalMixed,
    /// Real positive diagonal D and a full Hermitian G' on the real blocks:
    /// the scalings of a D,G-K step that fits D per channel and G as a
    /// matrix. A purely imaginary (antisymmetric) G', the form the optimum
    /// takes for a real matrix (at DC, say), has a zero diagonal, so only a
    /// full G' can use it.
    DiagonalDFullG,
    /// Real positive diagonal D (one magnitude per channel; `dᵢ I` on full
    /// blocks), no G: the scalings of a per-channel complex D-K fit.
    Diagonal,
    /// `dᵢ I` per block, no G.
    Scalar,
}

/// The scalings certifying an upper bound (one matrix per block, padded size).
#[derive(Debug, Clone, PartialEq)]
pub struct Scalings {
    /// `Dᵢ` per block (Hermitian positive definite; `dᵢ I` for full blocks).
    pub d: Vec<CMatrix>,
    /// `G'ᵢ = β Gᵢ` per block (Hermitian; zero for non-real blocks).
    pub g: Vec<CMatrix>,
    /// Per block `(log D, G')` restricted to the channels the bound used
    /// (zero on deflated ones): what a warm start at a nearby matrix projects
    /// onto its own kept channels. Empty for scalings built elsewhere.
    kept: Vec<(CMatrix, CMatrix)>,
}

impl Scalings {
    /// The per-channel magnitudes `|Dᵢ[j,j]|` of each block (one value for a
    /// full block), normalised so the last block (in RP the performance
    /// block) has 1. For [`UpperScalings::Diagonal`] and
    /// [`UpperScalings::Scalar`] these are the scalings themselves.
    pub fn channel_magnitudes(&self) -> Vec<Vec<f64>> {
        let last = self.d.last().map(|d| d[(0, 0)].norm()).unwrap_or(1.0);
        self.d
            .iter()
            .map(|d| (0..d.nrows()).map(|j| d[(j, j)].norm() / last).collect())
            .collect()
    }

    /// The real diagonal `G'ᵢ[j,j]` of each block (zero on non-real blocks).
    /// `G'` pairs with `A = D M D⁻¹`, which a common factor of `D` leaves
    /// unchanged, so it needs no normalisation; at a level β ≥ the bound,
    /// Young's `G = G'/β` certifies `μ ≤ β` with the same `D`.
    pub fn channel_g(&self) -> Vec<Vec<f64>> {
        self.g
            .iter()
            .map(|g| (0..g.nrows()).map(|j| g[(j, j)].re).collect())
            .collect()
    }
}

/// An upper bound with its certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct UpperBound {
    /// The bound `β ≥ μ(M)`.
    pub value: f64,
    /// The scalings achieving it.
    pub scalings: Scalings,
    /// Objective evaluations (eigendecompositions of `H`) spent.
    pub evaluations: usize,
}

/// How one block's Hermitian parameter matrix is packed into the real vector.
/// Public for the integration tests' packing round trip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pack {
    /// `x I` (1 real).
    Scalar,
    /// Real diagonal (k reals).
    Diagonal,
    /// Full Hermitian (k² reals: the diagonal, then `(re, im)·√2` of the
    /// strict upper triangle, an isometry for the Frobenius inner product).
    Hermitian,
}

impl Pack {
    fn len(self, k: usize) -> usize {
        match self {
            Pack::Scalar => 1,
            Pack::Diagonal => k,
            Pack::Hermitian => k * k,
        }
    }

    /// The Hermitian matrix of the parameters `x`.
    pub fn unpack(self, x: &[f64], k: usize) -> Mat<c64> {
        let mut m = Mat::<c64>::zeros(k, k);
        match self {
            Pack::Scalar => (0..k).for_each(|i| m[(i, i)] = c64::new(x[0], 0.0)),
            Pack::Diagonal => (0..k).for_each(|i| m[(i, i)] = c64::new(x[i], 0.0)),
            Pack::Hermitian => {
                (0..k).for_each(|i| m[(i, i)] = c64::new(x[i], 0.0));
                let mut p = k;
                for i in 0..k {
                    for j in i + 1..k {
                        let v = c64::new(x[p], x[p + 1]) * std::f64::consts::FRAC_1_SQRT_2;
                        m[(i, j)] = v;
                        m[(j, i)] = v.conj();
                        p += 2;
                    }
                }
            }
        }
        m
    }

    /// Parameters of a Hermitian matrix (inverse of [`Pack::unpack`] on the
    /// family; off-family parts are projected away).
    pub fn pack(self, m: MatRef<'_, c64>, out: &mut [f64]) {
        let k = m.nrows();
        match self {
            Pack::Scalar => out[0] = (0..k).map(|i| m[(i, i)].re).sum::<f64>() / k as f64,
            Pack::Diagonal => (0..k).for_each(|i| out[i] = m[(i, i)].re),
            Pack::Hermitian => {
                (0..k).for_each(|i| out[i] = m[(i, i)].re);
                let mut p = k;
                for i in 0..k {
                    for j in i + 1..k {
                        let v = (m[(i, j)] + m[(j, i)].conj()) * std::f64::consts::FRAC_1_SQRT_2;
                        out[p] = v.re;
                        out[p + 1] = v.im;
                        p += 2;
                    }
                }
            }
        }
    }

    /// The gradient in the parameters of a function with matrix gradient
    /// `grad` (`df = Re⟨grad, dS⟩`).
    fn pack_gradient(self, grad: MatRef<'_, c64>, out: &mut [f64]) {
        let k = grad.nrows();
        match self {
            Pack::Scalar => out[0] = (0..k).map(|i| grad[(i, i)].re).sum(),
            Pack::Diagonal => (0..k).for_each(|i| out[i] = grad[(i, i)].re),
            Pack::Hermitian => {
                (0..k).for_each(|i| out[i] = grad[(i, i)].re);
                let mut p = k;
                for i in 0..k {
                    for j in i + 1..k {
                        let (a, b) = (grad[(i, j)], grad[(j, i)]);
                        out[p] = (a.re + b.re) * std::f64::consts::FRAC_1_SQRT_2;
                        out[p + 1] = (a.im - b.im) * std::f64::consts::FRAC_1_SQRT_2;
                        p += 2;
                    }
                }
            }
        }
    }
}

/// Where one block's rows/columns and parameters sit.
#[derive(Debug, Clone)]
struct BlockLayout {
    off: usize,
    k: usize,
    d_pack: Pack,
    d_at: usize,
    g: Option<(Pack, usize)>,
}

/// The optimisation problem at one matrix. Public so that the integration
/// tests can check the gradient of [`Problem::evaluate`] against finite
/// differences.
pub struct Problem {
    m: Mat<c64>,
    /// `M = L R` at its numerical rank, when the search evaluates on it
    /// ([`Problem::factor_rank`]).
    rank: Option<LowRank>,
    blocks: Vec<BlockLayout>,
    /// The number of real parameters `x`.
    pub nparams: usize,
    /// The scale of G' (units of β): G' = g_scale · unpack(x_G).
    pub g_scale: f64,
}

/// The eigen-decomposition `S = U diag(σ) U*` of a Hermitian parameter
/// matrix, for spectral functions `f(S) = U f(σ) U*` and their derivatives.
struct Spectral {
    /// The eigenvectors of a full Hermitian `S`; `None` for a diagonal `S`
    /// (`U = I`), whose spectral functions act entrywise on the diagonal.
    u: Option<Mat<c64>>,
    sigma: Vec<f64>,
}

impl Spectral {
    fn new(s: &Mat<c64>, pack: Pack) -> Result<Spectral, MuError> {
        let k = s.nrows();
        if pack == Pack::Hermitian && k > 1 {
            let e = s
                .self_adjoint_eigen(Side::Lower)
                .map_err(|_| MuError::NoConvergence {
                    context: "Hermitian eigen of a scaling",
                })?;
            Ok(Spectral {
                u: Some(e.U().to_owned()),
                sigma: (0..k).map(|i| e.S()[i].re).collect(),
            })
        } else {
            Ok(Spectral {
                u: None,
                sigma: (0..k).map(|i| s[(i, i)].re).collect(),
            })
        }
    }

    /// `f(S)` as a factor to multiply by: its diagonal `f(σ)` when `S` is
    /// diagonal, else the dense `U f(σ) U*`.
    fn factor(&self, f: impl Fn(f64) -> f64) -> Factor {
        match self.u {
            None => Factor::Diagonal(self.sigma.iter().map(|&v| f(v)).collect()),
            Some(_) => Factor::Dense(self.apply(f)),
        }
    }

    /// `U f(σ) U*`.
    fn apply(&self, f: impl Fn(f64) -> f64) -> Mat<c64> {
        let k = self.sigma.len();
        let Some(u) = &self.u else {
            return Mat::<c64>::from_fn(k, k, |i, j| match i == j {
                true => c64::new(f(self.sigma[i]), 0.0),
                false => c64::new(0.0, 0.0),
            });
        };
        let mut uf = u.clone();
        for (j, &sg) in self.sigma.iter().enumerate() {
            let v = f(sg);
            for i in 0..k {
                uf[(i, j)] *= v;
            }
        }
        &uf * u.adjoint()
    }

    /// The gradient in `S` of a function whose gradient in `f(S)` is `grad`:
    /// `U (Φ ∘ (U* grad U)) U*` with the divided differences
    /// `Φ_pq = (f(σ_p) − f(σ_q))/(σ_p − σ_q)` (`f'` on the diagonal) — the
    /// Daleckii–Krein formula (`Φ ∘ grad` when `U = I`).
    fn chain(&self, grad: &Mat<c64>, f: impl Fn(f64) -> f64, df: impl Fn(f64) -> f64) -> Mat<c64> {
        let k = self.sigma.len();
        let mut inner = match &self.u {
            Some(u) => u.adjoint() * grad * u,
            None => grad.clone(),
        };
        // f once per eigenvalue, not once per pair: the same values, so the
        // same divided differences, at k instead of 2k² transcendental calls.
        let fs: Vec<f64> = self.sigma.iter().map(|&v| f(v)).collect();
        for p in 0..k {
            for q in 0..k {
                let (sp, sq) = (self.sigma[p], self.sigma[q]);
                let phi = if (sp - sq).abs() < 1e-8 * (1.0 + sp.abs() + sq.abs()) {
                    df(0.5 * (sp + sq))
                } else {
                    (fs[p] - fs[q]) / (sp - sq)
                };
                inner[(p, q)] *= phi;
            }
        }
        match &self.u {
            Some(u) => u * &inner * u.adjoint(),
            None => inner,
        }
    }
}

/// One block's `D = exp(S)` or `D⁻¹`: a diagonal one scales rows or columns
/// (entry for entry what the product with the diagonal matrix computes,
/// without its zero terms), a dense one multiplies.
enum Factor {
    Diagonal(Vec<f64>),
    Dense(Mat<c64>),
}

impl Factor {
    /// `F X`.
    fn left(&self, x: MatRef<'_, c64>) -> Mat<c64> {
        match self {
            Factor::Diagonal(d) => {
                Mat::<c64>::from_fn(x.nrows(), x.ncols(), |i, j| x[(i, j)] * d[i])
            }
            Factor::Dense(f) => f * x,
        }
    }

    /// `X F`.
    fn right(&self, x: MatRef<'_, c64>) -> Mat<c64> {
        match self {
            Factor::Diagonal(d) => {
                Mat::<c64>::from_fn(x.nrows(), x.ncols(), |i, j| x[(i, j)] * d[j])
            }
            Factor::Dense(f) => x * f,
        }
    }
}

/// One evaluation: exact `λ_max`, smoothed value, optional gradient. Public
/// as the result of [`Problem::evaluate`].
pub struct Eval {
    lmax: f64,
    /// The soft maximum of the eigenvalues of `H`.
    pub soft: f64,
    /// Its gradient in the parameters (empty unless asked for).
    pub grad: Vec<f64>,
}

impl Problem {
    /// The problem on the padded square matrix `mp` of structure `s`.
    pub fn new(s: &BlockStructure, mp: &CMatrix, family: UpperScalings) -> Problem {
        let n = mp.nrows();
        Self::with_matrix(s, Mat::<c64>::from_fn(n, n, |i, j| mp[(i, j)]), family)
    }

    /// The full-D, G problem on a rotated padded matrix (deflation lifting).
    fn new_rotated(s: &BlockStructure, rotated: &Mat<c64>) -> Problem {
        Self::with_matrix(s, rotated.clone(), UpperScalings::Mixed)
    }

    fn with_matrix(s: &BlockStructure, m: Mat<c64>, family: UpperScalings) -> Problem {
        let mut blocks = Vec::with_capacity(s.blocks().len());
        let mut at = 0;
        for (b, off) in s.blocks().iter().zip(s.padded_offsets()) {
            let k = b.padded();
            let d_pack = match (b, family) {
                (Block::Full { .. }, _) | (_, UpperScalings::Scalar) => Pack::Scalar,
                (_, UpperScalings::Mixed) => Pack::Hermitian,
                _ => Pack::Diagonal,
            };
            let d_at = at;
            at += d_pack.len(k);
            let g = match (b.is_real(), family) {
                (true, UpperScalings::Mixed | UpperScalings::DiagonalDFullG) => {
                    Some(Pack::Hermitian)
                }
                (true, UpperScalings::DiagonalMixed) => Some(Pack::Diagonal),
                _ => None,
            }
            .map(|p| {
                let g_at = at;
                at += p.len(k);
                (p, g_at)
            });
            blocks.push(BlockLayout {
                off,
                k,
                d_pack,
                d_at,
                g,
            });
        }
        Problem {
            m,
            rank: None,
            blocks,
            nparams: at,
            g_scale: 1.0,
        }
    }

    /// `G' = g_scale·sinh(T)` of a block at parameters `x`.
    fn g_of(&self, x: &[f64], bl: &BlockLayout) -> Result<Mat<c64>, MuError> {
        let (gp, g_at) = bl.g.expect("a block with G");
        let gs = self.g_scale;
        Ok(Spectral::new(&gp.unpack(&x[g_at..], bl.k), gp)?.apply(|v| gs * v.sinh()))
    }

    /// Packs an absolute `G'` of a block: `T = asinh(G'/g_scale)`.
    fn pack_g(&self, g: &Mat<c64>, bl: &BlockLayout, x: &mut [f64]) -> Result<(), MuError> {
        let (gp, g_at) = bl.g.expect("a block with G");
        let mut h = g.clone();
        h *= faer::Scale(c64::new(1.0 / self.g_scale, 0.0));
        // Hermitian part, then the family's projection before the function
        let mut t = vec![0.0; gp.len(bl.k)];
        gp.pack(h.as_ref(), &mut t);
        let hp = gp.unpack(&t, bl.k);
        let tm = Spectral::new(&hp, gp)?.apply(f64::asinh);
        gp.pack(tm.as_ref(), &mut x[g_at..]);
        Ok(())
    }

    /// Changes the unit of G' to `scale`, keeping the scalings `x` stands for.
    fn rescale_g(&mut self, x: &mut [f64], scale: f64) -> Result<(), MuError> {
        let gs: Vec<Option<Mat<c64>>> = self
            .blocks
            .iter()
            .map(|bl| bl.g.map(|_| self.g_of(x, bl)).transpose())
            .collect::<Result<_, _>>()?;
        self.g_scale = scale;
        for (bl, g) in self.blocks.iter().zip(gs) {
            if let Some(g) = g {
                self.pack_g(&g, bl, x)?;
            }
        }
        Ok(())
    }

    /// Parameters of warm-start scalings of a nearby problem, projected onto
    /// this problem's channels: `S̃ = Q* S Q`, `G̃ = Q* G' Q` with `Q` the kept
    /// basis of each block (`bases`, identity when `None`) and `(S, G')` the
    /// warm start's kept data, or `S = ½ log(D*D)` and G' rotated by D's
    /// unitary polar factor for scalings without it.
    fn warm_params(&self, w: &Scalings, bases: Option<&[&Mat<c64>]>) -> Result<Vec<f64>, MuError> {
        let mut x = vec![0.0; self.nparams];
        for (bi, bl) in self.blocks.iter().enumerate() {
            let (d, g) = (&w.d[bi], &w.g[bi]);
            let k0 = d.nrows();
            let (s_orig, g_orig) = if w.kept.len() == w.d.len() {
                let (sk, gk) = &w.kept[bi];
                (
                    Mat::<c64>::from_fn(k0, k0, |i, j| sk[(i, j)]),
                    Mat::<c64>::from_fn(k0, k0, |i, j| gk[(i, j)]),
                )
            } else {
                let df = Mat::<c64>::from_fn(k0, k0, |i, j| d[(i, j)]);
                let xx = df.adjoint() * &df;
                let e = xx
                    .self_adjoint_eigen(Side::Lower)
                    .map_err(|_| MuError::NoConvergence {
                        context: "warm-start scaling",
                    })?;
                let mut log = e.U().to_owned();
                let mut isqrt = e.U().to_owned();
                for j in 0..k0 {
                    let l = e.S()[j].re.max(1e-300);
                    for i in 0..k0 {
                        log[(i, j)] *= 0.5 * l.ln();
                        isqrt[(i, j)] *= 1.0 / l.sqrt();
                    }
                }
                // D = U P with P = (D*D)^{1/2}: G' in P's frame is U* G' U.
                let u = &df * (&isqrt * e.U().adjoint());
                let gf = Mat::<c64>::from_fn(k0, k0, |i, j| g[(i, j)]);
                (&log * e.U().adjoint(), u.adjoint() * &gf * &u)
            };
            let (s, gm) = match bases {
                Some(q) => {
                    let q = q[bi];
                    (q.adjoint() * &s_orig * q, q.adjoint() * &g_orig * q)
                }
                None => (s_orig, g_orig),
            };
            bl.d_pack.pack(s.as_ref(), &mut x[bl.d_at..]);
            if bl.g.is_some() {
                self.pack_g(&gm, bl, &mut x)?;
            }
        }
        Ok(x)
    }

    /// The problem on the padded `mp` and its start: the warm scalings'
    /// parameters, or zero (D = I, G = 0).
    fn started(
        s: &BlockStructure,
        mp: &CMatrix,
        family: UpperScalings,
        warm: Option<&Scalings>,
    ) -> Result<(Problem, Vec<f64>), MuError> {
        let prob = Problem::new(s, mp, family);
        let x0 = match warm {
            Some(w) => prob.warm_params(w, None)?,
            None => vec![0.0; prob.nparams],
        };
        Ok((prob, x0))
    }

    /// Sets the G' parameters of `x` to zero (a warm start keeps only D; see
    /// the module doc).
    fn clear_g(&self, x: &mut [f64]) {
        for bl in &self.blocks {
            if let Some((gp, g_at)) = bl.g {
                x[g_at..g_at + gp.len(bl.k)].fill(0.0);
            }
        }
    }

    /// The certified bound at parameters `x` (the exact `λ_max`, never the
    /// smoothed value) with its scalings, after `evaluations` evaluations.
    fn bound_at(&self, x: &[f64], evaluations: usize) -> Result<UpperBound, MuError> {
        let (lmax, scalings) = (
            self.evaluate_exact(x, 1.0, false)?.lmax,
            self.scalings_of(x)?,
        );
        Ok(UpperBound {
            value: lmax.max(0.0).sqrt(),
            scalings,
            evaluations: evaluations + 1,
        })
    }

    /// The scalings at parameters `x` (in this problem's coordinates).
    fn scalings_of(&self, x: &[f64]) -> Result<Scalings, MuError> {
        let to_c = |m: &Mat<c64>| CMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
        let mut d = Vec::with_capacity(self.blocks.len());
        let mut g = Vec::with_capacity(self.blocks.len());
        let mut kept = Vec::with_capacity(self.blocks.len());
        for bl in &self.blocks {
            let s = bl.d_pack.unpack(&x[bl.d_at..], bl.k);
            d.push(to_c(&Spectral::new(&s, bl.d_pack)?.apply(f64::exp)));
            let gm = match bl.g {
                Some(_) => to_c(&self.g_of(x, bl)?),
                None => CMatrix::zeros(bl.k, bl.k),
            };
            kept.push((to_c(&s), gm.clone()));
            g.push(gm);
        }
        Ok(Scalings { d, g, kept })
    }

    /// The scalings at the parameters `x`: per block `D = exp(S)`, `D⁻¹`
    /// and, on the real blocks, `G' = g_scale·sinh(T)` (sinh lets the G of a
    /// real block grow large, as the optimum often wants, in few steps).
    fn scalings_at(&self, x: &[f64]) -> Result<BlockScalings, MuError> {
        let nb = self.blocks.len();
        let mut sc = BlockScalings {
            d_spectra: Vec::with_capacity(nb),
            d: Vec::with_capacity(nb),
            d_inv: Vec::with_capacity(nb),
            g_spectra: Vec::with_capacity(nb),
            g: Vec::with_capacity(nb),
        };
        for bl in &self.blocks {
            let sp = Spectral::new(&bl.d_pack.unpack(&x[bl.d_at..], bl.k), bl.d_pack)?;
            sc.d.push(sp.factor(f64::exp));
            sc.d_inv.push(sp.factor(|v| (-v).exp()));
            sc.d_spectra.push(sp);
            match bl.g {
                Some((gp, g_at)) => {
                    let gsp = Spectral::new(&gp.unpack(&x[g_at..], bl.k), gp)?;
                    let gs_ = self.g_scale;
                    sc.g.push(Some(gsp.apply(|v| gs_ * v.sinh())));
                    sc.g_spectra.push(Some(gsp));
                }
                None => {
                    sc.g.push(None);
                    sc.g_spectra.push(None);
                }
            }
        }
        Ok(sc)
    }

    /// `A = D M D⁻¹`, block row then block column (a diagonal D scales them).
    fn scaled_matrix(&self, sc: &BlockScalings) -> Mat<c64> {
        let n = self.m.nrows();
        let mut dm = Mat::<c64>::zeros(n, n);
        for (bl, d) in self.blocks.iter().zip(&sc.d) {
            let rows = d.left(self.m.as_ref().subrows(bl.off, bl.k));
            dm.as_mut().subrows_mut(bl.off, bl.k).copy_from(&rows);
        }
        let mut a = Mat::<c64>::zeros(n, n);
        for (bl, dinv) in self.blocks.iter().zip(&sc.d_inv) {
            let cols = dinv.right(dm.as_ref().subcols(bl.off, bl.k));
            a.as_mut().subcols_mut(bl.off, bl.k).copy_from(&cols);
        }
        a
    }

    /// `H = A*A + j(G'A − (G'A)*)`, made exactly Hermitian for the eigen-solver.
    fn hermitian_form(&self, a: &Mat<c64>, sc: &BlockScalings) -> Mat<c64> {
        let n = a.nrows();
        let mut h = a.adjoint() * a;
        for (bl, g) in self.blocks.iter().zip(&sc.g) {
            if let Some(g) = g {
                let ga = g * a.as_ref().subrows(bl.off, bl.k); // k × n
                let j = c64::new(0.0, 1.0);
                for r in 0..bl.k {
                    for c in 0..n {
                        let v = ga[(r, c)];
                        h[(bl.off + r, c)] += j * v;
                        h[(c, bl.off + r)] -= j * v.conj();
                    }
                }
            }
        }
        for i in 0..n {
            h[(i, i)] = c64::new(h[(i, i)].re, 0.0);
            for j in i + 1..n {
                let v = (h[(i, j)] + h[(j, i)].conj()) * 0.5;
                h[(i, j)] = v;
                h[(j, i)] = v.conj();
            }
        }
        h
    }

    /// `λ_max(H)` and the soft maximum at temperature `tau` at the parameters
    /// `x`, with the gradient of the soft maximum when `want_grad`: on the
    /// rank factor when one is set ([`Problem::factor_rank`]), else on `M`.
    pub fn evaluate(&self, x: &[f64], tau: f64, want_grad: bool) -> Result<Eval, MuError> {
        match &self.rank {
            Some(rf) => self.evaluate_factored(rf, x, tau, want_grad),
            None => self.evaluate_exact(x, tau, want_grad),
        }
    }

    /// [`Problem::evaluate`] on `M` itself, whatever the rank factor: what
    /// certifies a bound.
    pub fn evaluate_exact(&self, x: &[f64], tau: f64, want_grad: bool) -> Result<Eval, MuError> {
        let n = self.m.nrows();
        let sc = self.scalings_at(x)?;
        let a = self.scaled_matrix(&sc);
        let h = self.hermitian_form(&a, &sc);
        let t = tau.max(1e-300);
        if !want_grad {
            let ev =
                h.self_adjoint_eigenvalues(Side::Lower)
                    .map_err(|_| MuError::NoConvergence {
                        context: "Hermitian eigen",
                    })?;
            let lmax = ev.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let sum: f64 = ev.iter().map(|l| ((l - lmax) / t).exp()).sum();
            return Ok(Eval {
                lmax,
                soft: lmax + t * sum.ln(),
                grad: Vec::new(),
            });
        }
        let eig = h
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| MuError::NoConvergence {
                context: "Hermitian eigen",
            })?;
        let lam: Vec<f64> = (0..n).map(|i| eig.S()[i].re).collect();
        let lmax = lam.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let wts: Vec<f64> = lam.iter().map(|l| ((l - lmax) / t).exp()).collect();
        let sum: f64 = wts.iter().sum();
        let soft = lmax + t * sum.ln();
        // W = V_k diag(ω) V_k* over the eigenvalues that carry weight.
        let active: Vec<usize> = (0..n).filter(|&i| wts[i] / sum > 1e-16).collect();
        let r = active.len();
        let v = eig.U();
        let vk = Mat::<c64>::from_fn(n, r, |i, c| v[(i, active[c])]);
        let vkw = Mat::<c64>::from_fn(n, r, |i, c| vk[(i, c)] * (wts[active[c]] / sum));
        let w = &vkw * vk.adjoint();
        let grad = self.gradient(&a, &w, &sc);
        Ok(Eval { lmax, soft, grad })
    }

    /// Lets the search evaluate on `M = L R` at its numerical rank r
    /// (singular values above `tol · σ̄(M)`, [`crate::rank`]), for scaling
    /// families without G (every D diagonal) and when r is at most two
    /// thirds of the channels. Then `A = D M D⁻¹` has the nonzero singular
    /// values of an r×n matrix, and `H = A*A` has n − r zero eigenvalues,
    /// whose share of the soft maximum is exact and whose share of its
    /// gradient vanishes (below), so an evaluation costs O(n r²) instead of
    /// an n×n eigen-decomposition. The returned bound is evaluated on `M`
    /// itself ([`Problem::evaluate_exact`]).
    pub fn factor_rank(&mut self, tol: f64) {
        let n = self.m.nrows();
        let g_free = self
            .blocks
            .iter()
            .all(|bl| bl.g.is_none() && bl.d_pack != Pack::Hermitian);
        if !g_free || n == 0 {
            return;
        }
        self.rank = LowRank::new(self.m.as_ref(), tol).filter(|lr| 3 * lr.rank() <= 2 * n);
    }

    /// The rank the search evaluates at, when [`Problem::factor_rank`] set a
    /// factor.
    pub fn factored_rank(&self) -> Option<usize> {
        self.rank.as_ref().map(LowRank::rank)
    }

    /// [`Problem::evaluate`] on the rank factor `rf` (diagonal D only).
    /// With `A = P Σ V*` (P, V n×r orthonormal) the nonzero eigenvalues of
    /// `H` are `λ_k = σ_k²` with eigenvectors `v_k`, and with `d_i = e^{s_i}`,
    /// `∂σ_k/∂s_i = σ_k (|p_ik|² − |v_ik|²)`, so the soft maximum's gradient
    /// is `Σ_k 2 ω_k λ_k (|p_ik|² − |v_ik|²)` per channel; the zero
    /// eigenvalues do not move to first order and carry no term.
    fn evaluate_factored(
        &self,
        rf: &LowRank,
        x: &[f64],
        tau: f64,
        want_grad: bool,
    ) -> Result<Eval, MuError> {
        let n = self.m.nrows();
        let r = rf.rank();
        let sc = self.scalings_at(x)?;
        let (mut d, mut d_inv) = (vec![0.0; n], vec![0.0; n]);
        for (bl, (f, fi)) in self.blocks.iter().zip(sc.d.iter().zip(&sc.d_inv)) {
            let (Factor::Diagonal(f), Factor::Diagonal(fi)) = (f, fi) else {
                unreachable!("factor_rank admits diagonal scalings only");
            };
            d[bl.off..bl.off + bl.k].copy_from_slice(f);
            d_inv[bl.off..bl.off + bl.k].copy_from_slice(fi);
        }
        // A = D M D⁻¹ = Q B (crate::rank)
        let (qr, b) = rf.scaled(&d, &d_inv);
        let no_conv = |_| MuError::NoConvergence {
            context: "singular values of the rank factor",
        };
        let t = tau.max(1e-300);
        let soft_of = |lam: &[f64]| {
            let lmax = lam.iter().cloned().fold(0.0, f64::max);
            let sum: f64 = lam.iter().map(|l| ((l - lmax) / t).exp()).sum::<f64>()
                + (n - r) as f64 * (-lmax / t).exp();
            (lmax, sum)
        };
        if !want_grad {
            let sv = b.singular_values().map_err(no_conv)?;
            let lam: Vec<f64> = sv.iter().map(|s| s * s).collect();
            let (lmax, sum) = soft_of(&lam);
            return Ok(Eval {
                lmax,
                soft: lmax + t * sum.ln(),
                grad: Vec::new(),
            });
        }
        let svd = b.thin_svd().map_err(no_conv)?;
        let lam: Vec<f64> = (0..r).map(|k| svd.S()[k].re * svd.S()[k].re).collect();
        let (lmax, sum) = soft_of(&lam);
        let p = qr.compute_thin_Q() * svd.U();
        let v = svd.V();
        let coef: Vec<f64> = lam
            .iter()
            .map(|l| 2.0 * ((l - lmax) / t).exp() / sum * l)
            .collect();
        let mut grad = vec![0.0; self.nparams];
        for (bi, bl) in self.blocks.iter().enumerate() {
            // blockdiag(Z A* − A* Z) of the exact path, diagonal here
            let gamma = Mat::<c64>::from_fn(bl.k, bl.k, |a, c| {
                if a != c {
                    return c64::new(0.0, 0.0);
                }
                let i = bl.off + a;
                let g: f64 = (0..r)
                    .map(|k| coef[k] * (p[(i, k)].norm_sqr() - v[(i, k)].norm_sqr()))
                    .sum();
                c64::new(g, 0.0)
            });
            let grad_d = sc.d_inv[bi].right(gamma.as_ref());
            let grad_s = sc.d_spectra[bi].chain(&grad_d, f64::exp, f64::exp);
            bl.d_pack
                .pack_gradient(grad_s.as_ref(), &mut grad[bl.d_at..]);
        }
        Ok(Eval {
            lmax,
            soft: lmax + t * sum.ln(),
            grad,
        })
    }

    /// The gradient in the parameters of a function of `H` whose gradient in
    /// `H` is `w`, at `A` and the scalings `sc` (the module doc's formulas).
    fn gradient(&self, a: &Mat<c64>, w: &Mat<c64>, sc: &BlockScalings) -> Vec<f64> {
        // Z = 2 (A − jG') W
        let mut b = a.clone();
        for (bl, g) in self.blocks.iter().zip(&sc.g) {
            if let Some(g) = g {
                for i in 0..bl.k {
                    for j in 0..bl.k {
                        b[(bl.off + i, bl.off + j)] -= c64::new(0.0, 1.0) * g[(i, j)];
                    }
                }
            }
        }
        let mut z = &b * w;
        z *= faer::Scale(c64::new(2.0, 0.0));
        let mut grad = vec![0.0; self.nparams];
        for (bi, bl) in self.blocks.iter().enumerate() {
            let (o, k) = (bl.off, bl.k);
            let a_rows = a.as_ref().subrows(o, k);
            let a_cols = a.as_ref().subcols(o, k);
            // blockdiag(Z A* − A* Z), then ∂f/∂D = Γ D⁻¹ (D Hermitian)
            let gamma = z.as_ref().subrows(o, k) * a_rows.adjoint()
                - a_cols.adjoint() * z.as_ref().subcols(o, k);
            let grad_d = sc.d_inv[bi].right(gamma.as_ref());
            let grad_s = sc.d_spectra[bi].chain(&grad_d, f64::exp, f64::exp);
            bl.d_pack
                .pack_gradient(grad_s.as_ref(), &mut grad[bl.d_at..]);
            if let (Some((gp, g_at)), Some(gsp)) = (bl.g, &sc.g_spectra[bi]) {
                // ∂f/∂G' = j (A W − W A*) on the block; G' = g_scale sinh(T)
                let aw = a_rows * w.as_ref().subcols(o, k);
                let wa = w.as_ref().subrows(o, k) * a_rows.adjoint();
                let mut q = aw - wa;
                q *= faer::Scale(c64::new(0.0, self.g_scale));
                let grad_t = gsp.chain(&q, f64::sinh, f64::cosh);
                gp.pack_gradient(grad_t.as_ref(), &mut grad[g_at..]);
            }
        }
        grad
    }
}

/// Every block's scalings at one parameter vector ([`Problem::scalings_at`]).
struct BlockScalings {
    /// `S` of each `D = exp(S)`.
    d_spectra: Vec<Spectral>,
    /// `D` per block.
    d: Vec<Factor>,
    /// `D⁻¹` per block.
    d_inv: Vec<Factor>,
    /// `T` of each `G' = g_scale·sinh(T)` (real blocks).
    g_spectra: Vec<Option<Spectral>>,
    /// `G'` per block (real blocks).
    g: Vec<Option<Mat<c64>>>,
}

/// True when warm-start scalings `w` have one D of the padded size per block
/// of `s` (scalings from another structure are ignored; every [`Scalings`]
/// built here has a G beside each D).
fn fits_structure(w: &Scalings, s: &BlockStructure) -> bool {
    w.d.len() == s.blocks().len()
        && w.d
            .iter()
            .zip(s.blocks())
            .all(|(d, b)| d.nrows() == b.padded())
}

/// Upper bound of μ(M) by D- (and, for real blocks, G-) scaling, optionally
/// warm-started from scalings of a nearby matrix (e.g. the previous frequency).
/// With [`UpperScalings::Mixed`] the channels `M` cannot use are deflated
/// first (`mu::deflation`) and the certificate lifted back.
pub fn mu_upper(
    m: &CMatrix,
    s: &BlockStructure,
    opts: &MuOptions,
    warm: Option<&Scalings>,
) -> Result<UpperBound, MuError> {
    s.check(m)?;
    let mp = s.pad(m);
    let warm = warm.filter(|w| fits_structure(w, s));
    if opts.scalings == UpperScalings::Mixed {
        if let Some(def) = Deflation::new(s, &mp, opts.deflation_tol) {
            return upper_deflated(s, &def, opts, warm);
        }
    }
    let (mut prob, mut x0) = Problem::started(s, &mp, opts.scalings, warm)?;
    prob.clear_g(&mut x0);
    prob.factor_rank(opts.deflation_tol);
    let (x, _, evaluations) = optimize(&mut prob, x0, warm.is_some(), opts)?;
    prob.bound_at(&x, evaluations)
}

/// Upper bound of μ(M) with `D = I` held fixed and a full Hermitian `G'`
/// on the real blocks optimised: for `M` already scaled by a fitted `D`
/// (a D,G-K step's D fit), the G that is consistent with that D. Every
/// `G'` certifies its own bound, so this is a valid (larger or equal) upper
/// bound; `warm` (the previous frequency's result) seeds G'.
pub fn mu_upper_fixed_d(
    m: &CMatrix,
    s: &BlockStructure,
    opts: &MuOptions,
    warm: Option<&Scalings>,
) -> Result<UpperBound, MuError> {
    s.check(m)?;
    let warm = warm.filter(|w| fits_structure(w, s));
    let (mut prob, mut x0) = Problem::started(s, &s.pad(m), UpperScalings::DiagonalDFullG, warm)?;
    for bl in &prob.blocks {
        x0[bl.d_at..bl.d_at + bl.d_pack.len(bl.k)].fill(0.0);
    }
    let (x, _, evaluations) = optimize_masked(&mut prob, x0, warm.is_some(), opts, true)?;
    prob.bound_at(&x, evaluations)
}

/// Runs the temperature stages from `x0`; returns the best parameters, their
/// exact `λ_max` and the evaluations spent. Sets `prob.g_scale` to β at the
/// start (so the G parameters are O(1)) and rescales `x0` accordingly.
fn optimize(
    prob: &mut Problem,
    x0: Vec<f64>,
    warm: bool,
    opts: &MuOptions,
) -> Result<(Vec<f64>, f64, usize), MuError> {
    optimize_masked(prob, x0, warm, opts, false)
}

/// [`optimize`], with `fixed_d` keeping the D parameters at `x0`'s (only G
/// moves; the stages at τ ≥ 0.5, where the objective is linear in G', are
/// skipped).
fn optimize_masked(
    prob: &mut Problem,
    mut x0: Vec<f64>,
    warm: bool,
    opts: &MuOptions,
    fixed_d: bool,
) -> Result<(Vec<f64>, f64, usize), MuError> {
    let l0 = prob.evaluate(&x0, 1.0, false)?.lmax;
    prob.rescale_g(&mut x0, l0.max(1e-300).sqrt())?;
    let mut search = Search::new(prob, opts);
    search.warm = warm;
    search.consider(&x0, l0);
    let has_g = prob.blocks.iter().any(|bl| bl.g.is_some());
    let mut g_mask = vec![true; prob.nparams];
    for bl in &prob.blocks {
        if let Some((gp, g_at)) = bl.g {
            g_mask[g_at..g_at + gp.len(bl.k)].fill(false);
        }
    }
    let temps: &[f64] = if warm {
        &opts.warm_temperatures
    } else {
        &opts.temperatures
    };
    let only_g: Vec<bool> = g_mask.iter().map(|&d| !d).collect();
    if fixed_d && !has_g {
        return Ok((search.best_x, search.best_lmax, search.evaluations + 1));
    }
    let mut x = x0;
    for &trel in temps {
        if search.best_lmax <= 0.0 {
            break;
        }
        if fixed_d && trel >= 0.5 {
            continue;
        }
        // Cold start: D alone at the first temperature (see the module doc).
        let mask = match fixed_d {
            true => Some(&only_g[..]),
            false => (trel >= 0.5 && has_g).then_some(&g_mask[..]),
        };
        search.lbfgs(x, trel, mask)?;
        search.stage += 1;
        // each stage restarts from the best certificate
        x = search.best_x.clone();
    }
    Ok((search.best_x, search.best_lmax, search.evaluations + 1))
}

/// The deflated solve: optimise on the deflated matrix, lift the certificate
/// to the rotated original (trying a few `t`), return it in the original
/// coordinates with the kept-subspace data for the next warm start.
fn upper_deflated(
    s: &BlockStructure,
    def: &Deflation,
    opts: &MuOptions,
    warm: Option<&Scalings>,
) -> Result<UpperBound, MuError> {
    let nb = s.blocks().len();
    // Kept bases (k × r) in the original block coordinates.
    let bases: Vec<Mat<c64>> = def
        .rotations
        .iter()
        .map(|r| r.left.as_ref().subcols(0, r.kept).to_owned())
        .collect();
    let Some(rs) = &def.structure else {
        // M is numerically zero on every channel: μ = 0, certified by D = I
        // on the rotated matrix up to the (≤ tol) remainder, evaluated below.
        let mut full = Problem::new_rotated(s, &def.rotated);
        let x = vec![0.0; full.nparams];
        let l = full.evaluate(&x, 1.0, false)?.lmax;
        full.g_scale = 1.0;
        return Ok(UpperBound {
            value: l.max(0.0).sqrt(),
            scalings: full.scalings_of(&x)?,
            evaluations: 1,
        });
    };
    let mut prob = Problem::new(rs, &def.matrix, UpperScalings::Mixed);
    let mut x0 = match warm {
        Some(w) => reduced_warm_start(&prob, def, &bases, w)?,
        None => vec![0.0; prob.nparams],
    };
    prob.clear_g(&mut x0);
    let (x, _, evaluations) = optimize(&mut prob, x0, warm.is_some(), opts)?;
    let mut full = Problem::new_rotated(s, &def.rotated);
    full.g_scale = prob.g_scale;
    let reduced: Vec<Option<usize>> = (0..nb)
        .map(|i| def.origin.iter().position(|&o| o == i))
        .collect();
    let mut best: Option<(f64, Vec<f64>)> = None;
    for t in [1e3, 1e5, 1e7] {
        let xf = lifted_params(&full, &prob, def, &reduced, &x, t);
        let l = full.evaluate(&xf, 1.0, false)?.lmax;
        if best.as_ref().is_none_or(|(b, _)| l < *b) {
            best = Some((l, xf));
        }
    }
    let (lmax, xf) = best.expect("three candidates");
    Ok(UpperBound {
        value: lmax.max(0.0).sqrt(),
        scalings: original_scalings(&full, &prob, def, &bases, &reduced, &x, &xf)?,
        evaluations: evaluations + 3,
    })
}

/// The deflated problem's start from the scalings `w` of the original
/// structure: the kept blocks' scalings, seen in their kept bases `bases`.
fn reduced_warm_start(
    prob: &Problem,
    def: &Deflation,
    bases: &[Mat<c64>],
    w: &Scalings,
) -> Result<Vec<f64>, MuError> {
    let nb = bases.len();
    let reduced_bases: Vec<&Mat<c64>> = def.origin.iter().map(|&i| &bases[i]).collect();
    let sub = Scalings {
        d: def.origin.iter().map(|&i| w.d[i].clone()).collect(),
        g: def.origin.iter().map(|&i| w.g[i].clone()).collect(),
        kept: if w.kept.len() == nb {
            def.origin.iter().map(|&i| w.kept[i].clone()).collect()
        } else {
            Vec::new()
        },
    };
    prob.warm_params(&sub, Some(&reduced_bases))
}

/// The deflated solution `x` of `prob` lifted to the rotated full problem
/// `full`: per original block the rotated-coordinate `S' = diag(S̃, ln t, −ln t)`
/// (the dropped rows scaled up by `t`, the dropped columns down), `G' =
/// diag(G̃, 0)`; `reduced[i]` is block i's index in `prob`, if kept.
fn lifted_params(
    full: &Problem,
    prob: &Problem,
    def: &Deflation,
    reduced: &[Option<usize>],
    x: &[f64],
    t: f64,
) -> Vec<f64> {
    let mut xf = vec![0.0; full.nparams];
    for (i, bl) in full.blocks.iter().enumerate() {
        let rot = &def.rotations[i];
        let mut sm = Mat::<c64>::zeros(bl.k, bl.k);
        let mut gm = Mat::<c64>::zeros(bl.k, bl.k);
        if let Some(a) = reduced[i] {
            let rb = &prob.blocks[a];
            let st = rb.d_pack.unpack(&x[rb.d_at..], rb.k);
            sm.as_mut().submatrix_mut(0, 0, rb.k, rb.k).copy_from(&st);
            if let Some((gp, g_at)) = rb.g {
                let gt = gp.unpack(&x[g_at..], rb.k);
                gm.as_mut().submatrix_mut(0, 0, rb.k, rb.k).copy_from(&gt);
            }
        }
        if bl.d_pack == Pack::Scalar {
            // d I on the whole (full) block: its dropped rows and
            // columns are zero, so they need no scaling of their own
            let d = if rot.kept > 0 {
                sm[(0, 0)]
            } else {
                c64::new(0.0, 0.0)
            };
            (0..bl.k).for_each(|j| sm[(j, j)] = d);
        } else {
            let (r, nr) = (rot.kept, rot.dropped_rows);
            for j in r..bl.k {
                let v = if j < r + nr { t.ln() } else { -t.ln() };
                sm[(j, j)] = c64::new(v, 0.0);
            }
        }
        bl.d_pack.pack(sm.as_ref(), &mut xf[bl.d_at..]);
        if let Some((gp, g_at)) = bl.g {
            gp.pack(gm.as_ref(), &mut xf[g_at..]);
        }
    }
    xf
}

/// The lifted certificate `xf` of `full` back in the original coordinates
/// (`D = L D' L*`, `G = L G' L*`), with each block's kept-subspace log D and
/// G (from the deflated solution `x` of `prob`) for warm starts.
fn original_scalings(
    full: &Problem,
    prob: &Problem,
    def: &Deflation,
    bases: &[Mat<c64>],
    reduced: &[Option<usize>],
    x: &[f64],
    xf: &[f64],
) -> Result<Scalings, MuError> {
    let to_c = |m: MatRef<'_, c64>| CMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    let nb = full.blocks.len();
    let rotated = full.scalings_of(xf)?;
    let mut d = Vec::with_capacity(nb);
    let mut g = Vec::with_capacity(nb);
    let mut kept = Vec::with_capacity(nb);
    for (i, bl) in full.blocks.iter().enumerate() {
        let l = &def.rotations[i].left;
        let back = |m: &CMatrix| {
            let mf = Mat::<c64>::from_fn(bl.k, bl.k, |a, b| m[(a, b)]);
            to_c((l * &mf * l.adjoint()).as_ref())
        };
        d.push(if bl.d_pack == Pack::Scalar {
            rotated.d[i].clone()
        } else {
            back(&rotated.d[i])
        });
        g.push(back(&rotated.g[i]));
        let q = &bases[i];
        let (sk, gk) = match reduced[i] {
            Some(a) => {
                let rb = &prob.blocks[a];
                let st = rb.d_pack.unpack(&x[rb.d_at..], rb.k);
                let gt = match rb.g {
                    Some(_) => prob.g_of(x, rb)?,
                    None => Mat::<c64>::zeros(rb.k, rb.k),
                };
                if bl.d_pack == Pack::Scalar {
                    (
                        to_c((Mat::<c64>::identity(bl.k, bl.k) * faer::Scale(st[(0, 0)])).as_ref()),
                        CMatrix::zeros(bl.k, bl.k),
                    )
                } else {
                    (
                        to_c((q * &st * q.adjoint()).as_ref()),
                        to_c((q * &gt * q.adjoint()).as_ref()),
                    )
                }
            }
            None => (CMatrix::zeros(bl.k, bl.k), CMatrix::zeros(bl.k, bl.k)),
        };
        kept.push((sk, gk));
    }
    Ok(Scalings { d, g, kept })
}

/// The L-BFGS search state shared by the temperature stages.
struct Search<'a> {
    prob: &'a Problem,
    opts: &'a MuOptions,
    best_lmax: f64,
    best_x: Vec<f64>,
    evaluations: usize,
    warm: bool,
    /// Index of the current temperature stage.
    stage: usize,
}

impl<'a> Search<'a> {
    fn new(prob: &'a Problem, opts: &'a MuOptions) -> Self {
        Search {
            prob,
            opts,
            best_lmax: f64::INFINITY,
            best_x: Vec::new(),
            evaluations: 0,
            warm: false,
            stage: 0,
        }
    }

    fn consider(&mut self, x: &[f64], lmax: f64) {
        if lmax < self.best_lmax {
            self.best_lmax = lmax;
            self.best_x = x.to_vec();
        }
    }

    fn eval(&mut self, x: &[f64], tau: f64, mask: Option<&[bool]>) -> Result<Eval, MuError> {
        self.evaluations += 1;
        let mut e = self.prob.evaluate(x, tau, true)?;
        self.consider(x, e.lmax);
        if let Some(mask) = mask {
            for (g, &keep) in e.grad.iter_mut().zip(mask) {
                if !keep {
                    *g = 0.0;
                }
            }
        }
        Ok(e)
    }

    /// Minimises the soft maximum at temperature `trel·λ_max` from `x`.
    fn lbfgs(
        &mut self,
        x: Vec<f64>,
        trel: f64,
        mask: Option<&[bool]>,
    ) -> Result<Vec<f64>, MuError> {
        let scale = self.best_lmax.abs().max(1e-300);
        let tau = trel * scale;
        let mut x = x;
        let mut e = self.eval(&x, tau, mask)?;
        let (mut f, mut g) = (
            e.soft / scale,
            e.grad.iter().map(|v| v / scale).collect::<Vec<_>>(),
        );
        let mem = self.opts.lbfgs_memory.max(1);
        let mut hist = LbfgsHistory::new(mem);
        let mut small = 0;
        let iters = if self.warm {
            let w = &self.opts.warm_iters;
            w.get(self.stage).or(w.last()).copied().unwrap_or(0)
        } else {
            self.opts.cold_iters
        };
        for _ in 0..iters {
            if self.best_lmax <= 0.0 {
                break;
            }
            let mut d = hist.direction(&g, || {
                // first step: a move of ~trel·(1/|g|) in the parameters
                let gn = dot(&g, &g).sqrt().max(1e-300);
                (0.5 / gn).min(1.0 / gn.max(1.0))
            });
            let mut slope = dot(&g, &d);
            if slope >= 0.0 {
                hist.clear();
                let gn = dot(&g, &g).sqrt().max(1e-300);
                d = g.iter().map(|v| -v / gn * 0.1).collect();
                slope = dot(&g, &d);
            }
            if slope.abs() < 1e-15 {
                break;
            }
            let mut t = 1.0;
            let mut accepted = None;
            for _ in 0..30 {
                let xt: Vec<f64> = x.iter().zip(&d).map(|(xi, di)| xi + t * di).collect();
                match self.eval(&xt, tau, mask) {
                    Ok(et) if (et.soft / scale) <= f + 1e-4 * t * slope => {
                        accepted = Some((xt, et));
                        break;
                    }
                    Ok(et) => {
                        // quadratic interpolation of the step, safeguarded
                        let ft = et.soft / scale;
                        let tq = -slope * t * t / (2.0 * (ft - f - slope * t));
                        t = if tq.is_finite() {
                            tq.clamp(0.1 * t, 0.5 * t)
                        } else {
                            0.5 * t
                        };
                    }
                    Err(_) => t *= 0.25,
                }
            }
            let Some((xt, et)) = accepted else {
                break;
            };
            let gt: Vec<f64> = et.grad.iter().map(|v| v / scale).collect();
            let ft = et.soft / scale;
            let s: Vec<f64> = xt.iter().zip(&x).map(|(a, b)| a - b).collect();
            let y: Vec<f64> = gt.iter().zip(&g).map(|(a, b)| a - b).collect();
            let sy = dot(&s, &y);
            if sy > 1e-12 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt() {
                hist.push(s, y, sy);
            }
            let decrease = f - ft;
            x = xt;
            e = et;
            f = ft;
            g = gt;
            if decrease <= (self.opts.upper_rel_tol * trel).max(1e-9) * f.abs().max(trel) {
                small += 1;
                if small >= 2 {
                    break;
                }
            } else {
                small = 0;
            }
        }
        let _ = e;
        Ok(x)
    }
}
