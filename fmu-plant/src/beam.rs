//! The finite-element model of the piezo-laminated cantilever (paper §II).
//!
//! # Elements
//! Euler–Bernoulli beam elements of length ℓₑ = L/ne with Hermite cubic shape
//! functions and nodal DOFs (w, ψ = ∂w/∂x). Element stiffness and consistent
//! mass, DOF order (wᵢ, ψᵢ, wⱼ, ψⱼ):
//!
//! ```text
//! Kₑ = EI/ℓ³ [ 12   6ℓ   -12   6ℓ ;  6ℓ  4ℓ²  -6ℓ  2ℓ² ; -12 -6ℓ 12 -6ℓ ;  6ℓ 2ℓ² -6ℓ 4ℓ² ]
//! Mₑ = ρAℓ/420 [ 156 22ℓ 54 -13ℓ ; 22ℓ 4ℓ² 13ℓ -3ℓ² ; 54 13ℓ 156 -22ℓ ; -13ℓ -3ℓ² -22ℓ 4ℓ² ]
//! ```
//! An element under a patch has the laminated section
//! EI = E b h³/12 + Σₚ E_p b_p[(h/2+h_p)³ − (h/2)³]/3 and ρA = ρbh + Σₚ ρ_p b_p h_p
//! (sensor on top, actuator at the bottom, both with their own width/thickness).
//!
//! # Assembly and partition
//! Nodes 0..=ne at xᵢ = iL/ne; node 0 is clamped. The *full* matrices (2(ne+1)
//! DOFs) are partitioned into clamped (c = w₀, ψ₀) and free (f) DOFs; the model
//! uses q = [w₁, ψ₁, …, wₙ, ψₙ] (n = ne, Eq. 14) and x = [q; q̇].
//!
//! # Piezo patches
//! Actuator (Eq. 9–10): a voltage V gives M_A = E_p d31 b_A z̄_A V with
//! z̄_A = (h + h_A)/2, applied as −M_A on ψ of the patch's first node and +M_A on
//! ψ of its last node (the share on the clamped node goes into the support).
//! Sensor (Eq. 3): q_S = E_p d31 b_S z̄_S (ψⱼ − ψᵢ), z̄_S = (h + h_S)/2, and the
//! voltage V_S = q_S / C_p with C_p = ξ33 b_S ℓ_p / h_S (ℓ_p the patch length).
//!
//! # Loads
//! * generalized nodal forces d ∈ ℝ²ⁿ on the free DOFs (G = [0; M⁻¹], Eq. 16);
//! * uniform wind pressure p \[Pa\]: the line load p·b as consistent nodal loads,
//!   per element p b ℓ [1/2, ℓ/12, 1/2, −ℓ/12];
//! * base acceleration a_g [m/s²]: with r the rigid translation (w = 1, ψ = 0 at
//!   every node, clamped one included) and q relative to the support, the free
//!   equations M_ff(q̈ + r_f a_g) + M_fc r_c a_g + D q̇ + K q = F_f give the
//!   effective load −(M_ff r_f + M_fc r_c) a_g.
//!
//! # Support reaction
//! From the clamped rows: R = M_cf(q̈ + r_f a_g) + M_cc r_c a_g + D_cf q̇ + K_cf q − F_c,
//! the force/moment the support exerts on the beam. The plant outputs
//! `base_shear`, `base_moment` are **the load the beam transmits into its
//! support, −R** (force in +w, moment in the +ψ sense): under a static tip
//! force P (+w) they are (+P, +P L); under a base acceleration a on a
//! quasi-static beam the shear is −m_total·a. Since q̈ depends on the inputs,
//! these outputs have feedthrough.
//!
//! # State space (Eq. 15–18)
//! A = [0 I; −M⁻¹K −M⁻¹D], B = [0; M⁻¹f*], G = [0; M⁻¹], C = J = deflections.

use crate::config::{BeamConfig, ConfigError, DampingModel};
use lti::statespace::StateSpace;
use nalgebra::{stack, DMatrix, DVector, SymmetricEigen};

/// Error building the beam model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A matrix that must be symmetric positive definite is not (e.g. M).
    #[error("beam model: matrix `{name}` is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        name: &'static str,
    },
}

