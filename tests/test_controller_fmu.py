"""The controller FMU alone: fmpy validation, exact ZOH against scipy, feedthrough and its
ModelStructure declaration, saturation, u_max checks, FMU state rollback, bad files."""
from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import fmu_build


def controller_json(path: pathlib.Path, a, b, c, d, u_max=500.0) -> pathlib.Path:
    """Writes a controller.json (lists of rows; n = len(a), static gain if a == [])."""
    nu, ny = len(d), len(d[0])
    n = len(a)
    path.write_text(json.dumps({
        "format": "smartbeam-controller", "version": 1,
        "A": a, "B": b, "C": c if n else [[] for _ in range(nu)], "D": d,
        "inputs": [f"y[{j + 1}]" for j in range(ny)],
        "outputs": [f"u[{i + 1}]" for i in range(nu)],
        "u_max": u_max,
        "provenance": {"gamma": None, "method": "test", "created": "2026-12-14T00:00:00Z",
                       "plant_config_hash": "", "order": n},
    }))
    return path


# A 2-state, 2-input, 1-output controller with feedthrough from y[2] only.
A = [[-3.0, 1.0], [-2.0, -0.5]]
B = [[1.0, 0.0], [0.5, 2.0]]
C = [[1.0, -1.0]]
D = [[0.0, 4.0]]


@pytest.fixture(scope="module")
def ctl(tmp_path_factory):
    d = tmp_path_factory.mktemp("ctl fmu")
    cj = controller_json(d / "k.json", A, B, C, D, u_max=10.0)
    fmu_build.run_smartbeam("export", "controller", "--controller", str(cj), "--out", str(d))
    fmu = d / "SmartBeamController.fmu"
    return fmu, fmu_build.unzip(fmu, d / "unzipped")


def test_validates_and_declares_feedthrough(ctl):
    fmu, _ = ctl
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.coSimulation.modelIdentifier == "SmartBeamController"
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["u_max"].start in ("10", "10.0", 10.0)
    deps = {u.variable.name: [x.name for x in u.dependencies] for u in md.outputs}
    assert deps["u[1]"] == ["y[2]"]          # D[0][1] != 0 only
    assert deps["saturation_count"] == []


def test_exact_zoh_feedthrough_and_saturation(ctl):
    fmu, unz = ctl
    s = fmu_build.LoggedSlave(fmu, unz, "k")
    s.init()
    a, b, c, d = (np.array(m) for m in (A, B, C, D))
    # Variable communication steps: five sizes (more than the runtime's ZOH cache of four),
    # revisited in an irregular order, each checked against scipy's exact ZOH.
    sizes = [0.01, 0.003, 0.02, 0.007, 0.0125]
    order = [0, 0, 1, 2, 3, 4, 0, 2, 1, 4, 3, 3, 0, 1]
    x = np.zeros(2)
    t = 0.0
    rng = np.random.default_rng(4)
    for k in range(50):
        h = sizes[order[k % len(order)]]
        y = rng.normal(size=2) * 0.5
        s.set("y[1]", y[0])
        s.set("y[2]", y[1])
        u = s.get(["u[1]"])[0]
        want = np.clip(c @ x + d @ y, -10, 10)[0]
        # Feedthrough is visible at once; ZOH matrices from two expm codes agree to ~1e-15,
        # and the state stays O(1), so 1e-12 absolute is ~1000 ulps of slack.
        assert abs(u - want) <= 1e-12 * max(1.0, abs(want)), k
        s.fmu.doStep(t, h)
        ad, bd = fmu_build.zoh(a, b, h)
        x = ad @ x + bd @ y
        t += h
    # Saturation: u = x₁ − x₂ + 4·y[2] with y[2] = 100 → +10 (|C x| < 10 here).
    assert abs(c @ x)[0] < 5
    s.set("y[2]", 100.0)
    assert s.get(["u[1]"])[0] == 10.0
    s.set("y[2]", -100.0)
    assert s.get(["u[1]"])[0] == -10.0
    before = s.fmu.getInteger([0])[0]
    s.fmu.doStep(t, 0.01)
    assert s.fmu.getInteger([0])[0] == before + 1
    s.free()


