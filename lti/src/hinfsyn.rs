//! Suboptimal output-feedback H∞ synthesis with γ-iteration and a verified
//! result.
//!
//! Generalized plant, partitioned with the **last** `ncon` inputs `u` and the
//! **last** `nmeas` outputs `y` (python-control / MATLAB convention):
//!
//! ```text
//! ẋ = A x + B1 w + B2 u
//! z = C1 x + D11 w + D12 u
//! y = C2 x + D21 w + D22 u
//! ```
//!
//! Steps (Glover–Doyle 1988; Zhou–Doyle–Glover, *Robust and Optimal Control*,
//! ch. 17, "general case"; Safonov–Limebeer–Chiang 1989 for loop shifting):
//!
//! 1. **State balancing**: exact diagonal similarity (powers of two) of
//!    `[A B; C 0]`; the controller maps y → u, so it is unaffected, only the
//!    Riccati solutions live in the balanced coordinates.
//! 2. **D22 loop shift**: synthesize `K0` for `D22 = 0`; the controller for
//!    the real plant is `K = K0 (I + D22 K0)⁻¹`.
//! 3. **Scaling of D12, D21**: with SVDs `D12 = U Σ Vᵀ`, `D21 = Ũ Σ̃ Ṽᵀ`, an
//!    orthogonal change of `z` (`Θ = [U⊥ U]ᵀ`) and of `w` (`[Ṽ⊥ Ṽ]`) and the
//!    invertible `u = V Σ⁻¹ ũ`, `ỹ = Σ̃⁻¹ Ũᵀ y` give `D12 = [0; I]`,
//!    `D21 = [0 I]`; orthogonal maps preserve ‖T_zw‖∞. Rank checks come first.
//! 4. **D11 ≠ 0** is handled by the general formulas directly (no separate
//!    shift): with `D11 = [D1111 D1112; D1121 D1122]` partitioned conformally,
//!    γ must exceed `γ_D = max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ])`.
//! 5. **Riccati equations** for a γ, with `B = [B1 B2]`, `D1• = [D11 D12]`,
//!    `R = D1•ᵀD1• − diag(γ²I, 0)`, `C = [C1; C2]`, `D•1 = [D11; D21]`,
//!    `R̃ = D•1D•1ᵀ − diag(γ²I, 0)`:
//!
//!    ```text
//!    X = Ric [ A − B R⁻¹ D1•ᵀ C1          −B R⁻¹ Bᵀ                  ]
//!            [ −C1ᵀ(I − D1• R⁻¹ D1•ᵀ)C1    −(A − B R⁻¹ D1•ᵀ C1)ᵀ     ]
//!    Y = Ric [ (A − B1 D•1ᵀ R̃⁻¹ C)ᵀ        −Cᵀ R̃⁻¹ C                 ]
//!            [ −B1(I − D•1ᵀ R̃⁻¹ D•1)B1ᵀ   −(A − B1 D•1ᵀ R̃⁻¹ C)      ]
//!    ```
//!
//!    γ is feasible iff both stabilizing solutions exist (no imaginary-axis
//!    Hamiltonian eigenvalues), `X ≥ 0`, `Y ≥ 0` and `ρ(XY) < γ²`.
//!    Both are solved by [`crate::riccati::solve_care_with`] (ordered Schur
//!    of the symplectically scaled Hamiltonian, Newton refinement); a γ whose
//!    relative residual misses `riccati_tol` counts as infeasible.
//! 6. **Central controller** (ZDG ch. 17, general case; `F = −R⁻¹(D1•ᵀC1 + BᵀX)`,
//!    `L = −(B1D•1ᵀ + YCᵀ)R̃⁻¹`, `Z = (I − γ⁻²YX)⁻¹`):
//!
//!    ```text
//!    D̂11 = −D1121 D1111ᵀ (γ²I − D1111 D1111ᵀ)⁻¹ D1112 − D1122
//!    D̂12 D̂12ᵀ = I − D1121 (γ²I − D1111ᵀ D1111)⁻¹ D1121ᵀ
//!    D̂21ᵀ D̂21 = I − D1112ᵀ (γ²I − D1111 D1111ᵀ)⁻¹ D1112
//!    B̂2 = Z (B2 + L12) D̂12,      Ĉ2 = −D̂21 (C2 + F12)
//!    B̂1 = −Z L2 + B̂2 D̂12⁻¹ D̂11, Ĉ1 = F2 + D̂11 D̂21⁻¹ Ĉ2
//!    Â  = A + B F + B̂1 D̂21⁻¹ Ĉ2,  K = (Â, B̂1, Ĉ1, D̂11)   (order n)
//!    ```
//! 7. **γ-iteration**: bracket by factors of 10, then bisection in log(γ)
//!    until `γ_hi/γ_lo − 1 ≤ gamma_rel_tol` (default 0.1 %).
//! 8. **Verification** (every synthesis): closed loop `F_l(P, K)` strictly
//!    stable and `‖F_l(P,K)‖∞ ≤ γ(1 + verify_tol)` by the independent
//!    Hamiltonian algorithm of [`crate::hinfnorm`]. On failure γ is raised
//!    (back-off) and the synthesis repeated; if it never verifies the result
//!    is an error, never a controller.
//!
//!    **One tolerance policy** ([`verified_bound`]): the bound a closed loop
//!    must respect is `γ(1 + verify_tol)`, here for the proven *upper* bound of
//!    the norm (computed to 1e-7). Any later re-check of the same loop (the
//!    design crate's, with other norm options or a frequency sweep) compares
//!    its *lower* bounds against the same `verified_bound`: a lower bound is
//!    below the true norm, hence below this upper bound, so a correct synthesis
//!    always passes it, and a re-check fails only if this verification was wrong.

