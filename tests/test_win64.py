"""The Windows binaries of both FMUs, FMI 2.0 and FMI 3.0, behave exactly like the Linux ones.

One C master per FMI version (tests/harness/fmi2_master.c, fmi3_master.c; their shared
scaffolding in master_common.h) is compiled twice from the same source: with gcc for
Linux, and with mingw-w64 for Windows, run under wine64. Both load the FMU binaries from
the same unpacked `.fmu` archives as the installed tool exports them (binaries/linux64
and binaries/win64 for 2.0, binaries/x86_64-linux and binaries/x86_64-windows for 3.0),
run the same scripts of FMI calls and print every status, the number of log messages of
each call and every value. The FMI 3.0 scripts: Co-Simulation of the plant and of the
closed loop through the arrays (fmi3SetFloat64/GetFloat64, fmi3DoStep), and the plant's
Model Exchange (fmi3InstantiateModelExchange, states, derivatives, outputs,
directional derivatives). The
independent truth for the DLLs is the Linux library's run of the same sequence: the
statuses and log counts must be equal, the numbers equal to <= 1e-12 relative (the
measured difference is 0: the same Rust code, IEEE-754 arithmetic without fused
operations, no libm calls on these paths).

The Windows master passes resource locations in the forms Windows importers use:
`file:///C:/...`, `file:/C:/...` and `file://localhost/C:/...`, percent-encoded, into a
directory whose name has a space. Under wine, drive C: is `$WINEPREFIX/drive_c`.

Also here: the DLLs' export and import tables (objdump -p), fmpy validate and fmpy info
on archives carrying both platforms, the FMI 2.0 rules for the binaries directory, and
a bounded fuzz run of the DLLs with the Linux run as its oracle.
"""
from __future__ import annotations

import math
import os
import pathlib
import re
import shutil
import subprocess
import urllib.parse
import zipfile

import pytest

import fmu_build
from fmu_build import ROOT

HARNESS = ROOT / "tests" / "harness"
#: Relative tolerance of the Windows-vs-Linux comparison (same code, same arithmetic).
RTOL = 1e-12
PLATFORMS = ("linux64", "win64")
STEPS = 400
H = 1e-3


def _need(tool: str) -> str:
    path = shutil.which(tool)
    assert path, (f"{tool} is needed for the win64 tests: scripts/build.sh installs the "
                  "Windows toolchain, the test command installs wine")
    return path


@pytest.fixture(scope="module")
def wine_env(tmp_path_factory) -> dict[str, str]:
    """The environment of wine: a prefix of its own under target/ (kept between runs:
    creating one takes ~10 s), no Mono/Gecko installers, no debug output."""
    _need("wine")
    prefix = ROOT / "target" / "wine-prefix"
    prefix.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, WINEPREFIX=str(prefix), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    # Create or update the prefix before the first test program runs in it, and wait
    # until wine has finished setting it up.
    subprocess.run([_need("wineboot"), "--init"], env=env, capture_output=True, timeout=300)
    subprocess.run([_need("wineserver"), "--wait"], env=env, capture_output=True, timeout=300)
    return env


@pytest.fixture(scope="module")
def harness(wine_env, tmp_path_factory) -> pathlib.Path:
    """The directory the C masters are compiled into, with the test-only
    bcryptprimitives.dll beside them when wine lacks it (Wine 8; Windows 10+ has it)."""
    out = tmp_path_factory.mktemp("harness")
    system32 = pathlib.Path(wine_env["WINEPREFIX"]) / "drive_c" / "windows" / "system32"
    if not (system32 / "bcryptprimitives.dll").exists():
        subprocess.run([_need("x86_64-w64-mingw32-gcc"), "-shared", "-O1", "-o",
                        str(out / "bcryptprimitives.dll"),
                        str(HARNESS / "bcryptprimitives_shim.c"), "-ladvapi32"], check=True)
    return out


