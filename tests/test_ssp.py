"""`smartbeam export ssp`: the SSP 1.0 archive of the plant and the H∞ controller, checked
against the SSP schema shipped in fmpy, run with fmpy.ssp and with OSP libcosim
(libcosimpy) and compared with the native master (`smartbeam cosim`) on the same FMUs.

The archive's default system structure (`SystemStructure.ssd`) has only the components
and the connections between them, each naming both elements (libcosim's loader requires
that); its variant `SystemStructureWithInterface.ssd` adds the system's own input and
output connectors, through which fmpy's `simulate_ssp` drives the wind. fmpy reads only
the default `.ssd` of an archive, so its runs here use a copy of the archive with the
variant as the default.

fmpy's `simulate_ssp` couples differently from the native master, and the comparison
accounts for it exactly. Per step it sets every component's inputs from the connector
values, steps, reads the outputs, and only then applies the connections (Jacobi); the
top-level input is assigned at the start of the step but reaches the plant through a
connection, i.e. one step later; and the row it records at time t_j holds the outputs
after the step, at t_{j+1}. The controller is strictly proper (D = 0), so its voltages
at t_{j+1} depend on the plant's deflections up to t_j only, which the Jacobi exchange
delivers on time. Hence fmpy's row j is the native master's row j + 1 when the native
master gets the wind one step late, p'(t_k) = p(t_{k−1}), p'(t_0) = 0, for every output
without feedthrough (w, ψ, v_sensor, u): equal to round-off.
"""
from __future__ import annotations

import csv
import json
import os
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

import fmu_build

H = 1e-3
N = 500
SSD_SCHEMA = "SystemStructureDescription.xsd"
INTERFACE_SSD = "SystemStructureWithInterface.ssd"


def schema(name):
    import fmpy
    from lxml import etree
    return etree.XMLSchema(file=os.path.join(os.path.dirname(fmpy.__file__), "ssp", "schema", name))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """(the .ssp as exported, a directory with the FMUs it carries extracted, the
    controller file)."""
    d = tmp_path_factory.mktemp("ssp")
    fmu_build.run_smartbeam("synth", "--out", str(d))
    fmu_build.run_smartbeam("export", "ssp", "--controller", str(d / "controller.json"),
                            "--out", str(d))
    path = d / "SmartBeamSystem.ssp"
    fmus = d / "fmus"
    fmus.mkdir()
    with zipfile.ZipFile(path) as z:
        for name in ("SmartBeamPlant.fmu", "SmartBeamController.fmu"):
            (fmus / name).write_bytes(z.read(f"resources/{name}"))
    return path, fmus, json.loads((d / "controller.json").read_text())


@pytest.fixture(scope="module")
def ssp(exported):
    """As `exported`, with the .ssp's variant with the system's connectors as its default
    system structure (the one fmpy reads)."""
    path, fmus, k = exported
    interface = path.with_name("SmartBeamSystemWithInterface.ssp")
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(interface, "w") as out:
        for name in z.namelist():
            if name == "SystemStructure.ssd":
                continue
            data = z.read(name)
            out.writestr("SystemStructure.ssd" if name == INTERFACE_SSD else name, data)
    return interface, fmus, k


def test_default_system_structure_names_both_elements_of_every_connection(exported):
    """What OSP libcosim's SSP loader needs; both variants are valid SSP 1.0."""
    from lxml import etree
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    path, _, _ = exported
    with zipfile.ZipFile(path) as z:
        default = etree.fromstring(z.read("SystemStructure.ssd"))
        interface = etree.fromstring(z.read(INTERFACE_SSD))
    s = schema(SSD_SCHEMA)
    assert s.validate(default), s.error_log
    assert s.validate(interface), s.error_log
    conns = default.findall(".//ssd:Connection", ns)
    assert len(conns) == 2 * 4  # w[i] -> y[i], u[i] -> u[i]
    for c in conns:
        assert c.get("startElement") in ("plant", "controller"), etree.tostring(c)
        assert c.get("endElement") in ("plant", "controller"), etree.tostring(c)
    assert default.find("ssd:System/ssd:Connectors", ns) is None
    # The variant has the component connections and the system's own.
    assert len(interface.findall(".//ssd:Connection", ns)) > len(conns)
    assert interface.find("ssd:System/ssd:Connectors", ns) is not None


