//! [`ModelDescriptionBuilder`]: assemble a description, derive its `ModelStructure`, set the
//! content GUID and validate, in one `build()`.
//!
//! ```
//! use modeldescription::{BaseUnit, ModelDescriptionBuilder, ScalarVariable, StructureList, Unit};
//! let mut b = ModelDescriptionBuilder::new("Gain", "Gain");
//! b.generation_tool("doc example");
//! b.co_simulation_mut().can_handle_variable_communication_step_size = Some(true);
//! b.unit(Unit::si("V", BaseUnit { kg: 1, m: 2, s: -3, a: -1, ..Default::default() }));
//! let u = b.add_array("u", 2, 0, ScalarVariable::real("", 0).input().start(0.0).unit("V"));
//! let y = b.add_variable(ScalarVariable::real("y", 2).output().unit("V"));
//! b.dependencies(StructureList::Outputs, y, u.clone(), None);
//! let md = b.build().unwrap();
//! assert_eq!(md.value_reference("u[2]"), Some(1));
//! assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![1, 2]));
//! assert!(md.to_xml_string().contains(r#"<Unknown index="3" dependencies="1 2"/>"#));
//! ```

use std::collections::BTreeMap;

use crate::error::{MdError, StructureList};
use crate::types::*;

type Deps = (Vec<usize>, Option<Vec<DependencyKind>>);

/// Builds a validated [`ModelDescription`] with a content-derived GUID.
///
/// Defaults: `fmiVersion="2.0"`, `variableNamingConvention="structured"`,
/// `numberOfEventIndicators="0"`, a `CoSimulation` element with the given model identifier
/// and every capability absent (false), no generation date (so the output is reproducible).
///
/// Unless [`Self::model_structure`] overrides it, `build()` derives `ModelStructure` as the
/// standard prescribes: every output (in variable order), every state derivative, and the
/// initial unknowns of FMI 2.0 §2.2.8 — each depending on all knowns unless dependencies
/// were declared with [`Self::dependencies`].
#[derive(Debug, Clone)]
pub struct ModelDescriptionBuilder {
    md: ModelDescription,
    explicit_structure: Option<ModelStructure>,
    deps: BTreeMap<(StructureList, usize), Deps>,
}

impl ModelDescriptionBuilder {
    /// A builder for a Co-Simulation FMU named `model_name` whose binary and C symbol
    /// prefix is `model_identifier`.
    pub fn new(model_name: impl Into<String>, model_identifier: impl Into<String>) -> Self {
        Self {
            md: ModelDescription {
                fmi_version: "2.0".into(),
                model_name: model_name.into(),
                variable_naming_convention: Some(NamingConvention::Structured),
                number_of_event_indicators: Some(0),
                co_simulation: Some(CoSimulation::new(model_identifier)),
                ..ModelDescription::default()
            },
            explicit_structure: None,
            deps: BTreeMap::new(),
        }
    }

    /// Sets `description`.
    pub fn description(&mut self, text: impl Into<String>) -> &mut Self {
        self.md.description = Some(text.into());
        self
    }

    /// Sets `author`.
    pub fn author(&mut self, text: impl Into<String>) -> &mut Self {
        self.md.author = Some(text.into());
        self
    }

    /// Sets `version`.
    pub fn version(&mut self, text: impl Into<String>) -> &mut Self {
        self.md.version = Some(text.into());
        self
    }

    /// Sets `copyright`.
    pub fn copyright(&mut self, text: impl Into<String>) -> &mut Self {
        self.md.copyright = Some(text.into());
        self
    }

    /// Sets `license`.
    pub fn license(&mut self, text: impl Into<String>) -> &mut Self {
        self.md.license = Some(text.into());
        self
    }

    /// Sets `generationTool`.
    pub fn generation_tool(&mut self, text: impl Into<String>) -> &mut Self {
        self.md.generation_tool = Some(text.into());
        self
    }

    /// Sets `generationDateAndTime` (an `xs:dateTime` such as `2026-01-01T00:00:00Z`);
    /// it does not enter the GUID. Leave unset for byte-identical output across runs.
    pub fn generation_date_and_time(&mut self, text: impl Into<String>) -> &mut Self {
        self.md.generation_date_and_time = Some(text.into());
        self
    }

    /// Sets `variableNamingConvention` (default structured).
    pub fn naming_convention(&mut self, c: NamingConvention) -> &mut Self {
        self.md.variable_naming_convention = Some(c);
        self
    }

