"""Shared helpers for the fmpy-driven tests: install and run the `smartbeam` binary, export
FMUs, load model.json, an independent exact-ZOH reference, and an FMU2Slave wrapper
that captures the FMU's log lines through the FMI logger callback.

Other test modules import from here (``from fmu_build import ...``).
"""
from __future__ import annotations

import ctypes
import json
import os
import pathlib
import re
import shutil
import subprocess
import zipfile

import numpy as np
import scipy.linalg

ROOT = pathlib.Path(__file__).resolve().parent.parent


_INSTALLED: pathlib.Path | None = None


def install_prefix() -> pathlib.Path:
    """A prefix with smartbeam installed by `scripts/install.sh PREFIX`: $SMARTBEAM_TEST_PREFIX
    when set (scripts/test.sh installs there before pytest starts), else a temporary prefix
    installed once per test session and removed at exit. The install reuses the build of
    scripts/build.sh, so it takes about a second when the build is fresh."""
    global _INSTALLED
    if _INSTALLED is None and os.environ.get("SMARTBEAM_TEST_PREFIX"):
        _INSTALLED = pathlib.Path(os.environ["SMARTBEAM_TEST_PREFIX"])
    if _INSTALLED is None:
        import atexit
        import tempfile
        prefix = pathlib.Path(tempfile.mkdtemp(prefix="smartbeam-test-prefix-"))
        atexit.register(shutil.rmtree, prefix, ignore_errors=True)
        r = subprocess.run(["bash", str(ROOT / "scripts" / "install.sh"), str(prefix)],
                           capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"scripts/install.sh failed ({r.returncode}):\n{r.stderr}")
        _INSTALLED = prefix
    return _INSTALLED


def smartbeam_bin() -> pathlib.Path:
    """The `smartbeam` binary under test: $SMARTBEAM_BIN if set, else the one installed into
    a temporary prefix (the path users take)."""
    if "SMARTBEAM_BIN" in os.environ:
        return pathlib.Path(os.environ["SMARTBEAM_BIN"])
    return install_prefix() / "bin" / "smartbeam"


def run_smartbeam(*args: str, cwd: pathlib.Path | None = None) -> subprocess.CompletedProcess:
    """Runs `smartbeam ARGS`, raising with its stderr on failure."""
    r = subprocess.run([str(smartbeam_bin()), *args], capture_output=True, text=True,
                       cwd=cwd or ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"smartbeam {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")
    return r


def export_plant(out_dir: pathlib.Path, config: pathlib.Path | None = None) -> pathlib.Path:
    """`smartbeam export plant [--config C] --out DIR` → DIR/SmartBeamPlant.fmu."""
    args = ["export", "plant", "--out", str(out_dir)]
    if config is not None:
        args += ["--config", str(config)]
    run_smartbeam(*args)
    fmu = out_dir / "SmartBeamPlant.fmu"
    assert fmu.exists()
    return fmu


def model_json(out_dir: pathlib.Path, config: pathlib.Path | None = None) -> dict:
    """`smartbeam model [--config C] --out DIR` → parsed DIR/model.json."""
    args = ["model", "--out", str(out_dir)]
    if config is not None:
        args += ["--config", str(config)]
    run_smartbeam(*args)
    return json.loads((out_dir / "model.json").read_text())


def plant_matrices(model: dict):
    """(A, B, C, D, input names, output names) of the plant FMU's system in model.json."""
    p = model["plant"]
    return (np.array(p["A"], float), np.array(p["B"], float), np.array(p["C"], float),
            np.array(p["D"], float), list(p["inputs"]), list(p["outputs"]))


def zoh(a: np.ndarray, b: np.ndarray, h: float):
    """Exact ZOH with scipy: expm([[A, B], [0, 0]] h) = [[Ad, Bd], [0, I]]."""
    n, m = b.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a * h
    aug[:n, n:] = b * h
    e = scipy.linalg.expm(aug)
    return e[:n, :n], e[:n, n:]


