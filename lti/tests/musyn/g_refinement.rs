//! Matrix-G refinement: the analytic gradient of its objective, and a one-pole
//! fit refined to the pointwise optimum of the μ module's fixed-D bound.

use crate::common::{randc, rng};
use faer::{c64, Mat};
use lti::mu::{Block, BlockStructure};
use lti::musyn::g_refinement::{evaluate, pack, refine_matrix_g, unpack, GridPoint, Prepared};
use lti::musyn::g_scaling::MatrixGFit;
use nalgebra::DMatrix;

fn fit(seed: &mut u64, n: usize, poles: &[f64], scale: f64) -> MatrixGFit {
    let anti = |seed: &mut u64| {
        let r = DMatrix::from_fn(n, n, |_, _| scale * rng(seed));
        (&r - r.transpose()) * 0.5
    };
    let skew0 = anti(seed);
    let skew = poles.iter().map(|_| anti(seed)).collect();
    let sym = poles
        .iter()
        .map(|_| {
            let r = DMatrix::from_fn(n, n, |_, _| scale * rng(seed));
            (&r + r.transpose()) * 0.5
        })
        .collect();
    MatrixGFit {
        poles: poles.to_vec(),
        skew0,
        sym,
        skew,
    }
}

/// The analytic gradient of the smoothed objective against central
/// differences, for two matrix-G blocks (with a constant and one or two
/// poles) beside an unscaled block, on a non-square A: a wrong sign or
/// factor in the module doc's formulas is an O(1) error; central
/// differences are accurate to O(h²) ≈ 1e-8 relative.
#[test]
fn gradient_matches_finite_differences() {
    let mut seed = 0x9e37_79b9_7f4a_7c15;
    let points: Vec<Prepared> = [3.0, 40.0, 700.0]
        .iter()
        .map(|&w| {
            let a = randc(&mut seed, 8, 7);
            let m = 8;
            let a = Mat::<c64>::from_fn(m, m, |i, j| match j < 7 {
                true => c64::new(a[(i, j)].re, a[(i, j)].im),
                false => c64::new(0.0, 0.0),
            });
            let ata = a.adjoint() * &a;
            Prepared {
                omega: w,
                a,
                ata,
                inv_scale: 1.0 / (1.0 + w.ln()),
            }
        })
        .collect();
    let mut fits = vec![
        (0, fit(&mut seed, 3, &[20.0], 0.4)),
        (3, fit(&mut seed, 2, &[5.0, 300.0], 0.3)),
    ];
    let (beta, tau) = (0.8, 0.05);
    let x = pack(&fits);
    let e = evaluate(&points, &fits, beta, tau, true);
    let h = 1e-6;
    // directions inside the family (symmetric S, antisymmetric Q): the
    // parameters are full matrices, the function only defined there
    for trial in 0..12 {
        let dir = pack(&[
            (0, fit(&mut seed, 3, &[20.0], 1.0)),
            (3, fit(&mut seed, 2, &[5.0, 300.0], 1.0)),
        ]);
        let at = |t: f64, fits: &mut Vec<(usize, MatrixGFit)>| {
            let xt: Vec<f64> = x.iter().zip(&dir).map(|(a, d)| a + t * d).collect();
            unpack(&xt, fits);
            evaluate(&points, fits, beta, tau, false).soft
        };
        let fd = (at(h, &mut fits) - at(-h, &mut fits)) / (2.0 * h);
        let an: f64 = e.grad.iter().zip(&dir).map(|(g, d)| g * d).sum();
        assert!(
            (fd - an).abs() <= 1e-6 * (1.0 + fd.abs()),
            "direction {trial}: fd {fd} analytic {an}"
        );
    }
}

/// At a single frequency a one-pole fit reaches every Hermitian Γ
/// (`b S` the real part, `Q₀ + e Q` the imaginary one), so the refined
/// fit must reach the pointwise optimum that the μ module's fixed-D bound
/// finds by its own search: at the level v of that bound and scale v²,
/// the refined ratio is 1 (a second algorithm; the soft maximum's final
/// temperature 1e-3 and the L-BFGS stopping bound the gap, 2e-3).
#[test]
fn refined_fit_reaches_the_pointwise_optimum() {
    let s = BlockStructure::new(vec![
        Block::RepeatedReal { size: 3 },
        Block::RepeatedReal { size: 2 },
        Block::Full { z_dim: 2, w_dim: 2 },
    ])
    .unwrap();
    let mut seed = 0x51_7cc1_b727_220a;
    let mut helped = 0;
    for trial in 0..5 {
        let a = randc(&mut seed, 7, 7);
        let opts = lti::mu::MuOptions::default();
        let v = lti::mu::mu_upper_fixed_d(&a, &s, &opts, None)
            .unwrap()
            .value;
        let pt = GridPoint {
            omega: 50.0,
            a: a.clone(),
            scale: v * v,
        };
        let zero = |n| MatrixGFit {
            poles: vec![80.0],
            skew0: DMatrix::zeros(n, n),
            sym: vec![DMatrix::zeros(n, n)],
            skew: vec![DMatrix::zeros(n, n)],
        };
        let mut fits = vec![(0, zero(3)), (3, zero(2))];
        let (before, after) = refine_matrix_g(&[pt], &mut fits, v, 300);
        assert!(after <= before);
        assert!(
            (after - 1.0).abs() < 2e-3,
            "trial {trial}: refined ratio {after} (from {before})"
        );
        if before > 1.01 {
            helped += 1;
        }
    }
    assert!(helped >= 3, "G mattered in only {helped}/5 trials");
}
