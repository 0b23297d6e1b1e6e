//! H-infinity weights W_u, W_e, W_n, W_d (paper Eq. 33-38, Fig. 15).
//!
//! Every weight is diagonal; each diagonal entry is a stable, proper, real
//! rational transfer function given in one of three forms:
//!
//! * a constant: `0.002`;
//! * zeros/poles/gain (python-control `zpk` convention, real roots only):
//!   `{ gain = k, zeros = [z1, ..], poles = [p1, ..], unit = "rad/s" | "hz" }`
//!   meaning `W(s) = k · Π(s − z_i) / Π(s − p_j)`. With `unit = "hz"` every root r
//!   is read as `2π·r` rad/s. Proper means `#zeros ≤ #poles`; stable means every
//!   pole `< 0`; the gain must be positive;
//! * a low-order shaping filter (like python-control's `makeweight`):
//!   `{ dc_gain = g0, hf_gain = h, crossover_hz = fc, order = n, crossover_gain = gc }`
//!   meaning
//!   ```text
//!   W(s) = ( (h^(1/n) s + ω0 g0^(1/n)) / (s + ω0) )^n,
//!   ω0 = ωc · sqrt((gc^(2/n) − h^(2/n)) / (g0^(2/n) − gc^(2/n))),   ωc = 2π fc
//!   ```
//!   so that `|W(0)| = g0`, `|W(j∞)| = h` and `|W(jωc)| = gc`. `gc` defaults to the
//!   geometric mean `sqrt(g0·h)` (the "corner" of the shaping: then
//!   `ω0 = ωc (h/g0)^(1/(2n))`); it must lie strictly between `g0` and `h`.
//!
//! A weight in the config is either one entry (used for every channel) or a list
//! with exactly one entry per channel.
//!
//! Realization: a cascade of first-order sections, `(s − z)/(s − p) = 1 + (p − z)/(s − p)`
//! for each zero paired with a pole and `1/(s − p)` for each extra pole, with the
//! input/output scalings split as `sqrt` so no state is badly scaled.

use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Unit of the zeros and poles of a [`WeightEntry::Zpk`] entry.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RootUnit {
    /// Roots in rad/s (the default).
    #[default]
    #[serde(rename = "rad/s")]
    RadPerSec,
    /// Roots in Hz (each root r means 2πr rad/s).
    #[serde(rename = "hz")]
    Hz,
}

/// A zeros/poles/gain weight entry (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zpk {
    /// High-frequency-style gain k of `k Π(s − z)/Π(s − p)`; must be > 0.
    pub gain: f64,
    /// Real zeros (any sign; min-phase is customary for weights).
    #[serde(default)]
    pub zeros: Vec<f64>,
    /// Real poles, all strictly negative.
    #[serde(default)]
    pub poles: Vec<f64>,
    /// Unit of `zeros` and `poles`.
    #[serde(default)]
    pub unit: RootUnit,
}

/// A shaping-filter weight entry (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shape {
    /// Gain at DC, > 0.
    pub dc_gain: f64,
    /// Gain at infinite frequency, > 0 (proper weight).
    pub hf_gain: f64,
    /// Frequency (Hz) where |W| equals `crossover_gain`.
    pub crossover_hz: f64,
    /// Filter order n (1..=4).
    #[serde(default = "one")]
    pub order: u32,
    /// |W| at the crossover; default `sqrt(dc_gain · hf_gain)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crossover_gain: Option<f64>,
}

fn one() -> u32 {
    1
}

/// One diagonal entry of a weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum WeightEntry {
    /// A constant gain.
    Constant(f64),
    /// A shaping filter by DC gain, crossover and high-frequency gain.
    Shape(Shape),
    /// Zeros, poles and gain.
    Zpk(Zpk),
}

/// A diagonal weight: one entry for every channel, or one per channel.
///
/// A list is always the per-channel form: it is tried first, because serde would
/// otherwise read `[1, 2, 3, 4]` positionally as a shaping filter
/// `{dc_gain = 1, hf_gain = 2, crossover_hz = 3, order = 4}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum WeightSpec {
    /// One entry per channel, in channel order.
    PerChannel(Vec<WeightEntry>),
    /// The same entry on every diagonal position.
    All(WeightEntry),
}

