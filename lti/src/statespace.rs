//! Continuous-time state-space systems
//!
//! ```text
//! dx/dt = A x + B u,    y = C x + D u
//! ```
//!
//! Interconnections use python-control's vocabulary and conventions:
//! * `s1.series(&s2)`: u → s1 → s2 → y (python-control `series(s1, s2)` = s2·s1).
//! * `parallel`: y = y1 + y2 for a common input.
//! * `feedback(&k, sign)`: u1 = r + sign·y2, y2 = K y1, output y1 (sign = −1 is
//!   negative feedback, python-control's default).
//! * `lft(&k, nu, ny)`: the lower LFT F_l(P, K): the last `nu` inputs of P are the
//!   control u, the last `ny` outputs the measurement y, and u = K y (positive
//!   feedback, paper Eq. 23–24). With P = [A B1 B2; C1 D11 D12; C2 D21 D22] and
//!   K = (Ak, Bk, Ck, Dk), eliminating the algebraic loop u = Dk y + Ck xk,
//!   y = C2 x + D21 w + D22 u needs (I − Dk D22) invertible (well-posedness).
//! * `append`: block-diagonal (inputs and outputs stacked).
//! * `similarity(T)`: x = T z, giving (T⁻¹AT, T⁻¹B, CT, D).
//! * `balance()`: the diagonal power-of-two state scaling of `crate::balance`
//!   (SLICOT TB01ID-like, on [[A, B]; [C, 0]]), exact in floating point.
//!
//! Every interconnection eliminates its algebraic loop explicitly by one LU solve
//! of the small feedthrough matrix, and errors if that matrix is singular.

use nalgebra::{stack, DMatrix, DVector};
use num_complex::Complex64;

use crate::balance::balance_scaling;
#[cfg(feature = "synthesis")]
use crate::freqresp::FreqEvaluator;
use crate::shape::{expect_shape, ShapeMismatch};

/// Error building a state-space system.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateSpaceError {
    /// A matrix has the wrong shape for the system (`A`, `B`, `C` or `D`).
    #[error("state space: {0}")]
    DimensionMismatch(#[from] ShapeMismatch),
    /// Two systems cannot be connected because their signal sizes differ.
    #[error("{op}: {what} has {found} signals, expected {expected}")]
    IncompatibleSizes {
        /// The operation (`series`, `feedback`, …).
        op: &'static str,
        /// Which signal (e.g. "outputs of the first system").
        what: &'static str,
        /// Size expected.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// The interconnection has a singular algebraic loop (I − D-product not invertible).
    #[error("{op}: the feedthrough loop matrix is singular (interconnection not well posed)")]
    IllPosed {
        /// The operation.
        op: &'static str,
    },
    /// The similarity transform is singular or the wrong size.
    #[error("similarity: transform is singular or not {n}x{n}")]
    SingularTransform {
        /// State dimension.
        n: usize,
    },
}

/// A continuous-time LTI system (A, B, C, D).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix, n x n.
    pub a: DMatrix<f64>,
    /// Input matrix, n x m.
    pub b: DMatrix<f64>,
    /// Output matrix, p x n.
    pub c: DMatrix<f64>,
    /// Feedthrough matrix, p x m.
    pub d: DMatrix<f64>,
}

