//! Validation against the rules of the FMI 2.0 standard.
//!
//! # Causality × variability (FMI 2.0 §2.2.7, "Definition of Model Variables")
//!
//! The standard's table allows these combinations; each allowed cell is a *case* A–G that
//! decides which `initial` values are permitted (the default marked with `*`):
//!
//! | variability \ causality | parameter | calculatedParameter | input | output | local | independent |
//! |---|---|---|---|---|---|---|
//! | constant   | (a) | (a) | (a) | A | A | (c) |
//! | fixed      | B   | C   | (d) | (e) | C | (c) |
//! | tunable    | B   | C   | (d) | (e) | C | (c) |
//! | discrete   | (b) | (b) | D   | E | F | (c) |
//! | continuous | (b) | (b) | D   | E | F | G   |
//!
//! * (a) a constant can only be an output or local — its value can never be set;
//! * (b) a parameter / calculated parameter must be fixed or tunable;
//! * (c) the independent variable must be continuous;
//! * (d) a fixed or tunable input is a parameter — use causality parameter;
//! * (e) a fixed or tunable output is a calculated parameter — use calculatedParameter.
//!
//! | case | allowed `initial` |
//! |---|---|
//! | A (constant output/local) | exact* |
//! | B (parameter) | exact* |
//! | C (calculatedParameter, fixed/tunable local) | calculated*, approx |
//! | D (input) | none: `initial` must be absent |
//! | E (discrete/continuous output) | calculated*, exact, approx |
//! | F (discrete/continuous local) | calculated*, exact, approx |
//! | G (independent) | none: `initial` must be absent |
//!
//! Start values (§2.2.7, attribute `start`): required if `initial` is exact or approx (with
//! the defaults applied: every parameter and constant) or if causality is input; forbidden
//! if `initial` is calculated or causality is independent. Only a Real can be continuous
//! (an absent variability means continuous, so Integer/Boolean/String must state one); the
//! independent variable is Real and there is at most one.
//!
//! # ModelStructure (FMI 2.0 §2.2.8)
//!
//! * `Outputs` lists every variable with causality output, exactly once, and nothing else.
//! * `Derivatives` lists every Real with a `derivative` attribute, exactly once.
//! * `InitialUnknowns` lists, in ascending index order, exactly: outputs whose initial is
//!   approx or calculated, calculated parameters, and states / state derivatives whose
//!   initial is approx or calculated.
//! * `dependencies` of Outputs and Derivatives may refer only to the knowns of step mode:
//!   inputs, continuous states and the independent variable; those of InitialUnknowns to the
//!   knowns of initialization mode: inputs, the independent variable and variables whose
//!   initial is exact (parameters among them). `dependenciesKind` needs `dependencies` of the
//!   same length, and InitialUnknowns allow only the kinds `dependent` and `constant`.
//!
//! Beyond the standard we reject aliases (two variables of one base type sharing a value
//! reference): our FMUs have none, so a duplicate is a value-reference-table bug.

use std::collections::{HashMap, HashSet};

use crate::error::{MdError, StructureList};
use crate::types::{
    Causality, DependencyKind, Initial, ModelDescription, NamingConvention, ScalarVariable,
    Unknown, Variability, VariableType,
};

/// The cell of the causality × variability table a variable falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Case {
    /// Constant output or local.
    A,
    /// Fixed or tunable parameter.
    B,
    /// Fixed or tunable calculated parameter or local.
    C,
    /// Discrete or continuous input.
    D,
    /// Discrete or continuous output.
    E,
    /// Discrete or continuous local.
    F,
    /// Continuous independent.
    G,
}

