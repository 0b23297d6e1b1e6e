//! XML writer (quick-xml).
//!
//! Children of `fmiModelDescription` are written in the order `fmi2ModelDescription.xsd`
//! demands: ModelExchange?, CoSimulation?, UnitDefinitions?, TypeDefinitions?,
//! LogCategories?, DefaultExperiment?, (VendorAnnotations — never written), ModelVariables,
//! ModelStructure (Outputs?, Derivatives?, InitialUnknowns?). Empty optional lists are
//! omitted, since the schema requires at least one child in each of them.
//!
//! Attribute values are escaped for `< > & " '` and additionally for tab, LF and CR
//! (as `&#9;`, `&#10;`, `&#13;`), because XML attribute-value normalization turns literal
//! whitespace characters into spaces on reading. Reals use Rust's shortest round-trip
//! representation (`{:?}`: `1e-6`, `0.1`, `210000000000.0`), which parses back to the
//! identical `f64`; infinities are written as the `xs:double` literals `INF` / `-INF`.
//! The output is a pure function of the description: no dates or hash-map order sneak in.

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

use crate::types::{text_fields, TEXT_ATTRIBUTES, *};

/// Formats an `f64` as an `xs:double` literal that parses back to the same bits.
pub fn format_real(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == f64::INFINITY {
        "INF".into()
    } else if v == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{v:?}")
    }
}

pub(crate) fn escape_attr(v: &str) -> String {
    let mut out = String::with_capacity(v.len());
    for c in v.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    out
}

/// An element under construction: name plus already-escaped attributes.
pub(crate) struct El {
    pub(crate) name: &'static str,
    pub(crate) attrs: Vec<(&'static str, String)>,
}

impl El {
    pub(crate) fn new(name: &'static str) -> Self {
        Self {
            name,
            attrs: Vec::new(),
        }
    }
    pub(crate) fn s(mut self, key: &'static str, v: &str) -> Self {
        self.attrs.push((key, escape_attr(v)));
        self
    }
    pub(crate) fn os(self, key: &'static str, v: &Option<String>) -> Self {
        match v {
            Some(v) => self.s(key, v),
            None => self,
        }
    }
    pub(crate) fn of(self, key: &'static str, v: Option<f64>) -> Self {
        match v {
            Some(v) => self.s(key, &format_real(v)),
            None => self,
        }
    }
    pub(crate) fn ob(self, key: &'static str, v: Option<bool>) -> Self {
        match v {
            Some(v) => self.s(key, if v { "true" } else { "false" }),
            None => self,
        }
    }
    pub(crate) fn od<T: std::fmt::Display>(self, key: &'static str, v: Option<T>) -> Self {
        match v {
            Some(v) => self.s(key, &v.to_string()),
            None => self,
        }
    }
    /// A `ModelExchange` or `CoSimulation` element (`name`) with its first two
    /// attributes, `modelIdentifier` and `needsExecutionTool`: the same in FMI 2.0 and 3.0.
    pub(crate) fn interface(
        name: &'static str,
        model_identifier: &str,
        needs_execution_tool: Option<bool>,
    ) -> Self {
        El::new(name)
            .s("modelIdentifier", model_identifier)
            .ob("needsExecutionTool", needs_execution_tool)
    }
    /// The flags `ModelExchange` and `CoSimulation` share in FMI 2.0, in schema order.
    fn capabilities(self, c: &Capabilities) -> Self {
        self.ob(
            "canBeInstantiatedOnlyOncePerProcess",
            c.can_be_instantiated_only_once_per_process,
        )
        .ob(
            "canNotUseMemoryManagementFunctions",
            c.can_not_use_memory_management_functions,
        )
        .ob("canGetAndSetFMUstate", c.can_get_and_set_fmu_state)
        .ob("canSerializeFMUstate", c.can_serialize_fmu_state)
        .ob(
            "providesDirectionalDerivative",
            c.provides_directional_derivative,
        )
    }
    fn start(&self) -> BytesStart<'static> {
        let mut b = BytesStart::new(self.name);
        for (k, v) in &self.attrs {
            // The value is already escaped: push it raw.
            b.push_attribute((k.as_bytes(), v.as_bytes()));
        }
        b
    }
}

