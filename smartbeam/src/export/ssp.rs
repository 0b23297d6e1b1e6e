//! The coupled beam as an SSP 1.0 archive: `SmartBeamSystem.ssp`, for SSP tools
//! (fmpy's `fmpy.ssp`, OMSimulator) and for wiring the beam into a larger system
//! such as a building model.
//!
//! ```text
//! SmartBeamSystem.ssp (zip)
//! ├── SystemStructure.ssd              the system (below), components wired
//! ├── SystemStructureWithInterface.ssd the same with the system's own connectors
//! └── resources/
//!     ├── SmartBeamPlant.fmu           `export_plant` of the config's [beam]
//!     └── SmartBeamController.fmu      `export_controller` of the controller file
//! ```
//!
//! `SystemStructure.ssd` (SSP 1.0: the archive's default system structure; every
//! other `.ssd` file in its root is a variant of it) describes one system
//! `SmartBeamSystem` with two components, `plant` and `controller`, and the
//! wiring of the native master ([`Wiring::Components`]):
//!
//! * connections plant `w[i]` → controller `y[i]` (measured deflections) and
//!   controller `u[i]` → plant `u[i]` (actuator voltages), each naming both its
//!   start and its end element, which OSP libcosim's SSP loader requires;
//! * the plant's inputs `p_wind` \[Pa\] and `a_base` [m/s²] as component
//!   connectors, which a master sets on the component (`plant.p_wind`; the
//!   plant's `d[j]` generalized forces are left out: they stay 0);
//!
//! The variant `SystemStructureWithInterface.ssd` ([`Wiring::SystemConnectors`])
//! adds the system's own connectors, for embedding the beam in a larger system
//! and for masters that drive a system's inputs (fmpy's `simulate_ssp`):
//!
//! * top-level inputs `p_wind` and `a_base` → the plant's inputs of the same name;
//! * top-level outputs: every plant output (`w[i]`, `psi[i]`, `v_sensor[i]`,
//!   `base_shear`, `base_moment`) and the controller's `u[i]` and
//!   `saturation_count`, under their own names;
//! * these connections have no start or end element on the system side (SSP 1.0:
//!   a connection without `startElement`/`endElement` names a connector of the
//!   system itself), which libcosim does not load.
//!
//! Both variants have:
//!
//! * the FMUs' parameters as connectors of kind `parameter`, with their values
//!   (the FMUs' start values, i.e. the config's and the controller file's) in a
//!   `ParameterBinding` per component (inline `ssv:ParameterSet`);
//! * the units of all these connectors (from the FMUs' unit definitions) and a
//!   `DefaultExperiment` of `[simulation] duration`.
//!
//! SSP has no communication step; a master picks its own (the native master's
//! is `[simulation] step`). The archive is written to a temporary file in the
//! output directory, synced and renamed, so a failure leaves nothing behind.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use modeldescription::{
    format_real, Causality, ModelDescription, ScalarVariable, Unit, VariableType,
};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

use super::ExportError;
use crate::config::Config;
use crate::coupling::Coupling;
use crate::output::ScratchDir;

/// File name of the archive.
pub const SSP_FILE: &str = "SmartBeamSystem.ssp";
/// File name of the default variant ([`Wiring::Components`]).
pub const SSD_FILE: &str = "SystemStructure.ssd";
/// File name of the variant with the system's own connectors
/// ([`Wiring::SystemConnectors`]).
pub const INTERFACE_SSD_FILE: &str = "SystemStructureWithInterface.ssd";

/// Which connectors and connections a `.ssd` has (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wiring {
    /// The components and the connections between them only: every connection
    /// names both elements (the form OSP libcosim loads).
    Components,
    /// Also the system's own input and output connectors and their connections
    /// to the components.
    SystemConnectors,
}
/// Name of the system (and of the `.ssd`'s description).
pub const SYSTEM_NAME: &str = "SmartBeamSystem";
/// Component name of the plant FMU in the system.
pub const PLANT: &str = "plant";
/// Component name of the controller FMU in the system.
pub const CONTROLLER: &str = "controller";

const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

