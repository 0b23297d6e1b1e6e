//! The FMI 2.0 `modelDescription.xml` element tree as plain Rust data.
//!
//! Every struct mirrors one element of the FMI 2.0 schema (`fmi2ModelDescription.xsd` and
//! friends); optional XML attributes are `Option`s, so that "absent" (which means "the
//! standard's default") stays distinguishable from an explicit value and a file read back
//! compares equal to the one written. Field names are the snake_case forms of the XML
//! attribute names.

use std::fmt;

/// The root element `fmiModelDescription` with all its children.
///
/// Build one with [`crate::ModelDescriptionBuilder`] (which validates it and sets the GUID),
/// write it with [`ModelDescription::to_xml_string`], read one with
/// [`ModelDescription::from_xml_str`].
///
/// `Default` is the empty description (every string empty, every optional element absent,
/// no variables): a base for struct-update syntax, not a valid file until `fmiVersion`,
/// the names and the GUID are filled in.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion`; always `"2.0"` for files this crate writes.
    pub fmi_version: String,
    /// `modelName`: the human-readable model name.
    pub model_name: String,
    /// `guid`: fingerprint of the description, checked by the FMU at `fmi2Instantiate`.
    pub guid: String,
    /// `description`: optional free text.
    pub description: Option<String>,
    /// `author`: optional.
    pub author: Option<String>,
    /// `version`: optional model version string.
    pub version: Option<String>,
    /// `copyright`: optional.
    pub copyright: Option<String>,
    /// `license`: optional.
    pub license: Option<String>,
    /// `generationTool`: optional, e.g. `"smartbeam 0.1.0"`.
    pub generation_tool: Option<String>,
    /// `generationDateAndTime`: optional `xs:dateTime`; leave `None` for byte-identical output.
    pub generation_date_and_time: Option<String>,
    /// `variableNamingConvention`: `flat` (default) or `structured` (`u[1]` array names).
    pub variable_naming_convention: Option<NamingConvention>,
    /// `numberOfEventIndicators`: optional; a pure co-simulation FMU has 0.
    pub number_of_event_indicators: Option<u32>,
    /// `ModelExchange` capabilities, if the FMU supports Model Exchange.
    pub model_exchange: Option<ModelExchange>,
    /// `CoSimulation` capabilities, if the FMU supports Co-Simulation.
    pub co_simulation: Option<CoSimulation>,
    /// `UnitDefinitions/Unit` list (written only when non-empty).
    pub unit_definitions: Vec<Unit>,
    /// `TypeDefinitions/SimpleType` list (written only when non-empty).
    pub type_definitions: Vec<SimpleType>,
    /// `LogCategories/Category` list (written only when non-empty).
    pub log_categories: Vec<LogCategory>,
    /// `DefaultExperiment`, optional.
    pub default_experiment: Option<DefaultExperiment>,
    /// `ModelVariables/ScalarVariable` list; index `i` here is FMI index `i + 1`.
    pub model_variables: Vec<ScalarVariable>,
    /// `ModelStructure`.
    pub model_structure: ModelStructure,
}

/// The optional text attributes of `fmiModelDescription` that FMI 2.0 and 3.0 share, in
/// schema order; `text_fields!` names the fields that hold them.
pub(crate) const TEXT_ATTRIBUTES: [&str; 7] = [
    "description",
    "author",
    "version",
    "copyright",
    "license",
    "generationTool",
    "generationDateAndTime",
];

/// The fields of a 2.0 or 3.0 description `$md` that hold its `TEXT_ATTRIBUTES`, in that
/// order (both have them under the same names): `[&Option<String>; 7]`, or with `, mut`
/// after the description `[&mut Option<String>; 7]`.
macro_rules! text_fields {
    ($md:expr $(, $mut:tt)?) => {
        [
            &$($mut)? $md.description,
            &$($mut)? $md.author,
            &$($mut)? $md.version,
            &$($mut)? $md.copyright,
            &$($mut)? $md.license,
            &$($mut)? $md.generation_tool,
            &$($mut)? $md.generation_date_and_time,
        ]
    };
}
pub(crate) use text_fields;

