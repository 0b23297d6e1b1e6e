//! Error types: [`MdError`] for descriptions the FMI 2.0 standard forbids, [`ReadError`] for
//! XML that cannot be parsed into a description. Both name the offending variable, element
//! or attribute.

use thiserror::Error;

use crate::types::{BaseType, Causality, DependencyKind, Initial, Variability};

/// One of the three `ModelStructure` lists (what an error refers to, or where
/// [`crate::ModelDescriptionBuilder::dependencies`] declares an unknown's dependencies).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum StructureList {
    /// `ModelStructure/Outputs`.
    Outputs,
    /// `ModelStructure/Derivatives`.
    Derivatives,
    /// `ModelStructure/InitialUnknowns`.
    InitialUnknowns,
}

impl std::fmt::Display for StructureList {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StructureList::Outputs => "ModelStructure/Outputs",
            StructureList::Derivatives => "ModelStructure/Derivatives",
            StructureList::InitialUnknowns => "ModelStructure/InitialUnknowns",
        })
    }
}

/// A model description that violates the FMI 2.0 standard (see [`crate::validate`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MdError {
    /// `fmiVersion` is not `"2.0"`.
    #[error("fmiVersion is \"{found}\", this crate handles FMI \"2.0\" only")]
    UnsupportedFmiVersion {
        /// The version found.
        found: String,
    },
    /// A required attribute is empty.
    #[error("{field} must not be empty")]
    EmptyField {
        /// The attribute, e.g. `modelName` or `CoSimulation/@modelIdentifier`.
        field: &'static str,
    },
    /// A string contains a character XML 1.0 cannot represent or FMI forbids there.
    #[error("{field} contains the illegal character U+{code:04X}: {value:?}")]
    IllegalCharacter {
        /// Where the string sits, e.g. `variable "x"/description`.
        field: String,
        /// The string.
        value: String,
        /// The offending code point.
        code: u32,
    },
    /// Neither `ModelExchange` nor `CoSimulation` is present.
    #[error("the description declares neither ModelExchange nor CoSimulation")]
    NoInterface,
    /// The `modelIdentifier` is not a valid C identifier (it prefixes the C symbols).
    #[error("modelIdentifier {identifier:?} is not a valid C identifier")]
    InvalidModelIdentifier {
        /// The identifier.
        identifier: String,
    },
    /// The `guid` attribute does not match the content-derived GUID.
    #[error("guid {found:?} does not match the content-derived guid {expected:?}")]
    GuidMismatch {
        /// The guid in the description.
        found: String,
        /// [`crate::ModelDescription::compute_guid`].
        expected: String,
    },
    /// Two units, simple types or log categories share a name.
    #[error("duplicate {kind} name {name:?}")]
    DuplicateDefinition {
        /// `Unit`, `SimpleType` or `Category`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// `DefaultExperiment` values are inconsistent.
    #[error("DefaultExperiment: {reason}")]
    InvalidDefaultExperiment {
        /// What is wrong.
        reason: String,
    },
    /// Two variables share a name.
    #[error("variable name {name:?} is used by variables {first} and {second} (1-based indices)")]
    DuplicateName {
        /// The name.
        name: String,
        /// Index of the first use.
        first: usize,
        /// Index of the second use.
        second: usize,
    },
    /// A name does not follow the declared naming convention.
    #[error("variable name {name:?} is illegal: {reason}")]
    InvalidName {
        /// The name.
        name: String,
        /// Why.
        reason: String,
    },
    /// Two variables of the same base type share a value reference (aliases are not used).
    #[error(
        "value reference {value_reference} of type {base_type} is used by both {first:?} and \
         {second:?}"
    )]
    DuplicateValueReference {
        /// The base type.
        base_type: BaseType,
        /// The value reference.
        value_reference: u32,
        /// Name of the first variable.
        first: String,
        /// Name of the second variable.
        second: String,
    },
    /// The causality × variability combination is forbidden (FMI 2.0 §2.2.7 table).
    #[error(
        "variable {variable:?}: causality=\"{causality}\" with variability=\"{variability}\" is \
         not allowed: {reason}"
    )]
    IllegalCombination {
        /// The variable.
        variable: String,
        /// Its causality (defaults applied).
        causality: Causality,
        /// Its variability (defaults applied).
        variability: Variability,
        /// The rule violated.
        reason: &'static str,
    },
    /// `initial` is not allowed for the causality × variability case.
    #[error(
        "variable {variable:?}: initial=\"{initial}\" is not allowed with causality=\"{causality}\" \
         and variability=\"{variability}\" (allowed: {allowed})"
    )]
    IllegalInitial {
        /// The variable.
        variable: String,
        /// Its causality.
        causality: Causality,
        /// Its variability.
        variability: Variability,
        /// The `initial` given.
        initial: Initial,
        /// The allowed values, or "none (initial must be absent)".
        allowed: &'static str,
    },
    /// A variable lacks a start value the standard requires.
    #[error("variable {variable:?} has no start value, required because {reason}")]
    MissingStart {
        /// The variable.
        variable: String,
        /// Why a start is required.
        reason: &'static str,
    },
    /// A variable has a start value the standard forbids.
    #[error("variable {variable:?} must not have a start value because {reason}")]
    ForbiddenStart {
        /// The variable.
        variable: String,
        /// Why.
        reason: &'static str,
    },
    /// A non-Real variable is declared continuous (explicitly or by default).
    #[error(
        "variable {variable:?} of type {base_type} must have variability discrete, fixed, tunable \
         or constant (only Real can be continuous; absent variability means continuous)"
    )]
    ContinuousNonReal {
        /// The variable.
        variable: String,
        /// Its base type.
        base_type: BaseType,
    },
    /// The independent variable is not Real.
    #[error("independent variable {variable:?} must be of type Real, not {base_type}")]
    IndependentNotReal {
        /// The variable.
        variable: String,
        /// Its base type.
        base_type: BaseType,
    },
    /// More than one variable has causality independent.
    #[error("at most one variable may be independent, found {first:?} and {second:?}")]
    MultipleIndependent {
        /// The first.
        first: String,
        /// The second.
        second: String,
    },
    /// A Real's `unit` (or its declared type's unit) is not in `UnitDefinitions`.
    #[error("variable {variable:?} uses unit {unit:?}, which UnitDefinitions does not define")]
    UndefinedUnit {
        /// The variable (or `SimpleType "name"`).
        variable: String,
        /// The unit name.
        unit: String,
    },
    /// A Real's `declaredType` is not in `TypeDefinitions`.
    #[error("variable {variable:?} uses declaredType {declared_type:?}, which is not defined")]
    UndefinedDeclaredType {
        /// The variable.
        variable: String,
        /// The type name.
        declared_type: String,
    },
    /// A numeric attribute is NaN (or infinite where a finite value is needed).
    #[error("variable {variable:?}: {attribute} = {value} is not a finite number")]
    NonFinite {
        /// The variable.
        variable: String,
        /// The attribute.
        attribute: &'static str,
        /// The value.
        value: f64,
    },
    /// `min > max`, or `start` outside `[min, max]`.
    #[error("variable {variable:?}: {reason}")]
    OutOfBounds {
        /// The variable.
        variable: String,
        /// Which bound is violated, with values.
        reason: String,
    },
    /// A `derivative` attribute is wrong.
    #[error("variable {variable:?}: derivative=\"{derivative}\" is invalid: {reason}")]
    InvalidDerivative {
        /// The variable carrying the attribute.
        variable: String,
        /// The attribute value (1-based index).
        derivative: usize,
        /// Why.
        reason: &'static str,
    },
    /// An attribute is set where the standard does not allow it.
    #[error("variable {variable:?}: attribute {attribute} is not allowed: {reason}")]
    MisplacedAttribute {
        /// The variable.
        variable: String,
        /// The attribute.
        attribute: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// An `Unknown/@index` is 0 or beyond the number of variables.
    #[error("{list}: index {index} is out of range 1..={count}")]
    IndexOutOfRange {
        /// The list.
        list: StructureList,
        /// The index.
        index: usize,
        /// Number of model variables.
        count: usize,
    },
    /// An `Unknown` points at a variable that does not belong in that list.
    #[error("{list}: variable {variable:?} (index {index}) does not belong here: {reason}")]
    WrongUnknown {
        /// The list.
        list: StructureList,
        /// The index.
        index: usize,
        /// The variable's name.
        variable: String,
        /// Why.
        reason: &'static str,
    },
    /// A variable appears twice in one list.
    #[error("{list}: variable {variable:?} (index {index}) is listed more than once")]
    DuplicateUnknown {
        /// The list.
        list: StructureList,
        /// The index.
        index: usize,
        /// The variable's name.
        variable: String,
    },
    /// A variable that must be listed is missing.
    #[error("{list}: variable {variable:?} (index {index}) is missing: {reason}")]
    MissingUnknown {
        /// The list.
        list: StructureList,
        /// The index.
        index: usize,
        /// The variable's name.
        variable: String,
        /// Why it must be listed.
        reason: &'static str,
    },
    /// `InitialUnknowns` is not in ascending index order.
    #[error("{list}: indices must be ascending, found {index} after {previous}")]
    UnsortedUnknowns {
        /// The list.
        list: StructureList,
        /// The earlier index.
        previous: usize,
        /// The later index.
        index: usize,
    },
    /// A dependency of an unknown is out of range or not a known of that list.
    #[error(
        "{list}: unknown {variable:?} depends on index {dependency}, which is invalid: {reason}"
    )]
    InvalidDependency {
        /// The list.
        list: StructureList,
        /// The unknown's variable name.
        variable: String,
        /// The dependency index.
        dependency: usize,
        /// Why.
        reason: String,
    },
    /// `dependenciesKind` does not match `dependencies`.
    #[error("{list}: unknown {variable:?}: {reason}")]
    InvalidDependenciesKind {
        /// The list.
        list: StructureList,
        /// The unknown's variable name.
        variable: String,
        /// What is wrong.
        reason: String,
    },
    /// A `dependenciesKind` value not allowed in `InitialUnknowns`.
    #[error(
        "{list}: unknown {variable:?} has dependenciesKind \"{kind}\"; only \"dependent\" and \
         \"constant\" are allowed there"
    )]
    IllegalDependencyKind {
        /// The list.
        list: StructureList,
        /// The unknown's variable name.
        variable: String,
        /// The kind.
        kind: DependencyKind,
    },
    /// A builder call referred to a variable name that does not exist.
    #[error("no variable named {name:?}")]
    NoSuchVariable {
        /// The name.
        name: String,
    },
}

