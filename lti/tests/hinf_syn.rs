//! H∞ synthesis against closed forms, the python-control/SLICOT golden
//! example, and badly scaled lightly damped plants. Every synthesis is
//! verified inside `hinfsyn`; the tests re-check the closed loop independently.

use crate::common::m;
use lti::freqresp::{logspace, sigma_max};
use lti::hinfnorm::{hinf_norm, HinfNorm, HinfNormOptions};
use lti::hinfsyn::{hinfsyn, HinfError, HinfOptions};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;

/// Closed-loop norm to 1e-8 relative accuracy (upper ≤ lower·(1 + 2e-8)), so
/// that `upper ≤ γ(1 + 1e-6)` is a meaningful check of `‖T_zw‖∞ ≤ γ`.
fn hinfnorm(sys: &StateSpace) -> Result<HinfNorm, lti::hinfnorm::HinfNormError> {
    hinf_norm(
        sys,
        &HinfNormOptions {
            rel_tol: 1e-8,
            ..HinfNormOptions::default()
        },
    )
}

/// ẋ = a x + w1 + u, z = [x; u], y = x + w2.
fn scalar_plant(a: f64) -> StateSpace {
    StateSpace::new(
        m(1, 1, &[a]),
        m(1, 3, &[1.0, 0.0, 1.0]),
        m(3, 1, &[1.0, 0.0, 1.0]),
        m(3, 3, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
    )
    .unwrap()
}

/// Closed form for `scalar_plant(a)`: with β = 1 − γ⁻² both Riccati equations
/// read 2aX − βX² + 1 = 0, stabilizing root X = Y = (a + √(a² + β))/β, which
/// exists for every γ; the binding condition is ρ(XY) = X² < γ², i.e. X(γ) < γ.
/// X(γ) = γ ⇔ γ⁴ − 2aγ³ − 3γ² + 2aγ + 2 = (γ² − 1)(γ² − 2aγ − 2) = 0, whose
/// relevant root is γ_opt = a + √(a² + 2) (a = 0: √2, the classic value;
/// python-control/SLICOT give 1.41421357 for a = 0 and 0.73205081 for a = −1).
#[test]
fn scalar_output_feedback_closed_form() {
    for a in [-5.0, -1.0, 0.0, 1.0, 3.0] {
        let g_opt = a + (a * a + 2.0f64).sqrt();
        let r = hinfsyn(&scalar_plant(a), 1, 1, &HinfOptions::default()).unwrap();
        // Bisection brackets γ_opt in [gamma_lower, gamma], width ≤ 0.1 %.
        assert!(
            r.gamma >= g_opt * (1.0 - 1e-9),
            "a={a}: gamma {} < opt {g_opt}",
            r.gamma
        );
        assert!(
            r.gamma <= g_opt * (1.0 + 1.01e-3),
            "a={a}: gamma {} vs opt {g_opt}",
            r.gamma
        );
        assert!(r.gamma_lower <= g_opt * (1.0 + 1e-9));
        // Independent check of the closed loop: recompute F_l and its norm.
        let cl = scalar_plant(a).lft(&r.controller, 1, 1).unwrap();
        let nrm = hinfnorm(&cl).unwrap();
        assert!(
            nrm.upper <= r.gamma * (1.0 + 1e-6),
            "a={a}: |Tzw| {} > gamma {}",
            nrm.upper,
            r.gamma
        );
        // And it is close to optimal: no controller beats γ_opt.
        assert!(nrm.lower >= g_opt * (1.0 - 1e-6));
        assert!(
            r.x_residual < 1e-10 && r.y_residual < 1e-10,
            "{} {}",
            r.x_residual,
            r.y_residual
        );
    }
}

/// python-control `robust_test.py::testHinfsyn` (SLICOT SB10AD golden):
/// `p = ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])`, `hinfsyn(p, 1, 1)`
/// gives K = ss(-3, 1, -1, 0). Recomputed here with the venv:
/// `python -c "import control as ct; p = ct.ss(-1,[[1,1]],[[1],[1]],[[0,1],[1,0]]);
///  print(ct.hinfsyn(p,1,1)[2])"` → γ = 8.5159e-09 (γ_opt = 0: u = −x cancels).
#[test]
fn python_control_golden() {
    let p = StateSpace::new(
        m(1, 1, &[-1.0]),
        m(1, 2, &[1.0, 1.0]),
        m(2, 1, &[1.0, 1.0]),
        m(2, 2, &[0.0, 1.0, 1.0, 0.0]),
    )
    .unwrap();
    let r = hinfsyn(&p, 1, 1, &HinfOptions::default()).unwrap();
    assert!(r.gamma < 1e-6, "gamma {}", r.gamma);
    // The controller transfer function equals SB10AD's −1/(s + 3).
    let ws = logspace(-2.0, 2.0, 9);
    let ours = lti::freqresp::freqresp(&r.controller, &ws);
    for (g, &w) in ours.iter().zip(&ws) {
        let want = num_complex::Complex64::new(-1.0, 0.0) / num_complex::Complex64::new(3.0, w);
        assert!(
            (g[(0, 0)] - want).norm() < 1e-5,
            "w={w}: {} vs {want}",
            g[(0, 0)]
        );
    }
}

/// D22 ≠ 0 is removed by loop shifting: the optimal γ is unchanged and the
/// returned controller, fed back around the real plant, verifies.
#[test]
fn d22_loop_shift_and_d11() {
    let mut p = scalar_plant(-1.0);
    p.d[(2, 2)] = 0.7;
    let r = hinfsyn(&p, 1, 1, &HinfOptions::default()).unwrap();
    let g_opt = -1.0 + 3.0f64.sqrt();
    assert!(
        r.gamma >= g_opt * (1.0 - 1e-9) && r.gamma <= g_opt * (1.0 + 1.01e-3),
        "{}",
        r.gamma
    );
    let cl = p.lft(&r.controller, 1, 1).unwrap();
    assert!(hinfnorm(&cl).unwrap().upper <= r.gamma * (1.0 + 1e-6));
    // D11 ≠ 0 (direct feedthrough w1 → z1 = 0.5): γ ≥ γ_D = 0.5, and the
    // synthesis must still verify against its own reported γ.
    let mut p = scalar_plant(-1.0);
    p.d[(0, 0)] = 0.5;
    let r = hinfsyn(&p, 1, 1, &HinfOptions::default()).unwrap();
    // Independent truth: a Nelder–Mead search over first-order controllers
    // (the central controller has order 1), closed-loop norm on a 400-point
    // grid (scipy, 12 random starts, seed 0) reached 1.1374586; that is a
    // lower estimate of an achievable norm, so γ_opt ≤ 1.1374586 (up to
    // grid error), and our bisection must bracket it. (SLICOT SB10AD via
    // python-control reports γ = 0.0375 here, but its controller's actual
    // closed-loop norm is 1.5: the failure mode this module guards against.)
    assert!(r.gamma >= 1.1374586 * (1.0 - 1e-4), "{}", r.gamma);
    assert!(r.gamma <= 1.1374586 * (1.0 + 1.01e-3), "{}", r.gamma);
    assert!(r.gamma_lower <= 1.1374586 * (1.0 + 1e-6));
    let cl = p.lft(&r.controller, 1, 1).unwrap();
    assert!(hinfnorm(&cl).unwrap().upper <= r.gamma * (1.0 + 1e-6));
}

/// A NaN in the plant is refused by name; before, sorting the singular values of
/// D12 panicked (`partial_cmp().unwrap()`) or the SVD never converged.
#[test]
fn a_non_finite_plant_is_an_error_not_a_panic() {
    let mut p = scalar_plant(-1.0);
    p.d[(1, 2)] = f64::NAN;
    let e = hinfsyn(&p, 1, 1, &HinfOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            HinfError::NonFinitePlant {
                matrix: "D",
                row: 1,
                col: 2,
                ..
            }
        ),
        "{e}"
    );
    let mut p = scalar_plant(-1.0);
    p.a[(0, 0)] = f64::INFINITY;
    assert!(matches!(
        hinfsyn(&p, 1, 1, &HinfOptions::default()),
        Err(HinfError::NonFinitePlant { matrix: "A", .. })
    ));
}