use crate::dense;
use crate::hinfnorm::{hinf_norm, HinfNorm, HinfNormOptions};
use crate::riccati::{solve_care_with, CareOptions, CareSolution};
use crate::statespace::StateSpace;
use nalgebra::{stack, DMatrix};
use num_complex::Complex64;

/// Relative floor of the γ search: below `1e-9 ×` the first feasible γ the
/// achievable γ counts as zero (perfect attenuation up to round-off).
pub const GAMMA_FLOOR_REL: f64 = 1e-9;

/// Why a synthesis failed; each ill-posed condition has its own variant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HinfError {
    /// The plant has a NaN or infinite entry (the problem is not defined).
    #[error("hinfsyn: plant matrix {matrix} has a non-finite entry {value} at ({row}, {col})")]
    NonFinitePlant {
        /// `A`, `B`, `C` or `D`.
        matrix: &'static str,
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        col: usize,
        /// The entry.
        value: f64,
    },
    /// `nmeas`/`ncon` do not fit the plant dimensions.
    #[error("hinfsyn: bad partition: {what} (plant has {ninputs} inputs, {noutputs} outputs)")]
    BadPartition {
        /// Description.
        what: String,
        /// Plant inputs.
        ninputs: usize,
        /// Plant outputs.
        noutputs: usize,
    },
    /// D12 must have full column rank (every control input penalized).
    #[error(
        "hinfsyn: D12 is not of full column rank (singular values {sigma_min:e} / {sigma_max:e})"
    )]
    D12NotFullColumnRank {
        /// Smallest singular value.
        sigma_min: f64,
        /// Largest singular value.
        sigma_max: f64,
    },
    /// D21 must have full row rank (every measurement noisy).
    #[error(
        "hinfsyn: D21 is not of full row rank (singular values {sigma_min:e} / {sigma_max:e})"
    )]
    D21NotFullRowRank {
        /// Smallest singular value.
        sigma_min: f64,
        /// Largest singular value.
        sigma_max: f64,
    },
    /// (A, B2) has an uncontrollable mode with Re λ ≥ 0.
    #[error("hinfsyn: (A, B2) is not stabilizable: mode {re} + {im}j is uncontrollable")]
    Unstabilizable {
        /// Real part of the mode.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// (C2, A) has an unobservable mode with Re λ ≥ 0.
    #[error("hinfsyn: (C2, A) is not detectable: mode {re} + {im}j is unobservable")]
    Undetectable {
        /// Real part of the mode.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// `[A − jωI, B2; C1, D12]` loses column rank at ω (P12 has a jω-axis zero).
    #[error("hinfsyn: [A - jwI, B2; C1, D12] loses full column rank at w = {omega} rad/s")]
    P12ImaginaryAxisZero {
        /// Frequency of the zero.
        omega: f64,
    },
    /// `[A − jωI, B1; C2, D21]` loses row rank at ω (P21 has a jω-axis zero).
    #[error("hinfsyn: [A - jwI, B1; C2, D21] loses full row rank at w = {omega} rad/s")]
    P21ImaginaryAxisZero {
        /// Frequency of the zero.
        omega: f64,
    },
    /// No γ in the allowed range satisfies the existence conditions.
    #[error("hinfsyn: no feasible gamma in [{lo:e}, {hi:e}] ({reason})")]
    InfeasibleGammaRange {
        /// Lower end of the range searched.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Last failing condition at `hi`.
        reason: String,
    },
    /// The controller did not pass the closed-loop verification even after
    /// raising γ.
    #[error("hinfsyn: verification failed at gamma = {gamma:e}: {reason}")]
    VerificationFailed {
        /// The γ of the last attempt.
        gamma: f64,
        /// What failed (closed-loop norm, stability).
        reason: String,
    },
    /// The loop-shifted controller is ill-posed (`I + D22 K0(∞)` singular).
    #[error("hinfsyn: feedback loop ill-posed: I + D22*Dk is singular")]
    IllPosedLoop,
    /// An option has an invalid value.
    #[error("hinfsyn: option `{name}` = {value} is invalid ({why})")]
    BadOption {
        /// Option name.
        name: &'static str,
        /// Value.
        value: f64,
        /// Reason.
        why: &'static str,
    },
}

/// Options of [`hinfsyn`].
#[derive(Debug, Clone, PartialEq)]
pub struct HinfOptions {
    /// Relative γ tolerance of the bisection, `γ_hi/γ_lo − 1` (default 1e-3).
    pub gamma_rel_tol: f64,
    /// Smallest γ to consider (default 0: only the D11 bound applies).
    pub gamma_min: f64,
    /// Largest γ to consider (default 1e8).
    pub gamma_max: f64,
    /// Balance the plant states first (default true).
    pub balance: bool,
    /// Allowed relative excess of the verified closed-loop norm over γ
    /// (default 1e-6, the accuracy of the norm computation ×1).
    pub verify_tol: f64,
    /// Maximum number of γ back-offs when verification fails (default 8).
    pub max_backoffs: usize,
    /// Relative tolerance of the jω-axis tests of eigenvalues (default 1e-9).
    pub imag_tol: f64,
    /// Relative rank tolerance for D12, D21 and the PBH tests (default 1e-10).
    pub rank_tol: f64,
    /// Largest accepted relative Riccati residual; a γ whose X or Y misses
    /// it counts as infeasible (default 1e-8).
    pub riccati_tol: f64,
}

impl Default for HinfOptions {
    fn default() -> Self {
        HinfOptions {
            gamma_rel_tol: 1e-3,
            gamma_min: 0.0,
            gamma_max: 1e8,
            balance: true,
            verify_tol: 1e-6,
            max_backoffs: 8,
            imag_tol: 1e-9,
            rank_tol: 1e-10,
            riccati_tol: 1e-8,
        }
    }
}

/// Diagnostics of a synthesis.
#[derive(Debug, Clone, PartialEq)]
pub struct HinfInfo {
    /// Independently computed closed-loop H∞ norm (with its bounds).
    pub closed_loop_norm: HinfNorm,
    /// Largest real part of the closed-loop poles (< 0).
    pub max_closed_loop_real: f64,
    /// Smallest damping ratio −Re λ/|λ| of the closed-loop poles.
    pub min_closed_loop_damping: f64,
    /// How many times γ was raised because verification failed.
    pub backoffs: usize,
    /// The D11 lower bound γ_D (0 if D11 = 0).
    pub gamma_d11: f64,
    /// ρ(XY)/γ² at the returned γ (< 1).
    pub rho_xy_ratio: f64,
}

/// A verified H∞ controller.
#[derive(Debug, Clone, PartialEq)]
pub struct HinfSynthesis {
    /// The central controller K (y → u), order = plant order.
    pub controller: StateSpace,
    /// The γ the controller was synthesized for; ‖F_l(P,K)‖∞ ≤ γ(1+verify_tol).
    pub gamma: f64,
    /// The largest γ known infeasible: tested, or the D11 bound γ_D, or
    /// `gamma_min` (0 if nothing is known).
    pub gamma_lower: f64,
    /// The closed loop F_l(P, K) from w to z.
    pub closed_loop: StateSpace,
    /// Relative residual of the X Riccati equation.
    pub x_residual: f64,
    /// Relative residual of the Y Riccati equation.
    pub y_residual: f64,
    /// Number of γ values tested.
    pub iterations: usize,
    /// Diagnostics.
    pub info: HinfInfo,
}

/// The normalized plant of steps 1–3 and the maps back.
struct Normalized {
    a: DMatrix<f64>,
    b1: DMatrix<f64>,
    b2: DMatrix<f64>,
    c1: DMatrix<f64>,
    c2: DMatrix<f64>,
    d11: DMatrix<f64>,
    /// u = ru · ũ
    ru: DMatrix<f64>,
    /// ỹ = ry · y
    ry: DMatrix<f64>,
    /// Original D22 (loop shift).
    d22: DMatrix<f64>,
    m1: usize,
    m2: usize,
    p1: usize,
    p2: usize,
}

/// A feasible γ's solutions.
struct Candidate {
    x_res: f64,
    y_res: f64,
    rho: f64,
    /// Controller for the normalized plant (ỹ → ũ).
    k: StateSpace,
}

/// Synthesizes a verified suboptimal H∞ controller for the generalized plant
/// `p`; the last `ncon` inputs are controls, the last `nmeas` outputs
/// measurements. See the module documentation for the method.
pub fn hinfsyn(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    opts: &HinfOptions,
) -> Result<HinfSynthesis, HinfError> {
    check_options(opts)?;
    check_plant(p, nmeas, ncon)?;
    let nz = normalize(p, nmeas, ncon, opts)?;
    check_axis_conditions(&nz, opts)?;
    let gamma_d = d11_bound(&nz);
    let base = gamma_d.max(opts.gamma_min);
    let mut search = GammaSearch::bracket(&nz, base, opts)?;
    let at_floor = search.walk_down(&nz, base, opts);
    if !at_floor {
        search.bisect(&nz, opts);
    }
    verify_with_backoff(p, &nz, search, gamma_d, opts)
}

/// A finite plant whose partition leaves at least one exogenous input and
/// output beside `ncon` controls and `nmeas` measurements.
fn check_plant(p: &StateSpace, nmeas: usize, ncon: usize) -> Result<(), HinfError> {
    for (matrix, x) in [("A", &p.a), ("B", &p.b), ("C", &p.c), ("D", &p.d)] {
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(HinfError::NonFinitePlant {
                matrix,
                row: k % x.nrows(),
                col: k / x.nrows(),
                value: x[k],
            });
        }
    }
    let (m, pp) = (p.ninputs(), p.noutputs());
    if ncon == 0 || nmeas == 0 || ncon >= m || nmeas >= pp {
        return Err(HinfError::BadPartition {
            what: format!("ncon = {ncon}, nmeas = {nmeas} must be ≥ 1 and leave ≥ 1 exogenous input and output"),
            ninputs: m,
            noutputs: pp,
        });
    }
    Ok(())
}

