//! The weighted generalized plant P of paper Eq. 36-47.
//!
//! Signals (paper Fig. 7/8): exogenous inputs `w = [d_w; n_w]`, control `u`;
//! regulated outputs `z = [u_w; e_w]`, measurements `y`. With the beam
//! `ẋ_F = A x_F + B u + G_d d`, `y = C x_F + n`, `e = J x_F` and the weights
//! `d = W_d d_w`, `n = W_n n_w`, `u_w = W_u u`, `e_w = W_e e`:
//!
//! ```text
//!        | u_w |   | 0             0    W_u       | | d_w |
//!        | e_w | = | W_e J H G W_d 0    W_e J H B | | n_w |      H = (sI − A)⁻¹   (Eq. 36)
//!        |  y  |   | C H G W_d     W_n  C H B     | |  u  |
//! ```
//!
//! State space with the states stacked as Eq. 47, `X = [x_F; x_u; x_e; x_n; x_d]`:
//!
//! ```text
//! A  = [ A      0    0    0    G_d C_d ]   B1 = [ G_d D_d  0   ]   B2 = [ B   ]
//!      [ 0      A_u  0    0    0       ]        [ 0        0   ]        [ B_u ]
//!      [ B_e J  0    A_e  0    0       ]        [ 0        0   ]        [ 0   ]
//!      [ 0      0    0    A_n  0       ]        [ 0        B_n ]        [ 0   ]
//!      [ 0      0    0    0    A_d     ]        [ B_d      0   ]        [ 0   ]
//! C1 = [ 0      C_u  0    0    0 ]   D11 = 0   D12 = [ D_u ]
//!      [ D_e J  0    C_e  0    0 ]                   [ 0   ]
//! C2 = [ C      0    0    C_n  0 ]   D21 = [ 0  D_n ]   D22 = 0
//! ```
//!
//! (The OCR copy of Eq. 47 drops the `B_n` block of B1; it is restored here.)
//!
//! A design model on the first N modes carries the static flexibility of the
//! others as feedthrough, `e = J x_F + R_jb u + R_jg d`, `y = C x_F + R_cb u +
//! R_cg d` ([`Residual`]); through the weights it adds `B_e R_jg C_d` to A,
//! `B_e R_jg D_d` to B1, `B_e R_jb` to B2, `D_e R_jg (C_d, D_d)` to C1 and D11,
//! `D_e R_jb` to D12, `R_cg (C_d, D_d)` to C2 and D21, and makes `D22 = R_cb`
//! (the synthesis handles D22 ≠ 0 by its loop shift).
//! `G_d` is the part of the model's G that the chosen disturbance channels enter
//! through: all 2n nodal forces (`G`), the wind pressure (`G f_p`, f_p the
//! consistent load vector per pascal), or selected DOFs (columns of `G`).

use super::weights::{diagonal_state_space, Weights};
use lti::matrix_io::{from_rows, to_rows, Rows};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// The beam's open-loop LTI model as the design needs it (paper Eq. 15-18, 29-30).
#[derive(Debug, Clone, PartialEq)]
pub struct BeamRealization {
    /// State matrix A (2·ndof square), in the scaled modal coordinates
    /// ξ = [Ω η; η̇] (q = Φη; see `ControlConfig::beam_realization`).
    pub a: DMatrix<f64>,
    /// Actuator input matrix B (per volt).
    pub b: DMatrix<f64>,
    /// Disturbance input matrix G_d for the chosen disturbance channels.
    pub g: DMatrix<f64>,
    /// Measurement matrix C (y = C x).
    pub c: DMatrix<f64>,
    /// Regulated-output matrix J (e = J x).
    pub j: DMatrix<f64>,
    /// The static flexibility of the modes the design model leaves out, as
    /// feedthrough (`None` when every mode is kept, as in the paper's model).
    pub residual: Option<Residual>,
    /// Modes the realization keeps (2 states each).
    pub modes_kept: usize,
    /// Modes of the FE model (its free DOFs).
    pub modes_total: usize,
    /// Names of the disturbance channels (columns of `g`).
    pub disturbance_names: Vec<String>,
    /// Names of the measured outputs (rows of `c`).
    pub measured_names: Vec<String>,
    /// Names of the regulated outputs (rows of `j`).
    pub regulated_names: Vec<String>,
    /// Names of the actuators (columns of `b`).
    pub actuator_names: Vec<String>,
}

