//! Minimising a maximum over a frequency grid: L-BFGS on its soft maximum.
//!
//! A peak over a grid of a per-point value (a scaled loop's largest eigen- or
//! singular value, relative to a per-point scale) is not smooth, so it is
//! replaced by the soft maximum
//!
//! ```text
//! f_τ(x) = τ ln Σ_i exp(v_i(x)/τ),   max_i v_i ≤ f_τ ≤ max_i v_i + τ ln(count),
//! ```
//!
//! which L-BFGS minimises at decreasing temperatures `τ` (e.g. 1e-1, 1e-2, 1e-3
//! times the best peak so far); the point kept is the one with the lowest *exact*
//! peak seen. The quasi-Newton part is [`LbfgsHistory`]: the curvature pairs and
//! the two-loop recursion, with `H₀ = sᵀy/yᵀy` of the newest pair.
//!
//! One module serves every minimax search of the crate: [`minimize_peak`] (Armijo
//! backtracking) drives the D-fit refinement ([`crate::musyn::d_refinement`]) and the
//! matrix-G refinement ([`crate::musyn::g_refinement`]); the μ upper bound
//! ([`crate::mu::mu_upper`]) runs its own line search and stopping rule over the same
//! [`LbfgsHistory`] and [`dot`]. The tests check the recursion against the exact
//! inverse Hessian of a quadratic and the search against known minima.

/// The soft maximum of a set of values at one parameter vector.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// `peak + τ ln Σ exp((v_i − peak)/τ)`.
    pub soft: f64,
    /// The exact maximum of the values.
    pub peak: f64,
    /// Gradient of `soft` (empty when not asked for).
    pub grad: Vec<f64>,
}

impl Evaluation {
    /// The soft maximum and the peak of a search's value-only trial (no gradient).
    pub fn without_gradient(soft: f64, peak: f64) -> Self {
        Self {
            soft,
            peak,
            grad: Vec::new(),
        }
    }
}

/// The peak, the soft maximum and the normalising sum `Σ exp((v − peak)/τ)`
/// of `values` (grouped per grid point) at temperature `tau`; the weight of a
/// value `v` in the soft maximum's gradient is `exp((v − peak)/τ)/sum`.
pub fn soft_max(values: &[Vec<f64>], tau: f64) -> (f64, f64, f64) {
    let peak = values
        .iter()
        .flatten()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let sum: f64 = values
        .iter()
        .map(|g| g.iter().map(|v| ((v - peak) / tau).exp()).sum::<f64>())
        .sum();
    (peak, peak + tau * sum.ln(), sum)
}

/// The sum of per-point gradients of length `n`, in grid order (so the
/// result is bit-identical whatever the threads that computed them).
pub fn sum_gradients(per_point: Vec<Vec<f64>>, n: usize) -> Vec<f64> {
    let mut grad = vec![0.0; n];
    for g in per_point {
        grad.iter_mut().zip(g).for_each(|(a, b)| *a += b);
    }
    grad
}

/// The inner product `aᵀb`, summed in index order.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The curvature pairs of L-BFGS, `(s, y, ρ = 1/(sᵀy))`, newest last; beyond
/// `memory` pairs the oldest is dropped.
#[derive(Debug, Clone)]
pub struct LbfgsHistory {
    /// The pairs `(s, y, ρ)`, oldest first.
    pairs: std::collections::VecDeque<(Vec<f64>, Vec<f64>, f64)>,
    memory: usize,
}

impl LbfgsHistory {
    /// An empty history keeping at most `memory` pairs.
    pub fn new(memory: usize) -> Self {
        LbfgsHistory {
            pairs: std::collections::VecDeque::with_capacity(memory),
            memory,
        }
    }

    /// The number of pairs kept (at most `memory`).
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// True before the first pair (and after [`LbfgsHistory::clear`]).
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Forgets every pair (a restart from steepest descent).
    pub fn clear(&mut self) {
        self.pairs.clear();
    }

