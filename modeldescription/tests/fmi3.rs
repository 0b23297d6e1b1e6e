//! The FMI 3.0 schema: conversion of a 2.0 description into 3.0 arrays, the writer and
//! reader as inverses, the 3.0 rules one by one, and fmpy's FMI 3.0 schema and checks
//! (the project venv's) as the independent judge.

use modeldescription::fmi3::*;
use modeldescription::*;

/// A 2.0 description shaped like the plant: fixed parameters, input and output arrays,
/// states with derivatives, feedthrough on one output.
fn fmi2_model() -> ModelDescription {
    let mut b = ModelDescriptionBuilder::new("Toy", "Toy");
    b.co_simulation_mut()
        .can_handle_variable_communication_step_size = Some(true);
    b.model_exchange_mut().completed_integrator_step_not_needed = Some(true);
    b.unit(Unit::kg_m_s_a_rad("m", 0, 1, 0, 0, 0));
    b.unit(Unit::kg_m_s_a_rad("V", 1, 2, -3, -1, 0));
    b.unit(Unit::kg_m_s_a_rad("m/s", 0, 1, -1, 0, 0));
    b.default_experiment(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(1.0),
        tolerance: None,
        step_size: Some(1e-3),
    });
    b.add_variable(
        ScalarVariable::real("k", 0)
            .fixed_parameter()
            .start(2.0)
            .min(0.0),
    );
    let u = b.add_array(
        "u",
        3,
        1,
        ScalarVariable::real("", 0).input().start(0.0).unit("V"),
    );
    let y = b.add_array("y", 2, 4, ScalarVariable::real("", 0).output().unit("m"));
    let x: Vec<usize> = (0..2)
        .map(|k| {
            b.add_variable(
                ScalarVariable::real(format!("x[{}]", k + 1), 6 + k as u32)
                    .initial(Initial::Exact)
                    .start(0.5 * k as f64)
                    .unit("m"),
            )
        })
        .collect();
    for (k, &xk) in x.iter().enumerate() {
        let d = b.add_variable(
            ScalarVariable::real(format!("der(x[{}])", k + 1), 8 + k as u32)
                .unit("m/s")
                .derivative_of(xk),
        );
        b.dependencies(StructureList::Derivatives, d, vec![u[0], xk], None);
    }
    b.dependencies(StructureList::Outputs, y[0], vec![x[0]], None);
    b.dependencies(StructureList::Outputs, y[1], vec![u[2], x[1]], None);
    b.build().unwrap()
}

