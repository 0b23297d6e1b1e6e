//! Exact deflation: a rank-deficient repeated block loses its null channels,
//! the rotations are unitary.

use faer::{c64, Mat};
use lti::mu::deflation::Deflation;
use lti::mu::{Block, BlockStructure, CMatrix};
use num_complex::Complex64;

/// A repeated block whose rows are `[c; d] ⊗ r` (rank 2 of 4) deflates to
/// size 2, the rotated matrix has exactly zero rows on the dropped
/// channels (to round-off), and the rotations are unitary.
#[test]
fn rank_deficient_block_rows_are_dropped() {
    let s = BlockStructure::new(vec![
        Block::RepeatedReal { size: 4 },
        Block::Full { z_dim: 1, w_dim: 2 },
    ])
    .unwrap();
    let f = |i: usize, j: usize| {
        Complex64::new(
            (i * 7 + j * 3) as f64 % 5.0 - 2.0,
            (i + 2 * j) as f64 % 3.0 - 1.0,
        )
    };
    let r = CMatrix::from_fn(2, 6, f);
    let mut m = CMatrix::from_fn(5, 6, |i, j| f(i + 3, j + 1));
    m.view_mut((0, 0), (2, 6))
        .copy_from(&(&r * Complex64::new(-3.0, 0.5)));
    m.view_mut((2, 0), (2, 6))
        .copy_from(&(&r * Complex64::new(0.2, 2.0)));
    let mp = s.pad(&m);
    let d = Deflation::new(&s, &mp, 1e-11).expect("something to drop");
    assert_eq!(d.rotations[0].kept, 2);
    assert_eq!(d.rotations[0].dropped_rows, 2);
    let nrm = mp.norm();
    for j in 2..4 {
        let row_norm: f64 = (0..d.rotated.ncols())
            .map(|c| d.rotated[(j, c)].norm_sqr())
            .sum::<f64>()
            .sqrt();
        assert!(row_norm <= 1e-12 * nrm, "row {j}: {row_norm}");
    }
    for rot in &d.rotations {
        let q = &rot.left;
        let e = q.adjoint() * q - Mat::<c64>::identity(q.nrows(), q.ncols());
        assert!(e.norm_l2() < 1e-12);
    }
    // the full block keeps one row and (its padded) two columns: size 2
    assert_eq!(d.structure.as_ref().unwrap().blocks().len(), 2);
    assert_eq!(d.matrix.nrows(), 4);
}