/// Exports both FMUs (plant of `config.beam`, controller of the file
/// `controller`) and writes `<out_dir>/SmartBeamSystem.ssp`; returns its path.
pub fn export_ssp(
    config: &Config,
    controller: &Path,
    platforms: &[fmi2::identity::Platform],
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    let scratch = ScratchDir::new("export-ssp")?;
    let plant = super::export_plant(&config.beam, platforms, scratch.path())?;
    let ctrl = super::controller::export_controller(controller, platforms, scratch.path())?;
    let plant_bytes = read(&plant)?;
    let ctrl_bytes = read(&ctrl)?;
    let plant_md = model_description(&plant, &plant_bytes)?;
    let ctrl_md = model_description(&ctrl, &ctrl_bytes)?;
    let stop = config.simulation.duration;
    let ssd = system_structure(&plant_md, &ctrl_md, stop, Wiring::Components)?;
    let interface = system_structure(&plant_md, &ctrl_md, stop, Wiring::SystemConnectors)?;
    let entries = [
        (SSD_FILE.to_string(), ssd.into_bytes()),
        (INTERFACE_SSD_FILE.to_string(), interface.into_bytes()),
        (resource(&plant), plant_bytes),
        (resource(&ctrl), ctrl_bytes),
    ];
    write_archive(out_dir, &entries)
}

fn read(path: &Path) -> Result<Vec<u8>, ExportError> {
    std::fs::read(path).map_err(|source| ExportError::Io {
        action: "reading",
        path: path.display().to_string(),
        source,
    })
}

/// `resources/<file name>` of an FMU inside the archive.
fn resource(fmu: &Path) -> String {
    let name = fmu
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!("resources/{name}")
}

/// The modelDescription.xml inside an `.fmu` archive's bytes.
fn model_description(fmu: &Path, bytes: &[u8]) -> Result<ModelDescription, ExportError> {
    let zerr = |e: zip::result::ZipError| ExportError::Zip {
        path: fmu.display().to_string(),
        message: e.to_string(),
    };
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(zerr)?;
    let mut xml = Vec::new();
    zip.by_name("modelDescription.xml")
        .map_err(zerr)?
        .read_to_end(&mut xml)
        .map_err(|source| ExportError::Io {
            action: "reading modelDescription.xml of",
            path: fmu.display().to_string(),
            source,
        })?;
    ModelDescription::from_xml_bytes(&xml)
        .map_err(|e| ExportError::Model(format!("{}: {e}", fmu.display())))
}

/// Writes the zip entries to `<out_dir>/SmartBeamSystem.ssp` atomically
/// ([`crate::output`]). Public so that the tests check its atomicity without
/// exporting both FMUs.
pub fn write_archive(
    out_dir: &Path,
    entries: &[(String, Vec<u8>)],
) -> Result<PathBuf, ExportError> {
    super::write_zip_archive(out_dir, SSP_FILE, |zip, opts| {
        zip.add_directory("resources/", opts)?;
        for (name, bytes) in entries {
            zip.start_file(name.as_str(), opts)?;
            zip.write_all(bytes)?;
        }
        Ok(())
    })
}

/// A connector: name, kind, SSP type element and unit.
struct Connector {
    name: String,
    kind: &'static str,
    type_name: &'static str,
    unit: Option<String>,
}

impl Connector {
    fn of(v: &ScalarVariable, kind: &'static str) -> Connector {
        let (type_name, unit) = match &v.var_type {
            VariableType::Real(r) => ("ssc:Real", r.unit.clone()),
            VariableType::Integer(_) => ("ssc:Integer", None),
            VariableType::Boolean(_) => ("ssc:Boolean", None),
            VariableType::String(_) => ("ssc:String", None),
        };
        Connector {
            name: v.name.clone(),
            kind,
            type_name,
            unit,
        }
    }

    fn renamed(mut self, name: &str, kind: &'static str) -> Connector {
        self.name = name.to_string();
        self.kind = kind;
        self
    }
}

fn with_causality(md: &ModelDescription, c: Causality) -> Vec<&ScalarVariable> {
    md.model_variables
        .iter()
        .filter(|v| v.causality == Some(c))
        .collect()
}

fn find<'a>(
    md: &'a ModelDescription,
    name: &str,
    c: Causality,
) -> Result<&'a ScalarVariable, ExportError> {
    md.model_variables
        .iter()
        .find(|v| v.name == name && v.causality == Some(c))
        .ok_or_else(|| {
            ExportError::Model(format!("{} has no {c:?} variable `{name}`", md.model_name))
        })
}

