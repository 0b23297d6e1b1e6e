//! `controller.json`: the file format of a synthesized LTI controller.
//!
//! A controller is a continuous-time state-space system in the paper's
//! positive-feedback convention (Eq. 23), u = K(s) y:
//!
//! ```text
//! dx/dt = A x + B y,        u = C x + D y,        |u_i| <= u_max (applied by the runtime)
//! A: n x n,  B: n x ny,  C: nu x n,  D: nu x ny
//! ```
//!
//! with y the measured plant outputs (nodal deflections \[m\]) and u the
//! actuator voltages \[V\]. On disk it is one JSON object:
//!
//! ```json
//! {
//!   "format": "smartbeam-controller",
//!   "version": 1,
//!   "A": [[...], ...], "B": [[...], ...], "C": [[...], ...], "D": [[...], ...],
//!   "inputs": ["y[1]", "y[2]", "y[3]", "y[4]"],
//!   "outputs": ["u[1]", "u[2]", "u[3]", "u[4]"],
//!   "u_max": 500.0,
//!   "measured_nodes": [1, 2, 3, 4],
//!   "provenance": {
//!     "gamma": 0.074, "method": "hinf-riccati", "created": "2026-12-14T02:40:00Z",
//!     "plant_config_hash": "sha256:...", "order": 36, "notes": "..."
//!   }
//! }
//! ```
//!
//! Matrices are row-major nested arrays (`rows[i][j]` is entry (i, j), see
//! [`lti::matrix_io`]). A static gain (n = 0) is valid: `"A": []`, `"B": []`,
//! and `C` is nu empty rows `[[], ...]` (or `[]`, read as nu x 0).
//! `measured_nodes` (optional) names the plant node whose deflection each input
//! measures; without it input `y[i]` reads node i.
//! `provenance.gamma` may be `null` for controllers that are not H∞ designs
//! (e.g. an LQG); extra provenance keys are kept verbatim. Unknown top-level
//! keys are rejected, so a typo (`"umax"`) cannot silently fall back to a default.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use lti::matrix_io::{self, MatrixIoError, Rows};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The value of the `"format"` key.
pub const FORMAT: &str = "smartbeam-controller";
/// The format version this crate reads and writes.
pub const VERSION: u32 = 1;
/// Name of the controller file inside the controller FMU's `resources/`.
pub const RESOURCE_FILE: &str = "controller.json";
/// The default actuator voltage limit \[V\] (the piezo limit of DESIGN.md §4).
pub const DEFAULT_U_MAX: f64 = 500.0;

/// Error reading, validating or writing a `controller.json`.
///
/// `file` names where the text came from (a path, or whatever the caller
/// passed to [`ControllerFile::from_json_str`]).
#[derive(Debug, thiserror::Error)]
pub enum ControllerFileError {
    /// The file could not be read or written.
    #[error("{path}: {op}: {err}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done (`read`, `write`, `rename`).
        op: &'static str,
        /// The OS error.
        #[source]
        err: std::io::Error,
    },
    /// The text is not JSON of the expected structure (missing key, wrong type,
    /// unknown key); serde's message carries line and column.
    #[error("{file}: not a valid controller file: {err}")]
    Json {
        /// Where the text came from (a path or a caller-given name).
        file: String,
        /// The parse error.
        #[source]
        err: serde_json::Error,
    },
    /// `"format"` is not `"smartbeam-controller"`.
    #[error("{file}: field `format` is {found:?}, expected {FORMAT:?}")]
    Format {
        /// Where the text came from (a path or a caller-given name).
        file: String,
        /// The value found.
        found: String,
    },
    /// `"version"` is not one this crate reads.
    #[error("{file}: field `version` is {found}, this reader supports version {VERSION}")]
    Version {
        /// Where the text came from (a path or a caller-given name).
        file: String,
        /// The value found.
        found: u32,
    },
    /// A matrix is ragged, non-finite, or has the wrong shape.
    #[error("{file}: {err} ({context})")]
    Matrix {
        /// Where the text came from (a path or a caller-given name).
        file: String,
        /// What the matrix error is.
        #[source]
        err: MatrixIoError,
        /// Where the expected dimensions came from.
        context: String,
    },
    /// A list of names has the wrong length.
    #[error("{file}: field `{field}` has {found} names, expected {expected} ({context})")]
    NameCount {
        /// Where the text came from (a path or a caller-given name).
        file: String,
        /// `inputs` or `outputs`.
        field: &'static str,
        /// Names expected.
        expected: usize,
        /// Names found.
        found: usize,
        /// Where the expected count came from.
        context: &'static str,
    },
    /// A name is empty or repeated.
    #[error("{file}: field `{field}`: {problem}")]
    BadName {
        /// Where the text came from (a path or a caller-given name).
        file: String,
        /// `inputs` or `outputs`.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// Any other field has an invalid value.
    #[error("{file}: field `{field}` is {found}, expected {expected}")]
    Value {
        /// Where the text came from (a path or a caller-given name).
        file: String,
        /// The field (dotted path, e.g. `provenance.order`).
        field: &'static str,
        /// Description of the value found.
        found: String,
        /// What was expected.
        expected: String,
    },
}

