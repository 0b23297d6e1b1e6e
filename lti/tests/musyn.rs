//! μ-synthesis: the rational and G fits, their refinements, and the D-K
//! iteration.

mod d_refinement;
mod dk;
mod g_refinement;
mod g_scaling;
mod rational_fit;