/// Natural modes of the undamped beam, ascending in frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Angular natural frequencies ωᵢ [rad/s].
    pub omega: Vec<f64>,
    /// Natural frequencies fᵢ = ωᵢ/2π \[Hz\].
    pub frequencies_hz: Vec<f64>,
    /// Mass-normalized mode shapes (columns, Φᵀ M Φ = I), on the free DOFs q;
    /// sign chosen so the tip deflection is ≥ 0.
    pub shapes: DMatrix<f64>,
}

/// The paper's state-space matrices (Eq. 15–18, 30), x = [q; q̇].
#[derive(Debug, Clone, PartialEq)]
pub struct BeamStateSpace {
    /// A = [0 I; −M⁻¹K −M⁻¹D], 4n × 4n.
    pub a: DMatrix<f64>,
    /// B = [0; M⁻¹ f*], actuator voltages, 4n × n_a.
    pub b: DMatrix<f64>,
    /// G = [0; M⁻¹], generalized nodal forces, 4n × 2n.
    pub g: DMatrix<f64>,
    /// C: nodal deflections w₁…wₙ (x₁, x₃, …), n × 4n.
    pub c: DMatrix<f64>,
    /// J: regulated states (Eq. 30), the deflections, n × 4n.
    pub j: DMatrix<f64>,
    /// Input column of the wind pressure p \[Pa\]: [0; M⁻¹ f_wind], 4n × 1.
    pub b_wind: DMatrix<f64>,
    /// Input column of the base acceleration [m/s²]: [0; M⁻¹ f_base], 4n × 1.
    pub b_base: DMatrix<f64>,
}

/// A built beam model. All matrices in SI units.
#[derive(Debug, Clone)]
pub struct Beam {
    config: BeamConfig,
    /// Node positions incl. the clamped node 0.
    x_all: Vec<f64>,
    patch_nodes: Vec<(usize, usize)>,
    elem_ei: Vec<f64>,
    elem_rho_a: Vec<f64>,
    m_full: DMatrix<f64>,
    k_full: DMatrix<f64>,
    d_full: DMatrix<f64>,
    act_full: DMatrix<f64>,
    wind_full: DVector<f64>,
    sensor_charge: DMatrix<f64>,
    sensor_cap: Vec<f64>,
    modes: Modes,
}

/// Per element, the bending stiffness EI and the mass per length ρA: the
/// host's, plus both piezo layers' where a patch covers the element.
fn section_properties(config: &BeamConfig, patch_nodes: &[(usize, usize)]) -> (Vec<f64>, Vec<f64>) {
    let ne = config.elements;
    let (h, b) = (config.thickness, config.width);
    let p = &config.piezo;
    let ei_host = config.host.youngs_modulus * b * h.powi(3) / 12.0;
    let rho_a_host = config.host.density * b * h;
    let layer_ei = |bp: f64, hp: f64| {
        p.youngs_modulus * bp * ((h / 2.0 + hp).powi(3) - (h / 2.0).powi(3)) / 3.0
    };
    let ei_patch = layer_ei(p.sensor_width, p.sensor_thickness)
        + layer_ei(p.actuator_width, p.actuator_thickness);
    let rho_a_patch =
        p.density * (p.sensor_width * p.sensor_thickness + p.actuator_width * p.actuator_thickness);
    let mut elem_ei = vec![ei_host; ne];
    let mut elem_rho_a = vec![rho_a_host; ne];
    for &(s, e) in patch_nodes {
        for el in s..e {
            elem_ei[el] += ei_patch;
            elem_rho_a[el] += rho_a_patch;
        }
    }
    (elem_ei, elem_rho_a)
}

/// The mass and stiffness matrices and the wind-load vector (consistent
/// nodal loads of a unit pressure on the width) over all 2(ne+1) DOFs.
fn assemble(
    config: &BeamConfig,
    elem_ei: &[f64],
    elem_rho_a: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
    let ne = config.elements;
    let le = config.element_length();
    let b = config.width;
    let nd = 2 * (ne + 1);
    let mut m_full = DMatrix::zeros(nd, nd);
    let mut k_full = DMatrix::zeros(nd, nd);
    let mut wind_full = DVector::zeros(nd);
    for el in 0..ne {
        let ke = element_k(elem_ei[el], le);
        let me = element_m(elem_rho_a[el], le);
        let fe = [
            b * le / 2.0,
            b * le * le / 12.0,
            b * le / 2.0,
            -b * le * le / 12.0,
        ];
        for r in 0..4 {
            let gr = 2 * el + r;
            wind_full[gr] += fe[r];
            for c in 0..4 {
                let gc = 2 * el + c;
                m_full[(gr, gc)] += me[r][c];
                k_full[(gr, gc)] += ke[r][c];
            }
        }
    }
    (m_full, k_full, wind_full)
}

