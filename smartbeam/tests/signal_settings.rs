//! The range checks the signal sections (`[wind]`, `[ground_motion]`) share, through
//! the `[wind]` section: positive entries, then non-negative ones, then the sample
//! time against the duration, the first out of range named.

use smartbeam::wind::{WindConfig, WindError};

/// The `[wind]` settings with `length_scale` (a positive entry), `mean_speed` (a
/// non-negative one), `sample_time` and `duration` as given.
fn wind(length_scale: f64, mean_speed: f64, sample_time: f64, duration: f64) -> WindConfig {
    WindConfig {
        length_scale,
        mean_speed,
        sample_time,
        duration,
        ..WindConfig::default()
    }
}

/// The key, value and reason of the setting `cfg` refuses.
fn refusal(cfg: &WindConfig) -> (&'static str, String, &'static str) {
    match cfg.validate().unwrap_err() {
        WindError::InvalidSetting { key, value, reason } => (key, value, reason),
        e => panic!("not a setting out of range: {e}"),
    }
}

#[test]
fn the_first_setting_out_of_range_is_named() {
    let ok = wind(1.0, 0.0, 0.5, 1.0).validate();
    assert!(ok.is_ok(), "{ok:?}");
    let e = refusal(&wind(f64::NAN, -1.0, 0.5, 1.0));
    assert_eq!(e.0, "length_scale");
    let e = refusal(&wind(1.0, -1.0, 0.5, 1.0));
    assert_eq!((e.0, e.2), ("mean_speed", "must be a non-negative number"));
    let e = refusal(&wind(1.0, 0.0, 0.6, 1.0));
    assert_eq!((e.0, e.1.as_str()), ("sample_time", "0.6"));
}
