//! FMI 3.0 `modelDescription.xml`: the element tree, a deterministic writer, a reader,
//! the standard's rules, the instantiation token, and the conversion of an FMI 2.0
//! description into its 3.0 form with arrays.
//!
//! # What differs from 2.0 (as far as this crate models it)
//! * The root carries `instantiationToken` instead of `guid`, and no
//!   `numberOfEventIndicators` (event indicators are listed in `ModelStructure`).
//! * Variables are typed elements (`<Float64>`, `<Int32>`, `<Boolean>`, …) with one
//!   value reference each, unique across all types; an array variable has one
//!   `<Dimension>` child per dimension, each with a fixed `start` size or the
//!   `valueReference` of a structural parameter, and its `start` holds the elements in
//!   row-major order (or one value for all).
//! * Exactly one variable is the independent variable (Float, continuous, no start).
//! * `derivative` names the value reference of the state, and `ModelStructure` lists
//!   `Output`, `ContinuousStateDerivative` and `InitialUnknown` by value reference.
//!
//! # Rules checked by [`ModelDescription3::validate`] (FMI 3.0 §2.4)
//! * names unique and non-empty, value references unique;
//! * exactly one independent variable: a Float, continuous, without `start` and
//!   `initial`;
//! * the causality × variability × initial table of FMI 2.0 §2.2.7 (unchanged in 3.0
//!   for the causalities both have); a structural parameter is fixed or tunable, an
//!   unsigned or signed integer, with a `start`; only Float variables are continuous;
//! * `start` required for inputs, parameters, structural parameters, constants and
//!   initial exact/approx, forbidden for initial calculated and the independent
//!   variable; for an array, one value or one per element (when the sizes are fixed);
//! * every `Dimension` has exactly one of `start` (> 0) and `valueReference`, which names
//!   a structural parameter or constant of integer type;
//! * `unit` names a defined unit; `derivative` the value reference of a continuous Float
//!   variable, not the variable itself;
//! * `Output` lists exactly the outputs, `ContinuousStateDerivative` exactly the
//!   variables with `derivative`, `InitialUnknown` exactly the outputs, continuous states
//!   and derivatives with initial approx or calculated and the calculated parameters, and
//!   every dependency is a declared value reference;
//! * `DefaultExperiment`: start < stop, tolerance and step size > 0.

use std::collections::{BTreeSet, HashMap, HashSet};

use crate::error::ReadError;
use crate::read::{
    enum_attr, no_children, parse_root, read_default_experiment, read_log_categories, read_units,
    unexpected, Attrs, Node, RootAttributes,
};
use crate::types::{copy_texts, set_texts, text_fields};
use crate::types::{
    Causality, DefaultExperiment, DependencyKind, Initial, LogCategory, NamingConvention, Unit,
    Variability, VariableType,
};
use crate::validate::classify;
use crate::write::{
    document, root_element, unknown_element, write_default_experiment, write_log_categories,
    write_model_structure, write_model_variables, write_units, El, Out,
};

/// The root element of an FMI 3.0 model description.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelDescription3 {
    /// `fmiVersion`, `"3.0"` for files this crate writes.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `instantiationToken`: checked by the FMU at instantiation (the 2.0 GUID's role).
    pub instantiation_token: String,
    /// `description`.
    pub description: Option<String>,
    /// `author`.
    pub author: Option<String>,
    /// `version`.
    pub version: Option<String>,
    /// `copyright`.
    pub copyright: Option<String>,
    /// `license`.
    pub license: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `generationDateAndTime` (not part of the token).
    pub generation_date_and_time: Option<String>,
    /// `variableNamingConvention`.
    pub variable_naming_convention: Option<NamingConvention>,
    /// `ModelExchange`, if offered.
    pub model_exchange: Option<ModelExchange3>,
    /// `CoSimulation`, if offered.
    pub co_simulation: Option<CoSimulation3>,
    /// `UnitDefinitions` (the 2.0 element is unchanged).
    pub unit_definitions: Vec<Unit>,
    /// `LogCategories`.
    pub log_categories: Vec<LogCategory>,
    /// `DefaultExperiment`.
    pub default_experiment: Option<DefaultExperiment>,
    /// `ModelVariables`.
    pub model_variables: Vec<Variable3>,
    /// `ModelStructure`.
    pub model_structure: ModelStructure3,
}

/// The attributes both interface elements share (`fmi3InterfaceType`); `None` = not
/// written (false).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Interface3 {
    /// `modelIdentifier`: the shared library's file stem.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: Option<bool>,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    /// `canGetAndSetFMUState`.
    pub can_get_and_set_fmu_state: Option<bool>,
    /// `canSerializeFMUState`.
    pub can_serialize_fmu_state: Option<bool>,
    /// `providesDirectionalDerivatives`.
    pub provides_directional_derivatives: Option<bool>,
    /// `providesAdjointDerivatives`.
    pub provides_adjoint_derivatives: Option<bool>,
    /// `providesPerElementDependencies`.
    pub provides_per_element_dependencies: Option<bool>,
}

/// `ModelExchange` (FMI 3.0 §3.4).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelExchange3 {
    /// The shared attributes.
    pub interface: Interface3,
    /// `needsCompletedIntegratorStep`.
    pub needs_completed_integrator_step: Option<bool>,
    /// `providesEvaluateDiscreteStates`.
    pub provides_evaluate_discrete_states: Option<bool>,
}

/// `CoSimulation` (FMI 3.0 §4.4).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CoSimulation3 {
    /// The shared attributes.
    pub interface: Interface3,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: Option<bool>,
    /// `fixedInternalStepSize`.
    pub fixed_internal_step_size: Option<f64>,
    /// `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: Option<u32>,
    /// `recommendedIntermediateInputSmoothness`.
    pub recommended_intermediate_input_smoothness: Option<i32>,
    /// `providesIntermediateUpdate`.
    pub provides_intermediate_update: Option<bool>,
    /// `mightReturnEarlyFromDoStep`.
    pub might_return_early_from_do_step: Option<bool>,
    /// `canReturnEarlyAfterIntermediateUpdate`.
    pub can_return_early_after_intermediate_update: Option<bool>,
    /// `hasEventMode`.
    pub has_event_mode: Option<bool>,
    /// `providesEvaluateDiscreteStates`.
    pub provides_evaluate_discrete_states: Option<bool>,
}

/// Calls `$callback!(Float32, Float64, …, String)`: the names of the FMI 3.0 variable
/// types this crate models, in the schema's order. [`Type3`] is defined from this list,
/// and so can any other enum that names the same types (the FMI 3.0 get/set functions'
/// value types), so that the list is written once.
#[macro_export]
macro_rules! with_fmi3_types {
    ($callback:ident) => {
        $callback!(
            Float32, Float64, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Boolean,
            String
        );
    };
}

/// [`Type3`] with its list of values and element names, from the names of the types.
macro_rules! define_type3 {
    ($($t:ident),*) => {
        /// The type element of an FMI 3.0 variable.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Type3 {
            $(#[doc = concat!("`", stringify!($t), "`.")] $t,)*
        }

        impl Type3 {
            /// Every type, in the schema's order.
            pub const ALL: [Type3; 12] = [$(Type3::$t),*];

            /// The element name.
            pub fn as_str(self) -> &'static str {
                match self {
                    $(Type3::$t => stringify!($t),)*
                }
            }
        }
    };
}
with_fmi3_types!(define_type3);

impl Type3 {
    /// The type of an element name.
    pub fn parse(s: &str) -> Option<Type3> {
        Type3::ALL.into_iter().find(|t| t.as_str() == s)
    }