/// Where a controller came from: recorded by the synthesis tool, not used by
/// the runtime (except that `order` must equal the state dimension).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The H∞ bound γ achieved (`null` for non-H∞ designs, e.g. LQG).
    pub gamma: Option<f64>,
    /// The design method, e.g. `"hinf-riccati"`, `"dk-iteration"`, `"lqg"`.
    pub method: String,
    /// Creation time, RFC 3339 (e.g. `2026-12-14T02:40:00Z`).
    pub created: String,
    /// Hash of the plant config the controller was designed for (free-form, e.g. `sha256:<hex>`).
    pub plant_config_hash: String,
    /// Controller order; must equal n, the number of rows of `A`.
    pub order: usize,
    /// Free text.
    #[serde(default)]
    pub notes: String,
    /// Further keys written by a tool, kept verbatim on load/save.
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// A validated controller: u = sat(K(s) y), K = (A, B, C, D) continuous-time.
///
/// Construct with [`ControllerFile::new`] (from a [`StateSpace`]),
/// [`ControllerFile::load`] or [`ControllerFile::from_json_str`]; all of them
/// validate, and the fields are private, so a `ControllerFile` is valid from
/// construction on: its few setters keep it so.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerFile {
    /// State matrix, n x n.
    a: DMatrix<f64>,
    /// Input matrix, n x ny.
    b: DMatrix<f64>,
    /// Output matrix, nu x n.
    c: DMatrix<f64>,
    /// Feedthrough matrix, nu x ny.
    d: DMatrix<f64>,
    /// Names of the ny inputs (measurements), e.g. `y[1]`.
    inputs: Vec<String>,
    /// Names of the nu outputs (actuator voltages), e.g. `u[1]`.
    outputs: Vec<String>,
    /// Symmetric saturation limit of every output \[V\], > 0.
    u_max: f64,
    /// The plant node (1-based) whose deflection each input measures, in input
    /// order; `None` when input `y[i]` reads node i.
    measured_nodes: Option<Vec<usize>>,
    /// Where the controller came from.
    provenance: Provenance,
}

impl Provenance {
    /// The provenance of a controller designed now: `created` is the current UTC time,
    /// `plant_config_hash` the hash of what it was designed from (`sha256:<hex>` of the
    /// beam config or of the generalized-plant file), and `communication_step` the
    /// `[simulation] step` it was designed for, which the controller FMU declares as its
    /// DefaultExperiment step (its output depends on the communication step; an
    /// importer falling back to its own default would run a different controller).
    pub fn new(
        method: &str,
        gamma: Option<f64>,
        order: usize,
        plant_config_hash: String,
        communication_step: f64,
        notes: String,
        mut extra: serde_json::Map<String, serde_json::Value>,
    ) -> Provenance {
        extra.insert(
            crate::fmu::COMMUNICATION_STEP_KEY.into(),
            serde_json::json!(communication_step),
        );
        Provenance {
            gamma,
            method: method.into(),
            created: chrono::Utc::now().format("%Y-%m-%dT%H:%M:%SZ").to_string(),
            plant_config_hash,
            order,
            notes,
            extra,
        }
    }
}

/// The on-disk layout (serde), before validation.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLayout {
    format: String,
    version: u32,
    #[serde(rename = "A")]
    a: Rows,
    #[serde(rename = "B")]
    b: Rows,
    #[serde(rename = "C")]
    c: Rows,
    #[serde(rename = "D")]
    d: Rows,
    inputs: Vec<String>,
    outputs: Vec<String>,
    u_max: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    measured_nodes: Option<Vec<usize>>,
    provenance: Provenance,
}