/// The γ search: every γ ≤ `lo` is infeasible (γ_D by theory, others
/// tested), `hi` is feasible with the controller `cand`.
struct GammaSearch {
    lo: f64,
    hi: f64,
    cand: Candidate,
    /// γ values tried so far.
    iterations: usize,
}

impl GammaSearch {
    /// The bracket: a feasible γ_hi found by factors of 10 upwards from
    /// `max(2·base, 1)`.
    fn bracket(nz: &Normalized, base: f64, opts: &HinfOptions) -> Result<GammaSearch, HinfError> {
        let mut lo = base;
        let mut iterations = 0usize;
        let mut hi = (base * 2.0).max(1.0).min(opts.gamma_max);
        let cand = loop {
            iterations += 1;
            match try_gamma(nz, hi, opts) {
                Ok(c) => break c,
                Err(why) => {
                    lo = hi;
                    if hi >= opts.gamma_max {
                        return Err(HinfError::InfeasibleGammaRange {
                            lo: base,
                            hi: opts.gamma_max,
                            reason: why,
                        });
                    }
                    hi = (hi * 10.0).min(opts.gamma_max);
                }
            }
        };
        Ok(GammaSearch {
            lo,
            hi,
            cand,
            iterations,
        })
    }

    /// When nothing below the bracket was tested yet: walk down by factors of
    /// 10, at most to GAMMA_FLOOR_REL × the first feasible γ (below it γ
    /// counts as zero). True when that floor is feasible.
    fn walk_down(&mut self, nz: &Normalized, base: f64, opts: &HinfOptions) -> bool {
        let floor = self.hi * GAMMA_FLOOR_REL;
        if self.lo != base {
            return false;
        }
        loop {
            let down = (self.hi / 10.0).max(base).max(floor);
            if down <= self.lo * (1.0 + opts.gamma_rel_tol) || down >= self.hi {
                return false;
            }
            self.iterations += 1;
            match try_gamma(nz, down, opts) {
                Ok(c) => {
                    self.hi = down;
                    self.cand = c;
                    if down <= floor {
                        return true;
                    }
                }
                Err(_) => {
                    self.lo = down;
                    return false;
                }
            }
        }
    }

