//! Structured singular value: bounds against independent truths.
//!
//! Truths used: μ = σ̄(M) for one full block; μ = ρ(M) for one repeated
//! complex scalar; μ = Σ |uᵢ||vᵢ| for a rank-one M = u v* with complex blocks;
//! exactness of the D upper bound for ≤ 3 full complex blocks (so the power
//! iteration lower bound must meet it); the bounds' invariance under the
//! structure's scalings; and a Monte-Carlo check that random structured
//! perturbations of norm < 1/μ_peak never destabilize the loop.

use lti::freqresp::log_grid;
mod deflation;
mod upper;

use lti::mu::{
    freq_response, mu_bounds, mu_sweep, mu_upper, sigma_max, sigma_min, spectral_radius, Block,
    BlockStructure, CMatrix, MuError, MuOptions, SweepControl, UpperScalings,
};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn randc(rng: &mut ChaCha8Rng, r: usize, c: usize) -> CMatrix {
    CMatrix::from_fn(r, c, |_, _| {
        Complex64::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0))
    })
}

fn unitary(rng: &mut ChaCha8Rng, n: usize) -> CMatrix {
    randc(rng, n, n).qr().q()
}

/// Relative tolerance of a bound that is the optimum of a smoothed descent:
/// the final temperature is 1e-6·λ_max, so the exact σ̄ at the returned
/// scalings is within ~1e-6 of the optimum plus the descent's stopping error.
/// 1e-3 is loose against that and tight against any real algorithmic defect.
const REL: f64 = 1e-3;

#[test]
fn one_full_block_is_max_singular_value() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for &(r, c) in &[(3, 3), (2, 4), (5, 2)] {
        let m = randc(&mut rng, r, c);
        let s = BlockStructure::full(r, c).unwrap();
        let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
        let sv = sigma_max(&m);
        // Upper bound: D is a scalar here, so σ̄(M) exactly (round-off only).
        assert!(
            (b.upper.value - sv).abs() <= 1e-12 * sv,
            "{} vs {}",
            b.upper.value,
            sv
        );
        // Lower bound: the power iteration finds the top singular pair.
        assert!(
            (b.lower.value - sv).abs() <= 1e-9 * sv,
            "{} vs {}",
            b.lower.value,
            sv
        );
        // The worst Δ is singular-making and of norm 1/μ.
        assert!(b.lower.residual < 1e-10, "residual {}", b.lower.residual);
        assert!((s.delta_norm(&b.lower.delta) - 1.0 / sv).abs() < 1e-10 / sv);
    }
}

#[test]
fn one_repeated_complex_scalar_is_spectral_radius() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for n in [2, 3, 5] {
        let m = randc(&mut rng, n, n);
        let s = BlockStructure::new(vec![Block::RepeatedComplex { size: n }]).unwrap();
        let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
        let rho = spectral_radius(&m).unwrap();
        // Lower bound: any eigenvalue gives a valid Δ = e^{-jθ}/|λ|; the power
        // iteration should reach the dominant one (ρ up to round-off).
        assert!(
            (b.lower.value - rho).abs() <= 1e-8 * rho,
            "lower {} rho {}",
            b.lower.value,
            rho
        );
        // Upper bound: inf_D σ̄(D M D⁻¹) = ρ(M) (approached by the diagonalizing D).
        assert!(b.upper.value >= rho * (1.0 - 1e-12));
        assert!(
            b.upper.value <= rho * (1.0 + REL),
            "upper {} rho {}",
            b.upper.value,
            rho
        );
    }
}

/// A repeated real scalar `δ I` makes `I − δM` singular exactly at `δ = 1/λ`
/// for the real eigenvalues λ of M, so its μ is the largest |λ| among them.
/// Here M is rank-deficient (three nonzero eigenvalues on 6 channels, the
/// rank structure of a loop seen through parametric uncertainty) beside a
/// decoupled 1×1 complex block of smaller gain: the lower bound must find
/// the real eigenvalue through the phase search at the rank of M, with a
/// destabilizing Δ verified on the full matrix.
#[test]
fn rank_deficient_mixed_problem_finds_the_largest_real_eigenvalue() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for (trial, eigs) in [[2.5, -0.7, 1.1], [-1.9, 0.4, 1.2], [0.8, -3.1, 0.2]]
        .iter()
        .enumerate()
    {
        let v = randc(&mut rng, 6, 6);
        let vinv = v.clone().try_inverse().unwrap();
        let lam = CMatrix::from_fn(6, 6, |i, j| {
            let l = if i == j && i < 3 { eigs[i] } else { 0.0 };
            Complex64::new(l, 0.0)
        });
        let mr = &v * lam * vinv;
        let mut m = CMatrix::zeros(7, 7);
        m.view_mut((0, 0), (6, 6)).copy_from(&mr);
        m[(6, 6)] = Complex64::new(0.0, 0.6);
        let s = BlockStructure::new(vec![
            Block::RepeatedReal { size: 6 },
            Block::Full { z_dim: 1, w_dim: 1 },
        ])
        .unwrap();
        let truth = eigs.iter().fold(0.6f64, |a, l: &f64| a.max(l.abs()));
        let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
        assert!(
            (b.lower.value - truth).abs() <= 1e-9 * truth,
            "trial {trial}: lower {} vs mu {truth}",
            b.lower.value
        );
        assert!(b.lower.residual < 1e-9, "residual {}", b.lower.residual);
        assert!(b.upper.value >= truth * (1.0 - 1e-9));
    }
}