def reference_run(a, b, c, d, steps, inputs):
    """Reference outputs of x⁺ = Ad(h_k) x + Bd(h_k) u_k from x₀ = 0, recorded the way
    fmpy records a co-simulation: y₀ = C x₀ + D u₀ and y_{k+1} = C x_{k+1} + D u_k
    (the input set before step k is still the FMU's input afterwards).

    steps: sequence of h_k; inputs: array (len(steps), m) of u_k.
    """
    x = np.zeros(a.shape[0])
    cache = {}
    ys = [c @ x + d @ inputs[0]]
    for h, u in zip(steps, inputs):
        if h not in cache:
            cache[h] = zoh(a, b, h)
        ad, bd = cache[h]
        x = ad @ x + bd @ u
        ys.append(c @ x + d @ u)
    return np.array(ys)


def write_config(path: pathlib.Path, beam_toml: str) -> pathlib.Path:
    """Writes a smartbeam config whose [beam] section is `beam_toml` (TOML body)."""
    path.write_text("[beam]\n" + beam_toml)
    return path


class LoggedSlave:
    """An fmpy FMU2Slave with a logger that records (status, category, message)."""

    def __init__(self, fmu_path: pathlib.Path, unzip_dir: pathlib.Path, name: str = "inst",
                 guid: str | None = None, logging_on: bool = False):
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy.fmi2 import calloc, free

        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log: list[tuple[int, str, str]] = []

        def logger(_env, _inst, status, category, message):
            self.log.append((status, category.decode(), message.decode()))

        self._logger = fmi2CallbackLoggerTYPE(logger)  # keep alive
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb
        self.fmu = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=str(unzip_dir),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=self._cb, loggingOn=logging_on)

    def init(self, start_values: dict[str, float] | None = None, t0: float = 0.0):
        self.fmu.setupExperiment(startTime=t0)
        for k, v in (start_values or {}).items():
            self.set(k, v)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name: str, value: float):
        self.fmu.setReal([self.vr[name]], [float(value)])

    def get(self, names: list[str]) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def errors(self) -> list[str]:
        return [m for s, _c, m in self.log if s >= 3]

    def free(self):
        try:
            self.fmu.freeInstance()
        finally:
            self.fmu.freeLibrary()


def free_all(slaves) -> None:
    """Frees every instance before unloading any library: fmpy's freeLibrary really
    unloads the shared object, so instances sharing one .so must all be gone first."""
    for s in slaves:
        s.fmu.freeInstance()
    for s in slaves:
        s.fmu.freeLibrary()


def unzip(fmu_path: pathlib.Path, dest: pathlib.Path) -> pathlib.Path:
    """Extracts an FMU (fmpy.extract) into dest and returns it."""
    from fmpy import extract
    if dest.exists():
        shutil.rmtree(dest)
    return pathlib.Path(extract(str(fmu_path), unzipdir=str(dest)))


def element_columns(result, names: list[str]) -> np.ndarray:
    """The columns `names` (FMI 2.0 element names such as `w[3]`) of an fmpy result, as
    an array (len(result), len(names)): a name the result holds itself, or element k of
    the FMI 3.0 array variable it belongs to (`w` recorded with shape (n,))."""
    cols = []
    for n in names:
        if n in result.dtype.names:
            cols.append(result[n])
            continue
        base, k = n[:n.rindex("[")], int(n[n.rindex("[") + 1:-1])
        cols.append(result[base][:, k - 1])
    return np.column_stack(cols)


def element_refs(md) -> dict[str, tuple[int, int]]:
    """FMI 2.0 element name → (value reference, element position) of a model description
    read by fmpy: a 2.0 scalar `w[3]` is (its vr, 0); element 3 of a 3.0 array `w` is
    (the array's vr, 2), `der(x)`'s element k is `der(x[k])`."""
    out = {}
    for v in md.modelVariables:
        shape = getattr(v, "shape", None) or ()
        if not shape:
            out[v.name] = (v.valueReference, 0)
            continue
        (size,) = shape
        for k in range(1, size + 1):
            name = f"der(x[{k}])" if v.name == "der(x)" else f"{v.name}[{k}]"
            out[name] = (v.valueReference, k - 1)
    return out