/// The piezo maps: the actuators' moment pairs per volt on all DOFs, the
/// sensors' charge per rotation on the free DOFs, and the sensors'
/// capacitances.
fn piezo_maps(
    config: &BeamConfig,
    patch_nodes: &[(usize, usize)],
    x_all: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
    let h = config.thickness;
    let p = &config.piezo;
    let n = config.elements;
    let nd = 2 * (n + 1);
    let ma_per_volt =
        p.youngs_modulus * p.d31 * p.actuator_width * (h + p.actuator_thickness) / 2.0;
    let qs_per_rad = p.youngs_modulus * p.d31 * p.sensor_width * (h + p.sensor_thickness) / 2.0;
    let na = patch_nodes.len();
    let mut act_full = DMatrix::zeros(nd, na);
    let mut sensor_charge = DMatrix::zeros(na, 2 * n);
    let mut sensor_cap = Vec::with_capacity(na);
    for (k, &(s, e)) in patch_nodes.iter().enumerate() {
        act_full[(2 * s + 1, k)] -= ma_per_volt;
        act_full[(2 * e + 1, k)] += ma_per_volt;
        // ψ of node i is free DOF 2(i−1)+1; the clamped node has ψ₀ = 0.
        if s > 0 {
            sensor_charge[(k, 2 * (s - 1) + 1)] -= qs_per_rad;
        }
        sensor_charge[(k, 2 * (e - 1) + 1)] += qs_per_rad;
        let lp = x_all[e] - x_all[s];
        sensor_cap.push(p.permittivity * p.sensor_width * lp / p.sensor_thickness);
    }
    (act_full, sensor_charge, sensor_cap)
}

/// The damping matrix over all DOFs: Rayleigh `αM + βK`, or modal
/// `D_ff = M Φ diag(2ζω) Φᵀ M` on the free DOFs (no damping coupling to the
/// support).
fn damping_matrix(
    config: &BeamConfig,
    m_full: &DMatrix<f64>,
    k_full: &DMatrix<f64>,
    m_ff: &DMatrix<f64>,
    modes: &Modes,
) -> DMatrix<f64> {
    let n = config.elements;
    let nd = 2 * (n + 1);
    match config.damping.model {
        DampingModel::Rayleigh => m_full * config.damping.alpha + k_full * config.damping.beta,
        DampingModel::Modal => {
            let phi = &modes.shapes;
            let diag = DVector::from_iterator(
                2 * n,
                (0..2 * n).map(|i| 2.0 * config.damping.zeta.of_mode(i) * modes.omega[i]),
            );
            let mphi = m_ff * phi;
            let d_ff = &mphi * DMatrix::from_diagonal(&diag) * mphi.transpose();
            let mut d = DMatrix::zeros(nd, nd);
            d.view_mut((2, 2), (2 * n, 2 * n))
                .copy_from(&(0.5 * (&d_ff + d_ff.transpose())));
            d
        }
    }
}

/// Hermite element stiffness.
fn element_k(ei: f64, l: f64) -> [[f64; 4]; 4] {
    let c = ei / (l * l * l);
    let (l2, x) = (l * l, l);
    [
        [12.0 * c, 6.0 * x * c, -12.0 * c, 6.0 * x * c],
        [6.0 * x * c, 4.0 * l2 * c, -6.0 * x * c, 2.0 * l2 * c],
        [-12.0 * c, -6.0 * x * c, 12.0 * c, -6.0 * x * c],
        [6.0 * x * c, 2.0 * l2 * c, -6.0 * x * c, 4.0 * l2 * c],
    ]
}