impl Case {
    /// The `initial` values allowed in this case; empty means "must be absent".
    pub fn allowed_initials(self) -> &'static [Initial] {
        match self {
            Case::A | Case::B => &[Initial::Exact],
            Case::C => &[Initial::Calculated, Initial::Approx],
            Case::D | Case::G => &[],
            Case::E | Case::F => &[Initial::Calculated, Initial::Exact, Initial::Approx],
        }
    }

    /// The value an absent `initial` stands for, `None` where `initial` is not defined.
    pub fn default_initial(self) -> Option<Initial> {
        match self {
            Case::A | Case::B => Some(Initial::Exact),
            Case::C | Case::E | Case::F => Some(Initial::Calculated),
            Case::D | Case::G => None,
        }
    }

    fn allowed_text(self) -> &'static str {
        match self {
            Case::A | Case::B => "exact",
            Case::C => "calculated, approx",
            Case::D | Case::G => "none (initial must be absent)",
            Case::E | Case::F => "calculated, exact, approx",
        }
    }
}

/// Classifies a causality × variability pair per the FMI 2.0 §2.2.7 table; `Err` carries
/// the reason the pair is forbidden.
pub fn classify(causality: Causality, variability: Variability) -> Result<Case, &'static str> {
    use Causality as C;
    use Variability as V;
    match (causality, variability) {
        (C::Independent, V::Continuous) => Ok(Case::G),
        (C::Independent, _) => Err("the independent variable must be continuous"),
        (C::Output | C::Local, V::Constant) => Ok(Case::A),
        (C::Parameter | C::CalculatedParameter | C::Input, V::Constant) => {
            Err("a constant can only be an output or a local variable")
        }
        (C::Parameter, V::Fixed | V::Tunable) => Ok(Case::B),
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => Ok(Case::C),
        (C::Input, V::Fixed | V::Tunable) => {
            Err("a fixed or tunable input is a parameter: use causality=\"parameter\"")
        }
        (C::Output, V::Fixed | V::Tunable) => {
            Err("a fixed or tunable output is a calculated parameter: use \
             causality=\"calculatedParameter\"")
        }
        (C::Parameter | C::CalculatedParameter, V::Discrete | V::Continuous) => {
            Err("a parameter or calculated parameter must be fixed or tunable")
        }
        (C::Input, V::Discrete | V::Continuous) => Ok(Case::D),
        (C::Output, V::Discrete | V::Continuous) => Ok(Case::E),
        (C::Local, V::Discrete | V::Continuous) => Ok(Case::F),
    }
}

/// The effective `initial` of a variable (the explicit value, else the default of its
/// case); `None` for inputs, the independent variable and forbidden combinations.
pub fn effective_initial(var: &ScalarVariable) -> Option<Initial> {
    let case = classify(var.effective_causality(), var.effective_variability()).ok()?;
    match case {
        Case::D | Case::G => None,
        _ => var.initial.or(case.default_initial()),
    }
}

/// Checks one variable on its own: the causality/variability/initial table, start value
/// rules, type restrictions, finite and ordered bounds.
pub fn validate_variable(var: &ScalarVariable) -> Result<(), MdError> {
    let case = check_case(var)?;
    check_start(var, case)?;
    if var.can_handle_multiple_set_per_time_instant.is_some()
        && var.effective_causality() != Causality::Input
    {
        return Err(MdError::MisplacedAttribute {
            variable: var.name.clone(),
            attribute: "canHandleMultipleSetPerTimeInstant",
            reason: "it is defined only for inputs",
        });
    }
    check_text(&format!("variable {:?}/name", var.name), &var.name, false)?;
    if let Some(d) = &var.description {
        check_text(&format!("variable {:?}/description", var.name), d, true)?;
    }
    check_type_attributes(var)
}

/// The variable's cell of the causality × variability table, after the rules on its
/// type (only a Real is continuous or independent) and on an explicit `initial`.
fn check_case(var: &ScalarVariable) -> Result<Case, MdError> {
    let name = || var.name.clone();
    let causality = var.effective_causality();
    let variability = var.effective_variability();
    let base = var.var_type.base_type();
    if !matches!(var.var_type, VariableType::Real(_)) && variability == Variability::Continuous {
        return Err(MdError::ContinuousNonReal {
            variable: name(),
            base_type: base,
        });
    }
    if causality == Causality::Independent && !matches!(var.var_type, VariableType::Real(_)) {
        return Err(MdError::IndependentNotReal {
            variable: name(),
            base_type: base,
        });
    }
    let case = classify(causality, variability).map_err(|reason| MdError::IllegalCombination {
        variable: name(),
        causality,
        variability,
        reason,
    })?;
    if let Some(initial) = var.initial {
        if !case.allowed_initials().contains(&initial) {
            return Err(MdError::IllegalInitial {
                variable: name(),
                causality,
                variability,
                initial,
                allowed: case.allowed_text(),
            });
        }
    }
    Ok(case)
}

