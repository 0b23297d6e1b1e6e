//! `lti`: numerics for linear time-invariant systems, shared by every smartbeam crate.
//!
//! Dense real matrices are `nalgebra::DMatrix<f64>` throughout. One file per
//! algorithm, each with a `//!` math note and its own tests.
//!
//! Block matrices are built with nalgebra's `stack!`, which binds each block with
//! `let ref` (nalgebra-macros 0.3); clippy reports that as `toplevel_ref_arg` at the call
//! site, a false positive of the expansion (dimforge/nalgebra#1422). The functions that
//! use `stack!`, here and in `fmu-plant`, allow that one lint and point to this note.
#![forbid(unsafe_code)]

pub mod matrix_io;

pub mod balance;
pub mod dense;
pub mod discretize;
pub mod expm;
pub mod freqresp;
pub mod hinfnorm;
pub mod hinfsyn;
pub mod lyapunov;
pub mod minimax;
pub mod mu;
pub mod musyn;
pub mod reduction;
pub mod riccati;
pub mod schur;
pub mod shape;
pub mod statespace;