impl ControllerFile {
    /// Builds and validates a controller file from a state-space system
    /// (u = K y, positive feedback) with default names `y[i]` / `u[i]`.
    pub fn new(
        k: &StateSpace,
        u_max: f64,
        provenance: Provenance,
    ) -> Result<Self, ControllerFileError> {
        let f = ControllerFile {
            a: k.a.clone(),
            b: k.b.clone(),
            c: k.c.clone(),
            d: k.d.clone(),
            inputs: modeldescription::array_names("y", k.ninputs()),
            outputs: modeldescription::array_names("u", k.noutputs()),
            u_max,
            measured_nodes: None,
            provenance,
        };
        f.validate_as("<new controller>")?;
        Ok(f)
    }

    /// Records the plant nodes the inputs measure, in input order: one distinct node
    /// ≥ 1 per input, else an error and the file unchanged. The nodes 1..=ny are what
    /// a file without them means, so they are stored as `None` and the file stays as
    /// it was.
    pub fn set_measured_nodes(&mut self, nodes: Vec<usize>) -> Result<(), ControllerFileError> {
        let first = nodes.iter().copied().eq(1..=nodes.len());
        let before = std::mem::replace(&mut self.measured_nodes, (!first).then_some(nodes));
        self.validate_as("<controller>").inspect_err(|_| {
            self.measured_nodes = before;
        })
    }

    /// Records the plant the controller was designed for: its config hash as
    /// `plant_config_hash`, and `value` (the plant's description) under the
    /// provenance key `key`.
    pub fn set_plant(&mut self, plant_config_hash: String, key: &str, value: serde_json::Value) {
        self.provenance.plant_config_hash = plant_config_hash;
        self.provenance.extra.insert(key.into(), value);
    }

    /// State matrix A, n x n.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// Input matrix B, n x ny.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// Output matrix C, nu x n.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }

    /// Feedthrough matrix D, nu x ny.
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }

    /// Names of the ny inputs (measurements), e.g. `y[1]`.
    pub fn inputs(&self) -> &[String] {
        &self.inputs
    }

    /// Names of the nu outputs (actuator voltages), e.g. `u[1]`.
    pub fn outputs(&self) -> &[String] {
        &self.outputs
    }

    /// Symmetric saturation limit of every output \[V\], > 0.
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// The plant node (1-based) whose deflection each input measures, in input
    /// order; `None` when input `y[i]` reads node i (the nodes are then the
    /// plant's first ny). The controller FMU declares them as `measured_node[i]`, and
    /// the wiring reads plant `w[measured_node[i]]` into `y[i]`.
    pub fn measured_nodes(&self) -> Option<&[usize]> {
        self.measured_nodes.as_deref()
    }

    /// Where the controller came from.
    pub fn provenance(&self) -> &Provenance {
        &self.provenance
    }

    /// Number of controller states n.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs ny (measurements).
    pub fn ninputs(&self) -> usize {
        self.d.ncols()
    }

    /// Number of outputs nu (actuator channels).
    pub fn noutputs(&self) -> usize {
        self.d.nrows()
    }

    /// True when D has a nonzero entry, i.e. the outputs depend directly on the inputs.
    pub fn has_feedthrough(&self) -> bool {
        self.d.iter().any(|&v| v != 0.0)
    }

    /// The controller as a state-space system (A, B, C, D), without saturation.
    pub fn state_space(&self) -> StateSpace {
        StateSpace {
            a: self.a.clone(),
            b: self.b.clone(),
            c: self.c.clone(),
            d: self.d.clone(),
        }
    }

    /// Reads and validates `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ControllerFileError> {
        let path = path.as_ref();
        let text = fs::read_to_string(path).map_err(|err| ControllerFileError::Io {
            path: path.to_path_buf(),
            op: "read",
            err,
        })?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// Parses and validates JSON text; `source` names its origin in error messages.
    pub fn from_json_str(text: &str, source: &str) -> Result<Self, ControllerFileError> {
        let raw: FileLayout =
            serde_json::from_str(text).map_err(|err| ControllerFileError::Json {
                file: source.to_string(),
                err,
            })?;
        if raw.format != FORMAT {
            return Err(ControllerFileError::Format {
                file: source.to_string(),
                found: raw.format,
            });
        }
        if raw.version != VERSION {
            return Err(ControllerFileError::Version {
                file: source.to_string(),
                found: raw.version,
            });
        }
        // Dimensions: n from A's rows, nu and ny from D (which must be non-empty
        // in both directions), then every other matrix is checked against them.
        let mat = |name: &str, rows: &Rows, cols_if_empty: usize, context: &str| {
            matrix_io::from_rows(name, rows, cols_if_empty).map_err(|err| {
                ControllerFileError::Matrix {
                    file: source.to_string(),
                    err,
                    context: context.to_string(),
                }
            })
        };
        let n = raw.a.len();
        let a = mat("A", &raw.a, n, "A must be n x n")?;
        let d = mat("D", &raw.d, raw.inputs.len(), "D is nu x ny")?;
        let (nu, ny) = (d.nrows(), d.ncols());
        let b = mat("B", &raw.b, ny, "B must be n x ny")?;
        let c = if raw.c.is_empty() && n == 0 {
            DMatrix::zeros(nu, 0)
        } else {
            mat("C", &raw.c, n, "C must be nu x n")?
        };
        let f = ControllerFile {
            a,
            b,
            c,
            d,
            inputs: raw.inputs,
            outputs: raw.outputs,
            u_max: raw.u_max,
            measured_nodes: raw.measured_nodes,
            provenance: raw.provenance,
        };
        f.validate_as(source)?;
        Ok(f)
    }

    fn validate_as(&self, source: &str) -> Result<(), ControllerFileError> {
        self.check_matrices(source)?;
        self.check_names(source)?;
        self.check_limits(source)?;
        self.check_provenance(source)
    }

    /// A, B, C and D fit one another (D is nu × ny, at least 1 × 1) and every
    /// entry is finite.
    fn check_matrices(&self, source: &str) -> Result<(), ControllerFileError> {
        let src = || source.to_string();
        let n = self.a.nrows();
        let (nu, ny) = (self.d.nrows(), self.d.ncols());
        if nu == 0 || ny == 0 {
            return Err(value_error(
                source,
                "D",
                format!("{nu}x{ny}"),
                "at least one output row and one input column (D is nu x ny)",
            ));
        }
        let shape = |name: &str, m: &DMatrix<f64>, r, c, context: String| {
            matrix_io::expect_shape(name, m, r, c).map_err(|err| ControllerFileError::Matrix {
                file: src(),
                err,
                context,
            })
        };
        shape("A", &self.a, n, n, format!("n = {n} from the rows of A"))?;
        let ctx = format!("n = {n} from A, nu = {nu} and ny = {ny} from D");
        shape("B", &self.b, n, ny, ctx.clone())?;
        shape("C", &self.c, nu, n, ctx)?;
        for (name, m) in [
            ("A", &self.a),
            ("B", &self.b),
            ("C", &self.c),
            ("D", &self.d),
        ] {
            if let Some((row, col, v)) = lti::shape::first_non_finite(m) {
                return Err(ControllerFileError::Matrix {
                    file: src(),
                    err: MatrixIoError::NotFinite {
                        name: name.to_string(),
                        row,
                        col,
                        value: v,
                    },
                    context: "every entry must be finite".to_string(),
                });
            }
        }
        Ok(())
    }

    /// One distinct, non-empty name per input (column of D) and per output
    /// (row of D).
    fn check_names(&self, source: &str) -> Result<(), ControllerFileError> {
        let (nu, ny) = (self.d.nrows(), self.d.ncols());
        for (field, names, expected, context) in [
            ("inputs", &self.inputs, ny, "one per column of D"),
            ("outputs", &self.outputs, nu, "one per row of D"),
        ] {
            if names.len() != expected {
                return Err(ControllerFileError::NameCount {
                    file: source.to_string(),
                    field,
                    expected,
                    found: names.len(),
                    context,
                });
            }
            let mut seen = std::collections::HashSet::new();
            for (i, name) in names.iter().enumerate() {
                if name.trim().is_empty() {
                    return Err(ControllerFileError::BadName {
                        file: source.to_string(),
                        field,
                        problem: format!("name {} is empty", i + 1),
                    });
                }
                if !seen.insert(name.as_str()) {
                    return Err(ControllerFileError::BadName {
                        file: source.to_string(),
                        field,
                        problem: format!("name {name:?} appears more than once"),
                    });
                }
            }
        }
        Ok(())
    }

    /// A finite `u_max > 0`, and measured nodes (if given) distinct plant
    /// nodes, one per input.
    fn check_limits(&self, source: &str) -> Result<(), ControllerFileError> {
        let ny = self.d.ncols();
        if !(self.u_max.is_finite() && self.u_max > 0.0) {
            return Err(value_error(
                source,
                "u_max",
                self.u_max.to_string(),
                "a finite number > 0 [V]",
            ));
        }
        if let Some(nodes) = &self.measured_nodes {
            let mut seen = std::collections::HashSet::new();
            if nodes.len() != ny {
                return Err(value_error(
                    source,
                    "measured_nodes",
                    format!("{} nodes", nodes.len()),
                    &format!("{ny}, one per input"),
                ));
            }
            if let Some(&k) = nodes.iter().find(|&&k| k == 0 || !seen.insert(k)) {
                return Err(value_error(
                    source,
                    "measured_nodes",
                    format!("{nodes:?} (node {k})"),
                    "distinct plant node numbers >= 1 (node 0 is the clamp)",
                ));
            }
        }
        Ok(())
    }

    /// The provenance: γ null or finite > 0, the order that of A, a method
    /// name, an RFC 3339 creation time.
    fn check_provenance(&self, source: &str) -> Result<(), ControllerFileError> {
        let n = self.a.nrows();
        let value =
            |field, found: String, expected: &str| value_error(source, field, found, expected);
        let p = &self.provenance;
        if let Some(g) = p.gamma {
            if !(g.is_finite() && g > 0.0) {
                return Err(value(
                    "provenance.gamma",
                    g.to_string(),
                    "null or a finite number > 0",
                ));
            }
        }
        if p.order != n {
            return Err(value(
                "provenance.order",
                p.order.to_string(),
                &format!("{n} (the number of rows of A)"),
            ));
        }
        if p.method.trim().is_empty() {
            return Err(value("provenance.method", "empty".into(), "a method name"));
        }
        if !is_rfc3339(&p.created) {
            return Err(value(
                "provenance.created",
                format!("{:?}", p.created),
                "an RFC 3339 date-time such as 2026-12-14T02:40:00Z",
            ));
        }
        Ok(())
    }

    /// Serializes to pretty JSON (matrices row-major; f64 written in shortest
    /// round-trip form, so load(save(f)) == f exactly).
    pub fn to_json_string(&self) -> String {
        let raw = FileLayout {
            format: FORMAT.to_string(),
            version: VERSION,
            a: matrix_io::to_rows(&self.a),
            b: matrix_io::to_rows(&self.b),
            c: matrix_io::to_rows(&self.c),
            d: matrix_io::to_rows(&self.d),
            inputs: self.inputs.clone(),
            outputs: self.outputs.clone(),
            u_max: self.u_max,
            measured_nodes: self.measured_nodes.clone(),
            provenance: self.provenance.clone(),
        };
        // Serializing plain vectors, strings and finite floats cannot fail.
        serde_json::to_string_pretty(&raw).expect("controller file serializes") + "\n"
    }

    /// Validates, then writes to `path` atomically: the JSON goes to a temporary
    /// file in the same directory, is flushed to disk, and is renamed over `path`,
    /// so readers never see a half-written file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), ControllerFileError> {
        let path = path.as_ref();
        self.validate_as(&path.display().to_string())?;
        let text = self.to_json_string();
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let file_name = path.file_name().map(|s| s.to_string_lossy().into_owned());
        let tmp = dir.join(format!(
            ".{}.tmp-{}",
            file_name.unwrap_or_else(|| "controller.json".into()),
            std::process::id()
        ));
        let io = |op, err| ControllerFileError::Io {
            path: path.to_path_buf(),
            op,
            err,
        };
        let write = || -> std::io::Result<()> {
            let mut f = fs::File::create(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()
        };
        if let Err(e) = write() {
            let _ = fs::remove_file(&tmp);
            return Err(io("write", e));
        }
        fs::rename(&tmp, path).map_err(|e| {
            let _ = fs::remove_file(&tmp);
            io("rename", e)
        })
    }
}

