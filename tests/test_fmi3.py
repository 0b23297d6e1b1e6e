"""The FMI 3.0 FMUs (`smartbeam export plant|controller|all --fmi 3`) from outside, with
fmpy.

Truths used: the FMI 2.0 FMUs exported from the same beam and controller (the FMI 3.0
libraries run the same model code behind the other C API, so the same co-simulation
gives the same bits), the exact solution of model.json's A, B, C, D (scipy expm) for
Model Exchange, and those matrices themselves for the directional derivatives.
"""
from __future__ import annotations

import re
import shutil
import zipfile

import numpy as np
import pytest
import fmpy
from fmpy import read_model_description
from fmpy.util import fmu_info
from fmpy.validation import validate_fmu

import fmu_build
import master

IDS = ("SmartBeamPlant", "SmartBeamController")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """`smartbeam synth`, then `export all` of its controller as FMI 2.0 and as FMI 3.0:
    {"2": {id: path}, "3": {id: path}, "controller": controller.json}."""
    d = tmp_path_factory.mktemp("fmi3")
    fmu_build.run_smartbeam("synth", "--out", str(d / "design"))
    k = d / "design" / "controller.json"
    out = {"controller": k}
    for v in ("2", "3"):
        fmu_build.run_smartbeam("export", "all", "--controller", str(k), "--fmi", v,
                                "--out", str(d / f"fmi{v}"))
        out[v] = {i: d / f"fmi{v}" / f"{i}.fmu" for i in IDS}
    return out


#: (FMI version, platform directories) of each `--fmi` value's archives.
LAYOUT = {"2": ("2.0", ["linux64", "win64"]), "3": ("3.0", ["x86_64-linux", "x86_64-windows"])}


def test_archives_validate_and_declare_interfaces_platforms_and_docs(fmus):
    """Both versions of both FMUs: fmpy validates them, `fmpy dump` lists the version,
    the interface types (Model Exchange and Co-Simulation for the plant) and the
    platforms, the binaries are where the version puts them, and documentation/index.html
    says the version and the interfaces."""
    for v, (version, dirs) in LAYOUT.items():
        for ident, fmu in fmus[v].items():
            assert validate_fmu(str(fmu)) == [], fmu.name
            info = fmu_info(str(fmu))  # what `fmpy dump` prints
            plant = ident == "SmartBeamPlant"
            types = "Model Exchange, Co-Simulation" if plant else "Co-Simulation"
            assert re.search(rf"FMI Version\s+{re.escape(version)}$", info, re.M), info
            assert re.search(rf"FMI Type\s+{types}$", info, re.M), info
            # fmpy names the platforms of both versions linux64, win64
            assert re.search(r"Platforms\s+(.*)", info).group(1).split(", ") == \
                ["linux64", "win64"], info
            with zipfile.ZipFile(fmu) as z:
                binaries = sorted(n for n in z.namelist()
                                  if n.startswith("binaries/") and not n.endswith("/"))
                page = z.read("documentation/index.html").decode()
                so = z.read(f"binaries/{dirs[0]}/{ident}.so")
            assert binaries == [f"binaries/{dirs[0]}/{ident}.so", f"binaries/{dirs[1]}/{ident}.dll"]
            assert f"fmi{v}DoStep".encode() in so and f"fmi{5 - int(v)}DoStep".encode() not in so
            offered = "Co-Simulation, Model Exchange" if plant else "Co-Simulation"
            assert f"<tr><th>FMI version</th><td>{version}</td></tr>" in page
            assert f"<tr><th>interfaces</th><td>{offered}</td></tr>" in page
            assert f"<code>binaries/{dirs[1]}/{ident}.dll</code>" in page
            assert ("instantiation token" if v == "3" else "GUID") in page


def _elements(md) -> dict[str, list]:
    """FMI 2.0 view of a description: element name → the fmpy variable (one entry per
    element of an FMI 3.0 array, `der(x)` as `der(x[k])`)."""
    out = {}
    for v in md.modelVariables:
        if v.causality == "independent":
            continue
        if not v.shape:
            out[v.name] = v
            continue
        for k in range(1, v.shape[0] + 1):
            out[f"der(x[{k}])" if v.name == "der(x)" else f"{v.name}[{k}]"] = v
    return out


def _starts(v) -> list[float] | None:
    return None if v.start is None else [float(s) for s in str(v.start).split()]