/// Whether the variable of table cell `case` must, may or must not have a start value.
fn check_start(var: &ScalarVariable, case: Case) -> Result<(), MdError> {
    let name = || var.name.clone();
    let initial = var.initial.or(case.default_initial());
    let has_start = var.var_type.has_start();
    match (case, initial) {
        (Case::G, _) if has_start => {
            return Err(MdError::ForbiddenStart {
                variable: name(),
                reason: "its causality is independent",
            })
        }
        (Case::D, _) if !has_start => {
            return Err(MdError::MissingStart {
                variable: name(),
                reason: "it is an input",
            })
        }
        (Case::B, _) if !has_start => {
            return Err(MdError::MissingStart {
                variable: name(),
                reason: "it is a parameter (initial exact)",
            })
        }
        (Case::A, _) if !has_start => {
            return Err(MdError::MissingStart {
                variable: name(),
                reason: "it is a constant (initial exact)",
            })
        }
        (_, Some(Initial::Exact | Initial::Approx)) if !has_start => {
            return Err(MdError::MissingStart {
                variable: name(),
                reason: "its initial is exact or approx",
            })
        }
        (_, Some(Initial::Calculated)) if has_start => {
            return Err(MdError::ForbiddenStart {
                variable: name(),
                reason: "its initial is calculated (explicitly or by default)",
            })
        }
        _ => {}
    }
    Ok(())
}

/// The attributes of the variable's type: finite start and nominal (and no NaN bound),
/// ordered bounds around the start, a nonzero nominal, valid unit and string texts.
fn check_type_attributes(var: &ScalarVariable) -> Result<(), MdError> {
    let name = || var.name.clone();
    match &var.var_type {
        VariableType::Real(r) => {
            for (attribute, value, finite) in [
                ("start", r.start, true),
                ("nominal", r.nominal, true),
                ("min", r.min, false),
                ("max", r.max, false),
            ] {
                if let Some(v) = value {
                    if v.is_nan() || (finite && v.is_infinite()) {
                        return Err(MdError::NonFinite {
                            variable: name(),
                            attribute,
                            value: v,
                        });
                    }
                }
            }
            check_bounds(&var.name, r.min, r.max, r.start)?;
            if let Some(n) = r.nominal {
                if n == 0.0 {
                    return Err(MdError::OutOfBounds {
                        variable: name(),
                        reason: "nominal must be nonzero".into(),
                    });
                }
            }
            if let Some(unit) = &r.unit {
                check_text(&format!("variable {:?}/unit", var.name), unit, false)?;
            }
        }
        VariableType::Integer(i) => {
            check_bounds(&var.name, i.min, i.max, i.start)?;
        }
        VariableType::Boolean(_) => {}
        VariableType::String(s) => {
            if let Some(st) = &s.start {
                check_text(&format!("variable {:?}/start", var.name), st, true)?;
            }
        }
    }
    Ok(())
}

fn check_bounds<T: PartialOrd + std::fmt::Debug + Copy>(
    name: &str,
    min: Option<T>,
    max: Option<T>,
    start: Option<T>,
) -> Result<(), MdError> {
    let err = |reason: String| MdError::OutOfBounds {
        variable: name.to_string(),
        reason,
    };
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            return Err(err(format!("min = {lo:?} exceeds max = {hi:?}")));
        }
    }
    if let Some(s) = start {
        if let Some(lo) = min {
            if s < lo {
                return Err(err(format!("start = {s:?} is below min = {lo:?}")));
            }
        }
        if let Some(hi) = max {
            if s > hi {
                return Err(err(format!("start = {s:?} is above max = {hi:?}")));
            }
        }
    }
    Ok(())
}