/// The quasi-static response of the left-out modes, y = C x + R_cb u + R_cg d and
/// e = J x + R_jb u + R_jg d (each Φ_r Ω_r⁻² Φ_rᵀ between the outputs and the loads).
#[derive(Debug, Clone, PartialEq)]
pub struct Residual {
    /// Actuators → measured deflections.
    pub c_b: DMatrix<f64>,
    /// Disturbances → measured deflections.
    pub c_g: DMatrix<f64>,
    /// Actuators → regulated deflections.
    pub j_b: DMatrix<f64>,
    /// Disturbances → regulated deflections.
    pub j_g: DMatrix<f64>,
}

/// Where each state block of P starts and how long it is (Eq. 47 ordering).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateBlocks {
    /// Beam states x_F.
    pub plant: usize,
    /// W_u states x_u.
    pub wu: usize,
    /// W_e states x_e.
    pub we: usize,
    /// W_n states x_n.
    pub wn: usize,
    /// W_d states x_d.
    pub wd: usize,
}

/// The generalized plant, partitioned (A, B1, B2, C1, C2, D11, D12, D21, D22).
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralizedPlant {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Exogenous input matrix (w = [d_w; n_w]).
    pub b1: DMatrix<f64>,
    /// Control input matrix (u).
    pub b2: DMatrix<f64>,
    /// Regulated output matrix (z = [u_w; e_w]).
    pub c1: DMatrix<f64>,
    /// Measurement output matrix (y).
    pub c2: DMatrix<f64>,
    /// w → z feedthrough.
    pub d11: DMatrix<f64>,
    /// u → z feedthrough.
    pub d12: DMatrix<f64>,
    /// w → y feedthrough.
    pub d21: DMatrix<f64>,
    /// u → y feedthrough.
    pub d22: DMatrix<f64>,
    /// Names of w's entries.
    pub w_names: Vec<String>,
    /// Names of u's entries.
    pub u_names: Vec<String>,
    /// Names of z's entries.
    pub z_names: Vec<String>,
    /// Names of y's entries.
    pub y_names: Vec<String>,
    /// State block sizes (Eq. 47).
    pub blocks: StateBlocks,
}

/// Error reading `plant_generalized.json`.
#[derive(Debug, thiserror::Error)]
pub enum PlantFileError {
    /// Not valid JSON for the format.
    #[error("generalized plant file `{path}`: {message}")]
    Parse {
        /// File.
        path: String,
        /// Parser message.
        message: String,
    },
    /// A matrix is ragged, non-finite or mis-shaped.
    #[error("generalized plant file `{path}`: {source}")]
    Matrix {
        /// File.
        path: String,
        /// The matrix error (names the matrix).
        source: lti::matrix_io::MatrixIoError,
    },
}

fn place(m: &mut DMatrix<f64>, r: usize, c: usize, blk: &DMatrix<f64>) {
    if blk.nrows() > 0 && blk.ncols() > 0 {
        m.view_mut((r, c), (blk.nrows(), blk.ncols()))
            .copy_from(blk);
    }
}

