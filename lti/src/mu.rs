//! Structured singular value μ: upper and lower bounds for a constant complex
//! matrix and over a frequency grid of a state-space system.
//!
//! For `M ∈ C^{p×q}` and a block structure **Δ** (block-diagonal `Δ ∈ C^{q×p}`
//! made of repeated real scalars `δᵢ I`, repeated complex scalars `δᵢ I` and
//! full complex blocks `Δᵢ`), the loop `w = Δ z`, `z = M w` is singular when
//! `det(I − M Δ) = 0`, and
//!
//! ```text
//! μ(M) = 1 / min{ σ̄(Δ) : Δ ∈ **Δ**, det(I − M Δ) = 0 }   (0 if no such Δ)
//! ```
//!
//! Internally every full block is padded with zero rows/columns of `M` to a
//! square block (which changes neither μ nor the bounds), so `M` becomes square
//! and the scalings act from both sides with the same matrices.
//!
//! **Upper bound** (Fan–Tits–Doyle mixed bound). For any `D` commuting with the
//! structure (an invertible `Dᵢ` per scalar block, `dᵢ I` per full block) and
//! any Hermitian `G` supported on the real blocks, `μ(M) ≤ β` if
//! `σ̄((A/β − jG)(I + G²)^{-1/2}) ≤ 1` with `A = D M D⁻¹`. Expanding the square,
//! this is `A*A + j(G'A − A*G') ≤ β² I` with `G' = βG`, so
//!
//! ```text
//! μ(M) ≤ sqrt(max(0, λ_max(H))),   H(D, G') = A*A + j(G'A − A*G').
//! ```
//!
//! We minimise a soft maximum `τ log Σ exp(λᵢ(H)/τ)` of the eigenvalues of `H`
//! over `(D, G')` by steepest descent with Armijo backtracking, with
//! multiplicative updates `Dᵢ ← exp(t Eᵢ) Dᵢ`. A large `τ` makes the objective
//! `tr H / n`, i.e. the Frobenius norm of `D M D⁻¹` (Osborne balancing, the
//! start); `τ` then decreases towards the exact `λ_max`. Derivatives come from
//! eigenvector perturbation: with `Hx = λx`, `y = Ax`, `r = y − jG'x`,
//! `dλ = 2 Re tr(E (y r* − x r*A))` for `E = dD D⁻¹`, and
//! `dλ = Re tr(dG' · j(y x* − x y*))`. Every evaluated point is a certificate,
//! so the best exact value seen is returned. For purely complex structures
//! `G' = 0` and the bound is the classical `inf_D σ̄(D M D⁻¹)`, which equals μ for
//! at most three full complex blocks.
//!
//! **Lower bound**. Any `Q` in the structure with `σ̄(Qᵢ) ≤ 1` and a real
//! positive eigenvalue `λ` of `M Q` gives `Δ = Q/λ` with `det(I − MΔ) = 0`, so
//! `μ ≥ λ`. Candidates come from the Packard–Fan–Doyle power iteration
//! (alternating right/left eigenvector updates of `MQ` with the optimal
//! alignment `Qᵢ = zᵢaᵢ*/(|zᵢ||aᵢ|)` for full blocks and a unit phase for
//! scalar blocks). For complex structures the eigenvalue of largest modulus is
//! rotated onto the positive real axis by a common phase. With real blocks the
//! real scalars are projected to `±1` and the common phase of the complex
//! blocks is swept (with bisection) until an eigenvalue crosses the positive
//! real axis. (This is a verified local search, simpler than Young–Doyle's
//! mixed power iteration.) Every reported lower bound carries its `Δ`, and
//! `σ_min(I − MΔ)` is checked.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::statespace::StateSpace;

/// Complex matrix type used throughout this module.
pub type CMatrix = DMatrix<Complex64>;

const J: Complex64 = Complex64 { re: 0.0, im: 1.0 };

/// One uncertainty block of the structure **Δ**.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Block {
    /// `δ I_size` with real `δ` (parametric uncertainty).
    RepeatedReal {
        /// Repetition count.
        size: usize,
    },
    /// `δ I_size` with complex `δ`.
    RepeatedComplex {
        /// Repetition count.
        size: usize,
    },
    /// A full complex block `Δᵢ ∈ C^{w_dim × z_dim}` (unmodelled dynamics,
    /// performance). It reads `z_dim` rows of `M` and feeds `w_dim` columns.
    Full {
        /// Number of outputs of `M` entering the block.
        z_dim: usize,
        /// Number of inputs of `M` driven by the block.
        w_dim: usize,
    },
}

