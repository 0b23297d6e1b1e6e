//! Matrix balancing: exact similarity by powers of two, and inputs left alone.

use lti::balance::{balance_matrix, norm1};
use nalgebra::{DMatrix, DVector};

#[test]
fn balancing_undoes_a_diagonal_scaling() {
    // A well-balanced matrix, spoiled by T = diag(1e-6, 1, 1e4): the balanced
    // result must have a much smaller norm and be exactly similar to the input.
    let a0 = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.5, -3.0, -0.2, 1.0, 0.7, -1.5, -2.0]);
    let t = DVector::from_vec(vec![1e-6, 1.0, 1e4]);
    let a = DMatrix::from_fn(3, 3, |i, j| a0[(i, j)] * t[j] / t[i]);
    let b = balance_matrix(&a);
    assert!(
        norm1(&b.a) < 10.0 * norm1(&a0),
        "balanced norm {}",
        norm1(&b.a)
    );
    assert!(norm1(&a) > 1e9);
    // Exact similarity: Â = D⁻¹ A D entry by entry (powers of two: no round-off).
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(b.a[(i, j)], a[(i, j)] * b.scale[j] / b.scale[i]);
        }
        assert_eq!(b.scale[i].log2().fract(), 0.0);
    }
}

#[test]
fn triangular_and_tiny_inputs_are_left_alone() {
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 5.0, 0.0, 2.0]);
    let b = balance_matrix(&a);
    assert_eq!(b.a, a);
    let e = balance_matrix(&DMatrix::zeros(0, 0));
    assert_eq!(e.scale.len(), 0);
}
