//! D-fit refinement: the analytic gradient of its objective, and constant
//! scalings refined to the pointwise diagonal bound of the μ module.

use crate::common::randc;
use lti::musyn::d_refinement::{
    evaluate, pack, prepare, refine_d_fits, unpack, DPoint, ScaledChannel,
};

/// Three channels (one scaling two rows and two columns, as a full block
/// does) of first and second order on a non-square N, beside unscaled
/// rows: the analytic gradient of the soft maximum against central
/// differences (O(h²) ≈ 1e-9 relative; a wrong sign or factor in the
/// module doc's formula is an O(1) error).
#[test]
fn gradient_matches_finite_differences() {
    let mut seed = 0x2545_f491_4f6c_dd1d;
    let points: Vec<DPoint> = [2.0, 30.0, 500.0]
        .iter()
        .map(|&w| DPoint {
            omega: w,
            n: randc(&mut seed, 7, 6),
            scale: 1.0 + w.ln(),
        })
        .collect();
    let pts = prepare(&points);
    let channels = vec![
        ScaledChannel {
            rows: vec![0, 1],
            cols: vec![0, 1],
            theta: vec![0.3, 2.0, 4.0],
        },
        ScaledChannel {
            rows: vec![2],
            cols: vec![2],
            theta: vec![-0.4, 1.0, 5.0, 3.0, 2.5],
        },
        ScaledChannel {
            rows: vec![3],
            cols: vec![3],
            theta: vec![0.1],
        },
    ];
    let tau = 0.05;
    let x = pack(&channels);
    let e = evaluate(&pts, &channels, tau, true);
    let h = 1e-6;
    for i in 0..x.len() {
        let at = |t: f64| {
            let mut xt = x.clone();
            xt[i] += t;
            let mut work = channels.clone();
            unpack(&xt, &mut work);
            evaluate(&pts, &work, tau, false).soft
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        assert!(
            (fd - e.grad[i]).abs() <= 1e-6 * (1.0 + fd.abs()),
            "parameter {i}: fd {fd} analytic {}",
            e.grad[i]
        );
    }
}

/// At one frequency, a constant scaling per channel reaches every
/// diagonal D, so refining from D = I must reach the pointwise optimum
/// of the diagonal complex bound `inf_D σ̄(D N D⁻¹)` that the μ module
/// finds by its own search (a second algorithm): at scale v² the refined
/// ratio is 1 within the last temperature's bias and the stopping rule
/// (2e-3), and it never goes below the bound.
#[test]
fn refined_constants_reach_the_pointwise_diagonal_bound() {
    use lti::mu::{Block, BlockStructure, MuOptions, UpperScalings};
    let s = BlockStructure::new(vec![
        Block::Full { z_dim: 1, w_dim: 1 },
        Block::Full { z_dim: 1, w_dim: 1 },
        Block::Full { z_dim: 1, w_dim: 1 },
        Block::Full { z_dim: 2, w_dim: 2 },
    ])
    .unwrap();
    let mut seed = 0x0bad_5eed_1234_5678;
    for trial in 0..5 {
        // rows of very different size: D = I is far from optimal
        let mut n = randc(&mut seed, 5, 5);
        for j in 0..5 {
            n[(0, j)] *= 20.0;
            n[(j, 2)] *= 0.05;
        }
        let opts = MuOptions {
            scalings: UpperScalings::Diagonal,
            ..MuOptions::default()
        };
        let v = lti::mu::mu_upper(&n, &s, &opts, None).unwrap().value;
        let pt = DPoint {
            omega: 10.0,
            n: n.clone(),
            scale: v * v,
        };
        // the last block is the unscaled one (the performance block's
        // role): the first three get a constant d each
        let mut chans: Vec<ScaledChannel> = (0..3)
            .map(|c| ScaledChannel {
                rows: vec![c],
                cols: vec![c],
                theta: vec![0.0],
            })
            .collect();
        let (before, after) =
            refine_d_fits(&[pt], &mut chans, (-20.0, 20.0), (&[1e-1, 1e-2, 1e-3], 300));
        assert!(
            before > 1.5,
            "trial {trial}: D = I already near optimal ({before})"
        );
        assert!(
            after >= 1.0 - 1e-9,
            "trial {trial}: below the bound: {after}"
        );
        assert!(
            after - 1.0 < 2e-3 * 2.0,
            "trial {trial}: refined ratio {after} (from {before})"
        );
    }
}