#[test]
fn rank_one_matrix_with_complex_blocks_has_closed_form() {
    // μ(u v*) = Σ |uᵢ| |vᵢ| for complex (scalar or full) blocks.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let blocks = vec![
        Block::Full { z_dim: 1, w_dim: 1 },
        Block::Full { z_dim: 2, w_dim: 1 },
        Block::Full { z_dim: 1, w_dim: 2 },
        Block::Full { z_dim: 2, w_dim: 2 },
        Block::Full { z_dim: 1, w_dim: 1 },
    ];
    let s = BlockStructure::new(blocks).unwrap();
    let u = randc(&mut rng, s.z_dim(), 1);
    let v = randc(&mut rng, s.w_dim(), 1);
    let m = &u * v.adjoint();
    let mut truth = 0.0;
    for (b, (z, w)) in s.blocks().iter().zip(s.offsets()) {
        truth += u.rows(z, b.z_dim()).norm() * v.rows(w, b.w_dim()).norm();
    }
    let bd = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
    assert!(
        (bd.lower.value - truth).abs() <= 1e-8 * truth,
        "lower {} truth {}",
        bd.lower.value,
        truth
    );
    assert!(bd.upper.value >= truth * (1.0 - 1e-9));
    assert!(
        bd.upper.value <= truth * (1.0 + REL),
        "upper {} truth {}",
        bd.upper.value,
        truth
    );
}

#[test]
fn bounds_coincide_for_up_to_three_full_blocks() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let cases = [
        vec![
            Block::Full { z_dim: 2, w_dim: 2 },
            Block::Full { z_dim: 1, w_dim: 1 },
        ],
        vec![
            Block::Full { z_dim: 1, w_dim: 1 },
            Block::Full { z_dim: 1, w_dim: 1 },
            Block::Full { z_dim: 1, w_dim: 1 },
        ],
        vec![
            Block::Full { z_dim: 2, w_dim: 1 },
            Block::Full { z_dim: 1, w_dim: 3 },
            Block::Full { z_dim: 2, w_dim: 2 },
        ],
    ];
    for (k, blocks) in cases.iter().enumerate() {
        for trial in 0..4 {
            let s = BlockStructure::new(blocks.clone()).unwrap();
            let m = randc(&mut rng, s.z_dim(), s.w_dim());
            let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
            let gap = (b.upper.value - b.lower.value) / b.upper.value;
            assert!(
                gap >= -1e-9,
                "case {k}/{trial}: lower {} > upper {}",
                b.lower.value,
                b.upper.value
            );
            assert!(
                gap <= 5.0 * REL,
                "case {k}/{trial}: lower {} upper {} gap {gap}",
                b.lower.value,
                b.upper.value
            );
            assert!(b.lower.residual < 1e-9);
        }
    }
}

fn random_structure(rng: &mut ChaCha8Rng) -> BlockStructure {
    let nb = rng.gen_range(1..=4);
    let blocks = (0..nb)
        .map(|_| match rng.gen_range(0..3) {
            0 => Block::RepeatedReal {
                size: rng.gen_range(1..=2),
            },
            1 => Block::RepeatedComplex {
                size: rng.gen_range(1..=2),
            },
            _ => Block::Full {
                z_dim: rng.gen_range(1..=2),
                w_dim: rng.gen_range(1..=2),
            },
        })
        .collect();
    BlockStructure::new(blocks).unwrap()
}

#[test]
fn lower_never_exceeds_upper_on_random_mixed_problems() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for trial in 0..25 {
        let s = random_structure(&mut rng);
        let m = randc(&mut rng, s.z_dim(), s.w_dim());
        let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
        // Both are certificates, so lower ≤ μ ≤ upper up to round-off.
        assert!(
            b.lower.value <= b.upper.value * (1.0 + 1e-9),
            "trial {trial} {s:?}: lower {} upper {}",
            b.lower.value,
            b.upper.value
        );
        // The complex relaxation bounds the mixed problem from above.
        let cplx = mu_bounds(&m, &s.complexified(), &MuOptions::default()).unwrap();
        assert!(b.lower.value <= cplx.upper.value * (1.0 + 1e-9));
        if b.lower.value > 0.0 {
            assert!(
                b.lower.residual < 1e-8,
                "trial {trial}: residual {}",
                b.lower.residual
            );
            // Δ is in the structure: real blocks real.
            for (blk, (z, w)) in s.blocks().iter().zip(s.offsets()) {
                if let Block::RepeatedReal { size } = blk {
                    let d = b.lower.delta.view((w, z), (*size, *size));
                    assert!(d.iter().all(|x| x.im.abs() < 1e-12));
                }
            }
        }
    }
}