impl GeneralizedPlant {
    /// Assembles P from the beam model and the expanded weights (Eq. 47).
    /// The weights must have been expanded for the model's channel counts.
    pub fn build(model: &BeamRealization, w: &Weights) -> GeneralizedPlant {
        let (wu, we, wn, wd) = (
            diagonal_state_space(&w.u),
            diagonal_state_space(&w.e),
            diagonal_state_space(&w.n),
            diagonal_state_space(&w.d),
        );
        let nf = model.a.nrows();
        let blocks = StateBlocks {
            plant: nf,
            wu: wu.nstates(),
            we: we.nstates(),
            wn: wn.nstates(),
            wd: wd.nstates(),
        };
        let (o_u, o_e) = (nf, nf + blocks.wu);
        let o_n = o_e + blocks.we;
        let o_d = o_n + blocks.wn;
        let n = o_d + blocks.wd;
        let (nu, ne, ny, nd) = (
            model.b.ncols(),
            model.j.nrows(),
            model.c.nrows(),
            model.g.ncols(),
        );
        let nw = nd + ny;
        let nz = nu + ne;

        let mut a = DMatrix::zeros(n, n);
        place(&mut a, 0, 0, &model.a);
        place(&mut a, 0, o_d, &(&model.g * &wd.c));
        place(&mut a, o_u, o_u, &wu.a);
        place(&mut a, o_e, 0, &(&we.b * &model.j));
        place(&mut a, o_e, o_e, &we.a);
        place(&mut a, o_n, o_n, &wn.a);
        place(&mut a, o_d, o_d, &wd.a);

        let mut b1 = DMatrix::zeros(n, nw);
        place(&mut b1, 0, 0, &(&model.g * &wd.d));
        place(&mut b1, o_n, nd, &wn.b);
        place(&mut b1, o_d, 0, &wd.b);

        let mut b2 = DMatrix::zeros(n, nu);
        place(&mut b2, 0, 0, &model.b);
        place(&mut b2, o_u, 0, &wu.b);

        let mut c1 = DMatrix::zeros(nz, n);
        place(&mut c1, 0, o_u, &wu.c);
        place(&mut c1, nu, 0, &(&we.d * &model.j));
        place(&mut c1, nu, o_e, &we.c);

        let mut c2 = DMatrix::zeros(ny, n);
        place(&mut c2, 0, 0, &model.c);
        place(&mut c2, 0, o_n, &wn.c);

        let mut d11 = DMatrix::zeros(nz, nw);
        let mut d12 = DMatrix::zeros(nz, nu);
        place(&mut d12, 0, 0, &wu.d);
        let mut d21 = DMatrix::zeros(ny, nw);
        place(&mut d21, 0, nd, &wn.d);
        let mut d22 = DMatrix::zeros(ny, nu);

        // The left-out modes' feedthrough: e gains R_jb u + R_jg d, y gains
        // R_cb u + R_cg d, with d = C_d x_d + D_d d_w from W_d.
        if let Some(r) = &model.residual {
            let (e_d, e_u) = (&r.j_g, &r.j_b);
            place(&mut a, o_e, o_d, &(&we.b * e_d * &wd.c));
            place(&mut b1, o_e, 0, &(&we.b * e_d * &wd.d));
            place(&mut b2, o_e, 0, &(&we.b * e_u));
            place(&mut c1, nu, o_d, &(&we.d * e_d * &wd.c));
            place(&mut d11, nu, 0, &(&we.d * e_d * &wd.d));
            place(&mut d12, nu, 0, &(&we.d * e_u));
            place(&mut c2, 0, o_d, &(&r.c_g * &wd.c));
            place(&mut d21, 0, 0, &(&r.c_g * &wd.d));
            d22.copy_from(&r.c_b);
        }

        let pre = |p: &str, v: &[String]| v.iter().map(|s| format!("{p}{s}")).collect::<Vec<_>>();
        let mut w_names = pre("d_w:", &model.disturbance_names);
        w_names.extend(pre("n_w:", &model.measured_names));
        let mut z_names = pre("u_w:", &model.actuator_names);
        z_names.extend(pre("e_w:", &model.regulated_names));
        GeneralizedPlant {
            a,
            b1,
            b2,
            c1,
            c2,
            d11,
            d12,
            d21,
            d22,
            w_names,
            u_names: model.actuator_names.clone(),
            z_names,
            y_names: model.measured_names.clone(),
            blocks,
        }
    }

