//! XML reader (quick-xml events).
//!
//! The document is first read into a small element tree (name, attributes, children, byte
//! offset), then converted element by element. Every element and attribute the FMI 2.0
//! schema defines for the parts of the standard this crate models is accepted; anything
//! else — an unknown attribute, an element out of place, a malformed number — is a
//! [`ReadError`] naming the element path (with the variable's name inside
//! `ModelVariables`) and the attribute. `VendorAnnotations`, `Annotations` and
//! `ModelExchange/SourceFiles` are skipped (tool-specific content); the `Enumeration` type
//! and `DisplayUnit` are not supported and reported as unexpected elements.
//!
//! The reader does not validate against the standard's semantic rules: call
//! [`ModelDescription::validate`] on the result for that.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use crate::error::ReadError;
use crate::types::{set_texts, text_fields, TEXT_ATTRIBUTES, *};

/// One parsed element.
pub(crate) struct Node {
    pub(crate) name: String,
    pub(crate) attrs: Vec<(String, String)>,
    pub(crate) children: Vec<Node>,
    pub(crate) position: u64,
}

/// The element tree as it is read: the open elements and, once closed, the root.
struct Tree {
    /// The elements opened and not yet closed, outermost first.
    open: Vec<Node>,
    /// The root element, once it is closed.
    root: Option<Node>,
}

impl Tree {
    /// The path of the innermost open element, `a/b/c` (empty outside the root).
    fn path(&self) -> String {
        self.open
            .iter()
            .map(|n| n.name.as_str())
            .collect::<Vec<_>>()
            .join("/")
    }

    /// The element of a start (or empty-element) tag with its attributes unescaped.
    fn element(&self, tag: &BytesStart<'_>, position: u64) -> Result<Node, ReadError> {
        let name = String::from_utf8_lossy(tag.name().as_ref()).into_owned();
        let element_path = || {
            let p = self.path();
            if p.is_empty() {
                name.clone()
            } else {
                format!("{p}/{name}")
            }
        };
        let mut attrs = Vec::new();
        for a in tag.attributes() {
            let a = a.map_err(|err| ReadError::BadAttribute {
                element: element_path(),
                position,
                message: err.to_string(),
            })?;
            let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
            let value = a
                .unescape_value()
                .map_err(|err| ReadError::BadAttribute {
                    element: element_path(),
                    position,
                    message: format!("attribute {key}: {err}"),
                })?
                .into_owned();
            attrs.push((key, value));
        }
        Ok(Node {
            name,
            attrs,
            children: Vec::new(),
            position,
        })
    }

    /// A new element: opened, or (an empty-element tag) closed at once. Refused after
    /// the root element.
    fn start(&mut self, node: Node, is_empty: bool) -> Result<(), ReadError> {
        if self.root.is_some() && self.open.is_empty() {
            return Err(ReadError::UnexpectedElement {
                element: node.name,
                parent: "the document after its root element".into(),
                position: node.position,
            });
        }
        if is_empty {
            self.attach(node);
        } else {
            self.open.push(node);
        }
        Ok(())
    }

    /// Closes the innermost open element.
    fn end(&mut self) {
        let node = self
            .open
            .pop()
            .expect("quick-xml checks that end tags match");
        self.attach(node);
    }

    /// A closed element: a child of the innermost open element, or the root.
    fn attach(&mut self, node: Node) {
        match self.open.last_mut() {
            Some(parent) => parent.children.push(node),
            None => self.root = Some(node),
        }
    }

    /// Character content, which no element of a model description has: only white space
    /// is accepted.
    fn text(&self, event: &Event<'_>) -> Result<(), ReadError> {
        let (element, text) = match event {
            Event::Text(t) => {
                let text = t.decode().map(|c| c.into_owned()).unwrap_or_default();
                if text.trim().is_empty() {
                    return Ok(());
                }
                let element = if self.open.is_empty() {
                    "the document".into()
                } else {
                    self.path()
                };
                (element, text)
            }
            Event::CData(_) => (self.path(), "<![CDATA[...]]>".into()),
            Event::GeneralRef(r) => (self.path(), format!("&{};", String::from_utf8_lossy(r))),
            _ => return Ok(()),
        };
        Err(ReadError::UnexpectedText { element, text })
    }
}