def test_variables_are_arrays_with_the_fmi2_units_descriptions_and_starts(fmus):
    arrays = {"SmartBeamPlant": ("w", "psi", "v_sensor", "u", "d", "x"),
              "SmartBeamController": ("y", "u")}
    for ident in IDS:
        md2 = read_model_description(str(fmus["2"][ident]))
        md3 = read_model_description(str(fmus["3"][ident]))
        v3 = {v.name: v for v in md3.modelVariables}
        for name in arrays[ident]:
            n = sum(1 for v in md2.modelVariables if re.fullmatch(rf"{re.escape(name)}\[\d+\]", v.name))
            assert n > 0 and v3[name].shape == (n,), (ident, name, v3[name].shape)
        assert md3.defaultExperiment is not None or md2.defaultExperiment is None
        if md2.defaultExperiment is not None:
            for a in ("startTime", "stopTime", "tolerance", "stepSize"):
                assert getattr(md3.defaultExperiment, a) == getattr(md2.defaultExperiment, a), a
        el3 = _elements(md3)
        assert set(el3) == {v.name for v in md2.modelVariables}, ident
        for v2 in md2.modelVariables:
            v = el3[v2.name]
            k = int(re.search(r"\[(\d+)\]", v2.name).group(1)) if v.shape else 1
            assert (v.causality, v.variability) == (v2.causality, v2.variability), v2.name
            assert v2.description is None or v2.description in v.description, v2.name
            if v.unit != v2.unit:
                # elements of different units (d: forces and moments): the array has
                # none and lists each element's in its description
                assert v.unit is None and re.search(
                    rf"element units: (.*; )?{re.escape(v2.unit)} for [0-9, ]*\b{k}\b",
                    v.description), (v2.name, v.description)
            if v2.start is not None:
                starts = _starts(v)  # one per element, or one for all
                assert float(v2.start) == starts[k - 1 if len(starts) > 1 else 0], v2.name
        # the token fmpy passes is the one the FMU checks: another one is refused
        unz = fmu_build.unzip(fmus["3"][ident], fmus["3"][ident].parent / f"{ident} bad token")
        bad = fmpy.fmi3.FMU3Slave(guid="{00000000-0000-0000-0000-000000000000}",
                                  unzipDirectory=str(unz), modelIdentifier=ident,
                                  instanceName="bad")
        log = []
        with pytest.raises(Exception, match="Failed to instantiate"):
            bad.instantiate(logMessage=lambda _e, _s, _c, m: log.append(m.decode()))
        bad.freeLibrary()
        assert any("instantiationToken" in m for m in log), log
        shutil.rmtree(unz)


def test_cosimulation_loop_equals_the_fmi2_loop_bit_for_bit(fmus):
    """master.run_loop over the FMI 3.0 pair (FMU3Slave) and over the FMI 2.0 pair
    (FMU2Slave): a wind ramp to 200 Pa and u_max = 20 V, so the controller saturates.
    The two libraries of each FMU are the same model code behind two C APIs: every
    output at every communication point must be the same double."""
    md = read_model_description(str(fmus["2"]["SmartBeamController"]))
    h = float(md.defaultExperiment.stepSize)
    n = 300
    ramp = lambda t: 200.0 * min(1.0, t / (100 * h))  # noqa: E731
    recs = {v: master.run_loop(str(fmus[v]["SmartBeamPlant"]), str(fmus[v]["SmartBeamController"]),
                               step=h, n_steps=n, wind=ramp, controller_start={"u_max": 20.0})
            for v in ("2", "3")}
    r2, r3 = recs["2"], recs["3"]
    assert set(r2.plant) == set(r3.plant) and set(r2.controller) == set(r3.controller)
    assert np.array_equal(r2.time, r3.time) and np.array_equal(r2.p_wind, r3.p_wind)
    worst = 0.0
    for src2, src3 in ((r2.plant, r3.plant), (r2.controller, r3.controller)):
        for name in src2:
            worst = max(worst, float(np.max(np.abs(src2[name] - src3[name]))))
            assert np.array_equal(src2[name], src3[name]), name
    print(f"FMI 3.0 vs FMI 2.0 loop: largest difference {worst:.3e}")
    assert r3.controller["saturation_count"][-1] > 0  # the saturation was exercised
    assert np.max(np.abs(r3.matrix(master.indexed("u", r3.controller), "controller"))) == 20.0
    assert np.max(np.abs(r3.plant["w[4]"])) > 1e-6