/// Hermite element consistent mass.
fn element_m(rho_a: f64, l: f64) -> [[f64; 4]; 4] {
    let c = rho_a * l / 420.0;
    let l2 = l * l;
    [
        [156.0 * c, 22.0 * l * c, 54.0 * c, -13.0 * l * c],
        [22.0 * l * c, 4.0 * l2 * c, 13.0 * l * c, -3.0 * l2 * c],
        [54.0 * c, 13.0 * l * c, 156.0 * c, -22.0 * l * c],
        [-13.0 * l * c, -3.0 * l2 * c, -22.0 * l * c, 4.0 * l2 * c],
    ]
}

impl Beam {
    /// Validates the configuration and builds the model (matrices, loads,
    /// piezo maps, modes).
    pub fn from_config(config: &BeamConfig) -> Result<Beam, ModelError> {
        config.validate()?;
        let ne = config.elements;
        let x_all: Vec<f64> = (0..=ne)
            .map(|i| i as f64 * config.element_length())
            .collect();
        let patch_nodes = config.patch_nodes()?;
        let (elem_ei, elem_rho_a) = section_properties(config, &patch_nodes);
        let (m_full, k_full, wind_full) = assemble(config, &elem_ei, &elem_rho_a);
        let (act_full, sensor_charge, sensor_cap) = piezo_maps(config, &patch_nodes, &x_all);
        let n = ne;
        let m_ff = m_full.view((2, 2), (2 * n, 2 * n)).into_owned();
        let k_ff = k_full.view((2, 2), (2 * n, 2 * n)).into_owned();
        let modes = compute_modes(&m_ff, &k_ff)?;
        let d_full = damping_matrix(config, &m_full, &k_full, &m_ff, &modes);
        Ok(Beam {
            config: config.clone(),
            x_all,
            patch_nodes,
            elem_ei,
            elem_rho_a,
            m_full,
            k_full,
            d_full,
            act_full,
            wind_full,
            sensor_charge,
            sensor_cap,
            modes,
        })
    }

    /// The configuration the model was built from.
    pub fn config(&self) -> &BeamConfig {
        &self.config
    }

    /// Number of free nodes n (= number of elements).
    pub fn n_nodes(&self) -> usize {
        self.x_all.len() - 1
    }

    /// Number of free DOFs 2n (length of q).
    pub fn n_dof(&self) -> usize {
        2 * self.n_nodes()
    }

    /// Number of states 4n (length of x = [q; q̇]).
    pub fn n_states(&self) -> usize {
        4 * self.n_nodes()
    }

    /// Number of actuators (one per patch).
    pub fn n_actuators(&self) -> usize {
        self.patch_nodes.len()
    }

    /// Number of sensors (one per patch).
    pub fn n_sensors(&self) -> usize {
        self.patch_nodes.len()
    }

    /// Positions x₁…xₙ of the free nodes \[m\] (the clamped node x₀ = 0 excluded).
    pub fn node_positions(&self) -> Vec<f64> {
        self.x_all[1..].to_vec()
    }

    /// For each patch, its first and last node index (0 = clamped node).
    pub fn patch_nodes(&self) -> &[(usize, usize)] {
        &self.patch_nodes
    }

    /// Bending stiffness EI [N·m²] of each element (laminated where patched).
    pub fn element_bending_stiffness(&self) -> &[f64] {
        &self.elem_ei
    }

    /// Mass per length ρA [kg/m] of each element (laminated where patched).
    pub fn element_mass_per_length(&self) -> &[f64] {
        &self.elem_rho_a
    }

    fn ff(&self, m: &DMatrix<f64>) -> DMatrix<f64> {
        let n2 = self.n_dof();
        m.view((2, 2), (n2, n2)).into_owned()
    }

    fn cf(&self, m: &DMatrix<f64>) -> DMatrix<f64> {
        m.view((0, 2), (2, self.n_dof())).into_owned()
    }

    /// Mass matrix M on the free DOFs (2n × 2n).
    pub fn mass(&self) -> DMatrix<f64> {
        self.ff(&self.m_full)
    }

    /// Stiffness matrix K on the free DOFs (2n × 2n).
    pub fn stiffness(&self) -> DMatrix<f64> {
        self.ff(&self.k_full)
    }

