"""End-to-end demo: `smartbeam demo` on a short wind record.

The demo's numbers are recomputed here from its own CSVs (independently of the Rust
code that wrote the report), the controlled tip deflection must be clearly below the
uncontrolled one, the voltages must respect the controller FMU's saturation, and every
promised file must be there (PNGs checked as PNGs: chunk CRCs, IHDR size, pixel data
size, non-blank content). The report's modal table and amplification bands are checked
against the loop assembled here with numpy from model.json and controller.json, its
support reactions against the CSVs, and its page for the inputs, provenance, units and
the absence of build paths.
"""
from __future__ import annotations

import csv
import datetime
import html.parser
import json
import math
import pathlib
import re
import struct
import zlib

import numpy as np
import pytest
import scipy.linalg

from fmu_build import ROOT, run_smartbeam

DURATION = 4.0  # s of wind (and of co-simulation) at 1 kHz
FIGURES = ["fig10_wind.png", "fig11_deflections.png", "fig12_rotations.png",
           "fig13_voltages.png", "fig14_sigma_weighted.png", "fig15_weights.png",
           "fig16_sigma.png", "amplification.png"]
FILES = ["SmartBeamPlant.fmu", "SmartBeamController.fmu", "controller.json", "model.json",
         "wind.csv", "cosim_open.csv", "cosim_closed.csv", "fig14_sigma_weighted.csv",
         "fig16_sigma.csv", "weights.csv", "demo_summary.json", "report.html", *FIGURES]


def _config(path: pathlib.Path, u_max: float | None = None) -> pathlib.Path:
    text = f"[wind]\nduration = {DURATION}\nsample_time = 0.001\nseed = 3\n"
    text += "[simulation]\nstep = 0.001\n"
    if u_max is not None:
        text = f"[control]\nu_max = {u_max}\n" + text
    path.write_text(text)
    return path


def _demo(out: pathlib.Path, cfg: pathlib.Path) -> pathlib.Path:
    run_smartbeam("demo", "--config", str(cfg), "--out", str(out), "--quiet")
    return out


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory) -> pathlib.Path:
    d = tmp_path_factory.mktemp("demo default")
    return _demo(d / "out", _config(d / "short.toml"))


@pytest.fixture(scope="module")
def saturated_dir(tmp_path_factory) -> pathlib.Path:
    """The same demo with a 50 V limit, well below the ~200 V the controller asks for."""
    d = tmp_path_factory.mktemp("demo saturated")
    return _demo(d / "out", _config(d / "sat.toml", u_max=50.0))


def _columns(path: pathlib.Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(head)}


class _Tables(html.parser.HTMLParser):
    """Collects the rows of every <table id=...> as lists of cell texts."""

    def __init__(self):
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.text: list[str] = []
        self.headings: list[str] = []
        self._table = None
        self._row = None
        self._cell = None
        self._heading = None

    def handle_starttag(self, tag, attrs):
        if tag in ("h2", "h3"):
            self._heading = ""
        if tag == "table":
            self._table = dict(attrs).get("id", "")
            self.tables[self._table] = []
        elif tag == "tr" and self._table is not None:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = ""

    def handle_endtag(self, tag):
        if tag in ("h2", "h3") and self._heading is not None:
            self.headings.append(self._heading.strip())
            self._heading = None
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.tables[self._table].append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        self.text.append(data)
        if self._heading is not None:
            self._heading += data
        if self._cell is not None:
            self._cell += data


def _report(out: pathlib.Path):
    p = _Tables()
    p.feed((out / "report.html").read_text())
    summary = {r[0]: r[1] for r in p.tables["summary"]}
    # node: x [m], then peak and RMS in mm with their reductions in %
    nodes = {r[0]: [float(x) for x in r[1:]] for r in p.tables["nodes"][1:]}
    return summary, nodes, p


