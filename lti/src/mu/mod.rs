//! Structured singular value μ: upper and lower bounds for a constant complex
//! matrix and over a frequency grid of a state-space system.
//!
//! For `M ∈ C^{p×q}` and a block structure **Δ** (block-diagonal `Δ ∈ C^{q×p}`
//! made of repeated real scalars `δᵢ I`, repeated complex scalars `δᵢ I` and
//! full complex blocks `Δᵢ`), the loop `w = Δ z`, `z = M w` is singular when
//! `det(I − M Δ) = 0`, and
//!
//! ```text
//! μ(M) = 1 / min{ σ̄(Δ) : Δ ∈ **Δ**, det(I − M Δ) = 0 }   (0 if no such Δ)
//! ```
//!
//! * [`structure`]: the blocks, the shapes they impose, padding to a square
//!   problem.
//! * [`upper`]: the D,G-scaling upper bound (Fan–Tits–Doyle), minimised by
//!   L-BFGS on a smoothed maximum eigenvalue; every value it returns is the
//!   exact bound of the scalings it returns.
//! * [`lower`]: the power-iteration lower bound; every value it returns comes
//!   with its destabilizing `Δ`.
//! * [`sweep`]: both bounds over a frequency grid, warm-starting each
//!   frequency from its neighbour, with progress and cancellation hooks.
//!
//! For purely complex structures with at most three full blocks (and no
//! repeated scalars) the D-scaled upper bound equals μ; with real blocks the
//! gap between the bounds can be large, because real μ is discontinuous in
//! `M` and the power iteration finds real destabilizers poorly.

pub mod deflation;
pub mod lower;
pub mod structure;
pub mod sweep;
pub mod upper;

pub use lower::{mu_lower, mu_lower_hinted, LowerBound};
pub use structure::{
    sigma_max, sigma_min, spectral_radius, Block, BlockStructure, CMatrix, MuError,
};
pub use sweep::{
    freq_response, freq_responses, mu_sweep, mu_sweep_responses, MuSweep, SweepControl,
    TICKS_PER_POINT,
};
pub use upper::{mu_upper, mu_upper_fixed_d, Scalings, UpperBound, UpperScalings};

/// Tuning of the bound computations; the defaults suit matrices up to a few
/// dozen rows.
#[derive(Debug, Clone, PartialEq)]
pub struct MuOptions {
    /// L-BFGS iterations of each stage of a warm-started upper bound (one
    /// per [`MuOptions::warm_temperatures`] entry): the first, smooth stage
    /// (D alone, G' at zero) only has to balance the neighbour's D for this
    /// matrix, the last one resolves the bound.
    pub warm_iters: Vec<usize>,
    /// L-BFGS iterations per smoothing stage of a cold start.
    pub cold_iters: usize,
    /// Relative smoothing temperatures `τ/λ_max` of a cold start, from
    /// balancing (large) to nearly exact.
    pub temperatures: Vec<f64>,
    /// Temperatures of a warm start (scalings of a nearby matrix given).
    pub warm_temperatures: Vec<f64>,
    /// A stage at relative temperature `τ/λ` ends when two successive
    /// iterations each lower the smoothed objective by less than this times
    /// `τ/λ` (relative): the smoothing bias is `O(τ)`, so resolving the
    /// smoothed optimum much finer than `τ` buys nothing.
    pub upper_rel_tol: f64,
    /// Correction pairs kept by L-BFGS.
    pub lbfgs_memory: usize,
    /// Which scalings the upper bound may use.
    pub scalings: UpperScalings,
    /// Power iterations of the lower bound.
    pub power_iters: usize,
    /// Number of start vectors of the power iteration.
    pub power_starts: usize,
    /// Run the power iteration on the undeflated matrix instead of the
    /// deflated one (slower; the two find different real destabilizers).
    pub lower_undeflated: bool,
    /// Mixed structures: samples of the common phase of the complex blocks
    /// on the circle, between which eigenvalue crossings of the positive real
    /// axis are located ([`lower`]).
    pub phase_points: usize,
    /// Deflation threshold of the full-D, G bound: channel directions whose
    /// singular values are below this fraction of `σ̄(M)` are dropped
    /// ([`deflation`]); the lifted certificate is exact regardless. The lower
    /// bound's phase search drops the same singular values of `M` to solve
    /// its eigenproblems at the rank of `M` ([`lower`]).
    pub deflation_tol: f64,
    /// In a sweep, the number of contiguous runs the grid is cut into (run in
    /// parallel; each starts cold and warm-starts along itself). Fixed rather
    /// than the thread count, so the bounds are the same on every machine.
    pub segments: usize,
    /// In a sweep, also run the backward pass (each point warm-started from
    /// its right neighbour as well; see [`sweep`]).
    pub two_pass: bool,
    /// In a sweep, the grid points nearest the peak (upper bound ≥ 0.9 ×
    /// peak, at most this many) that are also solved from a cold start.
    pub cold_peak_points: usize,
    /// In a sweep, also compute the lower bound (power iteration). A D-K
    /// D-step needs only the upper bound's scalings and turns it off; the
    /// sweep then reports a lower bound of 0 (trivially valid).
    pub lower_bound: bool,
}

impl Default for MuOptions {
    fn default() -> Self {
        MuOptions {
            warm_iters: vec![20, 80],
            cold_iters: 400,
            temperatures: vec![1.0, 1e-1, 1e-2, 1e-3],
            warm_temperatures: vec![1.0, 3e-2],
            upper_rel_tol: 1e-5,
            lbfgs_memory: 12,
            scalings: UpperScalings::Mixed,
            power_iters: 60,
            power_starts: 3,
            phase_points: 32,
            lower_undeflated: true,
            deflation_tol: 1e-11,
            segments: 2,
            two_pass: true,
            cold_peak_points: 4,
            lower_bound: true,
        }
    }
}

/// Both bounds of μ(M).
#[derive(Debug, Clone, PartialEq)]
pub struct MuBounds {
    /// Upper bound and certificate.
    pub upper: UpperBound,
    /// Lower bound and perturbation.
    pub lower: LowerBound,
}

/// Both bounds (cold start). Both are certificates, so `lower ≤ upper` up
/// to round-off; the tests check it rather than the code clamping it.
pub fn mu_bounds(m: &CMatrix, s: &BlockStructure, opts: &MuOptions) -> Result<MuBounds, MuError> {
    let upper = mu_upper(m, s, opts, None)?;
    let lower = mu_lower(m, s, opts)?;
    Ok(MuBounds { upper, lower })
}
