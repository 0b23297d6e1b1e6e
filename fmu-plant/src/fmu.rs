//! The plant FMU (`SmartBeamPlant`): the value-reference table and the model hooks for
//! the shared `fmi2` layer. The C ABI itself is one `fmi2::export_fmu2!` call in the
//! thin cdylib crate `fmu-plant/cdylib` ([`IDENTITY`]).
//!
//! # Variables
//! The mesh and patch layout come from `resources/beam.toml` (read at fmi2Instantiate)
//! and decide the variable list; value references are positions in one table
//! ([`PlantLayout`]) that drives fmi2Get/SetReal *and* generates modelDescription.xml
//! (so the two cannot disagree; the GUID is the hash of that description):
//!
//! | vr | variables | causality / variability |
//! |---|---|---|
//! | 0..np | beam parameters `E`, `rho`, `E_p`, `d31`, `rho_p`, `xi33`, `L`, `b`, `h`, `b_S`, `h_S`, `b_A`, `h_A`, `alpha`, `beta` (Rayleigh) or `zeta` (modal) | parameter / fixed |
//! | then | `u[1..n_a]`, `p_wind`, `d[1..2n]`, `a_base` | input / continuous |
//! | then | `w[1..n]`, `psi[1..n]`, `v_sensor[1..n_s]`, `base_shear`, `base_moment` | output / continuous |
//! | then | `x[1..4n]`: the continuous states x = [q; q̇] | local / continuous, initial exact, start 0 |
//! | then | `der(x[1..4n])`: their derivatives ẋ = A x + B u (`derivative=` the state) | local / continuous |
//!
//! Changing `L` scales the patch positions with it (the layout is fixed in element
//! terms). Parameters are settable until fmi2ExitInitializationMode, where the beam is
//! rebuilt (`Beam::from_config` → `plant_system()`). Each declares its plausibility
//! range ([`crate::config::limits`]) as `min`/`max`, which the `fmi2` layer enforces
//! along with causality and variability; a parameter set that passes those but not the
//! beam's own checks is refused at fmi2ExitInitializationMode.
//!
//! # Stepping
//! Inputs are held over a communication step, so the exact solution of
//! ẋ = A x + B u over [t, t+h] is the zero-order-hold map. The beam's damping is
//! proportional (Rayleigh αM + βK, or modal), so its mass-normalized modes Φ split it
//! into 2n independent oscillators, each with a closed-form ZOH:
//! [`lti::modal_zoh::ModalZohStepper`] steps x = [q; q̇] through the modal coordinates
//! (ΦᵀM q, ΦᵀM q̇) with the same A's K, D and the same B, in O(n²) per step and O(n)
//! per new step size. The state stays the physical x. Should the modes not
//! diagonalize the damping (the check of `lti::modal_zoh`; no Rayleigh or modal
//! configuration fails it), the plant steps with the dense
//! [`lti::discretize::ZohStepper`] instead, [A_d B_d; 0 I] = exp([A B; 0 0] h), after
//! [`BeamConfig::check_dense_zoh_memory`]. Both keep the pairs of [`ZOH_CACHE_SIZE`]
//! step sizes, so variable step sizes are exact and cheap. A step whose new state would
//! leave double range is refused (fmi2Error) with the state kept. Outputs are
//! y = C x + D u, computed lazily when read (D ≠ 0 only in the support-reaction rows);
//! one beyond double range is an fmi2Error of fmi2GetReal.
//!
//! # Model Exchange and partial derivatives
//! The same archive offers Model Exchange: the importer integrates ẋ = A x + B u itself
//! ([`Model::get_derivatives`], no event indicators), and both interfaces give the
//! exact Jacobian blocks of the LTI model ([`Model::jacobian`]): ∂ẋ/∂x = A,
//! ∂ẋ/∂u = B, ∂y/∂x = C, ∂y/∂u = D, entries of the built matrices themselves. The
//! `ModelStructure` dependencies are the nonzero patterns of the same four matrices.
//! Setting `x[k]` before initialization ends sets the initial state of either interface.
//!
//! # FMU state
//! The parameters, the inputs and the state x, as three [`fmi2::StateField`]s.

use crate::beam::Beam;
use crate::config::{limits, BeamConfig, DampingModel, Plausible, Zeta};
use fmi2::{BaseType, Interfaces, Model, ModelError, StateField};
use lti::discretize::{DiscretizeError, ZohStepper};
use lti::modal_zoh::{ModalZohError, ModalZohStepper};
use modeldescription::{DefaultExperiment, ModelDescription, ScalarVariable, StructureList, Unit};
use nalgebra::{DMatrix, DVector};
use std::path::Path;
use std::sync::Arc;