    /// Float32 or Float64.
    pub fn is_float(self) -> bool {
        matches!(self, Type3::Float32 | Type3::Float64)
    }

    /// One of the eight integer types.
    pub fn is_integer(self) -> bool {
        !self.is_float() && !matches!(self, Type3::Boolean | Type3::String)
    }
}

/// A `start` value list (one value, or the elements of an array in row-major order).
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// Float and integer values (integers are written without a fraction).
    Numbers(Vec<f64>),
    /// Boolean values.
    Booleans(Vec<bool>),
    /// String values (written as `<Start value=…/>` children).
    Strings(Vec<String>),
}

impl Start {
    /// The number of values.
    pub fn len(&self) -> usize {
        match self {
            Start::Numbers(v) => v.len(),
            Start::Booleans(v) => v.len(),
            Start::Strings(v) => v.len(),
        }
    }

    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One `Dimension` of an array variable: a fixed size or a structural parameter's vr.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dimension {
    /// `start`: the fixed size.
    pub start: Option<u64>,
    /// `valueReference`: the structural parameter that holds the size.
    pub value_reference: Option<u32>,
}

impl Dimension {
    /// A dimension of fixed size `n`.
    pub fn fixed(n: u64) -> Self {
        Dimension {
            start: Some(n),
            value_reference: None,
        }
    }
}

/// One FMI 3.0 variable (scalar, or an array with [`Variable3::dimensions`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Variable3 {
    /// The type element.
    pub ty: Type3,
    /// `name`.
    pub name: String,
    /// `valueReference`, unique across all variables.
    pub value_reference: u32,
    /// `description`.
    pub description: Option<String>,
    /// `causality` (absent = local).
    pub causality: Option<Causality>,
    /// `structuralParameter` causality (FMI 3.0 only): overrides [`Self::causality`].
    pub structural_parameter: bool,
    /// `variability` (absent = continuous for Float, discrete otherwise).
    pub variability: Option<Variability>,
    /// `initial`.
    pub initial: Option<Initial>,
    /// `unit` (Float only).
    pub unit: Option<String>,
    /// `min`.
    pub min: Option<f64>,
    /// `max`.
    pub max: Option<f64>,
    /// `nominal` (Float only).
    pub nominal: Option<f64>,
    /// `start`.
    pub start: Option<Start>,
    /// `derivative`: value reference of the state this variable is the derivative of.
    pub derivative: Option<u32>,
    /// `Dimension` children (empty for a scalar).
    pub dimensions: Vec<Dimension>,
}

impl Variable3 {
    /// A local scalar of type `ty` with every optional attribute absent.
    pub fn new(ty: Type3, name: impl Into<String>, value_reference: u32) -> Self {
        Variable3 {
            ty,
            name: name.into(),
            value_reference,
            description: None,
            causality: None,
            structural_parameter: false,
            variability: None,
            initial: None,
            unit: None,
            min: None,
            max: None,
            nominal: None,
            start: None,
            derivative: None,
            dimensions: Vec::new(),
        }
    }

    /// The causality with the default applied; structural parameters count as
    /// parameters in the causality table.
    pub fn effective_causality(&self) -> Causality {
        if self.structural_parameter {
            Causality::Parameter
        } else {
            self.causality.unwrap_or(Causality::Local)
        }
    }

    /// The variability with the default applied (continuous for Float, discrete
    /// otherwise).
    pub fn effective_variability(&self) -> Variability {
        self.variability.unwrap_or(if self.ty.is_float() {
            Variability::Continuous
        } else {
            Variability::Discrete
        })
    }

    /// The `initial` with the standard's default applied (None where none applies).
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial.or_else(|| {
            classify(self.effective_causality(), self.effective_variability())
                .ok()?
                .default_initial()
        })
    }

    /// The number of elements when every dimension has a fixed size (1 for a scalar).
    pub fn fixed_len(&self) -> Option<u64> {
        self.dimensions.iter().map(|d| d.start).product()
    }
}

/// One `Output`, `ContinuousStateDerivative` or `InitialUnknown` element.
#[derive(Debug, Clone, PartialEq)]
pub struct Unknown3 {
    /// `valueReference` of the unknown.
    pub value_reference: u32,
    /// `dependencies` (value references); `None` = depends on all knowns.
    pub dependencies: Option<Vec<u32>>,
    /// `dependenciesKind`, one per dependency.
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

impl Unknown3 {
    /// An unknown depending on all knowns.
    pub fn new(value_reference: u32) -> Self {
        Unknown3 {
            value_reference,
            dependencies: None,
            dependencies_kind: None,
        }
    }
}

/// `ModelStructure` (FMI 3.0 §2.4.8).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelStructure3 {
    /// `Output`: exactly the outputs, in variable order.
    pub outputs: Vec<Unknown3>,
    /// `ContinuousStateDerivative`: exactly the variables with `derivative`.
    pub continuous_state_derivatives: Vec<Unknown3>,
    /// `InitialUnknown`.
    pub initial_unknowns: Vec<Unknown3>,
    /// `EventIndicator`.
    pub event_indicators: Vec<Unknown3>,
}

/// A violation of an FMI 3.0 rule (see the module doc), naming the variable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("FMI 3.0 modelDescription: {subject}: {reason}")]
pub struct Md3Error {
    /// The element or variable concerned.
    pub subject: String,
    /// What is wrong.
    pub reason: String,
}

fn err(subject: impl Into<String>, reason: impl Into<String>) -> Md3Error {
    Md3Error {
        subject: subject.into(),
        reason: reason.into(),
    }
}

// ---------------------------------------------------------------------------------
// Writing

/// The interface element `name` with the attributes both interfaces have in FMI 3.0.
fn write_interface(name: &'static str, i: &Interface3) -> El {
    El::interface(name, &i.model_identifier, i.needs_execution_tool)
        .ob(
            "canBeInstantiatedOnlyOncePerProcess",
            i.can_be_instantiated_only_once_per_process,
        )
        .ob("canGetAndSetFMUState", i.can_get_and_set_fmu_state)
        .ob("canSerializeFMUState", i.can_serialize_fmu_state)
        .ob(
            "providesDirectionalDerivatives",
            i.provides_directional_derivatives,
        )
        .ob("providesAdjointDerivatives", i.provides_adjoint_derivatives)
        .ob(
            "providesPerElementDependencies",
            i.provides_per_element_dependencies,
        )
}

fn number_str(ty: Type3, v: f64) -> String {
    if ty.is_float() {
        crate::format_real(v)
    } else {
        format!("{}", v as i128)
    }
}

fn start_attr(ty: Type3, s: &Start) -> Option<String> {
    match s {
        Start::Numbers(v) => Some(
            v.iter()
                .map(|&x| number_str(ty, x))
                .collect::<Vec<_>>()
                .join(" "),
        ),
        Start::Booleans(v) => Some(
            v.iter()
                .map(|&b| if b { "true" } else { "false" })
                .collect::<Vec<_>>()
                .join(" "),
        ),
        Start::Strings(_) => None,
    }
}

