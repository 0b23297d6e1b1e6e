//! Exact deflation of the channels of `M` that no perturbation can use.
//!
//! If a row of `M` is zero, `z_j ≡ 0` and the column of `Δ` acting on it is
//! irrelevant; if a column is zero, `w_j` reaches nothing and the row of `Δ`
//! feeding it is irrelevant. For a repeated scalar block `δ I_k` the same
//! holds for any *direction* of its channel space: every unitary `Q` in the
//! block commutes with `δ I`, so `M → Q* M Q` (blockwise) changes neither μ
//! nor the set of bounds, and a zero row (or column) `j` of the rotated
//! matrix makes row (column) `j` of `I − MΔ` a unit vector, so
//! `det(I − MΔ)` is the minor without channel `j` (for the scalar block `δ I`
//! the channel's own entry of Δ is the only one it meets). For a full block
//! rows and columns rotate independently (`Δᵢ → V Δᵢ U*`).
//!
//! The default beam needs this: at a fixed ω, `z_ρ = [R_ρ q̈; R_ρ q̇] =
//! [−ω²; jω] ⊗ R_ρ q` has rank 8 of 16 (likewise for E), so `M(jω)` has rank
//! 16 of 44. On such a matrix the D-scaling bound's infimum lies at infinity
//! (`D` must grow without bound on the null directions), which a descent
//! only creeps towards; on the deflated matrix the optimum is attained.
//!
//! Passes alternate: per block, the rows (then columns) of the current
//! matrix in the block are split by an SVD into a range and a numerical
//! null space (singular values below `tol·σ̄(M)`); null directions are
//! dropped. In the final rotated coordinates every dropped-row channel has a
//! zero row and every dropped-column channel a zero column of `M' = L* M R`.
//!
//! **Lifting.** A certificate `(D̃, G̃)` of the deflated matrix becomes one of
//! `M'` with `D' = diag(D̃, t I_rows, t⁻¹ I_cols)` per scalar block (`G'` zero
//! on the dropped channels): the zero rows stay zero, the zero columns stay
//! zero, and every coupling between kept and dropped channels is divided by
//! `t`, so `λ_max(H')` tends to the deflated value as `t → ∞`. The bound is
//! then evaluated exactly on `M'`, which is unitarily similar to the
//! original problem, so it is a certificate for `M` whatever `t` is.

use faer::{c64, Mat};

use super::structure::{Block, BlockStructure, CMatrix};

/// The rotation of one block and the sizes of its kept and dropped parts.
/// Public as a part of [`Deflation`].
#[derive(Debug, Clone)]
pub struct BlockRotation {
    /// Unitary rotation of the block's rows (channels of z): columns
    /// `[kept | dropped rows | dropped columns]`.
    pub left: Mat<c64>,
    /// Unitary rotation of the block's columns (channels of w); equal to
    /// `left` for scalar blocks.
    pub right: Mat<c64>,
    /// Size of the block in the deflated problem (0: the block is gone).
    pub kept: usize,
    /// Scalar blocks: channels dropped for a zero row (scaled by `t`).
    pub dropped_rows: usize,
}

/// A deflated problem. Public so that the integration tests can check the
/// rotations and the dropped channels of a deflation.
pub struct Deflation {
    /// Per original block.
    pub rotations: Vec<BlockRotation>,
    /// The rotated padded matrix `M' = L* M R` (original size).
    pub rotated: Mat<c64>,
    /// The deflated structure (blocks of size `kept > 0`, in order) and the
    /// original index of each of its blocks.
    pub structure: Option<BlockStructure>,
    /// Original block index of each deflated block.
    pub origin: Vec<usize>,
    /// The deflated padded matrix.
    pub matrix: CMatrix,
}

fn sorted_svd(m: &Mat<c64>) -> Option<(Vec<f64>, Mat<c64>, Mat<c64>)> {
    let svd = m.svd().ok()?;
    let k = m.nrows().min(m.ncols());
    let s: Vec<f64> = (0..k).map(|i| svd.S()[i].re).collect();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
    // full U (rows) and V (cols), columns reordered for the first k
    let mut u = svd.U().to_owned();
    let mut v = svd.V().to_owned();
    let u0 = u.clone();
    let v0 = v.clone();
    for (new, &old) in order.iter().enumerate() {
        u.col_mut(new).copy_from(u0.col(old));
        v.col_mut(new).copy_from(v0.col(old));
    }
    Some((order.iter().map(|&i| s[i]).collect(), u, v))
}

/// The channel bases of every block while the passes deflate: the active
/// (kept) row and column bases, and the null directions dropped so far.
struct Bases {
    /// Active row basis per block (k × a).
    left: Vec<Mat<c64>>,
    /// Active column basis per block (equal to `left` for scalar blocks).
    right: Vec<Mat<c64>>,
    /// Scalar blocks: the directions dropped for a zero row, per pass.
    drop_rows: Vec<Vec<Mat<c64>>>,
    /// Scalar blocks: the directions dropped for a zero column, per pass.
    drop_cols: Vec<Vec<Mat<c64>>>,
}