/// The plant FMU's fixed names: model identifier, cdylib crate, resource file.
pub const IDENTITY: fmi2::FmuIdentity = fmi2::FmuIdentity {
    model_name: "SmartBeamPlant",
    model_identifier: "SmartBeamPlant",
    cdylib_crate: "fmu_plant_cdylib",
    resource_file: "beam.toml",
};
/// The model identifier (the archive's and the shared library's file stem).
pub const MODEL_IDENTIFIER: &str = IDENTITY.model_identifier;
/// The beam configuration file inside the FMU's `resources/`.
pub const RESOURCE_FILE: &str = IDENTITY.resource_file;
/// The model equations in brief, as an HTML fragment for the FMU's
/// `documentation/index.html` (the exporter adds the variables and the configuration).
pub const EQUATIONS_HTML: &str = "\
<p>A cantilever (clamped at x = 0, length L, width b, thickness h) of Euler&ndash;Bernoulli \
elements with Hermite cubic shape functions, two DOF per node (deflection w, rotation \
&psi; = &part;w/&part;x) and consistent mass; piezo patches bonded on patched elements \
(bottom: actuator, top: sensor) add to EI and &rho;A.</p>
<pre>
M q&#776; + D q&#775; + K q = F*&middot;u + f_wind&middot;p_wind + d + f_base&middot;a_base
D = &alpha; M + &beta; K (Rayleigh) or modal damping &zeta;
actuator moment per volt:  M_A = E_p d31 b_A (h + h_A)/2, &minus;M_A / +M_A on the patch's end rotations
sensor voltage:            V_S = E_p d31 b_S (h + h_S)/2 (&psi;_j &minus; &psi;_i) / C_p,  C_p = &xi;33 b_S &ell; / h_S
x = [q; q&#775;],  x&#775; = A x + B u_all,  y = C x + D u_all
</pre>
<p>q is relative to the support; a_base is the support's absolute acceleration. \
base_shear / base_moment are the load the beam transmits into its support (+w, +&psi;). \
Each communication step is integrated exactly with the inputs held (zero-order hold), \
mode by mode: the mass-normalized modes of the proportionally damped beam are independent \
oscillators, each with its closed-form step.</p>
";

/// How many step sizes keep their discretization (per-mode pairs, or (A_d, B_d)); a master alternating between a few
/// step sizes (e.g. a last shortened step) never recomputes an exponential.
pub const ZOH_CACHE_SIZE: usize = 8;

/// One beam parameter exposed as an FMI parameter: its modelDescription entry, the
/// [`BeamConfig`] value it reads and writes, and the plausibility range it must lie in
/// (declared as its min/max). The rows are [`Param::BEAM`], [`Param::RAYLEIGH`] and
/// [`Param::MODAL`].
#[derive(Debug, Clone, Copy)]
pub struct Param {
    /// The FMI variable name.
    pub name: &'static str,
    /// Its unit (declared in UnitDefinitions).
    pub unit: &'static str,
    /// Its description.
    pub description: &'static str,
    /// The plausibility range.
    pub range: Plausible,
    get: Get,
    set: Set,
}

/// Reads a parameter's value from the configuration.
type Get = fn(&BeamConfig) -> f64;
/// Writes a parameter's value into the configuration.
type Set = fn(&mut BeamConfig, f64);

/// Two parameters are the same if they have the same FMI name.
impl PartialEq for Param {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

/// The `get` and `set` of a parameter that is one `f64` field of [`BeamConfig`].
macro_rules! field {
    ($($path:ident).+) => {
        (|c: &BeamConfig| c.$($path).+, |c: &mut BeamConfig, v| c.$($path).+ = v)
    };
}

/// One row of the parameter table.
const fn row(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    range: Plausible,
    (get, set): (Get, Set),
) -> Param {
    Param {
        name,
        unit,
        description,
        range,
        get,
        set,
    }
}

/// `L`: the patches keep their relative positions.
fn set_length(c: &mut BeamConfig, v: f64) {
    let s = v / c.length;
    for p in &mut c.patches {
        p.start *= s;
        p.end *= s;
    }
    c.length = v;
}

impl Param {
    /// The material and section parameters every beam has, in value-reference order.
    #[rustfmt::skip]
    pub const BEAM: [Param; 13] = {
        use limits::*;
        [
            row("E", "Pa", "Young's modulus of the host beam", MODULUS, field!(host.youngs_modulus)),
            row("rho", "kg/m3", "Density of the host beam", DENSITY, field!(host.density)),
            row("E_p", "Pa", "Young's modulus of the piezo layers", MODULUS, field!(piezo.youngs_modulus)),
            row("d31", "m/V", "Piezoelectric strain constant d31", D31, field!(piezo.d31)),
            row("rho_p", "kg/m3", "Density of the piezo layers", DENSITY, field!(piezo.density)),
            row("xi33", "F/m", "Permittivity xi33 of the piezo layers", PERMITTIVITY, field!(piezo.permittivity)),
            row("L", "m", "Beam length (patch positions scale with it)", LENGTH, (|c| c.length, set_length)),
            row("b", "m", "Width of the host beam", SECTION, field!(width)),
            row("h", "m", "Thickness of the host beam", SECTION, field!(thickness)),
            row("b_S", "m", "Sensor layer width", SECTION, field!(piezo.sensor_width)),
            row("h_S", "m", "Sensor layer thickness", SECTION, field!(piezo.sensor_thickness)),
            row("b_A", "m", "Actuator layer width", SECTION, field!(piezo.actuator_width)),
            row("h_A", "m", "Actuator layer thickness", SECTION, field!(piezo.actuator_thickness)),
        ]
    };

    /// The parameters of Rayleigh damping D = αM + βK (after [`Param::BEAM`]).
    #[rustfmt::skip]
    pub const RAYLEIGH: [Param; 2] = [
        row("alpha", "1/s", "Rayleigh damping: mass coefficient", limits::RAYLEIGH_ALPHA, field!(damping.alpha)),
        row("beta", "s", "Rayleigh damping: stiffness coefficient", limits::RAYLEIGH_BETA, field!(damping.beta)),
    ];

    /// The parameter of modal damping (after [`Param::BEAM`]): one ratio; setting it
    /// makes the damping of every mode that ratio.
    pub const MODAL: [Param; 1] = [row(
        "zeta",
        "1",
        "Modal damping ratio (every mode)",
        limits::ZETA,
        (
            |c| c.damping.zeta.of_mode(0),
            |c, v| c.damping.zeta = Zeta::Uniform(v),
        ),
    )];

    /// The value in `c`.
    pub fn get(&self, c: &BeamConfig) -> f64 {
        (self.get)(c)
    }

    /// Writes `v` into `c` (for `L`, the patches scale along).
    fn apply(&self, c: &mut BeamConfig, v: f64) {
        (self.set)(c, v)
    }
}

/// The value-reference table of one mesh/patch layout.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantLayout {
    /// Parameters, vr 0..params.len().
    pub params: Vec<Param>,
    /// Number of free nodes n (= elements).
    pub n: usize,
    /// Actuators n_a.
    pub na: usize,
    /// Sensors n_s.
    pub ns: usize,
}

impl PlantLayout {
    /// The layout implied by a beam configuration.
    pub fn of(config: &BeamConfig) -> Self {
        let damping: &[Param] = match config.damping.model {
            DampingModel::Rayleigh => &Param::RAYLEIGH,
            DampingModel::Modal => &Param::MODAL,
        };
        let params = [&Param::BEAM[..], damping].concat();
        let np = config.patches.len();
        PlantLayout {
            params,
            n: config.elements,
            na: np,
            ns: np,
        }
    }

    /// Number of plant inputs: n_a + 1 + 2n + 1.
    pub fn n_inputs(&self) -> usize {
        self.na + 2 * self.n + 2
    }

    /// Number of plant outputs: 2n + n_s + 2.
    pub fn n_outputs(&self) -> usize {
        2 * self.n + self.ns + 2
    }

    /// First input vr.
    pub fn input_vr0(&self) -> u32 {
        self.params.len() as u32
    }

    /// First output vr.
    pub fn output_vr0(&self) -> u32 {
        (self.params.len() + self.n_inputs()) as u32
    }

    /// Number of continuous states: x = [q; q̇], 4n.
    pub fn n_states(&self) -> usize {
        4 * self.n
    }

    /// First state vr (`x[1]`); the derivatives follow the states.
    pub fn state_vr0(&self) -> u32 {
        self.output_vr0() + self.n_outputs() as u32
    }

    /// First state-derivative vr (`der(x[1])`).
    pub fn derivative_vr0(&self) -> u32 {
        self.state_vr0() + self.n_states() as u32
    }

    /// Total number of Real variables.
    pub fn n_vars(&self) -> usize {
        self.params.len() + self.n_inputs() + self.n_outputs() + 2 * self.n_states()
    }

    /// What `vr` is.
    pub fn classify(&self, vr: u32) -> Option<Slot> {
        let v = vr as usize;
        let np = self.params.len();
        let x0 = self.state_vr0() as usize;
        let dx0 = self.derivative_vr0() as usize;
        if v < np {
            Some(Slot::Param(v))
        } else if v < np + self.n_inputs() {
            Some(Slot::Input(v - np))
        } else if v < x0 {
            Some(Slot::Output(v - np - self.n_inputs()))
        } else if v < dx0 {
            Some(Slot::State(v - x0))
        } else if v < self.n_vars() {
            Some(Slot::Derivative(v - dx0))
        } else {
            None
        }
    }

    /// Variable names in vr order.
    pub fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.params.iter().map(|p| p.name.to_string()).collect();
        v.extend((1..=self.na).map(|i| format!("u[{i}]")));
        v.push("p_wind".into());
        v.extend((1..=2 * self.n).map(|i| format!("d[{i}]")));
        v.push("a_base".into());
        v.extend((1..=self.n).map(|i| format!("w[{i}]")));
        v.extend((1..=self.n).map(|i| format!("psi[{i}]")));
        v.extend((1..=self.ns).map(|i| format!("v_sensor[{i}]")));
        v.push("base_shear".into());
        v.push("base_moment".into());
        v.extend((1..=self.n_states()).map(|i| format!("x[{i}]")));
        v.extend((1..=self.n_states()).map(|i| format!("der(x[{i}])")));
        v
    }
}