    /// Bisection in log γ down to `gamma_rel_tol`.
    fn bisect(&mut self, nz: &Normalized, opts: &HinfOptions) {
        while self.lo > 0.0 && self.hi / self.lo - 1.0 > opts.gamma_rel_tol {
            let mid = (self.lo * self.hi).sqrt();
            self.iterations += 1;
            match try_gamma(nz, mid, opts) {
                Ok(c) => {
                    self.hi = mid;
                    self.cand = c;
                }
                Err(_) => self.lo = mid,
            }
        }
    }
}

/// The controller of the search's feasible γ, verified on the original plant
/// `p`; where verification fails, γ is raised geometrically (1 %, 2 %, 4 %, …
/// above the last) up to `max_backoffs` times.
fn verify_with_backoff(
    p: &StateSpace,
    nz: &Normalized,
    search: GammaSearch,
    gamma_d: f64,
    opts: &HinfOptions,
) -> Result<HinfSynthesis, HinfError> {
    let GammaSearch {
        lo,
        hi,
        mut cand,
        mut iterations,
    } = search;
    let mut gamma = hi;
    let mut backoffs = 0usize;
    loop {
        match finish_and_verify(p, nz, &cand, gamma, opts) {
            Ok((controller, closed_loop, norm, max_re, min_damp)) => {
                return Ok(HinfSynthesis {
                    controller,
                    gamma,
                    gamma_lower: lo,
                    closed_loop,
                    x_residual: cand.x_res,
                    y_residual: cand.y_res,
                    iterations,
                    info: HinfInfo {
                        closed_loop_norm: norm,
                        max_closed_loop_real: max_re,
                        min_closed_loop_damping: min_damp,
                        backoffs,
                        gamma_d11: gamma_d,
                        rho_xy_ratio: cand.rho / (gamma * gamma),
                    },
                });
            }
            Err(reason) => {
                backoffs += 1;
                if backoffs > opts.max_backoffs {
                    return Err(HinfError::VerificationFailed { gamma, reason });
                }
                gamma *= 1.0 + 0.01 * f64::powi(2.0, backoffs as i32 - 1);
                if gamma > opts.gamma_max {
                    return Err(HinfError::VerificationFailed { gamma, reason });
                }
                iterations += 1;
                match try_gamma(nz, gamma, opts) {
                    Ok(c) => cand = c,
                    Err(why) => {
                        return Err(HinfError::VerificationFailed {
                            gamma,
                            reason: format!("{reason}; raised gamma infeasible: {why}"),
                        })
                    }
                }
            }
        }
    }
}

