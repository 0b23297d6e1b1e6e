//! Writer, reader and GUID: schema order, escaping, float round trip, a hand-written FMI 2.0
//! file, malformed input.

use modeldescription::*;

type Mutation = fn(&mut ModelDescription);
type ReadCheck = fn(&ReadError) -> bool;

use crate::roundtrip;

/// A hand-written FMI 2.0 Co-Simulation description of a falling ball with a bounce
/// coefficient (our own text, in the style of the Reference-FMUs' BouncingBall), using
/// attributes the writer never emits (defaults spelled out, `1`/`0` booleans, `E` exponent,
/// comments, a VendorAnnotations block, a ModelExchange element with SourceFiles).
const BALL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- a ball dropped from h0, bouncing with coefficient e -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Ball"
  guid="{00000000-0000-0000-0000-000000000001}"
  description="ball &amp; floor"
  generationDateAndTime="2026-12-14T00:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="Ball" canGetAndSetFMUstate="true">
    <SourceFiles><File name="ball.c"/></SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="Ball" canHandleVariableCommunicationStepSize="1"
     canInterpolateInputs="0" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Height"><Real quantity="Length" unit="m"/></SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="bounces"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="1E-2"/>
  <VendorAnnotations><Tool name="someTool"><anything goes="here"/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="h" valueReference="1" causality="output" variability="continuous" initial="exact"
       description="height above the floor">
      <Real declaredType="Height" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous">
      <Real unit="m/s" derivative="2"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="3" causality="output" variability="continuous" initial="exact">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="4" causality="local" variability="continuous">
      <Real unit="m/s2" derivative="4"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="5" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="-9.81"/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="6" causality="parameter" variability="tunable">
      <Real start="0.7" min="0.5" max="1"/>
      <Annotations><Tool name="x"/></Annotations>
    </ScalarVariable>
    <ScalarVariable name="bounces" valueReference="0" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="8"/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="4" dependenciesKind="constant"/>
      <Unknown index="5" dependencies=""/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="4"/>
      <Unknown index="5" dependencies="6"/>
      <Unknown index="8" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

#[test]
fn hand_written_example_reads_with_the_right_values() {
    let md = ModelDescription::from_xml_str(BALL).unwrap();
    md.validate().unwrap();
    assert_eq!(md.model_name, "Ball");
    assert_eq!(md.description.as_deref(), Some("ball & floor"));
    assert_eq!(md.number_of_event_indicators, Some(1));
    assert_eq!(
        md.model_exchange
            .as_ref()
            .unwrap()
            .capabilities
            .can_get_and_set_fmu_state,
        Some(true)
    );
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_interpolate_inputs, Some(false));
    assert_eq!(md.unit_definitions[2].base_unit.as_ref().unwrap().s, -2);
    assert_eq!(md.type_definitions[0].unit.as_deref(), Some("m"));
    assert_eq!(
        md.default_experiment.as_ref().unwrap().step_size,
        Some(0.01)
    );
    assert_eq!(md.model_variables.len(), 8);
    let e = md.variable("e").unwrap();
    assert_eq!(e.as_real().unwrap().start, Some(0.7));
    assert_eq!(e.as_real().unwrap().max, Some(1.0));
    assert_eq!(md.value_reference("bounces"), Some(0));
    assert_eq!(
        md.variable("der(v)").unwrap().as_real().unwrap().derivative,
        Some(4)
    );
    let d = &md.model_structure.derivatives[0];
    assert_eq!(d.dependencies, Some(vec![4]));
    assert_eq!(d.dependencies_kind, Some(vec![DependencyKind::Constant]));
    assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![]));
    assert_eq!(md.model_structure.outputs[2].dependencies, None);
    // The hand-written guid is not content-derived.
    assert!(matches!(md.check_guid(), Err(MdError::GuidMismatch { .. })));
    // Our own writing of it reads back identically.
    let again = ModelDescription::from_xml_str(&md.to_xml_string()).unwrap();
    assert_eq!(again, md);
}

