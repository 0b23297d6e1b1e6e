//! Exact zero-order-hold discretization.
//!
//! With the input held constant over each step, u(t) = u_k for t ∈ [t_k, t_k + h),
//! dx/dt = A x + B u integrates exactly to
//!
//! ```text
//! x_{k+1} = A_d x_k + B_d u_k,   A_d = e^{A h},   B_d = ∫₀ʰ e^{A s} ds · B.
//! ```
//!
//! Both blocks come from one exponential of the augmented matrix (Van Loan 1978):
//!
//! ```text
//! exp( [A B; 0 0] · h ) = [A_d B_d; 0 I]
//! ```
//!
//! which needs no inverse of A (A may be singular, e.g. rigid-body or integrator
//! states) and stays accurate for ‖A h‖ ≫ 1 (see `crate::expm`, scaling and
//! squaring with Padé 13 after an exact power-of-two balancing, which also takes care
//! of B in units very different from A's).
//!
//! [`ZohStepper`] is what a sampled-data model runs (both FMUs do): the pair cached per
//! step size (keyed by the bits of h, most recently used first, a fixed number of sizes),
//! so a fixed-step run costs one exponential and a master alternating between a few step
//! sizes (e.g. a shortened last step) never recomputes one; and a step that would leave
//! double range is refused with the state unchanged, so the state is always finite.

use std::sync::Arc;

use nalgebra::{stack, DMatrix, DVector};

use crate::expm::{try_expm, ExpmError};
use crate::shape::{expect_finite, expect_shape, NonFinite, ShapeMismatch};
use crate::statespace::StateSpace;

/// Error of [`zoh`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiscretizeError {
    /// The step is zero, negative or not finite.
    #[error("zoh: step size h = {h} must be finite and > 0")]
    InvalidStep {
        /// The step given.
        h: f64,
    },
    /// A matrix has the wrong shape (`A` or `B`).
    #[error("zoh: {0}")]
    DimensionMismatch(#[from] ShapeMismatch),
    /// A matrix entry is NaN or infinite (`A` or `B`).
    #[error("zoh: {0}")]
    NotFinite(#[from] NonFinite),
    /// The exponential overflowed: ‖A h‖ has eigenvalues with a real part far too
    /// large (unstable and h too long) for double precision.
    #[error("zoh: e^(A h) overflows for h = {h}")]
    Overflow {
        /// The step given.
        h: f64,
    },
    /// ‖[A B]·h‖₁ itself overflows double precision: the step is too long to discretize.
    #[error("zoh: h = {h:e} is too long: the 1-norm of [A B]·h overflows double precision")]
    StepTooLong {
        /// The step given.
        h: f64,
    },
    /// One step would take the state out of double range (A_d x + B_d u overflows); the
    /// state is left as it was.
    #[error(
        "zoh step over h = {h:e}: the new state is not finite (|A_d x + B_d u| exceeds double \
         range); the state before the step is kept"
    )]
    StateOverflow {
        /// The step given.
        h: f64,
    },
}

/// The discrete-time pair of an exact zero-order hold: x⁺ = `ad` x + `bd` u.
#[derive(Debug, Clone, PartialEq)]
pub struct Zoh {
    /// A_d = e^{A h}, n × n.
    pub ad: DMatrix<f64>,
    /// B_d = ∫₀ʰ e^{A s} ds B, n × m.
    pub bd: DMatrix<f64>,
    /// The step h the pair was computed for.
    pub h: f64,
}

impl Zoh {
    /// One step x_{k+1} = A_d x_k + B_d u_k.
    pub fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        &self.ad * x + &self.bd * u
    }
}

/// Exact zero-order-hold discretization of (A, B) with step `h` (see module doc).
///
/// Errors for h ≤ 0 or non-finite, shape mismatch (A n×n, B n×m), non-finite
/// entries, and an overflowing exponential.
// clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
#[allow(clippy::toplevel_ref_arg)]
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> Result<Zoh, DiscretizeError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(DiscretizeError::InvalidStep { h });
    }
    check_pair(a, b)?;
    let (n, m) = (a.nrows(), b.ncols());
    let aug = stack![a * h, b * h; 0, DMatrix::zeros(m, m)];
    let e = match try_expm(&aug) {
        Ok(e) => e,
        Err(ExpmError::Overflow { .. }) => return Err(DiscretizeError::Overflow { h }),
        // Entries of [A B]·h, or its 1-norm, beyond double range.
        Err(_) => return Err(DiscretizeError::StepTooLong { h }),
    };
    Ok(Zoh {
        ad: e.view((0, 0), (n, n)).clone_owned(),
        bd: e.view((0, n), (n, m)).clone_owned(),
        h,
    })
}

/// The discretizations of the last few step sizes, most recently used first: what a
/// stepper keeps so that coming back to a step size costs nothing (keyed by the bits
/// of h).
#[derive(Debug, Clone)]
pub struct StepCache<T> {
    entries: Vec<(f64, Arc<T>)>,
    capacity: usize,
}

