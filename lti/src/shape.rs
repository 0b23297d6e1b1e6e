//! The one shape check of the kernels' matrix arguments: a matrix that is not the
//! rows × cols its operation needs is a [`ShapeMismatch`] naming it and both shapes, which
//! each module's error carries behind its own prefix (`zoh: `, `care: `, …).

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_matrix_and_both_shapes() {
        let m = DMatrix::<f64>::zeros(2, 3);
        assert_eq!(expect_shape("B", &m, 2, 3), Ok(()));
        let e = expect_shape("B", &m, 3, 2).unwrap_err();
        assert_eq!((e.expected, e.found), ((3, 2), (2, 3)));
        assert_eq!(e.to_string(), "matrix `B` is 2x3, expected 3x2");
    }
}