    /// The Co-Simulation capabilities, to set flags such as `can_handle_variable_communication_step_size`.
    pub fn co_simulation_mut(&mut self) -> &mut CoSimulation {
        self.md
            .co_simulation
            .get_or_insert_with(CoSimulation::default)
    }

    /// The Model Exchange capabilities, created (with this FMU's model identifier and
    /// every flag absent) on first use: a description with this element offers Model
    /// Exchange beside Co-Simulation.
    pub fn model_exchange_mut(&mut self) -> &mut ModelExchange {
        let id = self
            .md
            .co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone())
            .unwrap_or_default();
        self.md.model_exchange.get_or_insert_with(|| ModelExchange {
            model_identifier: id,
            ..ModelExchange::default()
        })
    }

    /// Adds a `UnitDefinitions/Unit`.
    pub fn unit(&mut self, unit: Unit) -> &mut Self {
        self.md.unit_definitions.push(unit);
        self
    }

    /// Adds a `TypeDefinitions/SimpleType`.
    pub fn simple_type(&mut self, t: SimpleType) -> &mut Self {
        self.md.type_definitions.push(t);
        self
    }

    /// Adds a `LogCategories/Category`.
    pub fn log_category(
        &mut self,
        name: impl Into<String>,
        description: impl Into<String>,
    ) -> &mut Self {
        self.md.log_categories.push(LogCategory {
            name: name.into(),
            description: Some(description.into()),
        });
        self
    }

    /// Sets `DefaultExperiment`.
    pub fn default_experiment(&mut self, e: DefaultExperiment) -> &mut Self {
        self.md.default_experiment = Some(e);
        self
    }

    /// Appends a variable; returns its 1-based `ModelVariables` index (what `ModelStructure`
    /// and `derivative` refer to).
    pub fn add_variable(&mut self, var: ScalarVariable) -> usize {
        self.md.model_variables.push(var);
        self.md.model_variables.len()
    }

    /// Appends the FMI array `base[1] .. base[n]` as copies of `template` (whose name and
    /// value reference are replaced) with value references `first_vr .. first_vr + n - 1`;
    /// returns their 1-based indices.
    pub fn add_array(
        &mut self,
        base: &str,
        n: usize,
        first_vr: u32,
        template: ScalarVariable,
    ) -> Vec<usize> {
        array_names(base, n)
            .into_iter()
            .zip(first_vr..)
            .map(|(name, vr)| {
                let mut v = template.clone();
                v.name = name;
                v.value_reference = vr;
                self.add_variable(v)
            })
            .collect()
    }

    /// The 1-based `ModelVariables` index the next added variable gets.
    pub fn next_index(&self) -> usize {
        self.md.model_variables.len() + 1
    }

    /// The smallest value reference above all used so far for `base_type` (0 if none).
    pub fn next_value_reference(&self, base_type: BaseType) -> u32 {
        self.md
            .model_variables
            .iter()
            .filter(|v| v.var_type.base_type() == base_type)
            .map(|v| v.value_reference + 1)
            .max()
            .unwrap_or(0)
    }

    /// The 1-based index of the variable called `name`, if added.
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.md.variable_index(name)
    }

    /// Declares that the unknown `index` of `list` (an output, a state derivative or an
    /// initial unknown) depends exactly on the knowns `dependencies` (1-based indices:
    /// inputs, states and the independent variable; for an initial unknown also the
    /// variables with initial exact, e.g. parameters), optionally with kinds.
    pub fn dependencies(
        &mut self,
        list: StructureList,
        index: usize,
        dependencies: Vec<usize>,
        kinds: Option<Vec<DependencyKind>>,
    ) -> &mut Self {
        self.deps.insert((list, index), (dependencies, kinds));
        self
    }

    /// Uses `structure` verbatim instead of deriving it (it is still validated).
    pub fn model_structure(&mut self, structure: ModelStructure) -> &mut Self {
        self.explicit_structure = Some(structure);
        self
    }

    /// Derives the `ModelStructure` (unless given), sets the content GUID and validates.
    pub fn build(&self) -> Result<ModelDescription, MdError> {
        let mut md = self.md.clone();
        md.model_structure = match &self.explicit_structure {
            Some(s) => s.clone(),
            None => self.derive_structure(&md)?,
        };
        md.update_guid();
        md.validate()?;
        Ok(md)
    }

    fn derive_structure(&self, md: &ModelDescription) -> Result<ModelStructure, MdError> {
        let mk = |list: StructureList, index: usize| {
            let mut u = Unknown::new(index);
            if let Some((d, k)) = self.deps.get(&(list, index)) {
                u.dependencies = Some(d.clone());
                u.dependencies_kind = k.clone();
            }
            u
        };
        let vars = &md.model_variables;
        let outputs: Vec<usize> = (1..=vars.len())
            .filter(|&i| vars[i - 1].effective_causality() == Causality::Output)
            .collect();
        let derivatives: Vec<usize> = (1..=vars.len())
            .filter(|&i| vars[i - 1].as_real().and_then(|r| r.derivative).is_some())
            .collect();
        let initial = md.expected_initial_unknowns();
        // Dependencies declared for something that is not in the derived list would be
        // silently dropped: refuse them instead.
        for &(list, index) in self.deps.keys() {
            let members = match list {
                StructureList::Outputs => &outputs,
                StructureList::Derivatives => &derivatives,
                StructureList::InitialUnknowns => &initial,
            };
            if !members.contains(&index) {
                if index == 0 || index > vars.len() {
                    return Err(MdError::IndexOutOfRange {
                        list,
                        index,
                        count: vars.len(),
                    });
                }
                return Err(MdError::WrongUnknown {
                    list,
                    index,
                    variable: vars[index - 1].name.clone(),
                    reason: "dependencies were declared for a variable that is not in this list",
                });
            }
        }
        Ok(ModelStructure {
            outputs: outputs
                .into_iter()
                .map(|i| mk(StructureList::Outputs, i))
                .collect(),
            derivatives: derivatives
                .into_iter()
                .map(|i| mk(StructureList::Derivatives, i))
                .collect(),
            initial_unknowns: initial
                .into_iter()
                .map(|i| mk(StructureList::InitialUnknowns, i))
                .collect(),
        })
    }
}

