//! The size limits: a refusal names key, value and limit; memory beyond what is
//! available is refused.

use smartbeam::limits::{available_memory, check, check_memory, MAX_RECORD_SAMPLES};

#[test]
fn limit_names_key_value_and_limit() {
    let e = check(
        "wind.duration",
        1e12,
        2e12,
        "samples",
        MAX_RECORD_SAMPLES,
        8.0,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("wind.duration = 1000000000000")
            && e.contains("2000000000000 samples")
            && e.contains("100000000"),
        "{e}"
    );
    assert!(check("k", "nan", f64::NAN, "x", 1.0, 1.0).is_err());
    assert!(check("k", 1, 10.0, "x", 100.0, 1.0).is_ok());
}

#[test]
fn memory_over_what_is_available_is_refused() {
    let e = check_memory("beam.elements", 5000, 3e9, "the beam model", Some(1e9))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("beam.elements = 5000") && e.contains("3000 MB") && e.contains("1000 MB"),
        "{e}"
    );
    assert!(check_memory("k", 1, 1e9, "x", Some(2e9)).is_ok());
    assert!(check_memory("k", 1, 1e30, "x", None).is_ok());
    // This machine reports something sane.
    let m = available_memory().expect("/proc/meminfo on Linux");
    assert!(m > 1e6 && m < 1e15, "{m}");
}
