//! lti's integration tests: each module checks a kernel against an independent truth.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link.

mod hinf_freqresp;
mod hinf_norm;
mod hinf_syn;
mod mu;
mod reduction;
