//! Where along the beam the design's channels are: the measured and regulated
//! deflections (`control.measured`, `control.regulated`), the points where the
//! disturbance forces act (`control.disturbance`), and how many modes the design
//! model keeps (`control.design_modes`).
//!
//! A station is a position along the beam, so a design means the same thing on
//! every mesh: the default, the paper's four quarter points, is nodes 1–4 of the
//! 4-element mesh and nodes 5, 10, 15, 20 of the 20-element one. A station must be
//! a node of the mesh: the plant FMU outputs nodal deflections and takes nodal
//! forces, so a controller's inputs and the design's disturbances have to be nodal
//! too. A position between nodes is refused with the two nearest nodes named
//! (refine the mesh, or move the station), never interpolated. Node numbers stay
//! available as an explicit, mesh-dependent alternative.
//!
//! TOML forms (the same for `measured`, `regulated` and, for force and moment at
//! each station, `disturbance`):
//!
//! | form | meaning |
//! |---|---|
//! | `[0.25, 0.5]` | positions from the clamp \[m\] (floats) |
//! | `{ fractions = [0.25, 1.0] }` | fractions x/L of the length, in (0, 1] |
//! | `{ nodes = [5, 10] }` | node numbers 1..=elements (mesh-dependent) |
//! | `"all"` | every free node (mesh-dependent; measured/regulated only) |
//!
//! A list of integers is refused: `[5, 10]` could mean nodes or metres.

use super::DesignError;
use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::collections::BTreeMap;
use std::fmt;

/// Stations along the beam: the rows of C or J, or the points where disturbance
/// forces act.
#[derive(Debug, Clone, PartialEq)]
pub enum Stations {
    /// Every free node of the mesh (`"all"`).
    AllNodes,
    /// Positions from the clamp \[m\].
    Positions(Vec<f64>),
    /// Fractions x/L of the beam length, in (0, 1].
    Fractions(Vec<f64>),
    /// Node numbers, 1-based (node 0 is the clamp).
    Nodes(Vec<usize>),
}

impl Stations {
    /// The paper's four quarter points, x/L = 1/4, 1/2, 3/4, 1.
    pub fn quarter_points() -> Stations {
        Stations::Fractions(vec![0.25, 0.5, 0.75, 1.0])
    }

    /// The 1-based node numbers of the stations on a mesh of `elements` uniform
    /// elements over `length`; `key` (under `control.`) names the setting in errors.
    pub fn nodes(
        &self,
        key: &str,
        length: f64,
        elements: usize,
    ) -> Result<Vec<usize>, DesignError> {
        let bad = |message: String| DesignError::Config {
            key: key.to_string(),
            message,
        };
        let ne = elements;
        let nodes: Vec<usize> = match self {
            Stations::AllNodes => (1..=ne).collect(),
            Stations::Nodes(v) => {
                if let Some(&i) = v.iter().find(|&&i| i == 0 || i > ne) {
                    return Err(bad(format!(
                        "node {i} out of range 1..={ne} (the {ne}-element mesh; node 0 is the clamp)"
                    )));
                }
                v.clone()
            }
            Stations::Positions(v) => v
                .iter()
                .map(|&x| node_at(x, length, ne).map_err(|m| bad(format!("position {x} m {m}"))))
                .collect::<Result<_, _>>()?,
            Stations::Fractions(v) => v
                .iter()
                .map(|&f| {
                    node_at(f * length, length, ne)
                        .map_err(|m| bad(format!("fraction {f} (x = {} m) {m}", f * length)))
                })
                .collect::<Result<_, _>>()?,
        };
        if nodes.is_empty() {
            return Err(bad("no station given".into()));
        }
        let mut seen = std::collections::BTreeSet::new();
        if let Some(i) = nodes.iter().find(|&&i| !seen.insert(i)) {
            return Err(bad(format!("node {i} listed twice")));
        }
        Ok(nodes)
    }

    /// Checks what needs no mesh: finite values, fractions in (0, 1].
    fn validate(&self) -> Result<(), String> {
        match self {
            Stations::Fractions(v) => match v.iter().find(|f| !(**f > 0.0 && **f <= 1.0)) {
                Some(f) => Err(format!("fraction {f} is not in (0, 1]")),
                None if v.is_empty() => Err("empty list of fractions".into()),
                None => Ok(()),
            },
            Stations::Positions(v) => match v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                Some(x) => Err(format!("position {x} m is not a positive distance from the clamp")),
                None if v.is_empty() => Err(
                    "empty list: give positions [m], { fractions = [...] }, { nodes = [...] } or \"all\"".into(),
                ),
                None => Ok(()),
            },
            Stations::Nodes(v) if v.is_empty() => Err("empty list of nodes".into()),
            _ => Ok(()),
        }
    }
}

