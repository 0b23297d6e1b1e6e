//! `documentation/index.html` of an FMU (FMI 2.0 §2.3 and FMI 3.0 §2.5 reserve the folder
//! for it): what an engineer importing the FMU into a tool needs without opening the XML —
//! the FMI version and the interface types the archive offers, the model equations in
//! brief, every variable with causality, unit, start value and description, the
//! platforms it carries binaries for, the configuration the FMU was exported from, and
//! for a controller its provenance. One page layout serves both versions: a
//! [`Summary`] of either schema's description is what it shows.

use std::fmt::Write as _;

use fmi2::identity::{FmiVersion, Platform};
use modeldescription::fmi3::{ModelDescription3, Start, Type3, Variable3};
use modeldescription::{DefaultExperiment, ModelDescription, ScalarVariable, VariableType};

/// Escapes text for HTML element content and attribute values.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// What goes on the page besides the model description.
#[derive(Debug, Clone)]
pub struct DocExtras<'a> {
    /// The model equations in brief (an HTML fragment from the model crate).
    pub equations_html: &'a str,
    /// Titled text blocks shown verbatim (the exported configuration, the
    /// controller's provenance).
    pub blocks: Vec<(&'a str, String)>,
    /// The platforms whose binaries the archive carries.
    pub platforms: &'a [Platform],
}

/// How each platform's binary is built and what it was tested with.
fn platform_row(version: FmiVersion, p: Platform, identifier: &str) -> String {
    let dir = version.platform_dir(p);
    let file = format!("binaries/{dir}/{identifier}.{}", p.library_extension());
    let (built, tested) = match (version, p) {
        (_, Platform::Linux64) => (
            "x86_64-unknown-linux-gnu, linked against glibc 2.17 (loads on RHEL 7 / Ubuntu \
             18.04 and newer)",
            match version {
                FmiVersion::Fmi2 => {
                    "fmpy (validate, simulate), the native and the fmpy master, a C master, fuzzing"
                }
                FmiVersion::Fmi3 => {
                    "fmpy (validate; the FMI 2.0 FMUs' co-simulation reproduced bit for bit; \
                     the plant's Model Exchange against the exact solution and its \
                     directional derivatives)"
                }
            },
        ),
        (FmiVersion::Fmi2, Platform::Win64) => (
            "x86_64-pc-windows-gnu, C runtime linked in: imports only Windows system DLLs \
             (Windows 10 and newer)",
            "the same C master and call sequences as linux64 under wine64, outputs equal to \
             the linux64 library's; misuse and fuzzing",
        ),
        (FmiVersion::Fmi3, Platform::Win64) => (
            "x86_64-pc-windows-gnu, C runtime linked in: imports only Windows system DLLs \
             (Windows 10 and newer)",
            "its export table (only the fmi3* API) and import table; the code is the \
             x86_64-linux library's",
        ),
    };
    format!(
        "<tr><td>{}</td><td><code>{}</code></td><td>{}</td><td>{}</td></tr>\n",
        dir,
        esc(&file),
        built,
        tested
    )
}

/// One row of the page's variable table.
#[derive(Debug, Clone, PartialEq)]
pub struct VariableRow {
    /// The variable's name.
    pub name: String,
    /// Its value reference.
    pub value_reference: u32,
    /// Its type (`Real`, `Float64[4]`, …).
    pub ty: String,
    /// Its causality (`local` when absent).
    pub causality: &'static str,
    /// Its variability (`continuous` when absent).
    pub variability: &'static str,
    /// Its unit (empty when none).
    pub unit: String,
    /// Its start value(s) (empty when none).
    pub start: String,
    /// Its description (empty when none).
    pub description: String,
}

/// What the page shows of a modelDescription.xml, from either FMI version's schema.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The FMI version of the description.
    pub version: FmiVersion,
    /// `modelName`.
    pub model_name: String,
    /// The model identifier of the interfaces (the binaries' file stem).
    pub model_identifier: String,
    /// `description`.
    pub description: Option<String>,
    /// The name of the fingerprint the FMU checks at instantiation (`GUID`,
    /// `instantiation token`) and its value.
    pub token: (&'static str, String),
    /// `version`, `author`, `copyright`, `license`, `generationTool`,
    /// `generationDateAndTime`.
    pub metadata: [Option<String>; 6],
    /// The interface types offered (`Co-Simulation`, `Model Exchange`).
    pub interfaces: Vec<&'static str>,
    /// `DefaultExperiment`.
    pub default_experiment: Option<DefaultExperiment>,
    /// Every variable, in the description's order.
    pub variables: Vec<VariableRow>,
}

