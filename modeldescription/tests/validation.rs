//! Every rule of FMI 2.0 §2.2.7/§2.2.8 the validator enforces, table-driven.

use modeldescription::*;

use crate::support;
use support::{single, variable_cases};

/// The causality × variability × initial table of FMI 2.0 §2.2.7, typed in independently of
/// `validate.rs` from the standard: for each allowed pair, the allowed explicit `initial`
/// values and the default. Pairs not listed are forbidden.
fn spec_table(c: Causality, v: Variability) -> Option<(&'static [Initial], Option<Initial>)> {
    use Causality::*;
    use Initial::*;
    use Variability::*;
    const EXACT: &[Initial] = &[Exact];
    const CALC_APPROX: &[Initial] = &[Calculated, Approx];
    const ANY: &[Initial] = &[Exact, Approx, Calculated];
    const NONE: &[Initial] = &[];
    let rows: [(Causality, Variability, &[Initial], Option<Initial>); 15] = [
        (Output, Constant, EXACT, Some(Exact)),
        (Local, Constant, EXACT, Some(Exact)),
        (Parameter, Fixed, EXACT, Some(Exact)),
        (Parameter, Tunable, EXACT, Some(Exact)),
        (CalculatedParameter, Fixed, CALC_APPROX, Some(Calculated)),
        (CalculatedParameter, Tunable, CALC_APPROX, Some(Calculated)),
        (Local, Fixed, CALC_APPROX, Some(Calculated)),
        (Local, Tunable, CALC_APPROX, Some(Calculated)),
        (Input, Discrete, NONE, None),
        (Input, Continuous, NONE, None),
        (Output, Discrete, ANY, Some(Calculated)),
        (Output, Continuous, ANY, Some(Calculated)),
        (Local, Discrete, ANY, Some(Calculated)),
        (Local, Continuous, ANY, Some(Calculated)),
        (Independent, Continuous, NONE, None),
    ];
    rows.iter()
        .find(|r| r.0 == c && r.1 == v)
        .map(|r| (r.2, r.3))
}

#[test]
fn every_causality_variability_initial_start_combination() {
    let mut checked = 0;
    let mut accepted = 0;
    for (c, v, initial, with_start, var) in variable_cases() {
        let got = single(var).validate();
        let expected_ok = match spec_table(c, v) {
            None => false,
            Some((allowed, default)) => {
                let initial_ok = initial.is_none_or(|i| allowed.contains(&i));
                let eff = initial.or(default);
                // §2.2.7 start: required for exact/approx and inputs,
                // forbidden for calculated and independent.
                let start_required =
                    matches!(eff, Some(Initial::Exact | Initial::Approx)) || c == Causality::Input;
                let start_forbidden =
                    eff == Some(Initial::Calculated) || c == Causality::Independent;
                initial_ok && (!start_required || with_start) && (!start_forbidden || !with_start)
            }
        };
        assert_eq!(
            got.is_ok(),
            expected_ok,
            "causality={c} variability={v} initial={initial:?} start={with_start}: {got:?}"
        );
        // The error names the variable.
        if let Err(e) = &got {
            assert!(e.to_string().contains("\"x\""), "{e}");
            match spec_table(c, v) {
                None => assert!(matches!(e, MdError::IllegalCombination { .. }), "{e}"),
                Some((allowed, _)) if initial.is_some_and(|i| !allowed.contains(&i)) => {
                    assert!(matches!(e, MdError::IllegalInitial { .. }), "{e}")
                }
                _ => assert!(
                    matches!(
                        e,
                        MdError::MissingStart { .. } | MdError::ForbiddenStart { .. }
                    ),
                    "{e}"
                ),
            }
        }
        checked += 1;
        accepted += usize::from(expected_ok);
    }
    assert_eq!(checked, 6 * 5 * 4 * 2);
    // 15 allowed cells; count the accepted (initial, start) variants by hand from the
    // table: A,B cells (4): absent/exact with start = 2 each → 8; C cells (4): absent or
    // calculated without start, approx with start = 3 each → 12; D (2): absent with start
    // = 1 each → 2; E,F (4): absent/calculated without start, exact/approx with start = 4
    // each → 16; G (1): absent without start → 1. Total 39.
    assert_eq!(accepted, 39);
}

