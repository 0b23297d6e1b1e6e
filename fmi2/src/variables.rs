//! The variable table the layer checks every fmi2Get/fmi2Set against, built from the
//! model's own [`ModelDescription`] (so what the XML declares is what is enforced).
//!
//! A call reaches the model only if every value reference is a declared variable of the
//! call's base type and, for a set,
//!
//! - the variable may be set in the current state (FMI 2.0 §4.2.4, the table of
//!   fmi2SetXXX): inputs always; tunable parameters always; fixed parameters until
//!   fmi2ExitInitializationMode; any other non-constant variable only before
//!   initialization ends and only if its `initial` is `exact` (or `approx`, in the
//!   Instantiated state); constants, outputs, locals and calculated parameters with
//!   `initial = calculated` never;
//! - every Real is finite, and every Real or Integer lies within the declared `min` and
//!   `max` (both inclusive, FMI 2.0 §2.2.7).
//!
//! If several variables share a value reference (aliases), the first one declared
//! decides.

use std::collections::HashMap;

use modeldescription::validate::effective_initial;
use modeldescription::{BaseType, Causality, Initial, ModelDescription, Variability, VariableType};

use crate::model::ModelError;
use crate::state::State;

/// What the layer needs to know about one variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The variable's name (for messages).
    pub name: String,
    /// Its causality (absent in the XML = local).
    pub causality: Causality,
    /// Its variability (absent = continuous).
    pub variability: Variability,
    /// Its `initial`, with the standard's default applied.
    pub initial: Option<Initial>,
    /// Declared `min` (Real and Integer).
    pub min: Option<f64>,
    /// Declared `max` (Real and Integer).
    pub max: Option<f64>,
}

impl Variable {
    /// Why it may not be set in `state` (None if it may).
    fn not_settable_in(&self, state: State) -> Option<String> {
        if self.variability == Variability::Constant {
            return Some("ever (it is a constant)".into());
        }
        match self.causality {
            Causality::Input => None,
            Causality::Parameter => match (self.variability, state) {
                (Variability::Fixed, State::Instantiated | State::InitializationMode) => None,
                (Variability::Fixed, _) => Some("after initialization (variability fixed)".into()),
                _ => None,
            },
            other => {
                let ok = match state {
                    State::Instantiated => {
                        matches!(self.initial, Some(Initial::Exact | Initial::Approx))
                    }
                    State::InitializationMode => self.initial == Some(Initial::Exact),
                    _ => false,
                };
                (!ok).then(|| format!("(it is {} {other})", article(other)))
            }
        }
    }
}

fn article(c: Causality) -> &'static str {
    match c {
        Causality::Output | Causality::Input | Causality::Independent => "an",
        _ => "a",
    }
}

/// The declared variables of one model, by base type and value reference.
#[derive(Debug, Clone, Default)]
pub struct VariableTable {
    vars: Vec<Variable>,
    index: [HashMap<u32, usize>; 4],
}

fn slot(ty: BaseType) -> usize {
    match ty {
        BaseType::Real => 0,
        BaseType::Integer => 1,
        BaseType::Boolean => 2,
        BaseType::String => 3,
    }
}

impl VariableTable {
    /// The table of `md`'s `ModelVariables`.
    pub fn from_description(md: &ModelDescription) -> Self {
        let mut t = VariableTable::default();
        for v in &md.model_variables {
            let (min, max) = match &v.var_type {
                VariableType::Real(r) => (r.min, r.max),
                VariableType::Integer(i) => (i.min.map(f64::from), i.max.map(f64::from)),
                _ => (None, None),
            };
            let map = &mut t.index[slot(v.var_type.base_type())];
            map.entry(v.value_reference).or_insert(t.vars.len());
            t.vars.push(Variable {
                name: v.name.clone(),
                causality: v.effective_causality(),
                variability: v.effective_variability(),
                initial: effective_initial(v),
                min,
                max,
            });
        }
        t
    }

    /// The variable `vr` of base type `ty`, if declared.
    pub fn get(&self, ty: BaseType, vr: u32) -> Option<&Variable> {
        self.index[slot(ty)].get(&vr).map(|&k| &self.vars[k])
    }

    /// The number of declared variables of base type `ty`.
    pub fn count(&self, ty: BaseType) -> usize {
        self.index[slot(ty)].len()
    }

    fn lookup(&self, ty: BaseType, vr: u32) -> Result<&Variable, ModelError> {
        self.get(ty, vr)
            .ok_or(ModelError::UnknownValueReference { vr, ty })
    }

    /// Checks a get: every vr declared with type `ty`.
    pub fn check_get(&self, ty: BaseType, vrs: &[u32]) -> Result<(), ModelError> {
        for &vr in vrs {
            self.lookup(ty, vr)?;
        }
        Ok(())
    }