fn check_options(o: &HinfOptions) -> Result<(), HinfError> {
    let bad = |name, value, why| Err(HinfError::BadOption { name, value, why });
    if !(o.gamma_rel_tol > 0.0 && o.gamma_rel_tol < 1.0) {
        return bad("gamma_rel_tol", o.gamma_rel_tol, "must be in (0, 1)");
    }
    if !(o.gamma_min >= 0.0 && o.gamma_max > o.gamma_min && o.gamma_max.is_finite()) {
        return bad(
            "gamma_max",
            o.gamma_max,
            "need 0 <= gamma_min < gamma_max < inf",
        );
    }
    if !(o.verify_tol >= 0.0 && o.verify_tol < 1.0) {
        return bad("verify_tol", o.verify_tol, "must be in [0, 1)");
    }
    if !(o.imag_tol > 0.0 && o.imag_tol < 1e-2) {
        return bad("imag_tol", o.imag_tol, "must be in (0, 1e-2)");
    }
    if !(o.rank_tol > 0.0 && o.rank_tol < 1e-2) {
        return bad("rank_tol", o.rank_tol, "must be in (0, 1e-2)");
    }
    Ok(())
}

/// Orthonormal basis of the orthogonal complement of the columns of `u`
/// (which are orthonormal), `k×(k − r)`.
fn complement(u: &DMatrix<f64>) -> DMatrix<f64> {
    let k = u.nrows();
    let proj = DMatrix::identity(k, k) - u * u.transpose();
    let eig = proj.symmetric_eigen();
    let idx: Vec<usize> = (0..k).filter(|&i| eig.eigenvalues[i] > 0.5).collect();
    DMatrix::from_fn(k, idx.len(), |i, j| eig.eigenvectors[(i, idx[j])])
}

/// Thin SVD `M = U diag(s) Vᵀ` with singular values sorted descending.
fn svd_sorted(mm: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>, DMatrix<f64>) {
    let svd = mm.clone().svd(true, true);
    let u = svd.u.unwrap();
    let vt = svd.v_t.unwrap();
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    // total_cmp: a NaN singular value (from a non-finite input) sorts first
    // instead of panicking, and the caller's finiteness checks report it.
    idx.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let s: Vec<f64> = idx.iter().map(|&i| svd.singular_values[i]).collect();
    let us = DMatrix::from_fn(u.nrows(), idx.len(), |i, j| u[(i, idx[j])]);
    let vs = DMatrix::from_fn(vt.ncols(), idx.len(), |i, j| vt[(idx[j], i)]);
    (us, s, vs)
}

// clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
#[allow(clippy::toplevel_ref_arg)]
fn normalize(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    opts: &HinfOptions,
) -> Result<Normalized, HinfError> {
    let n = p.nstates();
    let (m, pp) = (p.ninputs(), p.noutputs());
    let (m2, p2) = (ncon, nmeas);
    let (m1, p1) = (m - m2, pp - p2);
    if p1 < m2 || m1 < p2 {
        return Err(HinfError::BadPartition {
            what: format!("need #z = {p1} >= #u = {m2} and #w = {m1} >= #y = {p2} (rank conditions of D12, D21)"),
            ninputs: m,
            noutputs: pp,
        });
    }
    let (a, b, c) = if opts.balance && n > 0 {
        let (bal, _) = p.balance();
        (bal.a, bal.b, bal.c)
    } else {
        (p.a.clone(), p.b.clone(), p.c.clone())
    };
    let b1 = b.columns(0, m1).into_owned();
    let b2 = b.columns(m1, m2).into_owned();
    let c1 = c.rows(0, p1).into_owned();
    let c2 = c.rows(p1, p2).into_owned();
    let d11 = p.d.view((0, 0), (p1, m1)).into_owned();
    let d12 = p.d.view((0, m1), (p1, m2)).into_owned();
    let d21 = p.d.view((p1, 0), (p2, m1)).into_owned();
    let d22 = p.d.view((p1, m1), (p2, m2)).into_owned();
    // D12 = U Σ Vᵀ.
    let (u12, s12, v12) = svd_sorted(&d12);
    let (smax, smin) = (s12[0], *s12.last().unwrap());
    if smin <= opts.rank_tol * smax || smin.is_nan() || smax == 0.0 {
        return Err(HinfError::D12NotFullColumnRank {
            sigma_min: smin,
            sigma_max: smax,
        });
    }
    let (u21, s21, v21) = svd_sorted(&d21);
    let (tmax, tmin) = (s21[0], *s21.last().unwrap());
    if tmin <= opts.rank_tol * tmax || tmin.is_nan() || tmax == 0.0 {
        return Err(HinfError::D21NotFullRowRank {
            sigma_min: tmin,
            sigma_max: tmax,
        });
    }
    // Θ = [U⊥ U]ᵀ acting on z; W = [V⊥ V] acting on w.
    let u12c = complement(&u12);
    let theta = stack![u12c.transpose(); u12.transpose()];
    let wmat = stack![complement(&v21), v21];
    let ru = &v12
        * DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            m2,
            s12.iter().map(|s| 1.0 / s),
        ));
    let ry = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        p2,
        s21.iter().map(|s| 1.0 / s),
    )) * u21.transpose();
    Ok(Normalized {
        b1: &b1 * &wmat,
        b2: &b2 * &ru,
        c1: &theta * &c1,
        c2: &ry * &c2,
        d11: &theta * &d11 * &wmat,
        a,
        ru,
        ry,
        d22,
        m1,
        m2,
        p1,
        p2,
    })
}

fn is_imag(z: &Complex64, tol: f64) -> bool {
    z.re.abs() <= tol * z.norm().max(f64::MIN_POSITIVE)
}

