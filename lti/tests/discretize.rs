//! Zero-order-hold discretization against closed forms, the oscillator ZOH of
//! `modal_zoh`, step consistency, and the stepper's cache and refusals.

use lti::discretize::{zoh, DiscretizeError, ZohStepper};
use lti::modal_zoh::oscillator_zoh;
use lti::shape::NonFinite;
use nalgebra::{DMatrix, DVector};

const EPS: f64 = f64::EPSILON;

#[test]
fn scalar_closed_form() {
    // ẋ = a x + b u: A_d = e^{ah}, B_d = (e^{ah} − 1)/a · b (→ b h for a = 0).
    // Relative error ~ |a h|·eps from the conditioning of exp; 20× margin.
    for &(a, b, h) in &[
        (-2.0, 3.0, 0.1),
        (5.0, -1.0, 0.01),
        (-1e4, 1e-6, 1e-3),
        (0.0, 2.0, 0.5),
    ] {
        let z = zoh(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            h,
        )
        .unwrap();
        let ad = f64::exp(a * h);
        let bd = if a == 0.0 {
            b * h
        } else {
            f64::exp_m1(a * h) / a * b
        };
        let tol = 20.0 * EPS * f64::max(1.0, (a * h).abs());
        assert!(
            ((z.ad[(0, 0)] - ad) / ad).abs() < tol,
            "ad {} vs {ad}",
            z.ad[(0, 0)]
        );
        assert!(
            ((z.bd[(0, 0)] - bd) / bd).abs() < tol,
            "bd {} vs {bd}",
            z.bd[(0, 0)]
        );
    }
}

#[test]
fn oscillator_step_response_closed_form() {
    // ẍ + 2ζω ẋ + ω² x = ω² u: the B_d column is ω² Γ and A_d the transition of the
    // closed-form oscillator ZOH (`modal_zoh::oscillator_zoh`, e^{−ζωh}(cos ω_d h …)).
    // ωh up to 50; bound 1e3·ωh·eps.
    for &(w, z, h) in &[(2.0, 0.1, 0.05), (500.0, 1e-3, 0.1), (1e4, 0.02, 1e-4)] {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, w * w]);
        let d = zoh(&a, &b, h).unwrap();
        let cf = oscillator_zoh(w, 2.0 * z * w, h).unwrap();
        let (x, v) = (cf.gamma[0] * w * w, cf.gamma[1] * w * w);
        let tol = 1e3 * EPS * (w * h).max(1.0);
        assert!(
            (d.bd[(0, 0)] - x).abs() <= tol * 1.0,
            "x: {} vs {x}",
            d.bd[(0, 0)]
        );
        assert!(
            (d.bd[(1, 0)] - v).abs() <= tol * w,
            "v: {} vs {v}",
            d.bd[(1, 0)]
        );
        let ad =
            DMatrix::from_row_slice(2, 2, &[cf.ad[0][0], cf.ad[0][1], cf.ad[1][0], cf.ad[1][1]]);
        assert!(
            (&d.ad - &ad).norm() <= tol * ad.norm(),
            "ad err {}",
            (&d.ad - &ad).norm()
        );
    }
}

#[test]
fn singular_a_integrator_chain() {
    // Double integrator: A_d = [1 h; 0 1], B_d = [h²/2; h] exactly (A is singular,
    // so any A⁻¹-based formula would fail).
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let h = 0.3;
    let z = zoh(&a, &b, h).unwrap();
    let ad = DMatrix::from_row_slice(2, 2, &[1.0, h, 0.0, 1.0]);
    let bd = DMatrix::from_row_slice(2, 1, &[h * h / 2.0, h]);
    assert!((&z.ad - ad).norm() < 10.0 * EPS);
    assert!((&z.bd - bd).norm() < 10.0 * EPS);
    // Step consistency: two steps of h equal one of 2h for a constant input.
    let z2 = zoh(&a, &b, 2.0 * h).unwrap();
    let x0 = DVector::from_vec(vec![0.2, -1.0]);
    let u = DVector::from_vec(vec![0.7]);
    let two = z.step(&z.step(&x0, &u), &u);
    assert!((two - z2.step(&x0, &u)).norm() < 20.0 * EPS);
}

