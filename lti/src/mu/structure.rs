//! The block structure **Δ** of μ and the shapes it imposes.
//!
//! `Δ = diag(Δ₁, …, Δ_k) ∈ C^{q×p}` acts on `M ∈ C^{p×q}` (`w = Δ z`,
//! `z = M w`). A block is a repeated real scalar `δ I_r` (δ ∈ R), a repeated
//! complex scalar `δ I_r` (δ ∈ C) or a full complex block `Δᵢ ∈ C^{w×z}`.
//! Block `i` reads rows `z_i` of `M` and drives columns `w_i`.
//!
//! The bound algorithms work on a square problem: a full block with
//! `z ≠ w` is padded with zero rows or columns of `M` to `max(z, w)`, which
//! changes neither μ nor either bound (a zero row of `M` only adds a zero
//! row to `MΔ`; a Δ of the padded structure restricted to the real shape has
//! no larger norm). `pad` and `unpad_delta` translate between the two.
//!
//! The scalings that commute with **Δ** (the set the upper bound searches)
//! are, per block: any invertible `Dᵢ ∈ C^{r×r}` for a repeated scalar and
//! `dᵢ I` (dᵢ > 0) for a full block; on repeated real blocks additionally a
//! Hermitian `Gᵢ`.

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// Complex matrix type of the μ interface.
pub type CMatrix = DMatrix<Complex64>;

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
    pub(crate) fn padded(&self) -> usize {
        self.z_dim().max(self.w_dim())
    }
    /// True for a repeated real scalar.
    pub fn is_real(&self) -> bool {
        matches!(self, Block::RepeatedReal { .. })
    }
    /// True for a full complex block.
    pub fn is_full(&self) -> bool {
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
    /// The caller's cancellation flag was raised ([`super::SweepControl`]).
    #[error("mu: cancelled")]
    Cancelled,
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
    pub(crate) fn padded_offsets(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.blocks.len());
        let mut o = 0;
        for b in &self.blocks {
            out.push(o);
            o += b.padded();
        }
        out
    }
    pub(crate) fn padded_dim(&self) -> usize {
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

    /// Pads `m` (z_dim × w_dim) to the square padded matrix. Public for the
    /// integration tests, which build the padded problems of the bounds.
    pub fn pad(&self, m: &CMatrix) -> CMatrix {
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

    /// The padded block-diagonal `Q` (n × n) of a structured `Δ` (w_dim ×
    /// z_dim) with every block scaled to `σ̄(Qᵢ) = 1` (zero blocks stay zero).
    pub(crate) fn normalized_pad_delta(&self, delta: &CMatrix) -> CMatrix {
        let n = self.padded_dim();
        let mut q = CMatrix::zeros(n, n);
        for ((b, (z, w)), o) in self
            .blocks
            .iter()
            .zip(self.offsets())
            .zip(self.padded_offsets())
        {
            let blk = delta.view((w, z), (b.w_dim(), b.z_dim())).into_owned();
            let nrm = sigma_max(&blk);
            if nrm > 0.0 {
                q.view_mut((o, o), (b.w_dim(), b.z_dim()))
                    .copy_from(&(blk / Complex64::new(nrm, 0.0)));
            }
        }
        q
    }

    /// Restricts a padded block-diagonal `Q` (n × n) to the structure's `Δ` (w_dim × z_dim).
    pub(crate) fn unpad_delta(&self, q: &CMatrix) -> CMatrix {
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

/// Eigenvalues of a square complex matrix (faer's complex QR).
pub(crate) fn eigenvalues(m: &CMatrix) -> Result<Vec<Complex64>, MuError> {
    crate::dense::eigenvalues_complex(m).ok_or(MuError::NoConvergence {
        context: "complex eigenvalues",
    })
}
