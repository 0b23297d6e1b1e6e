//! The certified cover of the modes a design-mode uncertain plant leaves out.
//!
//! The design-mode LFT keeps the first N modes η_r of the nominal beam
//! (mass-normalized shapes Φ = [Φ_r Φ_t], Ω = diag(ω)) and perturbs their
//! Galerkin matrices exactly. The full perturbed beam, in the same modal
//! coordinates with `Z(δ, s) = K(δ) + s D(δ) + s² M(δ)` projected on Φ, is
//!
//! ```text
//! Z_rr η_r + Z_rt η_t = Φ_rᵀ f,   Z_tr η_r + Z_tt η_t = Φ_tᵀ f,   f = F(δ) u + f_d d
//! ```
//!
//! with `Z_rt = Z_trᵀ` zero at δ = 0 (the nominal damping is modal). Eliminating
//! η_t leaves the kept modes' equations plus one operator `T(δ, jω)` from
//! `a = [η_r; u; d]` to `p = [p_f; p_o]`: a modal force on the kept modes
//! and the correction `U p_o` of the regulated and measured deflections
//! beyond the design model's static residual. In the scaled coordinates
//! `S = Ω_t⁻¹ Z_tt Ω_t⁻¹`, `E = Z_rt Ω_t⁻¹`, `U X = [J; C] Φ_t Ω_t⁻¹` (U's
//! orthonormal columns span its range: one per distinct station),
//! `Y = Ω_t⁻¹ Φ_tᵀ [F(δ) f_d]`:
//!
//! ```text
//! T = [−E; X] S⁻¹ [−Eᵀ  Y_u  Y_d] − [0; X] [0  Y_u⁰  Y_d]
//!   = [ −E S⁻¹ [−Eᵀ  Y_u  Y_d] ;  X S⁻¹ [−Eᵀ  Y_u − S Y_u⁰  (I − S) Y_d] ]
//! ```
//!
//! Every factor is bounded over the whole parameter box at each frequency:
//!
//! * `σ_min(S) ≥ h(ω) = min λ_min(K̂(δ) − ω² M̂(δ))`: the Hermitian part of
//!   `x*Sx` is `x*(K̂ − ω²M̂)x` (the damping term is imaginary), and λ_min of
//!   a matrix affine in δ is concave, so its minimum over the box is at a vertex;
//! * `‖E‖` and the norms of the two rows' right factors (with their column
//!   groups η_r, u, d scaled): each matrix is affine in every δ separately,
//!   so its norm is convex in every δ and its maximum over the box is at a
//!   vertex.
//!
//! (The row `X S⁻¹ [...]` is the left-out modes' deflection less the design
//! model's static residual.) Hence `T ∈ {diag(a) Δ diag(b) : ‖Δ‖ ≤ 1}` with
//! the scalings of [`CoverScaling`], for every admissible δ: one full complex
//! block in the μ analysis covers the left-out modes and their coupling, and
//! a μ upper bound with it is an upper bound for the full perturbed plant.
//! The bound needs `h(ω) > 0`: the grid must stay below the lowest frequency
//! a left-out mode can reach under the uncertainty.

use lti::mu::{sigma_max, CMatrix};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Per-block values δ of the four parameters (0 for a certain one).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ParameterDeltas {
    /// Host Young's modulus.
    pub youngs_modulus: f64,
    /// Host density.
    pub density: f64,
    /// Rayleigh damping factor.
    pub damping: f64,
    /// Actuator coefficient d31.
    pub d31: f64,
}

/// The input and output scalings of the cover at one frequency:
/// `T(δ, jω) = diag(outputs) Δ diag(inputs)` with `‖Δ‖ ≤ 1` for every δ.
#[derive(Debug, Clone, PartialEq)]
pub struct CoverScaling {
    /// One per entry of `a = [η_r; u; d]` (the block's z rows).
    pub inputs: Vec<f64>,
    /// One per entry of `p = [p_f; p_o]` (the block's w columns).
    pub outputs: Vec<f64>,
    /// `h(ω)`, the lower bound of `σ_min(S)`.
    pub h: f64,
}