    /// Checks a set in `state`: every vr declared with type `ty` and settable now, and
    /// (for Real and Integer) every value within the declared range; `values[i]` is the
    /// value for `vrs[i]` as a double (None for Boolean and String).
    pub fn check_set(
        &self,
        ty: BaseType,
        vrs: &[u32],
        state: State,
        value: impl Fn(usize) -> Option<f64>,
    ) -> Result<(), ModelError> {
        for (i, &vr) in vrs.iter().enumerate() {
            let var = self.lookup(ty, vr)?;
            if let Some(when) = var.not_settable_in(state) {
                return Err(ModelError::NotSettable {
                    name: var.name.clone(),
                    vr,
                    when,
                });
            }
            let Some(v) = value(i) else { continue };
            let bad = |reason: String| ModelError::BadValue {
                name: var.name.clone(),
                value: v.to_string(),
                reason,
            };
            if !v.is_finite() {
                return Err(bad(format!("value for {ty} vr {vr} is not finite")));
            }
            match (var.min, var.max) {
                (Some(lo), Some(hi)) if !(lo..=hi).contains(&v) => {
                    return Err(bad(format!(
                        "must be in [{lo:e}, {hi:e}] (declared min and max)"
                    )))
                }
                (Some(lo), None) if v < lo => {
                    return Err(bad(format!("must be >= {lo:e} (the declared min)")))
                }
                (None, Some(hi)) if v > hi => {
                    return Err(bad(format!("must be <= {hi:e} (the declared max)")))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The variable's name for messages (`vr N` if undeclared).
    pub fn name(&self, ty: BaseType, vr: u32) -> String {
        self.get(ty, vr)
            .map(|v| v.name.clone())
            .unwrap_or_else(|| format!("vr {vr}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use modeldescription::{ModelDescriptionBuilder, ScalarVariable};

    fn table() -> VariableTable {
        let mut b = ModelDescriptionBuilder::new("T", "T");
        b.add_variable(
            ScalarVariable::real("k", 0)
                .fixed_parameter()
                .start(1.0)
                .min(0.5)
                .max(2.0),
        );
        b.add_variable(ScalarVariable::real("g", 1).parameter().start(1.0).min(0.0));
        b.add_variable(ScalarVariable::real("u", 2).input().start(0.0));
        b.add_variable(ScalarVariable::real("y", 3).output());
        b.add_variable(
            ScalarVariable::integer("n", 0)
                .output()
                .variability(Variability::Discrete),
        );
        VariableTable::from_description(&b.build().unwrap())
    }

    fn set(t: &VariableTable, vr: u32, v: f64, s: State) -> Result<(), ModelError> {
        t.check_set(BaseType::Real, &[vr], s, |_| Some(v))
    }

    /// The FMI 2.0 §4.2.4 settability table, one row per causality/variability.
    #[test]
    fn settability_follows_the_standard() {
        let t = table();
        for s in [State::Instantiated, State::InitializationMode] {
            assert!(set(&t, 0, 1.0, s).is_ok());
        }
        assert!(matches!(
            set(&t, 0, 1.0, State::StepComplete),
            Err(ModelError::NotSettable { when, .. }) if when.contains("after initialization")
        ));
        for s in [
            State::Instantiated,
            State::InitializationMode,
            State::StepComplete,
        ] {
            assert!(set(&t, 1, 3.0, s).is_ok(), "tunable in {s}");
            assert!(set(&t, 2, -7.0, s).is_ok(), "input in {s}");
            assert!(matches!(
                set(&t, 3, 1.0, s),
                Err(ModelError::NotSettable { when, .. }) if when == "(it is an output)"
            ));
        }
        assert!(matches!(
            t.check_set(BaseType::Integer, &[0], State::StepComplete, |_| Some(1.0)),
            Err(ModelError::NotSettable { .. })
        ));
        assert!(matches!(
            t.check_get(BaseType::Boolean, &[0]),
            Err(ModelError::UnknownValueReference {
                vr: 0,
                ty: BaseType::Boolean
            })
        ));
        assert!(t.check_get(BaseType::Real, &[0, 1, 2, 3]).is_ok());
        assert_eq!(t.count(BaseType::Real), 4);
    }

    /// Declared bounds are inclusive; values outside, and non-finite values, are refused
    /// naming the variable.
    #[test]
    fn bounds_are_inclusive() {
        let t = table();
        let s = State::Instantiated;
        for ok in [0.5, 1.0, 2.0] {
            assert!(set(&t, 0, ok, s).is_ok(), "{ok}");
        }
        for bad in [0.5 - 1e-16, 2.0 + 4.5e-16, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(set(&t, 0, bad, s), Err(ModelError::BadValue { name, .. }) if name == "k"),
                "{bad}"
            );
        }
        assert!(set(&t, 1, 0.0, s).is_ok());
        assert!(set(&t, 1, -1e-300, s).is_err());
        assert!(set(&t, 2, 1e308, s).is_ok());
    }
}