#[test]
fn ill_posed_problems_are_named() {
    // D12 = 0: control not penalized.
    let mut p = scalar_plant(-1.0);
    p.d[(1, 2)] = 0.0;
    assert!(matches!(
        hinfsyn(&p, 1, 1, &HinfOptions::default()),
        Err(HinfError::D12NotFullColumnRank { .. })
    ));
    // D21 = 0: noiseless measurement.
    let mut p = scalar_plant(-1.0);
    p.d[(2, 1)] = 0.0;
    assert!(matches!(
        hinfsyn(&p, 1, 1, &HinfOptions::default()),
        Err(HinfError::D21NotFullRowRank { .. })
    ));
    // Unstable mode not reached by u: x2' = x2 with B2 row 0.
    let p = StateSpace::new(
        m(2, 2, &[-1.0, 0.0, 0.0, 1.0]),
        m(2, 3, &[1.0, 0.0, 1.0, 1.0, 0.0, 0.0]),
        m(3, 2, &[1.0, 1.0, 0.0, 0.0, 1.0, 1.0]),
        m(3, 3, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
    )
    .unwrap();
    assert!(matches!(
        hinfsyn(&p, 1, 1, &HinfOptions::default()),
        Err(HinfError::Unstabilizable { .. })
    ));
    // Bad partition.
    assert!(matches!(
        hinfsyn(&scalar_plant(0.0), 3, 1, &HinfOptions::default()),
        Err(HinfError::BadPartition { .. })
    ));
    // γ range too low: γ_opt = √2 for a = 0.
    let o = HinfOptions {
        gamma_max: 1.2,
        ..HinfOptions::default()
    };
    assert!(matches!(
        hinfsyn(&scalar_plant(0.0), 1, 1, &o),
        Err(HinfError::InfeasibleGammaRange { .. })
    ));
}

/// A chain of k lightly damped (ζ = 0.01) masses, states scaled from 1e-6 to
/// 1e4 (as the beam: displacements in m, velocities times ω), disturbance
/// forces on every mass, one actuator, one noisy sensor.
fn oscillator_chain(k: usize) -> (StateSpace, usize, usize) {
    let n = 2 * k;
    let mut a = DMatrix::zeros(n, n);
    for i in 0..k {
        let w = 10.0 * (1.0 + i as f64).powi(2);
        a[(2 * i, 2 * i + 1)] = 1.0;
        a[(2 * i + 1, 2 * i)] = -w * w;
        a[(2 * i + 1, 2 * i + 1)] = -2.0 * 0.01 * w;
        if i + 1 < k {
            // weak coupling to the next mode
            a[(2 * i + 1, 2 * i + 2)] = 0.1 * w * w;
        }
    }
    let (m1, m2, p1, p2) = (k + 1, 1, 2, 1);
    let mut b = DMatrix::zeros(n, m1 + m2);
    for i in 0..k {
        b[(2 * i + 1, i)] = 1.0;
        b[(2 * i + 1, m1)] = 1.0 / (1.0 + i as f64);
    }
    let mut c = DMatrix::zeros(p1 + p2, n);
    for i in 0..k {
        c[(0, 2 * i)] = 100.0 * (1.0 + i as f64);
        c[(p1, 2 * i)] = 100.0;
    }
    let mut d = DMatrix::zeros(p1 + p2, m1 + m2);
    d[(1, m1)] = 0.1; // control penalty
    d[(p1, k)] = 1e-2; // sensor noise
                       // Bad state scaling: x = S x̃ with S = diag(1e-6 … 1e4).
    let s: Vec<f64> = (0..n)
        .map(|i| 10f64.powf(-6.0 + 10.0 * i as f64 / (n - 1) as f64))
        .collect();
    let a = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * s[j] / s[i]);
    let b = DMatrix::from_fn(n, m1 + m2, |i, j| b[(i, j)] / s[i]);
    let c = DMatrix::from_fn(p1 + p2, n, |i, j| c[(i, j)] * s[j]);
    (StateSpace::new(a, b, c, d).unwrap(), p2, m2)
}

