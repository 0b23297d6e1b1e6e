//! Frequency-domain and interconnection helpers for the design: transfer
//! matrices `C (sI − A)⁻¹ B + D` at a point, σ̄ on a grid, the lower LFT
//! `F_l(P, K)` in the paper's positive-feedback convention, pole damping.
//!
//! Lower LFT (paper Eq. 24/31, u = K y): with `R = (I − D22 D_K)⁻¹`,
//! `y = R (C2 x + D22 C_K x_K + D21 w)` and `u = C_K x_K + D_K y`; substituting
//! gives the closed loop on `[x; x_K]`. This is the same convention as
//! python-control's `lft` and SLICOT's SB10AD (`u = K y`, no sign flip).

use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;

fn cplx(m: &DMatrix<f64>) -> DMatrix<Complex64> {
    m.map(|v| Complex64::new(v, 0.0))
}

/// `C (sI − A)⁻¹ B + D` by one dense complex LU (O(n³); for a few points).
pub fn eval_dense(sys: &StateSpace, s: Complex64) -> DMatrix<Complex64> {
    let n = sys.nstates();
    let d = cplx(&sys.d);
    if n == 0 {
        return d;
    }
    let mut m = cplx(&sys.a).map(|v| -v);
    for i in 0..n {
        m[(i, i)] += s;
    }
    let x = m.lu().solve(&cplx(&sys.b)).unwrap_or_else(|| {
        DMatrix::from_element(n, sys.ninputs(), Complex64::new(f64::INFINITY, 0.0))
    });
    cplx(&sys.c) * x + d
}

/// Largest singular value of a complex matrix (0 for an empty one).
pub fn sigma_max_of(m: &DMatrix<Complex64>) -> f64 {
    if m.nrows() == 0 || m.ncols() == 0 {
        return 0.0;
    }
    m.clone()
        .singular_values_unordered()
        .iter()
        .fold(0.0, |a: f64, &b| a.max(b))
}

/// σ̄(G(jω)) for each ω (rad/s).
pub fn sigma_max(sys: &StateSpace, omegas: &[f64]) -> Vec<f64> {
    omegas
        .iter()
        .map(|&w| sigma_max_of(&eval_dense(sys, Complex64::new(0.0, w))))
        .collect()
}

/// The sub-system from inputs `cols` to outputs `rows` (ranges).
pub fn subsystem(
    sys: &StateSpace,
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
) -> StateSpace {
    StateSpace {
        a: sys.a.clone(),
        b: sys.b.columns(cols.start, cols.len()).into_owned(),
        c: sys.c.rows(rows.start, rows.len()).into_owned(),
        d: sys
            .d
            .view((rows.start, cols.start), (rows.len(), cols.len()))
            .into_owned(),
    }
}

/// Error forming a closed loop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoopError {
    /// `I − D22 D_K` is singular: the loop is not well posed.
    #[error("closed loop is not well posed: I - D22*DK is singular")]
    IllPosed,
    /// The controller does not fit the plant's partition.
    #[error("controller is {k_out}x{k_in} (outputs x inputs), the plant needs {ncon}x{nmeas}")]
    Shape {
        /// Controller outputs.
        k_out: usize,
        /// Controller inputs.
        k_in: usize,
        /// Plant control inputs.
        ncon: usize,
        /// Plant measurements.
        nmeas: usize,
    },
}