    /// Damping matrix D on the free DOFs (2n × 2n).
    pub fn damping(&self) -> DMatrix<f64> {
        self.ff(&self.d_full)
    }

    /// Full assembled mass matrix incl. the clamped node (2(n+1) square).
    pub fn mass_full(&self) -> &DMatrix<f64> {
        &self.m_full
    }

    /// Full assembled stiffness matrix incl. the clamped node.
    pub fn stiffness_full(&self) -> &DMatrix<f64> {
        &self.k_full
    }

    /// Full damping matrix incl. the clamped node (modal damping: zero
    /// coupling to the clamped DOFs).
    pub fn damping_full(&self) -> &DMatrix<f64> {
        &self.d_full
    }

    /// Actuator force vectors per volt f* on the free DOFs (2n × n_a, Eq. 10).
    pub fn actuator_forces(&self) -> DMatrix<f64> {
        self.act_full.rows(2, self.n_dof()).into_owned()
    }

    /// Actuator force vectors per volt on all DOFs incl. the clamped node.
    pub fn actuator_forces_full(&self) -> &DMatrix<f64> {
        &self.act_full
    }

    /// Actuator moment per volt M_A/V = E_p d31 b_A (h + h_A)/2 [N·m/V].
    pub fn actuator_moment_per_volt(&self) -> f64 {
        let p = &self.config.piezo;
        p.youngs_modulus * p.d31 * p.actuator_width * (self.config.thickness + p.actuator_thickness)
            / 2.0
    }

    /// Consistent nodal loads of a uniform wind pressure, per Pa (2n).
    pub fn wind_load(&self) -> DVector<f64> {
        self.wind_full.rows(2, self.n_dof()).into_owned()
    }

    /// Wind nodal loads per Pa on all DOFs incl. the clamped node.
    pub fn wind_load_full(&self) -> &DVector<f64> {
        &self.wind_full
    }