impl<T> StepCache<T> {
    /// A cache of at most `capacity` step sizes (at least one).
    pub fn new(capacity: usize) -> Self {
        StepCache {
            entries: Vec::with_capacity(capacity.max(1)),
            capacity: capacity.max(1),
        }
    }

    /// The cached step sizes, most recently used first.
    pub fn steps(&self) -> Vec<f64> {
        self.entries.iter().map(|(h, _)| *h).collect()
    }

    /// The entry for `h`: from the cache (moved to the front), or made by `make` and
    /// cached (evicting the least recently used); an error of `make` caches nothing.
    pub fn get_or_make<E>(
        &mut self,
        h: f64,
        make: impl FnOnce() -> Result<T, E>,
    ) -> Result<Arc<T>, E> {
        if let Some(pos) = self
            .entries
            .iter()
            .position(|(k, _)| k.to_bits() == h.to_bits())
        {
            let e = self.entries.remove(pos);
            let z = e.1.clone();
            self.entries.insert(0, e);
            return Ok(z);
        }
        let z = Arc::new(make()?);
        self.entries.truncate(self.capacity - 1);
        self.entries.insert(0, (h, z.clone()));
        Ok(z)
    }
}

/// The sampled-data stepper x ← A_d(h) x + B_d(h) u of one (A, B) pair, with its
/// per-step-size cache (see the module doc). Cloning is cheap: the matrices and the
/// cached pairs are shared.
#[derive(Debug, Clone)]
pub struct ZohStepper {
    a: Arc<DMatrix<f64>>,
    b: Arc<DMatrix<f64>>,
    /// The pairs of the last step sizes.
    cache: StepCache<Zoh>,
    /// Scratch for the next state, so a step does not allocate.
    next: DVector<f64>,
}

impl ZohStepper {
    /// A stepper for ẋ = A x + B u that keeps the pairs of the last `capacity` step sizes
    /// (at least one). Checks the shapes (A n×n, B n×m) and that every entry is finite.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, capacity: usize) -> Result<Self, DiscretizeError> {
        check_pair(&a, &b)?;
        Ok(ZohStepper {
            next: DVector::zeros(a.nrows()),
            a: Arc::new(a),
            b: Arc::new(b),
            cache: StepCache::new(capacity),
        })
    }

    /// Number of states n.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs m.
    pub fn ninputs(&self) -> usize {
        self.b.ncols()
    }

    /// The step sizes whose pairs are cached, most recently used first.
    pub fn cached_steps(&self) -> Vec<f64> {
        self.cache.steps()
    }

    /// The pair for step `h`: from the cache (moved to the front), or computed and
    /// cached (evicting the least recently used).
    pub fn discretization(&mut self, h: f64) -> Result<Arc<Zoh>, DiscretizeError> {
        let (a, b) = (&self.a, &self.b);
        self.cache.get_or_make(h, || zoh(a, b, h))
    }

    /// One step x ← A_d(h) x + B_d(h) u. On any error (bad h, an exponential that
    /// overflows, a new state that is not finite) `x` is unchanged.
    ///
    /// # Panics
    /// If `x` or `u` do not have n and m entries (a programming error).
    pub fn step(
        &mut self,
        x: &mut DVector<f64>,
        u: &DVector<f64>,
        h: f64,
    ) -> Result<(), DiscretizeError> {
        assert_eq!(x.len(), self.nstates(), "ZohStepper::step: state length");
        assert_eq!(u.len(), self.ninputs(), "ZohStepper::step: input length");
        if x.is_empty() {
            return if h.is_finite() && h > 0.0 {
                Ok(())
            } else {
                Err(DiscretizeError::InvalidStep { h })
            };
        }
        let z = self.discretization(h)?;
        self.next.gemv(1.0, &z.ad, x, 0.0);
        self.next.gemv(1.0, &z.bd, u, 1.0);
        if !self.next.iter().all(|v| v.is_finite()) {
            return Err(DiscretizeError::StateOverflow { h });
        }
        std::mem::swap(x, &mut self.next);
        Ok(())
    }
}

/// Shapes (A n×n, B n×m) and finiteness of a pair.
fn check_pair(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(), DiscretizeError> {
    let n = a.nrows();
    expect_shape("A", a, n, n)?;
    expect_shape("B", b, n, b.ncols())?;
    expect_finite("A", a)?;
    Ok(expect_finite("B", b)?)
}

/// Zero-order-hold discretization of a state-space system; C and D are unchanged.
/// Returns (Zoh, C, D) as a [`StateSpace`] whose `a`, `b` are A_d, B_d.
pub fn zoh_ss(sys: &StateSpace, h: f64) -> Result<StateSpace, DiscretizeError> {
    let z = zoh(&sys.a, &sys.b, h)?;
    Ok(StateSpace {
        a: z.ad,
        b: z.bd,
        c: sys.c.clone(),
        d: sys.d.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal_zoh::oscillator_zoh;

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
            let ad = DMatrix::from_row_slice(
                2,
                2,
                &[cf.ad[0][0], cf.ad[0][1], cf.ad[1][0], cf.ad[1][1]],
            );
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
}