    /// Records the step `s` and gradient change `y` with `sy = sᵀy > 0`.
    pub fn push(&mut self, s: Vec<f64>, y: Vec<f64>, sy: f64) {
        if self.pairs.len() == self.memory {
            self.pairs.pop_front();
        }
        self.pairs.push_back((s, y, 1.0 / sy));
    }

    /// The quasi-Newton direction `−H g` by the two-loop recursion, with the
    /// initial inverse Hessian `H₀ = (sᵀy / yᵀy) I` of the newest pair, or
    /// `first_scale() I` while there is none.
    pub fn direction(&self, grad: &[f64], first_scale: impl FnOnce() -> f64) -> Vec<f64> {
        let mut d: Vec<f64> = grad.iter().map(|v| -v).collect();
        let mut alphas = Vec::with_capacity(self.pairs.len());
        for (s, y, rho) in self.pairs.iter().rev() {
            let a = rho * dot(s, &d);
            d.iter_mut().zip(y).for_each(|(di, yi)| *di -= a * yi);
            alphas.push(a);
        }
        let h0 = self
            .pairs
            .back()
            .map_or_else(first_scale, |(s, y, _)| dot(s, y) / dot(y, y));
        d.iter_mut().for_each(|v| *v *= h0);
        for ((s, y, rho), a) in self.pairs.iter().zip(alphas.iter().rev()) {
            let b = rho * dot(y, &d);
            d.iter_mut().zip(s).for_each(|(di, si)| *di += (a - b) * si);
        }
        d
    }
}

/// Minimises the peak of `eval` from `x0`. `eval(x, τ, want_grad)` returns
/// the soft maximum at temperature `τ` (and its gradient when asked);
/// `project` maps a trial point back into the admissible set (identity when
/// every point is admissible). The temperatures are `temperatures` times the
/// best peak so far, in turn; at most `iters` L-BFGS steps (12 pairs,
/// Armijo backtracking) at each. Returns the exact peak at `x0`, the lowest
/// exact peak seen, and the point where it was seen.
pub fn minimize_peak(
    x0: Vec<f64>,
    (temperatures, iters): (&[f64], usize),
    eval: impl Fn(&[f64], f64, bool) -> Evaluation,
    project: impl Fn(&mut [f64]),
) -> (f64, f64, Vec<f64>) {
    let start = eval(&x0, 1.0, false).peak;
    let (mut best_peak, mut best_x) = (start, x0);
    for &trel in temperatures {
        let tau = trel * best_peak.abs().max(1e-12);
        let mut x = best_x.clone();
        let mut e = eval(&x, tau, true);
        let mut hist = LbfgsHistory::new(12);
        for _ in 0..iters {
            let d = hist.direction(&e.grad, || trel / dot(&e.grad, &e.grad).sqrt().max(1e-300));
            let slope = dot(&e.grad, &d);
            if slope >= 0.0 {
                if hist.is_empty() {
                    break;
                }
                hist.clear();
                continue;
            }
            // Armijo backtracking
            let mut step = 1.0;
            let mut accepted = None;
            for _ in 0..30 {
                let mut xt: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + step * b).collect();
                project(&mut xt);
                let et = eval(&xt, tau, true);
                if et.soft <= e.soft + 1e-4 * step * slope {
                    accepted = Some((xt, et));
                    break;
                }
                step *= 0.5;
            }
            let Some((xt, et)) = accepted else { break };
            let s: Vec<f64> = xt.iter().zip(&x).map(|(a, b)| a - b).collect();
            let y: Vec<f64> = et.grad.iter().zip(&e.grad).map(|(a, b)| a - b).collect();
            let sy = dot(&s, &y);
            if sy > 1e-300 {
                hist.push(s, y, sy);
            }
            let small = (e.soft - et.soft).abs() <= 1e-9 * e.soft.abs().max(1e-300);
            x = xt;
            e = et;
            if e.peak < best_peak {
                best_peak = e.peak;
                best_x = x.clone();
            }
            if small {
                break;
            }
        }
    }
    (start, best_peak, best_x)
}