/// σ_min of a complex matrix relative to its σ_max.
fn rel_sigma_min(mm: &DMatrix<Complex64>) -> f64 {
    let s = mm.singular_values();
    let mx = s.iter().cloned().fold(0.0, f64::max);
    let mn = s.iter().cloned().fold(f64::INFINITY, f64::min);
    if mx == 0.0 {
        0.0
    } else {
        mn / mx
    }
}

/// PBH tests: stabilizability of (A, B2), detectability of (C2, A) and the
/// jω-axis rank conditions of P12 and P21.
// clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
#[allow(clippy::toplevel_ref_arg)]
fn check_axis_conditions(nz: &Normalized, opts: &HinfOptions) -> Result<(), HinfError> {
    let n = nz.a.nrows();
    if n == 0 {
        return Ok(());
    }
    let cplx = |m: &DMatrix<f64>| m.map(|v| Complex64::new(v, 0.0));
    let ev = dense::eigenvalues(&nz.a).unwrap_or_default();
    for z in ev.iter().filter(|z| z.re >= -opts.imag_tol * z.norm()) {
        let shifted = cplx(&nz.a) - DMatrix::from_diagonal_element(n, n, *z);
        let ab = stack![shifted, cplx(&nz.b2)];
        if rel_sigma_min(&ab) <= opts.rank_tol.sqrt() * 1e-3 {
            return Err(HinfError::Unstabilizable { re: z.re, im: z.im });
        }
        let ac = stack![shifted; cplx(&nz.c2)];
        if rel_sigma_min(&ac) <= opts.rank_tol.sqrt() * 1e-3 {
            return Err(HinfError::Undetectable { re: z.re, im: z.im });
        }
    }
    // P12: with D12 = [0; I], rank [A − jωI, B2; C1, D12] = n + m2 iff
    // (A − B2 C12, C11) has no unobservable jω-axis mode.
    let q = nz.p1 - nz.m2;
    let c11 = nz.c1.rows(0, q).into_owned();
    let c12 = nz.c1.rows(q, nz.m2).into_owned();
    let abar = &nz.a - &nz.b2 * &c12;
    for z in dense::eigenvalues(&abar).unwrap_or_default() {
        if is_imag(&z, 1e-8) {
            let jw = DMatrix::from_diagonal_element(n, n, Complex64::new(0.0, z.im));
            let m = stack![cplx(&abar) - jw; cplx(&c11)];
            if rel_sigma_min(&m) <= 1e-8 {
                return Err(HinfError::P12ImaginaryAxisZero { omega: z.im.abs() });
            }
        }
    }
    let r = nz.m1 - nz.p2;
    let b11 = nz.b1.columns(0, r).into_owned();
    let b12 = nz.b1.columns(r, nz.p2).into_owned();
    let atil = &nz.a - &b12 * &nz.c2;
    for z in dense::eigenvalues(&atil).unwrap_or_default() {
        if is_imag(&z, 1e-8) {
            let jw = DMatrix::from_diagonal_element(n, n, Complex64::new(0.0, z.im));
            let m = stack![cplx(&atil) - jw, cplx(&b11)];
            if rel_sigma_min(&m) <= 1e-8 {
                return Err(HinfError::P21ImaginaryAxisZero { omega: z.im.abs() });
            }
        }
    }
    Ok(())
}

/// γ_D = max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ]).
fn d11_bound(nz: &Normalized) -> f64 {
    let q = nz.p1 - nz.m2;
    let r = nz.m1 - nz.p2;
    let top = nz.d11.rows(0, q).into_owned();
    let left = nz.d11.columns(0, r).into_owned();
    dense::sigma_max(&top).max(dense::sigma_max(&left))
}

/// Stabilizing solution of `Aᵀ X + X A − X G X + Q = 0` by the workspace's
/// Riccati solver ([`crate::riccati::solve_care_with`]: symplectic scaling,
/// ordered Schur of the Hamiltonian with the own-modulus jω-axis test, Newton
/// refinement), accepted only if its relative residual is at most
/// `riccati_tol`. Errors as text (they explain why a γ is infeasible).
fn care_checked(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    imag_tol: f64,
    riccati_tol: f64,
) -> Result<CareSolution, String> {
    // B R⁻¹ Bᵀ and friends are symmetric only to cond(R)·eps, which near γ_D
    // exceeds the solver's symmetry check: symmetrize (the exact G, Q are).
    let sym = |m: &DMatrix<f64>| (m + m.transpose()) * 0.5;
    let opts = CareOptions {
        axis_tol: imag_tol,
        ..CareOptions::default()
    };
    let sol = solve_care_with(a, &sym(g), &sym(q), &opts).map_err(|e| e.to_string())?;
    // NaN residuals fail too.
    if sol.residual_rel.is_nan() || sol.residual_rel > riccati_tol {
        return Err(format!(
            "Riccati residual {:e} above tolerance {riccati_tol:e}",
            sol.residual_rel
        ));
    }
    Ok(sol)
}