/// What a value reference addresses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// Parameter index.
    Param(usize),
    /// Input index (into the plant input vector).
    Input(usize),
    /// Output index (into the plant output vector).
    Output(usize),
    /// State index (into x).
    State(usize),
    /// State-derivative index (into ẋ).
    Derivative(usize),
}

/// The continuous-time plant ẋ = A x + B u, y = C x + D u, shared by the model and its
/// description (whose dependencies are the matrices' nonzero patterns).
#[derive(Debug, Clone, Copy)]
pub struct PlantMatrices<'a> {
    /// A, 4n × 4n.
    pub a: &'a DMatrix<f64>,
    /// B, 4n × inputs.
    pub b: &'a DMatrix<f64>,
    /// C, outputs × 4n.
    pub c: &'a DMatrix<f64>,
    /// D, outputs × inputs.
    pub d: &'a DMatrix<f64>,
}

/// The unit and the description of state `k` (0-based) of x = [q; q̇], q = [w₁, ψ₁, …],
/// and the unit of its derivative.
fn state_meaning(k: usize, n2: usize) -> (&'static str, &'static str, String) {
    let dof = k % n2;
    let node = dof / 2 + 1;
    let rate = k >= n2;
    let what = match (dof.is_multiple_of(2), rate) {
        (true, false) => format!("State: deflection w of node {node}"),
        (false, false) => format!("State: rotation psi of node {node}"),
        (true, true) => format!("State: deflection rate dw/dt of node {node}"),
        (false, true) => format!("State: rotation rate dpsi/dt of node {node}"),
    };
    let (u, du) = match (dof.is_multiple_of(2), rate) {
        (true, false) => ("m", "m/s"),
        (false, false) => ("rad", "rad/s"),
        (true, true) => ("m/s", "m/s2"),
        (false, true) => ("rad/s", "rad/s2"),
    };
    (u, du, what)
}