/// The FMI structured array names `base[1]`, …, `base[n]`.
pub fn array_names(base: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{base}[{i}]")).collect()
}

impl ModelDescription {
    /// The 1-based `ModelVariables` index of the variable called `name`.
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.model_variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| i + 1)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables.iter().find(|v| v.name == name)
    }

    /// The variable at 1-based `index`.
    pub fn variable_at(&self, index: usize) -> Option<&ScalarVariable> {
        index
            .checked_sub(1)
            .and_then(|i| self.model_variables.get(i))
    }

    /// The value reference of the variable called `name`.
    pub fn value_reference(&self, name: &str) -> Option<u32> {
        self.variable(name).map(|v| v.value_reference)
    }

    /// The variables `prefix[1]`, `prefix[2]`, … of causality `c` (defaults applied),
    /// in index order: the inverse of [`array_names`]. Names with another prefix, a
    /// non-numeric index or another causality are not among them.
    pub fn indexed_variables(&self, prefix: &str, c: Causality) -> Vec<&ScalarVariable> {
        let mut found: Vec<(usize, &ScalarVariable)> = self
            .model_variables
            .iter()
            .filter(|v| v.effective_causality() == c)
            .filter_map(|v| {
                let inner = v.name.strip_prefix(prefix)?.strip_prefix('[')?;
                let i = inner.strip_suffix(']')?.parse::<usize>().ok()?;
                Some((i, v))
            })
            .collect();
        found.sort_by_key(|(i, _)| *i);
        found.into_iter().map(|(_, v)| v).collect()
    }

    /// The variables with the given causality (defaults applied), in file order.
    pub fn variables_with_causality(&self, c: Causality) -> Vec<&ScalarVariable> {
        self.model_variables
            .iter()
            .filter(|v| v.effective_causality() == c)
            .collect()
    }

    /// The outputs, in file order.
    pub fn outputs(&self) -> Vec<&ScalarVariable> {
        self.variables_with_causality(Causality::Output)
    }

    /// The inputs, in file order.
    pub fn inputs(&self) -> Vec<&ScalarVariable> {
        self.variables_with_causality(Causality::Input)
    }

    /// The parameters, in file order.
    pub fn parameters(&self) -> Vec<&ScalarVariable> {
        self.variables_with_causality(Causality::Parameter)
    }

    /// The elements `base[1]`, `base[2]`, … of an FMI array, in element order, up to the
    /// first missing element (empty if `base[1]` does not exist).
    pub fn array(&self, base: &str) -> Vec<&ScalarVariable> {
        (1..)
            .map_while(|i| self.variable(&format!("{base}[{i}]")))
            .collect()
    }

    /// The value references of [`Self::array`]`(base)`.
    pub fn array_value_references(&self, base: &str) -> Vec<u32> {
        self.array(base).iter().map(|v| v.value_reference).collect()
    }
}