/// A weight entry or spec that cannot be used, naming the config key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    /// A number is NaN or infinite.
    #[error("weight `{key}`: `{field}` is not finite ({value})")]
    NotFinite {
        /// Config key, e.g. `control.weights.e[2]`.
        key: String,
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A gain is zero or negative.
    #[error("weight `{key}`: `{field}` must be positive, found {value}")]
    NonPositiveGain {
        /// Config key.
        key: String,
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A pole is not strictly in the left half plane.
    #[error("weight `{key}`: pole {value} is not stable (weights must have poles < 0)")]
    UnstablePole {
        /// Config key.
        key: String,
        /// The pole (in the unit given).
        value: f64,
    },
    /// More zeros than poles.
    #[error("weight `{key}`: improper ({zeros} zeros > {poles} poles)")]
    Improper {
        /// Config key.
        key: String,
        /// Number of zeros.
        zeros: usize,
        /// Number of poles.
        poles: usize,
    },
    /// The crossover gain is not strictly between the DC and HF gains, or the
    /// DC and HF gains are equal while a crossover gain is given.
    #[error("weight `{key}`: crossover_gain {crossover} must lie strictly between dc_gain {dc} and hf_gain {hf}")]
    BadCrossover {
        /// Config key.
        key: String,
        /// DC gain.
        dc: f64,
        /// HF gain.
        hf: f64,
        /// Crossover gain.
        crossover: f64,
    },
    /// Filter order outside 1..=4.
    #[error("weight `{key}`: order {order} not supported (1 to 4)")]
    BadOrder {
        /// Config key.
        key: String,
        /// The order.
        order: u32,
    },
    /// A per-channel list has the wrong length.
    #[error("weight `{key}`: {found} entries given, the plant has {expected} channels")]
    ChannelCount {
        /// Config key.
        key: String,
        /// Channels of the plant.
        expected: usize,
        /// Entries found.
        found: usize,
    },
}

/// A validated scalar weight in zeros/poles/gain form, roots in rad/s.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarWeight {
    /// Gain k of `k Π(s − z)/Π(s − p)`.
    pub gain: f64,
    /// Real zeros, rad/s.
    pub zeros: Vec<f64>,
    /// Real poles, rad/s, all < 0.
    pub poles: Vec<f64>,
}

fn finite(key: &str, field: &'static str, v: f64) -> Result<f64, WeightError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(WeightError::NotFinite {
            key: key.to_string(),
            field,
            value: v,
        })
    }
}

fn positive(key: &str, field: &'static str, v: f64) -> Result<f64, WeightError> {
    finite(key, field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(WeightError::NonPositiveGain {
            key: key.to_string(),
            field,
            value: v,
        })
    }
}

impl WeightEntry {
    /// Validates the entry and converts it to zeros/poles/gain in rad/s.
    /// `key` names the entry in errors (e.g. `control.weights.u`).
    pub fn to_scalar(&self, key: &str) -> Result<ScalarWeight, WeightError> {
        match self {
            WeightEntry::Constant(g) => Ok(ScalarWeight {
                gain: positive(key, "gain", *g)?,
                zeros: vec![],
                poles: vec![],
            }),
            WeightEntry::Zpk(z) => {
                let gain = positive(key, "gain", z.gain)?;
                let scale = match z.unit {
                    RootUnit::RadPerSec => 1.0,
                    RootUnit::Hz => 2.0 * PI,
                };
                for &p in &z.poles {
                    finite(key, "poles", p)?;
                    if p >= 0.0 {
                        return Err(WeightError::UnstablePole {
                            key: key.to_string(),
                            value: p,
                        });
                    }
                }
                for &q in &z.zeros {
                    finite(key, "zeros", q)?;
                }
                if z.zeros.len() > z.poles.len() {
                    return Err(WeightError::Improper {
                        key: key.to_string(),
                        zeros: z.zeros.len(),
                        poles: z.poles.len(),
                    });
                }
                Ok(ScalarWeight {
                    gain,
                    zeros: z.zeros.iter().map(|v| v * scale).collect(),
                    poles: z.poles.iter().map(|v| v * scale).collect(),
                })
            }
            WeightEntry::Shape(s) => {
                let g0 = positive(key, "dc_gain", s.dc_gain)?;
                let h = positive(key, "hf_gain", s.hf_gain)?;
                let fc = positive(key, "crossover_hz", s.crossover_hz)?;
                if !(1..=4).contains(&s.order) {
                    return Err(WeightError::BadOrder {
                        key: key.to_string(),
                        order: s.order,
                    });
                }
                let n = f64::from(s.order);
                let gc = match s.crossover_gain {
                    Some(g) => positive(key, "crossover_gain", g)?,
                    None => (g0 * h).sqrt(),
                };
                let (lo, hi) = if g0 < h { (g0, h) } else { (h, g0) };
                if g0 == h {
                    if s.crossover_gain.is_some() && gc != g0 {
                        return Err(WeightError::BadCrossover {
                            key: key.to_string(),
                            dc: g0,
                            hf: h,
                            crossover: gc,
                        });
                    }
                    return Ok(ScalarWeight {
                        gain: g0,
                        zeros: vec![],
                        poles: vec![],
                    });
                }
                if !(gc > lo && gc < hi) {
                    return Err(WeightError::BadCrossover {
                        key: key.to_string(),
                        dc: g0,
                        hf: h,
                        crossover: gc,
                    });
                }
                let wc = 2.0 * PI * fc;
                let (a, b, r) = (h.powf(2.0 / n), g0.powf(2.0 / n), gc.powf(2.0 / n));
                let w0 = wc * ((r - a) / (b - r)).sqrt();
                let zero = -w0 * (g0 / h).powf(1.0 / n);
                let k = s.order as usize;
                Ok(ScalarWeight {
                    gain: h,
                    zeros: vec![zero; k],
                    poles: vec![-w0; k],
                })
            }
        }
    }
}

