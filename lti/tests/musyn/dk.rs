//! D-K iteration: the K-step's scaled plant against the pointwise D-scaled
//! loop, D-K without uncertainty against H∞ synthesis, the best controller
//! and its μ peak, and the stopping rule.

use crate::common::rng;
use lti::freqresp::log_grid;
use lti::hinfnorm::hinfnorm;
use lti::hinfsyn::{hinfsyn, HinfOptions};
use lti::mu::{freq_response, mu_sweep, Block, MuOptions, SweepControl, UpperScalings};
use lti::musyn::dk::{
    d_scaled, dk_iteration, extended_grid, scaled_plant, stalled, BlockG, ChannelScalings, DStep,
    DkIteration, DkOptions, DkSeconds, GScalings,
};
use lti::musyn::rational_fit::from_parameters;
use lti::musyn::{DkObserver, UncertainLft};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use std::sync::atomic::AtomicBool;

/// A stable system with `n` states, random B, C and D (entries in [−0.5, 0.5)).
fn random_stable(seed: &mut u64, n: usize, p: usize, m: usize) -> StateSpace {
    let a = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            -(1.0 + i as f64)
        } else {
            0.3 * rng(seed)
        }
    });
    let b = DMatrix::from_fn(n, m, |_, _| rng(seed));
    let c = DMatrix::from_fn(p, n, |_, _| rng(seed));
    let d = DMatrix::from_fn(p, m, |_, _| rng(seed));
    StateSpace::new(a, b, c, d).unwrap()
}

/// The rows `rows` and columns `cols` of `sys` as a system.
fn sub(sys: &StateSpace, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) -> StateSpace {
    let (nr, nc) = (rows.len(), cols.len());
    StateSpace::new(
        sys.a.clone(),
        sys.b.columns(cols.start, nc).into_owned(),
        sys.c.rows(rows.start, nr).into_owned(),
        sys.d.view((rows.start, cols.start), (nr, nc)).into_owned(),
    )
    .unwrap()
}

/// An uncertain LFT with the given blocks and one w, z, u and y each.
fn uncertain(seed: &mut u64, blocks: Vec<Block>) -> UncertainLft {
    let nzd: usize = blocks.iter().map(|b| b.z_dim()).sum();
    let nwd: usize = blocks.iter().map(|b| b.w_dim()).sum();
    let system = random_stable(seed, 5, nzd + 2, nwd + 2);
    let nominal = sub(&system, nzd..nzd + 2, nwd..nwd + 2);
    UncertainLft {
        system,
        blocks,
        nominal,
        nw: 1,
        nz: 1,
        nu: 1,
        ny: 1,
    }
}

struct Quiet;
impl DkObserver for Quiet {}

/// The K-step's plant realises the D-scaled loop: closing `P_D` with a
/// controller gives, at every frequency, `diag(D_z, I)/β · N · diag(D_w⁻¹, I)`
/// of the unscaled loop `N` computed pointwise from the fitted `d(jω)`
/// (two independent routes: state-space series products against complex
/// matrix products). Agreement to 1e-10 relative: both are a few products
/// of well-conditioned factors.
#[test]
fn scaled_plant_closes_to_the_pointwise_d_scaled_loop() {
    let mut seed = 0x9e37_79b9_7f4a_7c15;
    let up = uncertain(
        &mut seed,
        vec![
            Block::RepeatedReal { size: 2 },
            Block::Full { z_dim: 1, w_dim: 2 },
        ],
    );
    let first_order = |k: f64, z: f64, p: f64| from_parameters(&[k.ln(), z.ln(), p.ln()]);
    let ds: ChannelScalings = vec![
        vec![first_order(2.0, 1.0, 10.0), first_order(0.5, 3.0, 0.3)],
        vec![first_order(1.5, 0.2, 2.0)],
    ];
    let gs: GScalings = vec![
        BlockG::Channels(vec![None, None]),
        BlockG::Channels(vec![None]),
    ];
    let k = random_stable(&mut seed, 2, 1, 1);
    for beta in [1.0, 0.7] {
        let pd = scaled_plant(&up, (&ds, &gs), beta).unwrap();
        let scaled_loop = pd.lft(&k, up.nu, up.ny).unwrap();
        let n = up.closed_loop(&k).unwrap();
        for w in [0.01, 0.4, 3.0, 25.0, 400.0] {
            let got = freq_response(&scaled_loop, w).unwrap();
            let want = d_scaled(&up, &ds, w, &freq_response(&n, w).unwrap(), beta);
            let err = (&got - &want).norm() / want.norm();
            assert!(err < 1e-10, "β {beta}, ω {w}: relative difference {err}");
        }
    }
}

fn options(omega: Vec<f64>) -> DkOptions {
    DkOptions {
        max_iterations: 3,
        fit_order: 2,
        min_improvement: 1e-3,
        patience: 1,
        omega,
        gamma_tol: 1e-4,
        mu: MuOptions::default(),
        d_step: DStep::Complex,
        g_fit_order: 0,
    }
}

