//! The whole config: the printed defaults, the hash of its content, and errors naming
//! file, key and value.

use smartbeam::config::Config;

/// The commented defaults printed by `smartbeam config` must parse back to
/// exactly `Config::default()`: the documentation cannot drift from the code.
#[test]
fn printed_defaults_are_the_defaults() {
    let parsed = Config::from_toml_str(&Config::default_toml(), "default").unwrap();
    assert_eq!(parsed, Config::default());
}

#[test]
fn config_hash_follows_the_content_not_the_text() {
    let a = Config::from_toml_str("[wind]\nseed = 7\n# note\n[beam]\nlength = 1.0\n", "a").unwrap();
    let b = Config::from_toml_str("[beam]\nlength = 1.0\n[wind]\nseed = 7\n", "b").unwrap();
    let c = Config::from_toml_str("[wind]\nseed = 8\n", "c").unwrap();
    assert_eq!(a.config_hash(), b.config_hash());
    assert_ne!(a.config_hash(), c.config_hash());
    assert_eq!(a.config_hash().len(), 64);
}

#[test]
fn unknown_top_level_key_is_named() {
    let e = Config::from_toml_str("[bream]\nx = 1\n", "f.toml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("bream") && msg.contains("f.toml"), "{msg}");
}

#[test]
fn invalid_beam_value_names_file_key_and_value() {
    let e = Config::from_toml_str("[beam]\nlength = -2.0\n", "g.toml").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("g.toml") && msg.contains("beam.length") && msg.contains("-2"),
        "{msg}"
    );
}
