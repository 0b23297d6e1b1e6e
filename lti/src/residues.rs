//! Poles and residues of a state-space system: its partial-fraction form
//!
//! ```text
//! G(s) = C (sI − A)⁻¹ B + D = D + Σ_j R_j / (s − λ_j),    R_j = (C v_j)(w_jᵀ B),
//! ```
//!
//! for a diagonalizable `A = V Λ V⁻¹`, `v_j` the columns of `V` and `w_jᵀ` the rows of
//! `V⁻¹`. Each `R_j` is p×m of rank one and independent of the state coordinates and of
//! the eigenvectors' scaling. For one channel, `|R_j| / |Re λ_j|` is the height of the
//! pole's term on the imaginary axis at `ω = Im λ_j`: how much of the channel's
//! response the pole carries (dominant-pole analysis).
//!
//! Method: balance the realization ([`StateSpace::balance`], an exact diagonal
//! similarity), eigendecomposition of `A` (faer: Hessenberg QR with eigenvectors), `V⁻¹`
//! by LU, then `R_j` from the rows of `C V` and the columns of `(V⁻¹ B)ᵀ`.
//!
//! Accuracy: the residues carry a relative error of about `eps·κ₂(V)`. `κ₂(V) =
//! σ_max(V)/σ_min(V)` is returned; an `A` with `κ₂(V)` above
//! [`ResidueOptions::max_condition`] (defective or nearly so: a Jordan block, or poles
//! so close that their residues are large and cancel) is refused, since its partial
//! fractions do not exist or mean nothing.
//!
//! Checks (tests): the analytic partial fractions of `1/((s+1)(s+2))` and of a damped
//! oscillator; on random systems `D + Σ R_j/(jω − λ_j)` reproduces the frequency
//! response of [`crate::freqresp`] (Hessenberg solves, no eigenvectors); a Jordan
//! block is refused.

use crate::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Options of [`residues`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidueOptions {
    /// Largest accepted `κ₂(V)` of the eigenvector matrix (default 1e10: residues
    /// accurate to about 1e-6 relative).
    pub max_condition: f64,
}

impl Default for ResidueOptions {
    fn default() -> Self {
        ResidueOptions {
            max_condition: 1e10,
        }
    }
}

/// The partial-fraction form of a system (see the module doc), kept as the two
/// factors of its residues so that one entry of every `R_j` costs O(1) however many
/// inputs and outputs the system has.
#[derive(Debug, Clone, PartialEq)]
pub struct Residues {
    /// The poles `λ_j`, the eigenvalues of `A` (complex ones in conjugate pairs).
    pub poles: Vec<Complex64>,
    /// `C V`, outputs × poles.
    cv: DMatrix<Complex64>,
    /// `V⁻¹ B`, poles × inputs.
    wb: DMatrix<Complex64>,
    /// `κ₂(V)` of the eigenvector matrix (1 without states).
    pub condition: f64,
}

impl Residues {
    /// Entry (`output`, `input`) of `R_j`, the residue at `poles[j]`.
    pub fn entry(&self, j: usize, output: usize, input: usize) -> Complex64 {
        self.cv[(output, j)] * self.wb[(j, input)]
    }

    /// The residue matrix `R_j` at `poles[j]`, outputs × inputs.
    pub fn residue(&self, j: usize) -> DMatrix<Complex64> {
        self.cv.column(j) * self.wb.row(j)
    }

    /// `Σ_j R_j / (s − λ_j)`: the strictly proper part of `G(s)` rebuilt from the terms.
    pub fn strictly_proper_at(&self, s: Complex64) -> DMatrix<Complex64> {
        let scaled = DMatrix::from_fn(self.cv.nrows(), self.cv.ncols(), |i, j| {
            self.cv[(i, j)] / (s - self.poles[j])
        });
        scaled * &self.wb
    }
}

/// Why [`residues`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResidueError {
    /// `A`, `B` or `C` has a non-finite entry.
    #[error("residues: the system has a non-finite entry")]
    NotFinite,
    /// The eigenvalue iteration did not converge.
    #[error("residues: the eigendecomposition of A did not converge")]
    NoConvergence,
    /// `A` is (nearly) defective: its eigenvectors are (nearly) dependent.
    #[error("residues: A is (nearly) defective, the eigenvector matrix has condition {condition:e} > {max_condition:e}")]
    Defective {
        /// `κ₂(V)` found.
        condition: f64,
        /// The limit of [`ResidueOptions::max_condition`].
        max_condition: f64,
    },
}

/// The poles and residues of `sys` (see the module doc).
pub fn residues(sys: &StateSpace, opts: &ResidueOptions) -> Result<Residues, ResidueError> {
    let n = sys.nstates();
    let (p, m) = (sys.noutputs(), sys.ninputs());
    if !sys
        .a
        .iter()
        .chain(sys.b.iter())
        .chain(sys.c.iter())
        .all(|v| v.is_finite())
    {
        return Err(ResidueError::NotFinite);
    }
    if n == 0 {
        return Ok(Residues {
            poles: Vec::new(),
            cv: DMatrix::zeros(p, 0),
            wb: DMatrix::zeros(0, m),
            condition: 1.0,
        });
    }
    let (bal, _) = sys.balance();
    let eig = crate::dense::to_faer(&bal.a)
        .eigen()
        .map_err(|_| ResidueError::NoConvergence)?;
    let (u, s) = (eig.U(), eig.S());
    let v = DMatrix::from_fn(n, n, |i, j| u[(i, j)]);
    let poles: Vec<Complex64> = (0..n).map(|j| s[j]).collect();
    if !v
        .iter()
        .chain(&poles)
        .all(|z| z.re.is_finite() && z.im.is_finite())
    {
        return Err(ResidueError::NoConvergence);
    }
    let sv = v.singular_values();
    let (smax, smin) = (sv.max(), sv.min());
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let defective = ResidueError::Defective {
        condition,
        max_condition: opts.max_condition,
    };
    if condition.is_nan() || condition > opts.max_condition {
        return Err(defective);
    }
    let w = v.clone().lu().try_inverse().ok_or(defective)?;
    let complex = |x: &DMatrix<f64>| x.map(|r| Complex64::new(r, 0.0));
    Ok(Residues {
        poles,
        cv: complex(&bal.c) * &v,
        wb: w * complex(&bal.b),
        condition,
    })
}
