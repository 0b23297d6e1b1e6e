//! `lti`: numerics for linear time-invariant systems, shared by every smartbeam crate.
//!
//! Dense real matrices are `nalgebra::DMatrix<f64>` throughout. One file per
//! algorithm, each with a `//!` math note; its tests are a module of the crate's
//! one test target, `tests/integration.rs`.
//!
//! The state-space and exact-discretization core (`statespace`, `expm`, `discretize`,
//! `balance`, `matrix_io`, `shape`) is always built: it is what the FMU libraries link.
//! The design and analysis kernels need the `synthesis` feature (on by default), which
//! brings faer and rayon.
//!
//! Block matrices are built with nalgebra's `stack!`, which binds each block with
//! `let ref` (nalgebra-macros 0.3); clippy reports that as `toplevel_ref_arg` at the call
//! site, a false positive of the expansion (dimforge/nalgebra#1422). The functions that
//! use `stack!`, here and in `fmu-plant`, allow that one lint and point to this note.
#![forbid(unsafe_code)]

pub mod matrix_io;
pub mod modal_zoh;

pub mod balance;
#[cfg(feature = "synthesis")]
pub mod dense;
pub mod discretize;
pub mod expm;
#[cfg(feature = "synthesis")]
pub mod freqresp;
#[cfg(feature = "synthesis")]
pub mod hinfnorm;
#[cfg(feature = "synthesis")]
pub mod hinfsyn;
#[cfg(feature = "synthesis")]
pub mod lyapunov;
#[cfg(feature = "synthesis")]
pub mod minimax;
#[cfg(feature = "synthesis")]
pub mod mu;
#[cfg(feature = "synthesis")]
pub mod musyn;
#[cfg(feature = "synthesis")]
pub mod rank;
#[cfg(feature = "synthesis")]
pub mod reduction;
#[cfg(feature = "synthesis")]
pub mod residues;
#[cfg(feature = "synthesis")]
pub mod riccati;
#[cfg(feature = "synthesis")]
pub mod schur;
pub mod shape;
pub mod statespace;