/// The parameter ranges of the box, as the vertex values of each δ.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ranges {
    e: bool,
    rho: bool,
    c: bool,
    d: bool,
    /// Relative damping range r_c (0 when damping is certain).
    rc: f64,
}

fn vertices(uncertain: bool) -> &'static [f64] {
    if uncertain {
        &[-1.0, 1.0]
    } else {
        &[0.0]
    }
}

/// What the cover needs of the full model, in the scaled coordinates of the
/// module doc, and the bounds it computes from them.
#[derive(Debug, Clone, PartialEq)]
pub struct TruncationCover {
    /// Modes the LFT keeps (N).
    pub kept: usize,
    /// Modes of the FE model.
    pub total: usize,
    /// The lowest left-out natural frequency \[Hz\].
    pub first_left_out_hz: f64,
    /// The lowest frequency \[Hz\] a left-out mode can reach under the
    /// uncertainty (where `h` of the vertex box reaches 0, bisected).
    pub lowest_reach_hz: f64,
    ranges: Ranges,
    alpha: f64,
    beta: f64,
    k0: DMatrix<f64>,
    k_d: DMatrix<f64>,
    m0: DMatrix<f64>,
    m_d: DMatrix<f64>,
    d0: DMatrix<f64>,
    ek: DMatrix<f64>,
    em: DMatrix<f64>,
    ed0: DMatrix<f64>,
    x: DMatrix<f64>,
    out_map: DMatrix<f64>,
    yu0: DMatrix<f64>,
    yud: DMatrix<f64>,
    yd: DMatrix<f64>,
}

/// The full model's matrices the cover is built from (physical coordinates).
pub struct FullModel<'a> {
    /// Mass-normalized mode shapes of the nominal beam, every mode.
    pub shapes: &'a DMatrix<f64>,
    /// Angular natural frequencies \[rad/s\], every mode.
    pub omega: &'a [f64],
    /// Nominal mass, stiffness and damping matrices.
    pub mass: &'a DMatrix<f64>,
    /// Nominal stiffness.
    pub stiffness: &'a DMatrix<f64>,
    /// Nominal damping.
    pub damping: &'a DMatrix<f64>,
    /// `ΔM = M(ρ₀(1 + r)) − M₀`, if the density is uncertain.
    pub delta_mass: Option<&'a DMatrix<f64>>,
    /// `ΔK`, if Young's modulus is uncertain.
    pub delta_stiffness: Option<&'a DMatrix<f64>>,
    /// `ΔF` of the actuator forces, if d31 is uncertain.
    pub delta_forces: Option<&'a DMatrix<f64>>,
    /// Nominal actuator forces per volt (n_dof × nu).
    pub forces: &'a DMatrix<f64>,
    /// Disturbance loads (n_dof × nd).
    pub loads: &'a DMatrix<f64>,
    /// Regulated then measured deflections' rows on q (n_o × n_dof).
    pub outputs: &'a DMatrix<f64>,
    /// Rayleigh α, β (used with the E, ρ and damping uncertainty).
    pub rayleigh: (f64, f64),
    /// Relative damping range r_c (0 when damping is certain).
    pub damping_range: f64,
}