def _compile_master(harness: pathlib.Path, name: str) -> dict[str, list[str]]:
    """tests/harness/NAME.c compiled with gcc and with mingw-w64: the command that runs
    it on each platform."""
    src = HARNESS / f"{name}.c"
    linux = harness / name
    subprocess.run([_need("gcc"), "-std=c99", "-O1", "-Wall", "-Werror", "-o", str(linux),
                    str(src), "-ldl", "-lm"], check=True)
    win = harness / f"{name}.exe"
    subprocess.run([_need("x86_64-w64-mingw32-gcc"), "-std=c99", "-O1", "-Wall", "-Werror",
                    "-D__USE_MINGW_ANSI_STDIO=1", "-o", str(win), str(src)], check=True)
    return {"linux64": [str(linux)], "win64": [_need("wine"), str(win)]}


@pytest.fixture(scope="module")
def masters(harness) -> dict[str, list[str]]:
    """The FMI 2.0 master on each platform."""
    return _compile_master(harness, "fmi2_master")


@pytest.fixture(scope="module")
def masters3(harness) -> dict[str, list[str]]:
    """The FMI 3.0 master on each platform."""
    return _compile_master(harness, "fmi3_master")


def _export(d: pathlib.Path, fmi: str) -> dict[str, pathlib.Path]:
    """Plant and (synthesized) controller FMUs of FMI version `fmi`, exported with both
    platforms' binaries into d."""
    fmu_build.run_smartbeam("synth", "--out", str(d / "design"))
    fmu_build.run_smartbeam("export", "all", "--controller", str(d / "design" / "controller.json"),
                            "--fmi", fmi, "--out", str(d))
    return {"plant": d / "SmartBeamPlant.fmu", "controller": d / "SmartBeamController.fmu"}


def _unpack(fmus: dict[str, pathlib.Path], base: pathlib.Path) -> dict[str, pathlib.Path]:
    """The archives unpacked below `base` (a directory under wine's drive C:)."""
    shutil.rmtree(base, ignore_errors=True)
    out = {}
    for name, fmu in fmus.items():
        with zipfile.ZipFile(fmu) as z:
            z.extractall(base / name)
        out[name] = base / name
    return out


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[str, pathlib.Path]:
    return _export(tmp_path_factory.mktemp("win64 fmus"), "2")


@pytest.fixture(scope="module")
def unpacked(fmus, wine_env) -> dict[str, pathlib.Path]:
    """The FMI 2.0 archives unpacked below wine's drive C:, in a directory with a space."""
    return _unpack(fmus, pathlib.Path(wine_env["WINEPREFIX"]) / "drive_c" / "smartbeam tests")


@pytest.fixture(scope="module")
def unpacked3(tmp_path_factory, wine_env) -> dict[str, pathlib.Path]:
    """The FMI 3.0 archives (`export all --fmi 3`), unpacked the same way."""
    return _unpack(_export(tmp_path_factory.mktemp("fmi3 fmus"), "3"),
                   pathlib.Path(wine_env["WINEPREFIX"]) / "drive_c" / "smartbeam tests 3")


#: The binaries directory of each FMI version (FMI 3.0 names platform tuples).
BINARIES = {"2.0": {"linux64": "linux64", "win64": "win64"},
            "3.0": {"linux64": "x86_64-linux", "win64": "x86_64-windows"}}