/// The existence conditions and central controller at one γ.
// clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
#[allow(clippy::toplevel_ref_arg)]
fn try_gamma(nz: &Normalized, gamma: f64, opts: &HinfOptions) -> Result<Candidate, String> {
    let g2 = gamma * gamma;
    // D11 condition.
    if d11_bound(nz) >= gamma {
        return Err(format!("gamma {gamma} <= D11 bound"));
    }
    // The two Riccati equations are independent: solved side by side.
    // [B1 B2], read by the control equation and the central controller.
    let b = stack![nz.b1, nz.b2];
    let (x_eq, y_eq) = rayon::join(|| x_riccati(nz, &b, g2, opts), || y_riccati(nz, g2, opts));
    let (xs, f) = x_eq?;
    let (ys, l) = y_eq?;
    let (x, y) = (&xs.x, &ys.x);
    // X ≥ 0, Y ≥ 0 (to round-off relative to their size).
    for (name, mtx) in [("X", x), ("Y", y)] {
        let ev = dense::sym_eigenvalues(mtx).ok_or("symmetric eigenvalues failed")?;
        let mx = ev.iter().cloned().fold(0.0, f64::max);
        let mn = ev.iter().cloned().fold(f64::INFINITY, f64::min);
        if mn < -1e-8 * mx.max(f64::MIN_POSITIVE) {
            return Err(format!(
                "{name} not positive semidefinite (min eigenvalue {mn:e}, max {mx:e})"
            ));
        }
    }
    let xy = dense::matmul(x, y);
    let rho = dense::eigenvalues(&xy)
        .ok_or("eigenvalues of XY failed")?
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    if rho >= g2 {
        return Err(format!("rho(XY) = {rho:e} >= gamma^2 = {g2:e}"));
    }
    Ok(Candidate {
        x_res: xs.residual_rel,
        y_res: ys.residual_rel,
        rho,
        k: central_controller(nz, &b, g2, x, y, &f, &l)?,
    })
}

/// The control Riccati equation at `γ² = g2` (with `b = [B1 B2]`, `[D11 D12]`
/// and the normalized `D12 = [0; I]`): its solution X and the state
/// feedback `F = −R⁻¹(D1ᵀC1 + BᵀX)`.
// clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
#[allow(clippy::toplevel_ref_arg)]
fn x_riccati(
    nz: &Normalized,
    b: &DMatrix<f64>,
    g2: f64,
    opts: &HinfOptions,
) -> Result<(CareSolution, DMatrix<f64>), String> {
    let (m1, m2, p1) = (nz.m1, nz.m2, nz.p1);
    let q = p1 - m2;
    let d1 = stack![
        nz.d11,
        stack![DMatrix::zeros(q, m2); DMatrix::identity(m2, m2)]
    ];
    let mut rr = d1.transpose() * &d1;
    for i in 0..m1 {
        rr[(i, i)] -= g2;
    }
    let rinv = rr.clone().try_inverse().ok_or("R singular")?;
    let ax = &nz.a - b * &rinv * d1.transpose() * &nz.c1;
    let gx = b * &rinv * b.transpose();
    let qx =
        nz.c1.transpose() * (DMatrix::identity(p1, p1) - &d1 * &rinv * d1.transpose()) * &nz.c1;
    let xs = care_checked(&ax, &gx, &qx, opts.imag_tol, opts.riccati_tol)
        .map_err(|e| format!("X: {e}"))?;
    let f = -(&rinv * (d1.transpose() * &nz.c1 + b.transpose() * &xs.x));
    Ok((xs, f))
}

/// The filter (dual) Riccati equation at `γ² = g2` (with `[C1; C2]`,
/// `[D11; D21]` and the normalized `D21 = [0 I]`): its solution Y and the
/// output injection `L = −(B1 D1ᵀ + Y Cᵀ) R̃⁻¹`.
// clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
#[allow(clippy::toplevel_ref_arg)]
fn y_riccati(
    nz: &Normalized,
    g2: f64,
    opts: &HinfOptions,
) -> Result<(CareSolution, DMatrix<f64>), String> {
    let (m1, p1, p2) = (nz.m1, nz.p1, nz.p2);
    let r = m1 - p2;
    let cc = stack![nz.c1; nz.c2];
    let dd1 = stack![nz.d11; stack![DMatrix::zeros(p2, r), DMatrix::identity(p2, p2)]];
    let mut rt = &dd1 * dd1.transpose();
    for i in 0..p1 {
        rt[(i, i)] -= g2;
    }
    let rtinv = rt.clone().try_inverse().ok_or("R~ singular")?;
    let ay = &nz.a - &nz.b1 * dd1.transpose() * &rtinv * &cc;
    let gy = cc.transpose() * &rtinv * &cc;
    let qy =
        &nz.b1 * (DMatrix::identity(m1, m1) - dd1.transpose() * &rtinv * &dd1) * nz.b1.transpose();
    let ys = care_checked(&ay.transpose(), &gy, &qy, opts.imag_tol, opts.riccati_tol)
        .map_err(|e| format!("Y: {e}"))?;
    let l = -((&nz.b1 * dd1.transpose() + &ys.x * cc.transpose()) * &rtinv);
    Ok((ys, l))
}

