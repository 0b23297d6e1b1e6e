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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let m = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let r = to_rows(&m);
        assert_eq!(r, vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]]);
        assert_eq!(from_rows("m", &r, 0).unwrap(), m);
        let bad = vec![vec![1.0, 2.0], vec![3.0]];
        assert!(matches!(
            from_rows("m", &bad, 0),
            Err(MatrixIoError::RaggedRow { row: 1, .. })
        ));
        let nan = vec![vec![1.0, f64::NAN]];
        assert!(matches!(
            from_rows("m", &nan, 0),
            Err(MatrixIoError::NotFinite { col: 1, .. })
        ));
        let e = from_rows("e", &vec![], 4).unwrap();
        assert_eq!((e.nrows(), e.ncols()), (0, 4));
        assert!(expect_shape("m", &m, 3, 2).is_err());
    }
}