def test_u_max_must_be_positive_and_outputs_not_settable(ctl):
    fmu, unz = ctl
    s = fmu_build.LoggedSlave(fmu, unz, "k2")
    with pytest.raises(Exception):
        s.set("u_max", -1.0)
    assert any("u_max" in m for m in s.errors())
    with pytest.raises(Exception):
        s.set("u[1]", 1.0)
    s.free()
    # A fresh instance (an Error above may end the instance's usable life).
    s = fmu_build.LoggedSlave(fmu, unz, "k2b")
    with pytest.raises(Exception):
        s.fmu.setInteger([0], [3])  # saturation_count is an output
    assert any("saturation_count" in m for m in s.errors())
    s.free()


def test_fmu_state_rollback_is_bit_exact(ctl):
    fmu, unz = ctl
    s = fmu_build.LoggedSlave(fmu, unz, "k3")
    s.init()
    s.set("y[1]", 0.3)
    for k in range(5):
        s.fmu.doStep(k * 0.01, 0.01)
    st = s.fmu.getFMUstate()
    ser = s.fmu.serializeFMUstate(st)
    run1 = []
    for k in range(5, 10):
        s.fmu.doStep(k * 0.01, 0.01)
        run1.append(s.get(["u[1]"])[0])
    s.fmu.setFMUstate(st)
    run2 = []
    for k in range(5, 10):
        s.fmu.doStep(k * 0.01, 0.01)
        run2.append(s.get(["u[1]"])[0])
    assert run1 == run2
    st2 = s.fmu.deSerializeFMUstate(ser)
    s.fmu.setFMUstate(st2)
    s.fmu.doStep(0.05, 0.01)
    assert s.get(["u[1]"])[0] == run1[0]
    s.free()


def test_bad_controller_file_is_refused(tmp_path):
    cj = controller_json(tmp_path / "bad.json", A, [[1.0, 0.0]], C, D)
    with pytest.raises(RuntimeError) as e:
        fmu_build.run_smartbeam("export", "controller", "--controller", str(cj),
                                "--out", str(tmp_path))
    msg = str(e.value)
    assert "bad.json" in msg and "`B` is 1x2, expected 2x2" in msg
    assert not (tmp_path / "SmartBeamController.fmu").exists()


def test_static_gain_controller(tmp_path):
    cj = controller_json(tmp_path / "g.json", [], [], [], [[2.0, -1.0]], u_max=5.0)
    fmu_build.run_smartbeam("export", "controller", "--controller", str(cj),
                            "--out", str(tmp_path))
    fmu = tmp_path / "SmartBeamController.fmu"
    assert validate_fmu(str(fmu)) == []
    s = fmu_build.LoggedSlave(fmu, fmu_build.unzip(fmu, tmp_path / "u"), "g")
    s.init()
    s.set("y[1]", 1.5)
    s.set("y[2]", 0.5)
    assert s.get(["u[1]"])[0] == 2.5
    s.free()


def test_export_all_writes_both_fmus(ctl, plant_fmu, tmp_path):
    fmu, _ = ctl
    cj = controller_json(tmp_path / "k.json", A, B, C, D, u_max=10.0)
    out = tmp_path / "all"
    fmu_build.run_smartbeam("export", "all", "--controller", str(cj), "--out", str(out))
    both = sorted(p.name for p in out.glob("*.fmu"))
    assert both == ["SmartBeamController.fmu", "SmartBeamPlant.fmu"]
    for p in out.glob("*.fmu"):
        assert validate_fmu(str(p)) == [], p.name
    # The GUIDs are content hashes: the same controller file and the default beam give
    # the same descriptions as the separate exports.
    assert read_model_description(str(out / "SmartBeamController.fmu")).guid == \
        read_model_description(str(fmu)).guid
    assert read_model_description(str(out / "SmartBeamPlant.fmu")).guid == \
        read_model_description(str(plant_fmu)).guid


# --- misuse (the same guarantees as the plant FMU: an error is fmpy's exception plus a
# log line through the callback, and the process and other instances carry on) ---

def _instantiate_log(fmu, unz, **kw):
    """Tries to instantiate; returns (slave or None, the messages logged)."""
    class Probe(fmu_build.LoggedSlave):
        def __init__(self, *a, **k):
            self.log = []
            try:
                super().__init__(*a, **k)
            finally:
                captured.extend(m for _s, _c, m in self.log)
    captured: list[str] = []
    try:
        s = Probe(fmu, unz, **kw)
    except Exception:
        return None, captured
    return s, captured


