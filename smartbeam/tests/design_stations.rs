//! Where the design measures, regulates and disturbs (`[control]` stations): every
//! form resolving to the same nodes, the refusals naming the key, and the settings
//! serialized back to their TOML form.

use serde::Deserialize;
use smartbeam::design::{ControlConfig, DesignModes, Disturbance, Stations};

fn control(text: &str) -> Result<ControlConfig, String> {
    #[derive(Deserialize)]
    struct Doc {
        control: ControlConfig,
    }
    toml::from_str::<Doc>(text)
        .map(|d| d.control)
        .map_err(|e| e.to_string())
}

#[test]
fn every_form_resolves_to_the_same_nodes() {
    // 1 m beam, 8 elements: the quarter points are nodes 2, 4, 6, 8.
    for text in [
        "[control]\nmeasured = [0.25, 0.5, 0.75, 1.0]",
        "[control]\nmeasured = { positions = [0.25, 0.5, 0.75, 1.0] }",
        "[control]\nmeasured = { fractions = [0.25, 0.5, 0.75, 1.0] }",
        "[control]\nmeasured = { nodes = [2, 4, 6, 8] }",
    ] {
        let c = control(text).unwrap();
        assert_eq!(
            c.measured.nodes("measured", 1.0, 8).unwrap(),
            [2, 4, 6, 8],
            "{text}"
        );
    }
    let c = control("[control]\nregulated = \"all\"").unwrap();
    assert_eq!(c.regulated.nodes("regulated", 1.0, 3).unwrap(), [1, 2, 3]);
    // The default is the quarter points on any mesh, and on a 2.4 m beam.
    let d = ControlConfig::default();
    assert_eq!(d.measured.nodes("measured", 2.4, 4).unwrap(), [1, 2, 3, 4]);
    assert_eq!(
        d.measured.nodes("measured", 2.4, 20).unwrap(),
        [5, 10, 15, 20]
    );
}

#[test]
fn a_position_between_nodes_names_the_nearest_nodes() {
    let s = Stations::Positions(vec![0.3]);
    let e = s.nodes("measured", 1.0, 4).unwrap_err().to_string();
    assert!(
        e.contains("control.measured")
            && e.contains("0.3 m")
            && e.contains("node 1 (0.25 m)")
            && e.contains("node 2 (0.5 m)"),
        "{e}"
    );
    let e = Stations::Positions(vec![1.5])
        .nodes("regulated", 1.0, 4)
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside the beam"), "{e}");
    let e = Stations::Nodes(vec![2, 2])
        .nodes("measured", 1.0, 4)
        .unwrap_err();
    assert!(e.to_string().contains("node 2 listed twice"), "{e}");
    let e = Stations::Nodes(vec![5])
        .nodes("measured", 1.0, 4)
        .unwrap_err();
    assert!(e.to_string().contains("node 5 out of range 1..=4"), "{e}");
}

#[test]
fn ambiguous_or_malformed_settings_are_refused_with_the_key() {
    for (text, want) in [
        (
            "[control]\nmeasured = [5, 10]",
            "could be node numbers or metres",
        ),
        ("[control]\nmeasured = []", "empty list"),
        (
            "[control]\nregulated = { fractions = [0.0] }",
            "not in (0, 1]",
        ),
        (
            "[control]\nregulated = { elements = [1] }",
            "unknown key `elements`",
        ),
        ("[control]\nmeasured = { nodes = [1.5] }", "integers >= 1"),
        (
            "[control]\ndisturbance = \"gusts\"",
            "\"gusts\" is not one of",
        ),
        ("[control]\ndisturbance = \"all\"", "\"all\" is not one of"),
        (
            "[control]\ndisturbance = { dofs = [] }",
            "empty list of DOFs",
        ),
        ("[control]\ndesign_modes = 0", "control.design_modes"),
        ("[control]\ndesign_modes = \"most\"", "control.design_modes"),
    ] {
        let e = control(text).unwrap_err();
        assert!(e.contains(want), "{text}: {e}");
        let key = text.split('\n').nth(1).unwrap().split(' ').next().unwrap();
        assert!(e.contains(&format!("control.{key}")), "{text}: {e}");
    }
}

#[test]
fn settings_serialize_back_to_their_toml_form() {
    let text = "[control]\ndesign_modes = \"all\"\ndisturbance = { dofs = [7, 8] }\n\
                measured = [0.5, 1.0]\nregulated = { nodes = [4] }";
    let c = control(text).unwrap();
    assert_eq!(c.design_modes, DesignModes::All);
    assert_eq!(c.disturbance, Disturbance::Dofs(vec![7, 8]));
    let v = serde_json::to_value(&c).unwrap();
    assert_eq!(v["design_modes"], serde_json::json!("all"));
    assert_eq!(v["disturbance"], serde_json::json!({"dofs": [7, 8]}));
    assert_eq!(v["measured"], serde_json::json!([0.5, 1.0]));
    assert_eq!(v["regulated"], serde_json::json!({"nodes": [4]}));
    let back: ControlConfig = serde_json::from_value(v).unwrap();
    assert_eq!(back, c);
    assert_eq!(DesignModes::First(8).kept(16), 8);
    assert_eq!(DesignModes::First(8).kept(4), 4);
}
