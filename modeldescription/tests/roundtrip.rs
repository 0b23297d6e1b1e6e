//! Write → read → equal, on a description that exercises every element and attribute.

use modeldescription::*;

/// A plant-like description: structured array names, units, a declared type, parameters,
/// inputs, outputs with dependencies, all four base types, awkward strings and reals.
pub fn sample() -> ModelDescription {
    let mut b = ModelDescriptionBuilder::new("Sample <model> & \"friends\"", "Sample");
    b.description("line 1\nline 2\ttab & <tag> 'quote' \"dq\" ü")
        .author("The smartbeam developers")
        .version("0.1.0")
        .copyright("none")
        .license("MIT OR Apache-2.0")
        .generation_tool("modeldescription tests");
    {
        let cs = b.co_simulation_mut();
        cs.can_handle_variable_communication_step_size = Some(true);
        cs.capabilities.can_get_and_set_fmu_state = Some(true);
        cs.capabilities.can_serialize_fmu_state = Some(true);
        cs.can_interpolate_inputs = Some(false);
        cs.max_output_derivative_order = Some(0);
    }
    let volt = BaseUnit {
        kg: 1,
        m: 2,
        s: -3,
        a: -1,
        ..Default::default()
    };
    b.unit(Unit::si("V", volt))
        .unit(Unit::si(
            "m",
            BaseUnit {
                m: 1,
                ..Default::default()
            },
        ))
        .unit(Unit::si(
            "rad",
            BaseUnit {
                rad: 1,
                ..Default::default()
            },
        ))
        .unit(Unit::si(
            "degC",
            BaseUnit {
                k: 1,
                offset: Some(273.15),
                ..Default::default()
            },
        ))
        .unit(Unit::si(
            "mm",
            BaseUnit {
                m: 1,
                factor: Some(1e-3),
                ..Default::default()
            },
        ))
        .unit(Unit {
            name: "1".into(),
            base_unit: None,
        });
    b.simple_type(SimpleType {
        name: "Voltage".into(),
        description: Some("piezo voltage".into()),
        quantity: Some("ElectricPotential".into()),
        unit: Some("V".into()),
        min: Some(-500.0),
        max: Some(500.0),
        nominal: Some(100.0),
    });
    b.log_category("logStatusError", "errors & <warnings>")
        .log_category("logAll", "all");
    b.default_experiment(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(10.0),
        tolerance: Some(1e-6),
        step_size: Some(1e-3),
    });
    b.add_variable(
        ScalarVariable::real("time", 0)
            .independent()
            .description("simulation time"),
    );
    let u = b.add_array(
        "u",
        3,
        1,
        ScalarVariable::real("", 0)
            .input()
            .start(0.0)
            .declared_type("Voltage"),
    );
    let p = b.add_variable(
        ScalarVariable::real("p_wind", 4)
            .input()
            .start(-0.0)
            .unit("V"),
    );
    b.add_variable(
        ScalarVariable::real("E", 5)
            .fixed_parameter()
            .start(2.1e11)
            .min(1.0)
            .max(f64::INFINITY)
            .nominal(1e11)
            .quantity("Pressure"),
    );
    b.add_variable(
        ScalarVariable::real("alpha", 6)
            .parameter()
            .start(0.1 + 0.2),
    );
    let x = b.add_variable(
        ScalarVariable::real("x", 7)
            .initial(Initial::Exact)
            .start(1e-300),
    );
    let dx = b.add_variable(ScalarVariable {
        var_type: VariableType::Real(RealType {
            derivative: Some(x),
            ..Default::default()
        }),
        ..ScalarVariable::real("der(x)", 8)
    });
    let w = b.add_array("w", 2, 9, ScalarVariable::real("", 0).output().unit("mm"));
    let n = b.add_variable(
        ScalarVariable::integer("count", 0)
            .output()
            .description("saturations"),
    );
    b.add_variable(
        ScalarVariable::integer("order", 1)
            .parameter()
            .start_integer(-3)
            .variability(Variability::Fixed),
    );
    b.add_variable(
        ScalarVariable::boolean("enabled", 0)
            .parameter()
            .start_boolean(true),
    );
    b.add_variable(
        ScalarVariable::string("label", 0)
            .fixed_parameter()
            .start_string("a\"b'c<d>&e"),
    );
    b.add_variable(
        ScalarVariable::real("gain", 11)
            .causality(Causality::CalculatedParameter)
            .variability(Variability::Fixed)
            .initial(Initial::Approx)
            .start(3.0),
    );
    b.add_variable(
        ScalarVariable::real("c0", 12)
            .output()
            .variability(Variability::Constant)
            .start(299792458.0),
    );
    b.dependencies(
        StructureList::Outputs,
        w[0],
        vec![u[0], u[1], x],
        Some(vec![DependencyKind::Fixed; 3]),
    );
    b.dependencies(StructureList::Outputs, w[1], vec![], None);
    b.dependencies(
        StructureList::Outputs,
        n,
        vec![p],
        Some(vec![DependencyKind::Discrete]),
    );
    b.dependencies(StructureList::Derivatives, dx, vec![x, u[2]], None);
    b.dependencies(
        StructureList::InitialUnknowns,
        w[0],
        vec![x, 6],
        Some(vec![DependencyKind::Dependent; 2]),
    );
    b.build().expect("sample is valid")
}

#[test]
fn write_read_equal() {
    let md = sample();
    let xml = md.to_xml_string();
    let back = ModelDescription::from_xml_str(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
    assert_eq!(back, md);
    back.validate().unwrap();
    back.check_guid().unwrap();
    // Writing again is byte-identical.
    assert_eq!(back.to_xml_string(), xml);
}
