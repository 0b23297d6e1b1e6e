//! Continuous-time state-space systems
//!
//! ```text
//! dx/dt = A x + B u,    y = C x + D u
//! ```

use nalgebra::DMatrix;

/// Error building a state-space system.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateSpaceError {
    /// A matrix has the wrong shape for the system.
    #[error("state space: matrix `{name}` is {found_rows}x{found_cols}, expected {expected_rows}x{expected_cols}")]
    DimensionMismatch {
        /// Which matrix (`A`, `B`, `C` or `D`).
        name: &'static str,
        /// Rows expected.
        expected_rows: usize,
        /// Columns expected.
        expected_cols: usize,
        /// Rows found.
        found_rows: usize,
        /// Columns found.
        found_cols: usize,
    },
}

/// A continuous-time LTI system (A, B, C, D).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix, n x n.
    pub a: DMatrix<f64>,
    /// Input matrix, n x m.
    pub b: DMatrix<f64>,
    /// Output matrix, p x n.
    pub c: DMatrix<f64>,
    /// Feedthrough matrix, p x m.
    pub d: DMatrix<f64>,
}

impl StateSpace {
    /// Builds a system, checking that the four shapes agree.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, StateSpaceError> {
        let n = a.nrows();
        let check = |name, m: &DMatrix<f64>, r, c| {
            if m.nrows() != r || m.ncols() != c {
                Err(StateSpaceError::DimensionMismatch {
                    name,
                    expected_rows: r,
                    expected_cols: c,
                    found_rows: m.nrows(),
                    found_cols: m.ncols(),
                })
            } else {
                Ok(())
            }
        };
        check("A", &a, n, n)?;
        let m = b.ncols();
        check("B", &b, n, m)?;
        let p = c.nrows();
        check("C", &c, p, n)?;
        check("D", &d, p, m)?;
        Ok(StateSpace { a, b, c, d })
    }

    /// Number of states n.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs m.
    pub fn ninputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs p.
    pub fn noutputs(&self) -> usize {
        self.c.nrows()
    }
}
