//! State-space interconnections against transfer-function identities and hand
//! cases; poles, stability, similarity and balancing.

use crate::common::m;
use lti::statespace::{StateSpace, StateSpaceError};
use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn first_order(pole: f64, gain: f64) -> StateSpace {
    // gain / (s + pole)
    StateSpace::new(
        m(1, 1, &[-pole]),
        m(1, 1, &[1.0]),
        m(1, 1, &[gain]),
        m(1, 1, &[0.0]),
    )
    .unwrap()
}

fn random_ss(rng: &mut ChaCha8Rng, n: usize, nin: usize, nout: usize) -> StateSpace {
    let mut g = |r, c| DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0));
    let a = g(n, n) - DMatrix::identity(n, n) * 2.0;
    StateSpace::new(a, g(n, nin), g(nout, n), g(nout, nin)).unwrap()
}

fn close(x: &DMatrix<Complex64>, y: &DMatrix<Complex64>) -> f64 {
    (x - y).norm() / (1.0 + y.norm())
}

/// Test points off the imaginary axis and on it.
fn points() -> Vec<Complex64> {
    vec![
        Complex64::new(0.0, 0.3),
        Complex64::new(0.2, 2.0),
        Complex64::new(-0.1, 7.0),
    ]
}

#[test]
fn series_and_parallel_of_first_order_systems() {
    // 2/(s+3) after 1/(s+1): A = [-1 0; 2·... ] by hand: x2' = -3 x2 + 1·(x1), y = 2 x2.
    let g1 = first_order(1.0, 1.0);
    let g2 = first_order(3.0, 2.0);
    let s = g1.series(&g2).unwrap();
    assert_eq!(s.a, m(2, 2, &[-1.0, 0.0, 1.0, -3.0]));
    assert_eq!(s.b, m(2, 1, &[1.0, 0.0]));
    assert_eq!(s.c, m(1, 2, &[0.0, 2.0]));
    let p = g1.parallel(&g2).unwrap();
    let d = g1.difference(&g2).unwrap();
    for z in points() {
        let (a, b) = (g1.eval(z).unwrap()[(0, 0)], g2.eval(z).unwrap()[(0, 0)]);
        assert!((s.eval(z).unwrap()[(0, 0)] - a * b).norm() < 1e-14);
        assert!((p.eval(z).unwrap()[(0, 0)] - (a + b)).norm() < 1e-14);
        assert!((d.eval(z).unwrap()[(0, 0)] - (a - b)).norm() < 1e-14);
    }
    // poles −1 and −3 (series), −1 and −3 (parallel): abscissa −1
    assert!((s.max_real_pole() + 1.0).abs() < 1e-14);
    assert!((d.max_real_pole() + 1.0).abs() < 1e-14);
    assert!(g1.series(&g1.append(&g2)).is_err());
}

#[test]
fn feedback_hand_case_and_mimo_transfer_identity() {
    // 1/(s+1) with negative feedback gain 2: 1/(s+3).
    let g = first_order(1.0, 1.0);
    let k = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(1, 0),
        m(1, 1, &[2.0]),
    )
    .unwrap();
    let cl = g.feedback(&k, -1.0).unwrap();
    assert_eq!(cl.a, m(1, 1, &[-3.0]));
    assert_eq!((cl.b[(0, 0)], cl.c[(0, 0)], cl.d[(0, 0)]), (1.0, 1.0, 0.0));
    // MIMO with feedthrough on both sides: T = (I − s G K)⁻¹ G.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let g = random_ss(&mut rng, 3, 2, 2);
    let k = random_ss(&mut rng, 2, 2, 2);
    for sign in [-1.0, 1.0] {
        let cl = g.feedback(&k, sign).unwrap();
        for z in points() {
            let (gz, kz) = (g.eval(z).unwrap(), k.eval(z).unwrap());
            let lhs = DMatrix::identity(2, 2) - &gz * &kz * Complex64::new(sign, 0.0);
            let want = lhs.lu().solve(&gz).unwrap();
            assert!(close(&cl.eval(z).unwrap(), &want) < 1e-12);
        }
    }
    // Ill-posed: D1 = 1, D2 = 1, positive feedback: I − D2 D1 = 0.
    let one = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(1, 0),
        m(1, 1, &[1.0]),
    )
    .unwrap();
    assert!(matches!(
        one.feedback(&one, 1.0),
        Err(StateSpaceError::IllPosed { .. })
    ));
}