impl Block {
    /// Rows of `M` this block reads.
    pub fn z_dim(&self) -> usize {
        match *self {
            Block::RepeatedReal { size } | Block::RepeatedComplex { size } => size,
            Block::Full { z_dim, .. } => z_dim,
        }
    }
    /// Columns of `M` this block drives.
    pub fn w_dim(&self) -> usize {
        match *self {
            Block::RepeatedReal { size } | Block::RepeatedComplex { size } => size,
            Block::Full { w_dim, .. } => w_dim,
        }
    }
    /// Square size after padding.
    fn padded(&self) -> usize {
        self.z_dim().max(self.w_dim())
    }
    fn is_real(&self) -> bool {
        matches!(self, Block::RepeatedReal { .. })
    }
    fn is_full(&self) -> bool {
        matches!(self, Block::Full { .. })
    }
}

/// Errors of the μ computations.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MuError {
    /// The structure has no blocks or a block of size zero.
    #[error("mu: block structure: {reason}")]
    BadStructure {
        /// What is wrong.
        reason: String,
    },
    /// `M` does not have the shape the structure requires.
    #[error("mu: matrix is {rows}x{cols}, block structure needs {z_dim}x{w_dim}")]
    DimensionMismatch {
        /// Rows of `M`.
        rows: usize,
        /// Columns of `M`.
        cols: usize,
        /// Sum of the blocks' z dimensions.
        z_dim: usize,
        /// Sum of the blocks' w dimensions.
        w_dim: usize,
    },
    /// `M` contains NaN or infinite entries.
    #[error("mu: matrix has a non-finite entry at ({row}, {col})")]
    NotFinite {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// An eigenvalue computation did not converge.
    #[error("mu: eigenvalue iteration did not converge ({context})")]
    NoConvergence {
        /// Where.
        context: &'static str,
    },
    /// The frequency grid is empty or contains a non-finite value.
    #[error("mu: bad frequency grid: {reason}")]
    BadGrid {
        /// What is wrong.
        reason: String,
    },
    /// `jωI − A` is singular at a grid frequency (pole on the imaginary axis).
    #[error("mu: jωI − A is singular at ω = {omega} rad/s")]
    SingularResolvent {
        /// The frequency.
        omega: f64,
    },
}

/// A block structure **Δ** = diag(Δ₁, …, Δ_k).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BlockStructure {
    blocks: Vec<Block>,
}

