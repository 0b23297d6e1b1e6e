//! The minimax descent against closed forms: a piecewise-linear maximum, the
//! L-BFGS direction on a quadratic, and a box projection.

use lti::minimax::{minimize_peak, soft_max, Evaluation, LbfgsHistory};

/// `max_i |x − c_i|` over points on a line has its minimum at the middle
/// of the extreme points, with value half their distance (a closed form):
/// the soft maximum's bias at the last temperature (`τ ln 2` at most for
/// two active values, τ = 1e-3·peak) bounds the gap.
#[test]
fn reaches_the_minimax_point_of_a_piecewise_linear_maximum() {
    let centres = [-1.5, 0.2, 2.5, 0.9];
    let eval = |x: &[f64], tau: f64, grad: bool| {
        // |x − c| as the maximum of ±(x − c): smooth pieces
        let vals: Vec<Vec<f64>> = centres.iter().map(|c| vec![x[0] - c, c - x[0]]).collect();
        let (peak, soft, sum) = soft_max(&vals, tau);
        let g = if grad {
            let d: f64 = vals
                .iter()
                .flat_map(|v| [(v[0], 1.0), (v[1], -1.0)])
                .map(|(v, s)| s * ((v - peak) / tau).exp() / sum)
                .sum();
            vec![d]
        } else {
            Vec::new()
        };
        Evaluation {
            soft,
            peak,
            grad: g,
        }
    };
    let (start, best, x) = minimize_peak(vec![7.0], (&[1e-1, 1e-2, 1e-3], 200), eval, |_| ());
    assert!((start - 8.5).abs() < 1e-12);
    assert!((x[0] - 0.5).abs() < 2e-3 * 2.0, "x {}", x[0]);
    assert!(best >= 2.0 && best - 2.0 < 2e-3 * 2.0, "peak {best}");
}

/// On a quadratic `½ xᵀ A x` with A = diag(2, 5), the pairs of the two
/// coordinate steps determine A exactly, so the two-loop direction is the
/// Newton step `−A⁻¹ g` (an independent closed form).
#[test]
fn two_loop_recursion_is_the_newton_step_of_a_quadratic() {
    let a = [2.0, 5.0];
    let mut hist = LbfgsHistory::new(2);
    hist.push(vec![1.0, 0.0], vec![a[0], 0.0], a[0]);
    hist.push(vec![0.0, 1.0], vec![0.0, a[1]], a[1]);
    let g = [0.7, -1.3];
    let d = hist.direction(&g, || unreachable!("pairs exist"));
    assert!((d[0] + g[0] / a[0]).abs() < 1e-15, "d {d:?}");
    assert!((d[1] + g[1] / a[1]).abs() < 1e-15, "d {d:?}");
    // beyond its memory the oldest pair goes; without pairs H₀ is the given scale
    hist.push(vec![1.0, 1.0], vec![a[0], a[1]], a[0] + a[1]);
    assert_eq!(hist.len(), 2);
    hist.clear();
    assert_eq!(hist.direction(&g, || 0.5), vec![-0.35, 0.65]);
}

/// A projection onto a box is respected: the unconstrained minimum of the
/// maximum lies outside, so the result sits on the box's bound.
#[test]
fn projection_keeps_the_iterates_admissible() {
    let eval = |x: &[f64], tau: f64, grad: bool| {
        let vals = vec![vec![(x[0] - 3.0).powi(2), (x[1] + 1.0).powi(2)]];
        let (peak, soft, sum) = soft_max(&vals, tau);
        let w: Vec<f64> = vals[0]
            .iter()
            .map(|v| ((v - peak) / tau).exp() / sum)
            .collect();
        Evaluation {
            soft,
            peak,
            grad: if grad {
                vec![w[0] * 2.0 * (x[0] - 3.0), w[1] * 2.0 * (x[1] + 1.0)]
            } else {
                Vec::new()
            },
        }
    };
    let clamp = |x: &mut [f64]| x.iter_mut().for_each(|v| *v = v.clamp(-0.5, 1.0));
    let (_, best, x) = minimize_peak(vec![0.0, 0.0], (&[1e-1, 1e-2, 1e-3], 200), eval, clamp);
    assert!(x.iter().all(|v| (-0.5..=1.0).contains(v)));
    // the box's best point: x0 = 1 (value 4), x1 anywhere with (x1+1)² ≤ 4
    assert!((x[0] - 1.0).abs() < 1e-9, "x0 {}", x[0]);
    assert!((best - 4.0).abs() < 1e-9, "peak {best}");
}