def test_model_exchange_matches_the_exact_solution(fmus, plant_model):
    names, y, ref = fmu_build.model_exchange_vs_exact(fmus["3"]["SmartBeamPlant"], plant_model,
                                                      **fmu_build.ME_RUN)
    fmu_build.assert_model_exchange_close(plant_model, names, y, ref)


def test_directional_derivatives_are_the_model_matrices(fmus, plant_model, tmp_path):
    a, b, c, d, _i, _o = fmu_build.plant_matrices(plant_model)
    unz = fmu_build.unzip(fmus["3"]["SmartBeamPlant"], tmp_path / "plant")
    jac = fmu_build.directional_jacobian(fmus["3"]["SmartBeamPlant"], unz, plant_model)
    print(f"FMI 3.0 directional derivatives vs model.json: largest difference "
          f"{np.max(np.abs(jac - np.block([[a, b], [c, d]]))):.3e}")
    # the entries of the built matrices, times a unit seed, summed with zeros: exact
    assert np.array_equal(jac, np.block([[a, b], [c, d]]))


def test_windows_dlls_export_only_the_fmi3_api(fmus, tmp_path):
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    assert objdump, "x86_64-w64-mingw32-objdump is needed: scripts/build.sh installs it"
    for fmu in fmus["3"].values():
        size = fmu_build.check_windows_dll(objdump, fmu, "x86_64-windows", "fmi3", 75, tmp_path)
        print(f"{fmu.name} x86_64-windows DLL: {size} bytes")


def test_platform_choice_and_ssp_refusal(fmus, tmp_path):
    k = str(fmus["controller"])
    fmu_build.run_smartbeam("export", "controller", "--controller", k, "--fmi", "3",
                            "--platform", "linux64", "--out", str(tmp_path))
    with zipfile.ZipFile(tmp_path / "SmartBeamController.fmu") as z:
        assert [n for n in z.namelist() if n.startswith("binaries/") and not n.endswith("/")] \
            == ["binaries/x86_64-linux/SmartBeamController.so"]
    with pytest.raises(RuntimeError, match="packs FMI 2.0 FMUs only"):
        fmu_build.run_smartbeam("export", "ssp", "--controller", k, "--fmi", "3",
                                "--out", str(tmp_path / "ssp"))
    assert not (tmp_path / "ssp").exists()


def test_native_cosim_of_the_fmi3_pair_writes_the_fmi2_pairs_csv(fmus, tmp_path):
    """`smartbeam cosim` loads each archive with the importer of its fmiVersion and wires
    the FMI 3.0 arrays by their 2.0 scalar names: the 3.0 pair, the 2.0 pair and both
    mixed pairs, exported from the same config and controller, run the same model code
    below the ABI, so their cosim.csv (shortest round-trip numbers) must be the same text,
    that is the same bits. Wind and u_max = 20 V make the controller saturate."""
    fmu_build.run_smartbeam("wind", "--duration", "0.5", "--out", str(tmp_path / "w.csv"))
    csv = {}
    for p, c in (("2", "2"), ("3", "3"), ("2", "3"), ("3", "2")):
        out = tmp_path / f"p{p}c{c}"
        fmu_build.run_smartbeam("cosim", "--plant", str(fmus[p]["SmartBeamPlant"]),
                                "--controller", str(fmus[c]["SmartBeamController"]),
                                "--wind", str(tmp_path / "w.csv"), "--duration", "0.3",
                                "--controller-set", "u_max=20", "--out", str(out))
        csv[p, c] = (out / "cosim.csv").read_text()
    ref = csv["2", "2"]
    data = np.loadtxt(tmp_path / "p2c2" / "cosim.csv", delimiter=",", skiprows=1)
    header = ref.splitlines()[0].split(",")
    assert data.shape == (301, len(header))
    assert np.max(np.abs(data[:, header.index("u[1]")])) == 20.0  # saturated
    assert np.max(np.abs(data[:, header.index("saturation_count")])) > 0
    for pair, text in csv.items():
        assert text == ref, f"plant FMI {pair[0]}.0 + controller FMI {pair[1]}.0"
    worst = float(np.max(np.abs(np.loadtxt(tmp_path / "p3c3" / "cosim.csv", delimiter=",",
                                           skiprows=1) - data)))
    print(f"native cosim, FMI 3.0 pair vs FMI 2.0 pair: largest difference {worst:.3e}")
    assert worst == 0.0
