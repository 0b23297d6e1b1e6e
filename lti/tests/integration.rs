//! lti's tests: each module checks a kernel against an independent truth.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link, and the library itself is compiled
//! once, not a second time with unit tests inside it.

mod common;

mod balance;
mod discretize;
mod eigenvalues;
mod expm;
mod hinf_freqresp;
mod hinf_norm;
mod hinf_syn;
mod lyapunov;
mod matrix_io;
mod minimax;
mod modal_zoh;
mod mu;
mod musyn;
mod reduction;
mod residues;
mod riccati;
mod schur;
mod shape;
mod statespace;