    /// Number of states.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }
    /// Number of exogenous inputs w.
    pub fn nw(&self) -> usize {
        self.b1.ncols()
    }
    /// Number of control inputs u (`ncon`).
    pub fn nu(&self) -> usize {
        self.b2.ncols()
    }
    /// Number of regulated outputs z.
    pub fn nz(&self) -> usize {
        self.c1.nrows()
    }
    /// Number of measurements y (`nmeas`).
    pub fn ny(&self) -> usize {
        self.c2.nrows()
    }

    /// The packed system `[A | B1 B2; C1 | D11 D12; C2 | D21 D22]` (inputs `[w; u]`,
    /// outputs `[z; y]`; the last `nu` inputs / `ny` outputs are control / measurement,
    /// python-control's partition convention).
    pub fn packed(&self) -> StateSpace {
        let (n, nw, nu, nz, ny) = (self.nstates(), self.nw(), self.nu(), self.nz(), self.ny());
        let mut b = DMatrix::zeros(n, nw + nu);
        place(&mut b, 0, 0, &self.b1);
        place(&mut b, 0, nw, &self.b2);
        let mut c = DMatrix::zeros(nz + ny, n);
        place(&mut c, 0, 0, &self.c1);
        place(&mut c, nz, 0, &self.c2);
        let mut d = DMatrix::zeros(nz + ny, nw + nu);
        place(&mut d, 0, 0, &self.d11);
        place(&mut d, 0, nw, &self.d12);
        place(&mut d, nz, 0, &self.d21);
        place(&mut d, nz, nw, &self.d22);
        StateSpace {
            a: self.a.clone(),
            b,
            c,
            d,
        }
    }

    /// Splits a packed system back into the partition (names left generic).
    pub fn from_packed(p: &StateSpace, nmeas: usize, ncon: usize) -> GeneralizedPlant {
        let (n, m, q) = (p.nstates(), p.ninputs(), p.noutputs());
        let (nw, nz) = (m - ncon, q - nmeas);
        GeneralizedPlant {
            a: p.a.clone(),
            b1: p.b.columns(0, nw).into_owned(),
            b2: p.b.columns(nw, ncon).into_owned(),
            c1: p.c.rows(0, nz).into_owned(),
            c2: p.c.rows(nz, nmeas).into_owned(),
            d11: p.d.view((0, 0), (nz, nw)).into_owned(),
            d12: p.d.view((0, nw), (nz, ncon)).into_owned(),
            d21: p.d.view((nz, 0), (nmeas, nw)).into_owned(),
            d22: p.d.view((nz, nw), (nmeas, ncon)).into_owned(),
            w_names: (0..nw).map(|i| format!("w{i}")).collect(),
            u_names: (0..ncon).map(|i| format!("u{i}")).collect(),
            z_names: (0..nz).map(|i| format!("z{i}")).collect(),
            y_names: (0..nmeas).map(|i| format!("y{i}")).collect(),
            blocks: StateBlocks {
                plant: n,
                wu: 0,
                we: 0,
                wn: 0,
                wd: 0,
            },
        }
    }

    /// The JSON document `plant_generalized.json`.
    pub fn to_file(&self) -> PlantFile {
        PlantFile {
            description: "smartbeam weighted generalized plant (paper Eq. 36-47): \
                          dx/dt = A x + B1 w + B2 u, z = C1 x + D11 w + D12 u, y = C2 x + D21 w + D22 u; \
                          matrices row-major"
                .to_string(),
            nstates: self.nstates(),
            nw: self.nw(),
            nu: self.nu(),
            nz: self.nz(),
            ny: self.ny(),
            state_blocks: self.blocks,
            w_names: self.w_names.clone(),
            u_names: self.u_names.clone(),
            z_names: self.z_names.clone(),
            y_names: self.y_names.clone(),
            a: to_rows(&self.a),
            b1: to_rows(&self.b1),
            b2: to_rows(&self.b2),
            c1: to_rows(&self.c1),
            c2: to_rows(&self.c2),
            d11: to_rows(&self.d11),
            d12: to_rows(&self.d12),
            d21: to_rows(&self.d21),
            d22: to_rows(&self.d22),
        }
    }