impl TruncationCover {
    /// The cover of the modes after the first `kept` of `full`.
    pub fn new(full: &FullModel<'_>, kept: usize) -> TruncationCover {
        let n = full.omega.len();
        let t = n - kept;
        let phi_r = full.shapes.columns(0, kept).into_owned();
        let phi_t = full.shapes.columns(kept, t).into_owned();
        let inv_w = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            t,
            full.omega[kept..].iter().map(|w| 1.0 / w),
        ));
        let scaled = phi_t.clone() * &inv_w; // Φ_t Ω_t⁻¹
        let hat = |x: &DMatrix<f64>| scaled.transpose() * x * &scaled;
        let zero_t = DMatrix::zeros(t, t);
        let (out_map, x) = range_factor(&(full.outputs * &scaled));
        let zero_rt = DMatrix::zeros(kept, t);
        let ranges = Ranges {
            e: full.delta_stiffness.is_some(),
            rho: full.delta_mass.is_some(),
            c: full.damping_range > 0.0,
            d: full.delta_forces.is_some(),
            rc: full.damping_range,
        };
        let mut cover = TruncationCover {
            kept,
            total: n,
            first_left_out_hz: full.omega[kept] / (2.0 * std::f64::consts::PI),
            lowest_reach_hz: 0.0,
            ranges,
            alpha: full.rayleigh.0,
            beta: full.rayleigh.1,
            k0: hat(full.stiffness),
            k_d: full.delta_stiffness.map_or(zero_t.clone(), hat),
            m0: hat(full.mass),
            m_d: full.delta_mass.map_or(zero_t, hat),
            d0: hat(full.damping),
            ek: full
                .delta_stiffness
                .map_or(zero_rt.clone(), |k| phi_r.transpose() * k * &scaled),
            em: full
                .delta_mass
                .map_or(zero_rt, |m| phi_r.transpose() * m * &scaled),
            ed0: phi_r.transpose() * full.damping * &scaled,
            x,
            out_map,
            yu0: scaled.transpose() * full.forces,
            yud: full
                .delta_forces
                .map_or(DMatrix::zeros(t, full.forces.ncols()), |f| {
                    scaled.transpose() * f
                }),
            yd: scaled.transpose() * full.loads,
        };
        cover.lowest_reach_hz = cover.reach_hz();
        cover
    }

    /// Entries of `a = [η_r; u; d]`.
    pub fn inputs(&self) -> usize {
        self.kept + self.yu0.ncols() + self.yd.ncols()
    }

    /// Entries of `p = [p_f; p_o]` (`p_o` in the range of the deflections'
    /// rows on the left-out modes, [`TruncationCover::deflection_map`]).
    pub fn outputs(&self) -> usize {
        self.kept + self.x.nrows()
    }

    /// `U` (n_o × r, orthonormal columns): the regulated then measured
    /// deflections' correction is `U p_o`. `[J; C] Φ_t Ω_t⁻¹ = U X` has rank
    /// r, at most the number of distinct stations (the measured and the
    /// regulated ones coincide by default), so `p_o` has r entries.
    pub fn deflection_map(&self) -> &DMatrix<f64> {
        &self.out_map
    }

    fn rayleigh_factor(&self, dl: &ParameterDeltas) -> f64 {
        1.0 + self.ranges.rc * dl.damping
    }

    /// `K̂(δ) − ω² M̂(δ)`.
    fn hermitian_part(&self, dl: &ParameterDeltas, w: f64) -> DMatrix<f64> {
        &self.k0 + &self.k_d * dl.youngs_modulus - (&self.m0 + &self.m_d * dl.density) * (w * w)
    }

    /// `S(δ, jω) = K̂ − ω² M̂ + jω D̂`, `D̂ = (1 + r_c δ_c)(D̂₀ + α δ_ρ M̂_Δ + β δ_E K̂_Δ)`.
    fn s(&self, dl: &ParameterDeltas, w: f64) -> CMatrix {
        let damp = (&self.d0
            + &self.m_d * (self.alpha * dl.density)
            + &self.k_d * (self.beta * dl.youngs_modulus))
            * (self.rayleigh_factor(dl) * w);
        complex(&self.hermitian_part(dl, w), &damp)
    }

    /// `E(δ, jω) = Φ_rᵀ (ΔK δ_E − ω² ΔM δ_ρ + jω D(δ)) Φ_t Ω_t⁻¹`.
    fn coupling(&self, dl: &ParameterDeltas, w: f64) -> CMatrix {
        let re = &self.ek * dl.youngs_modulus - &self.em * (w * w * dl.density);
        let im = (&self.ed0
            + &self.em * (self.alpha * dl.density)
            + &self.ek * (self.beta * dl.youngs_modulus))
            * (self.rayleigh_factor(dl) * w);
        complex(&re, &im)
    }

    fn y_u(&self, dl: &ParameterDeltas) -> DMatrix<f64> {
        &self.yu0 + &self.yud * dl.d31
    }

    /// Every vertex of the parameter box.
    fn box_vertices(&self) -> Vec<ParameterDeltas> {
        let r = &self.ranges;
        let mut v = Vec::new();
        for &e in vertices(r.e) {
            for &rho in vertices(r.rho) {
                for &c in vertices(r.c) {
                    for &d in vertices(r.d) {
                        v.push(ParameterDeltas {
                            youngs_modulus: e,
                            density: rho,
                            damping: c,
                            d31: d,
                        });
                    }
                }
            }
        }
        v
    }

    /// `h(ω)`: the smallest eigenvalue of `K̂ − ω² M̂` over the box's vertices.
    pub fn h(&self, w: f64) -> f64 {
        self.box_vertices()
            .iter()
            .filter(|dl| dl.damping <= 0.0 && dl.d31 <= 0.0)
            .map(|dl| {
                nalgebra::SymmetricEigen::new(self.hermitian_part(dl, w))
                    .eigenvalues
                    .min()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Where `h` reaches 0 \[Hz\] (bisection to 1e-6 relative): above it the
    /// cover does not exist.
    fn reach_hz(&self) -> f64 {
        let mut hi = 2.0 * std::f64::consts::PI * self.first_left_out_hz * 4.0;
        while self.h(hi) > 0.0 {
            hi *= 2.0;
        }
        let mut lo = 0.0;
        while hi - lo > 1e-6 * hi {
            let mid = 0.5 * (lo + hi);
            if self.h(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo / (2.0 * std::f64::consts::PI)
    }

    /// The scalings of the cover at ω \[rad/s\], or `None` where `h(ω) ≤ 0`.
    ///
    /// The inputs are scaled by each group's largest norm over the box (`‖E‖`
    /// for η_r; for u and d the larger of the two rows' factors), the rows by
    /// `‖E‖ρ_f/h` and `‖X‖ρ_o/h`, where `ρ_f`, `ρ_o` are the largest norms of
    /// the rows' right factors with their columns so scaled (each ≤ √3, at a
    /// vertex: the factors are affine in every δ), both times √2 for the two
    /// stacked rows.
    pub fn scaling(&self, w: f64) -> Option<CoverScaling> {
        let h = self.h(w);
        if h <= 0.0 || !h.is_finite() {
            return None;
        }
        let vs = self.box_vertices();
        let (n, t) = (self.kept, self.k0.nrows());
        let (nu, nd) = (self.yu0.ncols(), self.yd.ncols());
        let eye = CMatrix::identity(t, t);
        // the right factors of the two rows (module doc), t × (N + nu + nd)
        let right = |dl: &ParameterDeltas, row_o: bool| {
            let mut r = CMatrix::zeros(t, n + nu + nd);
            r.view_mut((0, 0), (t, n))
                .copy_from(&(-self.coupling(dl, w).transpose()));
            if row_o {
                let i_s = &eye - self.s(dl, w);
                r.view_mut((0, n), (t, nu))
                    .copy_from(&(real(&(&self.yud * dl.d31)) + &i_s * real(&self.yu0)));
                r.view_mut((0, n + nu), (t, nd))
                    .copy_from(&(i_s * real(&self.yd)));
            } else {
                r.view_mut((0, n), (t, nu)).copy_from(&real(&self.y_u(dl)));
                r.view_mut((0, n + nu), (t, nd)).copy_from(&real(&self.yd));
            }
            r
        };
        let groups = [(0, n), (n, nu), (n + nu, nd)];
        let factors: Vec<[CMatrix; 2]> = vs
            .iter()
            .map(|dl| [right(dl, false), right(dl, true)])
            .collect();
        let mut cols = [0.0f64; 3];
        for r in factors.iter().flatten() {
            for (g, &(c0, k)) in groups.iter().enumerate() {
                cols[g] = cols[g].max(sigma_max(&r.columns(c0, k).into_owned()));
            }
        }
        let scaled_norm = |r: &CMatrix| {
            let mut r = r.clone();
            for (g, &(c0, k)) in groups.iter().enumerate() {
                let c = if cols[g] > 0.0 { 1.0 / cols[g] } else { 0.0 };
                r.columns_mut(c0, k).scale_mut(c);
            }
            sigma_max(&r)
        };
        let rho = |row: usize| {
            factors
                .iter()
                .map(|f| scaled_norm(&f[row]))
                .fold(0.0, f64::max)
        };
        let (rho_f, rho_o) = (rho(0), rho(1));
        // ‖E‖ is the norm of the η columns of either factor
        let eps = cols[0];
        let xi = sigma_max(&real(&self.x));
        let rows = [eps * rho_f / h, xi * rho_o / h];
        let stacked = (rows.iter().filter(|&&r| r > 0.0).count().max(1) as f64).sqrt();
        let mut inputs = vec![cols[0]; n];
        inputs.extend(std::iter::repeat_n(cols[1], nu));
        inputs.extend(std::iter::repeat_n(cols[2], nd));
        let mut outputs = vec![stacked * rows[0]; n];
        outputs.extend(std::iter::repeat_n(stacked * rows[1], self.x.nrows()));
        Some(CoverScaling { inputs, outputs, h })
    }

    /// The exact operator `T(δ, jω)` (module doc) for given parameter values.
    pub fn exact(&self, dl: &ParameterDeltas, w: f64) -> CMatrix {
        let (n, t) = (self.kept, self.k0.nrows());
        let (nu, nd, no) = (self.yu0.ncols(), self.yd.ncols(), self.x.nrows());
        let e = self.coupling(dl, w);
        let mut left = CMatrix::zeros(n + no, t);
        left.view_mut((0, 0), (n, t)).copy_from(&(-&e));
        left.view_mut((n, 0), (no, t)).copy_from(&real(&self.x));
        let mut right = CMatrix::zeros(t, n + nu + nd);
        right.view_mut((0, 0), (t, n)).copy_from(&(-e.transpose()));
        right
            .view_mut((0, n), (t, nu))
            .copy_from(&real(&self.y_u(dl)));
        right
            .view_mut((0, n + nu), (t, nd))
            .copy_from(&real(&self.yd));
        let solved = self.s(dl, w).lu().solve(&right).unwrap_or_else(|| {
            CMatrix::from_element(t, n + nu + nd, Complex64::new(f64::NAN, 0.0))
        });
        let mut out = left * solved;
        let mut stat = CMatrix::zeros(t, nu + nd);
        stat.view_mut((0, 0), (t, nu)).copy_from(&real(&self.yu0));
        stat.view_mut((0, nu), (t, nd)).copy_from(&real(&self.yd));
        let static_part = real(&self.x) * stat;
        let mut o = out.view_mut((n, n), (no, nu + nd));
        o -= static_part;
        out
    }
}

/// `m = U X` with U's r orthonormal columns spanning m's range (thin SVD,
/// singular values below 1e-12 σ̄ dropped).
fn range_factor(m: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let svd = m.clone().svd(true, false);
    let u = svd.u.expect("asked for");
    let smax = svd.singular_values.max();
    let keep: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| smax > 0.0 && svd.singular_values[i] > 1e-12 * smax)
        .collect();
    let u = u.select_columns(keep.iter());
    let x = u.transpose() * m;
    (u, x)
}

fn real(m: &DMatrix<f64>) -> CMatrix {
    m.map(|v| Complex64::new(v, 0.0))
}

fn complex(re: &DMatrix<f64>, im: &DMatrix<f64>) -> CMatrix {
    re.zip_map(im, Complex64::new)
}