#[test]
fn conversion_makes_arrays_and_maps_their_elements() {
    let md2 = fmi2_model();
    let c = from_fmi2(&md2).unwrap();
    let md = &c.md;
    let names: Vec<&str> = md.model_variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["time", "k", "u", "y", "x", "der(x)"]);
    let u = md.variable("u").unwrap();
    assert_eq!(u.dimensions, vec![Dimension::fixed(3)]);
    assert_eq!(u.start, Some(Start::Numbers(vec![0.0])));
    assert_eq!(u.unit.as_deref(), Some("V"));
    let x = md.variable("x").unwrap();
    assert_eq!(x.start, Some(Start::Numbers(vec![0.0, 0.5])));
    let dx = md.variable("der(x)").unwrap();
    assert_eq!(dx.derivative, Some(x.value_reference));
    assert_eq!(
        c.elements,
        vec![
            (0, vec![]),
            (1, vec![0]),
            (2, vec![1, 2, 3]),
            (3, vec![4, 5]),
            (4, vec![6, 7]),
            (5, vec![8, 9]),
        ]
    );
    // Array dependencies are the union of their elements'.
    let ms = &md.model_structure;
    assert_eq!(ms.outputs.len(), 1);
    assert_eq!(ms.outputs[0].dependencies, Some(vec![2, 4]));
    assert_eq!(
        ms.continuous_state_derivatives[0].dependencies,
        Some(vec![2, 4])
    );
    assert!(md.model_exchange.is_some() && md.co_simulation.is_some());
    assert_eq!(
        md.model_exchange
            .as_ref()
            .unwrap()
            .needs_completed_integrator_step,
        Some(false)
    );
    let xml = md.to_xml_string();
    assert!(xml.contains(r#"fmiVersion="3.0""#));
    assert!(xml.contains(r#"<Dimension start="3"/>"#), "{xml}");
    assert!(xml.contains(r#"<ContinuousStateDerivative valueReference="5""#));
    md.validate().unwrap();
}

/// An array whose elements have different units (forces and moments) has no unit and
/// lists the units by element in its description; a shared unit stays the unit.
#[test]
fn mixed_element_units_are_listed_in_the_description() {
    let mut b = ModelDescriptionBuilder::new("Toy", "Toy");
    b.unit(Unit::kg_m_s_a_rad("N", 1, 1, -2, 0, 0));
    b.unit(Unit::kg_m_s_a_rad("N.m", 1, 2, -2, 0, 0));
    for (k, (unit, what)) in [("N", "force"), ("N.m", "moment"), ("N", "force")]
        .into_iter()
        .enumerate()
    {
        b.add_variable(
            ScalarVariable::real(format!("d[{}]", k + 1), k as u32)
                .input()
                .start(0.0)
                .unit(unit)
                .description(format!("nodal {what}")),
        );
    }
    let md = from_fmi2(&b.build().unwrap()).unwrap().md;
    let d = md.variable("d").unwrap();
    assert_eq!(d.unit, None);
    assert_eq!(
        d.description.as_deref(),
        Some("nodal force; nodal moment (element units: N for 1, 3; N.m for 2)")
    );
    md.validate().unwrap();
    let u = from_fmi2(&fmi2_model()).unwrap().md;
    let u = u.variable("u").unwrap();
    assert_eq!(u.unit.as_deref(), Some("V"));
    assert!(!u
        .description
        .as_deref()
        .unwrap_or("")
        .contains("element units"));
}

#[test]
fn write_then_read_is_the_identity() {
    let md = from_fmi2(&fmi2_model()).unwrap().md;
    let xml = md.to_xml_string();
    let back = ModelDescription3::from_xml_str(&xml).unwrap();
    assert_eq!(back, md);
    assert_eq!(back.to_xml_string(), xml);
    assert_eq!(back.compute_instantiation_token(), md.instantiation_token);
    // The token follows the content.
    let mut changed = md.clone();
    changed.model_variables[1].start = Some(Start::Numbers(vec![3.0]));
    assert_ne!(
        changed.compute_instantiation_token(),
        md.instantiation_token
    );
}

/// Each rule of the module doc, broken once on a valid description.
#[test]
fn each_rule_is_enforced() {
    let ok = from_fmi2(&fmi2_model()).unwrap().md;
    ok.validate().unwrap();
    type Break = Box<dyn Fn(&mut ModelDescription3)>;
    let breaks: Vec<(&str, Break)> = vec![
        ("3.x", Box::new(|m| m.fmi_version = "2.0".into())),
        (
            "twice",
            Box::new(|m| m.model_variables[2].value_reference = 1),
        ),
        (
            "unique",
            Box::new(|m| m.model_variables[2].name = "k".into()),
        ),
        (
            "independent",
            Box::new(|m| {
                m.model_variables.remove(0);
            }),
        ),
        (
            "start value is required",
            Box::new(|m| m.model_variables[2].start = None),
        ),
        (
            "start value is not allowed",
            Box::new(|m| m.model_variables[3].start = Some(Start::Numbers(vec![0.0]))),
        ),
        (
            "start values for 3",
            Box::new(|m| m.model_variables[2].start = Some(Start::Numbers(vec![0.0, 1.0]))),
        ),
        (
            "exactly one of",
            Box::new(|m| {
                m.model_variables[2].dimensions = vec![Dimension {
                    start: None,
                    value_reference: None,
                }]
            }),
        ),
        (
            "integer structural",
            Box::new(|m| {
                m.model_variables[2].dimensions = vec![Dimension {
                    start: None,
                    value_reference: Some(1),
                }]
            }),
        ),
        (
            "not defined",
            Box::new(|m| m.model_variables[2].unit = Some("furlong".into())),
        ),
        (
            "cannot be continuous",
            Box::new(|m| {
                m.model_variables[1].ty = Type3::Int32;
                m.model_variables[1].variability = Some(Variability::Continuous);
                m.model_variables[1].causality = Some(Causality::Local);
                m.model_variables[1].initial = None;
                m.model_variables[1].start = None;
                m.model_variables[1].min = None;
            }),
        ),
        (
            "own derivative",
            Box::new(|m| m.model_variables[5].derivative = Some(5)),
        ),
        (
            "other dimensions",
            Box::new(|m| m.model_variables[5].dimensions = vec![Dimension::fixed(3)]),
        ),
        (
            "Output",
            Box::new(|m| {
                m.model_structure.outputs.clear();
            }),
        ),
        (
            "ContinuousStateDerivative",
            Box::new(|m| {
                m.model_structure.continuous_state_derivatives.clear();
            }),
        ),
        (
            "not a value reference",
            Box::new(|m| m.model_structure.outputs[0].dependencies = Some(vec![99])),
        ),
        (
            "startTime",
            Box::new(|m| m.default_experiment.as_mut().unwrap().stop_time = Some(-1.0)),
        ),
        (
            "neither",
            Box::new(|m| {
                m.model_exchange = None;
                m.co_simulation = None;
            }),
        ),
    ];
    for (needle, f) in breaks {
        let mut m = ok.clone();
        f(&mut m);
        let e = m.validate().expect_err(needle).to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
    // A dimension given by an integer structural parameter is fine.
    let mut m = ok.clone();
    let mut n = Variable3::new(Type3::UInt64, "n_u", 50);
    n.structural_parameter = true;
    n.variability = Some(Variability::Fixed);
    n.start = Some(Start::Numbers(vec![3.0]));
    m.model_variables.push(n);
    m.model_variables[2].dimensions = vec![Dimension {
        start: None,
        value_reference: Some(50),
    }];
    m.validate().unwrap();
    let back = ModelDescription3::from_xml_str(&m.to_xml_string()).unwrap();
    assert_eq!(back, m);
}

/// fmpy reads the converted description with its FMI 3.0 schema and semantic checks.
#[test]
fn fmpy_accepts_the_converted_description() {
    let python = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: source scripts/env.sh",
        python.display()
    );
    let dir = std::env::temp_dir().join(format!("sb-md3-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("modelDescription.xml");
    std::fs::write(&path, from_fmi2(&fmi2_model()).unwrap().md.to_xml_string()).unwrap();
    let out = std::process::Command::new(python)
        .arg("-c")
        .arg(
            "import sys\nfrom fmpy.model_description import read_model_description\n\
             md = read_model_description(sys.argv[1], validate=True)\n\
             assert md.fmiVersion == '3.0'\n\
             u = [v for v in md.modelVariables if v.name == 'u'][0]\n\
             assert len(u.dimensions) == 1 and int(u.dimensions[0].start) == 3, u.dimensions\n\
             print('ok')",
        )
        .arg(&path)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "fmpy refused:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The 2.0 scalar view of a converted description gives back the 2.0 variables it was
/// made from (the independent truth): each scalar names the 2.0 element it holds (an
/// array `x` of n as `x[1]..x[n]`, so `der(x[k])` reads `der(x)[k]`), with its base type,
/// causality, variability, unit and start.
#[test]
fn the_scalar_view_gives_back_the_fmi2_variables() {
    let md2 = fmi2_model();
    let conv = from_fmi2(&md2).unwrap();
    let md3 = ModelDescription3::from_xml_bytes(&conv.md.to_xml_bytes()).unwrap();
    assert_eq!(fmi_version(&conv.md.to_xml_bytes()).unwrap(), "3.0");
    assert_eq!(fmi_version(&md2.to_xml_bytes()).unwrap(), "2.0");
    let view = md3.scalar_view().unwrap();
    assert_eq!(view.md.guid, md3.instantiation_token);
    assert_eq!(view.md.model_variables.len(), md2.model_variables.len());
    assert_eq!(view.elements.len(), md2.model_variables.len());
    let scalars: std::collections::HashMap<u32, &Vec<u32>> =
        conv.elements.iter().map(|(vr, s)| (*vr, s)).collect();
    for (k, v) in view.md.model_variables.iter().enumerate() {
        assert_eq!(v.value_reference, k as u32);
        let (vr3, e) = view.elements[k];
        let vr2 = scalars[&vr3][e];
        let w = md2
            .model_variables
            .iter()
            .find(|w| w.value_reference == vr2 && w.var_type.base_type() == v.var_type.base_type())
            .unwrap();
        let want = match w.name.strip_prefix("der(") {
            Some(rest) => format!("der({})[{}]", &rest[..1], e + 1),
            None => w.name.clone(),
        };
        assert_eq!(v.name, want);
        assert_eq!(
            v.effective_causality(),
            w.effective_causality(),
            "{}",
            v.name
        );
        assert_eq!(
            v.effective_variability(),
            w.effective_variability(),
            "{}",
            v.name
        );
        assert_eq!(v.as_real().map(|r| r.start), w.as_real().map(|r| r.start));
        assert_eq!(
            v.as_real().and_then(|r| r.unit.clone()),
            w.as_real().and_then(|r| r.unit.clone())
        );
    }
    assert_eq!(
        view.md.co_simulation.as_ref().unwrap().model_identifier,
        md2.co_simulation.as_ref().unwrap().model_identifier
    );
    // The 2.0 names find the arrays as they find the 2.0 FMU's.
    let u: Vec<&str> = view
        .md
        .indexed_variables("u", Causality::Input)
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(u, array_names("u", 3));
    // An array of two dimensions has no 2.0 names.
    let mut two = md3.clone();
    let v = two
        .model_variables
        .iter_mut()
        .find(|v| v.name == "u")
        .unwrap();
    v.dimensions = vec![Dimension::fixed(3), Dimension::fixed(1)];
    let e = two.scalar_view().unwrap_err();
    assert_eq!(e.subject, "u");
}
