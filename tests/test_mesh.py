"""The default design on refined meshes, co-simulated: `smartbeam synth`, `export` and
the native `cosim` on 4, 8, 16, 32 and 64 elements (the patches on the quarters, so the
default stations, the quarter points, are nodes of every mesh).

The controller is designed on each mesh and keeps 8 modes, so its order is the same on
every mesh, and its inputs read the quarter-point nodes wherever they are numbered. The
tip's response to a wind gust converges at the rate of the mode frequencies, h⁴ (the
design's own convergence is in smartbeam/tests/design_mesh.rs): halving h from 4 to 8
elements divides the tip's error against 64 elements by 16 (the next term is O(h²)
relative: [12, 20]). Below that the rounding of each mesh's design (its closed-loop
poles agree to ~1e-6 relative, see design_mesh.rs) sets a floor: from 16 elements on the
error is at most 1e-6 of the tip's peak.
"""
from __future__ import annotations

import csv
import json
import pathlib

import numpy as np
import pytest

import fmu_build

H = 1e-3
DURATION = 1.5
MESHES = (4, 8, 16, 32, 64)


def gust(path: pathlib.Path) -> pathlib.Path:
    """A 7.5 m/s gust for t < 0.2 s, calm after, at every communication point."""
    t = np.arange(round(DURATION / H) + 1) * H
    v = np.where(t < 0.2 - 1e-12, 7.5, 0.0)
    with open(path, "w") as f:
        f.write("time [s],speed [m/s]\n")
        for a, b in zip(t, v):
            f.write(f"{float(a)!r},{float(b)!r}\n")
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("mesh")
    wind = gust(root / "gust.csv")
    out = {}
    for ne in MESHES:
        d = root / f"ne{ne}"
        d.mkdir()
        cfg = fmu_build.write_config(d / "beam.toml", f"elements = {ne}\n")
        fmu_build.run_smartbeam("synth", "--config", str(cfg), "--out", str(d / "design"))
        k = d / "design" / "controller.json"
        fmu_build.run_smartbeam("export", "all", "--config", str(cfg), "--controller", str(k),
                                "--platform", "linux64", "--out", str(d / "fmus"))
        fmu_build.run_smartbeam("cosim", "--plant", str(d / "fmus" / "SmartBeamPlant.fmu"),
                                "--controller", str(d / "fmus" / "SmartBeamController.fmu"),
                                "--wind", str(wind), "--step", repr(H),
                                "--duration", repr(DURATION), "--out", str(d / "cosim"))
        with open(d / "cosim" / "cosim.csv") as f:
            rows = list(csv.reader(f))
        header, data = rows[0], np.array(rows[1:], dtype=float)
        out[ne] = {
            "dir": d,
            "csv": (d / "cosim" / "cosim.csv").read_text(),
            "tip": data[:, header.index(f"w[{ne}]")],
            "u1": data[:, header.index("u[1]")],
            "controller": json.loads(k.read_text()),
        }
    return out


def test_the_controller_is_the_same_size_and_reads_the_quarter_points(runs):
    for ne, r in runs.items():
        k = r["controller"]
        assert len(k["A"]) == 36, ne
        quarter = [ne // 4 * i for i in (1, 2, 3, 4)]
        # The 4-element mesh's quarter points are its nodes 1..4: the file then omits
        # the list (input y[i] reads node i).
        assert k.get("measured_nodes", [1, 2, 3, 4]) == quarter, ne
        assert k["provenance"]["measured"] == [f"w[{n}]" for n in quarter]


def test_the_tip_response_converges_with_the_mesh(runs):
    ref = runs[64]["tip"]
    peak = np.max(np.abs(ref))
    assert peak > 1e-4  # the gust moves the tip by a fraction of a millimetre
    e = {ne: np.max(np.abs(runs[ne]["tip"] - ref)) / peak for ne in MESHES[:-1]}
    assert 12.0 <= e[4] / e[8] <= 20.0, e
    assert e[16] < e[8] and e[32] <= 1e-6 and e[16] <= 1e-6, e
    # The actuator voltage converges alike.
    uref = runs[64]["u1"]
    eu = {ne: np.max(np.abs(runs[ne]["u1"] - uref)) / np.max(np.abs(uref)) for ne in (4, 8)}
    assert 12.0 <= eu[4] / eu[8] <= 20.0, eu


def test_fmi3_fmus_wire_the_same_nodes(runs, tmp_path):
    """The 3.0 controller declares the measured nodes as an Int32 array; the native master
    wires the 3.0 pair of the 8-element design to the same plant outputs as the 2.0 pair,
    so the CSVs are the same text (shortest round-trip numbers: the same bits)."""
    d = runs[8]["dir"]
    fmu_build.run_smartbeam("export", "all", "--fmi", "3", "--config", str(d / "beam.toml"),
                            "--controller", str(d / "design" / "controller.json"),
                            "--platform", "linux64", "--out", str(tmp_path / "fmus"))
    fmu_build.run_smartbeam("cosim", "--plant", str(tmp_path / "fmus" / "SmartBeamPlant.fmu"),
                            "--controller", str(tmp_path / "fmus" / "SmartBeamController.fmu"),
                            "--wind", str(d.parent / "gust.csv"), "--step", repr(H),
                            "--duration", repr(DURATION), "--out", str(tmp_path / "cosim"))
    assert (tmp_path / "cosim" / "cosim.csv").read_text() == runs[8]["csv"]