impl WeightSpec {
    /// Validates the spec for `channels` channels and returns one scalar weight per channel.
    pub fn expand(&self, key: &str, channels: usize) -> Result<Vec<ScalarWeight>, WeightError> {
        match self {
            WeightSpec::All(e) => {
                let w = e.to_scalar(key)?;
                Ok(vec![w; channels])
            }
            WeightSpec::PerChannel(list) => {
                if list.len() != channels {
                    return Err(WeightError::ChannelCount {
                        key: key.to_string(),
                        expected: channels,
                        found: list.len(),
                    });
                }
                list.iter()
                    .enumerate()
                    .map(|(i, e)| e.to_scalar(&format!("{key}[{i}]")))
                    .collect()
            }
        }
    }
}

impl ScalarWeight {
    /// W(s) evaluated directly from the zeros, poles and gain.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let num: Complex64 = self.zeros.iter().map(|&z| s - z).product();
        let den: Complex64 = self.poles.iter().map(|&p| s - p).product();
        self.gain * num / den
    }

    /// |W(j 2π f)|.
    pub fn magnitude_hz(&self, f: f64) -> f64 {
        self.eval(Complex64::new(0.0, 2.0 * PI * f)).norm()
    }

    /// Number of states of the realization (the number of poles).
    pub fn order(&self) -> usize {
        self.poles.len()
    }

    /// A minimal state-space realization (cascade of first-order sections).
    pub fn state_space(&self) -> StateSpace {
        // Build the cascade section by section: sys = sec_k ∘ ... ∘ sec_1.
        let mut sys = ss_gain(self.gain);
        for (i, &p) in self.poles.iter().enumerate() {
            let sec = match self.zeros.get(i) {
                // (s - z)/(s - p) = 1 + (p - z)/(s - p)
                Some(&z) => {
                    let c = p - z;
                    let sb = c.abs().sqrt();
                    ss_scalar(p, sb, c.signum() * sb, 1.0)
                }
                // 1/(s - p): split |p| so the state is O(input)
                None => {
                    let sb = p.abs().sqrt();
                    ss_scalar(p, sb, 1.0 / sb, 0.0)
                }
            };
            sys = sys
                .series(&sec)
                .expect("first-order SISO sections always connect");
        }
        sys
    }
}

fn ss_gain(k: f64) -> StateSpace {
    StateSpace {
        a: DMatrix::zeros(0, 0),
        b: DMatrix::zeros(0, 1),
        c: DMatrix::zeros(1, 0),
        d: DMatrix::from_element(1, 1, k),
    }
}

fn ss_scalar(a: f64, b: f64, c: f64, d: f64) -> StateSpace {
    StateSpace {
        a: DMatrix::from_element(1, 1, a),
        b: DMatrix::from_element(1, 1, b),
        c: DMatrix::from_element(1, 1, c),
        d: DMatrix::from_element(1, 1, d),
    }
}

/// The block-diagonal state-space realization of `diag(w_1, ..., w_k)`.
pub fn diagonal_state_space(ws: &[ScalarWeight]) -> StateSpace {
    let none = StateSpace {
        a: DMatrix::zeros(0, 0),
        b: DMatrix::zeros(0, 0),
        c: DMatrix::zeros(0, 0),
        d: DMatrix::zeros(0, 0),
    };
    ws.iter()
        .map(ScalarWeight::state_space)
        .fold(none, |diag, w| diag.append(&w))
}

/// The `[control.weights]` section: the four diagonal weights of paper Fig. 7.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WeightsConfig {
    /// W_u on the actuator voltages u (1/V).
    pub u: WeightSpec,
    /// W_e on the regulated deflections e = J x (1/m).
    pub e: WeightSpec,
    /// W_n: sensor noise n = W_n n_w (m).
    pub n: WeightSpec,
    /// W_d: disturbance d = W_d d_w (N, N·m or Pa, by disturbance channel).
    pub d: WeightSpec,
}