def test_archive_is_valid_ssp_with_the_wiring(ssp):
    from lxml import etree
    from fmpy.ssp.ssd import read_ssd
    path, fmus, _ = ssp
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        ssd_bytes = z.read("SystemStructure.ssd")
    assert {"SystemStructure.ssd", "resources/SmartBeamPlant.fmu",
            "resources/SmartBeamController.fmu"} <= names
    doc = etree.fromstring(ssd_bytes)
    s = schema(SSD_SCHEMA)
    assert s.validate(doc), s.error_log
    # The inline parameter sets are `xs:any` (lax) in the SSD schema: validate them
    # against the parameter-values schema as documents of their own.
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
    ssv = schema("SystemStructureParameterValues.xsd")
    sets = doc.findall(".//ssd:ParameterValues/ssv:ParameterSet", ns)
    assert len(sets) == 2
    for ps in sets:
        assert ssv.validate(etree.fromstring(etree.tostring(ps))), ssv.error_log
    # A document the schema must refuse: a connector of an unknown kind.
    bad = etree.fromstring(ssd_bytes)
    bad.find(".//ssd:Connector", ns).set("kind", "sideways")
    assert not s.validate(bad)

    system = read_ssd(str(path))  # fmpy's own reader (validates too)
    conns = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in system.system.connections}
    plant_md = read_model_description(str(fmus / "SmartBeamPlant.fmu"))
    ctrl_md = read_model_description(str(fmus / "SmartBeamController.fmu"))
    n = len([v for v in plant_md.modelVariables if v.name.startswith("w[")])
    for i in range(1, n + 1):
        assert ("plant", f"w[{i}]", "controller", f"y[{i}]") in conns
        assert ("controller", f"u[{i}]", "plant", f"u[{i}]") in conns
        assert ("controller", f"u[{i}]", None, f"u[{i}]") in conns
    for name in ("p_wind", "a_base"):
        assert (None, name, "plant", name) in conns
    top = {c.name: c.kind for c in system.system.connectors}
    assert top["p_wind"] == top["a_base"] == "input"
    plant_outputs = [v.name for v in plant_md.modelVariables if v.causality == "output"]
    for name in plant_outputs:
        assert top[name] == "output" and ("plant", name, None, name) in conns
    assert top["saturation_count"] == "output"
    # Parameter values are the FMUs' start values (the config's and the controller file's).
    comps = {e.name: e for e in system.system.elements}
    for comp, md in (("plant", plant_md), ("controller", ctrl_md)):
        values = {p.name: float(p.value)
                  for p in comps[comp].parameterBindings[0].parameterValues[0].parameters}
        params = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
        assert values == params, comp
    assert comps["plant"].source == "resources/SmartBeamPlant.fmu"
    # Every unit a connector names is defined in ssd:Units.
    defined = {u.get("name") for u in doc.findall("ssd:Units/ssc:Unit", ns)}
    used = {r.get("unit") for r in doc.iter("{%s}Real" % ns["ssc"]) if r.get("unit")}
    assert used and used <= defined


def parameter_set(path, overrides=None):
    """The SSD's own parameter bindings as one fmpy ParameterSet with component-prefixed
    names (what fmpy's simulate_ssp applies between instantiation and initialization)."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd
    out = ParameterSet(name="from the SSD")
    for comp in read_ssd(str(path)).system.elements:
        for binding in comp.parameterBindings:
            for ps in binding.parameterValues:
                for p in ps.parameters:
                    full = f"{comp.name}.{p.name}"
                    q = Parameter(name=full)
                    q.type, q.unit = p.type, p.unit
                    q.value = (overrides or {}).get(full, p.value)
                    out.parameters.append(q)
    return out


def wind_records(tmp_path):
    """`smartbeam wind` at the communication step, and the same record one step late."""
    f = tmp_path / "wind.csv"
    fmu_build.run_smartbeam("wind", "--duration", repr(N * H + 0.1), "--sample-time", repr(H),
                            "--out", str(f))
    data = np.loadtxt(f, delimiter=",", skiprows=1)
    t, speed, pressure = data[:N + 1, 0], data[:N + 1, 1], data[:N + 1, 2]
    late = tmp_path / "wind_late.csv"
    with open(late, "w") as g:
        g.write("time [s],speed [m/s]\n")
        for k in range(N + 1):
            g.write(f"{float(t[k])!r},{float(speed[k - 1]) if k > 0 else 0.0!r}\n")
    return f, late, t, pressure


def native(fmus, wind, out):
    fmu_build.run_smartbeam("cosim", "--plant", str(fmus / "SmartBeamPlant.fmu"),
                            "--controller", str(fmus / "SmartBeamController.fmu"),
                            "--wind", str(wind), "--step", repr(H), "--duration", repr(N * H),
                            "--out", str(out))
    with open(out / "cosim.csv") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_fmpy_ssp_run_matches_the_native_master(ssp, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp
    path, fmus, _ = ssp
    wind, late, t, p = wind_records(tmp_path)

    def p_at(time_s):  # the record held at the communication points (t_k = k h)
        return float(p[min(int(np.floor(time_s / H + 1e-9)), N)])

    res = simulate_ssp(str(path), stop_time=N * H - H / 2, step_size=H,
                       parameter_set=parameter_set(path), input={"p_wind": p_at})
    rows = len(res)
    assert rows == N
    np.testing.assert_allclose(res["time"], t[:rows], rtol=0, atol=1e-12)
    head_late, nat_late = native(fmus, late, tmp_path / "late")
    head, nat = native(fmus, wind, tmp_path / "on time")
    names = [n for n in res.dtype.names
             if n.split("[")[0] in ("w", "psi", "v_sensor", "u") and "." not in n]
    assert len(names) == 4 * 4
    worst_late, worst_on_time = 0.0, 0.0
    for n in names:
        scale = np.max(np.abs(nat_late[:, head_late.index(n)]))
        assert scale > 0, n
        shifted = nat_late[1:rows + 1, head_late.index(n)]
        worst_late = max(worst_late, np.max(np.abs(res[n] - shifted)) / scale)
        worst_on_time = max(worst_on_time,
                            np.max(np.abs(res[n] - nat[1:rows + 1, head.index(n)])) / scale)
    # Same FMUs, the same calls in the same order, the same wind values (the record's
    # pressure column is the native master's p of the same speeds, printed round-trip):
    # identical bits.
    assert worst_late == 0.0, worst_late
    # Without accounting for the late wind the runs visibly differ (the test can fail).
    assert worst_on_time > 1e-4, worst_on_time
    # And the run did something: the wind bent the beam, the controller acted.
    assert np.max(np.abs(res["u[1]"])) > 10.0


def test_parameter_values_reach_the_fmus(ssp):
    """The SSD's u_max binding, changed to 20 V, limits the voltages fmpy records."""
    from fmpy.ssp.simulation import simulate_ssp
    path, _, _ = ssp

    def gust(time_s):
        return 40.0

    kw = dict(stop_time=0.2, step_size=H, input={"p_wind": gust})
    free = simulate_ssp(str(path), parameter_set=parameter_set(path), **kw)
    capped = simulate_ssp(str(path), parameter_set=parameter_set(path, {"controller.u_max": "20"}),
                          **kw)
    assert np.max(np.abs(free["u[1]"])) > 20.0
    assert np.max(np.abs(capped["u[1]"])) <= 20.0
    assert capped["saturation_count"][-1] > 0 and free["saturation_count"][-1] == 0


