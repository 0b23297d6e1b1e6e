//! The demo's report page: the [`Report`] built from the demo's summary and its
//! configuration. Numbers are shown in the units an engineer reads (mm, GPa, pm/V,
//! percent) with a sensible number of digits; lengths of the beam in m, thicknesses
//! in mm. The library computed every number; this module only lays them out.

use super::DemoSummary;
use crate::report::{mm, reduction_pct, sig, Block, Figure, Report, Section, Table};
use fmu_plant::config::DampingModel;
use smartbeam::analysis::LoopAnalysis;
use smartbeam::config::Config;
use std::path::Path;

fn kv(id: &str, rows: Vec<(&str, String)>) -> Block {
    Block::KeyValue {
        id: id.into(),
        rows: rows.into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
    }
}

fn strings(cells: &[&str]) -> Vec<String> {
    cells.iter().map(|c| c.to_string()).collect()
}

/// A config value (a weight) as `key value, …`, nulls left out.
fn inline(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Object(m) => m
            .iter()
            .filter(|(_, x)| !x.is_null())
            .map(|(k, x)| format!("{k} {}", inline(x)))
            .collect::<Vec<_>>()
            .join(", "),
        serde_json::Value::Array(a) => {
            format!("[{}]", a.iter().map(inline).collect::<Vec<_>>().join("; "))
        }
        serde_json::Value::String(text) => text.clone(),
        other => other.to_string(),
    }
}