/// Rejects characters XML 1.0 cannot carry (C0 controls other than tab/LF/CR, U+FFFE/FFFF),
/// and in names/identifiers (`multiline == false`) also tab, LF and CR, which attribute-value
/// normalization would turn into spaces.
fn check_text(field: &str, value: &str, multiline: bool) -> Result<(), MdError> {
    for c in value.chars() {
        let code = c as u32;
        let legal_ws = matches!(c, '\t' | '\n' | '\r');
        let bad = (code < 0x20 && !(multiline && legal_ws)) || code == 0xFFFE || code == 0xFFFF;
        if bad {
            return Err(MdError::IllegalCharacter {
                field: field.to_string(),
                value: value.to_string(),
                code,
            });
        }
    }
    Ok(())
}

/// Checks a name against the `structured` naming convention of FMI 2.0 §2.2.9:
///
/// ```text
/// name       = identifier | "der(" identifier ["," unsignedInteger] ")"
/// identifier = B-name [arrayIndices] {"." B-name [arrayIndices]}
/// B-name     = nondigit {digit | nondigit} | Q-name
/// Q-name     = "'" (Q-char | escape) {Q-char | escape} "'"
/// arrayIndices = "[" unsignedInteger {"," unsignedInteger} "]"
/// ```
///
/// `nondigit` is `_` or an ASCII letter; `Q-char` any printable character except `'` and
/// `\`; `escape` one of `\' \" \? \\ \a \b \f \n \r \t \v`. No whitespace is
/// allowed inside `[...]` (as in fmpy's rendering of the same grammar).
pub fn check_structured_name(name: &str) -> Result<(), String> {
    let s = name.as_bytes();
    if let Some(inner) = name.strip_prefix("der(").and_then(|r| r.strip_suffix(')')) {
        let (ident, order) = match inner.rfind(',') {
            Some(p) if !inner[p..].contains(['\'', ']']) => (&inner[..p], Some(&inner[p + 1..])),
            _ => (inner, None),
        };
        if let Some(o) = order {
            let o = o.trim();
            if o.is_empty() || !o.bytes().all(|b| b.is_ascii_digit()) {
                return Err(format!("derivative order {o:?} is not an unsigned integer"));
            }
        }
        return check_identifier(ident.as_bytes());
    }
    check_identifier(s)
}

fn check_identifier(s: &[u8]) -> Result<(), String> {
    let mut i = 0;
    loop {
        // B-name
        if i >= s.len() {
            return Err("empty name component".into());
        }
        if s[i] == b'\'' {
            i += 1;
            let start = i;
            loop {
                match s.get(i) {
                    None => return Err("unterminated quoted name".into()),
                    Some(b'\'') => break,
                    Some(b'\\') => {
                        match s.get(i + 1) {
                            Some(
                                b'\'' | b'"' | b'?' | b'\\' | b'a' | b'b' | b'f' | b'n' | b'r'
                                | b't' | b'v',
                            ) => {}
                            _ => return Err("invalid escape in quoted name".into()),
                        }
                        i += 2;
                    }
                    Some(&b) if b < 0x20 => {
                        return Err("control character in quoted name".into());
                    }
                    Some(_) => i += 1,
                }
            }
            if i == start {
                return Err("empty quoted name".into());
            }
            i += 1;
        } else {
            if !(s[i] == b'_' || s[i].is_ascii_alphabetic()) {
                return Err(format!(
                    "a name component must start with a letter or '_', found {:?}",
                    s[i] as char
                ));
            }
            while i < s.len() && (s[i] == b'_' || s[i].is_ascii_alphanumeric()) {
                i += 1;
            }
        }
        // [arrayIndices]
        if i < s.len() && s[i] == b'[' {
            i += 1;
            loop {
                let start = i;
                while i < s.len() && s[i].is_ascii_digit() {
                    i += 1;
                }
                if i == start {
                    return Err("array index is not an unsigned integer".into());
                }
                match s.get(i) {
                    Some(b',') => i += 1,
                    Some(b']') => {
                        i += 1;
                        break;
                    }
                    _ => return Err("unterminated array index".into()),
                }
            }
        }
        match s.get(i) {
            None => return Ok(()),
            Some(b'.') => i += 1,
            Some(&b) => return Err(format!("unexpected character {:?}", b as char)),
        }
    }
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c == '_' || c.is_ascii_alphabetic())
        && chars.all(|c| c == '_' || c.is_ascii_alphanumeric())
}