#[test]
fn stiff_scaled_plant_matches_modal_closed_form() {
    // Beam-like: modes ω = 20 … 2e5 rad/s, ζ = 0.5 %, deflection state in 1e-6 m
    // units against velocities ~1e4; h = 1e-3 so ω h reaches 200. The scaling
    // x = T ξ is exact: A_d = T e^{Mh} T⁻¹, B_d = T (B_d of the modal pair).
    let ws = [20.0, 2e3, 2e5];
    let z = 0.005;
    let h = 1e-3;
    let n = 2 * ws.len();
    let t: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 1e-6 } else { 1e4 })
        .collect();
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 1);
    for (k, &w) in ws.iter().enumerate() {
        let (p, q) = (2 * k, 2 * k + 1);
        a[(p, q)] = t[p] / t[q];
        a[(q, p)] = -w * w * t[q] / t[p];
        a[(q, q)] = -2.0 * z * w;
        b[(q, 0)] = w * w * t[q];
    }
    let d = zoh(&a, &b, h).unwrap();
    for (k, &w) in ws.iter().enumerate() {
        let (p, q) = (2 * k, 2 * k + 1);
        let cf = oscillator_zoh(w, 2.0 * z * w, h).unwrap();
        let (x, v) = (cf.gamma[0] * w * w, cf.gamma[1] * w * w);
        let tol = 1e4 * EPS * (w * h).max(1.0);
        assert!(
            (d.bd[(p, 0)] / t[p] - x).abs() <= tol,
            "mode {w}: x err {}",
            d.bd[(p, 0)] / t[p] - x
        );
        assert!(
            (d.bd[(q, 0)] / t[q] - v).abs() <= tol * w,
            "mode {w}: v err"
        );
        assert!((d.ad[(p, p)] - cf.ad[0][0]).abs() <= tol);
    }
}

/// The stepper gives the bits of `zoh` + one product per step, whatever the order of
/// step sizes, keeps at most `capacity` pairs, most recently used first.
#[test]
fn stepper_caches_and_matches_zoh() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 4.0]);
    let mut st = ZohStepper::new(a.clone(), b.clone(), 2).unwrap();
    let (mut x, mut y) = (DVector::from_vec(vec![0.3, -0.2]), DVector::zeros(2));
    y.copy_from(&x);
    let u = DVector::from_vec(vec![1.5]);
    for &h in &[0.1, 0.2, 0.1, 0.3, 0.2, 0.2, 0.1] {
        st.step(&mut x, &u, h).unwrap();
        y = zoh(&a, &b, h).unwrap().step(&y, &u);
        assert_eq!(x, y, "h = {h}");
    }
    assert_eq!(st.cached_steps(), vec![0.1, 0.2]);
    assert_eq!((st.nstates(), st.ninputs()), (2, 1));
}

/// A step whose result leaves double range is refused and keeps the state; a
/// step so long that [A B]·h overflows is refused before any work.
#[test]
fn stepper_refuses_overflow_and_keeps_the_state() {
    let a = DMatrix::from_element(1, 1, 1.0);
    let b = DMatrix::from_element(1, 1, 1.0);
    let mut st = ZohStepper::new(a, b, 4).unwrap();
    let mut x = DVector::from_element(1, 1e308);
    let u = DVector::from_element(1, 0.0);
    let e = st.step(&mut x, &u, 1.0).unwrap_err();
    assert_eq!(e, DiscretizeError::StateOverflow { h: 1.0 });
    assert_eq!(x[0], 1e308);
    let mut st = ZohStepper::new(
        DMatrix::from_element(1, 1, -1e10),
        DMatrix::from_element(1, 1, 1.0),
        4,
    )
    .unwrap();
    let mut x = DVector::from_element(1, 2.0);
    for h in [1e299, 1.7e308] {
        assert_eq!(
            st.step(&mut x, &u, h).unwrap_err(),
            DiscretizeError::StepTooLong { h }
        );
    }
    assert_eq!(x[0], 2.0);
    // An empty state steps trivially but still checks h.
    let mut st = ZohStepper::new(DMatrix::zeros(0, 0), DMatrix::zeros(0, 1), 1).unwrap();
    let mut e = DVector::zeros(0);
    assert!(st.step(&mut e, &u, 0.1).is_ok());
    assert!(st.step(&mut e, &u, -0.1).is_err());
    assert!(ZohStepper::new(DMatrix::zeros(2, 2), DMatrix::zeros(3, 1), 1).is_err());
}

#[test]
fn rejects_bad_input() {
    let a = DMatrix::zeros(2, 2);
    let b = DMatrix::zeros(2, 1);
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            zoh(&a, &b, h),
            Err(DiscretizeError::InvalidStep { .. })
        ));
    }
    assert!(matches!(
        zoh(&DMatrix::zeros(2, 3), &b, 0.1),
        Err(DiscretizeError::DimensionMismatch(s)) if s.name == "A"
    ));
    assert!(matches!(
        zoh(&a, &DMatrix::zeros(3, 1), 0.1),
        Err(DiscretizeError::DimensionMismatch(s)) if s.name == "B"
    ));
    let mut bad = b.clone();
    bad[(1, 0)] = f64::NAN;
    assert!(matches!(
        zoh(&a, &bad, 0.1),
        Err(DiscretizeError::NotFinite(NonFinite {
            name: "B",
            row: 1,
            ..
        }))
    ));
    let big = DMatrix::from_element(1, 1, 1e4);
    assert!(matches!(
        zoh(&big, &DMatrix::zeros(1, 1), 1.0),
        Err(DiscretizeError::Overflow { .. })
    ));
}