    /// Rigid translation r (w = 1, ψ = 0 at every node incl. the clamped one).
    pub fn rigid_translation(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.m_full.nrows(),
            (0..self.m_full.nrows()).map(|i| if i % 2 == 0 { 1.0 } else { 0.0 }),
        )
    }

    /// Effective load of a base acceleration, per m/s²: −(M_ff r_f + M_fc r_c) (2n).
    pub fn base_load(&self) -> DVector<f64> {
        let r = self.rigid_translation();
        -(self.m_full.rows(2, self.n_dof()) * r)
    }

    /// Total mass rᵀ M_full r \[kg\] (= ∫ρA dx).
    pub fn total_mass(&self) -> f64 {
        let r = self.rigid_translation();
        (r.transpose() * &self.m_full * &r)[(0, 0)]
    }

    /// Sensor charge per unit DOF: q_S = S_q q, S_q is n_s × 2n \[C\].
    pub fn sensor_charge(&self) -> &DMatrix<f64> {
        &self.sensor_charge
    }

    /// Sensor capacitances C_p = ξ33 b_S ℓ_p / h_S \[F\], one per sensor.
    pub fn sensor_capacitance(&self) -> &[f64] {
        &self.sensor_cap
    }

    /// Sensor voltage map V_S = S_v q, S_v = C_p⁻¹ S_q (n_s × 2n) \[V\].
    pub fn sensor_voltage(&self) -> DMatrix<f64> {
        let mut s = self.sensor_charge.clone();
        for (k, c) in self.sensor_cap.iter().enumerate() {
            s.row_mut(k).scale_mut(1.0 / c);
        }
        s
    }

    /// Natural frequencies and mass-normalized mode shapes.
    pub fn modes(&self) -> &Modes {
        &self.modes
    }

    /// Static deflection under free-DOF loads f: solves K q = f.
    pub fn static_deflection(&self, f: &DVector<f64>) -> DVector<f64> {
        // K is SPD for a clamped beam (checked when the modes were computed).
        match self.stiffness().cholesky() {
            Some(ch) => ch.solve(f),
            None => DVector::from_element(f.len(), f64::NAN),
        }
    }

    /// M⁻¹ X via Cholesky of M (SPD, checked in `from_config`).
    fn m_solve(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        match self.mass().cholesky() {
            Some(ch) => ch.solve(x),
            None => DMatrix::from_element(x.nrows(), x.ncols(), f64::NAN),
        }
    }

    /// A = [0 I; −M⁻¹K −M⁻¹D].
    // clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
    #[allow(clippy::toplevel_ref_arg)]
    fn system_matrix(&self) -> DMatrix<f64> {
        let n2 = self.n_dof();
        let minv_k = self.m_solve(&self.stiffness());
        let minv_d = self.m_solve(&self.damping());
        stack![0, DMatrix::identity(n2, n2); -minv_k, -minv_d]
    }

    /// The paper's state-space matrices A, B, G, C, J (+ wind and base columns).
    // clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
    #[allow(clippy::toplevel_ref_arg)]
    pub fn state_space(&self) -> BeamStateSpace {
        let n = self.n_nodes();
        let n2 = 2 * n;
        let a = self.system_matrix();
        // [0; M⁻¹ F]: a load acts on q̈ only.
        let lower = |f: DMatrix<f64>| stack![DMatrix::zeros(n2, f.ncols()); self.m_solve(&f)];
        let b = lower(self.actuator_forces());
        let g = lower(DMatrix::identity(n2, n2));
        let b_wind = lower(DMatrix::from_column_slice(
            n2,
            1,
            self.wind_load().as_slice(),
        ));
        let b_base = lower(DMatrix::from_column_slice(
            n2,
            1,
            self.base_load().as_slice(),
        ));
        let mut c = DMatrix::zeros(n, 2 * n2);
        for i in 0..n {
            c[(i, 2 * i)] = 1.0;
        }
        BeamStateSpace {
            a,
            b,
            g,
            j: c.clone(),
            c,
            b_wind,
            b_base,
        }
    }

    /// Names of the plant inputs, in order: `u[1]`…`u[n_a]`, `p_wind`,
    /// `d[1]`…`d[2n]`, `a_base` (1-based indices).
    pub fn plant_input_names(&self) -> Vec<String> {
        let mut v: Vec<String> = (1..=self.n_actuators())
            .map(|i| format!("u[{i}]"))
            .collect();
        v.push("p_wind".into());
        v.extend((1..=self.n_dof()).map(|i| format!("d[{i}]")));
        v.push("a_base".into());
        v
    }

    /// Names of the plant outputs, in order: `w[1]`…`w[n]`, `psi[1]`…`psi[n]`,
    /// `v_sensor[1]`…`v_sensor[n_s]`, `base_shear`, `base_moment`.
    pub fn plant_output_names(&self) -> Vec<String> {
        let n = self.n_nodes();
        let mut v: Vec<String> = (1..=n).map(|i| format!("w[{i}]")).collect();
        v.extend((1..=n).map(|i| format!("psi[{i}]")));
        v.extend((1..=self.n_sensors()).map(|i| format!("v_sensor[{i}]")));
        v.push("base_shear".into());
        v.push("base_moment".into());
        v
    }

    /// The full plant for the FMU, x = [q; q̇]:
    ///
    /// * inputs `[u (n_a); p_wind (1); d (2n); a_base (1)]` — actuator voltages
    ///   \[V\], wind pressure \[Pa\], generalized nodal forces on q [N, N·m], base
    ///   acceleration [m/s²];
    /// * outputs `[w (n); psi (n); v_sensor (n_s); base_shear; base_moment]` —
    ///   deflections \[m\] (relative to the support), rotations \[rad\], sensor
    ///   voltages \[V\], and the load the beam transmits into its support
    ///   (−reaction: force \[N\] in +w, moment [N·m] in the +ψ sense; see module
    ///   docs). Only the last two rows of D are nonzero.
    pub fn plant_system(&self) -> StateSpace {
        let n = self.n_nodes();
        let n2 = 2 * n;
        let na = self.n_actuators();
        let ns = self.n_sensors();
        let nin = na + 1 + n2 + 1;
        let nout = 2 * n + ns + 2;
        let nx = 2 * n2;

        // Free-DOF load matrix F_in (2n × nin): q̈ = M⁻¹(F_in·in − K q − D q̇).
        let mut f_in = DMatrix::zeros(n2, nin);
        f_in.view_mut((0, 0), (n2, na))
            .copy_from(&self.actuator_forces());
        f_in.column_mut(na).copy_from(&self.wind_load());
        f_in.view_mut((0, na + 1), (n2, n2)).fill_with_identity();
        f_in.column_mut(nin - 1).copy_from(&self.base_load());

        let a = self.system_matrix();
        let mut bm = DMatrix::zeros(nx, nin);
        bm.view_mut((n2, 0), (n2, nin))
            .copy_from(&self.m_solve(&f_in));

        let mut c = DMatrix::zeros(nout, nx);
        for i in 0..n {
            c[(i, 2 * i)] = 1.0;
            c[(n + i, 2 * i + 1)] = 1.0;
        }
        c.view_mut((2 * n, 0), (ns, n2))
            .copy_from(&self.sensor_voltage());

        // Reaction R = M_cf q̈ + (M_cf r_f + M_cc r_c) a + D_cf q̇ + K_cf q − F_c.
        let m_cf = self.cf(&self.m_full);
        let k_cf = self.cf(&self.k_full);
        let d_cf = self.cf(&self.d_full);
        let qdd_x = a.rows(n2, n2).into_owned(); // q̈ = qdd_x x + qdd_u in
        let qdd_u = bm.rows(n2, n2).into_owned();
        let mut r_x = &m_cf * &qdd_x;
        r_x.view_mut((0, 0), (2, n2)).add_assign(&k_cf);
        r_x.view_mut((0, n2), (2, n2)).add_assign(&d_cf);
        let mut r_u = &m_cf * &qdd_u;
        let rig = self.rigid_translation();
        let m_c_r = self.m_full.rows(0, 2) * &rig; // M_cf r_f + M_cc r_c
        for i in 0..2 {
            for k in 0..na {
                r_u[(i, k)] -= self.act_full[(i, k)];
            }
            r_u[(i, na)] -= self.wind_full[i];
            r_u[(i, nin - 1)] += m_c_r[i];
        }
        let mut d = DMatrix::zeros(nout, nin);
        c.view_mut((nout - 2, 0), (2, nx)).copy_from(&(-r_x));
        d.view_mut((nout - 2, 0), (2, nin)).copy_from(&(-r_u));

        StateSpace { a, b: bm, c, d }
    }
}

