//! The H∞ weights: shapes hitting their defining gains, zero-pole-gain entries and
//! their units, the refusals naming the entry, the block-diagonal stack and the TOML
//! forms.

use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Deserialize;
use smartbeam::design::weights::{
    diagonal_state_space, RootUnit, Shape, WeightEntry, WeightSpec, WeightsConfig, Zpk,
};
use std::f64::consts::PI;

/// Transfer function of a SISO state-space system at s (dense complex solve).
fn ss_eval(sys: &StateSpace, s: Complex64) -> Complex64 {
    let n = sys.nstates();
    if n == 0 {
        return Complex64::new(sys.d[(0, 0)], 0.0);
    }
    let m = DMatrix::from_fn(n, n, |i, j| {
        let v = Complex64::new(-sys.a[(i, j)], 0.0);
        if i == j {
            v + s
        } else {
            v
        }
    });
    let b = DMatrix::from_fn(n, 1, |i, _| Complex64::new(sys.b[(i, 0)], 0.0));
    let x = m.lu().solve(&b).unwrap();
    let cx: Complex64 = (0..n).map(|i| sys.c[(0, i)] * x[(i, 0)]).sum();
    cx + sys.d[(0, 0)]
}

#[test]
fn shape_hits_its_three_defining_gains() {
    for order in 1..=3 {
        let sh = Shape {
            dc_gain: 1e4,
            hf_gain: 10.0,
            crossover_hz: 20.0,
            order,
            crossover_gain: Some(300.0),
        };
        let w = WeightEntry::Shape(sh).to_scalar("k").unwrap();
        // closed-form limits: |W(0)| = g0, |W(j∞)| = h, |W(jωc)| = gc
        assert!((w.eval(Complex64::new(0.0, 0.0)).norm() / 1e4 - 1.0).abs() < 1e-12);
        assert!((w.magnitude_hz(1e12) / 10.0 - 1.0).abs() < 1e-6);
        assert!((w.magnitude_hz(20.0) / 300.0 - 1.0).abs() < 1e-12);
        // the realization has the same Bode magnitude (round-off only)
        let sys = w.state_space();
        assert_eq!(sys.nstates(), order as usize);
        for f in [0.01, 1.0, 20.0, 500.0, 1e5] {
            let s = Complex64::new(0.0, 2.0 * PI * f);
            let r = (ss_eval(&sys, s) - w.eval(s)).norm() / w.eval(s).norm();
            assert!(r < 1e-12, "order {order} f {f}: rel err {r}");
        }
    }
}

#[test]
fn default_crossover_is_geometric_mean() {
    let sh = Shape {
        dc_gain: 0.002,
        hf_gain: 0.2,
        crossover_hz: 300.0,
        order: 1,
        crossover_gain: None,
    };
    let w = WeightEntry::Shape(sh).to_scalar("u").unwrap();
    assert!((w.magnitude_hz(300.0) / (0.002f64 * 0.2).sqrt() - 1.0).abs() < 1e-12);
}

#[test]
fn zpk_magnitude_matches_formula_and_hz_unit() {
    // W(s) = 3 (s + 10)(s + 200) / ((s + 50)(s + 1000)(s + 4))
    let e = WeightEntry::Zpk(Zpk {
        gain: 3.0,
        zeros: vec![-10.0, -200.0],
        poles: vec![-50.0, -1000.0, -4.0],
        unit: RootUnit::RadPerSec,
    });
    let w = e.to_scalar("x").unwrap();
    let sys = w.state_space();
    for om in [0.0, 0.3, 7.0, 120.0, 4e3, 1e6] {
        let s = Complex64::new(0.0, om);
        let direct = 3.0 * (s + 10.0) * (s + 200.0) / ((s + 50.0) * (s + 1000.0) * (s + 4.0));
        assert!((w.eval(s) - direct).norm() <= 1e-14 * direct.norm());
        assert!((ss_eval(&sys, s) - direct).norm() <= 1e-12 * direct.norm());
    }
    let hz = WeightEntry::Zpk(Zpk {
        gain: 1.0,
        zeros: vec![],
        poles: vec![-1.0],
        unit: RootUnit::Hz,
    })
    .to_scalar("x")
    .unwrap();
    assert!((hz.poles[0] + 2.0 * PI).abs() < 1e-15);
    // 1/(s + 2π) at f = 1 Hz: 1/(2π√2)
    assert!((hz.magnitude_hz(1.0) - 1.0 / (2.0 * PI * 2f64.sqrt())).abs() < 1e-15);
}

