//! The sampled-data runtime of an LTI controller, as the controller FMU runs it.
//!
//! Between communication points the controller's input is held (zero-order
//! hold, y(t) = y_k on [t_k, t_k + h)), so its continuous-time dynamics
//! dx/dt = A x + B y integrate exactly to
//!
//! ```text
//! x_{k+1} = A_d(h) x_k + B_d(h) y_k,   A_d = e^{A h},   B_d = ∫₀ʰ e^{A s} ds · B
//! u_k     = sat(C x_k + D y_k),        sat(v)_i = min(max(v_i, -u_max), u_max)
//! ```
//!
//! (`lti::discretize::ZohStepper`, Van Loan's augmented exponential, cached per
//! step size: [`ZOH_CACHE_SIZE`] sizes are kept, so alternating step sizes do
//! not recompute), so a step costs one dense matrix–vector product with
//! [A_d B_d]. A step whose new state would leave double range is refused with
//! the state kept.
//!
//! Saturation acts on the output only; the controller state evolves linearly
//! from the unsaturated law (no anti-windup — the paper's design has none).
//! `u_max` = 0 is allowed: it switches the actuators off (u ≡ 0) while the
//! controller keeps running, and every channel with a nonzero demand counts as
//! saturated.
//!
//! **Huge inputs still saturate.** C x + D y is summed in plain floating point;
//! if that sum is not finite although every term's factors are (a product or a
//! partial sum beyond double range, e.g. inf − inf = NaN), it is summed again
//! with every product split into mantissa and exponent, which cannot overflow:
//! the result is the correctly signed value or ±inf, so sat() gives ±u_max and
//! the step counts the channel, never NaN.
//!
//! **Saturation count.** At every [`ControllerRuntime::step`] the runtime adds
//! the number of output channels whose unsaturated value at the start of the
//! step, |C x_k + D y_k|, exceeds `u_max` — i.e. the number of (step, channel)
//! pairs that were saturated. Outputs read between steps do not count.

use std::sync::Arc;

use lti::discretize::{DiscretizeError, ZohStepper};
use nalgebra::{DMatrix, DVector};

use crate::file::ControllerFile;

/// How many distinct step sizes keep their discretization cached.
pub const ZOH_CACHE_SIZE: usize = 4;

