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
//! (`lti::discretize::zoh`, Van Loan's augmented exponential). The pair is
//! cached per step size (keyed by the exact bits of h; a few sizes are kept,
//! so alternating step sizes do not recompute), so a step costs one dense
//! matrix–vector product with [A_d B_d].
//!
//! Saturation acts on the output only; the controller state evolves linearly
//! from the unsaturated law (no anti-windup — the paper's design has none).
//!
//! **Saturation count.** At every [`ControllerRuntime::step`] the runtime adds
//! the number of output channels whose unsaturated value at the start of the
//! step, |C x_k + D y_k|, exceeds `u_max` — i.e. the number of (step, channel)
//! pairs that were saturated. Outputs read between steps do not count.

use lti::discretize::{zoh, DiscretizeError, Zoh};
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
    /// A value is NaN or infinite (or `u_max` not > 0).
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
#[derive(Debug, Clone)]
pub struct ControllerRuntime {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    u_max: f64,
    x: DVector<f64>,
    y: DVector<f64>,
    saturation_count: u64,
    /// Most recently used first.
    cache: Vec<Zoh>,
    /// Scratch for the next state, so a step does not allocate.
    x_next: DVector<f64>,
}

impl ControllerRuntime {
    /// A runtime at rest (x = 0, y = 0, count 0) with `u_max` from the file.
    pub fn new(file: &ControllerFile) -> Self {
        let n = file.order();
        ControllerRuntime {
            a: file.a.clone(),
            b: file.b.clone(),
            c: file.c.clone(),
            d: file.d.clone(),
            u_max: file.u_max,
            x: DVector::zeros(n),
            y: DVector::zeros(file.ninputs()),
            saturation_count: 0,
            cache: Vec::with_capacity(ZOH_CACHE_SIZE),
            x_next: DVector::zeros(n),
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

    /// The saturation limit [V].
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// Sets the saturation limit; it must be finite and > 0.
    pub fn set_u_max(&mut self, u_max: f64) -> Result<(), RuntimeError> {
        if !(u_max.is_finite() && u_max > 0.0) {
            return Err(RuntimeError::BadValue {
                what: "u_max".into(),
                value: u_max,
                reason: "must be finite and > 0",
            });
        }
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

    /// Unsaturated output v_i = (C x + D y)_i.
    pub fn raw_output(&self, i: usize) -> f64 {
        let mut v = 0.0;
        for j in 0..self.x.len() {
            v += self.c[(i, j)] * self.x[j];
        }
        for j in 0..self.y.len() {
            v += self.d[(i, j)] * self.y[j];
        }
        v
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

    /// Moves the ZOH pair for step `h` to the front of the cache, computing it
    /// if it is not there.
    fn prepare(&mut self, h: f64) -> Result<(), RuntimeError> {
        if let Some(pos) = self.cache.iter().position(|z| z.h.to_bits() == h.to_bits()) {
            if pos != 0 {
                let z = self.cache.remove(pos);
                self.cache.insert(0, z);
            }
        } else {
            let z = zoh(&self.a, &self.b, h)?;
            if self.cache.len() == ZOH_CACHE_SIZE {
                self.cache.pop();
            }
            self.cache.insert(0, z);
        }
        Ok(())
    }

    /// Advances from t_k to t_k + h with the inputs held: counts this step's
    /// saturated channels, then x ← A_d x + B_d y. On error nothing changes.
    pub fn step(&mut self, h: f64) -> Result<(), RuntimeError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(DiscretizeError::InvalidStep { h }.into());
        }
        let saturated = (0..self.noutputs())
            .filter(|&i| self.raw_output(i).abs() > self.u_max)
            .count() as u64;
        if !self.x.is_empty() {
            self.prepare(h)?;
            let z = &self.cache[0];
            // Into scratch, then swap: no allocation per step.
            self.x_next.gemv(1.0, &z.ad, &self.x, 0.0);
            self.x_next.gemv(1.0, &z.bd, &self.y, 1.0);
            std::mem::swap(&mut self.x, &mut self.x_next);
        }
        self.saturation_count += saturated;
        Ok(())
    }

    /// Back to rest: x = 0, y = 0, count 0 (`u_max` and the cache are kept).
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.y.fill(0.0);
        self.saturation_count = 0;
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
        assert!(rt.cache.len() <= ZOH_CACHE_SIZE);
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
        assert!(rt.set_u_max(0.0).is_err());
        assert!(rt.set_u_max(f64::NAN).is_err());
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