def scalar_calls(refs: dict[str, tuple[int, int]], names: list[str]):
    """The value references to pass for the elements `names` (each variable once, in
    first-use order) and, for each name, its position in the values of that call."""
    vrs, first, sizes = [], {}, {}
    for n in names:
        vr, pos = refs[n]
        sizes[vr] = max(sizes.get(vr, 0), pos + 1)
        if vr not in first:
            first[vr] = len(vrs)
            vrs.append(vr)
    offsets, at = {}, 0
    for vr in vrs:
        offsets[vr] = at
        at += sizes[vr]
    return vrs, [offsets[refs[n][0]] + refs[n][1] for n in names], at


def model_instance(fmu_path: pathlib.Path, unzip_dir: pathlib.Path, start: dict | None = None):
    """An fmpy Model Exchange instance (FMU2Model or FMU3Model, by the archive's FMI
    version) of the plant, initialized with the start values `start`
    (name → value(s), set by fmpy's own start-value logic)."""
    from fmpy import read_model_description
    from fmpy.simulation import apply_start_values
    md = read_model_description(str(fmu_path))
    if md.fmiVersion == "2.0":
        from fmpy.fmi2 import FMU2Model as Model
    else:
        from fmpy.fmi3 import FMU3Model as Model
    m = Model(guid=md.guid, unzipDirectory=str(unzip_dir),
              modelIdentifier=md.modelExchange.modelIdentifier, instanceName="jacobian")
    m.instantiate()
    if md.fmiVersion == "2.0":
        m.setupExperiment(startTime=0.0)
    apply_start_values(m, md, dict(start or {}))
    m.enterInitializationMode()
    m.exitInitializationMode()
    return md, m


def directional_jacobian(fmu_path: pathlib.Path, unzip_dir: pathlib.Path, model: dict):
    """[[A, B], [C, D]] of the plant as its directional derivatives give them
    (fmi2GetDirectionalDerivative / fmi3GetDirectionalDerivative with each known's unit
    seed in turn), rows ẋ then model.json's outputs, columns x then model.json's inputs."""
    a, _b, _c, _d, inputs, outputs = plant_matrices(model)
    n = a.shape[0]
    md, m = model_instance(fmu_path, unzip_dir)
    try:
        refs = element_refs(md)
        unknowns = [f"der(x[{k}])" for k in range(1, n + 1)] + outputs
        knowns = [f"x[{k}]" for k in range(1, n + 1)] + inputs
        u_vrs, u_pos, n_out = scalar_calls(refs, unknowns)
        k_vrs, k_pos, n_seed = scalar_calls(refs, knowns)
        jac = np.empty((len(unknowns), len(knowns)))
        for j, pos in enumerate(k_pos):
            seed = [0.0] * n_seed
            seed[pos] = 1.0
            if md.fmiVersion == "2.0":
                col = m.getDirectionalDerivative(u_vrs, k_vrs, seed)
            else:
                col = m.getDirectionalDerivative(u_vrs, k_vrs, seed, n_out)
            jac[:, j] = np.asarray(col)[u_pos]
        m.terminate()
    finally:
        m.freeInstance()
        m.freeLibrary()
    return jac


