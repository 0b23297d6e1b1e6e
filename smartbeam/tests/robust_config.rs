//! The `[uncertainty]` section: the printed defaults parse to the defaults, and bad
//! values are named.

use serde::Deserialize;
use smartbeam::robust::{Parameter, UncertaintyConfig, DEFAULT_TOML};

#[test]
fn default_toml_parses_to_default() {
    #[derive(Deserialize)]
    struct Wrap {
        uncertainty: UncertaintyConfig,
    }
    let w: Wrap = toml::from_str(DEFAULT_TOML).unwrap();
    assert_eq!(w.uncertainty, UncertaintyConfig::default());
    UncertaintyConfig::default().validate().unwrap();
}

#[test]
fn bad_values_are_named() {
    let mut c = UncertaintyConfig::default();
    c.parameters[1].relative = 1.5;
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("parameters[1].relative") && e.contains("1.5"),
        "{e}"
    );
    let mut c = UncertaintyConfig::default();
    c.parameters[2].parameter = Parameter::YoungsModulus;
    assert!(c.validate().unwrap_err().to_string().contains("twice"));
    let mut c = UncertaintyConfig::default();
    c.dk.patience = 0;
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("dk.patience") && e.contains('0'), "{e}");
}