#[test]
fn scaling_families_are_ordered_and_all_certify() {
    // Each family is a subset of the next: Scalar ⊂ Diagonal ⊂ full D ⊂ (D, G).
    // Their optimal bounds must be ordered the same way (within the descent's
    // stopping error REL), and every one must stay above the lower bound. The
    // mixed bound must never exceed the complex full-D bound: it starts there.
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let opts = |scalings| MuOptions {
        scalings,
        ..MuOptions::default()
    };
    let mut strictly_better = 0;
    for trial in 0..20 {
        let s = loop {
            let s = random_structure(&mut rng);
            if s.has_real() {
                break s;
            }
        };
        let m = randc(&mut rng, s.z_dim(), s.w_dim());
        let lower = mu_bounds(&m, &s, &MuOptions::default())
            .unwrap()
            .lower
            .value;
        let c = s.complexified();
        let up = |st: &BlockStructure, k| lti::mu::mu_upper(&m, st, &opts(k), None).unwrap().value;
        let mixed = up(&s, UpperScalings::Mixed);
        let diag_d_full_g = up(&s, UpperScalings::DiagonalDFullG);
        let diag_mixed = up(&s, UpperScalings::DiagonalMixed);
        let full = up(&c, UpperScalings::Mixed);
        // DiagonalMixed ⊂ DiagonalDFullG ⊂ Mixed
        assert!(
            mixed <= diag_d_full_g * (1.0 + REL) && diag_d_full_g <= diag_mixed * (1.0 + REL),
            "trial {trial}: mixed {mixed}, diagonal D full G {diag_d_full_g}, diagonal {diag_mixed}"
        );
        let diag = up(&c, UpperScalings::Diagonal);
        let scalar = up(&c, UpperScalings::Scalar);
        assert!(
            mixed <= full * (1.0 + 1e-12),
            "trial {trial}: mixed {mixed} > complex {full}"
        );
        assert!(
            full <= diag * (1.0 + REL),
            "trial {trial}: full {full} > diagonal {diag}"
        );
        assert!(
            diag <= scalar * (1.0 + REL),
            "trial {trial}: diagonal {diag} > scalar {scalar}"
        );
        assert!(
            lower <= mixed * (1.0 + 1e-9),
            "trial {trial}: lower {lower} > {mixed}"
        );
        if mixed < full * (1.0 - 1e-3) {
            strictly_better += 1;
        }
    }
    // G-scaling must actually help on real blocks in a good share of cases.
    assert!(
        strictly_better >= 5,
        "G helped only {strictly_better}/20 times"
    );
}

/// A random element of the scaling set: Dᵢ invertible for scalar blocks,
/// dᵢ I for full blocks (left: z side; right: w side).
fn structured_scaling(rng: &mut ChaCha8Rng, s: &BlockStructure) -> (CMatrix, CMatrix) {
    let (mut dl, mut dr) = (
        CMatrix::zeros(s.z_dim(), s.z_dim()),
        CMatrix::zeros(s.w_dim(), s.w_dim()),
    );
    for (b, (z, w)) in s.blocks().iter().zip(s.offsets()) {
        match b {
            Block::Full { z_dim, w_dim } => {
                let d = rng.gen_range(0.2..5.0);
                dl.view_mut((z, z), (*z_dim, *z_dim))
                    .fill_diagonal(Complex64::new(d, 0.0));
                dr.view_mut((w, w), (*w_dim, *w_dim))
                    .fill_diagonal(Complex64::new(d, 0.0));
            }
            Block::RepeatedComplex { size } | Block::RepeatedReal { size } => {
                let k = *size;
                let d = randc(rng, k, k) + CMatrix::identity(k, k) * Complex64::new(2.0, 0.0);
                dl.view_mut((z, z), (k, k)).copy_from(&d);
                dr.view_mut((w, w), (k, k)).copy_from(&d);
            }
        }
    }
    (dl, dr)
}

#[test]
fn bounds_are_invariant_under_structured_scalings_and_rotations() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let s = BlockStructure::new(vec![
        Block::RepeatedComplex { size: 2 },
        Block::Full { z_dim: 2, w_dim: 1 },
        Block::Full { z_dim: 1, w_dim: 1 },
    ])
    .unwrap();
    let m = randc(&mut rng, s.z_dim(), s.w_dim());
    let base = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
    let (dl, dr) = structured_scaling(&mut rng, &s);
    let scaled = &dl * &m * dr.clone().try_inverse().unwrap();
    // Q in the structure with Q*Q = I: e^{jθ}I for the scalar, unitary for full blocks.
    let mut q = CMatrix::zeros(s.w_dim(), s.w_dim());
    q.view_mut((0, 0), (2, 2))
        .fill_diagonal(Complex64::from_polar(1.0, 0.7));
    q[(2, 2)] = Complex64::from_polar(1.0, -1.9);
    q[(3, 3)] = Complex64::from_polar(1.0, 2.4);
    let rotated = &m * &q;
    // The full blocks' z side may be rotated too: M ← U M with U unitary per block.
    let mut u = CMatrix::identity(s.z_dim(), s.z_dim());
    u.view_mut((2, 2), (2, 2)).copy_from(&unitary(&mut rng, 2));
    let rotated2 = &u * &m;
    for (name, mm) in [("DMD⁻¹", scaled), ("MQ", rotated), ("UM", rotated2)] {
        let b = mu_bounds(&mm, &s, &MuOptions::default()).unwrap();
        let rel_u = (b.upper.value - base.upper.value).abs() / base.upper.value;
        let rel_l = (b.lower.value - base.lower.value).abs() / base.lower.value;
        assert!(
            rel_u <= 2.0 * REL,
            "{name}: upper {} vs {}",
            b.upper.value,
            base.upper.value
        );
        assert!(
            rel_l <= 2.0 * REL,
            "{name}: lower {} vs {}",
            b.lower.value,
            base.lower.value
        );
    }
}