impl ModelDescription {
    /// Checks the whole description against FMI 2.0 (see the module docs for the rules);
    /// returns the first violation found. Does not check the GUID (see
    /// [`ModelDescription::check_guid`]).
    pub fn validate(&self) -> Result<(), MdError> {
        if self.fmi_version != "2.0" {
            return Err(MdError::UnsupportedFmiVersion {
                found: self.fmi_version.clone(),
            });
        }
        if self.model_name.is_empty() {
            return Err(MdError::EmptyField { field: "modelName" });
        }
        if self.guid.is_empty() {
            return Err(MdError::EmptyField { field: "guid" });
        }
        for (field, value) in [
            ("modelName", Some(&self.model_name)),
            ("guid", Some(&self.guid)),
            ("description", self.description.as_ref()),
            ("author", self.author.as_ref()),
            ("version", self.version.as_ref()),
            ("copyright", self.copyright.as_ref()),
            ("license", self.license.as_ref()),
            ("generationTool", self.generation_tool.as_ref()),
            (
                "generationDateAndTime",
                self.generation_date_and_time.as_ref(),
            ),
        ] {
            if let Some(v) = value {
                check_text(field, v, field == "description" || field == "license")?;
            }
        }
        if self.model_exchange.is_none() && self.co_simulation.is_none() {
            return Err(MdError::NoInterface);
        }
        for id in [
            self.model_exchange.as_ref().map(|m| &m.model_identifier),
            self.co_simulation.as_ref().map(|c| &c.model_identifier),
        ]
        .into_iter()
        .flatten()
        {
            if id.is_empty() {
                return Err(MdError::EmptyField {
                    field: "modelIdentifier",
                });
            }
            if !is_c_identifier(id) {
                return Err(MdError::InvalidModelIdentifier {
                    identifier: id.clone(),
                });
            }
        }
        self.validate_definitions()?;
        self.validate_variables()?;
        self.validate_structure()
    }

    fn validate_definitions(&self) -> Result<(), MdError> {
        let mut seen = HashSet::new();
        for u in &self.unit_definitions {
            check_text("Unit/name", &u.name, false)?;
            if !seen.insert(u.name.as_str()) {
                return Err(MdError::DuplicateDefinition {
                    kind: "Unit",
                    name: u.name.clone(),
                });
            }
            if let Some(b) = &u.base_unit {
                for (attr, v) in [("factor", b.factor), ("offset", b.offset)] {
                    if let Some(v) = v {
                        if !v.is_finite() || (attr == "factor" && v == 0.0) {
                            return Err(MdError::NonFinite {
                                variable: format!("Unit {:?}", u.name),
                                attribute: attr,
                                value: v,
                            });
                        }
                    }
                }
            }
        }
        let mut seen = HashSet::new();
        for t in &self.type_definitions {
            check_text("SimpleType/name", &t.name, false)?;
            if !seen.insert(t.name.as_str()) {
                return Err(MdError::DuplicateDefinition {
                    kind: "SimpleType",
                    name: t.name.clone(),
                });
            }
            let label = format!("SimpleType {:?}", t.name);
            if let Some(unit) = &t.unit {
                if !self.unit_definitions.iter().any(|u| &u.name == unit) {
                    return Err(MdError::UndefinedUnit {
                        variable: label,
                        unit: unit.clone(),
                    });
                }
            }
            check_bounds(&label, t.min, t.max, None)?;
        }
        let mut seen = HashSet::new();
        for c in &self.log_categories {
            check_text("Category/name", &c.name, false)?;
            if !seen.insert(c.name.as_str()) {
                return Err(MdError::DuplicateDefinition {
                    kind: "Category",
                    name: c.name.clone(),
                });
            }
        }
        if let Some(e) = &self.default_experiment {
            let bad = |reason: String| MdError::InvalidDefaultExperiment { reason };
            for (attr, v) in [
                ("startTime", e.start_time),
                ("stopTime", e.stop_time),
                ("tolerance", e.tolerance),
                ("stepSize", e.step_size),
            ] {
                if let Some(v) = v {
                    if !v.is_finite() {
                        return Err(bad(format!("{attr} = {v} is not finite")));
                    }
                }
            }
            if let (Some(t0), Some(t1)) = (e.start_time, e.stop_time) {
                if t1 < t0 {
                    return Err(bad(format!(
                        "stopTime = {t1:?} is before startTime = {t0:?}"
                    )));
                }
            }
            if let Some(h) = e.step_size {
                if h <= 0.0 {
                    return Err(bad(format!("stepSize = {h:?} must be positive")));
                }
            }
            if let Some(tol) = e.tolerance {
                if tol <= 0.0 {
                    return Err(bad(format!("tolerance = {tol:?} must be positive")));
                }
            }
        }
        Ok(())
    }