/// Builds modelDescription.xml's content from the layout and the (resource) config whose
/// values are the parameter start values; the nonzero patterns of the plant's matrices
/// give the dependencies of the outputs (C, D) and of the state derivatives (A, B).
pub fn model_description(
    layout: &PlantLayout,
    config: &BeamConfig,
    m: PlantMatrices<'_>,
) -> Result<modeldescription::ModelDescription, ModelError> {
    let mut b = IDENTITY.description_builder_for(<PlantFmu as Model>::INTERFACES);
    b.description(
        "Piezo-laminated smart cantilever beam (Euler-Bernoulli FE, piezo sensors/actuators), \
         exact zero-order-hold stepping",
    );
    for u in [
        Unit::kg_m_s_a_rad("m", 0, 1, 0, 0, 0),
        Unit::kg_m_s_a_rad("rad", 0, 0, 0, 0, 1),
        Unit::kg_m_s_a_rad("V", 1, 2, -3, -1, 0),
        Unit::kg_m_s_a_rad("Pa", 1, -1, -2, 0, 0),
        Unit::kg_m_s_a_rad("N", 1, 1, -2, 0, 0),
        Unit::kg_m_s_a_rad("N.m", 1, 2, -2, 0, 0),
        Unit::kg_m_s_a_rad("m/s2", 0, 1, -2, 0, 0),
        Unit::kg_m_s_a_rad("kg/m3", 1, -3, 0, 0, 0),
        Unit::kg_m_s_a_rad("m/V", -1, -1, 3, 1, 0),
        Unit::kg_m_s_a_rad("F/m", -1, -3, 4, 2, 0),
        Unit::kg_m_s_a_rad("1/s", 0, 0, -1, 0, 0),
        Unit::kg_m_s_a_rad("s", 0, 0, 1, 0, 0),
        Unit::kg_m_s_a_rad("1", 0, 0, 0, 0, 0),
        Unit::kg_m_s_a_rad("m/s", 0, 1, -1, 0, 0),
        Unit::kg_m_s_a_rad("rad/s", 0, 0, -1, 0, 1),
        Unit::kg_m_s_a_rad("rad/s2", 0, 0, -2, 0, 1),
    ] {
        b.unit(u);
    }
    b.default_experiment(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(1.0),
        tolerance: None,
        step_size: Some(1e-3),
    });
    let names = layout.names();
    let mut vr = 0u32;
    for p in &layout.params {
        b.add_variable(
            ScalarVariable::real(p.name, vr)
                .description(p.description)
                .fixed_parameter()
                .start(p.get(config))
                .min(p.range.min)
                .max(p.range.max)
                .unit(p.unit),
        );
        vr += 1;
    }
    let n2 = 2 * layout.n;
    let mut input_idx = Vec::with_capacity(layout.n_inputs());
    for k in 0..layout.n_inputs() {
        let (u, desc) = if k < layout.na {
            ("V", "Actuator voltage")
        } else if k == layout.na {
            ("Pa", "Uniform wind pressure on the beam face")
        } else if k < layout.na + 1 + n2 {
            let j = k - layout.na - 1;
            if j.is_multiple_of(2) {
                ("N", "Generalized nodal force on a deflection DOF")
            } else {
                ("N.m", "Generalized nodal moment on a rotation DOF")
            }
        } else {
            ("m/s2", "Base (support) acceleration")
        };
        input_idx.push(
            b.add_variable(
                ScalarVariable::real(names[vr as usize].clone(), vr)
                    .description(desc)
                    .input()
                    .start(0.0)
                    .unit(u),
            ),
        );
        vr += 1;
    }
    let nx = layout.n_states();
    let state_idx0 = b.next_index() + layout.n_outputs();
    let state_idx: Vec<usize> = (state_idx0..state_idx0 + nx).collect();
    let deps_of = |row: usize, xm: &DMatrix<f64>, um: &DMatrix<f64>| -> Vec<usize> {
        let states = (0..nx)
            .filter(|&j| xm[(row, j)] != 0.0)
            .map(|j| state_idx[j]);
        let inputs = (0..layout.n_inputs())
            .filter(|&j| um[(row, j)] != 0.0)
            .map(|j| input_idx[j]);
        let mut v: Vec<usize> = inputs.chain(states).collect();
        v.sort_unstable();
        v
    };
    for k in 0..layout.n_outputs() {
        let (u, desc) = if k < layout.n {
            ("m", "Nodal deflection (relative to the support)")
        } else if k < 2 * layout.n {
            ("rad", "Nodal rotation")
        } else if k < 2 * layout.n + layout.ns {
            ("V", "Sensor patch voltage")
        } else if k == 2 * layout.n + layout.ns {
            ("N", "Shear force the beam transmits into its support")
        } else {
            ("N.m", "Bending moment the beam transmits into its support")
        };
        let idx = b.add_variable(
            ScalarVariable::real(names[vr as usize].clone(), vr)
                .description(desc)
                .output()
                .unit(u),
        );
        b.dependencies(StructureList::Outputs, idx, deps_of(k, m.c, m.d), None);
        vr += 1;
    }
    let n2 = 2 * layout.n;
    for (k, &state) in state_idx.iter().enumerate() {
        let (u, _, desc) = state_meaning(k, n2);
        let idx = b.add_variable(
            ScalarVariable::real(names[vr as usize].clone(), vr)
                .description(desc)
                .initial(modeldescription::Initial::Exact)
                .start(0.0)
                .unit(u),
        );
        debug_assert_eq!(idx, state);
        vr += 1;
    }
    for (k, &state) in state_idx.iter().enumerate() {
        let (_, du, desc) = state_meaning(k, n2);
        let idx = b.add_variable(
            ScalarVariable::real(names[vr as usize].clone(), vr)
                .description(format!("Derivative of x[{}] ({})", k + 1, &desc[7..]))
                .unit(du)
                .derivative_of(state),
        );
        b.dependencies(StructureList::Derivatives, idx, deps_of(k, m.a, m.b), None);
        vr += 1;
    }
    debug_assert_eq!(vr as usize, layout.n_vars());
    b.build()
        .map_err(|e| ModelError::Other(format!("modelDescription: {e}")))
}