/// A stable random system with lightly damped modes (2x2 blocks).
fn random_stable_system(rng: &mut ChaCha8Rng, nmodes: usize, p: usize, m: usize) -> StateSpace {
    let n = 2 * nmodes;
    let mut a = DMatrix::zeros(n, n);
    for k in 0..nmodes {
        let w = rng.gen_range(0.5..10.0);
        let z = rng.gen_range(0.05..0.3);
        a[(2 * k, 2 * k + 1)] = 1.0;
        a[(2 * k + 1, 2 * k)] = -w * w;
        a[(2 * k + 1, 2 * k + 1)] = -2.0 * z * w;
    }
    let b = DMatrix::from_fn(n, m, |_, _| rng.gen_range(-1.0..1.0));
    let c = DMatrix::from_fn(p, n, |_, _| rng.gen_range(-1.0..1.0));
    let d = DMatrix::from_fn(p, m, |_, _| rng.gen_range(-0.2..0.2));
    StateSpace::new(a, b, c, d).unwrap()
}

fn closed_loop_max_real_pole(sys: &StateSpace, delta: &CMatrix) -> f64 {
    let to_c = |x: &DMatrix<f64>| x.map(|v| Complex64::new(v, 0.0));
    let (a, b, c, d) = (to_c(&sys.a), to_c(&sys.b), to_c(&sys.c), to_c(&sys.d));
    let p = d.nrows();
    let x = (CMatrix::identity(p, p) - &d * delta)
        .try_inverse()
        .unwrap();
    let acl = &a + &b * delta * x * &c;
    let s = acl.schur();
    let (_, t) = s.unpack();
    (0..t.nrows())
        .map(|i| t[(i, i)].re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn monte_carlo_never_destabilizes_below_the_mu_peak() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let s = BlockStructure::new(vec![
        Block::RepeatedReal { size: 1 },
        Block::RepeatedComplex { size: 1 },
        Block::Full { z_dim: 1, w_dim: 1 },
    ])
    .unwrap();
    let sys = random_stable_system(&mut rng, 3, s.z_dim(), s.w_dim());
    let grid = log_grid(0.05, 100.0, 300);
    let sw = mu_sweep(
        &sys,
        &s,
        &grid,
        &MuOptions::default(),
        &SweepControl::default(),
    )
    .unwrap();
    // Without the lower bound (what a D-K D-step asks for) the upper bounds
    // and their certificates are the same computation, so they are equal
    // bit for bit, and the lower bound is the trivial 0.
    let upper_only = mu_sweep(
        &sys,
        &s,
        &grid,
        &MuOptions {
            lower_bound: false,
            ..MuOptions::default()
        },
        &SweepControl::default(),
    )
    .unwrap();
    assert_eq!(upper_only.upper, sw.upper);
    assert_eq!(upper_only.scalings, sw.scalings);
    assert!(upper_only.lower.iter().all(|&l| l == 0.0) && upper_only.worst_lower == 0.0);
    let peak = sw.peak_upper();
    assert!(sw
        .lower
        .iter()
        .zip(&sw.upper)
        .all(|(l, u)| *l <= u * (1.0 + 1e-9)));
    // Scale the loop so that the μ peak is 0.8: the grid misses at most a few
    // percent of a resonance peak with ζ ≥ 0.05 at 300 points per 3.3 decades
    // (spacing 2.6 %, half-power width 2ζ ≥ 10 %), so 0.8 is safely below 1.
    let k = 0.8 / peak;
    let scaled = StateSpace::new(
        sys.a.clone(),
        sys.b.clone() * k,
        sys.c.clone(),
        sys.d.clone() * k,
    )
    .unwrap();
    for _ in 0..400 {
        let parts = vec![
            CMatrix::from_element(1, 1, Complex64::new(rng.gen_range(-1.0..1.0), 0.0)),
            CMatrix::from_element(
                1,
                1,
                Complex64::from_polar(rng.gen_range(0.0..1.0), rng.gen_range(0.0..6.3)),
            ),
            CMatrix::from_element(
                1,
                1,
                Complex64::from_polar(rng.gen_range(0.0..1.0), rng.gen_range(0.0..6.3)),
            ),
        ];
        let delta = s.assemble(&parts).unwrap();
        assert!(
            closed_loop_max_real_pole(&scaled, &delta) < 0.0,
            "stable loop destabilized"
        );
    }
    // The worst-case Δ from the lower bound puts a closed-loop pole on the
    // imaginary axis at its frequency (unscaled system).
    if sw.worst_lower > 0.0 {
        let m = freq_response(&sys, sw.worst_omega).unwrap();
        let i = CMatrix::identity(m.nrows(), m.nrows());
        assert!(sigma_min(&(i - &m * &sw.worst_delta)) < 1e-8);
        let re = closed_loop_max_real_pole(&sys, &sw.worst_delta);
        assert!(
            re.abs() < 1e-6 * sw.worst_omega.max(1.0),
            "max Re pole {re}"
        );
    }
}

#[test]
fn siso_sweep_with_one_full_block_is_the_gain() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let c = DMatrix::from_row_slice(1, 2, &[4.0, 0.0]);
    let d = DMatrix::zeros(1, 1);
    let sys = StateSpace::new(a, b, c, d).unwrap();
    let s = BlockStructure::full(1, 1).unwrap();
    let grid = log_grid(0.1, 10.0, 41);
    let sw = mu_sweep(
        &sys,
        &s,
        &grid,
        &MuOptions::default(),
        &SweepControl::default(),
    )
    .unwrap();
    for (k, w) in grid.iter().enumerate() {
        // |G(jω)| = 4 / |4 − ω² + 0.4 jω|
        let g = 4.0 / Complex64::new(4.0 - w * w, 0.4 * w).norm();
        assert!((sw.upper[k] - g).abs() < 1e-12 * g && (sw.lower[k] - g).abs() < 1e-9 * g);
    }
    assert!(mu_sweep(
        &sys,
        &s,
        &[],
        &MuOptions::default(),
        &SweepControl::default()
    )
    .is_err());
}