def _half_unit(text: str) -> float:
    """Half a unit of the last digit of a number printed in fixed point (`0.01523` → 5e-6):
    the largest rounding error of the print."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** -decimals


def _stats(cols_open, cols_closed, name):
    wo, wc = cols_open[name], cols_closed[name]
    po, pc = np.max(np.abs(wo)), np.max(np.abs(wc))
    ro, rc = np.sqrt(np.mean(wo ** 2)), np.sqrt(np.mean(wc ** 2))
    return po, pc, ro, rc


def test_all_files_exist(demo_dir):
    missing = [f for f in FILES if not (demo_dir / f).is_file()]
    assert not missing, f"missing from {demo_dir}: {missing}"
    html_text = (demo_dir / "report.html").read_text()
    for fig in FIGURES:
        assert f'src="{fig}"' in html_text, f"report does not show {fig}"


def _png_check(path: pathlib.Path):
    """Validates a PNG by hand: signature, chunk CRCs, IHDR, decompressed size."""
    b = path.read_bytes()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name}: not a PNG"
    pos, chunks, idat = 8, [], b""
    while pos < len(b):
        (n,) = struct.unpack(">I", b[pos:pos + 4])
        kind, data = b[pos + 4:pos + 8], b[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack(">I", b[pos + 8 + n:pos + 12 + n])
        assert zlib.crc32(kind + data) == crc, f"{path.name}: bad CRC in {kind!r}"
        chunks.append(kind)
        if kind == b"IDAT":
            idat += data
        pos += 12 + n
    assert chunks[0] == b"IHDR" and chunks[-1] == b"IEND", chunks
    ihdr = b[16:29]
    w, h, depth, ctype = struct.unpack(">IIBB", ihdr[:10])
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    assert len(raw) == h * (1 + w * channels * depth // 8), f"{path.name}: pixel data size"
    return w, h


def test_pngs_are_valid_images_of_sensible_size(demo_dir):
    from PIL import Image
    for fig in FIGURES:
        w, h = _png_check(demo_dir / fig)
        assert 500 <= w <= 4000 and 300 <= h <= 3000, f"{fig}: {w} x {h}"
        img = np.asarray(Image.open(demo_dir / fig).convert("RGB"), dtype=int)
        assert img.shape == (h, w, 3)
        # Not blank: a real share of non-white pixels (axes, grid, curves, text),
        # and coloured curve pixels (the palette is not grey).
        nonwhite = np.mean(np.any(img < 235, axis=2))
        coloured = np.mean(img.max(axis=2) - img.min(axis=2) > 60)
        assert nonwhite > 0.02, f"{fig}: {nonwhite:.3f} non-white"
        assert coloured > 0.002, f"{fig}: {coloured:.4f} coloured"


def test_report_numbers_agree_with_csvs(demo_dir):
    o = _columns(demo_dir / "cosim_open.csv")
    c = _columns(demo_dir / "cosim_closed.csv")
    ctrl = json.loads((demo_dir / "controller.json").read_text())
    summary, nodes, p = _report(demo_dir)
    # time grid: DURATION at the 1 kHz step, same in both runs
    assert np.allclose(o["time"], c["time"])
    assert len(c["time"]) == round(DURATION / 1e-3) + 1
    assert abs(c["time"][-1] - DURATION) < 1e-9
    # gamma and order come from controller.json
    assert abs(float(summary["gamma (H-infinity bound)"]) - ctrl["provenance"]["gamma"]) < 1e-6
    assert int(summary["controller order"]) == len(ctrl["A"])
    n_nodes = sum(1 for k in o if k.startswith("w["))
    assert sorted(nodes) == sorted(f"w[{i}]" for i in range(1, n_nodes + 1))
    cells = {r[0]: r[1:] for r in p.tables["nodes"][1:]}
    for name, (x_r, po_r, pc_r, pred_r, ro_r, rc_r, rred_r) in nodes.items():
        po, pc, ro, rc = _stats(o, c, name)
        # the report prints mm with 4 significant digits: within half a unit of the last
        for k, val in zip((1, 2, 4, 5), (po, pc, ro, rc)):
            text = cells[name][k]
            assert "e" not in text.lower(), f"{name}: {text} is not fixed point"
            assert abs(float(text) - 1e3 * val) <= _half_unit(text) * (1 + 1e-9), \
                f"{name}: report {text} mm vs CSV {1e3 * val} mm"
        assert abs(pred_r - 100 * (1 - pc / po)) <= 0.006, name
        assert abs(rred_r - 100 * (1 - rc / ro)) <= 0.006, name
    u = np.array([c[k] for k in c if k.startswith("u[")])
    assert u.shape[0] == 4
    assert abs(float(summary["peak actuator voltage [V]"]) - np.max(np.abs(u))) <= 0.006
    u_max = float(summary["voltage limit [V]"])
    assert u_max == ctrl["u_max"] == 500.0
    sat = np.any(np.abs(u) >= u_max * (1 - 1e-12), axis=0).sum() * 1e-3
    assert abs(float(summary["saturation time [s]"]) - sat) <= 6e-5
    # the machine-readable summary says the same
    js = json.loads((demo_dir / "demo_summary.json").read_text())
    assert abs(js["peak_voltage"] - np.max(np.abs(u))) <= 1e-9 * max(1.0, js["peak_voltage"])
    tip = js["nodes"][-1]
    assert tip["name"] == f"w[{n_nodes}]"
    assert abs(tip["peak_closed"] - _stats(o, c, tip["name"])[1]) <= 1e-12


def test_control_clearly_reduces_tip_deflection_within_voltage_limit(demo_dir):
    o = _columns(demo_dir / "cosim_open.csv")
    c = _columns(demo_dir / "cosim_closed.csv")
    tip = max((k for k in o if k.startswith("w[")), key=lambda k: int(k[2:-1]))
    po, pc, ro, rc = _stats(o, c, tip)
    # Uncontrolled, the tip follows the static wind load, ~0.1-0.3 mm (33 Pa mean on a
    # 0.1 m wide beam, EI ~ 2.2e3 N m^2: q L^4 / (8 EI) ~ 0.19 mm); with control the
    # quasi-static part is regulated away.
    assert 5e-5 < po < 1e-3, po
    assert pc < 0.5 * po, f"tip peak {pc:.3e} m with control vs {po:.3e} m without"
    assert rc < 0.3 * ro, f"tip RMS {rc:.3e} m with control vs {ro:.3e} m without"
    # the uncontrolled run really has no control
    assert all(np.all(o[k] == 0.0) for k in o if k.startswith("u["))
    u = np.array([c[k] for k in c if k.startswith("u[")])
    assert np.max(np.abs(u)) <= 500.0
    assert np.max(np.abs(u)) > 10.0  # the controller does act


def test_saturation_is_applied_and_reported(saturated_dir):
    c = _columns(saturated_dir / "cosim_closed.csv")
    summary, _, _ = _report(saturated_dir)
    u = np.array([c[k] for k in c if k.startswith("u[")])
    assert float(summary["voltage limit [V]"]) == 50.0
    # clamped by the controller FMU: never beyond, and reached exactly
    assert np.max(np.abs(u)) <= 50.0
    assert np.max(np.abs(u)) == 50.0
    at_limit = np.any(np.abs(u) >= 50.0 * (1 - 1e-12), axis=0)
    assert at_limit.sum() > 10
    assert abs(float(summary["saturation time [s]"]) - at_limit.sum() * 1e-3) <= 6e-5
    assert c["saturation_count"][-1] > 0
    assert float(summary["peak actuator voltage [V]"]) == 50.0


def test_fmpy_example_reproduces_the_native_cosimulation(demo_dir):
    """examples/cosim_fmpy.py (fmpy master, Python loop) on the demo's FMUs and wind
    gives the native master's signals: same FMUs, same exchange order, same inputs."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "cosim_fmpy", pathlib.Path(__file__).resolve().parent.parent / "examples" / "cosim_fmpy.py")
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    t, p = ex.read_wind(demo_dir / "wind.csv")
    p = p * ex.fade_in(t)
    c = _columns(demo_dir / "cosim_closed.csv")
    o = _columns(demo_dir / "cosim_open.csv")
    k = len(t)
    assert k >= 0.99 * len(c["time"]) and np.allclose(t, c["time"][:k], atol=1e-9)
    # the pressure the native master applied is the faded-in record
    assert np.allclose(c["p_wind"][:k], p, rtol=1e-12, atol=1e-12)
    names_w = [f"w[{i}]" for i in range(1, 5)]
    names_u = [f"u[{i}]" for i in range(1, 5)]
    w_open, _ = ex.cosimulate(str(demo_dir / "SmartBeamPlant.fmu"), None, t, p, controlled=False)
    w_closed, u = ex.cosimulate(str(demo_dir / "SmartBeamPlant.fmu"),
                                str(demo_dir / "SmartBeamController.fmu"), t, p)
    for got, ref in ((w_open, np.array([o[n][:k] for n in names_w]).T),
                     (w_closed, np.array([c[n][:k] for n in names_w]).T),
                     (u, np.array([c[n][:k] for n in names_u]).T)):
        scale = np.max(np.abs(ref))
        assert np.max(np.abs(got - ref)) <= 1e-9 * scale, np.max(np.abs(got - ref)) / scale