#[test]
fn non_real_types_cannot_be_continuous_or_independent() {
    for var in [
        ScalarVariable::integer("i", 0)
            .causality(Causality::Input)
            .start_integer(1),
        ScalarVariable::boolean("b", 0)
            .causality(Causality::Input)
            .start_boolean(true),
        ScalarVariable::string("s", 0)
            .causality(Causality::Input)
            .start_string("x"),
    ] {
        let e = single(var).validate().unwrap_err();
        assert!(matches!(e, MdError::ContinuousNonReal { .. }), "{e}");
    }
    let e = single(
        ScalarVariable::integer("t", 0)
            .independent()
            .variability(Variability::Discrete),
    )
    .validate()
    .unwrap_err();
    assert!(matches!(e, MdError::IndependentNotReal { .. }), "{e}");
    // The same variables with a discrete variability are fine.
    single(ScalarVariable::integer("i", 0).input().start_integer(1))
        .validate()
        .unwrap();
    single(ScalarVariable::boolean("b", 0).input().start_boolean(false))
        .validate()
        .unwrap();
    single(ScalarVariable::string("s", 0).input().start_string(""))
        .validate()
        .unwrap();
}

fn base() -> ModelDescriptionBuilder {
    let mut b = ModelDescriptionBuilder::new("Base", "Base");
    b.unit(Unit::kg_m_s_a_rad("V", 1, 2, -3, -1, 0));
    b.add_variable(ScalarVariable::real("time", 0).independent());
    b.add_array(
        "u",
        2,
        1,
        ScalarVariable::real("", 0).input().start(0.0).unit("V"),
    );
    b.add_variable(ScalarVariable::real("k", 3).parameter().start(2.0));
    b.add_array("y", 2, 4, ScalarVariable::real("", 0).output().unit("V"));
    b
}

#[test]
fn the_base_description_is_valid() {
    let md = base().build().unwrap();
    assert_eq!(md.array_value_references("u"), vec![1, 2]);
    assert_eq!(md.array_value_references("y"), vec![4, 5]);
    assert_eq!(md.variable_index("k"), Some(4));
    assert_eq!(md.value_reference("y[2]"), Some(5));
    assert_eq!(md.value_reference("nope"), None);
    assert_eq!(
        md.outputs()
            .iter()
            .map(|v| v.name.as_str())
            .collect::<Vec<_>>(),
        ["y[1]", "y[2]"]
    );
    assert_eq!(md.inputs().len(), 2);
    assert_eq!(md.parameters().len(), 1);
    let idx: Vec<usize> = md.model_structure.outputs.iter().map(|u| u.index).collect();
    assert_eq!(idx, [5, 6]);
    let init: Vec<usize> = md
        .model_structure
        .initial_unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    assert_eq!(init, [5, 6]);
}

type Mutation = fn(&mut ModelDescription);
type ErrCheck = fn(&MdError) -> bool;