impl Default for WeightsConfig {
    fn default() -> Self {
        // Reconstructions (the paper's weights are not given); the reasoning is in
        // `DEFAULT_TOML` in `design/mod.rs`, which must stay in step with these.
        WeightsConfig {
            u: WeightSpec::All(WeightEntry::Shape(Shape {
                dc_gain: 1.0 / 500.0,
                hf_gain: 0.2,
                crossover_hz: 300.0,
                order: 1,
                crossover_gain: None,
            })),
            e: WeightSpec::All(WeightEntry::Shape(Shape {
                dc_gain: 2.0e4,
                hf_gain: 20.0,
                crossover_hz: 20.0,
                order: 1,
                crossover_gain: None,
            })),
            n: WeightSpec::All(WeightEntry::Shape(Shape {
                dc_gain: 1.0e-6,
                hf_gain: 1.0e-4,
                crossover_hz: 100.0,
                order: 1,
                crossover_gain: None,
            })),
            d: WeightSpec::All(WeightEntry::Shape(Shape {
                dc_gain: 0.25,
                hf_gain: 2.5e-3,
                crossover_hz: 1.0,
                order: 1,
                crossover_gain: None,
            })),
        }
    }
}

/// The four weights expanded to their channel counts.
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// W_u, one per actuator.
    pub u: Vec<ScalarWeight>,
    /// W_e, one per regulated output.
    pub e: Vec<ScalarWeight>,
    /// W_n, one per measured output.
    pub n: Vec<ScalarWeight>,
    /// W_d, one per disturbance channel.
    pub d: Vec<ScalarWeight>,
}

impl WeightsConfig {
    /// Validates every entry on its own (the channel counts are checked by
    /// [`WeightsConfig::expand`], which needs the beam).
    pub fn check_shapes(&self) -> Result<(), WeightError> {
        for (key, spec) in [
            ("control.weights.u", &self.u),
            ("control.weights.e", &self.e),
            ("control.weights.n", &self.n),
            ("control.weights.d", &self.d),
        ] {
            match spec {
                WeightSpec::All(e) => {
                    e.to_scalar(key)?;
                }
                WeightSpec::PerChannel(list) => {
                    for (i, e) in list.iter().enumerate() {
                        e.to_scalar(&format!("{key}[{i}]"))?;
                    }
                }
            }
        }
        Ok(())
    }

    /// Validates and expands the weights for the given channel counts
    /// (actuators, regulated outputs, measurements, disturbances).
    pub fn expand(
        &self,
        nu: usize,
        ne: usize,
        ny: usize,
        nd: usize,
    ) -> Result<Weights, WeightError> {
        Ok(Weights {
            u: self.u.expand("control.weights.u", nu)?,
            e: self.e.expand("control.weights.e", ne)?,
            n: self.n.expand("control.weights.n", ny)?,
            d: self.d.expand("control.weights.d", nd)?,
        })
    }
}

/// Bode magnitudes of the weights on a frequency grid (paper Fig. 15).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeightsBode {
    /// Frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// One column per diagonal entry, named like `W_u[0]`.
    pub names: Vec<String>,
    /// `mag[k][i]` = |entry k at freq_hz\[i\]|.
    pub mag: Vec<Vec<f64>>,
}

impl Weights {
    /// Bode magnitudes of every diagonal entry on `freq_hz`.
    pub fn bode(&self, freq_hz: &[f64]) -> WeightsBode {
        let mut names = vec![];
        let mut mag = vec![];
        for (label, ws) in [
            ("W_u", &self.u),
            ("W_e", &self.e),
            ("W_n", &self.n),
            ("W_d", &self.d),
        ] {
            for (i, w) in ws.iter().enumerate() {
                names.push(format!("{label}[{i}]"));
                mag.push(freq_hz.iter().map(|&f| w.magnitude_hz(f)).collect());
            }
        }
        WeightsBode {
            freq_hz: freq_hz.to_vec(),
            names,
            mag,
        }
    }
}

impl WeightsBode {
    /// CSV text: a header `freq_hz,W_u[0],...` then one row per frequency.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("freq_hz");
        for n in &self.names {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for (i, f) in self.freq_hz.iter().enumerate() {
            s.push_str(&format!("{f:.6e}"));
            for m in &self.mag {
                s.push_str(&format!(",{:.9e}", m[i]));
            }
            s.push('\n');
        }
        s
    }
}