/// The lower LFT `F_l(P, K)` with `u = K y`; `p` packed with the last `ncon`
/// inputs = u and the last `nmeas` outputs = y. Closed-loop states `[x_P; x_K]`.
pub fn lft_lower(
    p: &StateSpace,
    k: &StateSpace,
    nmeas: usize,
    ncon: usize,
) -> Result<StateSpace, LoopError> {
    if k.noutputs() != ncon || k.ninputs() != nmeas {
        return Err(LoopError::Shape {
            k_out: k.noutputs(),
            k_in: k.ninputs(),
            ncon,
            nmeas,
        });
    }
    let (n, nk) = (p.nstates(), k.nstates());
    let nw = p.ninputs() - ncon;
    let nz = p.noutputs() - nmeas;
    let b1 = p.b.columns(0, nw);
    let b2 = p.b.columns(nw, ncon);
    let c1 = p.c.rows(0, nz);
    let c2 = p.c.rows(nz, nmeas);
    let d11 = p.d.view((0, 0), (nz, nw));
    let d12 = p.d.view((0, nw), (nz, ncon));
    let d21 = p.d.view((nz, 0), (nmeas, nw));
    let d22 = p.d.view((nz, nw), (nmeas, ncon));
    let r = (DMatrix::identity(nmeas, nmeas) - d22 * &k.d)
        .try_inverse()
        .ok_or(LoopError::IllPosed)?;
    // y = yx x + yk xk + yw w ;  u = ux x + uk xk + uw w
    let yx = &r * c2;
    let yk = &r * d22 * &k.c;
    let yw = &r * d21;
    let ux = &k.d * &yx;
    let uk = &k.c + &k.d * &yk;
    let uw = &k.d * &yw;
    let mut a = DMatrix::zeros(n + nk, n + nk);
    a.view_mut((0, 0), (n, n)).copy_from(&(&p.a + b2 * &ux));
    a.view_mut((0, n), (n, nk)).copy_from(&(b2 * &uk));
    a.view_mut((n, 0), (nk, n)).copy_from(&(&k.b * &yx));
    a.view_mut((n, n), (nk, nk)).copy_from(&(&k.a + &k.b * &yk));
    let mut b = DMatrix::zeros(n + nk, nw);
    b.view_mut((0, 0), (n, nw)).copy_from(&(b1 + b2 * &uw));
    b.view_mut((n, 0), (nk, nw)).copy_from(&(&k.b * &yw));
    let mut c = DMatrix::zeros(nz, n + nk);
    c.view_mut((0, 0), (nz, n)).copy_from(&(c1 + d12 * &ux));
    c.view_mut((0, n), (nz, nk)).copy_from(&(d12 * &uk));
    let d = d11 + d12 * &uw;
    Ok(StateSpace { a, b, c, d })
}

/// Eigenvalues of a real square matrix.
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex64> {
    if a.nrows() == 0 {
        return vec![];
    }
    a.clone().complex_eigenvalues().iter().copied().collect()
}

/// Minimum damping ratio `ζ = −Re λ / |λ|` over the eigenvalues (1 when none).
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

#[cfg(test)]
mod tests {
    use super::*;

    fn ss(a: &[f64], b: &[f64], c: &[f64], d: &[f64], n: usize, m: usize, p: usize) -> StateSpace {
        StateSpace {
            a: DMatrix::from_row_slice(n, n, a),
            b: DMatrix::from_row_slice(n, m, b),
            c: DMatrix::from_row_slice(p, n, c),
            d: DMatrix::from_row_slice(p, m, d),
        }
    }

    /// The LFT's transfer function equals the paper's Eq. 24 formula
    /// `P_zw + P_zu K (I − P_yu K)⁻¹ P_yw` evaluated pointwise, including D22 ≠ 0
    /// and D_K ≠ 0 (so the sign convention u = +K y is pinned down).
    #[test]
    fn lft_matches_eq24_pointwise() {
        // P: 2 states, w (1), u (1) -> z (1), y (1)
        let p = ss(
            &[-1.0, 2.0, 0.0, -3.0],
            &[1.0, 0.5, 0.0, 1.0],
            &[1.0, 0.0, 0.3, 1.0],
            &[0.1, 0.2, 0.4, 0.25],
            2,
            2,
            2,
        );
        let k = ss(&[-5.0], &[2.0], &[1.5], &[-0.7], 1, 1, 1);
        let cl = lft_lower(&p, &k, 1, 1).unwrap();
        for s in [
            Complex64::new(0.0, 0.3),
            Complex64::new(0.2, 4.0),
            Complex64::new(1.0, -2.0),
        ] {
            let pv = eval_dense(&p, s);
            let kv = eval_dense(&k, s)[(0, 0)];
            let (pzw, pzu, pyw, pyu) = (pv[(0, 0)], pv[(0, 1)], pv[(1, 0)], pv[(1, 1)]);
            let want = pzw + pzu * kv / (Complex64::new(1.0, 0.0) - pyu * kv) * pyw;
            let got = eval_dense(&cl, s)[(0, 0)];
            assert!(
                (got - want).norm() < 1e-13 * want.norm().max(1.0),
                "{got} vs {want}"
            );
        }
    }

    #[test]
    fn damping_of_known_poles() {
        let poles = [Complex64::new(-1.0, 0.0), Complex64::new(-0.1, 1.0)];
        let z = min_damping(&poles);
        assert!((z - 0.1 / (1.01f64).sqrt()).abs() < 1e-15);
    }
}