/// The `ModelExchange` and `CoSimulation` elements of the interfaces offered.
fn write_interfaces3(out: &mut Out, me: Option<&ModelExchange3>, cs: Option<&CoSimulation3>) {
    if let Some(me) = me {
        out.empty(
            write_interface("ModelExchange", &me.interface)
                .ob(
                    "needsCompletedIntegratorStep",
                    me.needs_completed_integrator_step,
                )
                .ob(
                    "providesEvaluateDiscreteStates",
                    me.provides_evaluate_discrete_states,
                ),
        );
    }
    if let Some(cs) = cs {
        out.empty(
            write_interface("CoSimulation", &cs.interface)
                .ob(
                    "canHandleVariableCommunicationStepSize",
                    cs.can_handle_variable_communication_step_size,
                )
                .of("fixedInternalStepSize", cs.fixed_internal_step_size)
                .od("maxOutputDerivativeOrder", cs.max_output_derivative_order)
                .od(
                    "recommendedIntermediateInputSmoothness",
                    cs.recommended_intermediate_input_smoothness,
                )
                .ob(
                    "providesIntermediateUpdate",
                    cs.provides_intermediate_update,
                )
                .ob(
                    "mightReturnEarlyFromDoStep",
                    cs.might_return_early_from_do_step,
                )
                .ob(
                    "canReturnEarlyAfterIntermediateUpdate",
                    cs.can_return_early_after_intermediate_update,
                )
                .ob("hasEventMode", cs.has_event_mode)
                .ob(
                    "providesEvaluateDiscreteStates",
                    cs.provides_evaluate_discrete_states,
                ),
        );
    }
}

/// One variable: its element with the attributes its type has, and its `Start` and
/// `Dimension` children.
fn write_variable3(out: &mut Out, v: &Variable3) {
    let causality = if v.structural_parameter {
        Some("structuralParameter".to_string())
    } else {
        v.causality.map(|c| c.as_str().to_string())
    };
    let mut el = El::new(v.ty.as_str())
        .s("name", &v.name)
        .s("valueReference", &v.value_reference.to_string())
        .os("description", &v.description)
        .os("causality", &causality)
        .od("variability", v.variability)
        .os("unit", &v.unit);
    el = match v.ty {
        t if t.is_float() => el
            .of("min", v.min)
            .of("max", v.max)
            .of("nominal", v.nominal),
        t if t.is_integer() => el
            .os("min", &v.min.map(|x| number_str(t, x)))
            .os("max", &v.max.map(|x| number_str(t, x))),
        _ => el,
    };
    el = el
        .od("initial", v.initial)
        .os("start", &v.start.as_ref().and_then(|s| start_attr(v.ty, s)))
        .od("derivative", v.derivative);
    let strings = match &v.start {
        Some(Start::Strings(s)) => s.as_slice(),
        _ => &[],
    };
    if v.dimensions.is_empty() && strings.is_empty() {
        out.empty(el);
        return;
    }
    out.open(&el);
    for s in strings {
        out.empty(El::new("Start").s("value", s));
    }
    for d in &v.dimensions {
        out.empty(
            El::new("Dimension")
                .od("start", d.start)
                .od("valueReference", d.value_reference),
        );
    }
    out.close(v.ty.as_str());
}

/// The `ModelStructure` element (empty when it lists nothing).
fn write_structure3(out: &mut Out, ms: &ModelStructure3) {
    let is_empty = ms.outputs.is_empty()
        && ms.continuous_state_derivatives.is_empty()
        && ms.initial_unknowns.is_empty()
        && ms.event_indicators.is_empty();
    write_model_structure(out, is_empty, |out| {
        unknowns3(out, "Output", &ms.outputs);
        unknowns3(
            out,
            "ContinuousStateDerivative",
            &ms.continuous_state_derivatives,
        );
        unknowns3(out, "InitialUnknown", &ms.initial_unknowns);
        unknowns3(out, "EventIndicator", &ms.event_indicators);
    });
}

fn unknowns3(out: &mut Out, name: &'static str, list: &[Unknown3]) {
    for u in list {
        out.empty(unknown_element(
            El::new(name).s("valueReference", &u.value_reference.to_string()),
            u.dependencies.as_deref(),
            u.dependencies_kind.as_deref(),
        ));
    }
}

impl ModelDescription3 {
    /// The description as a UTF-8 document in the schema's element order (the same
    /// escaping and round-trippable reals as the 2.0 writer).
    pub fn to_xml_string(&self) -> String {
        String::from_utf8(self.to_xml_bytes()).expect("the writer emits UTF-8 only")
    }

    /// [`Self::to_xml_string`] as bytes.
    pub fn to_xml_bytes(&self) -> Vec<u8> {
        let root = root_element(
            &self.fmi_version,
            &self.model_name,
            ("instantiationToken", &self.instantiation_token),
            text_fields!(self),
            self.variable_naming_convention,
        );
        document(&root, |out| {
            write_interfaces3(
                out,
                self.model_exchange.as_ref(),
                self.co_simulation.as_ref(),
            );
            write_units(out, &self.unit_definitions);
            write_log_categories(out, &self.log_categories);
            write_default_experiment(out, &self.default_experiment);
            write_model_variables(out, &self.model_variables, write_variable3);
            write_structure3(out, &self.model_structure);
        })
    }

    /// The token this content implies: the SHA-256 of the document with the token
    /// blanked and no generation date, formatted as the 2.0 GUID is (see [`crate::guid`]).
    pub fn compute_instantiation_token(&self) -> String {
        let mut canonical = self.clone();
        canonical.instantiation_token.clear();
        canonical.generation_date_and_time = None;
        crate::guid::format_digest(&canonical.to_xml_bytes())
    }

    /// Sets the token to [`Self::compute_instantiation_token`].
    pub fn update_instantiation_token(&mut self) {
        self.instantiation_token = self.compute_instantiation_token();
    }