/// One parameter value: name, SSV type element, value text, unit.
type ParameterValue = (String, &'static str, String, Option<String>);

fn parameter_values(md: &ModelDescription) -> Result<Vec<ParameterValue>, ExportError> {
    with_causality(md, Causality::Parameter)
        .into_iter()
        .map(|v| {
            let missing = || {
                ExportError::Model(format!(
                    "{}: parameter `{}` has no start value",
                    md.model_name, v.name
                ))
            };
            Ok(match &v.var_type {
                VariableType::Real(r) => (
                    v.name.clone(),
                    "ssv:Real",
                    format_real(r.start.ok_or_else(missing)?),
                    r.unit.clone(),
                ),
                VariableType::Integer(i) => (
                    v.name.clone(),
                    "ssv:Integer",
                    i.start.ok_or_else(missing)?.to_string(),
                    None,
                ),
                VariableType::Boolean(b) => (
                    v.name.clone(),
                    "ssv:Boolean",
                    b.start.ok_or_else(missing)?.to_string(),
                    None,
                ),
                VariableType::String(s) => (
                    v.name.clone(),
                    "ssv:String",
                    s.start.clone().ok_or_else(missing)?,
                    None,
                ),
            })
        })
        .collect()
}

/// The `.ssd` text for the two FMUs' descriptions with the given wiring (see the
/// module docs).
pub fn system_structure(
    plant: &ModelDescription,
    controller: &ModelDescription,
    stop_time: f64,
    wiring: Wiring,
) -> Result<String, ExportError> {
    let layout = SystemLayout::new(plant, controller, wiring)?;
    let interface = wiring == Wiring::SystemConnectors;
    let mut x = Xml::new();
    x.decl();
    x.open(
        "ssd:SystemStructureDescription",
        &[
            ("xmlns:ssd", NS_SSD),
            ("xmlns:ssc", NS_SSC),
            ("xmlns:ssv", NS_SSV),
            ("version", "1.0"),
            (
                "name",
                if interface {
                    "SmartBeamSystemWithInterface"
                } else {
                    SYSTEM_NAME
                },
            ),
            (
                "generationTool",
                concat!("smartbeam ", env!("CARGO_PKG_VERSION")),
            ),
        ],
    );
    x.open(
        "ssd:System",
        &[
            ("name", SYSTEM_NAME),
            (
                "description",
                "Smart cantilever beam: plant FMU and H-infinity controller FMU in closed loop",
            ),
        ],
    );
    if !layout.system.is_empty() {
        x.connectors(&layout.system);
    }
    x.open("ssd:Elements", &[]);
    write_component(&mut x, PLANT, plant, &layout.plant)?;
    write_component(&mut x, CONTROLLER, controller, &layout.controller)?;
    x.close("ssd:Elements");
    x.open("ssd:Connections", &[]);
    for (se, sc, ee, ec) in &layout.links {
        let mut attrs: Vec<(&str, &str)> = Vec::new();
        if !se.is_empty() {
            attrs.push(("startElement", se));
        }
        attrs.push(("startConnector", sc));
        if !ee.is_empty() {
            attrs.push(("endElement", ee));
        }
        attrs.push(("endConnector", ec));
        x.empty("ssd:Connection", &attrs);
    }
    x.close("ssd:Connections");
    x.close("ssd:System");
    if !layout.units.is_empty() {
        write_units(&mut x, &layout.units);
    }
    let stop = format_real(stop_time);
    x.empty(
        "ssd:DefaultExperiment",
        &[("startTime", "0.0"), ("stopTime", &stop)],
    );
    x.close("ssd:SystemStructureDescription");
    Ok(x.finish())
}

/// A connection: start element, start connector, end element, end connector (an
/// empty element is the system itself).
type Link<'a> = (&'a str, String, &'a str, String);

/// What the `.ssd` declares, before it is written: the connectors of the system and
/// of each component, the connections, and the units any connector uses.
struct SystemLayout<'a> {
    system: Vec<Connector>,
    plant: Vec<Connector>,
    controller: Vec<Connector>,
    links: Vec<Link<'a>>,
    units: BTreeMap<String, &'a Unit>,
}