class Fmu:
    """What a script needs of one unpacked FMU: identifier, GUID / instantiation token,
    value references (and, FMI 3.0, each variable's number of elements)."""

    def __init__(self, path: pathlib.Path):
        from fmpy import read_model_description
        md = read_model_description(str(path))
        self.path = path
        self.version = md.fmiVersion
        self.id = md.coSimulation.modelIdentifier
        self.guid = md.guid
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.size = {v.name: (getattr(v, "shape", None) or (1,))[0] for v in md.modelVariables}
        self.outputs = [v for v in md.modelVariables if v.causality == "output"]

    def load(self, slot: int, platform: str) -> str:
        d = self.path / "binaries" / BINARIES[self.version][platform]
        return f"load {slot} {self.id} {_windows_path(d) if platform == 'win64' else d}"

    def inst(self, slot: int, platform: str, uri_form: int = 0) -> str:
        return f"inst {slot} {self.id}{slot} {self.guid} {_resource_uri(self.path, platform, uri_form)}"

    def inst3(self, kind: str, slot: int, platform: str) -> str:
        """fmi3Instantiate`kind` (`cs` or `me`) with the resource directory as FMI 3.0
        passes it: a native path ending in a separator."""
        res = self.path / "resources"
        path = _windows_path(res) + "\\" if platform == "win64" else f"{res}/"
        return f"{kind} {slot} {self.id}{slot} {self.guid} {path}"

    def real_outputs(self) -> list[int]:
        return [v.valueReference for v in self.outputs if v.type in ("Real", "Float64")]

    def floats(self, names: list[str]) -> str:
        """`N VR... M` of the variables `names` for getf (M: all their elements)."""
        return f"{len(names)} {' '.join(str(self.vr[n]) for n in names)} " \
               f"{sum(self.size[n] for n in names)}"


def _windows_path(p: pathlib.Path) -> str:
    """The path under wine's drive C: of `p` (which lies below drive_c)."""
    parts = p.parts
    i = parts.index("drive_c")
    return "C:\\" + "\\".join(parts[i + 1:])


def _resource_uri(fmu_dir: pathlib.Path, platform: str, form: int) -> str:
    res = fmu_dir / "resources"
    if platform == "linux64":
        return "file://" + urllib.parse.quote(str(res))
    win = _windows_path(res).replace("\\", "/")
    quoted = urllib.parse.quote(win, safe="/:")
    return ["file:///" + quoted, "file:/" + quoted, "file://localhost/" + quoted][form % 3]


def _run(masters, platform: str, script: list[str], tmp: pathlib.Path, env) -> list[str]:
    path = tmp / f"script-{platform}.txt"
    path.write_text("\n".join(script) + "\n")
    # The current directory is the master's: the FMU DLL is loaded with
    # LOAD_WITH_ALTERED_SEARCH_PATH (its own directory first, as FMI importers do), and
    # under wine the test-only bcryptprimitives.dll beside the master is found there.
    r = subprocess.run([*masters[platform], str(path)], capture_output=True, text=True,
                       env=env, timeout=600, cwd=pathlib.Path(masters[platform][-1]).parent)
    assert r.returncode == 0, f"{platform} master failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    lines = r.stdout.splitlines()
    assert lines and lines[-1] == "END", f"{platform}: master did not finish:\n{r.stdout[-3000:]}"
    return lines


def _both(masters, wine_env, tmp, script_for) -> tuple[list[str], list[str], float]:
    """Runs `script_for(platform)` on both platforms; returns the non-log lines of each
    and the largest relative difference of their numbers, after checking that everything
    but the numbers is identical."""
    out = {p: [ln for ln in _run(masters, p, script_for(p), tmp, wine_env)
               if not ln.startswith("LOG ")] for p in PLATFORMS}
    lin, win = out["linux64"], out["win64"]
    assert len(lin) == len(win)
    worst = 0.0
    for a, b in zip(lin, win):
        ta, tb = a.split(), b.split()
        assert len(ta) == len(tb), f"linux64: {a}\nwin64:   {b}"
        for x, y in zip(ta, tb):
            if x == y:
                continue
            fx, fy = float(x), float(y)  # anything but a number must be equal
            worst = max(worst, abs(fx - fy) / max(abs(fx), abs(fy)))
    assert worst <= RTOL, f"Windows and Linux differ by {worst:.3e} relative"
    return lin, win, worst


def _values(lines: list[str], tag: str) -> list[list[float]]:
    """The values of the output lines of command `tag` that reported fmi2OK."""
    rows = []
    for ln in lines:
        t = ln.split()
        if len(t) > 3 and t[1] == tag and t[2] == "0":
            rows.append([float(x) for x in t[4:]])
    return rows


