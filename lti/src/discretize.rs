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

use nalgebra::{DMatrix, DVector};

use crate::expm::expm;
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
    /// A matrix has the wrong shape.
    #[error("zoh: matrix `{name}` is {found_rows}x{found_cols}, expected {expected_rows}x{expected_cols}")]
    DimensionMismatch {
        /// `A` or `B`.
        name: &'static str,
        /// Rows expected.
        expected_rows: usize,
        /// Columns expected.
        expected_cols: usize,
        /// Rows found.
        found_rows: usize,
        /// Columns found.
        found_cols: usize,
    },
    /// A matrix entry is NaN or infinite.
    #[error("zoh: matrix `{name}` entry ({row}, {col}) is not finite ({value})")]
    NotFinite {
        /// `A` or `B`.
        name: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The value.
        value: f64,
    },
    /// The exponential overflowed: ‖A h‖ has eigenvalues with a real part far too
    /// large (unstable and h too long) for double precision.
    #[error("zoh: e^(A h) overflows for h = {h}")]
    Overflow {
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

fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), DiscretizeError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(DiscretizeError::NotFinite {
                    name,
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// Exact zero-order-hold discretization of (A, B) with step `h` (see module doc).
///
/// Errors for h ≤ 0 or non-finite, shape mismatch (A n×n, B n×m), non-finite
/// entries, and an overflowing exponential.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> Result<Zoh, DiscretizeError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(DiscretizeError::InvalidStep { h });
    }
    let n = a.nrows();
    if a.ncols() != n {
        return Err(DiscretizeError::DimensionMismatch {
            name: "A",
            expected_rows: n,
            expected_cols: n,
            found_rows: a.nrows(),
            found_cols: a.ncols(),
        });
    }
    let m = b.ncols();
    if b.nrows() != n {
        return Err(DiscretizeError::DimensionMismatch {
            name: "B",
            expected_rows: n,
            expected_cols: m,
            found_rows: b.nrows(),
            found_cols: b.ncols(),
        });
    }
    check_finite("A", a)?;
    check_finite("B", b)?;
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let e = expm(&aug);
    if !e.iter().all(|v| v.is_finite()) {
        return Err(DiscretizeError::Overflow { h });
    }
    Ok(Zoh {
        ad: e.view((0, 0), (n, n)).clone_owned(),
        bd: e.view((0, n), (n, m)).clone_owned(),
        h,
    })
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
        // ẍ + 2ζω ẋ + ω² x = ω² u. A unit step held over h from rest gives
        // x(h) = 1 − e^{−ζωh}(cos ω_d h + ζω/ω_d sin ω_d h),  ẋ(h) = ω²/ω_d e^{−ζωh} sin ω_d h,
        // which is exactly the B_d column. ωh up to 50; bound 1e3·ωh·eps.
        for &(w, z, h) in &[(2.0, 0.1, 0.05), (500.0, 1e-3, 0.1), (1e4, 0.02, 1e-4)] {
            let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
            let b = DMatrix::from_row_slice(2, 1, &[0.0, w * w]);
            let d = zoh(&a, &b, h).unwrap();
            let wd = w * (1.0 - z * z).sqrt();
            let ex = (-z * w * h).exp();
            let x = 1.0 - ex * ((wd * h).cos() + z * w / wd * (wd * h).sin());
            let v = w * w / wd * ex * (wd * h).sin();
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
            // A_d against its own closed form.
            let shifted = &a + DMatrix::identity(2, 2) * (z * w);
            let ad =
                (DMatrix::identity(2, 2) * (wd * h).cos() + shifted * ((wd * h).sin() / wd)) * ex;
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
            let wd = w * (1.0 - z * z).sqrt();
            let ex = (-z * w * h).exp();
            let x = 1.0 - ex * ((wd * h).cos() + z * w / wd * (wd * h).sin());
            let v = w * w / wd * ex * (wd * h).sin();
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
            assert!(
                ((d.ad[(p, p)]) - ex * ((wd * h).cos() + z * w / wd * (wd * h).sin())).abs() <= tol
            );
        }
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
            Err(DiscretizeError::DimensionMismatch { name: "A", .. })
        ));
        assert!(matches!(
            zoh(&a, &DMatrix::zeros(3, 1), 0.1),
            Err(DiscretizeError::DimensionMismatch { name: "B", .. })
        ));
        let mut bad = b.clone();
        bad[(1, 0)] = f64::NAN;
        assert!(matches!(
            zoh(&a, &bad, 0.1),
            Err(DiscretizeError::NotFinite {
                name: "B",
                row: 1,
                ..
            })
        ));
        let big = DMatrix::from_element(1, 1, 1e4);
        assert!(matches!(
            zoh(&big, &DMatrix::zeros(1, 1), 1.0),
            Err(DiscretizeError::Overflow { .. })
        ));
    }
}