/// Without uncertainty blocks, robust performance is nominal performance
/// (μ of one full block is σ̄) and D-K is plain H∞ synthesis: from the
/// H∞-optimal controller the objective is its closed loop's H∞ norm,
/// sampled on the grid (so at most the norm that `hinfnorm`'s Hamiltonian
/// method gives, and within the grid's sampling loss of it), and no later
/// K-step can beat the optimal γ by more than the synthesis tolerance.
#[test]
fn without_uncertainty_dk_is_hinf_synthesis() {
    let mut seed = 0x1234_5678_9abc_def1;
    let up = uncertain(&mut seed, Vec::new());
    let opt = hinfsyn(
        &up.nominal,
        up.ny,
        up.nu,
        &HinfOptions {
            gamma_rel_tol: 1e-6,
            ..Default::default()
        },
    )
    .unwrap();
    let norm = hinfnorm(&up.nominal.lft(&opt.controller, 1, 1).unwrap()).unwrap();
    let omega = log_grid(1e-2, 1e3, 200);
    let cancel = AtomicBool::new(false);
    let run = dk_iteration(
        &up,
        &opt.controller,
        &options(omega),
        &Quiet,
        &cancel,
        false,
    )
    .unwrap();
    let it0 = &run.result.iterations[0];
    assert!(
        (it0.gamma - norm.value).abs() <= 1e-9 * norm.value,
        "{} vs {}",
        it0.gamma,
        norm.value
    );
    assert!(
        it0.mu_peak <= norm.value * (1.0 + 1e-9),
        "{} above {}",
        it0.mu_peak,
        norm.value
    );
    // 200 points over 5 decades plus the extension: a peak of the loop's
    // smooth response is missed by well under 1 %
    assert!(
        it0.mu_peak >= 0.99 * norm.value,
        "{} far below {}",
        it0.mu_peak,
        norm.value
    );
    for it in &run.result.iterations[1..] {
        assert!(
            it.gamma >= opt.gamma * (1.0 - 1e-3),
            "iteration {}: γ {} below the optimum {}",
            it.iteration,
            it.gamma,
            opt.gamma
        );
    }
}

/// With uncertainty, the controller returned is the one with the lowest
/// objective of the iterations reported, that objective recomputed by a
/// fresh μ sweep of its closed loop on the D-step's grid is the same
/// number, and a K-step on the fitted scalings promises a γ no larger
/// than the scaled loop it starts from (up to the synthesis tolerance).
#[test]
fn the_best_controller_is_kept_and_its_objective_is_its_mu_peak() {
    let mut seed = 0x0dd_ba11_cafe_f00d;
    let up = uncertain(
        &mut seed,
        vec![
            Block::Full { z_dim: 1, w_dim: 1 },
            Block::RepeatedComplex { size: 2 },
        ],
    );
    let k0 = hinfsyn(&up.nominal, 1, 1, &Default::default())
        .unwrap()
        .controller;
    let opts = DkOptions {
        patience: 3,
        ..options(log_grid(1e-2, 1e3, 60))
    };
    let run = dk_iteration(&up, &k0, &opts, &Quiet, &AtomicBool::new(false), false).unwrap();
    let r = &run.result;
    let lowest = r
        .iterations
        .iter()
        .map(|i| i.mu_peak)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(r.mu_peak, lowest);
    assert_eq!(r.iterations[r.best].mu_peak, r.mu_peak);
    let mu = MuOptions {
        scalings: UpperScalings::Diagonal,
        lower_bound: false,
        ..MuOptions::default()
    };
    let s = up.rp_structure().unwrap().complexified();
    let sw = mu_sweep(
        &up.closed_loop(&r.controller).unwrap(),
        &s,
        &extended_grid(&opts.omega),
        &mu,
        &SweepControl {
            progress: None,
            cancel: None,
        },
    )
    .unwrap();
    assert!(
        (sw.peak_upper() - r.mu_peak).abs() <= 1e-12 * r.mu_peak,
        "{} vs {}",
        sw.peak_upper(),
        r.mu_peak
    );
    for it in &r.iterations[1..] {
        assert!(
            it.gamma <= it.fit_scaled_peak * (1.0 + 1e-3),
            "iteration {}: γ {} above the scaled start {}",
            it.iteration,
            it.gamma,
            it.fit_scaled_peak
        );
    }
}

fn record(mu_peak: f64) -> DkIteration {
    DkIteration {
        iteration: 0,
        gamma: 0.0,
        mu_peak,
        mu_peak_hz: 0.0,
        controller_order: 0,
        fit_log_error: 0.0,
        fit_scaled_peak: 0.0,
        fit_passes: 0,
        scaled_peak_hz: None,
        seconds: DkSeconds::default(),
    }
}

/// The stopping rule: stalled when the best of the last `patience`
/// iterations is not `min_improvement` below the best before them.
#[test]
fn stalls_when_the_recent_best_does_not_improve_enough() {
    let its: Vec<DkIteration> = [2.0, 1.0, 0.995].into_iter().map(record).collect();
    assert!(
        !stalled(&its[..1], 1, 0.01),
        "never before patience K-steps"
    );
    assert!(!stalled(&its[..2], 1, 0.01), "2.0 → 1.0 improves");
    assert!(stalled(&its, 1, 0.01), "1.0 → 0.995 is under 1 %");
    assert!(!stalled(&its, 1, 0.001), "but over 0.1 %");
    assert!(
        !stalled(&its, 2, 0.01),
        "the last two hold the improving step"
    );
    let worse: Vec<DkIteration> = [1.0, 1.2, 0.9].into_iter().map(record).collect();
    assert!(stalled(&worse[..2], 1, 0.0));
    assert!(
        !stalled(&worse, 2, 0.05),
        "patience 2 lets 1.2 be followed by 0.9"
    );
}