    fn validate_variables(&self) -> Result<(), MdError> {
        let structured = self.variable_naming_convention == Some(NamingConvention::Structured);
        let mut names: HashMap<&str, usize> = HashMap::new();
        let mut vrs: HashMap<(crate::BaseType, u32), &str> = HashMap::new();
        let mut independent: Option<&str> = None;
        let count = self.model_variables.len();
        for (i, var) in self.model_variables.iter().enumerate() {
            if var.name.is_empty() {
                return Err(MdError::InvalidName {
                    name: String::new(),
                    reason: format!("variable {} has an empty name", i + 1),
                });
            }
            if let Some(&first) = names.get(var.name.as_str()) {
                return Err(MdError::DuplicateName {
                    name: var.name.clone(),
                    first,
                    second: i + 1,
                });
            }
            names.insert(&var.name, i + 1);
            if structured {
                check_structured_name(&var.name).map_err(|reason| MdError::InvalidName {
                    name: var.name.clone(),
                    reason,
                })?;
            }
            let key = (var.var_type.base_type(), var.value_reference);
            if let Some(first) = vrs.get(&key) {
                return Err(MdError::DuplicateValueReference {
                    base_type: key.0,
                    value_reference: key.1,
                    first: first.to_string(),
                    second: var.name.clone(),
                });
            }
            vrs.insert(key, &var.name);
            validate_variable(var)?;
            if var.effective_causality() == Causality::Independent {
                if let Some(first) = independent {
                    return Err(MdError::MultipleIndependent {
                        first: first.to_string(),
                        second: var.name.clone(),
                    });
                }
                independent = Some(&var.name);
            }
            if let VariableType::Real(r) = &var.var_type {
                let unit = r.unit.as_ref().or_else(|| {
                    r.declared_type.as_ref().and_then(|t| {
                        self.type_definitions
                            .iter()
                            .find(|s| &s.name == t)?
                            .unit
                            .as_ref()
                    })
                });
                if let Some(t) = &r.declared_type {
                    if !self.type_definitions.iter().any(|s| &s.name == t) {
                        return Err(MdError::UndefinedDeclaredType {
                            variable: var.name.clone(),
                            declared_type: t.clone(),
                        });
                    }
                }
                if let Some(unit) = unit {
                    if !self.unit_definitions.iter().any(|u| &u.name == unit) {
                        return Err(MdError::UndefinedUnit {
                            variable: var.name.clone(),
                            unit: unit.clone(),
                        });
                    }
                }
                if let Some(d) = r.derivative {
                    let bad = |reason| MdError::InvalidDerivative {
                        variable: var.name.clone(),
                        derivative: d,
                        reason,
                    };
                    if d == 0 || d > count {
                        return Err(bad("index out of range"));
                    }
                    if d == i + 1 {
                        return Err(bad("a variable cannot be its own derivative"));
                    }
                    let state = &self.model_variables[d - 1];
                    if state.as_real().is_none() {
                        return Err(bad("the state must be a Real"));
                    }
                    if var.effective_variability() != Variability::Continuous
                        || state.effective_variability() != Variability::Continuous
                    {
                        return Err(bad("state and derivative must both be continuous"));
                    }
                }
            }
        }
        Ok(())
    }