impl BlockStructure {
    /// Builds a structure; rejects an empty list and zero-size blocks.
    pub fn new(blocks: Vec<Block>) -> Result<Self, MuError> {
        if blocks.is_empty() {
            return Err(MuError::BadStructure {
                reason: "no blocks".into(),
            });
        }
        for (i, b) in blocks.iter().enumerate() {
            if b.z_dim() == 0 || b.w_dim() == 0 {
                return Err(MuError::BadStructure {
                    reason: format!("block {i} ({b:?}) has size zero"),
                });
            }
        }
        Ok(BlockStructure { blocks })
    }
    /// One full complex block of the given shape (μ = σ̄).
    pub fn full(z_dim: usize, w_dim: usize) -> Result<Self, MuError> {
        Self::new(vec![Block::Full { z_dim, w_dim }])
    }
    /// The blocks.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }
    /// Rows of `M` (sum of z dimensions).
    pub fn z_dim(&self) -> usize {
        self.blocks.iter().map(Block::z_dim).sum()
    }
    /// Columns of `M` (sum of w dimensions).
    pub fn w_dim(&self) -> usize {
        self.blocks.iter().map(Block::w_dim).sum()
    }
    /// True if any block is real.
    pub fn has_real(&self) -> bool {
        self.blocks.iter().any(Block::is_real)
    }
    /// The same structure with every real block treated as complex (the
    /// complex relaxation: its μ is an upper bound of the mixed μ).
    pub fn complexified(&self) -> Self {
        let blocks = self
            .blocks
            .iter()
            .map(|b| match *b {
                Block::RepeatedReal { size } => Block::RepeatedComplex { size },
                other => other,
            })
            .collect();
        BlockStructure { blocks }
    }
    /// Offsets (z, w) of each block in `M`.
    pub fn offsets(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::with_capacity(self.blocks.len());
        let (mut z, mut w) = (0, 0);
        for b in &self.blocks {
            out.push((z, w));
            z += b.z_dim();
            w += b.w_dim();
        }
        out
    }
    fn padded_offsets(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.blocks.len());
        let mut o = 0;
        for b in &self.blocks {
            out.push(o);
            o += b.padded();
        }
        out
    }
    fn padded_dim(&self) -> usize {
        self.blocks.iter().map(Block::padded).sum()
    }

    /// Checks that `m` is `z_dim × w_dim` and finite.
    pub fn check(&self, m: &CMatrix) -> Result<(), MuError> {
        if m.nrows() != self.z_dim() || m.ncols() != self.w_dim() {
            return Err(MuError::DimensionMismatch {
                rows: m.nrows(),
                cols: m.ncols(),
                z_dim: self.z_dim(),
                w_dim: self.w_dim(),
            });
        }
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                if !m[(i, j)].re.is_finite() || !m[(i, j)].im.is_finite() {
                    return Err(MuError::NotFinite { row: i, col: j });
                }
            }
        }
        Ok(())
    }

    /// Pads `m` (z_dim × w_dim) to the square padded matrix.
    fn pad(&self, m: &CMatrix) -> CMatrix {
        let n = self.padded_dim();
        let mut p = CMatrix::zeros(n, n);
        let offs = self.offsets();
        let poffs = self.padded_offsets();
        for (bi, bj) in
            (0..self.blocks.len()).flat_map(|a| (0..self.blocks.len()).map(move |b| (a, b)))
        {
            let (zi, _) = offs[bi];
            let (_, wj) = offs[bj];
            let (zr, wc) = (self.blocks[bi].z_dim(), self.blocks[bj].w_dim());
            p.view_mut((poffs[bi], poffs[bj]), (zr, wc))
                .copy_from(&m.view((zi, wj), (zr, wc)));
        }
        p
    }

    /// Restricts a padded block-diagonal `Q` (n × n) to the structure's `Δ` (w_dim × z_dim).
    fn unpad_delta(&self, q: &CMatrix) -> CMatrix {
        let mut d = CMatrix::zeros(self.w_dim(), self.z_dim());
        let offs = self.offsets();
        let poffs = self.padded_offsets();
        for (i, b) in self.blocks.iter().enumerate() {
            let (z, w) = offs[i];
            d.view_mut((w, z), (b.w_dim(), b.z_dim()))
                .copy_from(&q.view((poffs[i], poffs[i]), (b.w_dim(), b.z_dim())));
        }
        d
    }

    /// Assembles `Δ` (w_dim × z_dim) from one matrix per block (`w_dim × z_dim`
    /// of that block; scalar blocks may pass a 1×1 matrix holding `δ`).
    pub fn assemble(&self, parts: &[CMatrix]) -> Result<CMatrix, MuError> {
        if parts.len() != self.blocks.len() {
            return Err(MuError::BadStructure {
                reason: format!("{} parts for {} blocks", parts.len(), self.blocks.len()),
            });
        }
        let mut d = CMatrix::zeros(self.w_dim(), self.z_dim());
        for ((b, part), (z, w)) in self.blocks.iter().zip(parts).zip(self.offsets()) {
            let blk = match b {
                Block::Full { .. } => part.clone(),
                Block::RepeatedReal { size } | Block::RepeatedComplex { size } => {
                    if part.nrows() == 1 && part.ncols() == 1 {
                        CMatrix::identity(*size, *size) * part[(0, 0)]
                    } else {
                        part.clone()
                    }
                }
            };
            if blk.nrows() != b.w_dim() || blk.ncols() != b.z_dim() {
                return Err(MuError::BadStructure {
                    reason: format!(
                        "part for block {b:?} is {}x{}, expected {}x{}",
                        blk.nrows(),
                        blk.ncols(),
                        b.w_dim(),
                        b.z_dim()
                    ),
                });
            }
            d.view_mut((w, z), (b.w_dim(), b.z_dim())).copy_from(&blk);
        }
        Ok(d)
    }

    /// Largest σ̄ over the blocks of a structured `Δ` (equals σ̄(Δ)).
    pub fn delta_norm(&self, delta: &CMatrix) -> f64 {
        self.blocks
            .iter()
            .zip(self.offsets())
            .map(|(b, (z, w))| sigma_max(&delta.view((w, z), (b.w_dim(), b.z_dim())).into_owned()))
            .fold(0.0, f64::max)
    }
}

/// Largest singular value of a complex matrix.
pub fn sigma_max(m: &CMatrix) -> f64 {
    crate::dense::sigma_max_c(m)
}

/// Smallest singular value of a square complex matrix.
pub fn sigma_min(m: &CMatrix) -> f64 {
    m.singular_values()
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
}

/// Spectral radius of a square complex matrix.
pub fn spectral_radius(m: &CMatrix) -> Result<f64, MuError> {
    Ok(eigenvalues(m)?.iter().map(|l| l.norm()).fold(0.0, f64::max))
}

fn eigenvalues(m: &CMatrix) -> Result<Vec<Complex64>, MuError> {
    crate::dense::eigenvalues_complex(m).ok_or(MuError::NoConvergence {
        context: "complex eigenvalues",
    })
}