def test_report_shows_inputs_provenance_mm_and_appendix_without_build_paths(demo_dir):
    html_text = (demo_dir / "report.html").read_text()
    _, _, p = _report(demo_dir)
    t = p.tables
    js = json.loads((demo_dir / "demo_summary.json").read_text())
    ctrl = json.loads((demo_dir / "controller.json").read_text())
    # provenance: tool version, date, configuration and its hash
    prov = {r[0]: r[1] for r in t["provenance"]}
    version = run_smartbeam("--version").stdout.split()[-1]
    assert prov["tool"] == f"smartbeam {version}"
    date = datetime.datetime.strptime(prov["date (UTC)"], "%Y-%m-%dT%H:%M:%SZ")
    age = datetime.datetime.now(datetime.timezone.utc).replace(tzinfo=None) - date
    assert datetime.timedelta(0) <= age < datetime.timedelta(hours=2), prov
    assert prov["configuration"] == "short.toml"
    assert re.fullmatch(r"sha256:[0-9a-f]{64}", prov["configuration hash"])
    assert prov["configuration hash"] == js["config_hash"]
    assert prov["beam hash (controller.json)"] == ctrl["provenance"]["plant_config_hash"]
    # the inputs, as the config says (short.toml: 4 s of wind at 1 ms, seed 3; beam defaults)
    model = json.loads((demo_dir / "model.json").read_text())
    beam = model["config"]["beam"]
    geometry = {r[0]: r[1] for r in t["inputs-geometry"]}
    assert float(geometry["length L [m]"]) == beam["length"]
    assert float(geometry["width b [m]"]) == beam["width"]
    assert float(geometry["thickness h [mm]"]) == pytest.approx(1e3 * beam["thickness"])
    assert int(geometry["finite elements (Euler–Bernoulli, Hermite cubic)"]) == beam["elements"]
    materials = {r[0]: r[1] for r in t["inputs-materials"]}
    assert float(materials["host Young's modulus E [GPa]"]) == pytest.approx(
        beam["host"]["youngs_modulus"] / 1e9)
    assert float(materials["piezo strain constant d31 [pm/V]"]) == pytest.approx(
        beam["piezo"]["d31"] * 1e12)
    patches = t["inputs-patches"][1:]
    assert [float(x) for r in patches for x in r[1:3]] == pytest.approx(
        [x for q in beam["patches"] for x in (q["start"], q["end"])])
    damping = {r[0]: r[1] for r in t["inputs-damping"]}
    assert float(damping["α [1/s]"]) == beam["damping"]["alpha"]
    assert float(damping["β [s]"]) == beam["damping"]["beta"]
    wind = {r[0]: r[1] for r in t["inputs-wind"]}
    assert wind["random seed"] == "3" and wind["record"] == "Kaimal spectrum, seed 3"
    assert float(wind["sample time [s]"]) == 0.001
    assert float(wind["record duration [s]"]) == DURATION
    assert float(wind["mean speed U [m/s]"]) == model["config"]["wind"]["mean_speed"]
    sim = {r[0]: r[1] for r in t["inputs-simulation"]}
    assert float(sim["communication step [s]"]) == 0.001
    # deflections in mm, fixed point; support reactions present
    assert all("[mm]" in t["nodes"][0][k] for k in (2, 3, 5, 6)), t["nodes"][0]
    assert t["reactions"][1][0] == "base shear [N]" and t["reactions"][2][0] == "base moment [N·m]"
    # the timing split is an appendix after the files; the libraries without directories
    files_at = html_text.index("<h2>Files</h2>")
    assert html_text.index("Appendix A: Timing") > files_at
    assert "timing" in t and t["timing"][-1][0] == "total"
    stages = [r[0] for r in t["timing"][1:-1]]
    assert "loop analysis" in stages and "co-simulation" in stages
    for row in t["libraries"][1:]:
        assert "/" not in row[1] and row[1].endswith(".so"), row
    # no absolute path anywhere in the page's text or links
    text = "".join(p.text)
    for path in (str(demo_dir), str(ROOT), str(pathlib.Path.home())):
        assert path not in html_text, path
    assert not re.search(r"(?:^|[\s(\"'=])/(?:[\w.+-]+/)+[\w.+-]*", text), \
        re.search(r"(?:^|[\s(\"'=])/(?:[\w.+-]+/)+[\w.+-]*", text)
    # figure titles say what they show; the paper's numbers only in captions
    figure_titles = p.headings[p.headings.index("Figures") + 1:p.headings.index("Files")]
    assert len(figure_titles) == len(FIGURES)
    assert not any(re.search(r"\bFig\.", h) for h in figure_titles), figure_titles