impl Bases {
    /// Every block's whole channel space active, nothing dropped.
    fn identity(blocks: &[Block]) -> Bases {
        let left: Vec<Mat<c64>> = blocks
            .iter()
            .map(|b| Mat::<c64>::identity(b.padded(), b.padded()))
            .collect();
        Bases {
            right: left.clone(),
            left,
            drop_rows: vec![Vec::new(); blocks.len()],
            drop_cols: vec![Vec::new(); blocks.len()],
        }
    }

    /// `L* M R` with the active bases, and the offsets of each block's rows
    /// and columns in it.
    fn project(
        &self,
        m: &Mat<c64>,
        blocks: &[Block],
        offs: &[usize],
    ) -> (Mat<c64>, Vec<usize>, Vec<usize>) {
        let (left, right) = (&self.left, &self.right);
        let (mut ro, mut co) = (Vec::new(), Vec::new());
        let (mut r, mut c) = (0, 0);
        for i in 0..blocks.len() {
            ro.push(r);
            co.push(c);
            r += left[i].ncols();
            c += right[i].ncols();
        }
        let mut out = Mat::<c64>::zeros(r, c);
        for i in 0..blocks.len() {
            for j in 0..blocks.len() {
                let (ki, kj) = (blocks[i].padded(), blocks[j].padded());
                let mij = m.as_ref().submatrix(offs[i], offs[j], ki, kj);
                let p = left[i].adjoint() * mij * &right[j];
                out.as_mut()
                    .submatrix_mut(ro[i], co[j], left[i].ncols(), right[j].ncols())
                    .copy_from(&p);
            }
        }
        (out, ro, co)
    }

    /// One pass over the blocks' rows (`rows`) or columns: each block's part
    /// of the projected matrix is split by an SVD into its range and its
    /// numerical null space (singular values at most `thresh`), and the null
    /// directions are dropped. `Some(true)` when anything was dropped, `None`
    /// when an SVD failed.
    fn drop_null_directions(
        &mut self,
        m: &Mat<c64>,
        blocks: &[Block],
        offs: &[usize],
        rows: bool,
        thresh: f64,
    ) -> Option<bool> {
        let mut changed = false;
        let (cur, ro, co) = self.project(m, blocks, offs);
        for (i, b) in blocks.iter().enumerate() {
            let a = if rows {
                self.left[i].ncols()
            } else {
                self.right[i].ncols()
            };
            if a == 0 {
                continue;
            }
            let part = if rows {
                cur.as_ref().subrows(ro[i], a).to_owned()
            } else {
                cur.as_ref().subcols(co[i], a).adjoint().to_owned()
            };
            if part.ncols() == 0 {
                continue;
            }
            let (sv, u, _) = sorted_svd(&part)?;
            let r = sv.iter().filter(|&&x| x > thresh).count();
            if r == a {
                continue;
            }
            changed = true;
            let basis = if rows { &self.left[i] } else { &self.right[i] };
            let rot = basis * &u; // k × a, columns [range | null]
            let keep = rot.as_ref().subcols(0, r).to_owned();
            let null = rot.as_ref().subcols(r, a - r).to_owned();
            if b.is_full() {
                if rows {
                    self.left[i] = keep;
                } else {
                    self.right[i] = keep;
                }
            } else {
                self.left[i] = keep.clone();
                self.right[i] = keep;
                if rows {
                    self.drop_rows[i].push(null);
                } else {
                    self.drop_cols[i].push(null);
                }
            }
        }
        Some(changed)
    }

    /// Each block's bases completed to unitary rotations: `[kept | dropped
    /// rows | dropped columns]` for a scalar block, kept rows (columns) and
    /// their orthonormal complement for a full block.
    fn rotations(&self, blocks: &[Block]) -> Vec<BlockRotation> {
        let mut rotations = Vec::with_capacity(blocks.len());
        for (i, b) in blocks.iter().enumerate() {
            let k = b.padded();
            if b.is_full() {
                let kept = self.left[i].ncols().max(self.right[i].ncols());
                rotations.push(BlockRotation {
                    left: complete_unitary(&self.left[i], &[], k),
                    right: complete_unitary(&self.right[i], &[], k),
                    kept,
                    dropped_rows: 0,
                });
            } else {
                let mut extra = self.drop_rows[i].clone();
                let nr: usize = extra.iter().map(|x| x.ncols()).sum();
                extra.extend(self.drop_cols[i].iter().cloned());
                let q = complete_unitary(&self.left[i], &extra, k);
                rotations.push(BlockRotation {
                    left: q.clone(),
                    right: q,
                    kept: self.left[i].ncols(),
                    dropped_rows: nr,
                });
            }
        }
        rotations
    }
}

