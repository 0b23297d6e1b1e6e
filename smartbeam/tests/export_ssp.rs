//! The SSP system structure: wiring, parameters and units in both variants, the
//! refusal of mismatched FMUs, and the archive written atomically.

use modeldescription::{
    Causality, CoSimulation, ModelDescription, RealType, ScalarVariable, Unit, VariableType,
};
use smartbeam::export::ssp::{system_structure, write_archive, Wiring, SSP_FILE};
use smartbeam::output::ScratchDir;

fn var(name: &str, c: Causality, unit: Option<&str>, start: Option<f64>) -> ScalarVariable {
    ScalarVariable {
        name: name.into(),
        value_reference: 0,
        description: None,
        causality: Some(c),
        variability: None,
        initial: None,
        can_handle_multiple_set_per_time_instant: None,
        var_type: VariableType::Real(RealType {
            unit: unit.map(str::to_string),
            start,
            ..Default::default()
        }),
    }
}

fn md(name: &str, vars: Vec<ScalarVariable>, units: Vec<Unit>) -> ModelDescription {
    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: name.into(),
        guid: "{0}".into(),
        co_simulation: Some(CoSimulation {
            model_identifier: name.into(),
            ..Default::default()
        }),
        unit_definitions: units,
        model_variables: vars,
        ..Default::default()
    }
}

fn pair(n_w: usize, n_y: usize) -> (ModelDescription, ModelDescription) {
    let mut pv = vec![
        var("E", Causality::Parameter, Some("Pa"), Some(1.5e11)),
        var("p_wind", Causality::Input, Some("Pa"), Some(0.0)),
        var("a_base", Causality::Input, Some("m/s2"), Some(0.0)),
        var("u[1]", Causality::Input, Some("V"), Some(0.0)),
        var("base_shear", Causality::Output, Some("N"), None),
    ];
    for i in 1..=n_w {
        pv.push(var(&format!("w[{i}]"), Causality::Output, Some("m"), None));
    }
    let mut cv = vec![
        var("u_max", Causality::Parameter, Some("V"), Some(500.0)),
        var("u[1]", Causality::Output, Some("V"), None),
    ];
    for i in 1..=n_y {
        cv.push(var(
            &format!("y[{i}]"),
            Causality::Input,
            Some("m"),
            Some(0.0),
        ));
    }
    let units = vec![
        Unit::kg_m_s_a_rad("Pa", 1, -1, -2, 0, 0),
        Unit::kg_m_s_a_rad("m/s2", 0, 1, -2, 0, 0),
        Unit::kg_m_s_a_rad("V", 1, 2, -3, -1, 0),
        Unit::kg_m_s_a_rad("N", 1, 1, -2, 0, 0),
        Unit::kg_m_s_a_rad("m", 0, 1, 0, 0, 0),
    ];
    (
        md("SmartBeamPlant", pv, units.clone()),
        md("SmartBeamController", cv, units),
    )
}

#[test]
fn wiring_parameters_and_units() {
    let (p, c) = pair(2, 2);
    let ssd = system_structure(&p, &c, 10.0, Wiring::SystemConnectors).unwrap();
    for needle in [
        r#"<ssd:Connection startElement="plant" startConnector="w[2]" endElement="controller" endConnector="y[2]"/>"#,
        r#"<ssd:Connection startElement="controller" startConnector="u[1]" endElement="plant" endConnector="u[1]"/>"#,
        r#"<ssd:Connection startConnector="p_wind" endElement="plant" endConnector="p_wind"/>"#,
        r#"<ssd:Connection startConnector="a_base" endElement="plant" endConnector="a_base"/>"#,
        r#"<ssd:Connection startElement="plant" startConnector="base_shear" endConnector="base_shear"/>"#,
        r#"<ssd:Connection startElement="controller" startConnector="u[1]" endConnector="u[1]"/>"#,
        r#"<ssv:Parameter name="E">"#,
        r#"<ssv:Real value="150000000000.0" unit="Pa"/>"#,
        r#"<ssv:Real value="500.0" unit="V"/>"#,
        r#"<ssd:Connector name="u_max" kind="parameter">"#,
        r#"<ssc:Unit name="m/s2">"#,
        r#"<ssc:BaseUnit kg="1" m="2" s="-3" A="-1"/>"#,
        r#"<ssd:DefaultExperiment startTime="0.0" stopTime="10.0"/>"#,
        r#"source="resources/SmartBeamController.fmu""#,
    ] {
        assert!(ssd.contains(needle), "missing {needle} in\n{ssd}");
    }
    // Every unit that is defined is used, and nothing undefined is referenced.
    assert_eq!(ssd.matches("<ssc:Unit ").count(), 5);
}

#[test]
fn component_wiring_names_both_elements_of_every_connection() {
    let (p, c) = pair(2, 2);
    let ssd = system_structure(&p, &c, 10.0, Wiring::Components).unwrap();
    let connections: Vec<&str> = ssd
        .split("<ssd:Connection ")
        .skip(1)
        .map(|s| &s[..s.find("/>").unwrap()])
        .collect();
    // w[1], w[2] -> y[1], y[2]; u[1] -> u[1].
    assert_eq!(connections.len(), 3, "{ssd}");
    for c in connections {
        assert!(
            c.contains("startElement=") && c.contains("endElement="),
            "{c}"
        );
    }
    // No system connectors; the plant's inputs stay component connectors.
    let system_head = &ssd[ssd.find("<ssd:System ").unwrap()..ssd.find("<ssd:Elements>").unwrap()];
    assert!(!system_head.contains("<ssd:Connectors>"), "{system_head}");
    assert!(ssd.contains(r#"<ssd:Connector name="p_wind" kind="input">"#));
    assert!(ssd.contains(r#"<ssd:Connector name="a_base" kind="input">"#));
}

#[test]
fn mismatched_fmus_are_refused() {
    let (p, c) = pair(2, 3);
    let e = system_structure(&p, &c, 1.0, Wiring::SystemConnectors)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("3 inputs y[i]") && e.contains("2 deflection outputs w[i]"),
        "{e}"
    );
    let (mut p, c) = pair(1, 1);
    p.model_variables.retain(|v| v.name != "a_base");
    let e = system_structure(&p, &c, 1.0, Wiring::SystemConnectors)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`a_base`"), "{e}");
    let (p, mut c) = pair(1, 1);
    c.model_variables
        .push(var("base_shear", Causality::Output, None, None));
    let e = system_structure(&p, &c, 1.0, Wiring::SystemConnectors)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`base_shear`") && e.contains("clash"), "{e}");
    let (mut p, mut c) = pair(1, 1);
    p.unit_definitions.retain(|u| u.name != "N");
    c.unit_definitions.retain(|u| u.name != "N");
    let e = system_structure(&p, &c, 1.0, Wiring::SystemConnectors)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unit `N`"), "{e}");
}

#[test]
fn archive_is_atomic() {
    let dir = ScratchDir::new("ssp-test").unwrap();
    let p = write_archive(dir.path(), &[("a.txt".into(), b"x".to_vec())]).unwrap();
    assert_eq!(p, dir.path().join(SSP_FILE));
    let names = smartbeam::output::entry_names(dir.path()).unwrap();
    assert_eq!(names, [SSP_FILE]);
    // A failure half-way (a duplicate entry) leaves neither target nor temporary
    // file, nor the output directory it had to create.
    let sub = dir.path().join("sub");
    let e = write_archive(&sub, &[("a".into(), vec![1]), ("a".into(), vec![2])]).unwrap_err();
    assert!(e.to_string().contains("SmartBeamSystem.ssp"), "{e}");
    assert!(!sub.exists());
}