#[test]
fn lft_hand_case_and_frequency_domain_formula() {
    // ẋ = −x + w + u, z = x, y = x, u = k y (positive feedback): ẋ = (k − 1) x + w.
    let p = StateSpace::new(
        m(1, 1, &[-1.0]),
        m(1, 2, &[1.0, 1.0]),
        m(2, 1, &[1.0, 1.0]),
        DMatrix::zeros(2, 2),
    )
    .unwrap();
    let k = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(1, 0),
        m(1, 1, &[0.25]),
    )
    .unwrap();
    let cl = p.lft(&k, 1, 1).unwrap();
    assert_eq!(cl.a, m(1, 1, &[-0.75]));
    assert_eq!((cl.b[(0, 0)], cl.c[(0, 0)], cl.d[(0, 0)]), (1.0, 1.0, 0.0));
    // Random P (2 w, 1 u; 2 z, 2 y) with all D blocks nonzero, dynamic K:
    // F_l = P11 + P12 K (I − P22 K)⁻¹ P21.
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let p = random_ss(&mut rng, 4, 3, 4);
    let k = random_ss(&mut rng, 2, 2, 1);
    let cl = p.lft(&k, 1, 2).unwrap();
    assert_eq!((cl.nstates(), cl.ninputs(), cl.noutputs()), (6, 2, 2));
    for z in points() {
        let pz = p.eval(z).unwrap();
        let kz = k.eval(z).unwrap();
        let p11 = pz.view((0, 0), (2, 2)).clone_owned();
        let p12 = pz.view((0, 2), (2, 1)).clone_owned();
        let p21 = pz.view((2, 0), (2, 2)).clone_owned();
        let p22 = pz.view((2, 2), (2, 1)).clone_owned();
        let inner = (DMatrix::identity(2, 2) - &p22 * &kz)
            .lu()
            .solve(&p21)
            .unwrap();
        let want = p11 + p12 * kz * inner;
        assert!(close(&cl.eval(z).unwrap(), &want) < 1e-12);
    }
    assert!(p.lft(&k, 2, 1).is_err());
}

#[test]
fn lft_without_control_inputs_appends_the_controller_states() {
    // nu = 0: nothing drives the plant, F_l(P, K) is P's w → z part beside K's
    // states, which see y but reach no output.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let p = random_ss(&mut rng, 4, 2, 3);
    let k = random_ss(&mut rng, 2, 1, 0);
    let cl = p.lft(&k, 0, 1).unwrap();
    assert_eq!((cl.nstates(), cl.ninputs(), cl.noutputs()), (6, 2, 2));
    assert_eq!(cl.a.view((0, 0), (4, 4)), p.a);
    assert_eq!(cl.a.view((4, 4), (2, 2)), k.a);
    assert_eq!(cl.a.view((0, 4), (4, 2)), DMatrix::zeros(4, 2));
    for z in points() {
        let want = p.eval(z).unwrap().view((0, 0), (2, 2)).clone_owned();
        assert!(close(&cl.eval(z).unwrap(), &want) < 1e-12);
    }
}

#[test]
fn poles_stability_similarity_and_balance() {
    // Oscillator ω = 1e4, ζ = 1e-3 in units 1e-6 m / 1e4: poles −ζω ± jω√(1−ζ²).
    let (w, z) = (1e4, 1e-3);
    let t = [1e-6, 1e4];
    let a0 = m(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
    let a = DMatrix::from_fn(2, 2, |i, j| a0[(i, j)] * t[j] / t[i]);
    let sys = StateSpace::new(
        a,
        m(2, 1, &[0.0, 1e3]),
        m(1, 2, &[1e6, 0.0]),
        m(1, 1, &[0.0]),
    )
    .unwrap();
    let mut p = sys.poles();
    p.sort_by(|x, y| x.im.partial_cmp(&y.im).unwrap());
    let wd = w * (1.0 - z * z).sqrt();
    // Eigenvalue error ≲ eps·‖Â‖ ≈ 1e4·eps on the balanced matrix.
    assert!(
        (p[1] - Complex64::new(-z * w, wd)).norm() < 1e4 * 1e-13,
        "{:?}",
        p
    );
    assert!(sys.is_stable());
    let (bal, d) = sys.balance();
    assert!(bal.a.norm() < 1e-3 * sys.a.norm());
    let tr = DMatrix::from_diagonal(&d);
    let back = sys.similarity(&tr).unwrap();
    for zz in points() {
        let want = sys.eval(zz * 1e4).unwrap();
        assert!(close(&bal.eval(zz * 1e4).unwrap(), &want) < 1e-12);
        assert!(close(&back.eval(zz * 1e4).unwrap(), &want) < 1e-12);
    }
    let unstable = first_order(-1.0, 1.0);
    assert!(!unstable.is_stable());
    assert!(sys.similarity(&DMatrix::zeros(2, 2)).is_err());
}