def test_libcosim_runs_the_exported_ssp_as_the_native_master(exported, tmp_path):
    """OSP libcosim (libcosimpy) loads the archive as exported, applies the SSD's
    parameter bindings, and runs the closed loop with the wind set on the plant's `p_wind`
    by an override manipulator before each step.

    libcosim's fixed-step master exchanges the connections between steps (Jacobi), and
    its observer holds the values after the step: libcosim's sample k is the state at
    t_{k+1}, the native master's row k + 1 (the controller is strictly proper, so the
    Jacobi exchange delivers u on time, as for fmpy). The wind reaches the plant at t_k
    directly (no connection in between), so it is not late here.

    Tolerance: libcosim keeps time as integer nanoseconds and hands the FMUs the
    communication points and step sizes converted from them, which are not the native
    master's t_0 + k h and h bit for bit; each FMU's exact zero-order-hold step over an h
    a few ulps off differs in the last bits, and the lightly damped beam accumulates that
    over the run (measured: 8e-12 of each signal's peak). 1e-9 is far below any modelling
    difference (the late-wind run below differs by 1e-2)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.WARNING)
    path, fmus, _ = exported
    wind, late, _, p = wind_records(tmp_path)
    ex = CosimExecution.from_ssp_file(str(path), step_size=int(round(H * 1e9)))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    assert set(index) == {"plant", "controller"}
    refs = {c: {v.name.decode(): v.reference for v in ex.slave_variables(i)}
            for c, i in index.items()}
    override = CosimManipulator.create_override()
    ex.add_manipulator(override)
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    names = [(c, n) for c in ("plant", "controller") for n in refs[c]
             if n.split("[")[0] in (("w", "psi", "v_sensor") if c == "plant" else ("u",))]
    assert len(names) == 4 * 4
    rows = []
    for k in range(N):
        override.slave_real_values(index["plant"], [refs["plant"]["p_wind"]], [float(p[k])])
        assert ex.step()
        rows.append([observer.last_real_values(index[c], [refs[c][n]])[0] for c, n in names])
    got = np.array(rows)
    head, nat = native(fmus, wind, tmp_path / "native")
    head_late, nat_late = native(fmus, late, tmp_path / "late")
    worst, worst_late = 0.0, 0.0
    for j, (_, n) in enumerate(names):
        scale = np.max(np.abs(nat[:, head.index(n)]))
        assert scale > 0, n
        worst = max(worst, np.max(np.abs(got[:, j] - nat[1:N + 1, head.index(n)])) / scale)
        worst_late = max(worst_late, np.max(np.abs(got[:, j] - nat_late[1:N + 1, head_late.index(n)]))
                         / scale)
    assert worst < 1e-9, worst
    assert worst_late > 1e-4, worst_late  # the comparison can fail
    # The controller runs with the limit of its file (the SSD binds u_max to it).
    assert observer.last_real_values(index["controller"], [refs["controller"]["u_max"]])[0] == 500.0
    assert np.max(np.abs(got[:, [j for j, (c, _) in enumerate(names) if c == "controller"]])) > 10.0