/// The built continuous-time plant: its output equation and its ZOH stepper.
#[derive(Debug, Clone)]
struct Built {
    /// Parameter values it was built with (bit-compared to decide on a rebuild).
    params: Vec<f64>,
    a: Arc<DMatrix<f64>>,
    b: Arc<DMatrix<f64>>,
    c: Arc<DMatrix<f64>>,
    d: Arc<DMatrix<f64>>,
    /// The exact ZOH with its per-step-size cache (cheap to clone: shared).
    stepper: PlantStepper,
}

/// The plant's exact ZOH: mode by mode, or the dense exponential for a damping the modes
/// do not diagonalize (module doc).
#[derive(Debug, Clone)]
enum PlantStepper {
    Modal(ModalZohStepper),
    Dense(ZohStepper),
}

impl PlantStepper {
    fn nstates(&self) -> usize {
        match self {
            PlantStepper::Modal(s) => s.nstates(),
            PlantStepper::Dense(s) => s.nstates(),
        }
    }

    fn step(
        &mut self,
        x: &mut DVector<f64>,
        u: &DVector<f64>,
        h: f64,
    ) -> Result<(), DiscretizeError> {
        match self {
            PlantStepper::Modal(s) => s.step(x, u, h),
            PlantStepper::Dense(s) => s.step(x, u, h),
        }
    }
}