    /// Parses `plant_generalized.json` text; `path` names it in errors.
    pub fn from_json(text: &str, path: &str) -> Result<GeneralizedPlant, PlantFileError> {
        let f: PlantFile = serde_json::from_str(text).map_err(|e| PlantFileError::Parse {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        let merr = |source| PlantFileError::Matrix {
            path: path.to_string(),
            source,
        };
        let (n, nw, nu, nz, ny) = (f.nstates, f.nw, f.nu, f.nz, f.ny);
        let get =
            |name: &str, rows: &Rows, r: usize, c: usize| -> Result<DMatrix<f64>, PlantFileError> {
                let m = from_rows(name, rows, c).map_err(merr)?;
                lti::matrix_io::expect_shape(name, &m, r, c).map_err(merr)?;
                Ok(m)
            };
        Ok(GeneralizedPlant {
            a: get("A", &f.a, n, n)?,
            b1: get("B1", &f.b1, n, nw)?,
            b2: get("B2", &f.b2, n, nu)?,
            c1: get("C1", &f.c1, nz, n)?,
            c2: get("C2", &f.c2, ny, n)?,
            d11: get("D11", &f.d11, nz, nw)?,
            d12: get("D12", &f.d12, nz, nu)?,
            d21: get("D21", &f.d21, ny, nw)?,
            d22: get("D22", &f.d22, ny, nu)?,
            w_names: f.w_names,
            u_names: f.u_names,
            z_names: f.z_names,
            y_names: f.y_names,
            blocks: f.state_blocks,
        })
    }

    /// The full transfer matrix `P(s)` (outputs `[z; y]`, inputs `[w; u]`);
    /// `None` when `s` is a pole.
    pub fn eval(&self, s: Complex64) -> Option<DMatrix<Complex64>> {
        self.packed().eval(s)
    }
}

/// The serialized form of a [`GeneralizedPlant`] (`plant_generalized.json`);
/// unknown keys are errors (a misspelt matrix name must not be ignored).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantFile {
    /// What the file is.
    #[serde(default)]
    pub description: String,
    /// Number of states.
    pub nstates: usize,
    /// Exogenous inputs.
    pub nw: usize,
    /// Control inputs.
    pub nu: usize,
    /// Regulated outputs.
    pub nz: usize,
    /// Measurements.
    pub ny: usize,
    /// State block sizes in Eq. 47 order.
    pub state_blocks: StateBlocks,
    /// Names of w.
    pub w_names: Vec<String>,
    /// Names of u.
    pub u_names: Vec<String>,
    /// Names of z.
    pub z_names: Vec<String>,
    /// Names of y.
    pub y_names: Vec<String>,
    /// A.
    #[serde(rename = "A")]
    pub a: Rows,
    /// B1.
    #[serde(rename = "B1")]
    pub b1: Rows,
    /// B2.
    #[serde(rename = "B2")]
    pub b2: Rows,
    /// C1.
    #[serde(rename = "C1")]
    pub c1: Rows,
    /// C2.
    #[serde(rename = "C2")]
    pub c2: Rows,
    /// D11.
    #[serde(rename = "D11")]
    pub d11: Rows,
    /// D12.
    #[serde(rename = "D12")]
    pub d12: Rows,
    /// D21.
    #[serde(rename = "D21")]
    pub d21: Rows,
    /// D22.
    #[serde(rename = "D22")]
    pub d22: Rows,
}
