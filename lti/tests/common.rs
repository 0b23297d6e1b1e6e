//! Test data shared by several modules: reproducible random matrices and a
//! row-major matrix literal.

use lti::mu::CMatrix;
use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The `r`×`c` matrix with rows `v` (row-major).
pub fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(r, c, v)
}

/// An `r`×`c` matrix with entries uniform in [−1, 1).
pub fn random_matrix(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0))
}

/// xorshift64 in [−0.5, 0.5).
pub fn rng(seed: &mut u64) -> f64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// An r×c complex matrix with entries from [`rng`].
pub fn randc(seed: &mut u64, r: usize, c: usize) -> CMatrix {
    CMatrix::from_fn(r, c, |_, _| Complex64::new(rng(seed), rng(seed)))
}