/// Sets the text attributes `fields` (from `text_fields!`) to `texts`.
pub(crate) fn set_texts(fields: [&mut Option<String>; 7], texts: [Option<String>; 7]) {
    for (field, text) in fields.into_iter().zip(texts) {
        *field = text;
    }
}

/// Copies the text attributes `from` (from `text_fields!`) into `to`.
pub(crate) fn copy_texts(to: [&mut Option<String>; 7], from: [&Option<String>; 7]) {
    set_texts(to, from.map(Option::clone));
}

/// `variableNamingConvention` values (FMI 2.0 §2.2.9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NamingConvention {
    /// Any unique string is a name.
    Flat,
    /// Hierarchical names `a.b[1,2]`, `der(x)`, quoted `'...'` identifiers.
    Structured,
}

/// Capabilities of the Co-Simulation interface (`CoSimulation` element, FMI 2.0 §4.3.1).
///
/// All booleans are optional attributes whose absence means `false`; `None` here means
/// "attribute not written", `Some(false)` is written explicitly.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoSimulation {
    /// `modelIdentifier`: the shared-library name and C symbol prefix.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: Option<bool>,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: Option<bool>,
    /// `canInterpolateInputs`.
    pub can_interpolate_inputs: Option<bool>,
    /// `maxOutputDerivativeOrder` (default 0).
    pub max_output_derivative_order: Option<u32>,
    /// `canRunAsynchronuously` (the standard's spelling).
    pub can_run_asynchronuously: Option<bool>,
    /// The flags Co-Simulation shares with Model Exchange.
    pub capabilities: Capabilities,
}

impl CoSimulation {
    /// Capabilities with every optional attribute absent (i.e. all `false`).
    pub fn new(model_identifier: impl Into<String>) -> Self {
        Self {
            model_identifier: model_identifier.into(),
            ..Self::default()
        }
    }
}

/// Capabilities of the Model Exchange interface (`ModelExchange` element, FMI 2.0 §3.3.1).
///
/// The plant FMU offers it beside Co-Simulation; the controller is Co-Simulation only.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelExchange {
    /// `modelIdentifier`.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: Option<bool>,
    /// `completedIntegratorStepNotNeeded`.
    pub completed_integrator_step_not_needed: Option<bool>,
    /// The flags Model Exchange shares with Co-Simulation.
    pub capabilities: Capabilities,
}

/// The capability flags FMI 2.0 gives both `ModelExchange` and `CoSimulation`: the last
/// five attributes of either element, in schema order (FMI 2.0 §3.3.1, §4.3.1). As in
/// those structs, `None` means "attribute not written" (false).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Capabilities {
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    /// `canNotUseMemoryManagementFunctions`.
    pub can_not_use_memory_management_functions: Option<bool>,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: Option<bool>,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: Option<bool>,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: Option<bool>,
}

/// One `UnitDefinitions/Unit`: a name and its optional SI decomposition
/// `value_SI = factor · value + offset` in the unit `kg^kg · m^m · s^s · …`.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// `name`, e.g. `"m/s2"`; referenced by `Real unit="…"`.
    pub name: String,
    /// `BaseUnit` child, optional.
    pub base_unit: Option<BaseUnit>,
}

impl Unit {
    /// A unit with the given name and SI exponents, factor 1, offset 0 (both left absent).
    pub fn si(name: impl Into<String>, exponents: BaseUnit) -> Self {
        Self {
            name: name.into(),
            base_unit: Some(exponents),
        }
    }

    /// `name` = kg^kg · m^m · s^s · A^a · rad^rad (the base units of mechanics and
    /// electrics; kelvin, mole and candela 0, factor 1, offset 0), e.g.
    /// `Unit::kg_m_s_a_rad("V", 1, 2, -3, -1, 0)`.
    pub fn kg_m_s_a_rad(
        name: impl Into<String>,
        kg: i32,
        m: i32,
        s: i32,
        a: i32,
        rad: i32,
    ) -> Self {
        Self::si(
            name,
            BaseUnit {
                kg,
                m,
                s,
                a,
                rad,
                ..BaseUnit::default()
            },
        )
    }
}

