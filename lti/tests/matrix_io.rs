//! Row-list conversion of matrices: round trip and the named errors.

use lti::matrix_io::{expect_shape, from_rows, to_rows, MatrixIoError};
use nalgebra::DMatrix;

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
