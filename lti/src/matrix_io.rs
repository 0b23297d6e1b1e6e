//! Matrices as row-major nested arrays, the layout of every smartbeam JSON file
//! (`model.json`, `controller.json`, `plant_generalized.json`).

use nalgebra::DMatrix;

use crate::shape::ShapeMismatch;

/// A matrix as row-major nested arrays (`rows[i][j]` is entry (i, j)).
pub type Rows = Vec<Vec<f64>>;

/// Error converting nested arrays into a matrix.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MatrixIoError {
    /// A row has a different length than the first row.
    #[error("matrix `{name}`: row {row} has {found} entries, expected {expected}")]
    RaggedRow {
        /// Name of the matrix in the file.
        name: String,
        /// Index of the offending row (0-based).
        row: usize,
        /// Length of the first row.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// The matrix does not have the shape the context demands.
    #[error(transparent)]
    Shape(#[from] ShapeMismatch),
    /// An entry is NaN or infinite.
    #[error("matrix `{name}`: entry ({row}, {col}) is not finite ({value})")]
    NotFinite {
        /// Name of the matrix in the file.
        name: String,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The value.
        value: f64,
    },
}

/// Converts a matrix to row-major nested arrays.
pub fn to_rows(m: &DMatrix<f64>) -> Rows {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// Converts row-major nested arrays to a matrix, rejecting ragged rows and
/// non-finite entries. `cols_if_empty` gives the column count of a matrix
/// with zero rows (JSON `[]` carries none).
pub fn from_rows(
    name: &str,
    rows: &Rows,
    cols_if_empty: usize,
) -> Result<DMatrix<f64>, MatrixIoError> {
    let nr = rows.len();
    let nc = rows.first().map_or(cols_if_empty, Vec::len);
    for (i, r) in rows.iter().enumerate() {
        if r.len() != nc {
            return Err(MatrixIoError::RaggedRow {
                name: name.to_string(),
                row: i,
                expected: nc,
                found: r.len(),
            });
        }
        for (j, &v) in r.iter().enumerate() {
            if !v.is_finite() {
                return Err(MatrixIoError::NotFinite {
                    name: name.to_string(),
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(DMatrix::from_fn(nr, nc, |i, j| rows[i][j]))
}

/// Checks that `m` has shape `rows x cols`.
pub fn expect_shape(
    name: &str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), MatrixIoError> {
    Ok(crate::shape::expect_shape(name, m, rows, cols)?)
}