/// Error of the controller runtime.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RuntimeError {
    /// An input index is out of range.
    #[error("controller input index {index} out of range (ny = {ny})")]
    InputIndex {
        /// Index given (0-based).
        index: usize,
        /// Number of inputs.
        ny: usize,
    },
    /// A slice has the wrong length.
    #[error("controller {what}: {found} values given, expected {expected}")]
    Length {
        /// What was set (`inputs`, `state`).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A value is NaN or infinite (or `u_max` negative).
    #[error("controller {what} = {value}: {reason}")]
    BadValue {
        /// What was set.
        what: String,
        /// The value.
        value: f64,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The discretization failed (h ≤ 0, or e^{A h} overflows for an unstable K).
    #[error(transparent)]
    Discretize(#[from] DiscretizeError),
}

/// A running controller: state x, held input y, limit `u_max`, saturation count.
/// Cloning is cheap apart from the state vectors (matrices and cached pairs are shared).
#[derive(Debug, Clone)]
pub struct ControllerRuntime {
    c: Arc<DMatrix<f64>>,
    d: Arc<DMatrix<f64>>,
    u_max: f64,
    x: DVector<f64>,
    y: DVector<f64>,
    saturation_count: u64,
    stepper: ZohStepper,
}

/// The parts of a runtime's state, borrowed for an FMU-state snapshot.
#[derive(Debug)]
pub struct StateParts<'a> {
    /// Controller state x.
    pub x: &'a mut [f64],
    /// Held inputs y.
    pub y: &'a mut [f64],
    /// Saturation limit.
    pub u_max: &'a mut f64,
    /// Saturation count.
    pub saturation_count: &'a mut u64,
}

/// The rule for `u_max`: finite and ≥ 0.
fn check_u_max(u_max: f64) -> Result<(), RuntimeError> {
    if u_max.is_finite() && u_max >= 0.0 {
        Ok(())
    } else {
        Err(RuntimeError::BadValue {
            what: "u_max".into(),
            value: u_max,
            reason: "must be finite and >= 0",
        })
    }
}

impl ControllerRuntime {
    /// A runtime at rest (x = 0, y = 0, count 0) with `u_max` from the file.
    pub fn new(file: &ControllerFile) -> Self {
        let n = file.order();
        // A validated file has finite matrices of matching shapes.
        let stepper = ZohStepper::new(file.a().clone(), file.b().clone(), ZOH_CACHE_SIZE)
            .expect("a validated controller file has a finite, well-shaped (A, B)");
        ControllerRuntime {
            c: Arc::new(file.c().clone()),
            d: Arc::new(file.d().clone()),
            u_max: file.u_max(),
            x: DVector::zeros(n),
            y: DVector::zeros(file.ninputs()),
            saturation_count: 0,
            stepper,
        }
    }

    /// Number of states n.
    pub fn order(&self) -> usize {
        self.x.len()
    }

    /// Number of inputs ny.
    pub fn ninputs(&self) -> usize {
        self.y.len()
    }

    /// Number of outputs nu.
    pub fn noutputs(&self) -> usize {
        self.d.nrows()
    }

    /// The saturation limit \[V\].
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// Sets the saturation limit; it must be finite and ≥ 0 (0: actuators off).
    pub fn set_u_max(&mut self, u_max: f64) -> Result<(), RuntimeError> {
        check_u_max(u_max)?;
        self.u_max = u_max;
        Ok(())
    }

    /// Sets input `index` (0-based) to a finite value.
    pub fn set_input(&mut self, index: usize, value: f64) -> Result<(), RuntimeError> {
        let ny = self.y.len();
        if index >= ny {
            return Err(RuntimeError::InputIndex { index, ny });
        }
        if !value.is_finite() {
            return Err(RuntimeError::BadValue {
                what: format!("input {}", index + 1),
                value,
                reason: "must be finite",
            });
        }
        self.y[index] = value;
        Ok(())
    }

    /// Sets all inputs at once (nothing changes if any is invalid).
    pub fn set_inputs(&mut self, y: &[f64]) -> Result<(), RuntimeError> {
        check_vec("inputs", y, self.y.len())?;
        self.y.copy_from_slice(y);
        Ok(())
    }

    /// The held inputs y.
    pub fn inputs(&self) -> &[f64] {
        self.y.as_slice()
    }

    /// The controller state x.
    pub fn state(&self) -> &[f64] {
        self.x.as_slice()
    }

    /// Overwrites the state (e.g. an initial condition).
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), RuntimeError> {
        check_vec("state", x, self.x.len())?;
        self.x.copy_from_slice(x);
        Ok(())
    }

    /// Total (step, channel) saturations so far (see module doc).
    pub fn saturation_count(&self) -> u64 {
        self.saturation_count
    }

    /// Overwrites the saturation count (FMU-state restore).
    pub fn set_saturation_count(&mut self, count: u64) {
        self.saturation_count = count;
    }

    /// The state, inputs, limit and count, borrowed (for an FMU-state snapshot). After
    /// writing through them, call [`Self::check_restored`].
    pub fn state_parts(&mut self) -> StateParts<'_> {
        StateParts {
            x: self.x.as_mut_slice(),
            y: self.y.as_mut_slice(),
            u_max: &mut self.u_max,
            saturation_count: &mut self.saturation_count,
        }
    }

    /// Checks what [`Self::state_parts`] received: the same rules as the setters.
    pub fn check_restored(&self) -> Result<(), RuntimeError> {
        check_u_max(self.u_max)?;
        check_vec("state", self.x.as_slice(), self.x.len())?;
        check_vec("inputs", self.y.as_slice(), self.y.len())
    }

    /// Unsaturated output v_i = (C x + D y)_i, never NaN for finite x and y (see the
    /// module doc: beyond double range it is ±inf with the sign of the exact sum).
    pub fn raw_output(&self, i: usize) -> f64 {
        let terms = || {
            let cx = (0..self.x.len()).map(move |j| (self.c[(i, j)], self.x[j]));
            let dy = (0..self.y.len()).map(move |j| (self.d[(i, j)], self.y[j]));
            cx.chain(dy)
        };
        let v = terms().fold(0.0, |s, (a, b)| s + a * b);
        if v.is_finite() {
            v
        } else {
            wide_dot(terms())
        }
    }

    /// Saturated output u_i = sat(C x + D y)_i at the current state and inputs.
    pub fn output(&self, i: usize) -> f64 {
        self.raw_output(i).clamp(-self.u_max, self.u_max)
    }

    /// All saturated outputs into `u` (length nu).
    pub fn outputs_into(&self, u: &mut [f64]) {
        for (i, ui) in u.iter_mut().enumerate().take(self.noutputs()) {
            *ui = self.output(i);
        }
    }

    /// All saturated outputs.
    pub fn outputs(&self) -> Vec<f64> {
        let mut u = vec![0.0; self.noutputs()];
        self.outputs_into(&mut u);
        u
    }

    /// The step sizes whose ZOH pairs are cached, most recently used first.
    pub fn cached_steps(&self) -> Vec<f64> {
        self.stepper.cached_steps()
    }

    /// Advances from t_k to t_k + h with the inputs held: counts this step's
    /// saturated channels, then x ← A_d x + B_d y. On error nothing changes.
    pub fn step(&mut self, h: f64) -> Result<(), RuntimeError> {
        let saturated = (0..self.noutputs())
            .filter(|&i| self.raw_output(i).abs() > self.u_max)
            .count() as u64;
        self.stepper.step(&mut self.x, &self.y, h)?;
        self.saturation_count = self.saturation_count.saturating_add(saturated);
        Ok(())
    }

    /// Back to rest: x = 0, y = 0, count 0 (`u_max` and the cache are kept).
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.y.fill(0.0);
        self.saturation_count = 0;
    }
}