#[test]
fn children_are_written_in_schema_order() {
    let xml = roundtrip::sample().to_xml_string();
    let order = [
        "<fmiModelDescription",
        "<CoSimulation",
        "<UnitDefinitions>",
        "<TypeDefinitions>",
        "<LogCategories>",
        "<DefaultExperiment",
        "<ModelVariables>",
        "<ModelStructure>",
        "<Outputs>",
        "<Derivatives>",
        "<InitialUnknowns>",
        "</fmiModelDescription>",
    ];
    let pos: Vec<usize> = order
        .iter()
        .map(|t| xml.find(t).unwrap_or_else(|| panic!("{t} missing")))
        .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{pos:?}\n{xml}");
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    // The reader insists on the order too.
    let swapped = BALL.replace(
        "<LogCategories>\n    <Category name=\"logEvents\" description=\"bounces\"/>\n  </LogCategories>\n",
        "",
    );
    let swapped = swapped.replace(
        "<ModelVariables>",
        "<LogCategories><Category name=\"x\"/></LogCategories>\n<ModelVariables>",
    );
    // LogCategories after VendorAnnotations is out of order.
    let e = ModelDescription::from_xml_str(&swapped).unwrap_err();
    assert!(
        matches!(&e, ReadError::UnexpectedElement { element, parent, .. }
            if element == "LogCategories" && parent.contains("VendorAnnotations")),
        "{e}"
    );
    let wrong = BALL
        .replace(
            "<DefaultExperiment startTime=\"0\" stopTime=\"3\" stepSize=\"1E-2\"/>",
            "",
        )
        .replace("</ModelStructure>", "</ModelStructure><DefaultExperiment/>");
    let e = ModelDescription::from_xml_str(&wrong).unwrap_err();
    assert!(
        matches!(&e, ReadError::UnexpectedElement { element, .. } if element == "DefaultExperiment"),
        "{e}"
    );
}