impl<'a> SystemLayout<'a> {
    /// The layout of the two FMUs wired by the one coupling rule; with
    /// [`Wiring::SystemConnectors`] the system also exposes the wind and ground inputs
    /// and every output.
    fn new(
        plant: &'a ModelDescription,
        controller: &'a ModelDescription,
        wiring: Wiring,
    ) -> Result<Self, ExportError> {
        let coupling = Coupling::new(plant, controller)?;
        let p_wind = find(plant, "p_wind", Causality::Input)?;
        let a_base = find(plant, "a_base", Causality::Input)?;
        let plant_outputs = with_causality(plant, Causality::Output);
        let ctrl_outputs = with_causality(controller, Causality::Output);

        // Component connectors: the connected inputs, every output, every parameter.
        let mut plant_conn: Vec<Connector> = coupling
            .actuators
            .iter()
            .map(|(_, pu)| Connector::of(pu, "input"))
            .collect();
        plant_conn.push(Connector::of(p_wind, "input"));
        plant_conn.push(Connector::of(a_base, "input"));
        plant_conn.extend(plant_outputs.iter().map(|v| Connector::of(v, "output")));
        plant_conn.extend(parameters(plant));
        let mut ctrl_conn: Vec<Connector> = coupling
            .measurements
            .iter()
            .map(|(_, y)| Connector::of(y, "input"))
            .collect();
        ctrl_conn.extend(ctrl_outputs.iter().map(|v| Connector::of(v, "output")));
        ctrl_conn.extend(parameters(controller));

        let interface = wiring == Wiring::SystemConnectors;
        let mut sys_conn = Vec::new();
        let mut links: Vec<Link<'a>> = Vec::new();
        if interface {
            sys_conn.push(Connector::of(p_wind, "input"));
            sys_conn.push(Connector::of(a_base, "input"));
            links.push(("", p_wind.name.clone(), PLANT, p_wind.name.clone()));
            links.push(("", a_base.name.clone(), PLANT, a_base.name.clone()));
        }
        for (wv, yv) in &coupling.measurements {
            links.push((PLANT, wv.name.clone(), CONTROLLER, yv.name.clone()));
        }
        for (cv, pv) in &coupling.actuators {
            links.push((CONTROLLER, cv.name.clone(), PLANT, pv.name.clone()));
        }
        let mut seen: BTreeMap<String, &str> = BTreeMap::new();
        for (element, outputs) in [(PLANT, &plant_outputs), (CONTROLLER, &ctrl_outputs)] {
            for v in outputs.iter() {
                if let Some(other) = seen.insert(v.name.clone(), element) {
                    return Err(ExportError::Model(format!(
                        "output `{}` of both the {other} and the {element}: the system's \
                         output connectors would clash",
                        v.name
                    )));
                }
                if interface {
                    sys_conn.push(Connector::of(v, "output").renamed(&v.name, "output"));
                    links.push((element, v.name.clone(), "", v.name.clone()));
                }
            }
        }
        let units = used_units(
            [plant, controller],
            sys_conn.iter().chain(&plant_conn).chain(&ctrl_conn),
        )?;
        Ok(SystemLayout {
            system: sys_conn,
            plant: plant_conn,
            controller: ctrl_conn,
            links,
            units,
        })
    }
}

/// A parameter connector for every parameter of `md`.
fn parameters(md: &ModelDescription) -> impl Iterator<Item = Connector> + '_ {
    with_causality(md, Causality::Parameter)
        .into_iter()
        .map(|v| Connector::of(v, "parameter"))
}

/// The units the `connectors` use, defined from the FMUs' unit definitions; a unit
/// neither FMU defines is an error.
fn used_units<'a, 'c>(
    fmus: [&'a ModelDescription; 2],
    connectors: impl Iterator<Item = &'c Connector>,
) -> Result<BTreeMap<String, &'a Unit>, ExportError> {
    let defs: Vec<&Unit> = fmus.iter().flat_map(|md| &md.unit_definitions).collect();
    let mut units = BTreeMap::new();
    for c in connectors {
        if let Some(u) = &c.unit {
            let def = defs.iter().find(|d| &d.name == u).ok_or_else(|| {
                ExportError::Model(format!(
                    "connector `{}` uses unit `{u}`, which neither FMU defines",
                    c.name
                ))
            })?;
            units.insert(u.clone(), *def);
        }
    }
    Ok(units)
}