/// Relative distance within which a position is taken as a node (the rounding of
/// a decimal position and of i·L/ne, far below any length a user means).
const NODE_TOLERANCE: f64 = 1e-9;

/// The node at position `x` of a uniform `ne`-element mesh over `length`, or what is
/// wrong (the sentence's end after "position … m").
fn node_at(x: f64, length: f64, ne: usize) -> Result<usize, String> {
    if !(x > 0.0 && x <= length * (1.0 + NODE_TOLERANCE)) {
        return Err(format!("is outside the beam (0, {length}] m"));
    }
    let le = length / ne as f64;
    let i = (x / le).round() as usize;
    if (x - i as f64 * le).abs() <= NODE_TOLERANCE * length {
        return Ok(i.clamp(1, ne));
    }
    let below = (x / le).floor() as usize;
    let at = |i: usize| i as f64 * length / ne as f64;
    Err(format!(
        "is not a node of the {ne}-element mesh (nodes every {} m); the nearest are node {below} \
         ({} m) and node {} ({} m): refine the mesh so that a node falls there, or move the station",
        at(1),
        at(below),
        below + 1,
        at(below + 1)
    ))
}

/// How many modes of the FE model the design model keeps (`control.design_modes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignModes {
    /// Every mode of the mesh (`"all"`): the design model is the FE model.
    All,
    /// The first N modes, with the static flexibility of the others.
    First(usize),
}

impl DesignModes {
    /// The number of modes kept of a model with `available` modes.
    pub fn kept(self, available: usize) -> usize {
        match self {
            DesignModes::All => available,
            DesignModes::First(n) => n.min(available),
        }
    }
}

impl Serialize for DesignModes {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            DesignModes::All => s.serialize_str("all"),
            DesignModes::First(n) => s.serialize_u64(*n as u64),
        }
    }
}

impl<'de> Deserialize<'de> for DesignModes {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Raw::deserialize(d)? {
            Raw::Name(s) if s == "all" => Ok(DesignModes::All),
            Raw::Number(Number::Int(n)) if n >= 1 => Ok(DesignModes::First(n as usize)),
            other => Err(de::Error::custom(format!(
                "control.design_modes: {} is neither a number of modes (an integer >= 1) nor \"all\"",
                other.describe()
            ))),
        }
    }
}

/// A TOML/JSON number, keeping whether it was written as an integer.
#[derive(Debug, Clone, Copy)]
enum Number {
    Int(i64),
    Float(f64),
}

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Number;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Number, E> {
                Ok(Number::Int(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Number, E> {
                i64::try_from(v)
                    .map(Number::Int)
                    .map_err(|_| E::custom(format!("{v} is too large")))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Number, E> {
                Ok(Number::Float(v))
            }
        }
        d.deserialize_any(V)
    }
}

impl Number {
    fn as_f64(self) -> f64 {
        match self {
            Number::Int(i) => i as f64,
            Number::Float(x) => x,
        }
    }
    /// A node or DOF number (an integer ≥ 0).
    fn as_index(self) -> Option<usize> {
        match self {
            Number::Int(i) => usize::try_from(i).ok(),
            Number::Float(_) => None,
        }
    }
}

/// What a stations setting may be written as, before its meaning is checked.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Raw {
    Name(String),
    Number(Number),
    List(Vec<Number>),
    Table(BTreeMap<String, Vec<Number>>),
}

impl Raw {
    fn describe(&self) -> String {
        match self {
            Raw::Name(s) => format!("\"{s}\""),
            Raw::Number(n) => format!("{}", n.as_f64()),
            Raw::List(_) => "a list".into(),
            Raw::Table(_) => "a table".into(),
        }
    }
}

fn indices(key: &str, what: &str, v: &[Number]) -> Result<Vec<usize>, String> {
    v.iter()
        .map(|n| {
            n.as_index().ok_or_else(|| {
                format!(
                    "control.{key}: {what} must be integers >= 1, found {}",
                    n.as_f64()
                )
            })
        })
        .collect()
}

