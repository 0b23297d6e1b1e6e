//! The D,G upper bound's internals: the analytic gradient of the smoothed
//! objective, and the packing of Hermitian parameters.

use crate::common::randc;
use faer::{c64, Mat};
use lti::mu::upper::{Pack, Problem};
use lti::mu::{Block, BlockStructure, UpperScalings};

/// The analytic gradient of the smoothed objective against central
/// differences, for every parameter kind (Hermitian D, scalar D on a full
/// block, Hermitian G): a wrong sign or factor in any formula of the
/// module doc shows up as an O(1) relative error; the differences are
/// accurate to O(h²) ≈ 1e-8 relative.
#[test]
fn gradient_matches_finite_differences() {
    let s = BlockStructure::new(vec![
        Block::RepeatedReal { size: 3 },
        Block::RepeatedComplex { size: 2 },
        Block::Full { z_dim: 2, w_dim: 1 },
    ])
    .unwrap();
    let mut seed = 0x1234_5678_9abc_def1;
    let m = randc(&mut seed, s.z_dim(), s.w_dim());
    for family in [
        UpperScalings::Mixed,
        UpperScalings::DiagonalMixed,
        UpperScalings::DiagonalDFullG,
    ] {
        let mut p = Problem::new(&s, &s.pad(&m), family);
        p.g_scale = 0.7;
        let x: Vec<f64> = (0..p.nparams)
            .map(|i| 0.3 * ((i as f64 * 1.7).sin()))
            .collect();
        let tau = 0.05;
        let e = p.evaluate(&x, tau, true).unwrap();
        let h = 1e-5;
        for i in 0..p.nparams {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[i] += h;
            xm[i] -= h;
            let fd = (p.evaluate(&xp, tau, false).unwrap().soft
                - p.evaluate(&xm, tau, false).unwrap().soft)
                / (2.0 * h);
            assert!(
                (fd - e.grad[i]).abs() <= 1e-6 * (1.0 + fd.abs()),
                "{family:?} param {i}: fd {fd} analytic {}",
                e.grad[i]
            );
        }
    }
}

#[test]
fn packing_round_trips() {
    let mut seed = 7;
    let a = randc(&mut seed, 4, 4);
    let h = &a + a.adjoint();
    let hf = Mat::<c64>::from_fn(4, 4, |i, j| h[(i, j)]);
    let mut x = vec![0.0; 16];
    Pack::Hermitian.pack(hf.as_ref(), &mut x);
    let back = Pack::Hermitian.unpack(&x, 4);
    for i in 0..4 {
        for j in 0..4 {
            assert!((back[(i, j)] - hf[(i, j)]).norm() < 1e-14);
        }
    }
}
