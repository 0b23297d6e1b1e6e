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
import shutil
import subprocess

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
