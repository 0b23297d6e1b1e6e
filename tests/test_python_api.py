"""The `smartbeam` Python package (PyO3 over the same library as the CLI).

Independent truths: the command-line tool run on the same inputs (its CSV holds every
number in shortest round-trip form, so equality is bit for bit), and the summary
recomputed in numpy from the returned signals.
"""
from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import tomllib
import zipfile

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


def test_model_and_synthesis_equal_the_cli_as_numpy_arrays(tmp_path):
    run_smartbeam("model", "--out", str(tmp_path))
    cli = json.loads((tmp_path / "model.json").read_text())
    py = smartbeam.model()
    assert isinstance(py, smartbeam.Model)
    for k in ("M", "K", "D", "A", "B", "G", "C", "J", "B_wind", "B_base"):
        assert isinstance(py[k], np.ndarray) and py[k].ndim == 2 and py[k].dtype == np.float64, k
        assert np.array_equal(py[k], np.array(cli[k], dtype=float).reshape(py[k].shape)), k
    for k in ("A", "B", "C", "D"):
        assert isinstance(py["plant"][k], np.ndarray) and py["plant"][k].ndim == 2
        assert np.array_equal(py["plant"][k], np.array(cli["plant"][k])), k
    assert isinstance(py["frequencies_hz"], np.ndarray)
    assert np.array_equal(py["frequencies_hz"], cli["frequencies_hz"])
    n = py["plant"]["A"].shape[0]
    assert py["plant"]["B"].shape == (n, len(cli["plant"]["inputs"]))
    run_smartbeam("synth", "--out", str(tmp_path / "s"))
    k_cli = json.loads((tmp_path / "s" / "controller.json").read_text())
    k_py = smartbeam.synthesize()
    assert isinstance(k_py, smartbeam.Controller)
    assert k_py["provenance"]["gamma"] == k_cli["provenance"]["gamma"]
    for k in ("A", "B", "C", "D"):
        assert isinstance(k_py[k], np.ndarray) and k_py[k].ndim == 2
        assert np.array_equal(k_py[k], np.array(k_cli[k])), k


def test_to_control_gives_python_control_state_spaces():
    """Independent truths: the transfer matrix C (sI - A)^-1 B + D evaluated in numpy at
    one frequency, the eigenvalues of A, and the closed loop of the plant's u -> w channels
    with the controller (positive feedback), which the synthesis verified to be stable."""
    import control
    m = smartbeam.model()
    P = m.to_control()
    assert isinstance(P, control.StateSpace) and P.isctime()
    p = m["plant"]
    assert P.input_labels == p["inputs"] and P.output_labels == p["outputs"]
    s = 2j * np.pi * 10.0
    n = p["A"].shape[0]
    g = p["C"] @ np.linalg.solve(s * np.eye(n) - p["A"], p["B"]) + p["D"]
    # python-control evaluates the response with its own solver (Hessenberg form); the
    # FE plant's A spans many decades of stiffness, so the two agree to ~1e-7, not 1e-15.
    np.testing.assert_allclose(P(s), g, rtol=1e-6, atol=1e-9 * np.abs(g).max())
    np.testing.assert_allclose(np.sort_complex(P.poles()), np.sort_complex(np.linalg.eigvals(p["A"])),
                               rtol=1e-9)
    k = smartbeam.synthesize()
    K = k.to_control()
    assert isinstance(K, control.StateSpace)
    assert K.input_labels == k["inputs"] and K.output_labels == k["outputs"]
    # The controller's y[i] are the plant's w[i], its u[i] the plant's u[i].
    u = [p["inputs"].index(name) for name in k["outputs"]]
    w = [p["outputs"].index(f"w[{name[2:-1]}]") for name in k["inputs"]]
    G = control.ss(p["A"], p["B"][:, u], p["C"][w, :], p["D"][np.ix_(w, u)])
    closed = control.feedback(G, K, sign=+1)
    assert np.max(closed.poles().real) < 0
    # The same closed loop assembled by hand (the plant's u -> w part has D = 0):
    # x' = A x + B_u (C_k z + D_k C_w x), z' = A_k z + B_k C_w x.
    Bu, Cw = p["B"][:, u], p["C"][w, :]
    a_cl = np.block([[p["A"] + Bu @ k["D"] @ Cw, Bu @ k["C"]], [k["B"] @ Cw, k["A"]]])
    assert not p["D"][np.ix_(w, u)].any()
    np.testing.assert_allclose(np.sort_complex(closed.poles()),
                               np.sort_complex(np.linalg.eigvals(a_cl)), rtol=1e-6)