#[test]
fn forbidden_descriptions_are_rejected_with_a_named_error() {
    let cases: Vec<(&str, Mutation, ErrCheck)> = vec![
        (
            "duplicate name",
            |m| m.model_variables[2].name = "u[1]".into(),
            |e| matches!(e, MdError::DuplicateName { name, first: 2, second: 3 } if name == "u[1]"),
        ),
        (
            "duplicate Real vr",
            |m| m.model_variables[4].value_reference = 1,
            |e| {
                matches!(e, MdError::DuplicateValueReference { base_type: BaseType::Real, value_reference: 1, first, second }
                if first == "u[1]" && second == "y[1]")
            },
        ),
        (
            "parameter without start",
            |m| {
                m.model_variables[3] = ScalarVariable::real("k", 3).parameter();
            },
            |e| matches!(e, MdError::MissingStart { variable, .. } if variable == "k"),
        ),
        (
            "input without start",
            |m| {
                m.model_variables[1] = ScalarVariable::real("u[1]", 1).input().unit("V");
            },
            |e| matches!(e, MdError::MissingStart { variable, .. } if variable == "u[1]"),
        ),
        (
            "input with initial",
            |m| m.model_variables[1].initial = Some(Initial::Exact),
            |e| matches!(e, MdError::IllegalInitial { variable, .. } if variable == "u[1]"),
        ),
        (
            "continuous parameter",
            |m| m.model_variables[3].variability = Some(Variability::Continuous),
            |e| matches!(e, MdError::IllegalCombination { variable, .. } if variable == "k"),
        ),
        (
            "independent with start",
            |m| {
                m.model_variables[0] = ScalarVariable::real("time", 0).independent().start(0.0);
            },
            |e| matches!(e, MdError::ForbiddenStart { variable, .. } if variable == "time"),
        ),
        (
            "two independents",
            |m| {
                m.model_variables[3] = ScalarVariable::real("k", 3).independent();
            },
            |e| matches!(e, MdError::MultipleIndependent { .. }),
        ),
        (
            "calculated output with start",
            |m| {
                m.model_variables[4] = ScalarVariable::real("y[1]", 4)
                    .output()
                    .unit("V")
                    .start(1.0);
            },
            |e| matches!(e, MdError::ForbiddenStart { variable, .. } if variable == "y[1]"),
        ),
        (
            "undefined unit",
            |m| {
                m.model_variables[4] = ScalarVariable::real("y[1]", 4).output().unit("mV");
            },
            |e| matches!(e, MdError::UndefinedUnit { unit, .. } if unit == "mV"),
        ),
        (
            "undefined declared type",
            |m| {
                m.model_variables[4] = ScalarVariable::real("y[1]", 4)
                    .output()
                    .declared_type("Volt");
            },
            |e| matches!(e, MdError::UndefinedDeclaredType { .. }),
        ),
        (
            "bad structured name",
            |m| m.model_variables[3].name = "2k".into(),
            |e| matches!(e, MdError::InvalidName { name, .. } if name == "2k"),
        ),
        (
            "start above max",
            |m| {
                m.model_variables[3] = ScalarVariable::real("k", 3).parameter().start(2.0).max(1.0);
            },
            |e| matches!(e, MdError::OutOfBounds { .. }),
        ),
        (
            "NaN start",
            |m| {
                m.model_variables[3] = ScalarVariable::real("k", 3).parameter().start(f64::NAN);
            },
            |e| {
                matches!(
                    e,
                    MdError::NonFinite {
                        attribute: "start",
                        ..
                    }
                )
            },
        ),
        (
            "output index out of range",
            |m| m.model_structure.outputs[0].index = 99,
            |e| {
                matches!(
                    e,
                    MdError::IndexOutOfRange {
                        list: StructureList::Outputs,
                        index: 99,
                        count: 6
                    }
                )
            },
        ),
        (
            "output index zero",
            |m| m.model_structure.outputs[0].index = 0,
            |e| matches!(e, MdError::IndexOutOfRange { index: 0, .. }),
        ),
        (
            "Outputs points at an input",
            |m| m.model_structure.outputs[0].index = 2,
            |e| {
                matches!(
                    e,
                    MdError::WrongUnknown {
                        list: StructureList::Outputs,
                        index: 2,
                        ..
                    }
                )
            },
        ),
        (
            "output missing from Outputs",
            |m| {
                m.model_structure.outputs.pop();
            },
            |e| matches!(e, MdError::MissingUnknown { list: StructureList::Outputs, variable, .. } if variable == "y[2]"),
        ),
        (
            "output listed twice",
            |m| {
                m.model_structure.outputs[1].index = 5;
            },
            |e| matches!(e, MdError::DuplicateUnknown { .. }),
        ),
        (
            "initial unknown missing",
            |m| {
                m.model_structure.initial_unknowns.pop();
            },
            |e| {
                matches!(
                    e,
                    MdError::MissingUnknown {
                        list: StructureList::InitialUnknowns,
                        ..
                    }
                )
            },
        ),
        (
            "parameter as initial unknown",
            |m| {
                m.model_structure
                    .initial_unknowns
                    .insert(0, Unknown::new(4));
            },
            |e| {
                matches!(
                    e,
                    MdError::WrongUnknown {
                        list: StructureList::InitialUnknowns,
                        index: 4,
                        ..
                    }
                )
            },
        ),
        (
            "initial unknowns unsorted",
            |m| m.model_structure.initial_unknowns.reverse(),
            |e| matches!(e, MdError::UnsortedUnknowns { .. }),
        ),
        (
            "dependency on an output",
            |m| {
                m.model_structure.outputs[0].dependencies = Some(vec![6]);
            },
            |e| matches!(e, MdError::InvalidDependency { dependency: 6, .. }),
        ),
        (
            "dependency on a parameter in Outputs",
            |m| {
                m.model_structure.outputs[0].dependencies = Some(vec![4]);
            },
            |e| matches!(e, MdError::InvalidDependency { dependency: 4, .. }),
        ),
        (
            "dependency out of range",
            |m| {
                m.model_structure.outputs[0].dependencies = Some(vec![2, 7]);
            },
            |e| matches!(e, MdError::InvalidDependency { dependency: 7, .. }),
        ),
        (
            "kinds without dependencies",
            |m| {
                m.model_structure.outputs[0].dependencies_kind = Some(vec![]);
            },
            |e| matches!(e, MdError::InvalidDependenciesKind { .. }),
        ),
        (
            "kinds length mismatch",
            |m| {
                m.model_structure.outputs[0].dependencies = Some(vec![2, 3]);
                m.model_structure.outputs[0].dependencies_kind =
                    Some(vec![DependencyKind::Constant]);
            },
            |e| matches!(e, MdError::InvalidDependenciesKind { .. }),
        ),
        (
            "tunable kind in InitialUnknowns",
            |m| {
                m.model_structure.initial_unknowns[0].dependencies = Some(vec![4]);
                m.model_structure.initial_unknowns[0].dependencies_kind =
                    Some(vec![DependencyKind::Tunable]);
            },
            |e| {
                matches!(
                    e,
                    MdError::IllegalDependencyKind {
                        kind: DependencyKind::Tunable,
                        ..
                    }
                )
            },
        ),
        (
            "fmiVersion 3.0",
            |m| m.fmi_version = "3.0".into(),
            |e| matches!(e, MdError::UnsupportedFmiVersion { .. }),
        ),
        (
            "no interface",
            |m| m.co_simulation = None,
            |e| matches!(e, MdError::NoInterface),
        ),
        (
            "bad model identifier",
            |m| {
                m.co_simulation.as_mut().unwrap().model_identifier = "Smart Beam".into();
            },
            |e| matches!(e, MdError::InvalidModelIdentifier { .. }),
        ),
        (
            "control character in description",
            |m| m.description = Some("a\u{1}b".into()),
            |e| matches!(e, MdError::IllegalCharacter { code: 1, .. }),
        ),
        (
            "newline in a name",
            |m| {
                m.variable_naming_convention = Some(NamingConvention::Flat);
                m.model_variables[3].name = "k\nl".into();
            },
            |e| matches!(e, MdError::IllegalCharacter { code: 10, .. }),
        ),
        (
            "duplicate unit",
            |m| {
                let u = m.unit_definitions[0].clone();
                m.unit_definitions.push(u);
            },
            |e| matches!(e, MdError::DuplicateDefinition { kind: "Unit", .. }),
        ),
        (
            "negative step size",
            |m| {
                m.default_experiment = Some(DefaultExperiment {
                    step_size: Some(-1.0),
                    ..Default::default()
                });
            },
            |e| matches!(e, MdError::InvalidDefaultExperiment { .. }),
        ),
        (
            "derivative of nothing",
            |m| {
                m.model_variables[3] = ScalarVariable {
                    var_type: VariableType::Real(RealType {
                        derivative: Some(42),
                        ..Default::default()
                    }),
                    ..ScalarVariable::real("k", 3)
                };
            },
            |e| matches!(e, MdError::InvalidDerivative { derivative: 42, .. }),
        ),
    ];
    let good = base().build().unwrap();
    good.validate().unwrap();
    for (label, mutate, check) in cases {
        let mut md = good.clone();
        mutate(&mut md);
        match md.validate() {
            Ok(()) => panic!("{label}: accepted"),
            Err(e) => assert!(check(&e), "{label}: wrong error {e:?}"),
        }
    }
}