#[test]
fn invalid_entries_are_named() {
    let bad = |e: WeightEntry| e.to_scalar("control.weights.e").unwrap_err().to_string();
    let m = bad(WeightEntry::Constant(-1.0));
    assert!(
        m.contains("control.weights.e") && m.contains("positive"),
        "{m}"
    );
    let m = bad(WeightEntry::Zpk(Zpk {
        gain: 1.0,
        zeros: vec![],
        poles: vec![3.0],
        unit: RootUnit::RadPerSec,
    }));
    assert!(m.contains("pole 3") && m.contains("stable"), "{m}");
    let m = bad(WeightEntry::Zpk(Zpk {
        gain: 1.0,
        zeros: vec![-1.0, -2.0],
        poles: vec![-3.0],
        unit: RootUnit::RadPerSec,
    }));
    assert!(m.contains("improper"), "{m}");
    let m = bad(WeightEntry::Constant(f64::NAN));
    assert!(m.contains("not finite"), "{m}");
    let m = bad(WeightEntry::Shape(Shape {
        dc_gain: 1.0,
        hf_gain: 10.0,
        crossover_hz: 1.0,
        order: 1,
        crossover_gain: Some(20.0),
    }));
    assert!(m.contains("crossover_gain"), "{m}");
    let m = WeightSpec::PerChannel(vec![WeightEntry::Constant(1.0); 3])
        .expand("control.weights.u", 4)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("control.weights.u") && m.contains("3 entries") && m.contains("4 channels"),
        "{m}"
    );
    let m = WeightSpec::PerChannel(vec![WeightEntry::Constant(1.0), WeightEntry::Constant(0.0)])
        .expand("control.weights.u", 2)
        .unwrap_err()
        .to_string();
    assert!(m.contains("control.weights.u[1]"), "{m}");
}

#[test]
fn diagonal_stack_is_block_diagonal() {
    let ws = vec![
        WeightEntry::Constant(2.0).to_scalar("a").unwrap(),
        WeightEntry::Zpk(Zpk {
            gain: 5.0,
            zeros: vec![-1.0],
            poles: vec![-10.0, -20.0],
            unit: RootUnit::RadPerSec,
        })
        .to_scalar("b")
        .unwrap(),
    ];
    let sys = diagonal_state_space(&ws);
    assert_eq!((sys.nstates(), sys.ninputs(), sys.noutputs()), (2, 2, 2));
    assert_eq!(sys.d[(0, 0)], 2.0);
    assert_eq!(sys.b[(0, 0)], 0.0);
    assert_eq!(sys.c[(0, 1)], 0.0);
    let s = Complex64::new(0.0, 3.0);
    let sub = StateSpace {
        a: sys.a.clone(),
        b: sys.b.columns(1, 1).into_owned(),
        c: sys.c.rows(1, 1).into_owned(),
        d: sys.d.view((1, 1), (1, 1)).into_owned(),
    };
    assert!((ss_eval(&sub, s) - ws[1].eval(s)).norm() < 1e-12);
}

#[test]
fn toml_forms_parse() {
    #[derive(Deserialize)]
    struct T {
        w: WeightsConfig,
    }
    let t: T = toml::from_str(
        "[w]\nu = 0.002\ne = [{ gain = 1.0, zeros = [-1.0], poles = [-2.0] }, 3.0]\n\
         n = { dc_gain = 1e-6, hf_gain = 1e-4, crossover_hz = 100.0 }\n\
         d = { gain = 1.0, poles = [-1.0], unit = \"hz\" }\n",
    )
    .unwrap();
    assert_eq!(t.w.u, WeightSpec::All(WeightEntry::Constant(0.002)));
    assert!(matches!(&t.w.e, WeightSpec::PerChannel(v) if v.len() == 2));
    assert!(matches!(&t.w.n, WeightSpec::All(WeightEntry::Shape(s)) if s.order == 1));
    assert!(matches!(&t.w.d, WeightSpec::All(WeightEntry::Zpk(z)) if z.unit == RootUnit::Hz));
}
