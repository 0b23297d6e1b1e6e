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

use crate::types::*;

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
    /// The flags `ModelExchange` and `CoSimulation` share, in schema order.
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

pub(crate) struct Out {
    pub(crate) w: Writer<Vec<u8>>,
}

impl Out {
    /// A document with its XML declaration written, indented by two spaces.
    pub(crate) fn document() -> Out {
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

fn unknowns(out: &mut Out, name: &'static str, list: &[Unknown]) {
    if list.is_empty() {
        return;
    }
    out.open(&El::new(name));
    for u in list {
        out.empty(unknown_element(
            El::new("Unknown").s("index", &u.index.to_string()),
            u.dependencies.as_deref(),
            u.dependencies_kind.as_deref(),
        ));
    }
    out.close(name);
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
        let mut out = Out::document();

        let root = El::new("fmiModelDescription")
            .s("fmiVersion", &self.fmi_version)
            .s("modelName", &self.model_name)
            .s("guid", &self.guid)
            .os("description", &self.description)
            .os("author", &self.author)
            .os("version", &self.version)
            .os("copyright", &self.copyright)
            .os("license", &self.license)
            .os("generationTool", &self.generation_tool)
            .os("generationDateAndTime", &self.generation_date_and_time)
            .od("variableNamingConvention", self.variable_naming_convention)
            .od("numberOfEventIndicators", self.number_of_event_indicators);
        out.open(&root);

        if let Some(me) = &self.model_exchange {
            out.empty(
                El::new("ModelExchange")
                    .s("modelIdentifier", &me.model_identifier)
                    .ob("needsExecutionTool", me.needs_execution_tool)
                    .ob(
                        "completedIntegratorStepNotNeeded",
                        me.completed_integrator_step_not_needed,
                    )
                    .capabilities(&me.capabilities),
            );
        }
        if let Some(cs) = &self.co_simulation {
            out.empty(
                El::new("CoSimulation")
                    .s("modelIdentifier", &cs.model_identifier)
                    .ob("needsExecutionTool", cs.needs_execution_tool)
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

        write_units(&mut out, &self.unit_definitions);

        if !self.type_definitions.is_empty() {
            out.open(&El::new("TypeDefinitions"));
            for t in &self.type_definitions {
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
            }
            out.close("TypeDefinitions");
        }

        write_log_categories(&mut out, &self.log_categories);
        write_default_experiment(&mut out, &self.default_experiment);

        out.open(&El::new("ModelVariables"));
        for v in &self.model_variables {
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
        out.close("ModelVariables");

        let ms = &self.model_structure;
        if ms.outputs.is_empty() && ms.derivatives.is_empty() && ms.initial_unknowns.is_empty() {
            out.empty(El::new("ModelStructure"));
        } else {
            out.open(&El::new("ModelStructure"));
            unknowns(&mut out, "Outputs", &ms.outputs);
            unknowns(&mut out, "Derivatives", &ms.derivatives);
            unknowns(&mut out, "InitialUnknowns", &ms.initial_unknowns);
            out.close("ModelStructure");
        }

        out.close("fmiModelDescription");
        let mut bytes = out.w.into_inner();
        bytes.push(b'\n');
        bytes
    }
}

/// `UnitDefinitions` (omitted when empty); the same element in FMI 2.0 and 3.0.
pub(crate) fn write_units(out: &mut Out, units: &[Unit]) {
    if !units.is_empty() {
        out.open(&El::new("UnitDefinitions"));
        for u in units {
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
        }
        out.close("UnitDefinitions");
    }
}

/// `LogCategories` (omitted when empty); the same element in FMI 2.0 and 3.0.
pub(crate) fn write_log_categories(out: &mut Out, categories: &[LogCategory]) {
    if !categories.is_empty() {
        out.open(&El::new("LogCategories"));
        for c in categories {
            out.empty(
                El::new("Category")
                    .s("name", &c.name)
                    .os("description", &c.description),
            );
        }
        out.close("LogCategories");
    }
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