/// Stations from their raw form; `key` under `control.` for messages; `extra`
/// names the other forms the key accepts (for the error text).
fn stations_from(key: &str, raw: Raw, all_allowed: bool) -> Result<Stations, String> {
    let forms = if all_allowed {
        "positions [m] as floats ([0.25, 0.5]), { fractions = [...] }, { nodes = [...] } or \"all\""
    } else {
        "positions [m] as floats ([0.25, 0.5]), { fractions = [...] }, { nodes = [...] }, \
         { dofs = [...] }, \"nodal\" or \"wind\""
    };
    let s = match raw {
        Raw::Name(s) if all_allowed && s == "all" => Stations::AllNodes,
        Raw::List(v) => {
            if v.iter().any(|n| matches!(n, Number::Int(_))) {
                return Err(format!(
                    "control.{key}: the list {:?} has integers, which could be node numbers or \
                     metres: write positions as floats (0.25), or node numbers as {{ nodes = [...] }}",
                    v.iter().map(|n| n.as_f64()).collect::<Vec<_>>()
                ));
            }
            Stations::Positions(v.iter().map(|n| n.as_f64()).collect())
        }
        Raw::Table(t) => {
            let mut it = t.into_iter();
            let (Some((form, v)), None) = (it.next(), it.next()) else {
                return Err(format!(
                    "control.{key}: a table needs exactly one key; give {forms}"
                ));
            };
            match form.as_str() {
                "fractions" => Stations::Fractions(v.iter().map(|n| n.as_f64()).collect()),
                "positions" => Stations::Positions(v.iter().map(|n| n.as_f64()).collect()),
                "nodes" => Stations::Nodes(indices(key, "node numbers", &v)?),
                other => {
                    return Err(format!(
                        "control.{key}: unknown key `{other}`; give {forms}"
                    ))
                }
            }
        }
        other => {
            return Err(format!(
                "control.{key}: {} is not one of: {forms}",
                other.describe()
            ))
        }
    };
    s.validate().map_err(|m| format!("control.{key}: {m}"))?;
    Ok(s)
}

/// One-key table `{ name = value }`, the form of `{ fractions = [...] }` etc.
fn serialize_table<S: Serializer, T: Serialize + ?Sized>(
    s: S,
    name: &str,
    value: &T,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(1))?;
    m.serialize_entry(name, value)?;
    m.end()
}

/// Stations serialize in the TOML form they are read from.
impl Serialize for Stations {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Stations::AllNodes => s.serialize_str("all"),
            Stations::Positions(v) => v.serialize(s),
            Stations::Fractions(v) => serialize_table(s, "fractions", v),
            Stations::Nodes(v) => serialize_table(s, "nodes", v),
        }
    }
}

/// Deserializes `control.measured`.
pub(crate) fn de_measured<'de, D: Deserializer<'de>>(d: D) -> Result<Stations, D::Error> {
    stations_from("measured", Raw::deserialize(d)?, true).map_err(de::Error::custom)
}

/// Deserializes `control.regulated`.
pub(crate) fn de_regulated<'de, D: Deserializer<'de>>(d: D) -> Result<Stations, D::Error> {
    stations_from("regulated", Raw::deserialize(d)?, true).map_err(de::Error::custom)
}

/// Which disturbance channels enter the generalized plant (`control.disturbance`).
#[derive(Debug, Clone, PartialEq)]
pub enum Disturbance {
    /// `"nodal"`: all 2n generalized nodal forces (mesh-dependent).
    Nodal,
    /// `"wind"`: the wind pressure alone, through the consistent load vector.
    Wind,
    /// A force and a moment at each station (the plant FMU's `d[2i-1]`, `d[2i]` of
    /// node i): the paper's nodal forces of the 4-element mesh at the quarter points.
    At(Stations),
    /// `{ dofs = [...] }`: generalized DOFs, 1-based as the plant FMU's `d[j]`
    /// (odd j = force, even j = moment; mesh-dependent).
    Dofs(Vec<usize>),
}

impl Default for Disturbance {
    fn default() -> Self {
        Disturbance::At(Stations::quarter_points())
    }
}

impl Serialize for Disturbance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Disturbance::Nodal => s.serialize_str("nodal"),
            Disturbance::Wind => s.serialize_str("wind"),
            Disturbance::At(st) => st.serialize(s),
            Disturbance::Dofs(v) => serialize_table(s, "dofs", v),
        }
    }
}

impl<'de> Deserialize<'de> for Disturbance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let raw = Raw::deserialize(d)?;
        match raw {
            Raw::Name(s) if s == "nodal" => Ok(Disturbance::Nodal),
            Raw::Name(s) if s == "wind" => Ok(Disturbance::Wind),
            Raw::Table(t) if t.contains_key("dofs") && t.len() == 1 => {
                let v = &t["dofs"];
                if v.is_empty() {
                    return Err(de::Error::custom("control.disturbance: empty list of DOFs"));
                }
                indices("disturbance", "DOF numbers", v)
                    .map(Disturbance::Dofs)
                    .map_err(de::Error::custom)
            }
            raw => stations_from("disturbance", raw, false)
                .map(Disturbance::At)
                .map_err(de::Error::custom),
        }
    }
}
