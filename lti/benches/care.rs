//! CARE benchmark at the sizes of the H∞ γ-iteration (n = 36, 100, 230 states,
//! Hamiltonians 72 … 460): a lightly damped (ζ = 1 %) modal beam-like A with
//! ω from 10 to ~1e4 rad/s, H∞-type indefinite G = B2B2ᵀ − γ⁻²B1B1ᵀ, Q = CᵀC.
//! Also times the Schur form alone, to see where the time goes.

use criterion::{criterion_main, BenchmarkId, Criterion};
use lti::riccati::solve_care;
use lti::schur::real_schur;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn problem(n: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    let mut a = DMatrix::zeros(n, n);
    let modes = n / 2;
    for k in 0..modes {
        let w = 10.0 * (1e3f64).powf(k as f64 / modes.max(1) as f64);
        a[(2 * k, 2 * k + 1)] = w;
        a[(2 * k + 1, 2 * k)] = -w;
        a[(2 * k + 1, 2 * k + 1)] = -2.0 * 0.01 * w;
    }
    if n % 2 == 1 {
        a[(n - 1, n - 1)] = -1.0;
    }
    let b1 = DMatrix::from_fn(n, 3, |_, _| rng.gen_range(-1.0..1.0));
    let b2 = DMatrix::from_fn(n, 2, |_, _| rng.gen_range(-1.0..1.0));
    let c1 = DMatrix::from_fn(3, n, |_, _| rng.gen_range(-1.0..1.0));
    let gamma = 50.0;
    let g = &b2 * b2.transpose() - &b1 * b1.transpose() / (gamma * gamma);
    let q = c1.transpose() * &c1;
    (a, g, q)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("care");
    group.sample_size(10);
    for &n in &[36usize, 100, 230] {
        let (a, g, q) = problem(n);
        let s = solve_care(&a, &g, &q).expect("benchmark CARE solvable");
        println!(
            "n = {n}: residual {:.2e}, Newton steps {}",
            s.residual_rel, s.newton_steps
        );
        group.bench_with_input(BenchmarkId::new("solve_care", n), &n, |bch, _| {
            bch.iter(|| solve_care(&a, &g, &q).unwrap())
        });
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&a);
        h.view_mut((0, n), (n, n)).copy_from(&(-&g));
        h.view_mut((n, 0), (n, n)).copy_from(&(-&q));
        h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
        group.bench_with_input(
            BenchmarkId::new("real_schur_hamiltonian", n),
            &n,
            |bch, _| bch.iter(|| real_schur(&h).unwrap()),
        );
    }
    group.finish();
}

// In a private module: `criterion_group!` defines an undocumented `pub fn`, which
// missing_docs (denied workspace-wide) would flag at the crate root.
mod group {
    criterion::criterion_group!(benches, super::bench);
}
criterion_main!(group::benches);
