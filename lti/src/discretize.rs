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