/// Tuning of the bound computations; the defaults suit matrices up to a few
/// dozen rows.
#[derive(Debug, Clone, PartialEq)]
pub struct MuOptions {
    /// Iterations per smoothing stage of the upper-bound descent.
    pub upper_iters: usize,
    /// Relative smoothing temperatures `τ/λ_max`, from balancing (large) to exact.
    pub temperatures: Vec<f64>,
    /// Which scalings the upper bound may use.
    pub scalings: UpperScalings,
    /// Power iterations of the lower bound.
    pub power_iters: usize,
    /// Number of start vectors of the power iteration.
    pub power_starts: usize,
}

impl Default for MuOptions {
    fn default() -> Self {
        MuOptions {
            upper_iters: 60,
            temperatures: vec![10.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-6],
            scalings: UpperScalings::Mixed,
            power_iters: 60,
            power_starts: 3,
        }
    }
}

/// The scaling family of the upper bound. Every family gives a valid bound;
/// the restricted ones are what a D-K iteration can carry into a K-step as
/// fitted rational functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpperScalings {
    /// A full Hermitian `Dᵢ` per scalar block, `dᵢ I` per full block, and G
    /// on the real blocks: the tightest bound. With real blocks the complex
    /// bound (G = 0) is minimised first and G is added from its optimum, so
    /// the mixed bound is never above the complex one.
    Mixed,
    /// Real positive diagonal D (one magnitude per channel; `dᵢ I` on full
    /// blocks), no G: the scalings of a per-channel D-K fit.
    Diagonal,
    /// `dᵢ I` per block, no G.
    Scalar,
}

/// The scalings certifying an upper bound (one matrix per block, padded size).
#[derive(Debug, Clone, PartialEq)]
pub struct Scalings {
    /// `Dᵢ` per block (`dᵢ I` for full blocks).
    pub d: Vec<CMatrix>,
    /// `G'ᵢ = β Gᵢ` per block (zero for non-real blocks).
    pub g: Vec<CMatrix>,
}

impl Scalings {
    fn identity(s: &BlockStructure) -> Self {
        let d = s
            .blocks
            .iter()
            .map(|b| CMatrix::identity(b.padded(), b.padded()))
            .collect();
        let g = s
            .blocks
            .iter()
            .map(|b| CMatrix::zeros(b.padded(), b.padded()))
            .collect();
        Scalings { d, g }
    }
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
}

/// An upper bound with its certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct UpperBound {
    /// The bound `β ≥ μ(M)`.
    pub value: f64,
    /// The scalings achieving it.
    pub scalings: Scalings,
}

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

/// Both bounds of μ(M).
#[derive(Debug, Clone, PartialEq)]
pub struct MuBounds {
    /// Upper bound and certificate.
    pub upper: UpperBound,
    /// Lower bound and perturbation.
    pub lower: LowerBound,
}

fn block_diag(s: &BlockStructure, parts: &[CMatrix]) -> CMatrix {
    let n = s.padded_dim();
    let mut m = CMatrix::zeros(n, n);
    for (p, o) in parts.iter().zip(s.padded_offsets()) {
        m.view_mut((o, o), (p.nrows(), p.ncols())).copy_from(p);
    }
    m
}

/// Evaluation of the upper-bound objective at one point.
struct Eval {
    lmax: f64,
    soft: f64,
    /// Weighted gradient blocks for D (complex, `E` direction) and G'.
    grad_d: Vec<CMatrix>,
    grad_g: Vec<CMatrix>,
}

