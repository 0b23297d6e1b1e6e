//! What the validation test and the fmpy cross-check share: the single-variable
//! descriptions of every causality × variability × initial × start combination, and the
//! structured names both judge.

use modeldescription::*;

/// One Real variable `x` with causality `c`, variability `v`, `initial` and (if
/// `with_start`) start 1.5, for every combination FMI 2.0 §2.2.7 can be asked about
/// (6 × 5 × 4 × 2 = 240), with its (c, v, initial, with_start).
pub fn variable_cases() -> Vec<(
    Causality,
    Variability,
    Option<Initial>,
    bool,
    ScalarVariable,
)> {
    let initials = [
        None,
        Some(Initial::Exact),
        Some(Initial::Approx),
        Some(Initial::Calculated),
    ];
    let mut cases = Vec::new();
    for &c in Causality::ALL {
        for &v in Variability::ALL {
            for initial in initials {
                for with_start in [false, true] {
                    let mut var = ScalarVariable::real("x", 0).causality(c).variability(v);
                    var.initial = initial;
                    if with_start {
                        var = var.start(1.5);
                    }
                    cases.push((c, v, initial, with_start, var));
                }
            }
        }
    }
    cases
}

/// A one-variable description around `var` (plus what ModelStructure then needs).
pub fn single(var: ScalarVariable) -> ModelDescription {
    let mut b = ModelDescriptionBuilder::new("T", "T");
    b.add_variable(var.clone());
    // Derive the structure leniently: outputs and initial unknowns per the standard, so
    // that only the variable itself can be at fault.
    let mut md = b.build().unwrap_or_else(|_| {
        let mut b = ModelDescriptionBuilder::new("T", "T");
        b.add_variable(ScalarVariable::real("placeholder", 0));
        let mut md = b.build().unwrap();
        md.model_variables = vec![var.clone()];
        md.model_structure = ModelStructure::default();
        md
    });
    let is_out = var.effective_causality() == Causality::Output;
    md.model_structure.outputs = if is_out {
        vec![Unknown::new(1)]
    } else {
        vec![]
    };
    md.model_structure.initial_unknowns = md
        .expected_initial_unknowns()
        .into_iter()
        .map(Unknown::new)
        .collect();
    md
}

/// Structured names (FMI 2.0 §2.2.9) both checks accept.
pub const GOOD_NAMES: &[&str] = &[
    "u[1]",
    "a.b[1,2].c",
    "der(x)",
    "der(a.b[3],2)",
    "'quoted name'",
    "'a\\'b'",
    "_x1",
    "p_wind",
];

/// Structured names both checks reject.
pub const BAD_NAMES: &[&str] = &[
    "1x", "a..b", "a[", "a[]", "a[x]", "a b", "''", "a.", "u[1]x", "a-b", "y[ 1 ]",
];
