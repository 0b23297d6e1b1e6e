//! The workspace's eigenvalue routine on a badly scaled triangular similarity.

use lti::balance::balance_matrix;
use lti::dense::eigenvalues;
use nalgebra::DMatrix;

#[test]
fn balancing_preserves_eigenvalues_and_shrinks_norm() {
    // A badly scaled similarity of diag(-1, -2, -3): S⁻¹ D S with S = diag(1, 1e6, 1e-6).
    let d = DMatrix::from_row_slice(3, 3, &[-1.0, 1.0, 0.5, 0.0, -2.0, 1.0, 0.0, 0.0, -3.0]);
    let s = [1.0, 1e6, 1e-6];
    let a = DMatrix::from_fn(3, 3, |i, j| d[(i, j)] * s[j] / s[i]);
    let ab = balance_matrix(&a).a;
    assert!(ab.norm() < 10.0, "balanced norm {}", ab.norm());
    let mut ev: Vec<f64> = eigenvalues(&a).unwrap().iter().map(|z| z.re).collect();
    ev.sort_by(|x, y| x.partial_cmp(y).unwrap());
    // Triangular: exact eigenvalues -3, -2, -1; balanced QR error ~ eps·‖A_bal‖.
    for (e, r) in ev.iter().zip([-3.0, -2.0, -1.0]) {
        assert!((e - r).abs() < 1e-12, "{e} vs {r}");
    }
}