/// The central controller of the normalized plant at `γ² = g2` from the
/// Riccati solutions `x`, `y` and their gains `f`, `l`, `b = [B1 B2]` (Glover–Doyle with a
/// general D11).
fn central_controller(
    nz: &Normalized,
    b: &DMatrix<f64>,
    g2: f64,
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    f: &DMatrix<f64>,
    l: &DMatrix<f64>,
) -> Result<StateSpace, String> {
    let n = nz.a.nrows();
    let (m1, m2, p1, p2) = (nz.m1, nz.m2, nz.p1, nz.p2);
    let q = p1 - m2;
    let r = m1 - p2;
    let f12 = f.rows(r, p2).into_owned();
    let f2 = f.rows(m1, m2).into_owned();
    let l12 = l.columns(q, m2).into_owned();
    let l2 = l.columns(p1, p2).into_owned();
    let d1111 = nz.d11.view((0, 0), (q, r)).into_owned();
    let d1112 = nz.d11.view((0, r), (q, p2)).into_owned();
    let d1121 = nz.d11.view((q, 0), (m2, r)).into_owned();
    let d1122 = nz.d11.view((q, r), (m2, p2)).into_owned();
    let inv_a = (DMatrix::identity(q, q) * g2 - &d1111 * d1111.transpose())
        .try_inverse()
        .ok_or("gamma^2 I - D1111 D1111' singular")?;
    let inv_b = (DMatrix::identity(r, r) * g2 - d1111.transpose() * &d1111)
        .try_inverse()
        .ok_or("gamma^2 I - D1111' D1111 singular")?;
    let dh11 = -(&d1121 * d1111.transpose() * &inv_a * &d1112) - &d1122;
    let dh12sq = DMatrix::identity(m2, m2) - &d1121 * &inv_b * d1121.transpose();
    let dh21sq = DMatrix::identity(p2, p2) - d1112.transpose() * &inv_a * &d1112;
    let dh12 = dh12sq
        .cholesky()
        .ok_or("D^12 factor not positive definite")?
        .l();
    let dh21 = dh21sq
        .cholesky()
        .ok_or("D^21 factor not positive definite")?
        .l()
        .transpose();
    let zm = (DMatrix::identity(n, n) - y * x / g2)
        .try_inverse()
        .ok_or("I - YX/gamma^2 singular")?;
    let bh2 = &zm * (&nz.b2 + &l12) * &dh12;
    let ch2 = -(&dh21 * (&nz.c2 + &f12));
    let dh12inv = dh12.clone().try_inverse().ok_or("D^12 singular")?;
    let dh21inv = dh21.clone().try_inverse().ok_or("D^21 singular")?;
    let bh1 = -(&zm * &l2) + &bh2 * &dh12inv * &dh11;
    let ch1 = &f2 + &dh11 * &dh21inv * &ch2;
    let ah = &nz.a + b * f + &bh1 * &dh21inv * &ch2;
    Ok(StateSpace {
        a: ah,
        b: bh1,
        c: ch1,
        d: dh11,
    })
}

/// The bound `γ(1 + verify_tol)` every verification of a closed loop synthesized
/// for `γ` checks against (see the module doc, step 8).
pub fn verified_bound(gamma: f64, opts: &HinfOptions) -> f64 {
    gamma * (1.0 + opts.verify_tol)
}

type Verified = (StateSpace, StateSpace, HinfNorm, f64, f64);

/// Maps the normalized controller back (scalings, D22 loop shift), forms the
/// closed loop with the original plant and verifies it.
fn finish_and_verify(
    p: &StateSpace,
    nz: &Normalized,
    cand: &Candidate,
    gamma: f64,
    opts: &HinfOptions,
) -> Result<Verified, String> {
    let k = &cand.k;
    // K0 = ru K̃ ry (ỹ = ry y, u = ru ũ).
    let (ak, bk, ck, dk) = (
        k.a.clone(),
        &k.b * &nz.ry,
        &nz.ru * &k.c,
        &nz.ru * &k.d * &nz.ry,
    );
    // Loop shift: K = K0 (I + D22 K0)⁻¹ → M = (I + Dk D22)⁻¹.
    let ncon = nz.m2;
    let mm = (DMatrix::identity(ncon, ncon) + &dk * &nz.d22)
        .try_inverse()
        .ok_or("loop shift ill-posed: I + Dk D22 singular")?;
    let ctrl = StateSpace {
        a: &ak - &bk * &nz.d22 * &mm * &ck,
        b: &bk * (DMatrix::identity(nz.p2, nz.p2) - &nz.d22 * &mm * &dk),
        c: &mm * &ck,
        d: &mm * &dk,
    };
    let cl = p
        .lft(&ctrl, nz.m2, nz.p2)
        .map_err(|e| format!("closed loop: {e}"))?;
    let ev = dense::eigenvalues(&cl.a).ok_or("closed-loop eigenvalues did not converge")?;
    let mut max_re = f64::NEG_INFINITY;
    let mut min_damp = f64::INFINITY;
    for z in &ev {
        max_re = max_re.max(z.re);
        if z.norm() > 0.0 {
            min_damp = min_damp.min(-z.re / z.norm());
        }
    }
    if ev.iter().any(|z| z.re >= 0.0) {
        return Err(format!("closed loop unstable (max real part {max_re:e})"));
    }
    let norm = hinf_norm(
        &cl,
        &HinfNormOptions {
            rel_tol: 1e-7,
            ..HinfNormOptions::default()
        },
    )
    .map_err(|e| format!("closed-loop norm: {e}"))?;
    if norm.upper > verified_bound(gamma, opts) {
        return Err(format!(
            "closed-loop H-infinity norm {:e} exceeds gamma {gamma:e}",
            norm.upper
        ));
    }
    Ok((ctrl, cl, norm, max_re, min_damp))
}