/// The document's element tree (its root element).
pub(crate) fn parse_tree(xml: &str) -> Result<Node, ReadError> {
    let mut reader = Reader::from_str(xml);
    reader.config_mut().trim_text(true);
    let mut tree = Tree {
        open: Vec::new(),
        root: None,
    };
    loop {
        let position = reader.buffer_position();
        let event = reader.read_event().map_err(|source| ReadError::Xml {
            position: reader.error_position(),
            source,
        })?;
        match &event {
            Event::Start(tag) => tree.start(tree.element(tag, position)?, false)?,
            Event::Empty(tag) => tree.start(tree.element(tag, position)?, true)?,
            Event::End(_) => tree.end(),
            Event::Text(_) | Event::CData(_) | Event::GeneralRef(_) => tree.text(&event)?,
            Event::Decl(_) | Event::Comment(_) | Event::PI(_) | Event::DocType(_) => {}
            Event::Eof => {
                if !tree.open.is_empty() {
                    return Err(ReadError::UnexpectedEof {
                        element: tree.path(),
                    });
                }
                break;
            }
        }
    }
    tree.root.ok_or(ReadError::WrongRoot {
        found: "no element at all".into(),
    })
}

/// Attribute access for one element: each attribute is taken at most once, and
/// [`Attrs::finish`] reports any the element does not define.
pub(crate) struct Attrs<'a> {
    pub(crate) element: String,
    items: Vec<(&'a str, &'a str, bool)>,
}

impl<'a> Attrs<'a> {
    pub(crate) fn new(node: &'a Node, element: String) -> Result<Self, ReadError> {
        let mut items: Vec<(&str, &str, bool)> = Vec::new();
        for (k, v) in &node.attrs {
            if items.iter().any(|(k2, _, _)| k2 == k) {
                return Err(ReadError::DuplicateAttribute {
                    element,
                    attribute: k.clone(),
                });
            }
            items.push((k, v, false));
        }
        Ok(Self { element, items })
    }