def test_to_control_without_python_control_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # `import control` raises ImportError
    with pytest.raises(ImportError, match="pip install control"):
        smartbeam.model().to_control()


def test_cosim_reports_the_summary_and_takes_ramp_and_ground_motion(fmus, tmp_path):
    """The summary recomputed in numpy from the signals; the fade-in recomputed in numpy
    from the unramped run's p_wind; the ground motion recorded as it was given and the
    base shear at t = 0 (beam at rest) equal to the model's feedthrough from a_base."""
    run_smartbeam("wind", "--out", str(tmp_path / "w.csv"))
    plant, ctrl = fmus / "SmartBeamPlant.fmu", fmus / "SmartBeamController.fmu"
    args = dict(wind=str(tmp_path / "w.csv"), duration=2.0, controller_set={"u_max": 40.0})
    r = smartbeam.cosim(plant, ctrl, **args)
    s = r.summary
    tip = r["w[4]"]
    u = np.column_stack([r[f"u[{i}]"] for i in range(1, 5)])
    assert s["tip_peak"] == np.abs(tip).max()
    assert s["tip_rms"] == pytest.approx(np.sqrt(np.mean(tip ** 2)), rel=1e-14)
    assert s["peak_voltage"] == np.abs(u).max() == 40.0  # the limit set, reached
    assert s["saturation_time"] == pytest.approx(
        1e-3 * np.count_nonzero((np.abs(u) >= 40.0 * (1 - 1e-12)).any(axis=1)), abs=1e-12)
    assert s["saturation_time"] > 0
    assert s["saturation_count"] == r["saturation_count"][-1] > 0
    assert s["base_shear_peak"] == np.abs(r["base_shear"]).max()
    assert s["steps"] == 2000
    # The same summary as Master.run on the same wind record.
    m = smartbeam.Master(plant, ctrl)
    rm = m.run(duration=2.0, wind=tmp_path / "w.csv", ramp=0.0, signals=True,
               controller_set={"u_max": 40.0})
    assert np.array_equal(rm.data, r.data)
    assert {k: v for k, v in rm.summary.items() if k != "loop_seconds"} == \
        {k: v for k, v in s.items() if k != "loop_seconds"}
    # ramp: p(t) faded in by (1 - cos(pi t / T)) / 2 over T.
    ramped = smartbeam.cosim(plant, ctrl, ramp=0.5, **args)
    t = r["time"]
    f = np.where(t < 0.5, 0.5 * (1 - np.cos(np.pi * t / 0.5)), 1.0)
    np.testing.assert_allclose(ramped["p_wind"], r["p_wind"] * f, rtol=1e-14, atol=0)
    assert ramped.summary["tip_peak"] != s["tip_peak"]
    # Ground motion from a file (`smartbeam ground-motion`) and as samples: the same run.
    g = tmp_path / "g.csv"
    run_smartbeam("ground-motion", "--duration", "2.5", "--sample-time", "0.001", "--out", str(g))
    accel = np.loadtxt(g, delimiter=",", skiprows=1)[:, 1]
    from_file = smartbeam.cosim(plant, ctrl, duration=2.0, ground_motion=g)
    from_samples = smartbeam.cosim(plant, ctrl, duration=2.0, ground_motion=accel[:2001])
    assert from_file.columns[:3] == ["time", "p_wind", "a_base"]
    assert np.array_equal(from_file.data, from_samples.data)
    assert np.array_equal(from_file["a_base"], accel[:2001])
    assert from_file.summary["base_shear_peak"] > 0
    assert np.array_equal(m.run(duration=2.0, ground_motion=g, signals=True).data, from_file.data)
    # A step of 3 m/s^2 on the beam at rest: the support load at t = 0 is the feedthrough.
    step = smartbeam.cosim(plant, None, duration=0.01, ground_motion=np.full(11, 3.0))
    p = smartbeam.model()["plant"]
    d = p["D"][p["outputs"].index("base_shear"), p["inputs"].index("a_base")]
    assert step["base_shear"][0] == pytest.approx(3.0 * d, rel=1e-12) and d != 0
    # A record that ends before the duration is refused, naming both.
    with pytest.raises(smartbeam.SmartbeamError, match=r"covers 2.5 s.*less than the duration 3"):
        smartbeam.cosim(plant, ctrl, duration=3.0, ground_motion=g)
    with pytest.raises(smartbeam.SmartbeamError, match="less than the duration"):
        m.run(duration=0.1, ground_motion=np.zeros(50))