/// `BaseUnit`: exponents of the seven SI base units plus `rad`, and the affine map.
///
/// Zero exponents and `None` factor/offset are not written (the standard's defaults are
/// 0, 1.0, 0.0).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BaseUnit {
    /// Exponent of kilogram.
    pub kg: i32,
    /// Exponent of metre.
    pub m: i32,
    /// Exponent of second.
    pub s: i32,
    /// Exponent of ampere.
    pub a: i32,
    /// Exponent of kelvin.
    pub k: i32,
    /// Exponent of mole.
    pub mol: i32,
    /// Exponent of candela.
    pub cd: i32,
    /// Exponent of radian.
    pub rad: i32,
    /// `factor` (default 1.0).
    pub factor: Option<f64>,
    /// `offset` (default 0.0).
    pub offset: Option<f64>,
}

/// `TypeDefinitions/SimpleType` with a `Real` type (the only kind we declare).
#[derive(Debug, Clone, PartialEq)]
pub struct SimpleType {
    /// `name`, referenced by `Real declaredType="…"`.
    pub name: String,
    /// `description`, optional.
    pub description: Option<String>,
    /// `Real/@quantity`.
    pub quantity: Option<String>,
    /// `Real/@unit`.
    pub unit: Option<String>,
    /// `Real/@min`.
    pub min: Option<f64>,
    /// `Real/@max`.
    pub max: Option<f64>,
    /// `Real/@nominal`.
    pub nominal: Option<f64>,
}

/// `LogCategories/Category`: a log category the FMU can be asked to enable.
#[derive(Debug, Clone, PartialEq)]
pub struct LogCategory {
    /// `name`, passed by the importer to `fmi2SetDebugLogging`.
    pub name: String,
    /// `description`, optional.
    pub description: Option<String>,
}

/// `DefaultExperiment`: suggested simulation settings (all optional).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DefaultExperiment {
    /// `startTime` \[s\].
    pub start_time: Option<f64>,
    /// `stopTime` \[s\].
    pub stop_time: Option<f64>,
    /// `tolerance` (relative).
    pub tolerance: Option<f64>,
    /// `stepSize` \[s\]: suggested communication step size.
    pub step_size: Option<f64>,
}

/// `causality` of a variable (FMI 2.0 §2.2.7). Absent in XML means [`Causality::Local`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Independent parameter, set by the environment.
    Parameter,
    /// Parameter computed by the FMU from other parameters.
    CalculatedParameter,
    /// Value provided from outside.
    Input,
    /// Value computed by the FMU and exposed.
    Output,
    /// Internal value (the default).
    Local,
    /// The independent variable (time); at most one, Real, no start.
    Independent,
}

/// `variability` of a variable (FMI 2.0 §2.2.7). Absent in XML means
/// [`Variability::Continuous`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Changes only before initialization ends.
    Fixed,
    /// Changes only at event instants, set by the environment between steps.
    Tunable,
    /// Changes only at event instants.
    Discrete,
    /// May change at any time (Real only; the default).
    Continuous,
}

/// `initial` attribute (FMI 2.0 §2.2.7): how the start value is to be interpreted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    /// The start value is the initial value.
    Exact,
    /// The start value is an iteration guess.
    Approx,
    /// The FMU computes the initial value; no start value allowed.
    Calculated,
}

/// The type element of a `ScalarVariable` with its type-specific attributes.
#[derive(Debug, Clone, PartialEq)]
pub enum VariableType {
    /// `<Real …/>`.
    Real(RealType),
    /// `<Integer …/>`.
    Integer(IntegerType),
    /// `<Boolean …/>`.
    Boolean(BooleanType),
    /// `<String …/>`.
    String(StringType),
}

/// The base type of a variable; value references are unique per base type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BaseType {
    /// fmi2Real.
    Real,
    /// fmi2Integer.
    Integer,
    /// fmi2Boolean.
    Boolean,
    /// fmi2String.
    String,
}