use std::ops::AddAssign;

/// Solves K φ = ω² M φ through the Cholesky factor M = L Lᵀ:
/// (L⁻¹ K L⁻ᵀ) y = ω² y, φ = L⁻ᵀ y (then Φᵀ M Φ = I).
fn compute_modes(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<Modes, ModelError> {
    let n = m.nrows();
    let l = m
        .clone()
        .cholesky()
        .ok_or(ModelError::NotPositiveDefinite { name: "M" })?
        .l();
    let x = l
        .solve_lower_triangular(k)
        .ok_or(ModelError::NotPositiveDefinite { name: "M" })?;
    let kt = l
        .solve_lower_triangular(&x.transpose())
        .ok_or(ModelError::NotPositiveDefinite { name: "M" })?;
    let kt = 0.5 * (&kt + kt.transpose());
    let eig = SymmetricEigen::new(kt);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    if eig.eigenvalues[order[0]] <= 0.0 {
        return Err(ModelError::NotPositiveDefinite { name: "K" });
    }
    let lt = l.transpose();
    let mut shapes = DMatrix::zeros(n, n);
    let mut omega = Vec::with_capacity(n);
    for (col, &i) in order.iter().enumerate() {
        omega.push(eig.eigenvalues[i].sqrt());
        let y = eig.eigenvectors.column(i).into_owned();
        let mut phi = lt
            .solve_upper_triangular(&y)
            .ok_or(ModelError::NotPositiveDefinite { name: "M" })?;
        // Deterministic sign: tip deflection (or largest entry) positive.
        let tip = phi[n - 2];
        let pivot = if tip.abs() > 1e-12 * phi.amax() {
            tip
        } else {
            phi[phi.iamax()]
        };
        if pivot < 0.0 {
            phi.neg_mut();
        }
        shapes.set_column(col, &phi);
    }
    let frequencies_hz = omega
        .iter()
        .map(|w| w / (2.0 * std::f64::consts::PI))
        .collect();
    Ok(Modes {
        omega,
        frequencies_hz,
        shapes,
    })
}
