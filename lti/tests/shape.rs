//! Shape and finiteness checks: the messages and the column-major search.

use lti::shape::{expect_shape, first_non_finite};
use nalgebra::DMatrix;

#[test]
fn names_the_matrix_and_both_shapes() {
    let m = DMatrix::<f64>::zeros(2, 3);
    assert_eq!(expect_shape("B", &m, 2, 3), Ok(()));
    let e = expect_shape("B", &m, 3, 2).unwrap_err();
    assert_eq!((e.expected, e.found), ((3, 2), (2, 3)));
    assert_eq!(e.to_string(), "matrix `B` is 2x3, expected 3x2");
}

#[test]
fn first_non_finite_is_column_major() {
    let mut m = DMatrix::<f64>::zeros(3, 2);
    assert_eq!(first_non_finite(&m), None);
    m[(2, 1)] = f64::INFINITY;
    m[(1, 1)] = f64::NAN;
    m[(0, 1)] = 1e308;
    let (row, col, v) = first_non_finite(&m).unwrap();
    assert_eq!((row, col), (1, 1));
    assert!(v.is_nan());
    m[(2, 0)] = f64::NEG_INFINITY;
    assert_eq!(first_non_finite(&m), Some((2, 0, f64::NEG_INFINITY)));
    assert_eq!(first_non_finite(&DMatrix::<f64>::zeros(0, 4)), None);
}