/// Attributes of `<Real>`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RealType {
    /// `declaredType`: name of a [`SimpleType`].
    pub declared_type: Option<String>,
    /// `quantity`, e.g. `"Voltage"`.
    pub quantity: Option<String>,
    /// `unit`: name of a [`Unit`] in the unit definitions.
    pub unit: Option<String>,
    /// `start`.
    pub start: Option<f64>,
    /// `min`.
    pub min: Option<f64>,
    /// `max`.
    pub max: Option<f64>,
    /// `nominal`.
    pub nominal: Option<f64>,
    /// `derivative`: 1-based index of the state this variable is the derivative of.
    pub derivative: Option<usize>,
}

/// Attributes of `<Integer>`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IntegerType {
    /// `start`.
    pub start: Option<i32>,
    /// `min`.
    pub min: Option<i32>,
    /// `max`.
    pub max: Option<i32>,
}

/// Attributes of `<Boolean>`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BooleanType {
    /// `start`.
    pub start: Option<bool>,
}

/// Attributes of `<String>`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StringType {
    /// `start`.
    pub start: Option<String>,
}

/// One `ScalarVariable`.
///
/// Construct with [`ScalarVariable::real`] (etc.) and the chaining setters, e.g.
/// `ScalarVariable::real("u[1]", 0).input().start(0.0).unit("V")`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    /// `name` (unique).
    pub name: String,
    /// `valueReference` (unique per base type).
    pub value_reference: u32,
    /// `description`, optional.
    pub description: Option<String>,
    /// `causality`; `None` = absent = local.
    pub causality: Option<Causality>,
    /// `variability`; `None` = absent = continuous.
    pub variability: Option<Variability>,
    /// `initial`; `None` = absent = the default of the causality/variability case.
    pub initial: Option<Initial>,
    /// `canHandleMultipleSetPerTimeInstant` (Model Exchange inputs only), optional.
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    /// The type element.
    pub var_type: VariableType,
}

/// `ModelStructure`: the dependency information of outputs, derivatives and initial
/// unknowns. All indices are 1-based into `ModelVariables`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelStructure {
    /// `Outputs/Unknown`: exactly the variables with causality output.
    pub outputs: Vec<Unknown>,
    /// `Derivatives/Unknown`: the state derivatives (Real variables with `derivative`).
    pub derivatives: Vec<Unknown>,
    /// `InitialUnknowns/Unknown`, ascending by index.
    pub initial_unknowns: Vec<Unknown>,
}

/// One `Unknown` element.
#[derive(Debug, Clone, PartialEq)]
pub struct Unknown {
    /// `index`: 1-based index of the unknown in `ModelVariables`.
    pub index: usize,
    /// `dependencies`: `None` = depends on all knowns; `Some(vec![])` = on none.
    pub dependencies: Option<Vec<usize>>,
    /// `dependenciesKind`, one per dependency, or `None`.
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

impl Unknown {
    /// An unknown that (conservatively) depends on all knowns.
    pub fn new(index: usize) -> Self {
        Self {
            index,
            dependencies: None,
            dependencies_kind: None,
        }
    }
}

/// `dependenciesKind` list element (FMI 2.0 §2.2.8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DependencyKind {
    /// Functional dependency of unknown type.
    Dependent,
    /// Linear with a constant factor.
    Constant,
    /// Linear with a factor that is fixed after initialization.
    Fixed,
    /// Linear with a factor that changes only at tunable-parameter changes.
    Tunable,
    /// Linear with a factor that changes only at events.
    Discrete,
}