fn start_text(t: &VariableType) -> String {
    match t {
        VariableType::Real(r) => r.start.map(|v| format!("{v:e}")).unwrap_or_default(),
        VariableType::Integer(i) => i.start.map(|v| v.to_string()).unwrap_or_default(),
        VariableType::Boolean(b) => b.start.map(|v| v.to_string()).unwrap_or_default(),
        VariableType::String(s) => s.start.clone().unwrap_or_default(),
    }
}

fn type_and_unit(t: &VariableType) -> (&'static str, String) {
    match t {
        VariableType::Real(r) => ("Real", r.unit.clone().unwrap_or_default()),
        VariableType::Integer(_) => ("Integer", String::new()),
        VariableType::Boolean(_) => ("Boolean", String::new()),
        VariableType::String(_) => ("String", String::new()),
    }
}

/// The start values of an FMI 3.0 variable, space-separated (floats as in the FMI 2.0
/// table, integers without a fraction).
fn start_text3(ty: Type3, start: &Option<Start>) -> String {
    let items: Vec<String> = match start {
        None => Vec::new(),
        Some(Start::Numbers(xs)) if ty.is_float() => xs.iter().map(|v| format!("{v:e}")).collect(),
        Some(Start::Numbers(xs)) => xs.iter().map(|v| format!("{v}")).collect(),
        Some(Start::Booleans(bs)) => bs.iter().map(|b| b.to_string()).collect(),
        Some(Start::Strings(ss)) => ss.clone(),
    };
    items.join(" ")
}

/// The interface types an FMU offers and its model identifier (Co-Simulation's, else
/// Model Exchange's, else the model name), from the identifiers of its interfaces.
fn interfaces(
    co_simulation: Option<&str>,
    model_exchange: Option<&str>,
    model_name: &str,
) -> (Vec<&'static str>, String) {
    let mut offered = Vec::new();
    if co_simulation.is_some() {
        offered.push("Co-Simulation");
    }
    if model_exchange.is_some() {
        offered.push("Model Exchange");
    }
    let identifier = co_simulation.or(model_exchange).unwrap_or(model_name);
    (offered, identifier.to_string())
}

/// The [`Summary`] of a description of either version: `$md` the description,
/// `$version` its FMI version, `$token` the name and value of its fingerprint,
/// `$co_simulation` and `$model_exchange` the model identifiers of its interfaces,
/// `$row` the [`VariableRow`] of one of its variables.
macro_rules! summary {
    ($md:expr, $version:expr, $token:expr, $co_simulation:expr, $model_exchange:expr, $row:expr) => {{
        let md = $md;
        let (interfaces, model_identifier) =
            interfaces($co_simulation, $model_exchange, &md.model_name);
        Summary {
            version: $version,
            model_name: md.model_name.clone(),
            model_identifier,
            description: md.description.clone(),
            token: $token,
            metadata: [
                md.version.clone(),
                md.author.clone(),
                md.copyright.clone(),
                md.license.clone(),
                md.generation_tool.clone(),
                md.generation_date_and_time.clone(),
            ],
            interfaces,
            default_experiment: md.default_experiment.clone(),
            variables: md.model_variables.iter().map($row).collect(),
        }
    }};
}

/// The table row of an FMI 2.0 variable.
fn variable_row(v: &ScalarVariable) -> VariableRow {
    let (ty, unit) = type_and_unit(&v.var_type);
    VariableRow {
        name: v.name.clone(),
        value_reference: v.value_reference,
        ty: ty.to_string(),
        causality: v.causality.map(|c| c.as_str()).unwrap_or("local"),
        variability: v.variability.map(|c| c.as_str()).unwrap_or("continuous"),
        unit,
        start: start_text(&v.var_type),
        description: v.description.clone().unwrap_or_default(),
    }
}

/// The table row of an FMI 3.0 variable: its type with the array dimensions, if any
/// (`Float64[4]`; a dimension set by a structural parameter as `vr N`).
fn variable_row3(v: &Variable3) -> VariableRow {
    let dims: Vec<String> = v
        .dimensions
        .iter()
        .map(|d| match (d.start, d.value_reference) {
            (Some(n), _) => n.to_string(),
            (None, Some(vr)) => format!("vr {vr}"),
            (None, None) => "?".into(),
        })
        .collect();
    let ty = if dims.is_empty() {
        v.ty.as_str().to_string()
    } else {
        format!("{}[{}]", v.ty.as_str(), dims.join(", "))
    };
    VariableRow {
        name: v.name.clone(),
        value_reference: v.value_reference,
        ty,
        causality: if v.structural_parameter {
            "structuralParameter"
        } else {
            v.effective_causality().as_str()
        },
        variability: v.effective_variability().as_str(),
        unit: v.unit.clone().unwrap_or_default(),
        start: start_text3(v.ty, &v.start),
        description: v.description.clone().unwrap_or_default(),
    }
}