def model_exchange_vs_exact(fmu_path: pathlib.Path, model: dict, *, t_end: float, h: float,
                            volts: float, stairs: int, p_max: float):
    """The plant under Model Exchange with fmpy's CVode (relative tolerance 1e-10) and the
    exact response of model.json's A, B, C, D to the same input: from x(0) = 0 a step of
    `volts` on u[1] (its start value) and a wind pressure ramp to `p_max` held in
    `stairs` equal stairs (input events at multiples of `h`, where fmpy restarts CVode).

    fmpy's Model Exchange loop sets inputs only at communication points and input events
    (CVode's right-hand side keeps the last value set), so a ramp reaches the FMU as
    stairs; given as stairs with events, the input is exactly known over every output
    interval [t_k, t_k + h): constant, the stair of t_k. The exact solution of
    ẋ = A x + B u for that input is the zero-order-hold map (scipy expm), y_k = C x_k +
    D u_k. Returns (outputs by name, ME values, exact values), both (N + 1, ny)."""
    import fmpy
    from fmpy import read_model_description
    a, b, c, d, inputs, outputs = plant_matrices(model)
    md = read_model_description(str(fmu_path))
    n_out = int(round(t_end / h))
    per = n_out // stairs
    assert per * stairs == n_out, "the stairs must fall on output points"
    rows = [(0.0, 0.0)]
    for j in range(1, stairs):
        t = j * per * h
        rows += [(t, p_max * (j - 1) / (stairs - 1)), (t, p_max * j / (stairs - 1))]
    rows.append((t_end, p_max))
    table = np.array(rows, dtype=[("time", float), ("p_wind", float)])
    start = {"u[1]": volts} if md.fmiVersion == "2.0" else \
        {"u": [volts] + [0.0] * (sum(n.startswith("u[") for n in inputs) - 1)}
    # FMI 3.0 records the arrays (`w`), FMI 2.0 their elements (`w[1]`, …)
    recorded = outputs if md.fmiVersion == "2.0" else list(dict.fromkeys(
        n.split("[")[0] for n in outputs))
    res = fmpy.simulate_fmu(str(fmu_path), fmi_type="ModelExchange", solver="CVode",
                            relative_tolerance=ME_RTOL, start_time=0.0, stop_time=t_end,
                            output_interval=h, input=table, start_values=start,
                            output=recorded, record_events=False)
    y = element_columns(res, outputs)
    assert len(y) == n_out + 1 and np.allclose(res["time"], h * np.arange(n_out + 1),
                                               rtol=0, atol=1e-12)
    u = np.zeros((n_out + 1, len(inputs)))
    u[:, inputs.index("u[1]")] = volts
    u[:, inputs.index("p_wind")] = [p_max * min(k // per, stairs - 1) / (stairs - 1)
                                    for k in range(n_out + 1)]
    ad, bd = zoh(a, b, h)
    x = np.zeros(a.shape[0])
    ref = []
    for k in range(n_out + 1):
        ref.append(c @ x + d @ u[k])
        x = ad @ x + bd @ u[k]
    return outputs, y, np.array(ref)


#: The DLLs Windows itself provides (Windows 10+): all an FMU DLL may import.
SYSTEM_DLLS = re.compile(
    r"^(kernel32|ntdll|msvcrt|ucrtbase|bcryptprimitives|advapi32|ws2_32|userenv|bcrypt"
    r"|api-ms-win-[a-z0-9-]+)\.dll$", re.I)


def check_windows_dll(objdump: str, fmu: pathlib.Path, platform_dir: str, api: str,
                      n_api: int, tmp: pathlib.Path) -> int:
    """Checks the DLL in `fmu`'s binaries/`platform_dir`/ with mingw's objdump: it exports
    the `n_api` functions of its FMI API (names starting with `api`) and the two
    smartbeam_fmu_* packaging hooks, nothing else; imports only Windows system DLLs; is
    stripped and below 8 MiB. Returns its size in bytes."""
    with zipfile.ZipFile(fmu) as z:
        (dll_name,) = [n for n in z.namelist()
                       if n.startswith(f"binaries/{platform_dir}/") and n.endswith(".dll")]
        dll = tmp / pathlib.Path(dll_name).name
        dll.write_bytes(z.read(dll_name))
    dump = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True,
                          check=True).stdout
    table = dump.split("[Ordinal/Name Pointer] Table")[1].split("\n\n")[0]
    exports = set(re.findall(r"^\s*\[\s*\d+\]\s+(\S+)$", table, re.M))
    fmi = {e for e in exports if e.startswith(api)}
    assert len(fmi) == n_api, f"{fmu.name} {dll.name}: {len(fmi)} {api} functions: {sorted(fmi)}"
    hook = {"fmi2": "smartbeam_fmu_model_description",
            "fmi3": "smartbeam_fmu_model_description_fmi3"}[api]
    assert exports - fmi == {hook, "smartbeam_fmu_free_string"}, \
        f"{fmu.name} {dll.name} exports more than the FMI API: {sorted(exports - fmi)}"
    imports = set(re.findall(r"^\s*DLL Name: (\S+)$", dump, re.M))
    assert imports, f"{dll.name}: no import table found"
    foreign = {i for i in imports if not SYSTEM_DLLS.match(i)}
    assert not foreign, f"{dll.name} needs DLLs a Windows PC may not have: {sorted(foreign)}"
    # stripped: no COFF symbol table left
    headers = subprocess.run([objdump, "-h", "-f", str(dll)], capture_output=True,
                             text=True, check=True).stdout
    assert ".debug" not in headers, f"{dll.name} carries debug sections"
    syms = subprocess.run([objdump, "-t", str(dll)], capture_output=True, text=True).stdout
    assert "[  0]" not in syms and len(syms.splitlines()) < 20, f"{dll.name} is not stripped"
    size = dll.stat().st_size
    assert size < 8 * 2**20, f"{dll.name}: {size} bytes"
    return size