    /// Indices (1-based) of the continuous states: targets of `derivative` attributes.
    fn state_indices(&self) -> HashSet<usize> {
        self.model_variables
            .iter()
            .filter_map(|v| v.as_real()?.derivative)
            .collect()
    }

    fn validate_structure(&self) -> Result<(), MdError> {
        let ms = &self.model_structure;
        self.check_exact_list(
            StructureList::Outputs,
            &ms.outputs,
            |v| v.effective_causality() == Causality::Output,
            "its causality is not output",
            "every variable with causality output must be listed",
        )?;
        self.check_exact_list(
            StructureList::Derivatives,
            &ms.derivatives,
            |v| v.as_real().and_then(|r| r.derivative).is_some(),
            "it has no derivative attribute",
            "every state derivative must be listed",
        )?;
        self.check_initial_unknowns()?;
        let states = self.state_indices();
        for (list, unknowns) in [
            (StructureList::Outputs, &ms.outputs),
            (StructureList::Derivatives, &ms.derivatives),
            (StructureList::InitialUnknowns, &ms.initial_unknowns),
        ] {
            for u in unknowns {
                self.check_dependencies(list, u, &states)?;
            }
        }
        Ok(())
    }

    /// `unknowns` (the list `list`) holds exactly the variables `belongs` selects: each
    /// entry a valid index of one (`not_one` says why an entry is not), each such
    /// variable listed (`missing` says why it must be).
    fn check_exact_list(
        &self,
        list: StructureList,
        unknowns: &[Unknown],
        belongs: impl Fn(&ScalarVariable) -> bool,
        not_one: &'static str,
        missing: &'static str,
    ) -> Result<(), MdError> {
        let mut listed = HashSet::new();
        for u in unknowns {
            self.check_unknown_index(list, u, &mut listed)?;
            if !belongs(&self.model_variables[u.index - 1]) {
                return Err(self.wrong(list, u.index, not_one));
            }
        }
        for (i, v) in self.model_variables.iter().enumerate() {
            if belongs(v) && !listed.contains(&(i + 1)) {
                return Err(MdError::MissingUnknown {
                    list,
                    index: i + 1,
                    variable: v.name.clone(),
                    reason: missing,
                });
            }
        }
        Ok(())
    }

    /// `InitialUnknowns`: the set the standard prescribes, ascending.
    fn check_initial_unknowns(&self) -> Result<(), MdError> {
        let list = StructureList::InitialUnknowns;
        let expected = self.expected_initial_unknowns();
        let mut listed = HashSet::new();
        let mut previous = 0;
        for u in &self.model_structure.initial_unknowns {
            self.check_unknown_index(list, u, &mut listed)?;
            if u.index < previous {
                return Err(MdError::UnsortedUnknowns {
                    list,
                    previous,
                    index: u.index,
                });
            }
            previous = u.index;
            if !expected.contains(&u.index) {
                return Err(self.wrong(
                    list,
                    u.index,
                    "only outputs, calculated parameters, states and derivatives whose initial \
                     is approx or calculated are initial unknowns",
                ));
            }
        }
        for &index in &expected {
            if !listed.contains(&index) {
                return Err(MdError::MissingUnknown {
                    list,
                    index,
                    variable: self.model_variables[index - 1].name.clone(),
                    reason: "it is an output, calculated parameter, state or derivative whose \
                             initial is approx or calculated",
                });
            }
        }
        Ok(())
    }

    /// Whether the variable of 1-based index `j` is a known of the unknowns in `list`,
    /// and the rule it was judged by: inputs and the independent variable always; beside
    /// them, in initialization mode the variables with initial exact, in a step the
    /// continuous states (`states`, from `state_indices`).
    fn is_known(
        &self,
        list: StructureList,
        j: usize,
        states: &HashSet<usize>,
    ) -> (bool, &'static str) {
        let v = &self.model_variables[j - 1];
        let input = matches!(
            v.effective_causality(),
            Causality::Input | Causality::Independent
        );
        if list == StructureList::InitialUnknowns {
            (
                input || effective_initial(v) == Some(Initial::Exact),
                "in initialization mode the knowns are inputs, the independent variable and \
                 variables with initial exact",
            )
        } else {
            (
                input || states.contains(&j),
                "the knowns are inputs, continuous states and the independent variable",
            )
        }
    }