/// The document being written.
pub(crate) struct Out {
    w: Writer<Vec<u8>>,
}

impl Out {
    /// A document with its XML declaration written, indented by two spaces.
    fn document() -> Out {
        let mut out = Out {
            w: Writer::new_with_indent(Vec::new(), b' ', 2),
        };
        out.w
            .write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
            .expect("writing to a Vec cannot fail");
        out
    }
    pub(crate) fn empty(&mut self, el: El) {
        self.w
            .write_event(Event::Empty(el.start()))
            .expect("writing to a Vec cannot fail");
    }
    pub(crate) fn open(&mut self, el: &El) {
        self.w
            .write_event(Event::Start(el.start()))
            .expect("writing to a Vec cannot fail");
    }
    pub(crate) fn close(&mut self, name: &'static str) {
        self.w
            .write_event(Event::End(BytesEnd::new(name)))
            .expect("writing to a Vec cannot fail");
    }
}

/// A whole document: the XML declaration, `root` with the children `body` writes, and a
/// final newline; the same frame in FMI 2.0 and 3.0.
pub(crate) fn document(root: &El, body: impl FnOnce(&mut Out)) -> Vec<u8> {
    let mut out = Out::document();
    out.open(root);
    body(&mut out);
    out.close(root.name);
    let mut bytes = out.w.into_inner();
    bytes.push(b'\n');
    bytes
}

