//! Benchmark of `hinfsyn` (and the H∞ norm of its closed loop) on seeded,
//! random, lightly damped generalized plants of 36, 100 and 230 states, the
//! sizes of the default beam problem and of ne = 20 / 50 meshes.
//!
//! Plant family (`beam_like_plant(k, seed)`): k flexible modes, ζ = 1 %,
//! ω_i = ω₁·i² with ω₁ = 30 rad/s (Euler–Bernoulli-like spacing), written in
//! physical-like coordinates (displacement ~1e-6 m scale, velocity), random
//! modal input/output participation for 2 disturbances, 2 actuators, 2
//! sensors, 2 regulated deflections; first-order weights on the two errors
//! (W_e, 2 states) and on the two control signals (W_u high-pass, 2 states).
//! n = 2k + 4. Targets: 230 states in < 10 s; 36 states ≥ 5× faster
//! than SLICOT (that comparison runs in Python on the real beam:
//! `benches/hinfsyn_vs_slycot.py`).
//!
//! Run: `cargo bench -p lti --features bench --bench hinfsyn`.

use criterion::{criterion_main, Criterion};
use lti::hinfsyn::{hinfsyn, HinfOptions};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Seeded generalized plant with `2k + 4` states; inputs `[d1 d2 n1 n2 u1 u2]`,
/// outputs `[z_e1 z_e2 z_u1 z_u2 y1 y2]`.
pub fn beam_like_plant(k: usize, seed: u64) -> StateSpace {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 2 * k + 4;
    let (nd, nn, nu, ne, ny) = (2usize, 2usize, 2usize, 2usize, 2usize);
    let m = nd + nn + nu;
    let p = ne + nu + ny;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, m);
    let mut c = DMatrix::zeros(p, n);
    let mut d = DMatrix::zeros(p, m);
    let w1 = 30.0;
    let scale = 1e-6; // displacement states in metres
                      // Modal displacement responses e (regulated) and y (measured) as rows.
    let mut e_rows = DMatrix::zeros(ne, n);
    for i in 0..k {
        let w = w1 * ((i + 1) as f64).powi(2);
        let z = 0.01;
        let (xi, vi) = (2 * i, 2 * i + 1);
        // x = scale·q, v = q̇ (q modal coordinate): ẋ = scale·v, v̇ = −w²q − 2ζw v + f
        a[(xi, vi)] = scale;
        a[(vi, xi)] = -w * w / scale;
        a[(vi, vi)] = -2.0 * z * w;
        for j in 0..nd {
            b[(vi, j)] = rng.gen_range(-1.0..1.0) * w1;
        }
        for j in 0..nu {
            b[(vi, nd + nn + j)] = rng.gen_range(-1.0..1.0) * w1;
        }
        let decay = 1.0 / (1.0 + i as f64);
        for r in 0..ne {
            e_rows[(r, xi)] = rng.gen_range(-1.0..1.0) * decay * 1e3 / scale * 1e-3;
        }
        for r in 0..ny {
            c[(ne + nu + r, xi)] = rng.gen_range(-1.0..1.0) * decay / scale * 1e-3;
        }
    }
    // W_e: first-order low-pass 1/(s/ω_e + 1) with DC gain 10 on each error.
    let we = 50.0;
    for r in 0..ne {
        let s = 2 * k + r;
        a[(s, s)] = -we;
        for j in 0..n {
            a[(s, j)] += we * e_rows[(r, j)];
        }
        c[(r, s)] = 10.0;
    }
    // W_u: high-pass (s + 10)/(s + 1000)·0.1… as D = 0.1, state = 1 pole.
    for r in 0..nu {
        let s = 2 * k + ne + r;
        a[(s, s)] = -1000.0;
        b[(s, nd + nn + r)] = 1.0;
        c[(ne + r, s)] = -99.0;
        d[(ne + r, nd + nn + r)] = 0.1;
    }
    // Sensor noise W_n = 1e-3 (constant).
    for r in 0..ny {
        d[(ne + nu + r, nd + r)] = 1e-3;
    }
    StateSpace::new(a, b, c, d).unwrap()
}

fn bench(cr: &mut Criterion) {
    let opts = HinfOptions::default();
    for (k, label) in [(16usize, "36"), (48, "100"), (113, "230")] {
        let p = beam_like_plant(k, 42);
        // One timed, reported run (γ, iterations, verification) before criterion.
        let t0 = Instant::now();
        let r = hinfsyn(&p, 2, 2, &opts).expect("synthesis verifies");
        println!(
            "hinfsyn n={label}: gamma={:.6e} gamma_lower={:.6e} cl_norm={:.6e} iterations={} backoffs={} x_res={:.1e} y_res={:.1e} time={:.3}s",
            r.gamma,
            r.gamma_lower,
            r.info.closed_loop_norm.upper,
            r.iterations,
            r.info.backoffs,
            r.x_residual,
            r.y_residual,
            t0.elapsed().as_secs_f64()
        );
        let mut g = cr.benchmark_group(format!("hinfsyn_n{label}"));
        g.sample_size(10);
        g.bench_function("hinfsyn", |bch| {
            bch.iter(|| hinfsyn(&p, 2, 2, &opts).unwrap())
        });
        g.finish();
    }
}

// In a private module: `criterion_group!` defines an undocumented `pub fn`, which
// missing_docs (denied workspace-wide) would flag at the crate root.
mod group {
    criterion::criterion_group!(benches, super::bench);
}
criterion_main!(group::benches);