    /// The `dependencies` and `dependenciesKind` of one unknown of `list`: indices in
    /// range, none twice, each a known, one kind per dependency, and in `InitialUnknowns`
    /// only the kinds the standard allows there (`states`: the continuous states).
    fn check_dependencies(
        &self,
        list: StructureList,
        u: &Unknown,
        states: &HashSet<usize>,
    ) -> Result<(), MdError> {
        let count = self.model_variables.len();
        let name = self.model_variables[u.index - 1].name.clone();
        let Some(deps) = &u.dependencies else {
            if u.dependencies_kind.is_some() {
                return Err(MdError::InvalidDependenciesKind {
                    list,
                    variable: name,
                    reason: "dependenciesKind is given without dependencies".into(),
                });
            }
            return Ok(());
        };
        let mut seen = HashSet::new();
        for &d in deps {
            let bad = |reason: String| MdError::InvalidDependency {
                list,
                variable: name.clone(),
                dependency: d,
                reason,
            };
            if d == 0 || d > count {
                return Err(bad(format!("out of range 1..={count}")));
            }
            if !seen.insert(d) {
                return Err(bad("listed twice".into()));
            }
            let (known, what) = self.is_known(list, d, states);
            if !known {
                return Err(bad(format!(
                    "{:?} is not a known: {what}",
                    self.model_variables[d - 1].name
                )));
            }
        }
        let Some(kinds) = &u.dependencies_kind else {
            return Ok(());
        };
        if kinds.len() != deps.len() {
            return Err(MdError::InvalidDependenciesKind {
                list,
                variable: name,
                reason: format!(
                    "{} dependencies but {} dependenciesKind entries",
                    deps.len(),
                    kinds.len()
                ),
            });
        }
        if list == StructureList::InitialUnknowns {
            if let Some(&kind) = kinds
                .iter()
                .find(|k| !matches!(k, DependencyKind::Dependent | DependencyKind::Constant))
            {
                return Err(MdError::IllegalDependencyKind {
                    list,
                    variable: name,
                    kind,
                });
            }
        }
        Ok(())
    }

    /// The 1-based indices that FMI 2.0 §2.2.8 requires in `InitialUnknowns`, ascending.
    pub fn expected_initial_unknowns(&self) -> Vec<usize> {
        let mut set = std::collections::BTreeSet::new();
        let approx_or_calc = |v: &ScalarVariable| {
            matches!(
                effective_initial(v),
                Some(Initial::Approx | Initial::Calculated)
            )
        };
        for (i, v) in self.model_variables.iter().enumerate() {
            let c = v.effective_causality();
            if (c == Causality::Output && approx_or_calc(v)) || c == Causality::CalculatedParameter
            {
                set.insert(i + 1);
            }
            if let Some(state) = v.as_real().and_then(|r| r.derivative) {
                if approx_or_calc(v) {
                    set.insert(i + 1);
                }
                if state >= 1
                    && state <= self.model_variables.len()
                    && approx_or_calc(&self.model_variables[state - 1])
                {
                    set.insert(state);
                }
            }
        }
        set.into_iter().collect()
    }

    fn check_unknown_index(
        &self,
        list: StructureList,
        u: &Unknown,
        listed: &mut HashSet<usize>,
    ) -> Result<(), MdError> {
        let count = self.model_variables.len();
        if u.index == 0 || u.index > count {
            return Err(MdError::IndexOutOfRange {
                list,
                index: u.index,
                count,
            });
        }
        if !listed.insert(u.index) {
            return Err(MdError::DuplicateUnknown {
                list,
                index: u.index,
                variable: self.model_variables[u.index - 1].name.clone(),
            });
        }
        Ok(())
    }

    fn wrong(&self, list: StructureList, index: usize, reason: &'static str) -> MdError {
        MdError::WrongUnknown {
            list,
            index,
            variable: self.model_variables[index - 1].name.clone(),
            reason,
        }
    }
}
