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
        assert_gradient_is_the_differences(&p, &x, tau, &e.grad, &format!("{family:?}"));
    }
}

/// The analytic gradient `grad` of `p`'s smoothed objective at `x` against
/// central differences of the objective (step 1e-5: accurate to O(h²) ≈
/// 1e-8 relative, so 1e-6 is loose against the differences and tight
/// against a wrong sign or factor).
fn assert_gradient_is_the_differences(p: &Problem, x: &[f64], tau: f64, grad: &[f64], what: &str) {
    let h = 1e-5;
    for i in 0..p.nparams {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[i] += h;
        xm[i] -= h;
        let fd = (p.evaluate(&xp, tau, false).unwrap().soft
            - p.evaluate(&xm, tau, false).unwrap().soft)
            / (2.0 * h);
        assert!(
            (fd - grad[i]).abs() <= 1e-6 * (1.0 + fd.abs()),
            "{what} tau {tau} param {i}: fd {fd} analytic {}",
            grad[i]
        );
    }
}

/// The rank-factored evaluation of the G-free families against the exact
/// one on the same rank-deficient `M = X Y` (rank 3 on 10 channels): the
/// same λ_max, soft maximum and gradient up to round-off (the dropped
/// singular values are exactly zero here), at a temperature where the
/// n − r zero eigenvalues carry weight; and its gradient against central
/// differences of its own objective.
#[test]
fn rank_factored_evaluation_matches_the_exact_one() {
    let s = BlockStructure::new(vec![
        Block::RepeatedComplex { size: 4 },
        Block::RepeatedReal { size: 3 },
        Block::Full { z_dim: 2, w_dim: 2 },
        Block::RepeatedComplex { size: 1 },
    ])
    .unwrap();
    let mut seed = 0x0bad_cafe_1234_5678;
    let m = &randc(&mut seed, s.z_dim(), 3) * &randc(&mut seed, 3, s.w_dim());
    for family in [UpperScalings::Diagonal, UpperScalings::Scalar] {
        let mut p = Problem::new(&s, &s.pad(&m), family);
        p.factor_rank(1e-11);
        assert_eq!(p.factored_rank(), Some(3), "{family:?}");
        let x: Vec<f64> = (0..p.nparams)
            .map(|i| 0.4 * ((i as f64 * 2.3).cos()))
            .collect();
        for tau in [2.0, 0.05] {
            let f = p.evaluate(&x, tau, true).unwrap();
            let e = p.evaluate_exact(&x, tau, true).unwrap();
            assert!(
                (f.soft - e.soft).abs() <= 1e-12 * e.soft.abs(),
                "{family:?} tau {tau}: soft {} vs exact {}",
                f.soft,
                e.soft
            );
            let gn = e.grad.iter().map(|g| g * g).sum::<f64>().sqrt();
            for (i, (a, b)) in f.grad.iter().zip(&e.grad).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-10 * gn,
                    "{family:?} tau {tau} param {i}: {a} vs exact {b}"
                );
            }
            assert_gradient_is_the_differences(&p, &x, tau, &f.grad, &format!("{family:?}"));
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