impl Built {
    fn matrices(&self) -> PlantMatrices<'_> {
        PlantMatrices {
            a: &self.a,
            b: &self.b,
            c: &self.c,
            d: &self.d,
        }
    }
}

/// The plant FMU model (implements [`fmi2::Model`]).
#[derive(Debug, Clone)]
pub struct PlantFmu {
    base: BeamConfig,
    layout: PlantLayout,
    md: Arc<ModelDescription>,
    params: Vec<f64>,
    x: DVector<f64>,
    u: DVector<f64>,
    y: DVector<f64>,
    y_valid: bool,
    built: Built,
}

fn read_config(resources: Option<&Path>) -> Result<BeamConfig, ModelError> {
    let dir = resources.ok_or_else(|| ModelError::Resource {
        path: RESOURCE_FILE.into(),
        message: "no fmuResourceLocation given; the plant needs resources/beam.toml".into(),
    })?;
    let path = dir.join(RESOURCE_FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| ModelError::invalid_resource(path.display().to_string(), e))?;
    BeamConfig::from_toml_str(&text, &path.display().to_string())
        .map_err(|e| ModelError::invalid_resource(path.display().to_string(), e))
}

/// Builds the state-space plant of `config` (validated first: ranges, size, memory).
fn build(config: &BeamConfig, params: Vec<f64>) -> Result<Built, ModelError> {
    let resource = |e| ModelError::invalid_resource(RESOURCE_FILE, e);
    config.validate().map_err(resource)?;
    config.check_memory().map_err(resource)?;
    let beam = Beam::from_config(config).map_err(|e| ModelError::failed("", e))?;
    let ss = beam.plant_system();
    if ss.c.iter().chain(ss.d.iter()).any(|v| !v.is_finite()) {
        return Err(ModelError::Other(
            "beam model: non-finite output matrices C, D".into(),
        ));
    }
    let stepper = plant_stepper(config, &beam, &ss)?;
    Ok(Built {
        params,
        a: Arc::new(ss.a),
        b: Arc::new(ss.b),
        c: Arc::new(ss.c),
        d: Arc::new(ss.d),
        stepper,
    })
}