#[test]
fn special_characters_are_escaped_and_survive() {
    let md = roundtrip::sample();
    let xml = md.to_xml_string();
    assert!(
        xml.contains(r#"modelName="Sample &lt;model&gt; &amp; &quot;friends&quot;""#),
        "{xml}"
    );
    assert!(xml
        .contains("line 1&#10;line 2&#9;tab &amp; &lt;tag&gt; &apos;quote&apos; &quot;dq&quot; ü"));
    assert!(xml.contains(r#"start="a&quot;b&apos;c&lt;d&gt;&amp;e""#));
    assert!(!xml.contains("line 1\n"));
    let back = ModelDescription::from_xml_str(&xml).unwrap();
    assert_eq!(back.description, md.description);
    assert_eq!(back.model_name, md.model_name);
}

#[test]
fn reals_round_trip_bit_for_bit() {
    let values = [
        0.0,
        -0.0,
        1.0,
        -1.5,
        0.1,
        0.1 + 0.2,
        1e-6,
        2.1e11,
        1e-300,
        5e-324,
        f64::MAX,
        f64::MIN_POSITIVE,
        std::f64::consts::PI,
        1.0 / 3.0,
        123456789.12345679,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for v in values {
        let s = format_real(v);
        let back = modeldescription::read::parse_real(&s).unwrap();
        assert_eq!(back.to_bits(), v.to_bits(), "{v:e} written as {s}");
    }
    assert_eq!(format_real(1e-6), "1e-6");
    assert_eq!(format_real(f64::INFINITY), "INF");
    assert!(
        format_real(f64::NAN) == "NaN"
            && modeldescription::read::parse_real("NaN").unwrap().is_nan()
    );
    for bad in [
        "", "inf", "infinity", "1,5", "0x10", "1e", "--1", "1.2.3", " ",
    ] {
        assert!(
            modeldescription::read::parse_real(bad).is_none(),
            "{bad:?} accepted"
        );
    }
}

#[test]
fn guid_is_stable_and_content_derived() {
    let md = roundtrip::sample();
    let g = md.compute_guid();
    // Format {8-4-4-4-12}, lower-case hex, version 8, RFC variant.
    let inner = g
        .strip_prefix('{')
        .and_then(|s| s.strip_suffix('}'))
        .unwrap();
    let groups: Vec<&str> = inner.split('-').collect();
    assert_eq!(
        groups.iter().map(|s| s.len()).collect::<Vec<_>>(),
        [8, 4, 4, 4, 12]
    );
    assert!(inner
        .chars()
        .all(|c| c == '-' || c.is_ascii_hexdigit() && !c.is_ascii_uppercase()));
    assert!(groups[2].starts_with('8'));
    assert!(matches!(groups[3].as_bytes()[0], b'8' | b'9' | b'a' | b'b'));
    // Stable: rebuilding gives the same GUID, and it is what the builder set.
    assert_eq!(roundtrip::sample().compute_guid(), g);
    assert_eq!(md.guid, g);
    // Independent of the guid field itself and of the generation date.
    let mut m2 = md.clone();
    m2.guid = "{whatever}".into();
    m2.generation_date_and_time = Some("2030-01-01T00:00:00Z".into());
    assert_eq!(m2.compute_guid(), g);
    // Sensitive to each variable attribute, the identifier and a capability.
    let mutations: Vec<(&str, Mutation)> = vec![
        ("vr", |m| m.model_variables[1].value_reference = 77),
        ("name", |m| m.model_variables[1].name = "uu[1]".into()),
        ("start", |m| {
            if let VariableType::Real(r) = &mut m.model_variables[5].var_type {
                r.start = Some(r.start.unwrap() * (1.0 + f64::EPSILON));
            }
        }),
        ("causality", |m| {
            m.model_variables[6].causality = Some(Causality::Local)
        }),
        ("unit", |m| {
            if let VariableType::Real(r) = &mut m.model_variables[4].var_type {
                r.unit = None;
            }
        }),
        ("description", |m| m.model_variables[0].description = None),
        ("identifier", |m| {
            m.co_simulation.as_mut().unwrap().model_identifier = "Other".into()
        }),
        ("capability", |m| {
            m.co_simulation
                .as_mut()
                .unwrap()
                .capabilities
                .can_serialize_fmu_state = Some(false)
        }),
        ("dependency", |m| {
            m.model_structure.outputs[0].dependencies = None
        }),
        ("extra variable", |m| {
            m.model_variables.push(ScalarVariable::real("z", 99))
        }),
    ];
    for (label, f) in mutations {
        let mut m = md.clone();
        f(&mut m);
        assert_ne!(m.compute_guid(), g, "{label} did not change the GUID");
        assert!(
            matches!(m.check_guid(), Err(MdError::GuidMismatch { .. })),
            "{label}"
        );
    }
}

#[test]
fn output_is_deterministic() {
    assert_eq!(
        roundtrip::sample().to_xml_bytes(),
        roundtrip::sample().to_xml_bytes()
    );
}

#[test]
fn malformed_input_is_reported_with_element_and_attribute() {
    let cases: Vec<(String, ReadCheck)> = vec![
        (
            BALL.replace("valueReference=\"3\"", "valueReference=\"three\""),
            |e| {
                matches!(e, ReadError::InvalidValue { element, attribute, value, .. }
                if element.contains("\"v\"") && attribute == "valueReference" && value == "three")
            },
        ),
        (
            BALL.replace(
                "<Real unit=\"m/s\" start=\"0\"/>",
                "<Real unit=\"m/s\" start=\"zero\"/>",
            ),
            |e| {
                matches!(e, ReadError::InvalidValue { element, attribute, .. }
                if element.ends_with("\"v\"/Real") && attribute == "start")
            },
        ),
        (
            BALL.replace(
                "causality=\"parameter\" variability=\"fixed\"",
                "causality=\"param\" variability=\"fixed\"",
            ),
            |e| matches!(e, ReadError::InvalidValue { attribute, value, .. } if attribute == "causality" && value == "param"),
        ),
        (
            BALL.replace("name=\"g\" valueReference=\"5\"", "name=\"g\""),
            |e| matches!(e, ReadError::MissingAttribute { element, attribute: "valueReference" } if element.contains("\"g\"")),
        ),
        (
            BALL.replace("<Real start=\"0.7\"", "<Real colour=\"red\" start=\"0.7\""),
            |e| matches!(e, ReadError::UnknownAttribute { attribute, .. } if attribute == "colour"),
        ),
        (BALL.replace("modelName=\"Ball\"", ""), |e| {
            matches!(
                e,
                ReadError::MissingAttribute {
                    attribute: "modelName",
                    ..
                }
            )
        }),
        (BALL.replace("</ModelVariables>", ""), |e| {
            matches!(e, ReadError::Xml { .. })
        }),
        (
            BALL.replace("dependencies=\"6\"", "dependencies=\"6 x\""),
            |e| matches!(e, ReadError::InvalidValue { attribute, .. } if attribute == "dependencies"),
        ),
        (
            BALL.replace(
                "dependenciesKind=\"constant\"",
                "dependenciesKind=\"linear\"",
            ),
            |e| matches!(e, ReadError::InvalidValue { attribute, .. } if attribute == "dependenciesKind"),
        ),
        (
            BALL.replace("<Integer/>", "<Enumeration declaredType=\"E\"/>"),
            |e| matches!(e, ReadError::UnexpectedElement { element, .. } if element == "Enumeration"),
        ),
        (BALL.replace("<Integer/>", ""), |e| {
            matches!(e, ReadError::MissingElement { .. })
        }),
        (
            BALL.replace("<Integer/>", "<Integer/><Real/>"),
            |e| matches!(e, ReadError::UnexpectedElement { element, .. } if element == "Real"),
        ),
        (
            BALL.replace("canInterpolateInputs=\"0\"", "canInterpolateInputs=\"no\""),
            |e| matches!(e, ReadError::InvalidValue { attribute, .. } if attribute == "canInterpolateInputs"),
        ),
        (
            BALL.replace("<ModelStructure>", "<ModelStructure>text"),
            |e| matches!(e, ReadError::UnexpectedText { .. }),
        ),
        (
            BALL.replace("fmiModelDescription", "fmuModelDescription"),
            |e| matches!(e, ReadError::WrongRoot { .. }),
        ),
        (
            BALL.replace("<CoSimulation", "<CoSimulation modelIdentifier=\"x\""),
            |e| {
                matches!(
                    e,
                    ReadError::BadAttribute { .. } | ReadError::DuplicateAttribute { .. }
                )
            },
        ),
        (BALL[..BALL.len() / 2].to_string(), |e| {
            matches!(e, ReadError::UnexpectedEof { .. } | ReadError::Xml { .. })
        }),
        (String::new(), |e| matches!(e, ReadError::WrongRoot { .. })),
        (
            BALL.replace(
                "description=\"ball &amp; floor\"",
                "description=\"ball & floor\"",
            ),
            |e| matches!(e, ReadError::BadAttribute { .. } | ReadError::Xml { .. }),
        ),
    ];
    for (i, (xml, check)) in cases.into_iter().enumerate() {
        match ModelDescription::from_xml_str(&xml) {
            Ok(_) => panic!("case {i} accepted"),
            Err(e) => assert!(check(&e), "case {i}: wrong error {e:?}: {e}"),
        }
    }
    // Bytes: UTF-8 required, and the same result as from a str.
    let mut bytes = BALL.as_bytes().to_vec();
    assert_eq!(
        ModelDescription::from_xml_bytes(&bytes).unwrap(),
        ModelDescription::from_xml_str(BALL).unwrap()
    );
    bytes[300] = 0xff;
    assert!(matches!(
        ModelDescription::from_xml_bytes(&bytes),
        Err(ReadError::NotUtf8 { position: 300 })
    ));
    // A well-formed but semantically wrong file reads, and validate names the problem.
    let md = ModelDescription::from_xml_str(&BALL.replace("<Unknown index=\"8\"/>", "")).unwrap();
    let e = md.validate().unwrap_err();
    assert!(
        matches!(&e, MdError::MissingUnknown { variable, .. } if variable == "bounces"),
        "{e}"
    );
}

/// `indexed_variables` is the inverse of `array_names`: it finds `u[1]..u[n]` of one
/// causality in index order (not file order, not lexical order), and leaves out other
/// prefixes, non-numeric indices and other causalities.
#[test]
fn indexed_variables_invert_array_names() {
    let var = |name: &str, vr: u32, causality: &str| {
        format!(
            r#"<ScalarVariable name="{name}" valueReference="{vr}" causality="{causality}" variability="continuous"{init}><Real{start}/></ScalarVariable>"#,
            init = if causality == "output" {
                r#" initial="calculated""#
            } else {
                ""
            },
            start = if causality == "input" {
                r#" start="0""#
            } else {
                ""
            },
        )
    };
    let mut vars = Vec::new();
    let names = array_names("u", 10);
    for (i, n) in names.iter().enumerate().rev() {
        vars.push(var(n, i as u32, "input"));
    }
    vars.push(var("u_max", 20, "input"));
    vars.push(var("u[x]", 21, "input"));
    vars.push(var("w[1]", 22, "output"));
    let outputs: String = (0..vars.len())
        .filter(|&i| vars[i].contains("output"))
        .map(|i| format!(r#"<Unknown index="{}"/>"#, i + 1))
        .collect();
    let xml = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{{0}}" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>{}</ModelVariables>
  <ModelStructure><Outputs>{outputs}</Outputs></ModelStructure>
</fmiModelDescription>"#,
        vars.concat()
    );
    let md = ModelDescription::from_xml_bytes(xml.as_bytes()).unwrap();
    let found: Vec<&str> = md
        .indexed_variables("u", Causality::Input)
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(found, names.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(md.indexed_variables("u", Causality::Output).is_empty());
    let w: Vec<&str> = md
        .indexed_variables("w", Causality::Output)
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(w, ["w[1]"]);
}