/// The k × k matrix of the orthonormal columns `active` then `extra`,
/// completed by an orthonormal complement where they are fewer than k.
fn complete_unitary(active: &Mat<c64>, extra: &[Mat<c64>], k: usize) -> Mat<c64> {
    let mut cols: Vec<Mat<c64>> = vec![active.clone()];
    cols.extend(extra.iter().cloned());
    let have: usize = cols.iter().map(|c| c.ncols()).sum();
    let mut q = Mat::<c64>::zeros(k, k);
    let mut at = 0;
    for c in &cols {
        q.as_mut().subcols_mut(at, c.ncols()).copy_from(c);
        at += c.ncols();
    }
    if have < k {
        // orthonormal complement of the columns so far (full blocks)
        let (_, u, _) = sorted_svd(&q.as_ref().subcols(0, have).to_owned())
            .expect("SVD of an orthonormal basis");
        q.as_mut()
            .subcols_mut(have, k - have)
            .copy_from(u.as_ref().subcols(have, k - have));
    }
    q
}

/// `M' = L* M R` in full, blockwise with the blocks' rotations.
fn rotate(m: &Mat<c64>, blocks: &[Block], offs: &[usize], rotations: &[BlockRotation]) -> Mat<c64> {
    let n = m.nrows();
    let mut rotated = Mat::<c64>::zeros(n, n);
    for i in 0..blocks.len() {
        for j in 0..blocks.len() {
            let (ki, kj) = (blocks[i].padded(), blocks[j].padded());
            let p = rotations[i].left.adjoint()
                * m.as_ref().submatrix(offs[i], offs[j], ki, kj)
                * &rotations[j].right;
            rotated
                .as_mut()
                .submatrix_mut(offs[i], offs[j], ki, kj)
                .copy_from(&p);
        }
    }
    rotated
}

/// The deflated structure (`None` when no block keeps a channel), the
/// original index of each of its blocks, and the deflated matrix: the kept
/// rows and columns of every block of `rotated`.
fn deflated_problem(
    blocks: &[Block],
    offs: &[usize],
    rotations: &[BlockRotation],
    rotated: &Mat<c64>,
) -> (Option<BlockStructure>, Vec<usize>, CMatrix) {
    let origin: Vec<usize> = (0..blocks.len())
        .filter(|&i| rotations[i].kept > 0)
        .collect();
    let red_blocks: Vec<Block> = origin
        .iter()
        .map(|&i| {
            let r = rotations[i].kept;
            match blocks[i] {
                Block::Full { .. } => Block::Full { z_dim: r, w_dim: r },
                Block::RepeatedReal { .. } => Block::RepeatedReal { size: r },
                Block::RepeatedComplex { .. } => Block::RepeatedComplex { size: r },
            }
        })
        .collect();
    let nr: usize = origin.iter().map(|&i| rotations[i].kept).sum();
    let mut matrix = CMatrix::zeros(nr, nr);
    let (mut ro, mut at) = (Vec::new(), 0);
    for &i in &origin {
        ro.push(at);
        at += rotations[i].kept;
    }
    for (a, &i) in origin.iter().enumerate() {
        for (bb, &j) in origin.iter().enumerate() {
            let (ki, kj) = (rotations[i].kept, rotations[j].kept);
            for r in 0..ki {
                for c in 0..kj {
                    matrix[(ro[a] + r, ro[bb] + c)] = rotated[(offs[i] + r, offs[j] + c)];
                }
            }
        }
    }
    let structure = if red_blocks.is_empty() {
        None
    } else {
        Some(BlockStructure::new(red_blocks).expect("blocks of positive size"))
    };
    (structure, origin, matrix)
}

impl Deflation {
    /// Deflates the padded square matrix `mp` of structure `s`; `None` when
    /// nothing can be dropped (or an SVD fails: then the problem is solved
    /// as it is).
    pub fn new(s: &BlockStructure, mp: &CMatrix, tol: f64) -> Option<Deflation> {
        let n = mp.nrows();
        let m = Mat::<c64>::from_fn(n, n, |i, j| mp[(i, j)]);
        let (sv, _, _) = sorted_svd(&m)?;
        let thresh = tol * sv.first().copied().unwrap_or(0.0);
        let offs = s.padded_offsets();
        let blocks = s.blocks();
        let mut bases = Bases::identity(blocks);
        let mut any = false;
        for _pass in 0..4 {
            let mut changed = false;
            for rows in [true, false] {
                changed |= bases.drop_null_directions(&m, blocks, &offs, rows, thresh)?;
            }
            any |= changed;
            if !changed {
                break;
            }
        }
        if !any {
            return None;
        }
        let rotations = bases.rotations(blocks);
        let rotated = rotate(&m, blocks, &offs, &rotations);
        let (structure, origin, matrix) = deflated_problem(blocks, &offs, &rotations, &rotated);
        Some(Deflation {
            rotations,
            rotated,
            structure,
            origin,
            matrix,
        })
    }
}