/// The exact mixed μ of a rank-one `M = a b*` with scalar blocks (size 1):
/// `det(I − a b* Δ) = 1 − Σ δᵢ zᵢ` with `zᵢ = conj(bᵢ) aᵢ`, and (Young; Chen,
/// Fan & Nett) `μ = min over real x of Σ_real |Re zᵢ + x Im zᵢ| + √(1+x²)
/// Σ_complex |zᵢ|`, a convex function of x, minimised here by golden
/// section to 1e-12 — an argument independent of any scaling.
fn rank_one_mixed_mu(z: &[Complex64], real: &[bool]) -> f64 {
    let f = |x: f64| -> f64 {
        z.iter()
            .zip(real)
            .map(|(zi, &r)| {
                if r {
                    (zi.re + x * zi.im).abs()
                } else {
                    (1.0 + x * x).sqrt() * zi.norm()
                }
            })
            .sum()
    };
    // all breakpoints lie within the span of the −Re/Im ratios
    let span = z
        .iter()
        .filter(|zi| zi.im != 0.0)
        .map(|zi| (zi.re / zi.im).abs())
        .fold(1.0, f64::max)
        * 2.0;
    let (mut lo, mut hi) = (-span, span);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..300 {
        let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if f(a) < f(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    f(0.5 * (lo + hi))
}

#[test]
fn rank_one_matrix_with_real_and_complex_scalars_has_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for trial in 0..6 {
        let real: Vec<bool> = (0..4).map(|i| i != 2 || trial % 2 == 0).collect();
        let blocks: Vec<Block> = real
            .iter()
            .map(|&r| {
                if r {
                    Block::RepeatedReal { size: 1 }
                } else {
                    Block::RepeatedComplex { size: 1 }
                }
            })
            .collect();
        let s = BlockStructure::new(blocks).unwrap();
        let a = randc(&mut rng, 4, 1);
        let b = randc(&mut rng, 4, 1);
        let m = &a * b.adjoint();
        let z: Vec<Complex64> = (0..4).map(|i| b[(i, 0)].conj() * a[(i, 0)]).collect();
        let truth = rank_one_mixed_mu(&z, &real);
        let bd = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
        // The bound is a certificate: never below μ (round-off only).
        assert!(
            bd.upper.value >= truth * (1.0 - 1e-9),
            "trial {trial}: upper {} < mu {truth}",
            bd.upper.value
        );
        // For rank one the D,G bound equals μ; the smoothed search stops at
        // the final temperature 1e-3·λ (bias ≤ τ log n / 2 ≈ 0.07 %) plus
        // its stopping error: 1 % is the analysis's own tolerance.
        assert!(
            bd.upper.value <= truth * 1.01,
            "trial {trial}: upper {} vs mu {truth}",
            bd.upper.value
        );
        assert!(bd.lower.value <= truth * (1.0 + 1e-9));
    }
}

/// `H(D, G') = A*A + j(G'A − A*G')` with `A = D M D⁻¹` from the returned
/// scalings, its largest eigenvalue by nalgebra's Hermitian solver: the
/// bound recomputed independently of the optimiser (and of the deflation and
/// lifting it may have used).
fn recompute_bound(m: &CMatrix, s: &BlockStructure, sc: &lti::mu::Scalings) -> f64 {
    // pad: the scalings are in padded coordinates
    let n: usize = sc.d.iter().map(|d| d.nrows()).sum();
    let mut mp = CMatrix::zeros(n, n);
    let mut po = Vec::new();
    let mut at = 0;
    for d in &sc.d {
        po.push(at);
        at += d.nrows();
    }
    for (bi, (bb, (zi, _))) in s.blocks().iter().zip(s.offsets()).enumerate() {
        for (bj, (cc, (_, wj))) in s.blocks().iter().zip(s.offsets()).enumerate() {
            mp.view_mut((po[bi], po[bj]), (bb.z_dim(), cc.w_dim()))
                .copy_from(&m.view((zi, wj), (bb.z_dim(), cc.w_dim())));
        }
    }
    let mut d = CMatrix::zeros(n, n);
    let mut g = CMatrix::zeros(n, n);
    for (i, (di, gi)) in sc.d.iter().zip(&sc.g).enumerate() {
        let k = di.nrows();
        d.view_mut((po[i], po[i]), (k, k)).copy_from(di);
        g.view_mut((po[i], po[i]), (k, k)).copy_from(gi);
    }
    let a = &d * &mp * d.clone().try_inverse().unwrap();
    let j = Complex64::new(0.0, 1.0);
    let h = a.adjoint() * &a + (&g * &a - a.adjoint() * &g) * j;
    let h = (&h + h.adjoint()) * Complex64::new(0.5, 0.0);
    let l = nalgebra::SymmetricEigen::new(h)
        .eigenvalues
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    l.max(0.0).sqrt()
}

#[test]
fn returned_scalings_certify_the_returned_bound_also_after_deflation() {
    // Rank-deficient blocks, as in the beam: a repeated real block whose
    // rows span only half its channels (z = [c; d] ⊗ r), so the bound is
    // computed on the deflated matrix and lifted back.
    let mut rng = ChaCha8Rng::seed_from_u64(33);
    for trial in 0..6 {
        let s = BlockStructure::new(vec![
            Block::RepeatedReal { size: 4 },
            Block::RepeatedReal { size: 2 },
            Block::Full { z_dim: 2, w_dim: 3 },
        ])
        .unwrap();
        let mut m = randc(&mut rng, s.z_dim(), s.w_dim());
        let (c, dd) = (Complex64::new(-2.0, 0.3), Complex64::new(0.1, 1.5));
        let r = randc(&mut rng, 2, s.w_dim());
        m.view_mut((0, 0), (2, s.w_dim())).copy_from(&(&r * c));
        m.view_mut((2, 0), (2, s.w_dim())).copy_from(&(&r * dd));
        let bd = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
        let again = recompute_bound(&m, &s, &bd.upper.scalings);
        // The lifted certificate is exact in the rotated coordinates; the
        // recomputation in the original ones multiplies D (condition up to
        // t² = 1e14 on the dropped channels) by M: round-off ~ eps·cond.
        assert!(
            (again - bd.upper.value).abs() <= 1e-4 * bd.upper.value,
            "trial {trial}: returned {} recomputed {again}",
            bd.upper.value
        );
        assert!(bd.lower.value <= bd.upper.value * (1.0 + 1e-9));
        if bd.lower.value > 0.0 {
            // det(I − MΔ) = 0 relative to the conditioning of I − MΔ
            let i = CMatrix::identity(m.nrows(), m.nrows());
            let e = &i - &m * &bd.lower.delta;
            let sv = e.singular_values();
            let smax = sv.iter().cloned().fold(0.0, f64::max);
            assert!(sigma_min(&e) <= 1e-10 * smax, "trial {trial}");
        }
    }
}

/// The fixed-D bound (G alone, on a matrix already scaled by D): on
/// `D* M D*⁻¹` with `D*` the optimal diagonal D of the diagonal-D, full-G
/// family it recovers that family's bound (the optimum's G is feasible with
/// D = I, and the problem in G is convex), it never beats the full mixed
/// bound or the lower bound, G = 0 being in its family it is at most
/// `σ̄(D* M D*⁻¹)`, and its returned G certifies the returned value when
/// recomputed independently.
#[test]
fn fixed_d_bound_recovers_the_optimal_g_and_certifies_it() {
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let opts = MuOptions::default();
    for trial in 0..12 {
        let s = loop {
            let s = random_structure(&mut rng);
            if s.has_real() {
                break s;
            }
        };
        let m = randc(&mut rng, s.z_dim(), s.w_dim());
        let fam = MuOptions {
            scalings: UpperScalings::DiagonalDFullG,
            ..MuOptions::default()
        };
        let best = lti::mu::mu_upper(&m, &s, &fam, None).unwrap();
        // D* M D*⁻¹ (D* real diagonal per channel, dᵢI on full blocks)
        let (mut dz, mut dw) = (vec![], vec![]);
        for (b, d) in s.blocks().iter().zip(&best.scalings.d) {
            dz.extend((0..b.z_dim()).map(|i| d[(i.min(d.nrows() - 1), i.min(d.nrows() - 1))]));
            dw.extend((0..b.w_dim()).map(|i| d[(i.min(d.nrows() - 1), i.min(d.nrows() - 1))]));
        }
        let scaled = CMatrix::from_fn(m.nrows(), m.ncols(), |i, j| dz[i] * m[(i, j)] / dw[j]);
        let fixed = lti::mu::mu_upper_fixed_d(&scaled, &s, &opts, None).unwrap();
        let mixed = lti::mu::mu_upper(&m, &s, &opts, None).unwrap().value;
        let lower = mu_bounds(&m, &s, &opts).unwrap().lower.value;
        assert!(
            (fixed.value - best.value).abs() <= REL * best.value,
            "trial {trial}: fixed-D {} vs family optimum {}",
            fixed.value,
            best.value
        );
        assert!(fixed.value >= mixed * (1.0 - REL) && fixed.value >= lower * (1.0 - 1e-9));
        assert!(fixed.value <= sigma_max(&scaled) * (1.0 + 1e-12));
        // D stays the identity; the returned (I, G') certifies the value
        for d in &fixed.scalings.d {
            assert!((d - CMatrix::identity(d.nrows(), d.ncols())).norm() < 1e-12);
        }
        let again = recompute_bound(&scaled, &s, &fixed.scalings);
        assert!(
            (again - fixed.value).abs() <= 1e-9 * fixed.value.max(1e-12),
            "trial {trial}: returned {} recomputed {again}",
            fixed.value
        );
    }
}

/// A sweep's bounds and certificates do not depend on the number of worker
/// threads (the grid is cut into `MuOptions::segments` runs, not one run per
/// thread): the same computation in 1-, 2- and 5-thread pools is equal bit
/// for bit (one run per thread would move the beam's RP bound by up to 19 %
/// at some frequencies).
#[test]
fn sweep_results_do_not_depend_on_the_thread_count() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let s = BlockStructure::new(vec![
        Block::RepeatedReal { size: 2 },
        Block::RepeatedComplex { size: 1 },
        Block::Full { z_dim: 1, w_dim: 1 },
    ])
    .unwrap();
    let sys = random_stable_system(&mut rng, 4, s.z_dim(), s.w_dim());
    let grid = log_grid(0.1, 50.0, 40);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                mu_sweep(
                    &sys,
                    &s,
                    &grid,
                    &MuOptions::default(),
                    &SweepControl::default(),
                )
                .unwrap()
            })
    };
    let one = run(1);
    for threads in [2, 5] {
        let other = run(threads);
        assert_eq!(one.upper, other.upper, "{threads} threads");
        assert_eq!(one.lower, other.lower, "{threads} threads");
    }
}

