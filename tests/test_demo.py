"""End-to-end demo: `smartbeam demo` on a short wind record.

The demo's numbers are recomputed here from its own CSVs (independently of the Rust
code that wrote the report), the controlled tip deflection must be clearly below the
uncontrolled one, the voltages must respect the controller FMU's saturation, and every
promised file must be there (PNGs checked as PNGs: chunk CRCs, IHDR size, pixel data
size, non-blank content).
"""
from __future__ import annotations

import csv
import html.parser
import json
import pathlib
import struct
import zlib

import numpy as np
import pytest

from fmu_build import run_smartbeam

DURATION = 4.0  # s of wind (and of co-simulation) at 1 kHz
FIGURES = ["fig10_wind.png", "fig11_deflections.png", "fig12_rotations.png",
           "fig13_voltages.png", "fig14_sigma_weighted.png", "fig15_weights.png",
           "fig16_sigma.png"]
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
        self._table = None
        self._row = None
        self._cell = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self._table = dict(attrs).get("id", "")
            self.tables[self._table] = []
        elif tag == "tr" and self._table is not None:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = ""

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.tables[self._table].append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


def _report(out: pathlib.Path):
    p = _Tables()
    p.feed((out / "report.html").read_text())
    summary = {r[0]: r[1] for r in p.tables["summary"]}
    nodes = {r[0]: [float(x) for x in r[1:]] for r in p.tables["nodes"][1:]}
    return summary, nodes, p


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
    summary, nodes, _ = _report(demo_dir)
    # time grid: DURATION at the 1 kHz step, same in both runs
    assert np.allclose(o["time"], c["time"])
    assert len(c["time"]) == round(DURATION / 1e-3) + 1
    assert abs(c["time"][-1] - DURATION) < 1e-9
    # gamma and order come from controller.json
    assert abs(float(summary["gamma (H-infinity bound)"]) - ctrl["provenance"]["gamma"]) < 1e-6
    assert int(summary["controller order"]) == len(ctrl["A"])
    n_nodes = sum(1 for k in o if k.startswith("w["))
    assert sorted(nodes) == sorted(f"w[{i}]" for i in range(1, n_nodes + 1))
    for name, (po_r, pc_r, pred_r, ro_r, rc_r, rred_r) in nodes.items():
        po, pc, ro, rc = _stats(o, c, name)
        # the report prints 7 significant digits and reductions to 0.01 %
        for rep, val in ((po_r, po), (pc_r, pc), (ro_r, ro), (rc_r, rc)):
            assert abs(rep - val) <= 1e-6 * val, f"{name}: report {rep} vs CSV {val}"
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