/// The modal stepper of the beam, or the dense one if its modes do not diagonalize the
/// damping (after the dense exponential's memory check).
fn plant_stepper(
    config: &BeamConfig,
    beam: &Beam,
    ss: &lti::statespace::StateSpace,
) -> Result<PlantStepper, ModelError> {
    let n2 = beam.n_dof();
    // B = [0; B₂]: the inputs act on q̈ only.
    debug_assert!(ss.b.rows(0, n2).iter().all(|&v| v == 0.0));
    let b2 = ss.b.rows(n2, n2).into_owned();
    let modal = ModalZohStepper::new(
        &beam.mass(),
        &beam.stiffness(),
        &beam.damping(),
        &beam.modes().shapes,
        &b2,
        ZOH_CACHE_SIZE,
    );
    match modal {
        Ok(s) => Ok(PlantStepper::Modal(s)),
        Err(ModalZohError::NotProportional { .. } | ModalZohError::NotDiagonalized { .. }) => {
            config
                .check_dense_zoh_memory()
                .map_err(|e| ModelError::invalid_resource(RESOURCE_FILE, e))?;
            let dense = ZohStepper::new(ss.a.clone(), ss.b.clone(), ZOH_CACHE_SIZE)
                .map_err(|e| ModelError::failed("beam model: ", e))?;
            Ok(PlantStepper::Dense(dense))
        }
        Err(e) => Err(ModelError::failed("beam model: ", e)),
    }
}

impl PlantFmu {
    /// Whether the plant steps mode by mode (`true`) or with the dense exponential (the
    /// fallback for a damping its modes do not diagonalize).
    pub fn steps_modally(&self) -> bool {
        matches!(self.built.stepper, PlantStepper::Modal(_))
    }

    /// Builds the plant from a beam configuration (what fmi2Instantiate does with
    /// `resources/beam.toml`); computes the model description and its GUID.
    pub fn from_config(config: BeamConfig) -> Result<Self, ModelError> {
        let layout = PlantLayout::of(&config);
        let params: Vec<f64> = layout.params.iter().map(|p| p.get(&config)).collect();
        let built = build(&config, params.clone())?;
        let md = model_description(&layout, &config, built.matrices())?;
        Ok(PlantFmu {
            md: Arc::new(md),
            x: DVector::zeros(built.stepper.nstates()),
            u: DVector::zeros(layout.n_inputs()),
            y: DVector::zeros(layout.n_outputs()),
            y_valid: false,
            params,
            layout,
            base: config,
            built,
        })
    }

    /// The variable table.
    pub fn layout(&self) -> &PlantLayout {
        &self.layout
    }

    /// The configuration with the current parameter values applied.
    pub fn current_config(&self) -> BeamConfig {
        let mut c = self.base.clone();
        for (p, &v) in self.layout.params.iter().zip(&self.params) {
            if p.get(&c).to_bits() != v.to_bits() {
                p.apply(&mut c, v);
            }
        }
        c
    }

    /// Rebuilds the plant if the parameters changed since the last build (on error
    /// nothing changes).
    fn ensure_built(&mut self) -> Result<(), ModelError> {
        let same = self
            .built
            .params
            .iter()
            .zip(&self.params)
            .all(|(a, c)| a.to_bits() == c.to_bits());
        if !same {
            self.built = build(&self.current_config(), self.params.clone())?;
            self.y_valid = false;
        }
        Ok(())
    }

    /// The continuous state x = [q; q̇].
    pub fn state(&self) -> &DVector<f64> {
        &self.x
    }

    /// The matrices A, B, C, D of the plant built for the current parameters (rebuilt
    /// first if they changed).
    pub fn matrices(&mut self) -> Result<PlantMatrices<'_>, ModelError> {
        self.ensure_built()?;
        Ok(self.built.matrices())
    }

    /// ẋ = A x + B u for the current state and inputs.
    fn derivatives(&mut self) -> Result<DVector<f64>, ModelError> {
        self.ensure_built()?;
        let mut dx = DVector::zeros(self.x.len());
        dx.gemv(1.0, &self.built.a, &self.x, 0.0);
        dx.gemv(1.0, &self.built.b, &self.u, 1.0);
        Ok(dx)
    }

    fn outputs(&mut self) -> Result<&DVector<f64>, ModelError> {
        if !self.y_valid {
            self.ensure_built()?;
            self.y.gemv(1.0, &self.built.c, &self.x, 0.0);
            self.y.gemv(1.0, &self.built.d, &self.u, 1.0);
            self.y_valid = true;
        }
        Ok(&self.y)
    }
}

fn undeclared(vr: u32) -> ModelError {
    ModelError::UnknownValueReference {
        vr,
        ty: BaseType::Real,
    }
}

impl Model for PlantFmu {
    const IDENTITY: fmi2::FmuIdentity = IDENTITY;
    const INTERFACES: Interfaces = Interfaces::ALL;

    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError> {
        PlantFmu::from_config(read_config(resources)?)
    }