#[test]
fn builder_rejects_dependencies_for_a_non_member() {
    let mut b = base();
    b.dependencies(StructureList::Outputs, 4, vec![2], None); // index 4 is the parameter k
    let e = b.build().unwrap_err();
    assert!(
        matches!(e, MdError::WrongUnknown { index: 4, ref variable, .. } if variable == "k"),
        "{e}"
    );
}

#[test]
fn derivatives_and_states_enter_the_structure() {
    let mut b = base();
    let x = b.add_variable(
        ScalarVariable::real("x", 6)
            .initial(Initial::Exact)
            .start(0.0),
    );
    let dx = b.add_variable(ScalarVariable {
        var_type: VariableType::Real(RealType {
            derivative: Some(x),
            ..Default::default()
        }),
        ..ScalarVariable::real("der(x)", 7)
    });
    b.dependencies(StructureList::Derivatives, dx, vec![x, 2], None);
    let md = b.build().unwrap();
    assert_eq!(md.model_structure.derivatives.len(), 1);
    assert_eq!(md.model_structure.derivatives[0].index, dx);
    // der(x) is calculated by default, hence an initial unknown; x is exact, hence not.
    let init: Vec<usize> = md
        .model_structure
        .initial_unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    assert_eq!(init, [5, 6, dx]);
    // An output may depend on the state x.
    let mut md2 = md.clone();
    md2.model_structure.outputs[0].dependencies = Some(vec![x]);
    md2.validate().unwrap();
    // Dropping the derivative from Derivatives is caught.
    let mut md3 = md;
    md3.model_structure.derivatives.clear();
    assert!(matches!(
        md3.validate(),
        Err(MdError::MissingUnknown {
            list: StructureList::Derivatives,
            ..
        })
    ));
}

#[test]
fn structured_names() {
    use modeldescription::validate::check_structured_name as ok;
    for good in support::GOOD_NAMES {
        assert!(ok(good).is_ok(), "{good}: {:?}", ok(good));
    }
    // The shared bad names, and some fmpy is not asked about.
    let more_bad = ["", "'", "der(x", "'bad\\q'"];
    for bad in support::BAD_NAMES.iter().chain(&more_bad) {
        assert!(ok(bad).is_err(), "{bad} accepted");
    }
}
