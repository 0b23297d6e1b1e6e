"""The `smartbeam` Python package (PyO3 over the same library as the CLI).

Independent truths: the command-line tool run on the same inputs (its CSV holds every
number in shortest round-trip form, so equality is bit for bit), and the summary
recomputed in numpy from the returned signals.
"""
from __future__ import annotations

import json
import pathlib
import tomllib

import numpy as np
import pytest


from fmu_build import ROOT, run_smartbeam

import smartbeam  # installed into the venv by scripts/build.sh (smartbeam_python_package)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> pathlib.Path:
    d = tmp_path_factory.mktemp("py fmus")
    run_smartbeam("synth", "--out", str(d))
    run_smartbeam("export", "all", "--controller", str(d / "controller.json"), "--out", str(d))
    return d


def _csv(path: pathlib.Path):
    lines = path.read_text().splitlines()
    cols = lines[0].split(",")
    data = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    return cols, data


def test_version_is_the_workspace_version():
    ws = tomllib.loads((ROOT / "Cargo.toml").read_text())["workspace"]["package"]
    assert smartbeam.__version__ == ws["version"]


def test_cosim_equals_the_cli_bit_for_bit(fmus, tmp_path):
    run_smartbeam("wind", "--out", str(tmp_path / "w.csv"))
    args = dict(wind=str(tmp_path / "w.csv"), duration=2.0, plant_set={"E": 1.4e11},
                controller_set={"u_max": 40.0})
    r = smartbeam.cosim(fmus / "SmartBeamPlant.fmu", fmus / "SmartBeamController.fmu", **args)
    run_smartbeam("cosim", "--plant", str(fmus / "SmartBeamPlant.fmu"),
                  "--controller", str(fmus / "SmartBeamController.fmu"),
                  "--wind", str(tmp_path / "w.csv"), "--duration", "2",
                  "--plant-set", "E=1.4e11", "--controller-set", "u_max=40",
                  "--out", str(tmp_path / "cli"))
    cols, data = _csv(tmp_path / "cli" / "cosim.csv")
    assert r.columns == cols
    assert r.data.shape == data.shape == (2001, len(cols))
    assert np.array_equal(r.data, data)  # every bit
    assert r["saturation_count"][-1] > 0  # the 40 V limit was reached: the path is exercised


def test_master_run_equals_cli_cosim_on_the_same_seeded_wind(fmus, tmp_path):
    """Master.run synthesizes the Kaimal record natively; `smartbeam wind` writes the same
    record (same [wind] settings and seed), which `smartbeam cosim` reads back at the
    communication points (sample time = step, so the interpolation hits the samples)."""
    cfg = tmp_path / "c.toml"
    cfg.write_text("[wind]\nseed = 7\nmean_speed = 8.0\nturbulence_intensity = 0.2\n"
                   "duration = 3.0\nsample_time = 0.001\n")
    run_smartbeam("wind", "--config", str(cfg), "--out", str(tmp_path / "w.csv"))
    run_smartbeam("cosim", "--plant", str(fmus / "SmartBeamPlant.fmu"),
                  "--controller", str(fmus / "SmartBeamController.fmu"),
                  "--wind", str(tmp_path / "w.csv"), "--duration", "3", "--config", str(cfg),
                  "--out", str(tmp_path / "cli"))
    cols, data = _csv(tmp_path / "cli" / "cosim.csv")
    m = smartbeam.Master(fmus / "SmartBeamPlant.fmu", fmus / "SmartBeamController.fmu")
    r = m.run(duration=3.0, step=1e-3, ramp=0.0, signals=True,
              wind=smartbeam.WindSpec(seed=7, mean_speed=8.0, turbulence_intensity=0.2))
    assert r.columns == cols
    assert np.array_equal(r.data, data)
    # the summary, recomputed in numpy from the signals
    tip = r["w[4]"]
    u = np.column_stack([r[f"u[{i}]"] for i in range(1, 5)])
    s = r.summary
    assert s["tip_peak"] == np.abs(tip).max()
    assert s["tip_rms"] == pytest.approx(np.sqrt(np.mean(tip ** 2)), rel=1e-14)
    assert s["peak_voltage"] == np.abs(u).max()
    u_max = 500.0
    assert s["saturation_time"] == pytest.approx(
        1e-3 * np.count_nonzero((np.abs(u) >= u_max * (1 - 1e-12)).any(axis=1)), abs=1e-12)
    assert s["base_shear_peak"] == np.abs(r["base_shear"]).max()
    assert s["steps"] == 3000
    # a second run of the same Master is independent of the first
    r2 = m.run(duration=3.0, step=1e-3, ramp=0.0, signals=True,
               wind=smartbeam.WindSpec(seed=7, mean_speed=8.0, turbulence_intensity=0.2))
    assert np.array_equal(r2.data, r.data)


def test_parameters_change_the_beam(fmus):
    """A stiffer beam (E x 1.21) raises every natural frequency by sqrt(1.21) = 1.1 (the
    patches' stiffness aside); here only the direction and the nominal values are checked."""
    m = smartbeam.Master(fmus / "SmartBeamPlant.fmu")
    nominal = m.nominal_parameters()
    assert nominal["E"] == 150e9 and nominal["rho"] == 1600.0
    w = smartbeam.WindSpec(seed=3)
    soft = m.run(duration=2.0, wind=w, plant_set={"E": nominal["E"] * 0.8}).summary
    stiff = m.run(duration=2.0, wind=w, plant_set={"E": nominal["E"] * 1.2}).summary
    assert soft["tip_peak"] > stiff["tip_peak"]  # static part scales as 1/E


def test_model_and_synthesis_equal_the_cli(tmp_path):
    run_smartbeam("model", "--out", str(tmp_path))
    cli = json.loads((tmp_path / "model.json").read_text())
    py = smartbeam.model()
    assert py["frequencies_hz"] == cli["frequencies_hz"]
    assert py["plant"]["A"] == cli["plant"]["A"]
    run_smartbeam("synth", "--out", str(tmp_path / "s"))
    k_cli = json.loads((tmp_path / "s" / "controller.json").read_text())
    k_py = smartbeam.synthesize()
    assert k_py["provenance"]["gamma"] == k_cli["provenance"]["gamma"]
    assert k_py["A"] == k_cli["A"]


def test_errors_name_the_problem(fmus, tmp_path):
    with pytest.raises(smartbeam.SmartbeamError, match="nope.fmu"):
        smartbeam.Master(tmp_path / "nope.fmu")
    m = smartbeam.Master(fmus / "SmartBeamPlant.fmu")
    with pytest.raises(smartbeam.SmartbeamError, match="no_such_param"):
        m.run(duration=0.1, plant_set={"no_such_param": 1.0})
    with pytest.raises(smartbeam.SmartbeamError, match="mean_speed"):
        m.run(duration=0.1, wind=smartbeam.WindSpec(mean_speed=-1.0))