def _statuses(lines: list[str]) -> list[tuple[str, int]]:
    return [(t[1], int(t[2])) for t in map(str.split, lines)
            if len(t) > 2 and t[2].lstrip("-").isdigit()]


def test_dlls_export_only_the_fmi_api_and_import_only_system_dlls(fmus, tmp_path):
    objdump = _need("x86_64-w64-mingw32-objdump")
    for fmu in fmus.values():
        # the 34 common and Co-Simulation functions and the 10 of Model Exchange
        fmu_build.check_windows_dll(objdump, fmu, "win64", "fmi2", 44, tmp_path)


def test_fmpy_validates_and_lists_both_platforms(fmus):
    from fmpy import supported_platforms
    from fmpy.util import fmu_info
    from fmpy.validation import validate_fmu
    for fmu in fmus.values():
        assert validate_fmu(str(fmu)) == [], fmu.name
        info = fmu_info(str(fmu))  # what `fmpy info` prints
        platforms = re.search(r"Platforms\s+(.*)", info).group(1).split(", ")
        assert sorted(platforms) == ["linux64", "win64"], info
        assert sorted(supported_platforms(str(fmu))) == ["linux64", "win64"]


def test_binaries_directory_follows_the_fmi_layout(fmus):
    """FMI 2.0 §2.3 (and the compliance checker's rules): binaries/<platform>/ holds
    <modelIdentifier>.<ext> for each platform, nothing but the known platform names,
    and the library name is the model identifier."""
    for fmu in fmus.values():
        from fmpy import read_model_description
        ident = read_model_description(str(fmu)).coSimulation.modelIdentifier
        with zipfile.ZipFile(fmu) as z:
            files = sorted(n for n in z.namelist() if n.startswith("binaries/") and not n.endswith("/"))
            dirs = sorted(n for n in z.namelist() if n.startswith("binaries/") and n.endswith("/"))
            assert files == [f"binaries/linux64/{ident}.so", f"binaries/win64/{ident}.dll"]
            assert dirs == ["binaries/", "binaries/linux64/", "binaries/win64/"]
            assert z.read(files[0])[:4] == b"\x7fELF" and z.read(files[1])[:2] == b"MZ"