    /// The variable with value reference `vr`.
    pub fn variable_by_vr(&self, vr: u32) -> Option<&Variable3> {
        self.model_variables
            .iter()
            .find(|v| v.value_reference == vr)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable3> {
        self.model_variables.iter().find(|v| v.name == name)
    }
}

// ---------------------------------------------------------------------------------
// Reading

fn parse_list<T>(
    a: &mut Attrs<'_>,
    key: &'static str,
    parse: impl Fn(&str) -> Option<T>,
) -> Result<Option<Vec<T>>, ReadError> {
    a.parsed(key, "a space-separated list", |s| {
        s.split_whitespace().map(&parse).collect::<Option<Vec<T>>>()
    })
}

fn read_interface(a: &mut Attrs<'_>) -> Result<Interface3, ReadError> {
    Ok(Interface3 {
        model_identifier: a.required("modelIdentifier")?,
        needs_execution_tool: a.boolean("needsExecutionTool")?,
        can_be_instantiated_only_once_per_process: a
            .boolean("canBeInstantiatedOnlyOncePerProcess")?,
        can_get_and_set_fmu_state: a.boolean("canGetAndSetFMUState")?,
        can_serialize_fmu_state: a.boolean("canSerializeFMUState")?,
        provides_directional_derivatives: a.boolean("providesDirectionalDerivatives")?,
        provides_adjoint_derivatives: a.boolean("providesAdjointDerivatives")?,
        provides_per_element_dependencies: a.boolean("providesPerElementDependencies")?,
    })
}

/// `ModelExchange` (at `path`).
fn read_model_exchange3(node: &Node, path: String) -> Result<ModelExchange3, ReadError> {
    let mut a = Attrs::new(node, path)?;
    let me = ModelExchange3 {
        interface: read_interface(&mut a)?,
        needs_completed_integrator_step: a.boolean("needsCompletedIntegratorStep")?,
        provides_evaluate_discrete_states: a.boolean("providesEvaluateDiscreteStates")?,
    };
    a.finish()?;
    Ok(me)
}

/// `CoSimulation` (at `path`).
fn read_co_simulation3(node: &Node, path: String) -> Result<CoSimulation3, ReadError> {
    let mut a = Attrs::new(node, path)?;
    let cs = CoSimulation3 {
        interface: read_interface(&mut a)?,
        can_handle_variable_communication_step_size: a
            .boolean("canHandleVariableCommunicationStepSize")?,
        fixed_internal_step_size: a.real("fixedInternalStepSize")?,
        max_output_derivative_order: a.uint("maxOutputDerivativeOrder")?,
        recommended_intermediate_input_smoothness: a.parsed(
            "recommendedIntermediateInputSmoothness",
            "an integer",
            |s| s.parse().ok(),
        )?,
        provides_intermediate_update: a.boolean("providesIntermediateUpdate")?,
        might_return_early_from_do_step: a.boolean("mightReturnEarlyFromDoStep")?,
        can_return_early_after_intermediate_update: a
            .boolean("canReturnEarlyAfterIntermediateUpdate")?,
        has_event_mode: a.boolean("hasEventMode")?,
        provides_evaluate_discrete_states: a.boolean("providesEvaluateDiscreteStates")?,
    };
    a.finish()?;
    Ok(cs)
}

fn read_variable3(node: &Node, path: &str) -> Result<Variable3, ReadError> {
    let ty = Type3::parse(&node.name).ok_or_else(|| unexpected(node, path))?;
    let mut a = Attrs::new(node, format!("{path}/{}", node.name))?;
    let name = a.required("name")?;
    a.element = format!("{path}/{} {name:?}", node.name);
    let vpath = a.element.clone();
    let value_reference = a
        .uint("valueReference")?
        .ok_or(ReadError::MissingAttribute {
            element: vpath.clone(),
            attribute: "valueReference",
        })?;
    let mut v = Variable3::new(ty, name, value_reference);
    v.description = a.string("description");
    match a.raw("causality") {
        Some("structuralParameter") => v.structural_parameter = true,
        Some(c) => {
            v.causality = Some(
                Causality::parse(c)
                    .ok_or_else(|| a.invalid("causality", c, "an FMI 3.0 causality"))?,
            )
        }
        None => {}
    }
    v.variability = enum_attr(&mut a, "variability", "a variability", Variability::parse)?;
    v.initial = enum_attr(
        &mut a,
        "initial",
        "exact, approx or calculated",
        Initial::parse,
    )?;
    v.unit = a.string("unit");
    let number = |s: &str| crate::read::parse_real(s);
    v.min = a.parsed("min", "a number", number)?;
    v.max = a.parsed("max", "a number", number)?;
    v.nominal = a.real("nominal")?;
    v.derivative = a.uint("derivative")?;
    v.start = match ty {
        Type3::Boolean => parse_list(&mut a, "start", |s| match s {
            "true" | "1" => Some(true),
            "false" | "0" => Some(false),
            _ => None,
        })?
        .map(Start::Booleans),
        Type3::String => None,
        _ => parse_list(&mut a, "start", number)?.map(Start::Numbers),
    };
    a.finish()?;
    let mut strings = Vec::new();
    for c in &node.children {
        match c.name.as_str() {
            "Dimension" => {
                no_children(c, &vpath)?;
                let mut d = Attrs::new(c, format!("{vpath}/Dimension"))?;
                v.dimensions.push(Dimension {
                    start: d.parsed("start", "an unsigned integer", |s| s.parse().ok())?,
                    value_reference: d.uint("valueReference")?,
                });
                d.finish()?;
            }
            "Start" if ty == Type3::String => {
                let mut d = Attrs::new(c, format!("{vpath}/Start"))?;
                strings.push(d.required("value")?);
                d.finish()?;
            }
            "Alias" | "Annotations" => {}
            _ => return Err(unexpected(c, &vpath)),
        }
    }
    if ty == Type3::String && !strings.is_empty() {
        v.start = Some(Start::Strings(strings));
    }
    Ok(v)
}

fn read_structure3(node: &Node, path: &str) -> Result<ModelStructure3, ReadError> {
    let mut ms = ModelStructure3::default();
    for c in &node.children {
        let list = match c.name.as_str() {
            "Output" => &mut ms.outputs,
            "ContinuousStateDerivative" => &mut ms.continuous_state_derivatives,
            "InitialUnknown" => &mut ms.initial_unknowns,
            "EventIndicator" => &mut ms.event_indicators,
            _ => return Err(unexpected(c, path)),
        };
        let mut a = Attrs::new(c, format!("{path}/{}", c.name))?;
        let vr = a
            .uint("valueReference")?
            .ok_or(ReadError::MissingAttribute {
                element: format!("{path}/{}", c.name),
                attribute: "valueReference",
            })?;
        let dependencies = parse_list(&mut a, "dependencies", |s| s.parse().ok())?;
        let dependencies_kind = parse_list(&mut a, "dependenciesKind", DependencyKind::parse)?;
        a.finish()?;
        list.push(Unknown3 {
            value_reference: vr,
            dependencies,
            dependencies_kind,
        });
    }
    Ok(ms)
}

impl ModelDescription3 {
    /// Parses an FMI 3.0 `modelDescription.xml` (the elements this module models;
    /// annotations skipped). The result is not validated: see [`Self::validate`].
    pub fn from_xml_str(xml: &str) -> Result<Self, ReadError> {
        let root = parse_root(xml)?;
        let path = "fmiModelDescription";
        let mut a = Attrs::new(&root, path.to_string())?;
        let shared = RootAttributes::read(&mut a, "instantiationToken")?;
        a.finish()?;
        let mut md = ModelDescription3 {
            fmi_version: shared.fmi_version,
            model_name: shared.model_name,
            instantiation_token: shared.identity,
            variable_naming_convention: shared.variable_naming_convention,
            ..ModelDescription3::default()
        };
        set_texts(text_fields!(md, mut), shared.texts);
        for c in &root.children {
            let cpath = format!("{path}/{}", c.name);
            match c.name.as_str() {
                "ModelExchange" => md.model_exchange = Some(read_model_exchange3(c, cpath)?),
                "CoSimulation" => md.co_simulation = Some(read_co_simulation3(c, cpath)?),
                "UnitDefinitions" => md.unit_definitions = read_units(c, &cpath)?,
                "LogCategories" => md.log_categories = read_log_categories(c, &cpath)?,
                "DefaultExperiment" => {
                    md.default_experiment = Some(read_default_experiment(c, &cpath)?)
                }
                "ModelVariables" => {
                    for v in &c.children {
                        md.model_variables.push(read_variable3(v, &cpath)?);
                    }
                }
                "ModelStructure" => md.model_structure = read_structure3(c, &cpath)?,
                "VendorAnnotations" | "Annotations" => {}
                _ => return Err(unexpected(c, path)),
            }
        }
        Ok(md)
    }
}

// ---------------------------------------------------------------------------------
// Validation

impl ModelDescription3 {
    /// Checks the FMI 3.0 rules listed in the module doc.
    pub fn validate(&self) -> Result<(), Md3Error> {
        if !self.fmi_version.starts_with("3.") {
            return Err(err(
                "fmiVersion",
                format!("{:?} is not 3.x", self.fmi_version),
            ));
        }
        if self.model_name.is_empty() || self.instantiation_token.is_empty() {
            return Err(err(
                "fmiModelDescription",
                "modelName and instantiationToken are required",
            ));
        }
        if self.model_exchange.is_none() && self.co_simulation.is_none() {
            return Err(err(
                "fmiModelDescription",
                "neither ModelExchange nor CoSimulation",
            ));
        }
        for i in self
            .model_exchange
            .iter()
            .map(|m| &m.interface)
            .chain(self.co_simulation.iter().map(|c| &c.interface))
        {
            if i.model_identifier.is_empty()
                || !i
                    .model_identifier
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                return Err(err(
                    "modelIdentifier",
                    format!("{:?} is not a C identifier", i.model_identifier),
                ));
            }
        }
        let mut names = HashSet::new();
        let mut by_vr: HashMap<u32, &Variable3> = HashMap::new();
        for v in &self.model_variables {
            if v.name.is_empty() || !names.insert(v.name.as_str()) {
                return Err(err(&v.name, "variable names must be non-empty and unique"));
            }
            if by_vr.insert(v.value_reference, v).is_some() {
                return Err(err(
                    &v.name,
                    format!("value reference {} is used twice", v.value_reference),
                ));
            }
        }
        let independent: Vec<&Variable3> = self
            .model_variables
            .iter()
            .filter(|v| v.effective_causality() == Causality::Independent)
            .collect();
        if independent.len() != 1 {
            return Err(err(
                "ModelVariables",
                format!(
                    "{} independent variables, exactly one required",
                    independent.len()
                ),
            ));
        }
        for v in &self.model_variables {
            self.validate_variable(v, &by_vr)?;
        }
        self.validate_structure(&by_vr)?;
        if let Some(e) = &self.default_experiment {
            if let (Some(a), Some(b)) = (e.start_time, e.stop_time) {
                if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
                    return Err(err("DefaultExperiment", "startTime must be < stopTime"));
                }
            }
            for (what, x) in [("tolerance", e.tolerance), ("stepSize", e.step_size)] {
                if let Some(x) = x {
                    if !(x > 0.0 && x.is_finite()) {
                        return Err(err("DefaultExperiment", format!("{what} must be > 0")));
                    }
                }
            }
        }
        Ok(())
    }

    /// The rules for one variable, group by group (the first broken rule is reported).
    fn validate_variable(
        &self,
        v: &Variable3,
        by_vr: &HashMap<u32, &Variable3>,
    ) -> Result<(), Md3Error> {
        check_kind(v)?;
        check_start_presence(v)?;
        check_independent(v)?;
        check_dimensions(v, by_vr)?;
        if let Some(s) = &v.start {
            check_start_values(v, s)?;
        }
        if let (Some(lo), Some(hi)) = (v.min, v.max) {
            if lo > hi {
                return Err(err(&v.name, "min > max"));
            }
        }
        if let Some(u) = &v.unit {
            if !v.ty.is_float() {
                return Err(err(&v.name, "only Float variables have a unit"));
            }
            if !self.unit_definitions.iter().any(|d| &d.name == u) {
                return Err(err(&v.name, format!("unit {u:?} is not defined")));
            }
        }
        check_derivative(v, by_vr)
    }

    /// The value references FMI 3.0 requires in `InitialUnknown`, in variable order.
    pub fn expected_initial_unknowns(&self) -> Vec<u32> {
        let states: HashSet<u32> = self
            .model_variables
            .iter()
            .filter_map(|v| v.derivative)
            .collect();
        self.model_variables
            .iter()
            .filter(|v| {
                let approx_or_calc = matches!(
                    v.effective_initial(),
                    Some(Initial::Approx | Initial::Calculated)
                );
                let c = v.effective_causality();
                (c == Causality::Output && approx_or_calc)
                    || c == Causality::CalculatedParameter
                    || ((v.derivative.is_some() || states.contains(&v.value_reference))
                        && approx_or_calc)
            })
            .map(|v| v.value_reference)
            .collect()
    }

    fn validate_structure(&self, by_vr: &HashMap<u32, &Variable3>) -> Result<(), Md3Error> {
        let ms = &self.model_structure;
        let vrs_of = |f: &dyn Fn(&Variable3) -> bool| -> Vec<u32> {
            self.model_variables
                .iter()
                .filter(|v| f(v))
                .map(|v| v.value_reference)
                .collect()
        };
        let lists: [(&str, &[Unknown3], Vec<u32>); 3] = [
            (
                "Output",
                &ms.outputs,
                vrs_of(&|v| v.effective_causality() == Causality::Output),
            ),
            (
                "ContinuousStateDerivative",
                &ms.continuous_state_derivatives,
                vrs_of(&|v| v.derivative.is_some()),
            ),
            (
                "InitialUnknown",
                &ms.initial_unknowns,
                self.expected_initial_unknowns(),
            ),
        ];
        for (name, list, expected) in lists {
            let listed: Vec<u32> = list.iter().map(|u| u.value_reference).collect();
            let a: BTreeSet<u32> = listed.iter().copied().collect();
            let b: BTreeSet<u32> = expected.iter().copied().collect();
            if a.len() != listed.len() {
                return Err(err(
                    format!("ModelStructure/{name}"),
                    "a variable is listed twice",
                ));
            }
            if a != b {
                return Err(err(
                    format!("ModelStructure/{name}"),
                    format!("lists value references {a:?}, the variables require {b:?}"),
                ));
            }
            for u in list {
                if let Some(d) = &u.dependencies {
                    if let Some(x) = d.iter().find(|x| !by_vr.contains_key(x)) {
                        return Err(err(
                            format!("ModelStructure/{name} {}", u.value_reference),
                            format!("dependency {x} is not a value reference"),
                        ));
                    }
                    if u.dependencies_kind
                        .as_ref()
                        .is_some_and(|k| k.len() != d.len())
                    {
                        return Err(err(
                            format!("ModelStructure/{name} {}", u.value_reference),
                            "dependenciesKind and dependencies differ in length",
                        ));
                    }
                } else if u.dependencies_kind.is_some() {
                    return Err(err(
                        format!("ModelStructure/{name} {}", u.value_reference),
                        "dependenciesKind without dependencies",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Causality, variability and initial: a combination of the causality table, only
/// Float variables continuous, a structural parameter fixed or tunable.
fn check_kind(v: &Variable3) -> Result<(), Md3Error> {
    let causality = v.effective_causality();
    let variability = v.effective_variability();
    let case = classify(causality, variability).map_err(|r| err(&v.name, r.to_string()))?;
    if variability == Variability::Continuous && !v.ty.is_float() {
        return Err(err(
            &v.name,
            format!("a {} variable cannot be continuous", v.ty.as_str()),
        ));
    }
    if v.structural_parameter && !matches!(variability, Variability::Fixed | Variability::Tunable) {
        return Err(err(&v.name, "a structural parameter is fixed or tunable"));
    }
    if let Some(i) = v.initial {
        if !case.allowed_initials().contains(&i) {
            return Err(err(
                &v.name,
                format!("initial=\"{i}\" is not allowed for {causality}/{variability}"),
            ));
        }
    }
    Ok(())
}

/// A `start` where the causality, variability or initial requires one, none where they
/// forbid it.
fn check_start_presence(v: &Variable3) -> Result<(), Md3Error> {
    let causality = v.effective_causality();
    let initial = v.effective_initial();
    let needs_start = matches!(causality, Causality::Input | Causality::Parameter)
        || v.effective_variability() == Variability::Constant
        || matches!(initial, Some(Initial::Exact | Initial::Approx));
    let forbids_start = causality == Causality::Independent || initial == Some(Initial::Calculated);
    match (&v.start, needs_start, forbids_start) {
        (None, true, _) => Err(err(&v.name, "a start value is required")),
        (Some(_), _, true) => Err(err(&v.name, "a start value is not allowed")),
        _ => Ok(()),
    }
}

/// The independent variable is a continuous Float scalar without `initial`.
fn check_independent(v: &Variable3) -> Result<(), Md3Error> {
    if v.effective_causality() != Causality::Independent {
        return Ok(());
    }
    if !v.ty.is_float()
        || v.effective_variability() != Variability::Continuous
        || v.initial.is_some()
    {
        return Err(err(
            &v.name,
            "the independent variable is a continuous Float without initial",
        ));
    }
    if !v.dimensions.is_empty() {
        return Err(err(&v.name, "the independent variable is a scalar"));
    }
    Ok(())
}

/// Each `Dimension` has a size > 0 or names an integer structural parameter or constant.
fn check_dimensions(v: &Variable3, by_vr: &HashMap<u32, &Variable3>) -> Result<(), Md3Error> {
    let bad = |reason: String| err(&v.name, reason);
    for d in &v.dimensions {
        match (d.start, d.value_reference) {
            (Some(n), None) if n > 0 => {}
            (Some(_), None) => return Err(bad("a Dimension start must be > 0".into())),
            (None, Some(vr)) => {
                let p = by_vr.get(&vr).ok_or_else(|| {
                    bad(format!("Dimension valueReference {vr} is not a variable"))
                })?;
                let structural =
                    p.structural_parameter || p.effective_variability() == Variability::Constant;
                if !structural || !p.ty.is_integer() || !p.dimensions.is_empty() {
                    return Err(bad(format!(
                        "Dimension valueReference {vr} ({}) must be an integer structural \
                         parameter or constant",
                        p.name
                    )));
                }
            }
            _ => {
                return Err(bad(
                    "a Dimension has exactly one of start and valueReference".into(),
                ))
            }
        }
    }
    Ok(())
}

/// The start values `s`: of the variable's type, one or one per element, finite for a
/// Float, within `[min, max]`.
fn check_start_values(v: &Variable3, s: &Start) -> Result<(), Md3Error> {
    let bad = |reason: String| err(&v.name, reason);
    let ok_type = match s {
        Start::Numbers(_) => !matches!(v.ty, Type3::Boolean | Type3::String),
        Start::Booleans(_) => v.ty == Type3::Boolean,
        Start::Strings(_) => v.ty == Type3::String,
    };
    if !ok_type {
        return Err(bad("start values of the wrong type".into()));
    }
    let n = s.len() as u64;
    let fits = match v.fixed_len() {
        _ if v.dimensions.is_empty() => n == 1,
        Some(len) => n == 1 || n == len,
        None => n >= 1,
    };
    if !fits {
        return Err(bad(format!(
            "{n} start values for {} elements",
            v.fixed_len()
                .map_or("a variable number of".into(), |l| l.to_string())
        )));
    }
    if let Start::Numbers(xs) = s {
        if v.ty.is_float() && !xs.iter().all(|x| x.is_finite()) {
            return Err(bad("start values must be finite".into()));
        }
        for &x in xs {
            if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
                return Err(bad(format!("start {x} outside [min, max]")));
            }
        }
    }
    Ok(())
}

/// `derivative` names another variable, and both are continuous Floats of the same
/// dimensions.
fn check_derivative(v: &Variable3, by_vr: &HashMap<u32, &Variable3>) -> Result<(), Md3Error> {
    let Some(d) = v.derivative else {
        return Ok(());
    };
    let bad = |reason: String| err(&v.name, reason);
    let s = by_vr
        .get(&d)
        .ok_or_else(|| bad(format!("derivative {d} is not a value reference")))?;
    if d == v.value_reference {
        return Err(bad("a variable cannot be its own derivative".into()));
    }
    if !v.ty.is_float()
        || !s.ty.is_float()
        || v.effective_variability() != Variability::Continuous
        || s.effective_variability() != Variability::Continuous
    {
        return Err(bad(
            "state and derivative must both be continuous Floats".into()
        ));
    }
    if s.dimensions != v.dimensions {
        return Err(bad(format!(
            "derivative of {} with other dimensions",
            s.name
        )));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------
// Conversion from FMI 2.0

/// An FMI 3.0 description derived from an FMI 2.0 one, with the map from each 3.0
/// variable to the 2.0 scalars it holds (what an FMI 3.0 layer over a model written for
/// 2.0 value references needs).
#[derive(Debug, Clone, PartialEq)]
pub struct Converted {
    /// The 3.0 description (validated, token set).
    pub md: ModelDescription3,
    /// For each 3.0 variable in order: its value reference and the 2.0 value
    /// references of its elements in row-major order (empty for `time`).
    pub elements: Vec<(u32, Vec<u32>)>,
}

/// `base[k]…` → (base + rest, k) for names of the form `<base>[<k>]<rest>`.
fn array_element(name: &str) -> Option<(String, usize)> {
    let open = name.rfind('[')?;
    let close = open + name[open..].find(']')?;
    let k: usize = name[open + 1..close].parse().ok()?;
    Some((format!("{}{}", &name[..open], &name[close + 1..]), k))
}

/// Where the elements of one array have different units (an FMI 3.0 variable has one),
/// the units by element for its description: `element units: N for 1, 3; N.m for 2, 4`
/// (1-based positions, `none` for elements without a unit); None when no element has a
/// unit.
fn element_units(members: &[&crate::ScalarVariable]) -> Option<String> {
    let units: Vec<Option<&str>> = members
        .iter()
        .map(|m| m.as_real().and_then(|r| r.unit.as_deref()))
        .collect();
    if units.iter().all(Option::is_none) {
        return None;
    }
    let mut groups: Vec<(Option<&str>, Vec<String>)> = Vec::new();
    for (k, u) in units.iter().enumerate() {
        match groups.iter_mut().find(|(g, _)| g == u) {
            Some((_, ks)) => ks.push((k + 1).to_string()),
            None => groups.push((*u, vec![(k + 1).to_string()])),
        }
    }
    let parts: Vec<String> = groups
        .iter()
        .map(|(u, ks)| format!("{} for {}", u.unwrap_or("none"), ks.join(", ")))
        .collect();
    Some(format!("element units: {}", parts.join("; ")))
}

/// The value reference of the independent variable `time` in converted descriptions.
pub const TIME_VR: u32 = 0;

/// Converts an FMI 2.0 description into FMI 3.0: variable `time` (independent, vr 0)
/// first, then the 2.0 variables in order, runs `name[1]..name[n]` of equal causality,
/// variability and initial becoming one array `name` with `<Dimension start="n"/>` (a
/// unit or description shared by all elements is kept; differing descriptions are
/// joined, differing units, which one FMI 3.0 variable cannot carry, are listed by
/// element in its description); value references 1, 2, … in that order; Real →
/// Float64, Integer → Int32; `derivative` and `ModelStructure` mapped onto the arrays (an array depends on an
/// array if any element does). Interface flags carry over; adjoint derivatives are
/// offered where directional ones are (the transposed block).
pub fn from_fmi2(md2: &crate::ModelDescription) -> Result<Converted, Md3Error> {
    let vars = &md2.model_variables;
    let groups = array_groups(vars);
    let mut group_of = vec![0usize; vars.len()];
    for (k, g) in groups.iter().enumerate() {
        for &m in &g.members {
            group_of[m] = k;
        }
    }
    let mut md = header_from_fmi2(md2);
    let mut time = Variable3::new(Type3::Float64, "time", TIME_VR);
    time.causality = Some(Causality::Independent);
    time.variability = Some(Variability::Continuous);
    time.description = Some("Simulation time".into());
    md.model_variables.push(time);
    let mut elements = vec![(TIME_VR, Vec::new())];
    for (k, g) in groups.iter().enumerate() {
        let v = group_variable(k, g, vars, &groups, &group_of)?;
        elements.push((
            group_vr(k),
            g.members.iter().map(|&m| vars[m].value_reference).collect(),
        ));
        md.model_variables.push(v);
    }
    // ModelStructure: the 2.0 lists by group, dependencies as the union of the groups.
    let ms = &md2.model_structure;
    md.model_structure = ModelStructure3 {
        outputs: unknowns_by_group(&ms.outputs, &group_of),
        continuous_state_derivatives: unknowns_by_group(&ms.derivatives, &group_of),
        initial_unknowns: unknowns_by_group(&ms.initial_unknowns, &group_of),
        event_indicators: Vec::new(),
    };
    md.update_instantiation_token();
    md.validate()?;
    Ok(Converted { md, elements })
}

/// One 3.0 variable of a conversion: a 2.0 scalar, or the run of elements `x[1]` …
/// `x[n]` of one kind that becomes the array `x`.
struct Group {
    name: String,
    /// 0-based indices of its 2.0 variables.
    members: Vec<usize>,
}

/// The 3.0 value reference of group `k` (0 is `time`).
fn group_vr(k: usize) -> u32 {
    k as u32 + 1
}

/// The 2.0 variables in groups: each run `x[1]`, `x[2]`, … of the same causality,
/// variability, initial and type is one array, every other variable a scalar.
fn array_groups(vars: &[crate::ScalarVariable]) -> Vec<Group> {
    let same_kind = |a: &crate::ScalarVariable, b: &crate::ScalarVariable| {
        a.causality == b.causality
            && a.variability == b.variability
            && a.initial == b.initial
            && a.var_type.base_type() == b.var_type.base_type()
    };
    let mut groups: Vec<Group> = Vec::new();
    let mut i = 0;
    while i < vars.len() {
        let mut g = Group {
            name: vars[i].name.clone(),
            members: vec![i],
        };
        if let Some((base, 1)) = array_element(&vars[i].name) {
            let mut j = i + 1;
            while j < vars.len()
                && array_element(&vars[j].name) == Some((base.clone(), j - i + 1))
                && same_kind(&vars[i], &vars[j])
            {
                j += 1;
            }
            g = Group {
                name: base,
                members: (i..j).collect(),
            };
        }
        i += g.members.len();
        groups.push(g);
    }
    groups
}

/// The 3.0 description's attributes, interfaces and unit definitions from the 2.0
/// description's.
fn header_from_fmi2(md2: &crate::ModelDescription) -> ModelDescription3 {
    let interface = |id: &str, c: &crate::Capabilities| Interface3 {
        model_identifier: id.to_string(),
        needs_execution_tool: None,
        can_be_instantiated_only_once_per_process: c.can_be_instantiated_only_once_per_process,
        can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
        can_serialize_fmu_state: c.can_serialize_fmu_state,
        provides_directional_derivatives: c.provides_directional_derivative,
        provides_adjoint_derivatives: c.provides_directional_derivative,
        provides_per_element_dependencies: None,
    };
    let mut md = ModelDescription3 {
        fmi_version: "3.0".into(),
        model_name: md2.model_name.clone(),
        variable_naming_convention: md2.variable_naming_convention,
        unit_definitions: md2.unit_definitions.clone(),
        log_categories: md2.log_categories.clone(),
        default_experiment: md2.default_experiment.clone(),
        model_exchange: md2.model_exchange.as_ref().map(|me| ModelExchange3 {
            interface: interface(&me.model_identifier, &me.capabilities),
            needs_completed_integrator_step: me.completed_integrator_step_not_needed.map(|n| !n),
            provides_evaluate_discrete_states: None,
        }),
        co_simulation: md2.co_simulation.as_ref().map(|cs| CoSimulation3 {
            interface: interface(&cs.model_identifier, &cs.capabilities),
            can_handle_variable_communication_step_size: cs
                .can_handle_variable_communication_step_size,
            max_output_derivative_order: cs.max_output_derivative_order,
            has_event_mode: Some(false),
            ..CoSimulation3::default()
        }),
        ..ModelDescription3::default()
    };
    copy_texts(text_fields!(md, mut), text_fields!(md2));
    md
}

/// The 3.0 variable of group `k`: type, causality, a description and unit common to
/// its elements (or their list), min/max/nominal where all agree, the start values,
/// the derivative's state array and the dimension.
fn group_variable(
    k: usize,
    g: &Group,
    vars: &[crate::ScalarVariable],
    groups: &[Group],
    group_of: &[usize],
) -> Result<Variable3, Md3Error> {
    let first = &vars[g.members[0]];
    let members: Vec<&crate::ScalarVariable> = g.members.iter().map(|&m| &vars[m]).collect();
    let common = |f: &dyn Fn(&crate::ScalarVariable) -> Option<String>| {
        let v0 = f(first);
        members.iter().all(|m| f(m) == v0).then_some(v0).flatten()
    };
    let ty = match first.var_type.base_type() {
        crate::BaseType::Real => Type3::Float64,
        crate::BaseType::Integer => Type3::Int32,
        crate::BaseType::Boolean => Type3::Boolean,
        crate::BaseType::String => Type3::String,
    };
    let mut v = Variable3::new(ty, &g.name, group_vr(k));
    v.causality = first.causality;
    v.variability = first.variability;
    v.initial = first.initial;
    v.description = common(&|m| m.description.clone()).or_else(|| {
        let mut seen: Vec<String> = Vec::new();
        for m in &members {
            if let Some(d) = &m.description {
                if !seen.contains(d) {
                    seen.push(d.clone());
                }
            }
        }
        (!seen.is_empty()).then(|| seen.join("; "))
    });
    let real = |f: fn(&crate::RealType) -> Option<f64>| {
        let vals: Vec<Option<f64>> = members.iter().map(|m| m.as_real().and_then(f)).collect();
        vals.iter()
            .all(|x| x.map(f64::to_bits) == vals[0].map(f64::to_bits))
            .then_some(vals[0])
            .flatten()
    };
    v.unit = common(&|m| m.as_real().and_then(|r| r.unit.clone()));
    if v.unit.is_none() {
        if let Some(note) = element_units(&members) {
            v.description = Some(match v.description.take() {
                Some(d) => format!("{d} ({note})"),
                None => note,
            });
        }
    }
    v.min = real(|r| r.min);
    v.max = real(|r| r.max);
    v.nominal = real(|r| r.nominal);
    v.start = group_start(&first.var_type, &members);
    if let Some(Start::Numbers(xs)) = &v.start {
        if g.members.len() > 1 && xs.iter().all(|x| x.to_bits() == xs[0].to_bits()) {
            v.start = Some(Start::Numbers(vec![xs[0]]));
        }
    }
    if let Some(d) = first.as_real().and_then(|r| r.derivative) {
        let state_group = group_of[d - 1];
        let aligned = g.members.iter().enumerate().all(|(e, &m)| {
            vars[m].as_real().and_then(|r| r.derivative)
                == groups[state_group].members.get(e).map(|&s| s + 1)
        }) && groups[state_group].members.len() == g.members.len();
        if !aligned {
            return Err(err(
                &g.name,
                "its elements are not the derivatives of one state array, element by element",
            ));
        }
        v.derivative = Some(group_vr(state_group));
    }
    if array_element(&first.name).is_some_and(|(b, _)| b == g.name) {
        v.dimensions = vec![Dimension::fixed(g.members.len() as u64)];
    }
    Ok(v)
}

/// The start values of a group's elements (of the type `ty` of its first), if every
/// element has one.
fn group_start(ty: &VariableType, members: &[&crate::ScalarVariable]) -> Option<Start> {
    match ty {
        VariableType::Real(_) => members
            .iter()
            .map(|m| m.as_real().and_then(|r| r.start))
            .collect::<Option<Vec<f64>>>()
            .map(Start::Numbers),
        VariableType::Integer(_) => members
            .iter()
            .map(|m| match &m.var_type {
                VariableType::Integer(i) => i.start.map(f64::from),
                _ => None,
            })
            .collect::<Option<Vec<f64>>>()
            .map(Start::Numbers),
        VariableType::Boolean(_) => members
            .iter()
            .map(|m| match &m.var_type {
                VariableType::Boolean(b) => b.start,
                _ => None,
            })
            .collect::<Option<Vec<bool>>>()
            .map(Start::Booleans),
        VariableType::String(_) => members
            .iter()
            .map(|m| match &m.var_type {
                VariableType::String(s) => s.start.clone(),
                _ => None,
            })
            .collect::<Option<Vec<String>>>()
            .map(Start::Strings),
    }
}

/// A 2.0 ModelStructure list by group: one entry per group, its dependencies the union
/// of its elements' (unknown when any element's are).
fn unknowns_by_group(list: &[crate::Unknown], group_of: &[usize]) -> Vec<Unknown3> {
    let mut out: Vec<Unknown3> = Vec::new();
    for u in list {
        let g = group_of[u.index - 1];
        let deps: Option<BTreeSet<u32>> = u
            .dependencies
            .as_ref()
            .map(|d| d.iter().map(|&i| group_vr(group_of[i - 1])).collect());
        match out.iter_mut().find(|x| x.value_reference == group_vr(g)) {
            Some(x) => {
                x.dependencies = match (x.dependencies.take(), deps) {
                    (Some(a), Some(b)) => {
                        let s: BTreeSet<u32> = a.into_iter().chain(b).collect();
                        Some(s.into_iter().collect())
                    }
                    _ => None,
                }
            }
            None => out.push(Unknown3 {
                value_reference: group_vr(g),
                dependencies: deps.map(|s| s.into_iter().collect()),
                dependencies_kind: None,
            }),
        }
    }
    out
}

// ---------------------------------------------------------------------------------
// The FMI 2.0 scalar view of a 3.0 description

/// An FMI 3.0 description seen as FMI 2.0 scalars (what an importer written against 2.0
/// names needs): every array `x` of n elements becomes the scalars
/// [`array_names`](crate::array_names)`("x", n)`, so [`crate::ModelDescription::indexed_variables`]
/// finds them as it finds the 2.0 FMU's; scalars keep their names.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarView {
    /// The 2.0 form: one `ScalarVariable` per element, in the 3.0 variable order, with
    /// the value reference k for the k-th scalar (0-based) of all types; `guid` holds
    /// the instantiation token, the interfaces their model identifiers. The
    /// independent variable is left out (2.0 has none) and `ModelStructure` is empty.
    pub md: crate::ModelDescription,
    /// For scalar k: the 3.0 value reference and the 0-based element it is.
    pub elements: Vec<(u32, usize)>,
}

impl ModelDescription3 {
    /// [`Self::from_xml_str`] on bytes (which must be UTF-8).
    pub fn from_xml_bytes(bytes: &[u8]) -> Result<Self, ReadError> {
        Self::from_xml_str(crate::read::utf8(bytes)?)
    }

    /// The 2.0 scalar view of this description (see [`ScalarView`]). An array of more
    /// than one dimension or whose size a structural parameter holds has no 2.0 names
    /// and is refused, naming it.
    pub fn scalar_view(&self) -> Result<ScalarView, Md3Error> {
        let mut md = self.header_to_fmi2();
        let mut elements = Vec::new();
        for v in &self.model_variables {
            if v.effective_causality() == Causality::Independent {
                continue;
            }
            let names = scalar_names(v)?;
            let n = names.len();
            for (k, name) in names.into_iter().enumerate() {
                md.model_variables.push(crate::ScalarVariable {
                    name,
                    value_reference: elements.len() as u32,
                    description: v.description.clone(),
                    causality: Some(v.effective_causality()),
                    variability: Some(v.effective_variability()),
                    initial: v.initial,
                    can_handle_multiple_set_per_time_instant: None,
                    var_type: element_type(v, k, n),
                });
                elements.push((v.value_reference, k));
            }
        }
        Ok(ScalarView { md, elements })
    }

    /// The 2.0 description with this one's attributes, interfaces (their model
    /// identifiers and the flags 2.0 has), units, log categories and experiment, and the
    /// instantiation token as its GUID; no variables yet.
    fn header_to_fmi2(&self) -> crate::ModelDescription {
        use crate::types::{Capabilities, CoSimulation, ModelExchange};
        let caps = |i: &Interface3| Capabilities {
            can_be_instantiated_only_once_per_process: i.can_be_instantiated_only_once_per_process,
            can_get_and_set_fmu_state: i.can_get_and_set_fmu_state,
            can_serialize_fmu_state: i.can_serialize_fmu_state,
            provides_directional_derivative: i.provides_directional_derivatives,
            ..Capabilities::default()
        };
        let mut md = crate::ModelDescription {
            fmi_version: self.fmi_version.clone(),
            model_name: self.model_name.clone(),
            guid: self.instantiation_token.clone(),
            variable_naming_convention: self.variable_naming_convention,
            unit_definitions: self.unit_definitions.clone(),
            log_categories: self.log_categories.clone(),
            default_experiment: self.default_experiment.clone(),
            co_simulation: self.co_simulation.as_ref().map(|cs| CoSimulation {
                model_identifier: cs.interface.model_identifier.clone(),
                capabilities: caps(&cs.interface),
                ..CoSimulation::default()
            }),
            model_exchange: self.model_exchange.as_ref().map(|me| ModelExchange {
                model_identifier: me.interface.model_identifier.clone(),
                capabilities: caps(&me.interface),
                ..ModelExchange::default()
            }),
            ..crate::ModelDescription::default()
        };
        copy_texts(text_fields!(md, mut), text_fields!(self));
        md
    }
}

/// The 2.0 names of a variable's scalars: its name for a scalar, `x[1]` … `x[n]` for a
/// one-dimensional array of fixed size; refused for any other array, naming it.
fn scalar_names(v: &Variable3) -> Result<Vec<String>, Md3Error> {
    match (v.dimensions.len(), v.fixed_len()) {
        (0, _) => Ok(vec![v.name.clone()]),
        (1, Some(n)) => Ok(crate::array_names(&v.name, n as usize)),
        _ => Err(err(
            &v.name,
            "an array of more than one dimension or of a structural size has no FMI 2.0 \
             scalar names",
        )),
    }
}

/// The 2.0 type element of element `k` of the `n` scalars of `v`: its start value (the
/// one for all, or its own), and the type's attributes.
fn element_type(v: &Variable3, k: usize, n: usize) -> VariableType {
    use crate::types::{BooleanType, IntegerType, RealType, StringType};
    let start = v
        .start
        .as_ref()
        .filter(|s| k < n && (s.len() == 1 || s.len() == n));
    let pick = |s: &Start| if s.len() == 1 { 0 } else { k };
    let num = || match start {
        Some(s @ Start::Numbers(x)) => Some(x[pick(s)]),
        _ => None,
    };
    if v.ty.is_float() {
        VariableType::Real(RealType {
            unit: v.unit.clone(),
            start: num(),
            min: v.min,
            max: v.max,
            nominal: v.nominal,
            ..RealType::default()
        })
    } else if v.ty.is_integer() {
        let int = |x: Option<f64>| x.map(|x| x as i32);
        VariableType::Integer(IntegerType {
            start: int(num()),
            min: int(v.min),
            max: int(v.max),
        })
    } else if v.ty == Type3::Boolean {
        VariableType::Boolean(BooleanType {
            start: match start {
                Some(s @ Start::Booleans(x)) => Some(x[pick(s)]),
                _ => None,
            },
        })
    } else {
        VariableType::String(StringType {
            start: match start {
                Some(s @ Start::Strings(x)) => Some(x[pick(s)].clone()),
                _ => None,
            },
        })
    }
}