def _loop(demo_dir):
    """The beam (model.json) and the controller (controller.json) as numpy arrays: the
    open loop's A, the closed loop's A (u = K y, y the measured deflections), the wind and
    tip columns of both, and the mode shapes Φ (ΦᵀMΦ = I) with ω."""
    m = json.loads((demo_dir / "model.json").read_text())
    k = json.loads((demo_dir / "controller.json").read_text())
    a, b, c = (np.array(m[x], float) for x in ("A", "B", "C"))
    bw = np.array(m["B_wind"], float)
    ak, bk, ck, dk = (np.array(k[x], float) for x in "ABCD")
    measured = [int(n[2:-1]) - 1 for n in k["provenance"]["measured"]]
    cm = c[measured, :]
    nk = ak.shape[0]
    acl = np.block([[a + b @ dk @ cm, b @ ck], [bk @ cm, ak]])
    bwcl = np.vstack([bw, np.zeros((nk, 1))])
    tip = c[[-1], :]
    tipcl = np.hstack([tip, np.zeros((1, nk))])
    w2, phi = scipy.linalg.eigh(np.array(m["K"], float), np.array(m["M"], float))
    return {"A": a, "Acl": acl, "bw": bw, "bwcl": bwcl, "tip": tip, "tipcl": tipcl,
            "M": np.array(m["M"], float), "phi": phi, "omega": np.sqrt(w2), "nk": nk}