#[test]
fn lightly_damped_badly_scaled_chain() {
    let (p, ny, nu) = oscillator_chain(6);
    let r = hinfsyn(&p, ny, nu, &HinfOptions::default()).unwrap();
    let cl = p.lft(&r.controller, nu, ny).unwrap();
    let nrm = hinfnorm(&cl).unwrap();
    assert!(
        nrm.upper <= r.gamma * (1.0 + 1e-6),
        "{} > {}",
        nrm.upper,
        r.gamma
    );
    assert!(r.gamma / r.gamma_lower - 1.0 <= 1.01e-3);
    // The open-loop (K = 0) peak is far above: the controller damps the modes.
    let open = StateSpace::new(
        p.a.clone(),
        p.b.columns(0, 7).into_owned(),
        p.c.rows(0, 2).into_owned(),
        p.d.view((0, 0), (2, 7)).into_owned(),
    )
    .unwrap();
    let open_norm = hinfnorm(&open).unwrap().value;
    assert!(
        open_norm > 2.0 * r.gamma,
        "open {open_norm} vs gamma {}",
        r.gamma
    );
    // σ̄ of the closed loop stays below γ on a grid (the Fig. 14 check).
    let ws = logspace(0.0, 3.5, 400);
    for s in sigma_max(&cl, &ws) {
        assert!(s <= r.gamma * (1.0 + 1e-6));
    }
}