/// XML that cannot be read as an FMI 2.0 model description.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The XML itself is malformed.
    #[error("malformed XML at byte {position}: {source}")]
    Xml {
        /// Byte offset in the input.
        position: u64,
        /// The parser's error.
        #[source]
        source: quick_xml::Error,
    },
    /// An attribute could not be decoded (bad quoting or entity).
    #[error("malformed attribute in <{element}> at byte {position}: {message}")]
    BadAttribute {
        /// The element path.
        element: String,
        /// Byte offset.
        position: u64,
        /// The parser's message.
        message: String,
    },
    /// The document's root is not `fmiModelDescription`, or there is none.
    #[error("root element must be <fmiModelDescription>, found {found}")]
    WrongRoot {
        /// What was found.
        found: String,
    },
    /// An element appears where the schema does not allow it.
    #[error("unexpected element <{element}> in {parent} at byte {position}")]
    UnexpectedElement {
        /// The element name.
        element: String,
        /// The parent element path.
        parent: String,
        /// Byte offset.
        position: u64,
    },
    /// An element that may appear once appears twice.
    #[error("element <{element}> appears more than once in {parent}")]
    DuplicateElement {
        /// The element name.
        element: String,
        /// The parent element path.
        parent: String,
    },
    /// A required child element is missing.
    #[error("{parent} lacks the required element <{element}>")]
    MissingElement {
        /// The element name.
        element: &'static str,
        /// The parent element path.
        parent: String,
    },
    /// A required attribute is missing.
    #[error("{element} lacks the required attribute {attribute}")]
    MissingAttribute {
        /// The element path.
        element: String,
        /// The attribute.
        attribute: &'static str,
    },
    /// An attribute the schema does not define for this element.
    #[error("{element} has the unknown attribute {attribute:?}")]
    UnknownAttribute {
        /// The element path.
        element: String,
        /// The attribute.
        attribute: String,
    },
    /// An attribute appears twice.
    #[error("{element} has the attribute {attribute} twice")]
    DuplicateAttribute {
        /// The element path.
        element: String,
        /// The attribute.
        attribute: String,
    },
    /// An attribute value does not parse.
    #[error("{element}: attribute {attribute}={value:?} is not {expected}")]
    InvalidValue {
        /// The element path.
        element: String,
        /// The attribute.
        attribute: String,
        /// The raw value.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// Non-whitespace text where only elements may appear.
    #[error("unexpected text {text:?} in {element}")]
    UnexpectedText {
        /// The element path.
        element: String,
        /// The text.
        text: String,
    },
    /// The input is not UTF-8 (FMI 2.0 requires UTF-8).
    #[error("input is not UTF-8 (invalid byte at offset {position})")]
    NotUtf8 {
        /// Offset of the first invalid byte.
        position: u64,
    },
    /// The input ended inside an element.
    #[error("unexpected end of input inside {element}")]
    UnexpectedEof {
        /// The open element path.
        element: String,
    },
}