/// Nelder–Mead minimisation of `f` from `x0` (simplex edge `step`), restarted
/// from its own best point until a restart no longer improves by 1e-13: a
/// derivative-free method, independent of the upper bound's smoothed L-BFGS.
fn nelder_mead(f: &dyn Fn(&[f64]) -> f64, x0: &[f64], step: f64) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut best = (x0.to_vec(), f(x0));
    loop {
        let mut simplex: Vec<(Vec<f64>, f64)> = (0..=n)
            .map(|i| {
                let mut x = best.0.clone();
                if i > 0 {
                    x[i - 1] += step;
                }
                let v = f(&x);
                (x, v)
            })
            .collect();
        for _ in 0..4000 {
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            if simplex[n].1 - simplex[0].1 <= 1e-15 * simplex[0].1.abs() {
                break;
            }
            let centroid: Vec<f64> = (0..n)
                .map(|j| simplex[..n].iter().map(|p| p.0[j]).sum::<f64>() / n as f64)
                .collect();
            let along = |t: f64| -> Vec<f64> {
                (0..n)
                    .map(|j| centroid[j] + t * (simplex[n].0[j] - centroid[j]))
                    .collect()
            };
            let xr = along(-1.0);
            let fr = f(&xr);
            if fr < simplex[0].1 {
                let xe = along(-2.0);
                let fe = f(&xe);
                simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
            } else if fr < simplex[n - 1].1 {
                simplex[n] = (xr, fr);
            } else {
                let xc = along(0.5);
                let fc = f(&xc);
                if fc < simplex[n].1 {
                    simplex[n] = (xc, fc);
                } else {
                    let x0 = simplex[0].0.clone();
                    for p in simplex.iter_mut().skip(1) {
                        p.0 = (0..n).map(|j| 0.5 * (x0[j] + p.0[j])).collect();
                        p.1 = f(&p.0);
                    }
                }
            }
        }
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let improved = simplex[0].1 < best.1 * (1.0 - 1e-13);
        best = simplex.swap_remove(0);
        if !improved {
            return best;
        }
    }
}

