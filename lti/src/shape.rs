//! The one shape check of the kernels' matrix arguments: a matrix that is not the
//! rows × cols its operation needs is a [`ShapeMismatch`] naming it and both shapes, which
//! each module's error carries behind its own prefix (`zoh: `, `care: `, …). Beside it,
//! the one scan for a non-finite entry ([`first_non_finite`]), and the one check on it
//! ([`expect_finite`]) whose [`NonFinite`] the stepper modules carry the same way.

use nalgebra::{DMatrix, Scalar};

/// A matrix argument whose shape is not the one the operation needs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "matrix `{name}` is {}x{}, expected {}x{}",
    found.0,
    found.1,
    expected.0,
    expected.1
)]
pub struct ShapeMismatch {
    /// Which matrix (`A`, `B`, …, or its name in a file).
    pub name: String,
    /// (rows, columns) expected.
    pub expected: (usize, usize),
    /// (rows, columns) found.
    pub found: (usize, usize),
}

/// Checks that `m` is `rows × cols`.
pub fn expect_shape<T: Scalar>(
    name: &str,
    m: &DMatrix<T>,
    rows: usize,
    cols: usize,
) -> Result<(), ShapeMismatch> {
    if m.shape() == (rows, cols) {
        Ok(())
    } else {
        Err(ShapeMismatch {
            name: name.to_string(),
            expected: (rows, cols),
            found: m.shape(),
        })
    }
}

/// A matrix argument with a NaN or infinite entry: the first one in column-major order.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("matrix `{name}` entry ({row}, {col}) is not finite ({value})")]
pub struct NonFinite {
    /// Which matrix (`A`, `B`, `M`, …).
    pub name: &'static str,
    /// Row of the entry.
    pub row: usize,
    /// Column of the entry.
    pub col: usize,
    /// The value.
    pub value: f64,
}

/// Checks that every entry of `m` is finite.
pub fn expect_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), NonFinite> {
    match first_non_finite(m) {
        Some((row, col, value)) => Err(NonFinite {
            name,
            row,
            col,
            value,
        }),
        None => Ok(()),
    }
}

/// The first entry of `m` that is not finite, in column-major order: (row, column,
/// value).
pub fn first_non_finite(m: &DMatrix<f64>) -> Option<(usize, usize, f64)> {
    let rows = m.nrows().max(1);
    m.iter()
        .position(|v| !v.is_finite())
        .map(|k| (k % rows, k / rows, m[k]))
}