/// The error of a field `field` of the controller file `file` whose value
/// `found` is not the `expected` one.
fn value_error(
    file: &str,
    field: &'static str,
    found: String,
    expected: &str,
) -> ControllerFileError {
    ControllerFileError::Value {
        file: file.to_string(),
        field,
        found,
        expected: expected.to_string(),
    }
}

/// A structural RFC 3339 date-time check: `YYYY-MM-DDTHH:MM:SS[.frac](Z|±HH:MM)`
/// with fields in range (days checked against 31, not the month's length).
fn is_rfc3339(s: &str) -> bool {
    let b = s.as_bytes();
    let digits = |r: std::ops::Range<usize>| -> Option<u32> {
        let part = s.get(r)?;
        if part.bytes().all(|c| c.is_ascii_digit()) {
            part.parse().ok()
        } else {
            None
        }
    };
    if b.len() < 20 || b[4] != b'-' || b[7] != b'-' || !matches!(b[10], b'T' | b't' | b' ') {
        return false;
    }
    if b[13] != b':' || b[16] != b':' {
        return false;
    }
    let (Some(_y), Some(mo), Some(d), Some(h), Some(mi), Some(sec)) = (
        digits(0..4),
        digits(5..7),
        digits(8..10),
        digits(11..13),
        digits(14..16),
        digits(17..19),
    ) else {
        return false;
    };
    if !(1..=12).contains(&mo) || !(1..=31).contains(&d) || h > 23 || mi > 59 || sec > 60 {
        return false;
    }
    let mut i = 19;
    if b.get(i) == Some(&b'.') {
        i += 1;
        let start = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i == start {
            return false;
        }
    }
    match &s[i..] {
        "Z" | "z" => true,
        tz if tz.len() == 6
            && matches!(tz.as_bytes()[0], b'+' | b'-')
            && tz.as_bytes()[3] == b':' =>
        {
            matches!((digits(i + 1..i + 3), digits(i + 4..i + 6)), (Some(h), Some(m)) if h <= 23 && m <= 59)
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prov(order: usize) -> Provenance {
        Provenance {
            gamma: Some(0.074),
            method: "test".into(),
            created: "2026-12-14T02:40:00Z".into(),
            plant_config_hash: "sha256:00".into(),
            order,
            notes: String::new(),
            extra: Default::default(),
        }
    }

    fn sample() -> ControllerFile {
        let ss = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[-1.0, 0.5, 0.0, -2.0]),
            DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.1, 0.0, 1.0, -0.3]),
            DMatrix::from_row_slice(1, 2, &[0.25, 1.0 / 3.0]),
            DMatrix::from_row_slice(1, 3, &[0.0, 1e-300, 7.0]),
        )
        .unwrap();
        ControllerFile::new(&ss, 500.0, prov(2)).unwrap()
    }

    /// Replaces one top-level key of the sample's JSON.
    fn with(key: &str, value: serde_json::Value) -> String {
        let mut v: serde_json::Value = serde_json::from_str(&sample().to_json_string()).unwrap();
        v[key] = value;
        v.to_string()
    }

    #[test]
    fn round_trip_is_exact() {
        let f = sample();
        let text = f.to_json_string();
        let g = ControllerFile::from_json_str(&text, "mem").unwrap();
        assert_eq!(f, g);
        assert_eq!((g.order(), g.ninputs(), g.noutputs()), (2, 3, 1));
        assert!(g.has_feedthrough());
        assert_eq!(g.inputs, vec!["y[1]", "y[2]", "y[3]"]);
    }

    #[test]
    fn save_is_atomic_and_loads_back() {
        let dir = std::env::temp_dir().join(format!("smartbeam-ctl-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("controller.json");
        let mut f = sample();
        f.set_plant(
            "sha256:beam".into(),
            "weights",
            serde_json::json!({"We": 1.0}),
        );
        f.save(&path).unwrap();
        assert_eq!(ControllerFile::load(&path).unwrap(), f);
        // No temporary file is left beside it.
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        // An invalid controller is refused and the old file is left intact.
        let mut bad = f.clone();
        bad.u_max = -1.0;
        assert!(bad.save(&path).is_err());
        assert_eq!(ControllerFile::load(&path).unwrap(), f);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn static_gain_is_valid() {
        let text = r#"{"format":"smartbeam-controller","version":1,
            "A":[],"B":[],"C":[[],[]],"D":[[1,2],[3,4]],
            "inputs":["y[1]","y[2]"],"outputs":["u[1]","u[2]"],"u_max":10,
            "provenance":{"gamma":null,"method":"static","created":"2026-01-01T00:00:00+01:00",
            "plant_config_hash":"","order":0}}"#;
        let f = ControllerFile::from_json_str(text, "mem").unwrap();
        assert_eq!((f.order(), f.c.nrows(), f.c.ncols()), (0, 2, 0));
        let g = ControllerFile::from_json_str(&text.replace("[[],[]]", "[]"), "mem").unwrap();
        assert_eq!(f, g);
        assert_eq!(
            ControllerFile::from_json_str(&f.to_json_string(), "m").unwrap(),
            f
        );
    }

    #[test]
    fn errors_name_file_field_and_shapes() {
        let msg = |t: &str| {
            ControllerFile::from_json_str(t, "k.json")
                .unwrap_err()
                .to_string()
        };
        let m = msg(&with("B", serde_json::json!([[1, 2, 3]])));
        assert!(
            m.contains("k.json") && m.contains("`B` is 1x3, expected 2x3"),
            "{m}"
        );
        let m = msg(&with("C", serde_json::json!([[1, 2, 3]])));
        assert!(m.contains("`C` is 1x3, expected 1x2"), "{m}");
        let m = msg(&with("A", serde_json::json!([[1, 2], [3]])));
        assert!(m.contains("`A`: row 1 has 1 entries, expected 2"), "{m}");
        let m = msg(&with("A", serde_json::json!([[1, 2, 3], [1, 2, 3]])));
        assert!(m.contains("`A` is 2x3, expected 2x2"), "{m}");
        let m = msg(&with("inputs", serde_json::json!(["y[1]", "y[2]"])));
        assert!(m.contains("`inputs` has 2 names, expected 3"), "{m}");
        let m = msg(&with("outputs", serde_json::json!(["a", "b"])));
        assert!(m.contains("`outputs` has 2 names, expected 1"), "{m}");
        let m = msg(&with("inputs", serde_json::json!(["a", "b", "a"])));
        assert!(m.contains("more than once"), "{m}");
        let m = msg(&with("u_max", serde_json::json!(0.0)));
        assert!(m.contains("`u_max` is 0"), "{m}");
        let m = msg(&with("format", serde_json::json!("other")));
        assert!(m.contains("`format`"), "{m}");
        let m = msg(&with("version", serde_json::json!(2)));
        assert!(m.contains("`version` is 2"), "{m}");
        let m = msg(&with("umax", serde_json::json!(3.0)));
        assert!(m.contains("unknown field `umax`"), "{m}");
        let m = msg(&with("D", serde_json::json!([])));
        assert!(m.contains("`D` is 0x3"), "{m}");
        let mut v: serde_json::Value = serde_json::from_str(&sample().to_json_string()).unwrap();
        v["provenance"]["order"] = serde_json::json!(5);
        let m = msg(&v.to_string());
        assert!(m.contains("`provenance.order` is 5, expected 2"), "{m}");
        v["provenance"]["order"] = serde_json::json!(2);
        v["provenance"]["created"] = serde_json::json!("yesterday");
        assert!(msg(&v.to_string()).contains("provenance.created"));
        let m = msg("{not json");
        assert!(m.contains("k.json") && m.contains("line 1"), "{m}");
        // Non-finite entries cannot come from JSON but can come from a computation.
        let mut k = sample().state_space();
        k.b[(1, 2)] = f64::NAN;
        let m = ControllerFile::new(&k, 500.0, prov(2))
            .unwrap_err()
            .to_string();
        assert!(m.contains("`B`: entry (1, 2) is not finite"), "{m}");
        // A setter that would make the file invalid leaves it as it was.
        let mut f = sample();
        let m = f.set_measured_nodes(vec![3, 3, 1]).unwrap_err().to_string();
        assert!(m.contains("measured_nodes") && m.contains("node 3"), "{m}");
        assert_eq!(f, sample());
        assert!(f.set_measured_nodes(vec![2]).is_err());
        f.set_measured_nodes(vec![4, 2, 9]).unwrap();
        assert_eq!(f.measured_nodes(), Some(&[4, 2, 9][..]));
        let e = ControllerFile::load("/nonexistent/controller.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/controller.json: read"), "{e}");
    }

    #[test]
    fn rfc3339() {
        for ok in [
            "2026-12-14T02:40:00Z",
            "2026-12-14T02:40:00.123+05:30",
            "2026-12-14 02:40:00z",
        ] {
            assert!(is_rfc3339(ok), "{ok}");
        }
        for bad in [
            "2026-12-14",
            "2026-13-14T02:40:00Z",
            "2026-12-14T02:40:00",
            "2026-12-14T02:40:00.Z",
        ] {
            assert!(!is_rfc3339(bad), "{bad}");
        }
    }
}