/// The `fmiModelDescription` element with the attributes FMI 2.0 and 3.0 share, in
/// schema order: `fmiVersion`, `modelName`, the version's identity attribute (`guid` or
/// `instantiationToken`: name and value), the text attributes and
/// `variableNamingConvention`.
pub(crate) fn root_element(
    fmi_version: &str,
    model_name: &str,
    identity: (&'static str, &str),
    texts: [&Option<String>; 7],
    naming: Option<NamingConvention>,
) -> El {
    let mut el = El::new("fmiModelDescription")
        .s("fmiVersion", fmi_version)
        .s("modelName", model_name)
        .s(identity.0, identity.1);
    for (key, value) in TEXT_ATTRIBUTES.into_iter().zip(texts) {
        el = el.os(key, value);
    }
    el.od("variableNamingConvention", naming)
}

/// The list element `name` with one child (or child tree) per item, written by `item`;
/// omitted when there are no items, as the schema wants at least one.
pub(crate) fn write_list<T>(
    out: &mut Out,
    name: &'static str,
    items: &[T],
    item: impl Fn(&mut Out, &T),
) {
    if !items.is_empty() {
        out.open(&El::new(name));
        for x in items {
            item(out, x);
        }
        out.close(name);
    }
}

/// `ModelVariables` (written even when empty: the schema requires it) with the element
/// `variable` writes for each variable.
pub(crate) fn write_model_variables<V>(
    out: &mut Out,
    variables: &[V],
    variable: impl Fn(&mut Out, &V),
) {
    out.open(&El::new("ModelVariables"));
    for v in variables {
        variable(out, v);
    }
    out.close("ModelVariables");
}

/// `ModelStructure`: an empty element when it lists nothing, else the children `lists`
/// writes.
pub(crate) fn write_model_structure(out: &mut Out, is_empty: bool, lists: impl FnOnce(&mut Out)) {
    if is_empty {
        out.empty(El::new("ModelStructure"));
    } else {
        out.open(&El::new("ModelStructure"));
        lists(out);
        out.close("ModelStructure");
    }
}

/// An unknown's element (`el`, which names it) with its `dependencies` and
/// `dependenciesKind` lists where given: the same in FMI 2.0 and 3.0.
pub(crate) fn unknown_element<D: std::fmt::Display, K: std::fmt::Display>(
    mut el: El,
    dependencies: Option<&[D]>,
    kinds: Option<&[K]>,
) -> El {
    if let Some(d) = dependencies {
        el = el.s("dependencies", &list_str(d));
    }
    if let Some(k) = kinds {
        el = el.s("dependenciesKind", &list_str(k));
    }
    el
}

pub(crate) fn list_str<T: std::fmt::Display>(items: &[T]) -> String {
    items
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// One 2.0 `ModelStructure` list (`Outputs`, `Derivatives`, `InitialUnknowns`).
fn unknowns(out: &mut Out, name: &'static str, list: &[Unknown]) {
    write_list(out, name, list, |out, u| {
        out.empty(unknown_element(
            El::new("Unknown").s("index", &u.index.to_string()),
            u.dependencies.as_deref(),
            u.dependencies_kind.as_deref(),
        ))
    });
}

/// The `ModelExchange` and `CoSimulation` elements of the interfaces offered.
fn write_interfaces(out: &mut Out, me: Option<&ModelExchange>, cs: Option<&CoSimulation>) {
    if let Some(me) = me {
        out.empty(
            El::interface(
                "ModelExchange",
                &me.model_identifier,
                me.needs_execution_tool,
            )
            .ob(
                "completedIntegratorStepNotNeeded",
                me.completed_integrator_step_not_needed,
            )
            .capabilities(&me.capabilities),
        );
    }
    if let Some(cs) = cs {
        out.empty(
            El::interface(
                "CoSimulation",
                &cs.model_identifier,
                cs.needs_execution_tool,
            )
            .ob(
                "canHandleVariableCommunicationStepSize",
                cs.can_handle_variable_communication_step_size,
            )
            .ob("canInterpolateInputs", cs.can_interpolate_inputs)
            .od("maxOutputDerivativeOrder", cs.max_output_derivative_order)
            .ob("canRunAsynchronuously", cs.can_run_asynchronuously)
            .capabilities(&cs.capabilities),
        );
    }
}

/// `TypeDefinitions` (omitted when empty): one `SimpleType` with its `Real` per type.
fn write_type_definitions(out: &mut Out, types: &[SimpleType]) {
    write_list(out, "TypeDefinitions", types, |out, t| {
        out.open(
            &El::new("SimpleType")
                .s("name", &t.name)
                .os("description", &t.description),
        );
        out.empty(
            El::new("Real")
                .os("quantity", &t.quantity)
                .os("unit", &t.unit)
                .of("min", t.min)
                .of("max", t.max)
                .of("nominal", t.nominal),
        );
        out.close("SimpleType");
    });
}

/// One `ScalarVariable` with its type element.
fn write_scalar_variable(out: &mut Out, v: &ScalarVariable) {
    out.open(
        &El::new("ScalarVariable")
            .s("name", &v.name)
            .s("valueReference", &v.value_reference.to_string())
            .os("description", &v.description)
            .od("causality", v.causality)
            .od("variability", v.variability)
            .od("initial", v.initial)
            .ob(
                "canHandleMultipleSetPerTimeInstant",
                v.can_handle_multiple_set_per_time_instant,
            ),
    );
    let el = match &v.var_type {
        VariableType::Real(r) => El::new("Real")
            .os("declaredType", &r.declared_type)
            .os("quantity", &r.quantity)
            .os("unit", &r.unit)
            .of("start", r.start)
            .od("derivative", r.derivative)
            .of("min", r.min)
            .of("max", r.max)
            .of("nominal", r.nominal),
        VariableType::Integer(i) => El::new("Integer")
            .od("start", i.start)
            .od("min", i.min)
            .od("max", i.max),
        VariableType::Boolean(b) => El::new("Boolean").ob("start", b.start),
        VariableType::String(s) => El::new("String").os("start", &s.start),
    };
    out.empty(el);
    out.close("ScalarVariable");
}

/// The 2.0 `ModelStructure`: `Outputs`, `Derivatives`, `InitialUnknowns`.
fn write_structure(out: &mut Out, ms: &ModelStructure) {
    let is_empty =
        ms.outputs.is_empty() && ms.derivatives.is_empty() && ms.initial_unknowns.is_empty();
    write_model_structure(out, is_empty, |out| {
        unknowns(out, "Outputs", &ms.outputs);
        unknowns(out, "Derivatives", &ms.derivatives);
        unknowns(out, "InitialUnknowns", &ms.initial_unknowns);
    });
}

impl ModelDescription {
    /// The description as a UTF-8 `modelDescription.xml` document (schema element order,
    /// escaped attributes, round-trippable reals, two-space indentation).
    ///
    /// The writer does not validate; call [`ModelDescription::validate`] (the builder does)
    /// to be sure the file is legal FMI 2.0.
    pub fn to_xml_string(&self) -> String {
        String::from_utf8(self.to_xml_bytes()).expect("the writer emits UTF-8 only")
    }

    /// [`Self::to_xml_string`] as bytes, ready to be stored in an `.fmu` archive.
    pub fn to_xml_bytes(&self) -> Vec<u8> {
        let root = root_element(
            &self.fmi_version,
            &self.model_name,
            ("guid", &self.guid),
            text_fields!(self),
            self.variable_naming_convention,
        )
        .od("numberOfEventIndicators", self.number_of_event_indicators);
        document(&root, |out| {
            write_interfaces(
                out,
                self.model_exchange.as_ref(),
                self.co_simulation.as_ref(),
            );
            write_units(out, &self.unit_definitions);
            write_type_definitions(out, &self.type_definitions);
            write_log_categories(out, &self.log_categories);
            write_default_experiment(out, &self.default_experiment);
            write_model_variables(out, &self.model_variables, write_scalar_variable);
            write_structure(out, &self.model_structure);
        })
    }
}

/// `UnitDefinitions` (omitted when empty); the same element in FMI 2.0 and 3.0.
pub(crate) fn write_units(out: &mut Out, units: &[Unit]) {
    write_list(out, "UnitDefinitions", units, |out, u| {
        let el = El::new("Unit").s("name", &u.name);
        match &u.base_unit {
            None => out.empty(el),
            Some(b) => {
                out.open(&el);
                let nz = |v: i32| (v != 0).then_some(v);
                out.empty(
                    El::new("BaseUnit")
                        .od("kg", nz(b.kg))
                        .od("m", nz(b.m))
                        .od("s", nz(b.s))
                        .od("A", nz(b.a))
                        .od("K", nz(b.k))
                        .od("mol", nz(b.mol))
                        .od("cd", nz(b.cd))
                        .od("rad", nz(b.rad))
                        .of("factor", b.factor)
                        .of("offset", b.offset),
                );
                out.close("Unit");
            }
        }
    });
}

/// `LogCategories` (omitted when empty); the same element in FMI 2.0 and 3.0.
pub(crate) fn write_log_categories(out: &mut Out, categories: &[LogCategory]) {
    write_list(out, "LogCategories", categories, |out, c| {
        out.empty(
            El::new("Category")
                .s("name", &c.name)
                .os("description", &c.description),
        )
    });
}

/// `DefaultExperiment` (omitted when absent); the same element in FMI 2.0 and 3.0.
pub(crate) fn write_default_experiment(out: &mut Out, experiment: &Option<DefaultExperiment>) {
    if let Some(e) = experiment {
        out.empty(
            El::new("DefaultExperiment")
                .of("startTime", e.start_time)
                .of("stopTime", e.stop_time)
                .of("tolerance", e.tolerance)
                .of("stepSize", e.step_size),
        );
    }
}