def test_windspec_defaults_are_the_configs():
    """The truth is the commented default config (`smartbeam config`) itself."""
    wind = tomllib.loads(smartbeam.default_config())["wind"]
    w = smartbeam.WindSpec()
    for k in ("seed", "mean_speed", "turbulence_intensity", "length_scale", "air_density",
              "pressure_coefficient"):
        assert getattr(w, k) == wind[k], k
    assert w.seed == 42
    assert w.sample_time is None  # the run's step


def test_public_names():
    assert "SmartbeamError" in smartbeam.__all__
    ns = {}
    exec("from smartbeam import *", ns)
    assert issubclass(ns["SmartbeamError"], RuntimeError)
    assert all(hasattr(smartbeam, n) for n in smartbeam.__all__)


def test_a_missing_file_is_reported_once(tmp_path):
    for call in (lambda: smartbeam.Master(tmp_path / "nope.fmu"),
                 lambda: smartbeam.cosim(tmp_path / "nope.fmu", duration=0.1),
                 lambda: smartbeam.model(tmp_path / "nope.toml"),
                 lambda: smartbeam.synthesize(tmp_path / "nope.toml")):
        with pytest.raises(smartbeam.SmartbeamError) as e:
            call()
        msg = str(e.value)
        assert "nope." in msg, msg
        assert msg.count("No such file or directory") == 1, msg


def test_the_wheel_installed_by_pip_pulls_its_runtime_dependencies(tmp_path):
    """scripts/build.sh's install of the wheel (smartbeam_install_wheel, which
    smartbeam_python_package calls for .venv/) into a fresh venv without numpy:
    `import smartbeam` works there, numpy came from the wheel's own requirements."""
    whl = max((ROOT / "target" / "wheels").glob("smartbeam-*.whl"), key=lambda p: p.stat().st_mtime)
    with zipfile.ZipFile(whl) as z:
        meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        requires = [ln for ln in z.read(meta).decode().splitlines()
                    if ln.startswith("Requires-Dist:") and "extra ==" not in ln]
    assert any(r.split()[1].startswith("numpy") for r in requires), requires
    venv = tmp_path / "fresh venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    assert subprocess.run([str(py), "-c", "import numpy"], capture_output=True).returncode != 0
    r = subprocess.run(["bash", "-c", 'source scripts/env.sh && smartbeam_install_wheel "$0" "$1"',
                        str(venv), str(whl)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(py), "-c", "import smartbeam; print(smartbeam.__version__)"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == smartbeam.__version__


def test_errors_name_the_problem(fmus, tmp_path):
    with pytest.raises(smartbeam.SmartbeamError, match="nope.fmu"):
        smartbeam.Master(tmp_path / "nope.fmu")
    m = smartbeam.Master(fmus / "SmartBeamPlant.fmu")
    with pytest.raises(smartbeam.SmartbeamError, match="no_such_param"):
        m.run(duration=0.1, plant_set={"no_such_param": 1.0})
    with pytest.raises(smartbeam.SmartbeamError, match="mean_speed"):
        m.run(duration=0.1, wind=smartbeam.WindSpec(mean_speed=-1.0))