def _pole(p):
    """λ of a pole given as (frequency_hz, damping_ratio): |λ| = 2πf, Re λ = −ζ|λ|, Im ≥ 0."""
    r = 2 * np.pi * p["frequency_hz"]
    z = p["damping_ratio"]
    return complex(-z * r, r * math.sqrt(max(0.0, 1 - z * z)))


def _balanced(a):
    """D⁻¹ A D with D the diagonal scaling of LAPACK's balancing (no permutation), and D."""
    ab, (scale, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    return ab, scale


def _eigen(a):
    """Eigenvalues of `a` (balanced first), each with the accuracy two backward-stable
    routes (numpy's LAPACK here, the tool's faer) agree to: each is off by about
    eps·‖Â‖·sⱼ to first order, sⱼ = 1/|yⱼᴴxⱼ| the eigenvalue's condition number (unit left
    and right eigenvectors); 100 times that is the tolerance. Also the eigenvectors of Â,
    the inverse of their matrix and D."""
    ab, scale = _balanced(a)
    lam, v = np.linalg.eig(ab)
    w = np.linalg.inv(v)
    s = np.linalg.norm(v, axis=0) * np.linalg.norm(w, axis=1)  # 1/|yᴴx| for unit x, y
    tol = 100 * np.finfo(float).eps * np.linalg.norm(ab, 2) * s
    return lam, tol, v, w, scale


def _nearest(lam, tol, l):
    """Index of the eigenvalue nearest to l, and whether l is within its tolerance."""
    j = int(np.argmin(np.abs(lam - l)))
    return j, abs(lam[j] - l) <= tol[j]


def test_open_loop_modes_are_the_beams_modes_from_model_json(demo_dir):
    js = json.loads((demo_dir / "demo_summary.json").read_text())
    la = js["loop_analysis"]
    model = json.loads((demo_dir / "model.json").read_text())
    damping = model["config"]["beam"]["damping"]
    assert damping["model"] == "rayleigh"
    L = _loop(demo_dir)
    lam, tol, *_ = _eigen(L["A"])
    lo, hi = la["control_band_hz"]
    # The beam's modes from the pencil (K, M) of model.json, and their damping ratios
    # ζ = α/(2ω) + βω/2 (Rayleigh): the modes listed are those in the band with ζ < 1.
    expected = [(w / (2 * np.pi), damping["alpha"] / (2 * w) + damping["beta"] * w / 2)
                for w in L["omega"]]
    expected = [(f, z) for f, z in expected if lo <= f <= hi and z < 1]
    modes = la["modes"]
    assert len(modes) == len(expected) >= 3, (modes, expected)
    for m, (f, z) in zip(modes, expected):
        # f = |λ|/2π is the undamped natural frequency: the root of an eigenvalue of the
        # symmetric-definite pencil (K, M), a perfectly conditioned problem (relative
        # error ≈ eps·κ(M), 1e-12 at most here)
        assert m["open"]["frequency_hz"] == pytest.approx(f, rel=1e-9), m
        assert m["open"]["damping_ratio"] == pytest.approx(z, rel=1e-9), m
        # and the pole is an eigenvalue of model.json's A (physical coordinates)
        j, ok = _nearest(lam, tol, _pole(m["open"]))
        assert ok, (m, lam[j], tol[j])
    # the table shows them to 4 significant digits (ζ in % to 3)
    _, _, p = _report(demo_dir)
    rows = p.tables["modes"][1:]
    assert len(rows) == len(modes)
    for row, m in zip(rows, modes):
        assert float(row[1]) == pytest.approx(m["open"]["frequency_hz"], rel=5e-4)
        assert float(row[2]) == pytest.approx(100 * m["open"]["damping_ratio"], rel=5e-3)


def test_closed_loop_modes_are_poles_of_the_loop_assembled_from_the_files(demo_dir):
    """The closed loop assembled here from model.json (physical coordinates) and
    controller.json; its poles and residues by numpy's eig. The tool's closed-loop mode is
    an eigenvalue of it, and the one carrying the largest peak |R|/|Re λ| of the mode's
    modal receptance (modal force M φᵢ in, ηᵢ = φᵢᵀ M q out) among the oscillatory poles."""
    js = json.loads((demo_dir / "demo_summary.json").read_text())
    modes = js["loop_analysis"]["modes"]
    L = _loop(demo_dir)
    acl, phi, mass, nk = L["Acl"], L["phi"], L["M"], L["nk"]
    nq = phi.shape[0]
    lam, tol, v, w, scale = _eigen(acl)
    for m in modes:
        # the mode by its frequency: the pencil's eigenvalue nearest to it
        i = int(np.argmin(np.abs(L["omega"] / (2 * np.pi) - m["open"]["frequency_hz"])))
        b = np.concatenate([np.zeros(nq), phi[:, i], np.zeros(nk)]) / scale
        c = np.concatenate([phi[:, i] @ mass, np.zeros(nq), np.zeros(nk)]) * scale
        res = (c @ v) * (w @ b)
        peak = np.abs(res) / np.abs(lam.real)
        osc = np.nonzero(lam.imag > 0)[0]
        best = osc[np.argsort(-peak[osc])]
        got = _pole(m["closed"])
        j, ok = _nearest(lam, tol, got)
        assert ok, (m, lam[j], tol[j])
        # the dominant one, or a runner-up within 1 % of its peak (a near-tie that
        # round-off may order either way)
        candidates = [k for k in best if peak[k] >= 0.99 * peak[best[0]]]
        assert j in candidates, (m, [lam[k] for k in best[:3]], [peak[k] for k in best[:3]])
    # the table shows them to 4 (frequency) and 3 (damping) significant digits
    _, _, p = _report(demo_dir)
    for row, m in zip(p.tables["modes"][1:], modes):
        assert float(row[3]) == pytest.approx(m["closed"]["frequency_hz"], rel=5e-4)
        assert float(row[4]) == pytest.approx(100 * m["closed"]["damping_ratio"], rel=5e-3)


def _tip_ratio(L, f):
    """|w_tip/p| with control over without at f [Hz], by dense solves on the balanced
    matrices (an exact similarity)."""
    def g(a, b, c):
        ab, s = _balanced(a)
        bb, cb = b / s[:, None], c * s[None, :]
        z = 2j * np.pi * f
        return abs((cb @ np.linalg.solve(z * np.eye(a.shape[0]) - ab, bb))[0, 0])
    return g(L["Acl"], L["bwcl"], L["tipcl"]) / g(L["A"], L["bw"], L["tip"])


def test_amplification_band_edges_are_where_the_ratio_crosses_one(demo_dir):
    js = json.loads((demo_dir / "demo_summary.json").read_text())
    la = js["loop_analysis"]
    L = _loop(demo_dir)
    bands = la["amplification"]
    assert bands, "the default design amplifies somewhere (below and above mode 1)"
    # The tool refines the edges to 1e-9 relative; 1e-6 away on either side the ratio is
    # 1 ± δ·|dr/d ln f|, with |dr/d ln f| of order 1 at a crossing (r goes from <1 to >1
    # within a few grid spacings of 2.9 %), far above the dense solves' round-off
    # (eps·cond(jωI − Â) < 1e-9 here).
    d = 1e-6
    for b in bands:
        if not b["open_below"]:
            assert _tip_ratio(L, b["low_hz"] * (1 - d)) < 1 < _tip_ratio(L, b["low_hz"] * (1 + d)), b
        if not b["open_above"]:
            assert _tip_ratio(L, b["high_hz"] * (1 - d)) > 1 > _tip_ratio(L, b["high_hz"] * (1 + d)), b
        inside = np.geomspace(b["low_hz"], b["high_hz"], 41)[1:-1]
        assert all(_tip_ratio(L, f) > 1 for f in inside), b
        # the peak: the ratio there, and no larger one nearby
        r = _tip_ratio(L, b["peak_hz"])
        assert r == pytest.approx(b["peak_ratio"], rel=1e-7)
        assert max(_tip_ratio(L, b["peak_hz"] * (1 + e)) for e in (-1e-2, -1e-3, 1e-3, 1e-2)) <= r
    # between the bands (and below the first) the ratio stays at or below 1 + 1e-3 on the grid
    grid = np.geomspace(*la["control_band_hz"], la["grid_points"])
    outside = [f for f in grid if not any(b["low_hz"] <= f <= b["high_hz"] for b in bands)]
    assert max(_tip_ratio(L, f) for f in outside[::3]) <= 1 + 1e-3
    # the smallest ratio
    assert _tip_ratio(L, la["min_ratio_hz"]) == pytest.approx(la["min_ratio"], rel=1e-7)
    # the report states each band
    _, _, p = _report(demo_dir)
    rows = p.tables["amplification"][1:]
    assert len(rows) == len(bands)
    for row, b in zip(rows, bands):
        assert float(row[1].lstrip("≤ ")) == pytest.approx(b["low_hz"], rel=5e-4)
        assert float(row[2].lstrip("≥ ")) == pytest.approx(b["high_hz"], rel=5e-4)
        assert float(row[3]) == pytest.approx(b["peak_ratio"], rel=5e-4)


def test_report_support_reactions_agree_with_csvs(demo_dir):
    o = _columns(demo_dir / "cosim_open.csv")
    c = _columns(demo_dir / "cosim_closed.csv")
    _, _, p = _report(demo_dir)
    rows = {r[0]: r[1:] for r in p.tables["reactions"][1:]}
    js = json.loads((demo_dir / "demo_summary.json").read_text())
    for label, col in (("base shear [N]", "base_shear"), ("base moment [N·m]", "base_moment")):
        po, pc, ro, rc = _stats(o, c, col)
        cells = rows[label]
        for k, val in zip((0, 1, 3, 4), (po, pc, ro, rc)):
            assert abs(float(cells[k]) - val) <= _half_unit(cells[k]) * (1 + 1e-9), (label, cells[k], val)
        assert js["open_run"][f"{col}_peak"] == po and js["closed_run"][f"{col}_peak"] == pc
        assert js["open_run"][f"{col}_rms"] == pytest.approx(ro, rel=len(o[col]) * 2.3e-16)
    # the wind pushes along +w: both mean reactions are positive
    assert np.mean(o["base_shear"]) > 0 and np.mean(o["base_moment"]) > 0