impl From<&ModelDescription> for Summary {
    fn from(md: &ModelDescription) -> Summary {
        summary!(
            md,
            FmiVersion::Fmi2,
            ("GUID", md.guid.clone()),
            md.co_simulation
                .as_ref()
                .map(|c| c.model_identifier.as_str()),
            md.model_exchange
                .as_ref()
                .map(|m| m.model_identifier.as_str()),
            variable_row
        )
    }
}

impl From<&ModelDescription3> for Summary {
    fn from(md: &ModelDescription3) -> Summary {
        summary!(
            md,
            FmiVersion::Fmi3,
            ("instantiation token", md.instantiation_token.clone()),
            md.co_simulation
                .as_ref()
                .map(|c| c.interface.model_identifier.as_str()),
            md.model_exchange
                .as_ref()
                .map(|m| m.interface.model_identifier.as_str()),
            variable_row3
        )
    }
}

/// The page for the description `md` summarizes (self-contained HTML, no external
/// resources).
pub fn index_html(md: &Summary, extras: &DocExtras<'_>) -> String {
    let mut h = String::new();
    let opt = |v: &Option<String>| esc(v.as_deref().unwrap_or("–"));
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{name}</title><style>\
         body{{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:2px 6px;\
         text-align:left}}pre{{background:#f4f4f4;padding:.6em;overflow-x:auto}}\
         </style></head><body>\n<h1>{name}</h1>\n<p>{desc}</p>\n",
        name = esc(&md.model_name),
        desc = opt(&md.description),
    );
    let [version, author, copyright, license, tool, date] = &md.metadata;
    let _ = write!(
        h,
        "<table>\n<tr><th>FMI version</th><td>{}</td></tr>\n\
         <tr><th>interfaces</th><td>{}</td></tr>\n\
         <tr><th>{}</th><td>{}</td></tr>\n<tr><th>version</th><td>{}</td></tr>\n\
         <tr><th>author</th><td>{}</td></tr>\n<tr><th>copyright</th><td>{}</td></tr>\n\
         <tr><th>license</th><td>{}</td></tr>\n<tr><th>generated by</th><td>{}</td></tr>\n\
         <tr><th>generated at</th><td>{}</td></tr>\n</table>\n",
        md.version.as_str(),
        md.interfaces.join(", "),
        md.token.0,
        esc(&md.token.1),
        opt(version),
        opt(author),
        opt(copyright),
        opt(license),
        opt(tool),
        opt(date),
    );
    h.push_str(
        "<h2>Platforms</h2>\n<table>\n<tr><th>platform</th><th>binary</th><th>built for</th>\
         <th>tested with</th></tr>\n",
    );
    for p in extras.platforms {
        h.push_str(&platform_row(md.version, *p, &md.model_identifier));
    }
    h.push_str("</table>\n");
    let _ = write!(h, "<h2>Model</h2>\n{}\n", extras.equations_html);
    if let Some(e) = &md.default_experiment {
        let f = |v: Option<f64>| v.map(|x| format!("{x}")).unwrap_or_else(|| "–".into());
        let _ = writeln!(
            h,
            "<p>Default experiment: start {} s, stop {} s, step {} s.</p>",
            f(e.start_time),
            f(e.stop_time),
            f(e.step_size)
        );
    }
    h.push_str(
        "<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>vr</th><th>type</th>\
         <th>causality</th><th>variability</th><th>unit</th><th>start</th>\
         <th>description</th></tr>\n",
    );
    for v in &md.variables {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td></tr>",
            esc(&v.name),
            v.value_reference,
            esc(&v.ty),
            v.causality,
            v.variability,
            esc(&v.unit),
            esc(&v.start),
            esc(&v.description),
        );
    }
    h.push_str("</table>\n");
    for (title, text) in &extras.blocks {
        let _ = write!(h, "<h2>{}</h2>\n<pre>{}</pre>\n", esc(title), esc(text));
    }
    h.push_str("</body></html>\n");
    h
}