def _wind_ramp(k: int) -> str:
    """The wind pressure [Pa] of step k: 0, from step STEPS/4 a ramp to 50 over 100 steps."""
    return repr(min(1.0, max(0, k - STEPS // 4) / 100) * 50.0)


def _plant_script(plant: Fmu, platform: str) -> list[str]:
    """Voltage step on every actuator, then a wind pressure ramp, then a state rollback
    through serialization: every Real output after every step."""
    vr = plant.vr
    us = [vr[n] for n in vr if n.startswith("u[")]
    outs = plant.real_outputs()
    s = [plant.load(0, platform), plant.inst(0, platform, 0), "setup 0 0 -", "enter 0", "exit 0",
         f"setr 0 {len(us)} {' '.join(map(str, us))} {' '.join(['100'] * len(us))}"]
    t = 0.0
    for k in range(STEPS):
        if k >= STEPS // 4:
            s.append(f"setr 0 1 {vr['p_wind']} {_wind_ramp(k)}")
        if k == STEPS // 2:
            s += ["getstate 0 0", "ser 0 0", "freestate 0 0"]
        s.append(f"step 0 {t!r} {H!r}")
        s.append(f"getr 0 {len(outs)} {' '.join(map(str, outs))}")
        t = (k + 1) * H
    # roll back to the middle through the serialized state and repeat the second half
    s += ["deser 0 0", "setstate 0 0", "freestate 0 0"]
    for k in range(STEPS // 2, STEPS):
        s.append(f"setr 0 1 {vr['p_wind']} {_wind_ramp(k)}")
        s.append(f"step 0 {k * H!r} {H!r}")
        s.append(f"getr 0 {len(outs)} {' '.join(map(str, outs))}")
    s += ["term 0", "free 0"]
    return s


def test_plant_voltage_step_wind_ramp_and_state_restore(masters, unpacked, wine_env, tmp_path):
    plant = Fmu(unpacked["plant"])
    lin, win, worst = _both(masters, wine_env, tmp_path, lambda p: _plant_script(plant, p))
    assert worst == 0.0, f"measured Windows-vs-Linux difference: {worst:.3e}"
    assert all(st == 0 for _, st in _statuses(lin)), [x for x in _statuses(lin) if x[1]]
    rows = _values(win, "getr")
    assert len(rows) == STEPS + STEPS // 2
    tip = plant.real_outputs().index(plant.vr[f"w[{sum(1 for n in plant.vr if n.startswith('w['))}]"])
    # the voltage step moves the tip; the restored second half repeats the first run
    assert abs(rows[STEPS // 4 - 1][tip]) > 0
    assert rows[STEPS:] == rows[STEPS // 2:STEPS]


def _closed_loop_script(plant: Fmu, ctrl: Fmu, platform: str, u_max: float) -> list[str]:
    """Plant and controller coupled as the native master couples them (plant w[i] ->
    controller y[i], controller u[i] -> plant u[i]), a strong wind step, the
    controller's u_max lowered until it saturates."""
    pv, cv = plant.vr, ctrl.vr
    ys = sorted((n for n in cv if n.startswith("y[")), key=lambda n: int(n[2:-1]))
    us = sorted((n for n in cv if n.startswith("u[")), key=lambda n: int(n[2:-1]))
    s = [plant.load(0, platform), ctrl.load(1, platform),
         plant.inst(0, platform, 1), ctrl.inst(1, platform, 2),
         "setup 0 0 -", "setup 1 0 -", "enter 0", "enter 1",
         f"setr 1 1 {cv['u_max']} {u_max!r}", "exit 0", "exit 1",
         f"setr 0 1 {pv['p_wind']} 400.0"]
    sat = [v.valueReference for v in ctrl.outputs if v.type == "Integer"]
    assert sat, "the controller FMU declares no saturation count"
    outs = plant.real_outputs()
    for step in range(STEPS):
        for y in ys:
            s.append(f"copy 0 {pv['w' + y[1:]]} 1 {cv[y]}")
        for u in us:
            s.append(f"copy 1 {cv[u]} 0 {pv[u]}")
        s.append(f"step 0 {step * H!r} {H!r}")
        s.append(f"step 1 {step * H!r} {H!r}")
        s.append(f"getr 0 {len(outs)} {' '.join(map(str, outs))}")
        s.append(f"geti 1 {len(sat)} {' '.join(map(str, sat))}")
    s += ["term 0", "term 1", "free 0", "free 1"]
    return s


def test_closed_loop_with_saturation(masters, unpacked, wine_env, tmp_path):
    plant, ctrl = Fmu(unpacked["plant"]), Fmu(unpacked["controller"])
    lin, win, worst = _both(masters, wine_env, tmp_path,
                            lambda p: _closed_loop_script(plant, ctrl, p, u_max=20.0))
    assert worst == 0.0, f"measured Windows-vs-Linux difference: {worst:.3e}"
    assert all(st == 0 for _, st in _statuses(lin)), [x for x in _statuses(lin) if x[1]]
    counts = [int(r[0]) for r in _values(win, "geti")]
    assert len(counts) == STEPS
    assert counts[-1] > 0, "the controller never saturated"
    # saturated voltages reach the plant: some copied u equals +-u_max exactly
    copied_u = [float(t[4]) for t in map(str.split, win) if len(t) > 4 and t[1] == "copy"]
    assert any(abs(abs(u) - 20.0) == 0.0 for u in copied_u)


#: Misuse cases: (what, calls before the probe, the probe, whether it must be refused).
#: Each runs on a fresh, initialized instance: after fmi2Error an FMU is in its Error
#: state and refuses everything but the state-restoring calls (FMI 2.0 §2.1.3).
MISUSE = [
    ("NULL instance, get", [], "getr null 1 {w1}", True),
    ("NULL instance, step", [], "step null 0 0.001", True),
    ("wrong value reference, get", [], "getr 0 1 123456", True),
    ("wrong value reference, set", [], "setr 0 1 123456 1.0", True),
    ("nvr = 0, get", [], "getr 0 0", False),
    ("nvr = 0, set", [], "setr 0 0", False),
    ("NaN input", [], "setr 0 1 {p_wind} nan", True),
    ("infinite input", [], "setr 0 1 {p_wind} -inf", True),
    # Every mode has decayed after 1e300 s: the plant's closed-form modal step gives
    # the exact (static) state, so the step is valid; an infinite one is not.
    ("huge step", [], "step 0 0 1e300", False),
    ("infinite step", [], "step 0 0 inf", True),
    ("negative step", [], "step 0 0 -1", True),
    ("wrong communication point", [], "step 0 5 0.001", True),
    ("corrupted state", ["getstate 0 0", "ser 0 0", "corrupt 0 40"], "deser 0 0", True),
    ("truncated state", ["getstate 0 1", "ser 0 1", "truncate 1 10"], "deser 0 1", True),
    ("a valid step after all that", [], "step 0 0 0.001", False),
]


def _misuse_script(plant: Fmu, platform: str) -> tuple[list[str], list[int]]:
    """The script of every misuse case and the line number of each case's probe."""
    names = {"w1": plant.vr["w[1]"], "p_wind": plant.vr["p_wind"]}
    s, probes = [plant.load(0, platform)], []
    for _, before, probe, _ in MISUSE:
        s += [plant.inst(0, platform, len(probes)), "setup 0 0 -", "enter 0", "exit 0"]
        s += before
        s.append(probe.format(**names))
        probes.append(len(s))
        s.append("free 0")
    return s, probes


def test_misuse_gives_the_same_status_and_a_log_message(masters, unpacked, wine_env, tmp_path):
    plant = Fmu(unpacked["plant"])
    runs = {p: _run(masters, p, _misuse_script(plant, p)[0], tmp_path, wine_env)
            for p in PLATFORMS}
    lin = [ln for ln in runs["linux64"] if not ln.startswith("LOG ")]
    win = [ln for ln in runs["win64"] if not ln.startswith("LOG ")]
    assert lin == win, "the DLL's statuses or log counts differ from the Linux library's"
    by_line = {int(t[0]): t for t in map(str.split, win) if t[0].isdigit()}
    _, probes = _misuse_script(plant, "win64")
    for (what, _, _, refused), n in zip(MISUSE, probes):
        status, logs = int(by_line[n][2]), int(by_line[n][3].split("=")[1])
        if refused:
            assert status == 3, f"{what}: status {status}, expected fmi2Error"
            if "NULL" not in what:  # no instance, no logger to call
                assert logs >= 1, f"{what}: fmi2Error without a log message"
        else:
            assert status == 0, f"{what}: status {status}, expected fmi2OK"
    assert not any("NONFINITE" in ln for ln in win)


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_bounded_fuzz_run_matches_linux(masters, unpacked, wine_env, tmp_path, which):
    """Seeded random FMI calls on the DLL under wine (2 x 1500 per FMU): no crash, no
    fmi2OK with a non-finite output, no fmi2Error without a log message, and the same
    statuses and numbers as the Linux library given the same calls."""
    fmu = Fmu(unpacked[which])
    vrs = sorted(fmu.vr.values())

    def script(p):
        s = [fmu.load(0, p)]
        for seed in (1, 2):
            s += [fmu.inst(0, p, seed), "setup 0 0 -", "enter 0", "exit 0",
                  f"fuzz 0 {seed} 1500 0 {len(vrs)} {' '.join(map(str, vrs))}", "free 0"]
        return s

    lin, win, worst = _both(masters, wine_env, tmp_path, script)
    fuzz = [t for t in map(str.split, win) if len(t) > 1 and t[1].startswith("fuzz-")]
    assert len(fuzz) == 3000
    assert not any("NONFINITE-OK" in t for t in fuzz)
    statuses = [int(t[3]) for t in fuzz]
    assert 4 not in statuses, "fmi2Fatal in the fuzz run"
    assert statuses.count(0) > 300 and statuses.count(3) > 100, "the fuzz run explored too little"
    for t in fuzz:
        if t[3] == "3":
            assert int(t[4].split("=")[1]) >= 1, f"fmi2Error without a log message: {t}"


# ------------------------------------------------------------------ FMI 3.0


def _plant_script3(plant: Fmu, platform: str) -> list[str]:
    """FMI 3.0 Co-Simulation of the plant: a voltage step on the `u` array, then a wind
    pressure ramp, every Float64 output array after every step."""
    outs = [v.name for v in plant.outputs if v.type == "Float64"]
    n_u = plant.size["u"]
    s = [plant.load(0, platform), plant.inst3("cs", 0, platform), "enter 0 0", "exit 0",
         f"setf 0 1 {plant.vr['u']} {n_u} {' '.join(['100'] * n_u)}"]
    for k in range(STEPS):
        s.append(f"setf 0 1 {plant.vr['p_wind']} 1 {_wind_ramp(k)}")
        s.append(f"step 0 {k * H!r} {H!r}")
        s.append(f"getf 0 {plant.floats(outs)}")
    s += ["term 0", "free 0"]
    return s


def test_fmi3_plant_cosimulation_matches_linux(masters3, unpacked3, wine_env, tmp_path):
    """The plant's x86_64-windows DLL under wine: the Linux library's statuses and bits."""
    plant = Fmu(unpacked3["plant"])
    assert plant.version == "3.0"
    lin, win, worst = _both(masters3, wine_env, tmp_path, lambda p: _plant_script3(plant, p))
    assert worst == 0.0, f"measured Windows-vs-Linux difference: {worst:.3e}"
    assert all(st == 0 for _, st in _statuses(lin)), [x for x in _statuses(lin) if x[1]]
    rows = _values(win, "getf")
    assert len(rows) == STEPS
    tip = plant.size["w"] - 1  # the first output array is w: its last element
    assert [v.name for v in plant.outputs][0] == "w"
    assert abs(rows[STEPS // 4 - 1][tip]) > 0 and rows[-1][tip] != rows[STEPS // 4 - 1][tip]


def _closed_loop_script3(plant: Fmu, ctrl: Fmu, platform: str, u_max: float) -> list[str]:
    """The closed loop of _closed_loop_script through the FMI 3.0 arrays: plant `w` ->
    controller `y`, controller `u` -> plant `u`, a strong wind, a saturating u_max."""
    pv, cv = plant.vr, ctrl.vr
    s = [plant.load(0, platform), ctrl.load(1, platform),
         plant.inst3("cs", 0, platform), ctrl.inst3("cs", 1, platform),
         "enter 0 0", "enter 1 0", f"setf 1 1 {cv['u_max']} 1 {u_max!r}", "exit 0", "exit 1",
         f"setf 0 1 {pv['p_wind']} 1 400.0"]
    sat = [v for v in ctrl.outputs if v.type == "Int32"]
    assert len(sat) == 1, "the controller FMU declares no Int32 saturation count"
    outs = [v.name for v in plant.outputs if v.type == "Float64"]
    for k in range(STEPS):
        s.append(f"copy 0 {pv['w']} {plant.size['w']} 1 {cv['y']}")
        s.append(f"copy 1 {cv['u']} {ctrl.size['u']} 0 {pv['u']}")
        s.append(f"step 0 {k * H!r} {H!r}")
        s.append(f"step 1 {k * H!r} {H!r}")
        s.append(f"getf 0 {plant.floats(outs)}")
        s.append(f"geti 1 1 {sat[0].valueReference} 1")
    s += ["term 0", "term 1", "free 0", "free 1"]
    return s


def test_fmi3_closed_loop_with_saturation_matches_linux(masters3, unpacked3, wine_env, tmp_path):
    """Both FMI 3.0 DLLs coupled under wine: the Linux libraries' statuses and bits, the
    controller saturating."""
    plant, ctrl = Fmu(unpacked3["plant"]), Fmu(unpacked3["controller"])
    lin, win, worst = _both(masters3, wine_env, tmp_path,
                            lambda p: _closed_loop_script3(plant, ctrl, p, u_max=20.0))
    assert worst == 0.0, f"measured Windows-vs-Linux difference: {worst:.3e}"
    assert all(st == 0 for _, st in _statuses(lin)), [x for x in _statuses(lin) if x[1]]
    counts = [int(r[0]) for r in _values(win, "geti")]
    assert len(counts) == STEPS and counts[-1] > 0, "the controller never saturated"
    # saturated voltages reach the plant: some copied value is ±u_max exactly
    copied = [float(x) for t in map(str.split, win) if len(t) > 4 and t[1] == "copy"
              for x in t[4:]]
    assert any(abs(v) == 20.0 for v in copied)


def _model_exchange_script3(plant: Fmu, platform: str, points: int) -> list[str]:
    """FMI 3.0 Model Exchange of the plant: instantiate, initialize with 100 V on the
    actuators, the event iteration, continuous-time mode; then at `points` times a state
    vector and inputs set, the state derivatives and every Float64 output read; and the
    directional derivatives of ẋ and base_shear for unit seeds on x and a_base."""
    vr = plant.vr
    n_u, nx = plant.size["u"], plant.size["x"]
    outs = [v.name for v in plant.outputs if v.type == "Float64"]
    s = [plant.load(0, platform), plant.inst3("me", 0, platform),
         f"setf 0 1 {vr['u']} {n_u} {' '.join(['100'] * n_u)}", "enter 0 0", "exit 0",
         "update 0", "cont 0", "nx 0"]
    for k in range(points):
        x = [repr(1e-3 * math.sin(0.7 * k + 1.3 * j)) for j in range(nx)]
        s += [f"time 0 {k * H!r}", f"setx 0 {nx} {' '.join(x)}",
              f"setf 0 2 {vr['p_wind']} {vr['a_base']} 2 {_wind_ramp(k)} {math.cos(0.3 * k)!r}",
              f"getdx 0 {nx}", f"getx 0 {nx}", f"getf 0 {plant.floats(outs)}", "done 0"]
    for j in range(nx + 1):
        seed = ["0"] * (nx + 1)
        seed[j] = "1"
        s.append(f"dd 0 2 {vr['der(x)']} {vr['base_shear']} 2 {vr['x']} {vr['a_base']} "
                 f"{nx + 1} {' '.join(seed)} {nx + 1}")
    s += ["term 0", "free 0"]
    return s


def test_fmi3_plant_model_exchange_matches_linux(masters3, unpacked3, wine_env, tmp_path):
    """The plant's Model Exchange interface of the DLL under wine against the Linux
    library: the same derivatives, outputs and directional derivatives, bit for bit.
    The directional derivative of ẋ w.r.t. x is A: its lower-left block is −M⁻¹K, so a
    unit seed on the first deflection gives a nonzero column."""
    plant = Fmu(unpacked3["plant"])
    nx = plant.size["x"]
    lin, win, worst = _both(masters3, wine_env, tmp_path,
                            lambda p: _model_exchange_script3(plant, p, points=50))
    assert worst == 0.0, f"measured Windows-vs-Linux difference: {worst:.3e}"
    assert all(st == 0 for _, st in _statuses(lin)), [x for x in _statuses(lin) if x[1]]
    assert _values(win, "nx") == [[float(nx)]]
    dx, x = _values(win, "getdx"), _values(win, "getx")
    assert len(dx) == 50 and all(len(r) == nx for r in dx)
    # the states read back are the ones set; the derivatives' upper half is the velocities
    assert x[7] == [float(repr(1e-3 * math.sin(0.7 * 7 + 1.3 * j))) for j in range(nx)]
    assert dx[7][:nx // 2] == x[7][nx // 2:]
    dd = _values(win, "dd")
    assert len(dd) == nx + 1 and any(v != 0.0 for v in dd[0][nx // 2:nx])
