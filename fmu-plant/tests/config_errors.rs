//! Bad beam configurations give errors that name the key and the value.

use fmu_plant::config::{BeamConfig, ConfigError};
use fmu_plant::{Beam, ModelError};

fn err(text: &str) -> String {
    match BeamConfig::from_toml_str(text, "beam.toml") {
        Ok(c) => panic!("accepted: {c:?}"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message `{msg}` lacks `{p}`");
    }
}

#[test]
fn unknown_key_is_named() {
    assert_names(&err("lenght = 1.0\n"), &["lenght", "beam.toml"]);
    assert_names(&err("[host]\nyoung = 1.0\n"), &["young", "beam.toml"]);
    assert_names(&err("[damping]\nmodel = \"viscous\"\n"), &["viscous"]);
}

#[test]
fn wrong_type_is_named() {
    assert_names(&err("elements = \"four\"\n"), &["elements", "beam.toml"]);
    assert_names(&err("elements = 2.5\n"), &["elements"]);
}

#[test]
fn non_positive_values_are_named() {
    assert_names(
        &err("length = -1.0\npatches = []\n"),
        &["beam.length", "-1"],
    );
    assert_names(&err("thickness = 0.0\n"), &["beam.thickness", "0"]);
    assert_names(
        &err("[host]\nyoungs_modulus = -5.0\n"),
        &["beam.host.youngs_modulus", "-5"],
    );
    assert_names(&err("[piezo]\ndensity = 0\n"), &["beam.piezo.density"]);
    assert_names(
        &err("[damping]\nalpha = -1e-3\n"),
        &["beam.damping.alpha", "-0.001"],
    );
    assert_names(
        &err("[damping]\nmodel = \"modal\"\nzeta = [0.01, -0.2]\n"),
        &["beam.damping.zeta[1]", "-0.2"],
    );
}

#[test]
fn elements_zero_is_named() {
    assert_names(&err("elements = 0\n"), &["beam.elements", "0"]);
}

#[test]
fn bad_patches_are_named() {
    // Outside the beam.
    assert_names(
        &err("[[patches]]\nstart = 0.75\nend = 1.25\n"),
        &["beam.patches[0].end", "1.25"],
    );
    assert_names(
        &err("[[patches]]\nstart = -0.25\nend = 0.25\n"),
        &["beam.patches[0].start", "-0.25"],
    );
    // Overlapping.
    assert_names(
        &err("[[patches]]\nstart = 0.0\nend = 0.5\n[[patches]]\nstart = 0.25\nend = 0.75\n"),
        &["beam.patches[1]", "overlaps", "beam.patches[0]"],
    );
    // Not on an element boundary (ne = 4 → boundaries every 0.25 m).
    assert_names(
        &err("[[patches]]\nstart = 0.1\nend = 0.5\n"),
        &["beam.patches[0].start", "0.1", "element boundary"],
    );
    // Reversed.
    assert_names(
        &err("[[patches]]\nstart = 0.5\nend = 0.25\n"),
        &["beam.patches[0].end", "0.25"],
    );
}

#[test]
fn from_config_validates_too() {
    let c = BeamConfig {
        elements: 0,
        ..BeamConfig::default()
    };
    match Beam::from_config(&c) {
        Err(ModelError::Config(ConfigError::Invalid { key, .. })) => {
            assert_eq!(key, "beam.elements")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn refined_mesh_keeps_the_default_layout() {
    // ne = 20: each default quarter patch spans 5 elements.
    let c = BeamConfig::from_toml_str("elements = 20\n", "t").unwrap();
    let beam = Beam::from_config(&c).unwrap();
    assert_eq!(beam.patch_nodes(), &[(0, 5), (5, 10), (10, 15), (15, 20)]);
    // ne = 6 does not align with quarters: a clear error.
    assert_names(&err("elements = 6\n"), &["beam.patches[0].end", "0.25"]);
    // An empty list is a bare beam.
    let bare = BeamConfig::from_toml_str("patches = []\n", "t").unwrap();
    assert_eq!(Beam::from_config(&bare).unwrap().n_actuators(), 0);
}