/// Purely complex structures with a repeated complex scalar, where the
/// D-scaled bound need not equal μ: it is the optimum of the LMI
/// `M* X M ≤ β² X` over the structure's commutant (`X = D*D`, any Hermitian
/// positive definite `X₁` on the repeated scalar, `x I` on the full blocks),
/// a quasi-convex generalized-eigenvalue problem. The reference solves it
/// independently: `X = L L*` with `L` lower triangular (log-diagonal),
/// `β = σ̄(L* M L⁻*)`, minimised by Nelder–Mead. Every `L` gives a valid
/// bound, so the reference is an upper bound too and the two must agree: the
/// library's value is the exact bound of its own certificate, hence ≥ the
/// LMI optimum (the 1e-7 allows the reference's own convergence), and its
/// last smoothing stage (τ = 1e-3·λ_max) leaves it within τ·log n of the
/// optimum in β², ≤ REL in β.
#[test]
fn repeated_complex_scalar_bound_matches_an_independent_lmi_solution() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let s = BlockStructure::new(vec![
        Block::RepeatedComplex { size: 2 },
        Block::Full { z_dim: 1, w_dim: 1 },
        Block::Full { z_dim: 1, w_dim: 1 },
    ])
    .unwrap();
    for trial in 0..4 {
        let m = randc(&mut rng, 4, 4);
        // x = (ln l11, ln l22, Re l21, Im l21, ln d2); the last full block has d = 1
        let bound = |x: &[f64]| -> f64 {
            let mut l = CMatrix::zeros(4, 4);
            l[(0, 0)] = Complex64::new(x[0].exp(), 0.0);
            l[(1, 1)] = Complex64::new(x[1].exp(), 0.0);
            l[(1, 0)] = Complex64::new(x[2], x[3]);
            l[(2, 2)] = Complex64::new(x[4].exp(), 0.0);
            l[(3, 3)] = Complex64::new(1.0, 0.0);
            let d = l.adjoint();
            let dinv = d.clone().try_inverse().unwrap();
            sigma_max(&(&d * &m * dinv))
        };
        let (_, reference) = nelder_mead(&bound, &[0.0; 5], 0.5);
        let ours = lti::mu::mu_upper(&m, &s, &MuOptions::default(), None)
            .unwrap()
            .value;
        assert!(
            ours >= reference * (1.0 - 1e-7),
            "trial {trial}: bound {ours} below the LMI optimum {reference}"
        );
        assert!(
            ours <= reference * (1.0 + REL),
            "trial {trial}: bound {ours} vs LMI optimum {reference}"
        );
        // and the scaled bound is strictly better than no scaling at all
        assert!(ours <= sigma_max(&m) * (1.0 + 1e-12));
    }
}