    fn description(&self) -> &ModelDescription {
        &self.md
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.ensure_built()
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ModelError> {
        let layout = &self.layout;
        let wants = |f: fn(&Slot) -> bool| {
            vrs.iter()
                .any(|&vr| layout.classify(vr).as_ref().is_some_and(f))
        };
        let (outputs, derivatives) = (
            wants(|s| matches!(s, Slot::Output(_))),
            wants(|s| matches!(s, Slot::Derivative(_))),
        );
        if outputs {
            self.outputs()?;
        }
        let dx = if derivatives {
            Some(self.derivatives()?)
        } else {
            None
        };
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = match (self.layout.classify(vr), &dx) {
                (Some(Slot::Param(k)), _) => self.params[k],
                (Some(Slot::Input(k)), _) => self.u[k],
                (Some(Slot::Output(k)), _) => self.y[k],
                (Some(Slot::State(k)), _) => self.x[k],
                (Some(Slot::Derivative(k)), Some(dx)) => dx[k],
                _ => return Err(undeclared(vr)),
            };
        }
        Ok(())
    }

    /// The layer has checked every vr (a parameter or a state before initialization
    /// ends, or an input) and every value (finite, within the parameter's range).
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ModelError> {
        if let Some(&vr) = vrs.iter().find(|&&vr| {
            !matches!(
                self.layout.classify(vr),
                Some(Slot::Param(_) | Slot::Input(_) | Slot::State(_))
            )
        }) {
            return Err(undeclared(vr));
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            match self.layout.classify(vr) {
                Some(Slot::Param(k)) => self.params[k] = v,
                Some(Slot::Input(k)) => self.u[k] = v,
                Some(Slot::State(k)) => self.x[k] = v,
                _ => {}
            }
        }
        self.y_valid = false;
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        self.ensure_built()?;
        self.built
            .stepper
            .step(&mut self.x, &self.u, h)
            .map_err(|e| ModelError::failed("", e))?;
        self.y_valid = false;
        Ok(())
    }

    fn continuous_state_count(&self) -> usize {
        self.x.len()
    }

    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), ModelError> {
        x.copy_from_slice(self.x.as_slice());
        Ok(())
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        self.x.as_mut_slice().copy_from_slice(x);
        self.y_valid = false;
        Ok(())
    }

    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), ModelError> {
        dx.copy_from_slice(self.derivatives()?.as_slice());
        Ok(())
    }

    /// ∂ẋ/∂x = A, ∂ẋ/∂u = B, ∂y/∂x = C, ∂y/∂u = D, entry by entry.
    fn jacobian(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        self.ensure_built()?;
        let m = self.built.matrices();
        let names = self.layout.names();
        let nk = knowns.len();
        for (i, &uv) in unknowns.iter().enumerate() {
            for (j, &kv) in knowns.iter().enumerate() {
                let (u, k) = (self.layout.classify(uv), self.layout.classify(kv));
                out[i * nk + j] = match (u, k) {
                    (Some(Slot::Derivative(r)), Some(Slot::State(c))) => m.a[(r, c)],
                    (Some(Slot::Derivative(r)), Some(Slot::Input(c))) => m.b[(r, c)],
                    (Some(Slot::Output(r)), Some(Slot::State(c))) => m.c[(r, c)],
                    (Some(Slot::Output(r)), Some(Slot::Input(c))) => m.d[(r, c)],
                    _ => {
                        let name = |vr: u32| {
                            names
                                .get(vr as usize)
                                .cloned()
                                .unwrap_or_else(|| format!("vr {vr}"))
                        };
                        return Err(ModelError::Other(format!(
                            "d {} / d {} is not offered: the unknowns are state derivatives \
                             and outputs, the knowns states and inputs",
                            name(uv),
                            name(kv)
                        )));
                    }
                };
            }
        }
        Ok(())
    }

    fn state_fields(&mut self) -> Vec<StateField<'_>> {
        vec![
            StateField::reals("params", self.params.as_mut_slice()),
            StateField::reals("u", self.u.as_mut_slice()),
            StateField::reals("x", self.x.as_mut_slice()),
        ]
    }

    /// Parameters within their ranges (the ranges fmi2SetReal enforces) and a plant built
    /// for them.
    fn state_restored(&mut self) -> Result<(), ModelError> {
        for (p, &v) in self.layout.params.iter().zip(&self.params) {
            if !p.range.contains(v) {
                return Err(ModelError::State(format!(
                    "parameter `{}` = {v} is outside [{:e}, {:e}]",
                    p.name, p.range.min, p.range.max
                )));
            }
        }
        self.y_valid = false;
        self.ensure_built()
    }
}