fn evaluate(
    s: &BlockStructure,
    mp: &CMatrix,
    sc: &Scalings,
    tau: f64,
    want_grad: bool,
) -> Result<Eval, MuError> {
    let d = block_diag(s, &sc.d);
    let dinv_parts: Vec<CMatrix> =
        sc.d.iter()
            .map(|x| {
                x.clone().try_inverse().ok_or(MuError::NoConvergence {
                    context: "D scaling became singular",
                })
            })
            .collect::<Result<_, _>>()?;
    let dinv = block_diag(s, &dinv_parts);
    let a = &d * mp * &dinv;
    let g = block_diag(s, &sc.g);
    let ah = a.adjoint();
    let h0 = &ah * &a + (&g * &a - &ah * &g) * J;
    let h = (&h0 + h0.adjoint()) * Complex64::new(0.5, 0.0);
    let eig = SymmetricEigen::try_new(h, f64::EPSILON, 10_000).ok_or(MuError::NoConvergence {
        context: "Hermitian eigen",
    })?;
    let lmax = eig
        .eigenvalues
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let t = tau.max(1e-300);
    let wsum: f64 = eig.eigenvalues.iter().map(|l| ((l - lmax) / t).exp()).sum();
    let soft = lmax + t * wsum.ln();
    let n = mp.nrows();
    let mut grad_d = Vec::new();
    let mut grad_g = Vec::new();
    if want_grad {
        let mut zd = CMatrix::zeros(n, n);
        let mut zg = CMatrix::zeros(n, n);
        for (k, l) in eig.eigenvalues.iter().enumerate() {
            let w = ((l - lmax) / t).exp() / wsum;
            if w < 1e-14 {
                continue;
            }
            let x: DVector<Complex64> = eig.eigenvectors.column(k).into_owned();
            let y = &a * &x;
            let r = &y - (&g * &x) * J;
            let ra = r.adjoint() * &a; // 1 x n
            let cw = Complex64::new(w, 0.0);
            zd += (&y * r.adjoint() - &x * ra) * cw;
            zg += (&y * x.adjoint() - &x * y.adjoint()) * (J * cw);
        }
        for (b, o) in s.blocks.iter().zip(s.padded_offsets()) {
            let k = b.padded();
            let zi = zd.view((o, o), (k, k)).into_owned();
            // steepest-descent directions: E = −Z*, G = −j(yx* − xy*)
            if b.is_full() {
                let e = zi.trace().re / k as f64;
                grad_d.push(CMatrix::identity(k, k) * Complex64::new(e, 0.0));
            } else {
                grad_d.push(zi.adjoint());
            }
            if b.is_real() {
                let gi = zg.view((o, o), (k, k)).into_owned();
                grad_g.push((&gi + gi.adjoint()) * Complex64::new(0.5, 0.0));
            } else {
                grad_g.push(CMatrix::zeros(k, k));
            }
        }
    }
    Ok(Eval {
        lmax,
        soft,
        grad_d,
        grad_g,
    })
}

fn restrict_scalar(e: &CMatrix) -> CMatrix {
    let k = e.nrows();
    let v = e.trace().re / k as f64;
    CMatrix::identity(k, k) * Complex64::new(v, 0.0)
}

/// The real diagonal part: the steepest-descent direction within real
/// positive diagonal scalings (`exp` of a real diagonal stays one).
fn restrict_diagonal(e: &CMatrix) -> CMatrix {
    CMatrix::from_diagonal(&e.diagonal().map(|v| Complex64::new(v.re, 0.0)))
}

fn step(sc: &Scalings, ev: &Eval, t: f64, gscale: f64) -> Scalings {
    let d =
        sc.d.iter()
            .zip(&ev.grad_d)
            .map(|(d, e)| (e * Complex64::new(-t, 0.0)).exp() * d)
            .collect();
    let g =
        sc.g.iter()
            .zip(&ev.grad_g)
            .map(|(g, dg)| g - dg * Complex64::new(t * gscale, 0.0))
            .collect();
    Scalings { d, g }
}

/// Upper bound of μ(M) by D- (and, for real blocks, G-) scaling, optionally
/// warm-started from scalings of a nearby matrix (e.g. the previous frequency).
pub fn mu_upper(
    m: &CMatrix,
    s: &BlockStructure,
    opts: &MuOptions,
    warm: Option<&Scalings>,
) -> Result<UpperBound, MuError> {
    s.check(m)?;
    let mp = s.pad(m);
    let mut sc = match warm {
        Some(w) if w.d.len() == s.blocks.len() => w.clone(),
        _ => Scalings::identity(s),
    };
    let use_g = s.has_real() && opts.scalings == UpperScalings::Mixed;
    if !use_g {
        for g in &mut sc.g {
            g.fill(Complex64::new(0.0, 0.0));
        }
    }
    if !use_g {
        return descend(s, &mp, sc, opts, false);
    }
    // Mixed: the complex bound first (G frozen at the start's value), then G.
    let complex = descend(s, &mp, sc, opts, false)?;
    let mixed = descend(s, &mp, complex.scalings.clone(), opts, true)?;
    Ok(if mixed.value <= complex.value {
        mixed
    } else {
        complex
    })
}