/// Σ a_k b_k for finite a_k, b_k without spurious overflow: every product is split into
/// mantissa m ∈ [1, 4) and exponent e (the factors' exponents added as integers), the
/// mantissas are summed scaled by 2^(e − e_max), and the sum is scaled back by 2^e_max.
/// The result is finite when the exact sum is representable, ±inf (with its sign) when it
/// is beyond double range, never NaN. Terms more than ~2¹⁰⁷⁴ below the largest vanish,
/// which is below the rounding error of the sum anyway.
fn wide_dot(terms: impl Iterator<Item = (f64, f64)> + Clone) -> f64 {
    let split = |v: f64| -> (f64, i32) {
        if v == 0.0 {
            return (0.0, 0);
        }
        let (v, shift) = if v.abs() < f64::MIN_POSITIVE {
            (v * 2f64.powi(64), -64) // subnormal: make it normal first
        } else {
            (v, 0)
        };
        let bits = v.to_bits();
        let e = ((bits >> 52) & 0x7ff) as i32 - 1023;
        let m = f64::from_bits((bits & !(0x7ff << 52)) | (1023 << 52));
        (m, e + shift)
    };
    let products = || {
        terms.clone().map(move |(a, b)| {
            let ((ma, ea), (mb, eb)) = (split(a), split(b));
            (ma * mb, ea + eb)
        })
    };
    let Some(e_max) = products().filter(|&(m, _)| m != 0.0).map(|(_, e)| e).max() else {
        return 0.0;
    };
    let s = products().fold(0.0, |s, (m, e)| s + m * pow2(e - e_max));
    if s == 0.0 {
        return 0.0;
    }
    // s · 2^e_max in steps that cannot produce 0·inf.
    let mut r = s;
    let mut k = e_max;
    while k > 1000 && r.is_finite() {
        r *= pow2(1000);
        k -= 1000;
    }
    while k < -1000 && r != 0.0 {
        r *= pow2(-1000);
        k += 1000;
    }
    r * pow2(k)
}

/// 2^k for |k| ≤ 1023 exactly, 0 below (gradual underflow ignored: only used for terms
/// ≥ 2¹⁰⁰⁰ below the largest), inf above.
fn pow2(k: i32) -> f64 {
    if k < -1022 {
        0.0
    } else if k > 1023 {
        f64::INFINITY
    } else {
        f64::from_bits(((k + 1023) as u64) << 52)
    }
}