/// Stations as configured and the nodes they are on this mesh, e.g.
/// `{"fractions":[0.25,0.5]} → w[2], w[4]`.
fn stations(key: &str, st: &smartbeam::design::Stations, beam: &fmu_plant::BeamConfig) -> String {
    let given = inline(&serde_json::to_value(st).unwrap_or_default());
    match st.nodes(key, beam.length, beam.elements) {
        Ok(nodes) => format!(
            "{given} → {}",
            nodes
                .iter()
                .map(|n| format!("w[{n}]"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Err(e) => format!("{given} ({e})"),
    }
}

/// The report of one demo run; `config_name` is the configuration file's name (no
/// directory) or `None` for the defaults, `figures` those written, in order.
pub fn report(
    s: &DemoSummary,
    cfg: &Config,
    config_name: Option<&str>,
    figures: Vec<Figure>,
    out: &Path,
) -> Report {
    let mut sections = vec![glance(s), inputs(s, cfg), deflections(s), reactions(s)];
    sections.push(modes(&s.loop_analysis));
    sections.push(amplification(&s.loop_analysis));
    if let Some(r) = &s.robust {
        sections.push(Section {
            title: "Robust (D-K) controller against the H∞ one".into(),
            blocks: vec![kv_rows("robust", super::robust::report_rows(r))],
        });
    }
    Report {
        title: "Wind-excited smart cantilever: response without and with H∞ vibration control"
            .into(),
        provenance: vec![
            ("tool".into(), format!("smartbeam {}", s.tool_version)),
            ("date (UTC)".into(), s.date.clone()),
            (
                "configuration".into(),
                config_name.map_or("the defaults (no file)".into(), |n| n.to_string()),
            ),
            ("configuration hash".into(), s.config_hash.clone()),
            ("beam hash (controller.json)".into(), s.beam_hash.clone()),
        ],
        sections,
        figures,
        files: files(out),
        appendix: appendix(s),
    }
}

fn kv_rows(id: &str, rows: Vec<(String, String)>) -> Block {
    Block::KeyValue {
        id: id.into(),
        rows,
    }
}

/// A value without and with control, as the summary shows it: `open / closed`.
fn without_with(open: String, closed: String) -> String {
    format!("{open} / {closed}")
}

fn glance(s: &DemoSummary) -> Section {
    let mut rows: Vec<(String, String)> = Vec::new();
    let mut push = |k: String, v: String| rows.push((k, v));
    if let Some(t) = s.nodes.last() {
        push(
            format!("tip {} peak without / with control [mm]", t.name),
            without_with(mm(t.peak_open), mm(t.peak_closed)),
        );
        push(
            format!("tip {} peak reduction [%]", t.name),
            format!("{:.2}", t.peak_reduction_pct()),
        );
        push(
            format!("tip {} RMS reduction [%]", t.name),
            format!("{:.2}", t.rms_reduction_pct()),
        );
    }
    push(
        "base moment peak without / with control [N·m]".into(),
        without_with(
            sig(s.open_run.base_moment_peak, 4),
            sig(s.closed_run.base_moment_peak, 4),
        ),
    );
    push(
        "base shear peak without / with control [N]".into(),
        without_with(
            sig(s.open_run.base_shear_peak, 4),
            sig(s.closed_run.base_shear_peak, 4),
        ),
    );
    push(
        "peak actuator voltage [V]".into(),
        format!("{:.2}", s.peak_voltage),
    );
    push("voltage limit [V]".into(), format!("{}", s.u_max));
    push(
        "saturation time [s]".into(),
        format!("{:.4}", s.saturation_time),
    );
    push(
        "saturation count (controller FMU)".into(),
        format!("{}", s.saturation_count),
    );
    push(
        "control amplifies the tip response".into(),
        amplification_sentence(&s.loop_analysis),
    );
    if let Some(m) = s.loop_analysis.modes.first() {
        push(
            format!("mode {}, without → with control", m.mode),
            mode_change(m),
        );
    }
    push("gamma (H-infinity bound)".into(), format!("{:.6}", s.gamma));
    push(
        "verified closed-loop norm".into(),
        format!("{:.6}", s.verified_norm),
    );
    push(
        "design model".into(),
        match &s.full_plant {
            None => format!("every mode of the FE model ({})", s.design_modes[1]),
            Some(_) => format!(
                "the first {} of {} modes, with the static flexibility of the rest",
                s.design_modes[0], s.design_modes[1]
            ),
        },
    );
    if let Some(f) = &s.full_plant {
        push(
            "closed-loop norm on the full model".into(),
            format!(
                "{:.6} (peak at {:.3} Hz; largest pole real part {:.4e})",
                f.closed_loop_norm, f.peak_frequency_hz, f.max_real_pole
            ),
        );
        push(
            "spillover margin of the left-out modes".into(),
            format!(
                "{:.4e} at {:.3} Hz (above 1: they cannot destabilize the loop)",
                f.spillover_margin, f.spillover_frequency_hz
            ),
        );
    }
    push("controller order".into(), s.controller_order.to_string());
    push(
        "generalized plant states".into(),
        s.plant_states.to_string(),
    );
    Section {
        title: "Results at a glance".into(),
        blocks: vec![kv_rows("summary", rows)],
    }
}

fn pole(p: &smartbeam::analysis::Pole) -> String {
    format!(
        "{} Hz, ζ = {} %",
        sig(p.frequency_hz, 4),
        sig(100.0 * p.damping_ratio, 3)
    )
}

fn mode_change(m: &smartbeam::analysis::ModeChange) -> String {
    format!(
        "{} → {}",
        pole(&m.open),
        m.closed.as_ref().map_or("no oscillatory pole".into(), pole)
    )
}

fn band_text(b: &smartbeam::analysis::AmplificationBand) -> String {
    format!(
        "{}{}–{}{} Hz (up to ×{} at {} Hz)",
        if b.open_below { "below " } else { "" },
        sig(b.low_hz, 3),
        sig(b.high_hz, 3),
        if b.open_above { " and above" } else { "" },
        sig(b.peak_ratio, 3),
        sig(b.peak_hz, 3)
    )
}

fn amplification_sentence(a: &LoopAnalysis) -> String {
    if a.amplification.is_empty() {
        "nowhere in the control band".into()
    } else {
        a.amplification
            .iter()
            .map(band_text)
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// A table block with the column names `head` and one vector of cells per row.
fn table(id: &str, head: &[&str], rows: Vec<Vec<String>>) -> Block {
    Block::Table(Table {
        id: id.into(),
        head: strings(head),
        rows,
    })
}

/// One row per item, numbered from 1: the number `k`, then `cells(k, item)`.
fn numbered<T>(items: &[T], cells: impl Fn(usize, &T) -> Vec<String>) -> Vec<Vec<String>> {
    items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            let mut row = vec![(i + 1).to_string()];
            row.extend(cells(i + 1, item));
            row
        })
        .collect()
}

fn inputs(s: &DemoSummary, cfg: &Config) -> Section {
    let mut blocks = beam_inputs(s, &cfg.beam);
    blocks.extend(patch_inputs(&cfg.beam));
    blocks.extend(damping_inputs(&cfg.beam.damping));
    blocks.extend(wind_inputs(s, &cfg.wind));
    blocks.extend(control_inputs(cfg));
    blocks.extend(simulation_inputs(s));
    Section {
        title: "Inputs".into(),
        blocks,
    }
}

/// The beam's geometry, mesh and materials.
fn beam_inputs(s: &DemoSummary, b: &fmu_plant::BeamConfig) -> Vec<Block> {
    let p = &b.piezo;
    vec![
        Block::Heading("Beam geometry and mesh".into()),
        kv(
            "inputs-geometry",
            vec![
                ("length L [m]", sig(b.length, 4)),
                ("width b [m]", sig(b.width, 4)),
                ("thickness h [mm]", sig(b.thickness * 1e3, 4)),
                (
                    "finite elements (Euler–Bernoulli, Hermite cubic)",
                    b.elements.to_string(),
                ),
                ("element length [m]", sig(b.element_length(), 4)),
                (
                    "free nodes at x [m]",
                    s.node_x
                        .iter()
                        .map(|x| sig(*x, 3))
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
            ],
        ),
        Block::Heading("Materials".into()),
        kv(
            "inputs-materials",
            vec![
                (
                    "host Young's modulus E [GPa]",
                    sig(b.host.youngs_modulus / 1e9, 4),
                ),
                ("host density ρ [kg/m³]", sig(b.host.density, 4)),
                (
                    "piezo Young's modulus E_p [GPa]",
                    sig(p.youngs_modulus / 1e9, 4),
                ),
                ("piezo density ρ_p [kg/m³]", sig(p.density, 4)),
                ("piezo strain constant d31 [pm/V]", sig(p.d31 * 1e12, 4)),
                (
                    "piezo permittivity ξ33 [nF/m]",
                    sig(p.permittivity * 1e9, 4),
                ),
                (
                    "sensor layer b_S × h_S [mm] (top)",
                    format!(
                        "{} × {}",
                        sig(p.sensor_width * 1e3, 4),
                        sig(p.sensor_thickness * 1e3, 4)
                    ),
                ),
                (
                    "actuator layer b_A × h_A [mm] (bottom)",
                    format!(
                        "{} × {}",
                        sig(p.actuator_width * 1e3, 4),
                        sig(p.actuator_thickness * 1e3, 4)
                    ),
                ),
            ],
        ),
    ]
}

/// The piezo patches and the FMU channels of each.
fn patch_inputs(b: &fmu_plant::BeamConfig) -> Vec<Block> {
    let patches = if b.patches.is_empty() {
        Block::Text("none: a bare beam".into())
    } else {
        table(
            "inputs-patches",
            &["patch", "from x [m]", "to x [m]", "actuator", "sensor"],
            numbered(&b.patches, |k, pa| {
                vec![
                    sig(pa.start, 3),
                    sig(pa.end, 3),
                    format!("u[{k}]"),
                    format!("v_sensor[{k}]"),
                ]
            }),
        )
    };
    vec![
        Block::Heading("Piezo patches (sensor on top, actuator below)".into()),
        patches,
    ]
}

/// The structural damping model and its coefficients.
fn damping_inputs(d: &fmu_plant::config::DampingConfig) -> Vec<Block> {
    vec![
        Block::Heading("Structural damping".into()),
        kv(
            "inputs-damping",
            match d.model {
                DampingModel::Rayleigh => vec![
                    ("model", "Rayleigh, D = αM + βK".into()),
                    ("α [1/s]", format!("{}", d.alpha)),
                    ("β [s]", format!("{}", d.beta)),
                ],
                DampingModel::Modal => vec![
                    ("model", "modal".into()),
                    (
                        "ζ per mode [-]",
                        inline(&serde_json::to_value(&d.zeta).unwrap_or_default()),
                    ),
                ],
            },
        ),
    ]
}

/// The wind record (the synthetic spectrum's parameters when it is not measured) and
/// the pressure formula.
fn wind_inputs(s: &DemoSummary, w: &smartbeam::wind::WindConfig) -> Vec<Block> {
    let mut wind_rows = vec![("record", super::wind_source(w))];
    if w.record.is_none() {
        wind_rows.extend([
            ("mean speed U [m/s]", sig(w.mean_speed, 4)),
            (
                "turbulence intensity σ_u/U [%]",
                sig(100.0 * w.turbulence_intensity, 3),
            ),
            ("integral length scale L_u [m]", sig(w.length_scale, 4)),
            ("record duration [s]", format!("{}", w.duration)),
            ("random seed", w.seed.to_string()),
        ]);
    }
    wind_rows.extend([
        ("sample time [s]", format!("{}", w.sample_time)),
        ("air density ρ_air [kg/m³]", sig(w.air_density, 4)),
        (
            "pressure coefficient C_u [-]",
            sig(w.pressure_coefficient, 4),
        ),
        ("fade-in of the pressure [s]", format!("{}", s.wind_ramp)),
    ]);
    vec![Block::Heading("Wind".into()), kv("inputs-wind", wind_rows)]
}

/// The `[control]` section the controller was designed from.
fn control_inputs(cfg: &Config) -> Vec<Block> {
    let c = &cfg.control;
    let weight = |spec: &smartbeam::design::WeightSpec| {
        inline(&serde_json::to_value(spec).unwrap_or_default())
    };
    vec![
        Block::Heading("Control design".into()),
        kv(
            "inputs-control",
            vec![
                (
                    "disturbance channels",
                    inline(&serde_json::to_value(&c.disturbance).unwrap_or_default()),
                ),
                (
                    "modes of the design model",
                    inline(&serde_json::to_value(c.design_modes).unwrap_or_default()),
                ),
                (
                    "measured deflections",
                    stations("measured", &c.measured, &cfg.beam),
                ),
                (
                    "regulated deflections",
                    stations("regulated", &c.regulated, &cfg.beam),
                ),
                ("actuator voltage limit u_max [V]", format!("{}", c.u_max)),
                ("γ-iteration tolerance [-]", format!("{}", c.gamma_tol)),
                (
                    "design frequency band [Hz]",
                    format!(
                        "{} – {} ({} points)",
                        c.freq_min_hz, c.freq_max_hz, c.freq_points
                    ),
                ),
                ("W_u [1/V]", weight(&c.weights.u)),
                ("W_e [1/m]", weight(&c.weights.e)),
                ("W_n [m]", weight(&c.weights.n)),
                ("W_d [N, N·m]", weight(&c.weights.d)),
            ],
        ),
    ]
}

/// The co-simulation's step, duration and masters.
fn simulation_inputs(s: &DemoSummary) -> Vec<Block> {
    vec![
        Block::Heading("Co-simulation".into()),
        kv(
            "inputs-simulation",
            vec![
                ("communication step [s]", format!("{}", s.step)),
                ("duration [s]", format!("{}", s.duration)),
                (
                    "masters",
                    "native, both FMUs: without a controller, then with it".into(),
                ),
            ],
        ),
    ]
}

fn deflections(s: &DemoSummary) -> Section {
    let rows = s
        .nodes
        .iter()
        .zip(&s.node_x)
        .map(|(n, x)| {
            vec![
                n.name.clone(),
                sig(*x, 3),
                mm(n.peak_open),
                mm(n.peak_closed),
                format!("{:.2}", n.peak_reduction_pct()),
                mm(n.rms_open),
                mm(n.rms_closed),
                format!("{:.2}", n.rms_reduction_pct()),
            ]
        })
        .collect();
    Section {
        title: "Deflections without and with control".into(),
        blocks: vec![table(
            "nodes",
            &[
                "node",
                "x [m]",
                "peak without [mm]",
                "peak with [mm]",
                "peak reduction [%]",
                "RMS without [mm]",
                "RMS with [mm]",
                "RMS reduction [%]",
            ],
            rows,
        )],
    }
}

fn reactions(s: &DemoSummary) -> Section {
    let (o, c) = (&s.open_run, &s.closed_run);
    let row = |name: &str, po: f64, pc: f64, ro: f64, rc: f64| {
        vec![
            name.to_string(),
            sig(po, 4),
            sig(pc, 4),
            format!("{:.2}", reduction_pct(po, pc)),
            sig(ro, 4),
            sig(rc, 4),
            format!("{:.2}", reduction_pct(ro, rc)),
        ]
    };
    Section {
        title: "Support reactions at the clamped end".into(),
        blocks: vec![
            table(
                "reactions",
                &[
                    "reaction",
                    "peak without",
                    "peak with",
                    "peak reduction [%]",
                    "RMS without",
                    "RMS with",
                    "RMS reduction [%]",
                ],
                vec![
                    row(
                        "base shear [N]",
                        o.base_shear_peak,
                        c.base_shear_peak,
                        o.base_shear_rms,
                        c.base_shear_rms,
                    ),
                    row(
                        "base moment [N·m]",
                        o.base_moment_peak,
                        c.base_moment_peak,
                        o.base_moment_rms,
                        c.base_moment_rms,
                    ),
                ],
            ),
            Block::Text(
                "The load the beam puts into its support (the plant FMU's base_shear and \
                 base_moment, from the clamped rows of the FE equations), at the clamped end \
                 x = 0 on the beam axis: the force positive along +w, the moment positive in \
                 the +ψ sense, so a static load along +w gives positive values (a uniform \
                 pressure p gives p·b·L and p·b·L²/2). Peaks of |·| and RMS over the whole run, \
                 sampled at the communication step; a negative reduction is an increase. The \
                 piezo actuators act inside the beam: they cannot change the part of the \
                 reactions that balances the wind load, only the part that the beam's motion \
                 (its inertia and damping) adds."
                    .into(),
            ),
        ],
    }
}

fn modes(a: &LoopAnalysis) -> Section {
    let rows = a
        .modes
        .iter()
        .map(|m| {
            let (fc, zc) = m.closed.as_ref().map_or(("–".into(), "–".into()), |p| {
                (sig(p.frequency_hz, 4), sig(100.0 * p.damping_ratio, 3))
            });
            vec![
                m.mode.to_string(),
                sig(m.open.frequency_hz, 4),
                sig(100.0 * m.open.damping_ratio, 3),
                fc,
                zc,
                sig(m.tip_ratio_at_mode, 3),
            ]
        })
        .collect();
    Section {
        title: "Modes in the control band, without and with control".into(),
        blocks: vec![
            table(
                "modes",
                &[
                    "mode",
                    "f without [Hz]",
                    "ζ without [%]",
                    "f with [Hz]",
                    "ζ with [%]",
                    "tip ratio at f",
                ],
                rows,
            ),
            Block::Text(format!(
                "Control band: the design's {} – {} Hz; the modes listed oscillate without \
                 control (ζ < 1). A mode's frequency f and damping ratio ζ are |λ|/2π and \
                 −Re λ/|λ| of its pole λ: without control the beam's own (the undamped natural \
                 frequency and the modal damping ratio), with control the oscillatory pole of \
                 the beam with the controller (continuous time, no saturation) that carries \
                 the largest share of the mode's response to its own modal force. Tip ratio: \
                 the tip's response to the wind with control over that without, at the \
                 mode's f without control.",
                a.control_band_hz[0], a.control_band_hz[1]
            )),
        ],
    }
}

fn amplification(a: &LoopAnalysis) -> Section {
    let mut blocks = Vec::new();
    if a.amplification.is_empty() {
        blocks.push(Block::Text(format!(
            "The controller amplifies the tip's response to the wind nowhere in the control \
             band (the ratio with / without control stays below 1 + {}).",
            smartbeam::analysis::MIN_EXCESS
        )));
    } else {
        blocks.push(table(
            "amplification",
            &["band", "from [Hz]", "to [Hz]", "largest ratio", "at [Hz]"],
            numbered(&a.amplification, |_, b| {
                vec![
                    format!(
                        "{}{}",
                        if b.open_below { "≤ " } else { "" },
                        sig(b.low_hz, 4)
                    ),
                    format!(
                        "{}{}",
                        if b.open_above { "≥ " } else { "" },
                        sig(b.high_hz, 4)
                    ),
                    sig(b.peak_ratio, 4),
                    sig(b.peak_hz, 4),
                ]
            }),
        ));
    }
    blocks.push(Block::Text(format!(
        "The ratio is |w_tip/p| with control over |w_tip/p| without, w_tip the tip deflection \
         and p the wind pressure. Control amplifies the response where the ratio exceeds 1: \
         {}. The smallest ratio in the band is ×{}, at {} Hz. Bands are found on the design's \
         {}-point frequency grid (neighbouring points {} % apart; a band narrower than that \
         can be missed), their edges refined to {:e} relative, and bands whose largest ratio \
         stays below 1 + {} are not listed.",
        amplification_sentence(a),
        sig(a.min_ratio, 3),
        sig(a.min_ratio_hz, 4),
        a.grid_points,
        sig(100.0 * a.grid_spacing, 2),
        smartbeam::analysis::EDGE_RTOL,
        smartbeam::analysis::MIN_EXCESS
    )));
    Section {
        title: "Where control amplifies the response".into(),
        blocks,
    }
}

fn files(out: &Path) -> Vec<(String, String)> {
    [
        (
            "model.json",
            "beam model (M, K, D, A, B, G, C, J, frequencies)",
        ),
        (
            "controller.json",
            "the synthesized controller (and the beam it is for)",
        ),
        ("SmartBeamPlant.fmu", "plant FMU (FMI 2.0 Co-Simulation)"),
        (
            "SmartBeamController.fmu",
            "controller FMU (FMI 2.0 Co-Simulation)",
        ),
        ("wind.csv", "wind speed and pressure"),
        ("cosim_open.csv", "every signal, without control"),
        ("cosim_closed.csv", "every signal, with control"),
        (
            "fig14_sigma_weighted.csv",
            "σ_max of the weighted closed loop",
        ),
        (
            "fig16_sigma.csv",
            "σ_max of the unweighted loop, without and with control",
        ),
        ("weights.csv", "Bode magnitudes of the weights"),
        ("demo_summary.json", "the numbers of this report"),
    ]
    .iter()
    .filter(|(f, _)| out.join(f).exists())
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect()
}

fn appendix(s: &DemoSummary) -> Vec<Section> {
    let total: f64 = s.timing.iter().map(|(_, t)| t).sum();
    let mut rows: Vec<Vec<String>> = s
        .timing
        .iter()
        .map(|(k, t)| vec![k.clone(), format!("{t:.3}")])
        .collect();
    rows.push(vec!["total".into(), format!("{total:.3}")]);
    let libraries = s
        .fmu_libraries
        .iter()
        .map(|(id, path)| {
            vec![
                id.clone(),
                Path::new(path)
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                s.fmu_platforms.join(", "),
            ]
        })
        .collect();
    vec![
        Section {
            title: "Timing".into(),
            blocks: vec![
                table("timing", &["stage", "wall-clock time [s]"], rows),
                Block::Text("Wall-clock time of each stage of this run on this machine.".into()),
            ],
        },
        Section {
            title: "FMU libraries".into(),
            blocks: vec![table(
                "libraries",
                &[
                    "FMU",
                    "prebuilt library (host platform)",
                    "platforms packed",
                ],
                libraries,
            )],
        },
    ]
}