macro_rules! xml_enum {
    ($ty:ident, { $($var:ident => $s:literal),* $(,)? }) => {
        impl $ty {
            /// The spelling used in the XML file.
            pub fn as_str(self) -> &'static str {
                match self { $($ty::$var => $s),* }
            }
            /// Parses the XML spelling; `None` if it is not one of the allowed values.
            pub fn parse(s: &str) -> Option<Self> {
                match s { $($s => Some($ty::$var),)* _ => None }
            }
            /// All values, in the order the standard lists them.
            pub const ALL: &'static [$ty] = &[$($ty::$var),*];
        }
        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

xml_enum!(NamingConvention, {
    Flat => "flat", Structured => "structured",
});
xml_enum!(Causality, {
    Parameter => "parameter", CalculatedParameter => "calculatedParameter", Input => "input",
    Output => "output", Local => "local", Independent => "independent",
});
xml_enum!(Variability, {
    Constant => "constant", Fixed => "fixed", Tunable => "tunable", Discrete => "discrete",
    Continuous => "continuous",
});
xml_enum!(Initial, {
    Exact => "exact", Approx => "approx", Calculated => "calculated",
});
xml_enum!(DependencyKind, {
    Dependent => "dependent", Constant => "constant", Fixed => "fixed", Tunable => "tunable",
    Discrete => "discrete",
});
xml_enum!(BaseType, {
    Real => "Real", Integer => "Integer", Boolean => "Boolean", String => "String",
});

impl VariableType {
    /// The base type (the XML element name).
    pub fn base_type(&self) -> BaseType {
        match self {
            VariableType::Real(_) => BaseType::Real,
            VariableType::Integer(_) => BaseType::Integer,
            VariableType::Boolean(_) => BaseType::Boolean,
            VariableType::String(_) => BaseType::String,
        }
    }

    /// Whether a `start` attribute is present.
    pub fn has_start(&self) -> bool {
        match self {
            VariableType::Real(r) => r.start.is_some(),
            VariableType::Integer(i) => i.start.is_some(),
            VariableType::Boolean(b) => b.start.is_some(),
            VariableType::String(s) => s.start.is_some(),
        }
    }
}

impl ScalarVariable {
    fn with_type(name: impl Into<String>, value_reference: u32, var_type: VariableType) -> Self {
        Self {
            name: name.into(),
            value_reference,
            description: None,
            causality: None,
            variability: None,
            initial: None,
            can_handle_multiple_set_per_time_instant: None,
            var_type,
        }
    }

    /// A Real variable (local, continuous, no start until set).
    pub fn real(name: impl Into<String>, value_reference: u32) -> Self {
        Self::with_type(
            name,
            value_reference,
            VariableType::Real(RealType::default()),
        )
    }

    /// An Integer variable; remember to set a variability other than continuous.
    pub fn integer(name: impl Into<String>, value_reference: u32) -> Self {
        Self::with_type(
            name,
            value_reference,
            VariableType::Integer(IntegerType::default()),
        )
    }

    /// A Boolean variable; remember to set a variability other than continuous.
    pub fn boolean(name: impl Into<String>, value_reference: u32) -> Self {
        Self::with_type(
            name,
            value_reference,
            VariableType::Boolean(BooleanType::default()),
        )
    }

    /// A String variable; remember to set a variability other than continuous.
    pub fn string(name: impl Into<String>, value_reference: u32) -> Self {
        Self::with_type(
            name,
            value_reference,
            VariableType::String(StringType::default()),
        )
    }

    /// Sets `description`.
    pub fn description(mut self, text: impl Into<String>) -> Self {
        self.description = Some(text.into());
        self
    }

    /// Sets `causality`.
    pub fn causality(mut self, c: Causality) -> Self {
        self.causality = Some(c);
        self
    }

    /// Sets `variability`.
    pub fn variability(mut self, v: Variability) -> Self {
        self.variability = Some(v);
        self
    }

    /// Sets `initial`.
    pub fn initial(mut self, i: Initial) -> Self {
        self.initial = Some(i);
        self
    }

    /// Shorthand: causality input (continuous for Real, discrete otherwise).
    pub fn input(self) -> Self {
        let v = self.natural_variability();
        self.causality(Causality::Input).variability(v)
    }

    /// Shorthand: causality output (continuous for Real, discrete otherwise).
    pub fn output(self) -> Self {
        let v = self.natural_variability();
        self.causality(Causality::Output).variability(v)
    }

    /// Shorthand: causality parameter with variability tunable (settable before
    /// initialization and between steps); [`Self::fixed_parameter`] for fixed.
    pub fn parameter(self) -> Self {
        self.causality(Causality::Parameter)
            .variability(Variability::Tunable)
    }

    /// Shorthand: causality parameter with variability fixed (settable only until
    /// fmi2ExitInitializationMode).
    pub fn fixed_parameter(self) -> Self {
        self.parameter().variability(Variability::Fixed)
    }

    /// Shorthand: the independent variable (time); Real, no start.
    pub fn independent(self) -> Self {
        self.causality(Causality::Independent)
    }

    fn natural_variability(&self) -> Variability {
        match self.var_type {
            VariableType::Real(_) => Variability::Continuous,
            _ => Variability::Discrete,
        }
    }

    /// Sets the Real `start`; panics if the variable is not Real (a programming error at
    /// model-definition time, never reached from file input).
    pub fn start(mut self, value: f64) -> Self {
        self.real_mut("start").start = Some(value);
        self
    }

    /// Sets the Real `unit`; panics if the variable is not Real.
    pub fn unit(mut self, unit: impl Into<String>) -> Self {
        self.real_mut("unit").unit = Some(unit.into());
        self
    }

    /// Sets the Real `quantity`; panics if the variable is not Real.
    pub fn quantity(mut self, quantity: impl Into<String>) -> Self {
        self.real_mut("quantity").quantity = Some(quantity.into());
        self
    }

    /// Sets the Real `declaredType`; panics if the variable is not Real.
    pub fn declared_type(mut self, name: impl Into<String>) -> Self {
        self.real_mut("declaredType").declared_type = Some(name.into());
        self
    }

    /// Sets the Real `min`; panics if the variable is not Real.
    pub fn min(mut self, value: f64) -> Self {
        self.real_mut("min").min = Some(value);
        self
    }

    /// Sets the Real `max`; panics if the variable is not Real.
    pub fn max(mut self, value: f64) -> Self {
        self.real_mut("max").max = Some(value);
        self
    }

    /// Sets the Real `nominal`; panics if the variable is not Real.
    pub fn nominal(mut self, value: f64) -> Self {
        self.real_mut("nominal").nominal = Some(value);
        self
    }

    /// Sets the Real `derivative`: this variable is the derivative of the state at 1-based
    /// `ModelVariables` index `state`; panics if the variable is not Real.
    pub fn derivative_of(mut self, state: usize) -> Self {
        self.real_mut("derivative").derivative = Some(state);
        self
    }

    /// Sets the Integer `start`; panics if the variable is not Integer.
    pub fn start_integer(mut self, value: i32) -> Self {
        match &mut self.var_type {
            VariableType::Integer(i) => i.start = Some(value),
            other => panic!(
                "start_integer on {} variable {}",
                other.base_type(),
                self.name
            ),
        }
        self
    }

    /// Sets the Boolean `start`; panics if the variable is not Boolean.
    pub fn start_boolean(mut self, value: bool) -> Self {
        match &mut self.var_type {
            VariableType::Boolean(b) => b.start = Some(value),
            other => panic!(
                "start_boolean on {} variable {}",
                other.base_type(),
                self.name
            ),
        }
        self
    }

    /// Sets the String `start`; panics if the variable is not String.
    pub fn start_string(mut self, value: impl Into<String>) -> Self {
        match &mut self.var_type {
            VariableType::String(s) => s.start = Some(value.into()),
            other => panic!(
                "start_string on {} variable {}",
                other.base_type(),
                self.name
            ),
        }
        self
    }

    fn real_mut(&mut self, what: &str) -> &mut RealType {
        match &mut self.var_type {
            VariableType::Real(r) => r,
            other => panic!(
                "Real attribute {what} on {} variable {}",
                other.base_type(),
                self.name
            ),
        }
    }

    /// The causality with the standard's default applied (absent = local).
    pub fn effective_causality(&self) -> Causality {
        self.causality.unwrap_or(Causality::Local)
    }

    /// The variability with the standard's default applied (absent = continuous).
    pub fn effective_variability(&self) -> Variability {
        self.variability.unwrap_or(Variability::Continuous)
    }

    /// The Real attributes, if this is a Real variable.
    pub fn as_real(&self) -> Option<&RealType> {
        match &self.var_type {
            VariableType::Real(r) => Some(r),
            _ => None,
        }
    }
}