fn check_vec(what: &'static str, v: &[f64], expected: usize) -> Result<(), RuntimeError> {
    if v.len() != expected {
        return Err(RuntimeError::Length {
            what,
            expected,
            found: v.len(),
        });
    }
    if let Some((i, &value)) = v.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(RuntimeError::BadValue {
            what: format!("{what}[{}]", i + 1),
            value,
            reason: "must be finite",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::file::Provenance;
    use lti::statespace::StateSpace;

    fn file(ss: StateSpace, u_max: f64) -> ControllerFile {
        let order = ss.nstates();
        ControllerFile::new(
            &ss,
            u_max,
            Provenance {
                gamma: None,
                method: "test".into(),
                created: "2026-12-14T00:00:00Z".into(),
                plant_config_hash: String::new(),
                order,
                notes: String::new(),
                extra: Default::default(),
            },
        )
        .unwrap()
    }

    /// First-order lag K(s) = k / (τ s + 1) realized as dx/dt = -x/τ + y/τ, u = k x.
    /// With y held at 1 from x = 0: x(t) = 1 - e^{-t/τ} exactly, for any step
    /// sequence (ZOH is exact for a held input). Tolerance: the only error is the
    /// exponential's round-off plus accumulation over the steps, ~ 1e-15 per step.
    #[test]
    fn first_order_lag_matches_analytic_with_variable_steps() {
        let tau = 0.05;
        let k = 3.0;
        let ss = StateSpace::new(
            DMatrix::from_element(1, 1, -1.0 / tau),
            DMatrix::from_element(1, 1, 1.0 / tau),
            DMatrix::from_element(1, 1, k),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let mut rt = ControllerRuntime::new(&file(ss, 500.0));
        rt.set_input(0, 1.0).unwrap();
        let mut t = 0.0;
        for (i, h) in [1e-3, 2e-3, 1e-3, 5e-4, 3e-3, 1e-3, 2e-3, 7e-3]
            .iter()
            .cycle()
            .take(80)
            .enumerate()
        {
            rt.step(*h).unwrap();
            t += h;
            let exact = k * (1.0 - (-t / tau).exp());
            assert!(
                (rt.output(0) - exact).abs() < 1e-13,
                "step {i}: {} vs {exact}",
                rt.output(0)
            );
        }
        assert!(rt.cached_steps().len() <= ZOH_CACHE_SIZE);
    }

    /// Harmonic-oscillator controller: A = [0 ω; -ω 0] rotates x exactly by ω h
    /// per step; compare with the rotation after many steps.
    #[test]
    fn rotation_is_exact_and_feedthrough_saturates() {
        let w = 2.0 * std::f64::consts::PI * 10.0;
        let ss = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]),
            DMatrix::zeros(2, 1),
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 100.0]),
        )
        .unwrap();
        let mut rt = ControllerRuntime::new(&file(ss, 2.0));
        rt.set_state(&[1.0, 0.0]).unwrap();
        let h = 1e-4;
        for _ in 0..1000 {
            rt.step(h).unwrap();
        }
        let th = w * h * 1000.0;
        // x(t) = [cos θ, -sin θ]; 1000 products of a rotation matrix with entries
        // accurate to ~eps: error ≲ 1000 · eps · few.
        assert!((rt.state()[0] - th.cos()).abs() < 1e-12);
        assert!((rt.state()[1] + th.sin()).abs() < 1e-12);
        assert_eq!(rt.saturation_count(), 0);
        // Feedthrough: u_2 = x_2 + 100 y saturates at u_max = 2.
        rt.set_input(0, 0.5).unwrap();
        assert_eq!(rt.output(1), 2.0);
        assert!((rt.raw_output(1) - (rt.state()[1] + 50.0)).abs() < 1e-12);
        rt.set_input(0, -0.5).unwrap();
        assert_eq!(rt.output(1), -2.0);
        // Two steps with channel 2 saturated → count 2 (channel 1 stays within |x| ≤ 1).
        rt.step(h).unwrap();
        rt.step(h).unwrap();
        assert_eq!(rt.saturation_count(), 2);
        rt.set_u_max(1000.0).unwrap();
        rt.step(h).unwrap();
        assert_eq!(rt.saturation_count(), 2);
        // u_max = 0 switches the actuators off: u ≡ 0, every nonzero demand counts.
        rt.set_u_max(0.0).unwrap();
        assert_eq!(rt.output(1), 0.0);
        rt.step(h).unwrap();
        assert_eq!(rt.saturation_count(), 4);
        assert!(rt.set_u_max(-1e-300).is_err());
        assert!(rt.set_u_max(f64::NAN).is_err());
        assert!(rt.set_u_max(f64::INFINITY).is_err());
    }

    /// The overflow-free sum against exact answers: (1e300·1e10) − (5e299·1e10) =
    /// 5e309 > f64::MAX → +inf; the mirror → −inf; equal products → exactly 0; a sum
    /// whose partial sum overflows but whose total is representable comes back finite
    /// (1e308 + 1e308 − 1e308 = 1e308, to the rounding of the mantissa sum); and on
    /// ordinary values it agrees with the plain sum to a few ulps.
    #[test]
    fn wide_dot_never_gives_nan() {
        assert_eq!(
            wide_dot([(1e10, 1e300), (-1e10, 5e299)].into_iter()),
            f64::INFINITY
        );
        assert_eq!(
            wide_dot([(1e10, 5e299), (-1e10, 1e300)].into_iter()),
            f64::NEG_INFINITY
        );
        assert_eq!(wide_dot([(1e10, 1e300), (-1e10, 1e300)].into_iter()), 0.0);
        let v = wide_dot([(1.0, 1e308), (1.0, 1e308), (-1.0, 1e308)].into_iter());
        assert!((v - 1e308).abs() <= 4.0 * f64::EPSILON * 1e308, "{v}");
        let t = [(0.3, -2.5), (1e-3, 7.0), (-4.0, 0.125), (5e-320, 3.0)];
        let plain = t.iter().fold(0.0, |s, (a, b)| s + a * b);
        let w = wide_dot(t.into_iter());
        assert!(
            (w - plain).abs() <= 4.0 * f64::EPSILON * 1.0,
            "{w} vs {plain}"
        );
        assert_eq!(wide_dot(std::iter::empty()), 0.0);
        assert_eq!(wide_dot([(0.0, 1e308)].into_iter()), 0.0);
    }

    /// A static gain whose products overflow still saturates with the right sign and
    /// counts (not NaN, and the saturation is counted).
    #[test]
    fn huge_inputs_saturate_with_the_right_sign() {
        let ss = StateSpace::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, 2),
            DMatrix::zeros(1, 0),
            DMatrix::from_row_slice(1, 2, &[1e10, -1e10]),
        )
        .unwrap();
        let mut rt = ControllerRuntime::new(&file(ss, 10.0));
        rt.set_inputs(&[1e300, 5e299]).unwrap();
        assert_eq!(rt.output(0), 10.0);
        rt.step(0.1).unwrap();
        rt.set_inputs(&[5e299, 1e300]).unwrap();
        assert_eq!(rt.output(0), -10.0);
        rt.step(0.1).unwrap();
        assert_eq!(rt.saturation_count(), 2);
    }

    #[test]
    fn static_gain_and_errors() {
        let ss = StateSpace::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, 2),
            DMatrix::zeros(1, 0),
            DMatrix::from_row_slice(1, 2, &[2.0, -1.0]),
        )
        .unwrap();
        let mut rt = ControllerRuntime::new(&file(ss, 10.0));
        rt.set_inputs(&[3.0, 1.0]).unwrap();
        assert_eq!(rt.outputs(), vec![5.0]);
        rt.set_inputs(&[30.0, 1.0]).unwrap();
        assert_eq!(rt.outputs(), vec![10.0]);
        rt.step(0.1).unwrap();
        assert_eq!(rt.saturation_count(), 1);
        assert!(matches!(
            rt.set_input(2, 1.0),
            Err(RuntimeError::InputIndex { index: 2, ny: 2 })
        ));
        assert!(rt.set_input(0, f64::INFINITY).is_err());
        assert!(matches!(
            rt.set_inputs(&[1.0]),
            Err(RuntimeError::Length { .. })
        ));
        let before = rt.inputs().to_vec();
        assert!(rt.set_inputs(&[1.0, f64::NAN]).is_err());
        assert_eq!(rt.inputs(), &before[..]);
        assert!(rt.step(0.0).is_err());
        assert!(rt.step(-1.0).is_err());
        assert_eq!(rt.saturation_count(), 1);
        rt.reset();
        assert_eq!((rt.saturation_count(), rt.inputs()), (0, &[0.0, 0.0][..]));
    }
}