/// Steepest descent of the smoothed bound from `sc` through the temperature
/// stages; `use_g` lets G move. Returns the best certificate evaluated.
fn descend(
    s: &BlockStructure,
    mp: &CMatrix,
    mut sc: Scalings,
    opts: &MuOptions,
    use_g: bool,
) -> Result<UpperBound, MuError> {
    let sqrt0 = |l: f64| l.max(0.0).sqrt();
    let first = evaluate(s, mp, &sc, 1.0, false)?;
    let mut best = UpperBound {
        value: sqrt0(first.lmax),
        scalings: sc.clone(),
    };
    let mut t: f64 = 1.0;
    for &trel in &opts.temperatures {
        for _ in 0..opts.upper_iters {
            let scale = best.value.max(1e-300).powi(2);
            if best.value == 0.0 {
                return Ok(best);
            }
            let tau = trel * scale;
            let mut ev = evaluate(s, mp, &sc, tau, true)?;
            match opts.scalings {
                UpperScalings::Mixed => {}
                UpperScalings::Diagonal => {
                    ev.grad_d = ev.grad_d.iter().map(restrict_diagonal).collect();
                }
                UpperScalings::Scalar => {
                    ev.grad_d = ev.grad_d.iter().map(restrict_scalar).collect();
                }
            }
            if !use_g {
                for gg in &mut ev.grad_g {
                    gg.fill(Complex64::new(0.0, 0.0));
                }
            }
            // Normalised objective: soft / scale. Gradient norms in those units.
            let gs = best.value.max(1e-300); // G' has units of β
            let gnorm2: f64 = ev.grad_d.iter().map(|e| e.norm_squared()).sum::<f64>()
                / (scale * scale)
                + ev.grad_g.iter().map(|e| e.norm_squared()).sum::<f64>() * gs * gs
                    / (scale * scale);
            if gnorm2 < 1e-24 {
                break;
            }
            // Directions scaled by 1/scale so that t is dimensionless.
            let evn = Eval {
                lmax: ev.lmax,
                soft: ev.soft,
                grad_d: ev
                    .grad_d
                    .iter()
                    .map(|e| e / Complex64::new(scale, 0.0))
                    .collect(),
                grad_g: ev
                    .grad_g
                    .iter()
                    .map(|e| e / Complex64::new(scale, 0.0))
                    .collect(),
            };
            let f0 = ev.soft / scale;
            let mut accepted = false;
            t = (t * 2.0).min(1e3);
            for _ in 0..40 {
                let trial = step(&sc, &evn, t, gs * gs);
                let e2 = match evaluate(s, mp, &trial, tau, false) {
                    Ok(e) => e,
                    Err(_) => {
                        t *= 0.5;
                        continue;
                    }
                };
                if sqrt0(e2.lmax) < best.value {
                    best = UpperBound {
                        value: sqrt0(e2.lmax),
                        scalings: trial.clone(),
                    };
                }
                if e2.soft / scale <= f0 - 1e-4 * t * gnorm2 {
                    sc = trial;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted || best.value == 0.0 {
                break;
            }
        }
        // restart each stage from the best certificate
        sc = best.scalings.clone();
    }
    Ok(best)
}

/// Computes `ρ_R`-type candidates: the best verified lower bound from a `Q`.
fn lower_from_q(
    s: &BlockStructure,
    mp: &CMatrix,
    q: &CMatrix,
) -> Result<Option<(f64, CMatrix)>, MuError> {
    // Real blocks must hold real values in [−1, 1]: project (a complex-relaxed
    // iterate may carry a phase there).
    let mut q = q.clone();
    for (b, o) in s.blocks.iter().zip(s.padded_offsets()) {
        if b.is_real() {
            let sign = q[(o, o)].re.signum();
            for i in 0..b.padded() {
                q[(o + i, o + i)] = Complex64::new(sign, 0.0);
            }
        }
    }
    let q = &q;
    let mq = mp * q;
    if !s.has_real() {
        let ev = eigenvalues(&mq)?;
        let Some(l) = ev.into_iter().max_by(|a, b| a.norm().total_cmp(&b.norm())) else {
            return Ok(None);
        };
        if l.norm() <= 0.0 {
            return Ok(None);
        }
        let rot = Complex64::from_polar(1.0, -l.arg());
        return Ok(Some((l.norm(), q * rot)));
    }
    // Mixed: rotate complex blocks by a common phase θ, look for a real positive eigenvalue.
    let poffs = s.padded_offsets();
    let rotated = |theta: f64| -> CMatrix {
        let mut qq = q.clone();
        let ph = Complex64::from_polar(1.0, theta);
        for (b, &o) in s.blocks.iter().zip(&poffs) {
            if !b.is_real() {
                let k = b.padded();
                let blk = qq.view((o, o), (k, k)) * ph;
                qq.view_mut((o, o), (k, k)).copy_from(&blk);
            }
        }
        qq
    };
    let has_complex = s.blocks.iter().any(|b| !b.is_real());
    let nth = if has_complex { 32 } else { 1 };
    let mut best: Option<(f64, CMatrix)> = None;
    let consider = |val: f64, qq: CMatrix, best: &mut Option<(f64, CMatrix)>| {
        if val > 0.0 && best.as_ref().is_none_or(|(b, _)| val > *b) {
            *best = Some((val, qq));
        }
    };
    let eig_at =
        |theta: f64| -> Result<Vec<Complex64>, MuError> { eigenvalues(&(mp * rotated(theta))) };
    let mut prev: Option<(f64, Vec<Complex64>)> = None;
    for k in 0..=nth {
        let th = 2.0 * std::f64::consts::PI * k as f64 / nth as f64;
        let ev = eig_at(th)?;
        for l in &ev {
            if l.re > 0.0 && l.im.abs() <= 1e-10 * l.norm() {
                consider(l.re, rotated(th), &mut best);
            }
        }
        if let Some((pth, pev)) = &prev {
            // Track each eigenvalue with positive real part to its nearest
            // successor; where its imaginary part changes sign, locate the
            // crossing. Only crossings whose modulus could beat the best
            // bound so far are refined (the modulus varies continuously
            // along the arc, so a crossing between |l0| and |l1| well below
            // the best cannot win).
            let floor = best.as_ref().map_or(0.0, |(b, _)| *b);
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
                // Illinois false position on Im λ(θ), following the eigenvalue.
                let (mut a, mut b) = (*pth, th);
                let mut la = *l0;
                let (mut fa, mut fb) = (l0.im, l1.im);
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
                let thf = 0.5 * (a + b);
                let qq = rotated(thf);
                let ef = eigenvalues(&(mp * &qq))?;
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

/// Power-iteration alignment of `Q` from right vector `a` and left vector `z`.
fn align(
    s: &BlockStructure,
    a: &DVector<Complex64>,
    z: &DVector<Complex64>,
    real_projected: bool,
) -> CMatrix {
    let n = s.padded_dim();
    let mut q = CMatrix::zeros(n, n);
    for (b, o) in s.blocks.iter().zip(s.padded_offsets()) {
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

/// Lower bound of μ(M) with the destabilizing perturbation.
pub fn mu_lower(m: &CMatrix, s: &BlockStructure, opts: &MuOptions) -> Result<LowerBound, MuError> {
    s.check(m)?;
    let mp = s.pad(m);
    let n = mp.nrows();
    let mut best: Option<(f64, CMatrix)> = None;
    let svd = mp.clone().svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let imax = (0..svd.singular_values.len())
        .max_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))
        .unwrap_or(0);
    let mut starts: Vec<(DVector<Complex64>, DVector<Complex64>)> =
        vec![(vt.row(imax).adjoint(), u.column(imax).into_owned())];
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
                let mut a = &mp * &b;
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
                    if let Some((v, qq)) = lower_from_q(s, &mp, &q)? {
                        if best.as_ref().is_none_or(|(bv, _)| v > *bv) {
                            best = Some((v, qq));
                        }
                    }
                }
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

/// Both bounds; the upper bound is clamped to be at least the lower bound
/// only in the sense that a violation is reported by the tests (it cannot
/// happen beyond round-off, both being certificates).
pub fn mu_bounds(m: &CMatrix, s: &BlockStructure, opts: &MuOptions) -> Result<MuBounds, MuError> {
    let upper = mu_upper(m, s, opts, None)?;
    let lower = mu_lower(m, s, opts)?;
    Ok(MuBounds { upper, lower })
}

/// μ bounds of a state-space system `M(jω)` over a frequency grid.
#[derive(Debug, Clone, PartialEq)]
pub struct MuSweep {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Lower bound per frequency.
    pub lower: Vec<f64>,
    /// Upper bound per frequency.
    pub upper: Vec<f64>,
    /// The upper-bound certificates per frequency (used by D-K iteration).
    pub scalings: Vec<Scalings>,
    /// Index of the largest upper bound.
    pub peak_index: usize,
    /// Worst-case perturbation: the Δ of the largest lower bound over the grid.
    pub worst_delta: CMatrix,
    /// Frequency (rad/s) of the worst-case perturbation.
    pub worst_omega: f64,
    /// Largest lower bound over the grid.
    pub worst_lower: f64,
}

impl MuSweep {
    /// Peak of the upper bound over the grid.
    pub fn peak_upper(&self) -> f64 {
        self.upper[self.peak_index]
    }
    /// Peak of the lower bound over the grid.
    pub fn peak_lower(&self) -> f64 {
        self.worst_lower
    }
}

/// Frequency response `C (jωI − A)⁻¹ B + D` of a real state-space system.
pub fn freq_response(sys: &StateSpace, omega: f64) -> Result<CMatrix, MuError> {
    sys.eval(Complex64::new(0.0, omega))
        .filter(|g| g.iter().all(|v| v.re.is_finite() && v.im.is_finite()))
        .ok_or(MuError::SingularResolvent { omega })
}

/// μ bounds of `M(jω)` for every ω of the grid (rad/s), with warm-started
/// scalings between neighbouring frequencies.
pub fn mu_sweep(
    sys: &StateSpace,
    s: &BlockStructure,
    omega: &[f64],
    opts: &MuOptions,
) -> Result<MuSweep, MuError> {
    if omega.is_empty() {
        return Err(MuError::BadGrid {
            reason: "empty".into(),
        });
    }
    if let Some(w) = omega.iter().find(|w| !w.is_finite()) {
        return Err(MuError::BadGrid {
            reason: format!("non-finite frequency {w}"),
        });
    }
    // The grid is cut into one contiguous run per worker thread; along a run
    // each frequency's upper-bound descent is warm-started from the previous
    // frequency's scalings.
    use rayon::prelude::*;
    let chunk = omega.len().div_ceil(rayon::current_num_threads().max(1));
    type Point = (f64, f64, Scalings, f64, CMatrix);
    let runs: Vec<Result<Vec<Point>, MuError>> = omega
        .par_chunks(chunk.max(1))
        .map(|run| {
            let mut out = Vec::with_capacity(run.len());
            let mut warm: Option<Scalings> = None;
            for &w in run {
                let m = freq_response(sys, w)?;
                // Every start converges towards the same optimum (the bound
                // is quasi-convex in (D*D, D*GD)); the neighbour's scalings
                // only get there faster.
                let ub = mu_upper(&m, s, opts, warm.as_ref())?;
                let lb = mu_lower(&m, s, opts)?;
                warm = Some(ub.scalings.clone());
                out.push((lb.value, ub.value, ub.scalings, w, lb.delta));
            }
            Ok(out)
        })
        .collect();
    let mut lower = Vec::with_capacity(omega.len());
    let mut upper = Vec::with_capacity(omega.len());
    let mut scalings = Vec::with_capacity(omega.len());
    let mut worst = (0.0, CMatrix::zeros(0, 0), omega[0]);
    for run in runs {
        for (lb, ub, sc, w, delta) in run? {
            if lb > worst.0 {
                worst = (lb, delta, w);
            }
            lower.push(lb);
            upper.push(ub);
            scalings.push(sc);
        }
    }
    // The peak is what gets reported: near it (upper ≥ 0.9·peak, at most 8
    // points) a cold start is tried too and the better certificate kept, so
    // a warm start dragged from a neighbour across a sharp real-μ peak
    // cannot inflate it.
    let peak = upper.iter().cloned().fold(0.0, f64::max);
    let mut near: Vec<usize> = (0..upper.len())
        .filter(|&i| upper[i] >= 0.9 * peak)
        .collect();
    near.sort_by(|&a, &b| upper[b].total_cmp(&upper[a]));
    near.truncate(8);
    let refined: Vec<Result<(usize, UpperBound), MuError>> = near
        .par_iter()
        .map(|&i| Ok((i, mu_upper(&freq_response(sys, omega[i])?, s, opts, None)?)))
        .collect();
    for r in refined {
        let (i, cold) = r?;
        if cold.value < upper[i] {
            upper[i] = cold.value;
            scalings[i] = cold.scalings;
        }
    }
    let peak_index = (0..upper.len())
        .max_by(|&a, &b| upper[a].total_cmp(&upper[b]))
        .unwrap();
    Ok(MuSweep {
        omega: omega.to_vec(),
        lower,
        upper,
        scalings,
        peak_index,
        worst_delta: worst.1,
        worst_omega: worst.2,
        worst_lower: worst.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    #[test]
    fn scalar_real_block_with_complex_m_has_mu_zero() {
        // det(1 − jδ) ≠ 0 for every real δ: μ = 0, and the G-scaling certifies it.
        let m = CMatrix::from_element(1, 1, c(0.0, 1.0));
        let s = BlockStructure::new(vec![Block::RepeatedReal { size: 1 }]).unwrap();
        let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
        assert!(b.upper.value < 1e-6, "{}", b.upper.value);
        assert_eq!(b.lower.value, 0.0);
    }

    #[test]
    fn scalar_real_block_with_real_m() {
        let m = CMatrix::from_element(1, 1, c(-2.0, 0.0));
        let s = BlockStructure::new(vec![Block::RepeatedReal { size: 1 }]).unwrap();
        let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
        assert!((b.upper.value - 2.0).abs() < 1e-6 && (b.lower.value - 2.0).abs() < 1e-9);
    }

    #[test]
    fn shape_errors_are_named() {
        let s = BlockStructure::full(2, 3).unwrap();
        let e = mu_upper(&CMatrix::zeros(3, 2), &s, &MuOptions::default(), None).unwrap_err();
        assert!(matches!(
            e,
            MuError::DimensionMismatch {
                rows: 3,
                cols: 2,
                z_dim: 2,
                w_dim: 3
            }
        ));
        assert!(BlockStructure::new(vec![]).is_err());
        assert!(BlockStructure::new(vec![Block::Full { z_dim: 0, w_dim: 1 }]).is_err());
    }
}