    pub(crate) fn raw(&mut self, key: &'static str) -> Option<&'a str> {
        let item = self.items.iter_mut().find(|(k, _, _)| *k == key)?;
        item.2 = true;
        Some(item.1)
    }

    pub(crate) fn invalid(&self, key: &str, value: &str, expected: &'static str) -> ReadError {
        ReadError::InvalidValue {
            element: self.element.clone(),
            attribute: key.to_string(),
            value: value.to_string(),
            expected,
        }
    }

    pub(crate) fn string(&mut self, key: &'static str) -> Option<String> {
        self.raw(key).map(str::to_string)
    }

    pub(crate) fn required(&mut self, key: &'static str) -> Result<String, ReadError> {
        self.string(key).ok_or_else(|| ReadError::MissingAttribute {
            element: self.element.clone(),
            attribute: key,
        })
    }

    pub(crate) fn parsed<T>(
        &mut self,
        key: &'static str,
        expected: &'static str,
        parse: impl Fn(&str) -> Option<T>,
    ) -> Result<Option<T>, ReadError> {
        match self.raw(key) {
            None => Ok(None),
            Some(v) => parse(v.trim())
                .map(Some)
                .ok_or_else(|| self.invalid(key, v, expected)),
        }
    }

    pub(crate) fn real(&mut self, key: &'static str) -> Result<Option<f64>, ReadError> {
        self.parsed(key, "an xs:double", parse_real)
    }

    fn int(&mut self, key: &'static str) -> Result<Option<i32>, ReadError> {
        self.parsed(key, "a 32-bit integer", |s| s.parse().ok())
    }

    pub(crate) fn uint(&mut self, key: &'static str) -> Result<Option<u32>, ReadError> {
        self.parsed(key, "an unsigned 32-bit integer", |s| s.parse().ok())
    }

    fn index(&mut self, key: &'static str) -> Result<Option<usize>, ReadError> {
        self.parsed(key, "an unsigned integer", |s| s.parse().ok())
    }

    pub(crate) fn boolean(&mut self, key: &'static str) -> Result<Option<bool>, ReadError> {
        self.parsed(key, "an xs:boolean (true, false, 1, 0)", |s| match s {
            "true" | "1" => Some(true),
            "false" | "0" => Some(false),
            _ => None,
        })
    }

    pub(crate) fn finish(self) -> Result<(), ReadError> {
        match self.items.iter().find(|(_, _, used)| !used) {
            None => Ok(()),
            Some((k, _, _)) => Err(ReadError::UnknownAttribute {
                element: self.element,
                attribute: k.to_string(),
            }),
        }
    }
}

/// Parses an `xs:double` lexical form: decimal/scientific, `INF`, `-INF`, `NaN`.
pub fn parse_real(s: &str) -> Option<f64> {
    match s {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        _ if !s.is_empty()
            && s.bytes()
                .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E')) =>
        {
            s.parse().ok()
        }
        _ => None,
    }
}

pub(crate) fn enum_attr<T>(
    a: &mut Attrs<'_>,
    key: &'static str,
    expected: &'static str,
    parse: fn(&str) -> Option<T>,
) -> Result<Option<T>, ReadError> {
    a.parsed(key, expected, parse)
}

pub(crate) fn unexpected(child: &Node, parent: &str) -> ReadError {
    ReadError::UnexpectedElement {
        element: child.name.clone(),
        parent: parent.to_string(),
        position: child.position,
    }
}

pub(crate) fn no_children(node: &Node, path: &str) -> Result<(), ReadError> {
    match node.children.first() {
        Some(c) => Err(unexpected(c, path)),
        None => Ok(()),
    }
}

/// The text of a document, which FMI requires to be UTF-8.
pub(crate) fn utf8(bytes: &[u8]) -> Result<&str, ReadError> {
    std::str::from_utf8(bytes).map_err(|e| ReadError::NotUtf8 {
        position: e.valid_up_to() as u64,
    })
}

/// The root element of a document, which must be `fmiModelDescription`.
pub(crate) fn parse_root(xml: &str) -> Result<Node, ReadError> {
    let root = parse_tree(xml)?;
    if root.name != "fmiModelDescription" {
        return Err(ReadError::WrongRoot {
            found: format!("<{}>", root.name),
        });
    }
    Ok(root)
}

/// The attributes of `fmiModelDescription` that FMI 2.0 and 3.0 share.
pub(crate) struct RootAttributes {
    /// `fmiVersion`.
    pub(crate) fmi_version: String,
    /// `modelName`.
    pub(crate) model_name: String,
    /// The version's identity attribute: `guid` (2.0) or `instantiationToken` (3.0).
    pub(crate) identity: String,
    /// The `TEXT_ATTRIBUTES`, in their order.
    pub(crate) texts: [Option<String>; 7],
    /// `variableNamingConvention`.
    pub(crate) variable_naming_convention: Option<NamingConvention>,
}

impl RootAttributes {
    /// Takes the shared attributes from the root's, with `identity` the name of the
    /// identity attribute.
    pub(crate) fn read(a: &mut Attrs<'_>, identity: &'static str) -> Result<Self, ReadError> {
        Ok(RootAttributes {
            fmi_version: a.required("fmiVersion")?,
            model_name: a.required("modelName")?,
            identity: a.required(identity)?,
            texts: TEXT_ATTRIBUTES.map(|key| a.string(key)),
            variable_naming_convention: enum_attr(
                a,
                "variableNamingConvention",
                "flat or structured",
                NamingConvention::parse,
            )?,
        })
    }
}

/// The children of the list element `node` (at `path`, without attributes), which
/// must all be `child` elements: each read by `item` with its 1-based position.
fn read_list<T>(
    node: &Node,
    path: &str,
    child: &str,
    item: impl Fn(&Node, usize) -> Result<T, ReadError>,
) -> Result<Vec<T>, ReadError> {
    Attrs::new(node, path.to_string())?.finish()?;
    node.children
        .iter()
        .enumerate()
        .map(|(i, c)| {
            if c.name != child {
                return Err(unexpected(c, path));
            }
            item(c, i + 1)
        })
        .collect()
}

fn read_co_simulation(node: &Node, path: &str) -> Result<CoSimulation, ReadError> {
    let mut a = Attrs::new(node, path.to_string())?;
    let cs = CoSimulation {
        model_identifier: a.required("modelIdentifier")?,
        needs_execution_tool: a.boolean("needsExecutionTool")?,
        can_handle_variable_communication_step_size: a
            .boolean("canHandleVariableCommunicationStepSize")?,
        can_interpolate_inputs: a.boolean("canInterpolateInputs")?,
        max_output_derivative_order: a.uint("maxOutputDerivativeOrder")?,
        can_run_asynchronuously: a.boolean("canRunAsynchronuously")?,
        capabilities: read_capabilities(&mut a)?,
    };
    finish_interface(a, node, path)?;
    Ok(cs)
}

fn read_model_exchange(node: &Node, path: &str) -> Result<ModelExchange, ReadError> {
    let mut a = Attrs::new(node, path.to_string())?;
    let me = ModelExchange {
        model_identifier: a.required("modelIdentifier")?,
        needs_execution_tool: a.boolean("needsExecutionTool")?,
        completed_integrator_step_not_needed: a.boolean("completedIntegratorStepNotNeeded")?,
        capabilities: read_capabilities(&mut a)?,
    };
    finish_interface(a, node, path)?;
    Ok(me)
}

/// The flags `ModelExchange` and `CoSimulation` share.
fn read_capabilities(a: &mut Attrs<'_>) -> Result<Capabilities, ReadError> {
    Ok(Capabilities {
        can_be_instantiated_only_once_per_process: a
            .boolean("canBeInstantiatedOnlyOncePerProcess")?,
        can_not_use_memory_management_functions: a.boolean("canNotUseMemoryManagementFunctions")?,
        can_get_and_set_fmu_state: a.boolean("canGetAndSetFMUstate")?,
        can_serialize_fmu_state: a.boolean("canSerializeFMUstate")?,
        provides_directional_derivative: a.boolean("providesDirectionalDerivative")?,
    })
}

/// The end of a `ModelExchange` or `CoSimulation` element: no attribute left unread, and
/// no child but `SourceFiles` (skipped).
fn finish_interface(a: Attrs<'_>, node: &Node, path: &str) -> Result<(), ReadError> {
    a.finish()?;
    match node.children.iter().find(|c| c.name != "SourceFiles") {
        Some(c) => Err(unexpected(c, path)),
        None => Ok(()),
    }
}

pub(crate) fn read_units(node: &Node, path: &str) -> Result<Vec<Unit>, ReadError> {
    read_list(node, path, "Unit", |u, i| {
        let upath = format!("{path}/Unit[{i}]");
        let mut a = Attrs::new(u, upath.clone())?;
        let name = a.required("name")?;
        a.finish()?;
        let upath = format!("{path}/Unit {name:?}");
        let mut base_unit = None;
        for c in &u.children {
            if c.name != "BaseUnit" {
                return Err(unexpected(c, &upath));
            }
            if base_unit.is_some() {
                return Err(ReadError::DuplicateElement {
                    element: c.name.clone(),
                    parent: upath,
                });
            }
            let bpath = format!("{upath}/BaseUnit");
            no_children(c, &bpath)?;
            let mut a = Attrs::new(c, bpath)?;
            base_unit = Some(BaseUnit {
                kg: a.int("kg")?.unwrap_or(0),
                m: a.int("m")?.unwrap_or(0),
                s: a.int("s")?.unwrap_or(0),
                a: a.int("A")?.unwrap_or(0),
                k: a.int("K")?.unwrap_or(0),
                mol: a.int("mol")?.unwrap_or(0),
                cd: a.int("cd")?.unwrap_or(0),
                rad: a.int("rad")?.unwrap_or(0),
                factor: a.real("factor")?,
                offset: a.real("offset")?,
            });
            a.finish()?;
        }
        Ok(Unit { name, base_unit })
    })
}

fn read_types(node: &Node, path: &str) -> Result<Vec<SimpleType>, ReadError> {
    read_list(node, path, "SimpleType", |t, i| {
        let mut a = Attrs::new(t, format!("{path}/SimpleType[{i}]"))?;
        let name = a.required("name")?;
        let description = a.string("description");
        a.finish()?;
        let tpath = format!("{path}/SimpleType {name:?}");
        let real = match t.children.as_slice() {
            [r] if r.name == "Real" => r,
            [] => {
                return Err(ReadError::MissingElement {
                    element: "Real",
                    parent: tpath,
                })
            }
            [r] => return Err(unexpected(r, &tpath)),
            [_, r, ..] => return Err(unexpected(r, &tpath)),
        };
        let rpath = format!("{tpath}/Real");
        no_children(real, &rpath)?;
        let mut a = Attrs::new(real, rpath)?;
        let simple_type = SimpleType {
            name,
            description,
            quantity: a.string("quantity"),
            unit: a.string("unit"),
            min: a.real("min")?,
            max: a.real("max")?,
            nominal: a.real("nominal")?,
        };
        a.finish()?;
        Ok(simple_type)
    })
}

pub(crate) fn read_log_categories(node: &Node, path: &str) -> Result<Vec<LogCategory>, ReadError> {
    read_list(node, path, "Category", |c, i| {
        let cpath = format!("{path}/Category[{i}]");
        no_children(c, &cpath)?;
        let mut a = Attrs::new(c, cpath)?;
        let category = LogCategory {
            name: a.required("name")?,
            description: a.string("description"),
        };
        a.finish()?;
        Ok(category)
    })
}

pub(crate) fn read_default_experiment(
    node: &Node,
    path: &str,
) -> Result<DefaultExperiment, ReadError> {
    no_children(node, path)?;
    let mut a = Attrs::new(node, path.to_string())?;
    let e = DefaultExperiment {
        start_time: a.real("startTime")?,
        stop_time: a.real("stopTime")?,
        tolerance: a.real("tolerance")?,
        step_size: a.real("stepSize")?,
    };
    a.finish()?;
    Ok(e)
}

fn read_variable(node: &Node, path: &str, i: usize) -> Result<ScalarVariable, ReadError> {
    let mut a = Attrs::new(node, format!("{path}/ScalarVariable[{i}]"))?;
    let name = a.required("name")?;
    a.element = format!("{path}/ScalarVariable[{i}] {name:?}");
    let vpath = a.element.clone();
    let value_reference = a
        .uint("valueReference")?
        .ok_or_else(|| ReadError::MissingAttribute {
            element: vpath.clone(),
            attribute: "valueReference",
        })?;
    let description = a.string("description");
    let causality = enum_attr(
        &mut a,
        "causality",
        "one of parameter, calculatedParameter, input, output, local, independent",
        Causality::parse,
    )?;
    let variability = enum_attr(
        &mut a,
        "variability",
        "one of constant, fixed, tunable, discrete, continuous",
        Variability::parse,
    )?;
    let initial = enum_attr(
        &mut a,
        "initial",
        "one of exact, approx, calculated",
        Initial::parse,
    )?;
    let can_handle_multiple_set_per_time_instant =
        a.boolean("canHandleMultipleSetPerTimeInstant")?;
    a.finish()?;

    let mut var_type = None;
    for c in &node.children {
        if c.name == "Annotations" {
            continue;
        }
        if var_type.is_some() {
            return Err(unexpected(c, &vpath));
        }
        let tpath = format!("{vpath}/{}", c.name);
        if !matches!(c.name.as_str(), "Real" | "Integer" | "Boolean" | "String") {
            return Err(unexpected(c, &vpath));
        }
        no_children(c, &tpath)?;
        let mut t = Attrs::new(c, tpath)?;
        var_type = Some(match c.name.as_str() {
            "Real" => VariableType::Real(RealType {
                declared_type: t.string("declaredType"),
                quantity: t.string("quantity"),
                unit: t.string("unit"),
                start: t.real("start")?,
                min: t.real("min")?,
                max: t.real("max")?,
                nominal: t.real("nominal")?,
                derivative: t.index("derivative")?,
            }),
            "Integer" => VariableType::Integer(IntegerType {
                start: t.int("start")?,
                min: t.int("min")?,
                max: t.int("max")?,
            }),
            "Boolean" => VariableType::Boolean(BooleanType {
                start: t.boolean("start")?,
            }),
            _ => VariableType::String(StringType {
                start: t.string("start"),
            }),
        });
        t.finish()?;
    }
    let var_type = var_type.ok_or(ReadError::MissingElement {
        element: "Real|Integer|Boolean|String",
        parent: vpath,
    })?;
    Ok(ScalarVariable {
        name,
        value_reference,
        description,
        causality,
        variability,
        initial,
        can_handle_multiple_set_per_time_instant,
        var_type,
    })
}

fn read_unknowns(node: &Node, path: &str) -> Result<Vec<Unknown>, ReadError> {
    read_list(node, path, "Unknown", |u, i| {
        let upath = format!("{path}/Unknown[{i}]");
        no_children(u, &upath)?;
        let mut a = Attrs::new(u, upath.clone())?;
        let index = a.index("index")?.ok_or(ReadError::MissingAttribute {
            element: upath,
            attribute: "index",
        })?;
        let dependencies = a.parsed("dependencies", "a list of unsigned integers", |s| {
            s.split_whitespace().map(|x| x.parse().ok()).collect()
        })?;
        let dependencies_kind = a.parsed(
            "dependenciesKind",
            "a list of dependent, constant, fixed, tunable, discrete",
            |s| s.split_whitespace().map(DependencyKind::parse).collect(),
        )?;
        a.finish()?;
        Ok(Unknown {
            index,
            dependencies,
            dependencies_kind,
        })
    })
}

fn read_structure(node: &Node, path: &str) -> Result<ModelStructure, ReadError> {
    Attrs::new(node, path.to_string())?.finish()?;
    let mut ms = ModelStructure::default();
    let order = ["Outputs", "Derivatives", "InitialUnknowns"];
    let mut last = None;
    for c in &node.children {
        let Some(pos) = order.iter().position(|n| *n == c.name) else {
            return Err(unexpected(c, path));
        };
        if last.is_some_and(|l| pos <= l) {
            if last == Some(pos) {
                return Err(ReadError::DuplicateElement {
                    element: c.name.clone(),
                    parent: path.to_string(),
                });
            }
            return Err(unexpected(c, &format!("{path} (out of schema order)")));
        }
        last = Some(pos);
        let list = read_unknowns(c, &format!("{path}/{}", c.name))?;
        match pos {
            0 => ms.outputs = list,
            1 => ms.derivatives = list,
            _ => ms.initial_unknowns = list,
        }
    }
    Ok(ms)
}

/// The path of the root element.
const ROOT: &str = "fmiModelDescription";

/// The children of the 2.0 `fmiModelDescription` in schema order; each at most once,
/// `ModelVariables` and `ModelStructure` required.
const ORDER: [&str; 9] = [
    "ModelExchange",
    "CoSimulation",
    "UnitDefinitions",
    "TypeDefinitions",
    "LogCategories",
    "DefaultExperiment",
    "VendorAnnotations",
    "ModelVariables",
    "ModelStructure",
];

/// The 2.0 description with the root's attributes and no children yet.
fn read_root_attributes(root: &Node, path: &str) -> Result<ModelDescription, ReadError> {
    let mut a = Attrs::new(root, path.to_string())?;
    let shared = RootAttributes::read(&mut a, "guid")?;
    let number_of_event_indicators = a.uint("numberOfEventIndicators")?;
    a.finish()?;
    let mut md = ModelDescription {
        fmi_version: shared.fmi_version,
        model_name: shared.model_name,
        guid: shared.identity,
        variable_naming_convention: shared.variable_naming_convention,
        number_of_event_indicators,
        ..ModelDescription::default()
    };
    set_texts(text_fields!(md, mut), shared.texts);
    Ok(md)
}

/// The position in [`ORDER`] of the root's child `c`, which must come after the child
/// before it (at `last`).
fn child_position(c: &Node, last: Option<usize>, path: &str) -> Result<usize, ReadError> {
    let Some(pos) = ORDER.iter().position(|n| *n == c.name) else {
        return Err(unexpected(c, path));
    };
    if let Some(l) = last {
        if pos == l {
            return Err(ReadError::DuplicateElement {
                element: c.name.clone(),
                parent: path.into(),
            });
        }
        if pos < l {
            return Err(unexpected(
                c,
                &format!("{path} (schema order: it must come before <{}>)", ORDER[l]),
            ));
        }
    }
    Ok(pos)
}

/// Reads the root's children into `md`, in schema order.
fn read_root_children(md: &mut ModelDescription, root: &Node, path: &str) -> Result<(), ReadError> {
    let mut last: Option<usize> = None;
    let mut seen_variables = false;
    let mut seen_structure = false;
    for c in &root.children {
        let pos = child_position(c, last, path)?;
        last = Some(pos);
        let cpath = format!("{path}/{}", c.name);
        match pos {
            0 => md.model_exchange = Some(read_model_exchange(c, &cpath)?),
            1 => md.co_simulation = Some(read_co_simulation(c, &cpath)?),
            2 => md.unit_definitions = read_units(c, &cpath)?,
            3 => md.type_definitions = read_types(c, &cpath)?,
            4 => md.log_categories = read_log_categories(c, &cpath)?,
            5 => md.default_experiment = Some(read_default_experiment(c, &cpath)?),
            6 => {}
            7 => {
                seen_variables = true;
                md.model_variables = read_model_variables(c, &cpath)?;
            }
            _ => {
                seen_structure = true;
                md.model_structure = read_structure(c, &cpath)?;
            }
        }
    }
    for (seen, element) in [
        (seen_variables, "ModelVariables"),
        (seen_structure, "ModelStructure"),
    ] {
        if !seen {
            return Err(ReadError::MissingElement {
                element,
                parent: path.into(),
            });
        }
    }
    Ok(())
}

/// `ModelVariables`: its `ScalarVariable`s.
fn read_model_variables(node: &Node, path: &str) -> Result<Vec<ScalarVariable>, ReadError> {
    read_list(node, path, "ScalarVariable", |v, i| {
        read_variable(v, path, i)
    })
}

/// The `fmiVersion` of a `modelDescription.xml` document (UTF-8 bytes): what decides
/// whether [`ModelDescription::from_xml_bytes`] (`2.0`) or
/// [`crate::fmi3::ModelDescription3::from_xml_bytes`] (`3.0`) reads it.
pub fn fmi_version(bytes: &[u8]) -> Result<String, ReadError> {
    let root = parse_root(utf8(bytes)?)?;
    Attrs::new(&root, "fmiModelDescription".to_string())?.required("fmiVersion")
}

impl ModelDescription {
    /// Parses a `modelDescription.xml` document (see the module docs for what is accepted).
    ///
    /// The result is not validated; call [`ModelDescription::validate`] for the standard's
    /// rules and [`ModelDescription::check_guid`] to detect a stale GUID.
    pub fn from_xml_str(xml: &str) -> Result<Self, ReadError> {
        let root = parse_root(xml)?;
        let mut md = read_root_attributes(&root, ROOT)?;
        read_root_children(&mut md, &root, ROOT)?;
        Ok(md)
    }

    /// [`Self::from_xml_str`] on bytes (which must be UTF-8, as FMI 2.0 requires).
    pub fn from_xml_bytes(bytes: &[u8]) -> Result<Self, ReadError> {
        Self::from_xml_str(utf8(bytes)?)
    }
}