def test_misuse_is_refused_with_a_message(ctl):
    from fmpy.fmi1 import FMICallException
    fmu, unz = ctl
    s = fmu_build.LoggedSlave(fmu, unz, "m1")
    with pytest.raises(FMICallException):
        s.fmu.doStep(0.0, 0.01)
    assert any("fmi2DoStep in state Instantiated" in m for m in s.errors())
    s.free()
    for bad in (float("nan"), float("inf")):
        s = fmu_build.LoggedSlave(fmu, unz, "m2")
        s.init()
        with pytest.raises(FMICallException):
            s.set("y[1]", bad)
        assert any("not finite" in m or "must be finite" in m for m in s.errors()), s.errors()
        s.free()
    s = fmu_build.LoggedSlave(fmu, unz, "m3")
    s.init()
    with pytest.raises(FMICallException):
        s.fmu.getReal([99])
    assert any("99" in m for m in s.errors())
    s.free()
    for h in (0.0, -0.01):
        s = fmu_build.LoggedSlave(fmu, unz, "m4")
        s.init()
        with pytest.raises(FMICallException):
            s.fmu.doStep(0.0, h)
        assert any("must be > 0" in m for m in s.errors())
        s.free()


def test_instantiation_checks_guid_and_resources(ctl, tmp_path):
    fmu, unz = ctl
    s, log = _instantiate_log(fmu, unz, guid="{wrong}")
    assert s is None and any("GUID mismatch" in m for m in log), log
    # Resources without controller.json: refused, naming the file.
    bare = fmu_build.unzip(fmu, tmp_path / "no res")
    (bare / "resources" / "controller.json").unlink()
    s, log = _instantiate_log(fmu, bare)
    assert s is None and any("controller.json" in m for m in log), log
    # Resources whose dimensions disagree with the XML (one more output): the content-hash
    # GUID of the description they imply differs, so the instance is refused.
    other = fmu_build.unzip(fmu, tmp_path / "other res")
    controller_json(other / "resources" / "controller.json", A, B, C + [[0.5, 0.5]],
                    D + [[1.0, 0.0]], u_max=10.0)
    s, log = _instantiate_log(fmu, other)
    assert s is None and any("GUID mismatch" in m for m in log), log
    # The process is fine and a correct instance still runs.
    s = fmu_build.LoggedSlave(fmu, unz, "ok")
    s.init()
    s.fmu.doStep(0.0, 0.01)
    s.free()


def test_two_instances_alternating_equal_each_alone(ctl):
    fmu, unz = ctl
    limits = [10.0, 0.5]

    def drive(slaves, only=None, n=30):
        out = [[] for _ in slaves]
        for k in range(n):
            for i, s in enumerate(slaves):
                j = i if only is None else only
                s.set("y[1]", np.sin(0.3 * k + j))
                s.set("y[2]", np.cos(0.2 * k - j))
                s.fmu.doStep(k * 0.01, 0.01)
                out[i].append((s.get(["u[1]"])[0], s.fmu.getInteger([0])[0]))
        return out

    pair = [fmu_build.LoggedSlave(fmu, unz, f"c{i}") for i in range(2)]
    for s, u_max in zip(pair, limits):
        s.init({"u_max": u_max})
    together = drive(pair)
    fmu_build.free_all(pair)
    for i, u_max in enumerate(limits):
        s = fmu_build.LoggedSlave(fmu, unz, f"c{i}")
        s.init({"u_max": u_max})
        alone = drive([s], only=i)[0]
        s.free()
        assert alone == together[i]
    assert together[1][-1][1] > 0 and together[0] != together[1]


def test_designed_controller_declares_its_step_as_default_experiment(tmp_path):
    """`smartbeam synth` records the config's [simulation] step as
    provenance.communication_step, and the exported FMU declares it as its
    DefaultExperiment: the controller's output depends on the communication step, so an
    importer without a step of its own must run it at the design step (issue: fmi-sim
    fell back to 4e-4 s). The config sets a step different from the default."""
    cfg = tmp_path / "c.toml"
    cfg.write_text("[simulation]\nstep = 0.0005\n")
    fmu_build.run_smartbeam("synth", "--config", str(cfg), "--out", str(tmp_path))
    kf = json.loads((tmp_path / "controller.json").read_text())
    assert kf["provenance"]["communication_step"] == 0.0005
    fmu_build.run_smartbeam("export", "controller", "--controller", str(tmp_path / "controller.json"),
                            "--out", str(tmp_path))
    md = read_model_description(str(tmp_path / "SmartBeamController.fmu"))
    assert md.defaultExperiment is not None and float(md.defaultExperiment.stepSize) == 0.0005