impl StateSpace {
    /// Builds a system, checking that the four shapes agree.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, StateSpaceError> {
        let n = a.nrows();
        expect_shape("A", &a, n, n)?;
        let m = b.ncols();
        expect_shape("B", &b, n, m)?;
        let p = c.nrows();
        expect_shape("C", &c, p, n)?;
        expect_shape("D", &d, p, m)?;
        Ok(StateSpace { a, b, c, d })
    }

    /// Number of states n.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs m.
    pub fn ninputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs p.
    pub fn noutputs(&self) -> usize {
        self.c.nrows()
    }

    /// Series connection u → `self` → `next` → y (python-control `series(self, next)`).
    // clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
    #[allow(clippy::toplevel_ref_arg)]
    pub fn series(&self, next: &StateSpace) -> Result<StateSpace, StateSpaceError> {
        if next.ninputs() != self.noutputs() {
            return Err(StateSpaceError::IncompatibleSizes {
                op: "series",
                what: "inputs of the second system",
                expected: self.noutputs(),
                found: next.ninputs(),
            });
        }
        Ok(StateSpace {
            a: stack![self.a, 0; &next.b * &self.c, next.a],
            b: stack![self.b; &next.b * &self.d],
            c: stack![&next.d * &self.c, next.c],
            d: &next.d * &self.d,
        })
    }

    /// Parallel connection: common input, outputs added.
    // clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
    #[allow(clippy::toplevel_ref_arg)]
    pub fn parallel(&self, other: &StateSpace) -> Result<StateSpace, StateSpaceError> {
        if other.ninputs() != self.ninputs() || other.noutputs() != self.noutputs() {
            return Err(StateSpaceError::IncompatibleSizes {
                op: "parallel",
                what: "inputs/outputs of the second system",
                expected: self.ninputs().max(self.noutputs()),
                found: if other.ninputs() != self.ninputs() {
                    other.ninputs()
                } else {
                    other.noutputs()
                },
            });
        }
        Ok(StateSpace {
            a: stack![self.a, 0; 0, other.a],
            b: stack![self.b; other.b],
            c: stack![self.c, other.c],
            d: &self.d + &other.d,
        })
    }

    /// Difference `self − other` (common input): the parallel connection with
    /// `other`'s output negated.
    pub fn difference(&self, other: &StateSpace) -> Result<StateSpace, StateSpaceError> {
        let neg = StateSpace {
            c: -&other.c,
            d: -&other.d,
            ..other.clone()
        };
        self.parallel(&neg)
    }

    /// Block-diagonal append: inputs [u1; u2], outputs [y1; y2], no coupling.
    // clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
    #[allow(clippy::toplevel_ref_arg)]
    pub fn append(&self, other: &StateSpace) -> StateSpace {
        StateSpace {
            a: stack![self.a, 0; 0, other.a],
            b: stack![self.b, 0; 0, other.b],
            c: stack![self.c, 0; 0, other.c],
            d: stack![self.d, 0; 0, other.d],
        }
    }

    /// Feedback loop u1 = r + `sign`·y2, y2 = `other`(y1); input r, output y1
    /// (python-control `feedback(self, other, sign)`; sign = −1 is negative feedback).
    // clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
    #[allow(clippy::toplevel_ref_arg)]
    pub fn feedback(&self, other: &StateSpace, sign: f64) -> Result<StateSpace, StateSpaceError> {
        if other.ninputs() != self.noutputs() || other.noutputs() != self.ninputs() {
            return Err(StateSpaceError::IncompatibleSizes {
                op: "feedback",
                what: "inputs/outputs of the feedback system",
                expected: self.noutputs(),
                found: other.ninputs(),
            });
        }
        let (n2, m) = (other.nstates(), self.ninputs());
        // Loop: (I − s D2 D1) u1 = r + s D2 C1 x1 + s C2 x2.
        let e = DMatrix::identity(m, m) - &other.d * &self.d * sign;
        let lu = e.lu();
        let rhs_x = stack![&other.d * &self.c * sign, &other.c * sign];
        let kx = lu
            .solve(&rhs_x)
            .ok_or(StateSpaceError::IllPosed { op: "feedback" })?;
        let kr = lu
            .solve(&DMatrix::identity(m, m))
            .ok_or(StateSpaceError::IllPosed { op: "feedback" })?;
        // Open interconnection with u1 as input: x = [x1; x2].
        let a0 = stack![self.a, 0; &other.b * &self.c, other.a];
        let b0 = stack![self.b; &other.b * &self.d];
        let c0 = stack![self.c, DMatrix::zeros(self.noutputs(), n2)];
        Ok(StateSpace {
            a: &a0 + &b0 * &kx,
            b: &b0 * &kr,
            c: &c0 + &self.d * &kx,
            d: &self.d * &kr,
        })
    }

    /// Lower linear fractional transformation F_l(self, k): the last `nu` inputs of
    /// `self` are driven by k's outputs, and the last `ny` outputs of `self` feed k
    /// (u = K y, positive feedback; python-control `lft(other, nu, ny)`). The result
    /// maps the remaining inputs w to the remaining outputs z, states [x; x_k].
    // clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
    #[allow(clippy::toplevel_ref_arg)]
    pub fn lft(&self, k: &StateSpace, nu: usize, ny: usize) -> Result<StateSpace, StateSpaceError> {
        let op = "lft";
        if nu > self.ninputs() || ny > self.noutputs() {
            return Err(StateSpaceError::IncompatibleSizes {
                op,
                what: "control inputs / measurements (nu, ny) of the plant",
                expected: self.ninputs().min(self.noutputs()),
                found: nu.max(ny),
            });
        }
        if k.ninputs() != ny || k.noutputs() != nu {
            return Err(StateSpaceError::IncompatibleSizes {
                op,
                what: if k.ninputs() != ny {
                    "inputs of the controller (must equal ny)"
                } else {
                    "outputs of the controller (must equal nu)"
                },
                expected: if k.ninputs() != ny { ny } else { nu },
                found: if k.ninputs() != ny {
                    k.ninputs()
                } else {
                    k.noutputs()
                },
            });
        }
        let n = self.nstates();
        let nk = k.nstates();
        let nw = self.ninputs() - nu;
        let nz = self.noutputs() - ny;
        let b1 = self.b.columns(0, nw).clone_owned();
        let b2 = self.b.columns(nw, nu).clone_owned();
        let c1 = self.c.rows(0, nz).clone_owned();
        let c2 = self.c.rows(nz, ny).clone_owned();
        let d11 = self.d.view((0, 0), (nz, nw)).clone_owned();
        let d12 = self.d.view((0, nw), (nz, nu)).clone_owned();
        let d21 = self.d.view((nz, 0), (ny, nw)).clone_owned();
        let d22 = self.d.view((nz, nw), (ny, nu)).clone_owned();
        // (I − Dk D22) u = Dk C2 x + Ck xk + Dk D21 w.
        // Without control inputs there is nothing to solve (and nalgebra's LU of a 0×0
        // matrix underflows): u is empty.
        let (ux, uw) = if nu == 0 {
            (DMatrix::zeros(0, n + nk), DMatrix::zeros(0, nw))
        } else {
            let e = DMatrix::identity(nu, nu) - &k.d * &d22;
            let lu = e.lu();
            let ux = lu
                .solve(&stack![&k.d * &c2, k.c])
                .ok_or(StateSpaceError::IllPosed { op })?;
            let uw = lu
                .solve(&(&k.d * &d21))
                .ok_or(StateSpaceError::IllPosed { op })?;
            (ux, uw)
        };
        // y = C2 x + D21 w + D22 u.
        let yx = stack![c2, DMatrix::zeros(ny, nk)] + &d22 * &ux;
        let yw = &d21 + &d22 * &uw;
        let bu = stack![b2; DMatrix::zeros(nk, nu)];
        let by = stack![DMatrix::zeros(n, ny); k.b];
        let a = stack![self.a, 0; 0, k.a] + &bu * &ux + &by * &yx;
        let b = stack![b1; DMatrix::zeros(nk, nw)] + &bu * &uw + &by * &yw;
        let c = stack![c1, DMatrix::zeros(nz, nk)] + &d12 * &ux;
        let d = &d11 + &d12 * &uw;
        Ok(StateSpace { a, b, c, d })
    }

    #[cfg(feature = "synthesis")]
    /// Poles: eigenvalues of A ([`crate::dense::eigenvalues`]: balanced, faer's
    /// QR). Should the QR iteration ever fail, every pole is reported as NaN, so
    /// [`StateSpace::is_stable`] is false rather than wrong.
    pub fn poles(&self) -> Vec<Complex64> {
        crate::dense::eigenvalues(&self.a)
            .unwrap_or_else(|| vec![Complex64::new(f64::NAN, f64::NAN); self.nstates()])
    }

    /// The subsystem from the inputs `cols` to the outputs `rows` (same A).
    pub fn subsystem(
        &self,
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
    ) -> StateSpace {
        StateSpace {
            a: self.a.clone(),
            b: self.b.columns(cols.start, cols.len()).into_owned(),
            c: self.c.rows(rows.start, rows.len()).into_owned(),
            d: self
                .d
                .view((rows.start, cols.start), (rows.len(), cols.len()))
                .into_owned(),
        }
    }

    #[cfg(feature = "synthesis")]
    /// The spectral abscissa: the largest real part of the poles (−∞ without
    /// states). A failed eigenvalue computation (NaN poles) gives +∞, so any
    /// `max_real_pole() < 0` stability test is false rather than wrong.
    pub fn max_real_pole(&self) -> f64 {
        let poles = self.poles();
        if poles.iter().any(|p| p.re.is_nan()) {
            return f64::INFINITY;
        }
        poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max)
    }

    #[cfg(feature = "synthesis")]
    /// True if every pole has a strictly negative real part.
    pub fn is_stable(&self) -> bool {
        self.poles().iter().all(|p| p.re < 0.0)
    }

    /// State transform x = T z: returns (T⁻¹AT, T⁻¹B, CT, D).
    pub fn similarity(&self, t: &DMatrix<f64>) -> Result<StateSpace, StateSpaceError> {
        let n = self.nstates();
        if t.nrows() != n || t.ncols() != n {
            return Err(StateSpaceError::SingularTransform { n });
        }
        let lu = t.clone().lu();
        let a = lu
            .solve(&(&self.a * t))
            .ok_or(StateSpaceError::SingularTransform { n })?;
        let b = lu
            .solve(&self.b)
            .ok_or(StateSpaceError::SingularTransform { n })?;
        if !a.iter().chain(b.iter()).all(|v| v.is_finite()) {
            return Err(StateSpaceError::SingularTransform { n });
        }
        Ok(StateSpace {
            a,
            b,
            c: &self.c * t,
            d: self.d.clone(),
        })
    }

    /// Diagonal power-of-two state scaling (see module doc). Returns the balanced
    /// system (D⁻¹AD, D⁻¹B, CD, D) and the diagonal of D, so x = D z.
    pub fn balance(&self) -> (StateSpace, DVector<f64>) {
        let d = balance_scaling(&self.a, &self.b, &self.c);
        let n = self.nstates();
        let a = DMatrix::from_fn(n, n, |i, j| self.a[(i, j)] * d[j] / d[i]);
        let b = DMatrix::from_fn(n, self.ninputs(), |i, j| self.b[(i, j)] / d[i]);
        let c = DMatrix::from_fn(self.noutputs(), n, |i, j| self.c[(i, j)] * d[j]);
        (
            StateSpace {
                a,
                b,
                c,
                d: self.d.clone(),
            },
            d,
        )
    }

    #[cfg(feature = "synthesis")]
    /// Frequency response G(s) = C (sI − A)⁻¹ B + D at one complex point `s`,
    /// by the one frequency-response kernel ([`FreqEvaluator`]: balance,
    /// Hessenberg, O(n²) solve). For many points build the evaluator once
    /// instead. `None` if `s` is (numerically) a pole: sI − A singular.
    pub fn eval(&self, s: Complex64) -> Option<DMatrix<Complex64>> {
        FreqEvaluator::new(self).try_eval_at(s)
    }
}

/// Smallest damping ratio `ζ = −Re λ / |λ|` of `poles` (1 when there are
/// none; a pole at the origin counts as ζ = 0).
pub fn min_damping(poles: &[Complex64]) -> f64 {
    poles
        .iter()
        .map(|l| {
            if l.norm() == 0.0 {
                0.0
            } else {
                -l.re / l.norm()
            }
        })
        .fold(1.0, f64::min)
}