#: The Model Exchange run of model_exchange_vs_exact both plant tests (FMI 2.0, 3.0) make.
ME_RUN = dict(t_end=0.2, h=1e-3, volts=100.0, stairs=10, p_max=50.0)

#: CVode's tolerances in fmpy's Model Exchange run: the relative tolerance asked, and
#: the absolute one fmpy derives from it, rtol × each state's nominal value (1.0 for
#: every state of the plant).
ME_RTOL = ME_ATOL = 1e-10


def model_exchange_tolerance(c: np.ndarray) -> np.ndarray:
    """The bound on |y_ME − y_exact| of each output y_i = C_i x + D_i u.

    CVode accepts a step when its local error estimate has weighted RMS norm ≤ 1, weights
    1 / (rtol |x_j| + atol); the plant's states are ≲ 1e-3 (m, rad) and their rates
    ≲ 0.1 (m/s, rad/s), so atol dominates and each component's local error is at most
    √n_x · atol. The beam's modes are damped (every eigenvalue of A has a negative real
    part), so an error made in one step decays with the modes instead of growing: the
    global state error stays of the order of the local one; a factor 10 allows for the
    errors of successive steps adding up before they decay. D u is exact on both sides,
    so the output error is ‖C_i‖₁ times the state error."""
    return 10.0 * np.sqrt(c.shape[1]) * ME_ATOL * np.sum(np.abs(c), axis=1)


def assert_model_exchange_close(model: dict, names, y, ref):
    """Model Exchange (CVode) against the exact solution, every output within
    model_exchange_tolerance."""
    _a, _b, c, _d, _i, outputs = plant_matrices(model)
    assert list(names) == outputs
    tol = model_exchange_tolerance(c)
    err = np.max(np.abs(y - ref), axis=0)
    worst = int(np.argmax(err / tol))
    scale = np.max(np.abs(ref), axis=0)
    print(f"Model Exchange vs exact: worst {names[worst]}: {err[worst]:.3e} "
          f"({err[worst] / scale[worst]:.3e} of its peak, {err[worst] / tol[worst]:.3f} of "
          f"the bound)")
    assert np.all(err <= tol), {n: (e, t) for n, e, t in zip(names, err, tol) if e > t}