/// The sweep reports at its peak point a bound no looser than a cold start
/// there: the cold starts near the peak run in rounds, because a cold start
/// can lower the peak point below a neighbour that was outside the first
/// round's 0.9 × peak band, which then becomes the peak. (On a D-K loop of
/// the beam the single round left that neighbour at 0.6508 where a cold start
/// gives 0.6069, over a lower bound of 0.6068.) Random lightly damped
/// mixed-structure systems, fine grids.
#[test]
fn sweep_peak_is_never_above_a_cold_start_there() {
    let s = BlockStructure::new(vec![
        Block::RepeatedReal { size: 2 },
        Block::RepeatedReal { size: 1 },
        Block::Full { z_dim: 1, w_dim: 1 },
    ])
    .unwrap();
    let opts = MuOptions {
        lower_bound: false,
        ..MuOptions::default()
    };
    let grid = log_grid(0.1, 50.0, 60);
    for seed in 0..12 {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
        let sys = random_stable_system(&mut rng, 6, s.z_dim(), s.w_dim());
        let sw = mu_sweep(&sys, &s, &grid, &opts, &SweepControl::default()).unwrap();
        let i = sw.peak_index;
        let m = lti::mu::freq_response(&sys, grid[i]).unwrap();
        let cold = lti::mu::mu_upper(&m, &s, &opts, None).unwrap().value;
        assert!(
            sw.upper[i] <= cold * (1.0 + 1e-12),
            "seed {seed}: sweep peak {} at {} rad/s above its cold start {cold}",
            sw.upper[i],
            grid[i]
        );
    }
}

fn c(re: f64, im: f64) -> Complex64 {
    Complex64::new(re, im)
}

#[test]
fn scalar_real_block_with_complex_m_has_mu_zero() {
    // det(1 − jδ) ≠ 0 for every real δ: μ = 0, and the G-scaling certifies it.
    let m = CMatrix::from_element(1, 1, c(0.0, 1.0));
    let s = BlockStructure::new(vec![Block::RepeatedReal { size: 1 }]).unwrap();
    let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
    assert!(b.upper.value < 1e-6, "{}", b.upper.value);
    assert_eq!(b.lower.value, 0.0);
}

#[test]
fn scalar_real_block_with_real_m() {
    let m = CMatrix::from_element(1, 1, c(-2.0, 0.0));
    let s = BlockStructure::new(vec![Block::RepeatedReal { size: 1 }]).unwrap();
    let b = mu_bounds(&m, &s, &MuOptions::default()).unwrap();
    assert!((b.upper.value - 2.0).abs() < 1e-6 && (b.lower.value - 2.0).abs() < 1e-9);
}

#[test]
fn shape_errors_are_named() {
    let s = BlockStructure::full(2, 3).unwrap();
    let e = mu_upper(&CMatrix::zeros(3, 2), &s, &MuOptions::default(), None).unwrap_err();
    assert!(matches!(
        e,
        MuError::DimensionMismatch {
            rows: 3,
            cols: 2,
            z_dim: 2,
            w_dim: 3
        }
    ));
    assert!(BlockStructure::new(vec![]).is_err());
    assert!(BlockStructure::new(vec![Block::Full { z_dim: 0, w_dim: 1 }]).is_err());
}

/// `−M` has the μ of `M` (Δ ↦ −Δ keeps the structure and the norm), and
/// its optimal G' is the negative of M's: `H(D, G')` of `−M` is `H(D, −G')`
/// of `M`. M's certificate is then a warm start with the right D and a G'
/// pointing the wrong way, the situation of a sweep crossing a lightly
/// damped mode, where the loop's phase turns through π between neighbours.
/// A warm start from it must still reach the cold bound of `−M`, which
/// equals that of `M`.
#[test]
fn warm_start_with_the_opposite_g_reaches_the_cold_bound() {
    let s = BlockStructure::new(vec![
        Block::RepeatedReal { size: 4 },
        Block::RepeatedReal { size: 2 },
        Block::Full { z_dim: 2, w_dim: 2 },
    ])
    .unwrap();
    let opts = MuOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    for trial in 0..6 {
        let m = randc(&mut rng, s.z_dim(), s.w_dim());
        let neg = -m.clone();
        let cold = mu_upper(&m, &s, &opts, None).unwrap();
        let cold_neg = mu_upper(&neg, &s, &opts, None).unwrap().value;
        let warm = mu_upper(&neg, &s, &opts, Some(&cold.scalings))
            .unwrap()
            .value;
        assert!(
            (cold_neg - cold.value).abs() <= REL * cold.value,
            "trial {trial}: cold bounds of M and -M {} vs {cold_neg}",
            cold.value
        );
        // the smoothing bias at the last warm temperature: the exact λ_max
        // at the smoothed optimum is at most (1 + τ/λ · ln n) times the
        // optimal λ_max (λ = μ², n the padded channels)
        let trel = opts.warm_temperatures.last().copied().unwrap();
        let bias = (1.0 + trel * (s.pad(&m).nrows() as f64).ln()).sqrt();
        assert!(
            warm <= cold.value * bias,
            "trial {trial}: warm start of -M from M's scalings {warm}, cold bound {} (x {bias})",
            cold.value
        );
    }
}
