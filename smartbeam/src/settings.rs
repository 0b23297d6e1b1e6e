//! Range checks the signal sections of the config (`[wind]`, `[ground_motion]`)
//! share, so that both refuse the same values with the same reasons.

/// A setting outside its range: the key (within its section), the value and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct OutOfRange {
    /// The key in its config section.
    pub key: &'static str,
    /// Its value.
    pub value: f64,
    /// What is wrong.
    pub reason: &'static str,
}

/// Checks a sampled signal's settings in this order: every `positive` entry
/// finite and > 0, every `non_negative` entry finite and ≥ 0, and
/// `sample_time` at most half of `duration` (at least three samples).
pub(crate) fn check_signal_settings(
    positive: &[(&'static str, f64)],
    non_negative: &[(&'static str, f64)],
    sample_time: f64,
    duration: f64,
) -> Result<(), OutOfRange> {
    let bad = |key, value, reason| Err(OutOfRange { key, value, reason });
    for &(k, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return bad(k, v, "must be a positive number");
        }
    }
    for &(k, v) in non_negative {
        if !(v.is_finite() && v >= 0.0) {
            return bad(k, v, "must be a non-negative number");
        }
    }
    if sample_time * 2.0 > duration {
        return bad(
            "sample_time",
            sample_time,
            "must be at most half the duration",
        );
    }
    Ok(())
}
