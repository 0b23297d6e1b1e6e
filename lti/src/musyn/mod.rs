//! μ-synthesis by D-K iteration on a generic uncertain LFT.
//!
//! The plant is an [`UncertainLft`] `P_Δ` with inputs `[w_Δ; w; u]` and outputs
//! `[z_Δ; z; y]`: the uncertainty channels `w_Δ = Δ z_Δ` of a block structure
//! (repeated real scalars and full complex blocks), the performance channels
//! `w → z` and the control loop `u`, `y`. Closing it with a controller,
//! `N = F_l(P_Δ, K)`, robust performance holds when `μ(N) < 1` over frequency
//! for the structure of the uncertainty blocks plus one full performance block.
//!
//! ```text
//! minimise over K:  sup_ω μ_Δ(F_l(P_Δ, K)(jω))
//!   ≤ sup_ω inf_{D,G} (upper bound of crate::mu)   (D-step: scalings per frequency)
//!   ≤ ‖D F_l(P_Δ, K) D⁻¹‖∞ with fitted D(s)       (K-step: crate::hinfsyn on P_D)
//! ```
//!
//! * [`dk`] alternates the two steps from a starting controller and keeps the best
//!   controller seen; progress goes to a [`DkObserver`], cancellation is an
//!   `AtomicBool`.
//! * [`rational_fit`] fits each D-scaling magnitude by a stable, minimum-phase
//!   rational `d(s)`; [`d_refinement`] refines those fits against the scaled loop.
//! * [`g_scaling`] realises the G-scalings of the mixed-μ D,G step (polynomial
//!   algebra, a spectral factor); [`g_refinement`] refines matrix G fits against the
//!   bound they certify. Both refinements minimise a peak over the grid with
//!   [`crate::minimax`].
//!
//! Nothing here knows where `P_Δ` came from: the beam's uncertainty model builds one,
//! a test builds a random one.

pub mod d_refinement;
pub mod dk;
pub mod g_refinement;
pub mod g_scaling;
pub mod rational_fit;

pub use dk::{dk_iteration, DStep, DkIteration, DkOptions, DkResult, DkRun, DkSeconds};

use crate::mu::{Block, BlockStructure, MuError};
use crate::statespace::{StateSpace, StateSpaceError};

/// A generalized plant with its uncertainty pulled out, `P_Δ`.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertainLft {
    /// Inputs `[w_Δ; w; u]`, outputs `[z_Δ; z; y]`.
    pub system: StateSpace,
    /// The uncertainty blocks, in the order of `w_Δ` / `z_Δ`.
    pub blocks: Vec<Block>,
    /// The nominal plant `[w; u] → [z; y]` (Δ = 0): what nominal performance is
    /// measured on.
    pub nominal: StateSpace,
    /// Performance inputs w.
    pub nw: usize,
    /// Regulated outputs z of the performance block.
    pub nz: usize,
    /// Controls u.
    pub nu: usize,
    /// Measurements y.
    pub ny: usize,
}

impl UncertainLft {
    /// Total size of the uncertainty outputs z_Δ.
    pub fn uncertainty_outputs(&self) -> usize {
        self.blocks.iter().map(|b| b.z_dim()).sum()
    }

    /// Total size of the uncertainty inputs w_Δ.
    pub fn uncertainty_inputs(&self) -> usize {
        self.blocks.iter().map(|b| b.w_dim()).sum()
    }

    /// The robust-stability structure (uncertainty blocks only).
    pub fn rs_structure(&self) -> Result<BlockStructure, MuError> {
        BlockStructure::new(self.blocks.clone())
    }

    /// The robust-performance structure (uncertainty + full performance block `w ← z`).
    pub fn rp_structure(&self) -> Result<BlockStructure, MuError> {
        let mut v = self.blocks.clone();
        v.push(Block::Full {
            z_dim: self.nz,
            w_dim: self.nw,
        });
        BlockStructure::new(v)
    }

    /// `N = F_l(P_Δ, K)`.
    pub fn closed_loop(&self, k: &StateSpace) -> Result<StateSpace, MusynError> {
        if k.ninputs() != self.ny || k.noutputs() != self.nu {
            return Err(MusynError::ControllerShape {
                found_in: k.ninputs(),
                found_out: k.noutputs(),
                ny: self.ny,
                nu: self.nu,
            });
        }
        Ok(self.system.lft(k, self.nu, self.ny)?)
    }

    /// Whether the nominal loop `F_l(P, K)` is stable, and its H∞ norm (∞ when
    /// unstable, NaN when the norm computation fails).
    pub fn nominal_norm(&self, k: &StateSpace) -> Result<(bool, f64), MusynError> {
        let cl = self.nominal.lft(k, self.nu, self.ny)?;
        let stable = cl.is_stable();
        let norm = if stable {
            crate::hinfnorm::hinfnorm(&cl)
                .map(|h| h.value)
                .unwrap_or(f64::NAN)
        } else {
            f64::INFINITY
        };
        Ok((stable, norm))
    }
}

/// Receives the D-K iteration's progress.
pub trait DkObserver: Sync {
    /// A D-K iteration finished.
    fn dk_iteration(&self, _it: &DkIteration) {}
}

/// Errors of the D-K iteration.
#[derive(Debug, thiserror::Error)]
pub enum MusynError {
    /// μ computation failed.
    #[error("mu: {0}")]
    Mu(#[source] MuError),
    /// Interconnection failed.
    #[error("interconnection: {0}")]
    StateSpace(#[from] StateSpaceError),
    /// H∞ synthesis failed inside D-K.
    #[error("D-K iteration {iteration}: H-infinity synthesis: {source}")]
    Synthesis {
        /// Iteration number.
        iteration: usize,
        /// The synthesis error.
        source: crate::hinfsyn::HinfError,
    },
    /// A D,G-K step's G-scaling could not be realized.
    #[error("G-scaling: {0}")]
    GScaling(#[from] g_scaling::GScalingError),
    /// The controller does not fit the plant.
    #[error("controller has {found_in} inputs / {found_out} outputs, the plant needs {ny} / {nu}")]
    ControllerShape {
        /// Controller inputs.
        found_in: usize,
        /// Controller outputs.
        found_out: usize,
        /// Plant measurements.
        ny: usize,
        /// Plant controls.
        nu: usize,
    },
    /// Stopped by the caller's cancellation flag.
    #[error("interrupted")]
    Cancelled,
}

impl From<MuError> for MusynError {
    fn from(e: MuError) -> Self {
        match e {
            MuError::Cancelled => MusynError::Cancelled,
            e => MusynError::Mu(e),
        }
    }
}