/// One `ssd:Component`: the FMU `md` as element `name`, its connectors and its
/// parameter values.
fn write_component(
    x: &mut Xml,
    name: &str,
    md: &ModelDescription,
    conns: &[Connector],
) -> Result<(), ExportError> {
    let ident = md
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.clone())
        .unwrap_or_else(|| md.model_name.clone());
    let source = format!("resources/{ident}.fmu");
    x.open(
        "ssd:Component",
        &[
            ("name", name),
            ("type", "application/x-fmu-sharedlibrary"),
            ("source", &source),
        ],
    );
    x.connectors(conns);
    let values = parameter_values(md)?;
    if !values.is_empty() {
        x.open("ssd:ParameterBindings", &[]);
        x.open("ssd:ParameterBinding", &[]);
        x.open("ssd:ParameterValues", &[]);
        x.open("ssv:ParameterSet", &[("version", "1.0"), ("name", name)]);
        x.open("ssv:Parameters", &[]);
        for (pname, ty, value, unit) in &values {
            x.open("ssv:Parameter", &[("name", pname)]);
            let mut attrs = vec![("value", value.as_str())];
            if let Some(u) = unit {
                attrs.push(("unit", u.as_str()));
            }
            x.empty(ty, &attrs);
            x.close("ssv:Parameter");
        }
        x.close("ssv:Parameters");
        x.close("ssv:ParameterSet");
        x.close("ssd:ParameterValues");
        x.close("ssd:ParameterBinding");
        x.close("ssd:ParameterBindings");
    }
    x.close("ssd:Component");
    Ok(())
}

/// `ssd:Units`: each unit with its SI base-unit exponents, factor and offset.
fn write_units(x: &mut Xml, units: &BTreeMap<String, &Unit>) {
    x.open("ssd:Units", &[]);
    for (name, def) in units {
        x.open("ssc:Unit", &[("name", name)]);
        let b = def.base_unit.clone().unwrap_or_default();
        let exps = [
            ("kg", b.kg),
            ("m", b.m),
            ("s", b.s),
            ("A", b.a),
            ("K", b.k),
            ("mol", b.mol),
            ("cd", b.cd),
            ("rad", b.rad),
        ];
        let mut text: Vec<(&str, String)> = exps
            .iter()
            .filter(|(_, e)| *e != 0)
            .map(|(k, e)| (*k, e.to_string()))
            .collect();
        if let Some(f) = b.factor {
            text.push(("factor", format_real(f)));
        }
        if let Some(o) = b.offset {
            text.push(("offset", format_real(o)));
        }
        let attrs: Vec<(&str, &str)> = text.iter().map(|(k, v)| (*k, v.as_str())).collect();
        x.empty("ssc:BaseUnit", &attrs);
        x.close("ssc:Unit");
    }
    x.close("ssd:Units");
}

/// A small quick-xml writer over a byte buffer (writing to a `Vec` cannot fail).
struct Xml(Writer<Vec<u8>>);

impl Xml {
    fn new() -> Self {
        Xml(Writer::new_with_indent(Vec::new(), b' ', 2))
    }
    fn event(&mut self, e: Event<'_>) {
        self.0
            .write_event(e)
            .expect("writing XML to a Vec cannot fail");
    }
    fn decl(&mut self) {
        self.event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    }
    fn start<'a>(name: &'a str, attrs: &[(&str, &str)]) -> BytesStart<'a> {
        let mut b = BytesStart::new(name);
        for a in attrs {
            b.push_attribute(*a);
        }
        b
    }
    fn open(&mut self, name: &str, attrs: &[(&str, &str)]) {
        self.event(Event::Start(Self::start(name, attrs)));
    }
    fn empty(&mut self, name: &str, attrs: &[(&str, &str)]) {
        self.event(Event::Empty(Self::start(name, attrs)));
    }
    fn close(&mut self, name: &str) {
        self.event(Event::End(BytesEnd::new(name)));
    }
    fn connectors(&mut self, list: &[Connector]) {
        if list.is_empty() {
            return;
        }
        self.open("ssd:Connectors", &[]);
        for c in list {
            self.open("ssd:Connector", &[("name", &c.name), ("kind", c.kind)]);
            match &c.unit {
                Some(u) => self.empty(c.type_name, &[("unit", u)]),
                None => self.empty(c.type_name, &[]),
            }
            self.close("ssd:Connector");
        }
        self.close("ssd:Connectors");
    }
    fn finish(self) -> String {
        let mut s = String::from_utf8(self.0.into_inner()).expect("the XML is UTF-8");
        s.push('\n');
        s
    }
}
