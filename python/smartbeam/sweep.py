"""Monte-Carlo sweeps on Dask: wind records x uncertain beams x controllers.

``python -m smartbeam.sweep SWEEP.toml --out DIR [--scheduler ADDRESS] [--workers N]``

Every run co-simulates the plant FMU (with the run's beam parameters) and one controller
FMU (or none) in one seeded Kaimal wind record, with the native master
(:class:`smartbeam.Master`), and keeps its summary: tip peak and RMS deflection, peak
voltage, saturation time and count, peak base shear.

Execution
---------
Runs are grouped into chunks of ``chunk_size``; each chunk is one Dask task. Without
``--scheduler`` a ``LocalCluster`` with one single-threaded worker process per core runs
them; ``--scheduler tcp://host:8786`` uses an existing cluster (``dask scheduler`` and
``dask worker`` on the machines). The FMUs reach the workers as data: the client reads
the ``.fmu`` files and scatters their bytes, a worker writes them once to a local
directory and keeps them open for all its chunks. ``--serial`` runs the chunks in this
process without Dask (the reference for the tests).

Nothing lost, nothing repeated
------------------------------
Each finished chunk is written at once to ``DIR/chunks/<key>/chunk-NNNNN.parquet``
(temporary file, then rename). ``key`` is a hash of the sweep file's content and of the
FMUs' bytes, so a rerun with the same inputs skips every chunk already there; anything
else starts a fresh set. Every run is deterministic from its row (seeded wind,
parameters written in the row), so the final table does not depend on how the chunks
were scheduled, interrupted or retried: ``results.parquet`` / ``results.csv`` are the
chunks concatenated in run order. Timing goes to ``timing.json``, not into the table.

Outputs in DIR: ``results.parquet``, ``results.csv``, ``timing.json``, the figures
``fig_tip_peak.png``, ``fig_tip_rms.png``, ``fig_voltage_saturation.png`` and
``index.html`` (the Dask dashboard link while it runs, the figures when done).

Result columns
--------------
One row per run, in SI units (:data:`COLUMN_UNITS`):

=======================  ======  ==================================================
column                   unit    meaning
=======================  ======  ==================================================
``run``                  \-      run number (row order)
``seed``                 \-      seed of the run's Kaimal wind record
``mean_speed``           m/s     mean wind speed U
``turbulence_intensity`` \-      sigma_u / U
``beam``                 \-      index of the beam (parameter set) in the sweep
``controller``           \-      name of the controller (``[controllers]`` key)
``param.<name>``         FMU     the plant parameter's value, in the plant FMU's unit
                                 (``E``, ``E_p`` Pa; ``rho``, ``rho_p`` kg/m^3; ``d31``
                                 m/V; ``alpha`` 1/s; ``beta`` s; see the FMU's
                                 modelDescription.xml)
``tip_peak``             m       peak |w| of the last node (the tip)
``tip_rms``              m       RMS of w at the tip over the run
``peak_voltage``         V       peak |u| over all actuators (0 open loop)
``saturation_time``      s       time with at least one actuator at +-u_max
``saturation_count``     \-      the controller FMU's saturation count at the end
``base_shear_peak``      N       peak |base_shear| (force the beam puts on its support)
``base_shear_rms``       N       RMS of base_shear
``base_moment_peak``     N m     peak |base_moment| (moment the beam puts on its support,
                                 at the clamped end)
``base_moment_rms``      N m     RMS of base_moment
=======================  ======  ==================================================

``examples/sweep.toml`` is a small sweep over the FMUs of ``bash scripts/demo.sh``
(``out/``).
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import pathlib
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass, field
from typing import Iterable, Optional

import numpy as np

#: Sweep-file sections and keys, for the unknown-key check.
_KEYS = {
    "": {"plant", "controllers", "simulation", "wind", "beams", "execution"},
    "simulation": {"duration", "step", "ramp"},
    "wind": {"seeds", "mean_speed", "turbulence_intensity", "length_scale", "sample_time",
             "air_density", "pressure_coefficient"},
    "beams": {"method", "samples", "seed", "parameters"},
    "execution": {"chunk_size"},
}
#: Summary columns every run gets, in table order.
RESULT_COLUMNS = ["tip_peak", "tip_rms", "peak_voltage", "saturation_time",
                  "saturation_count", "base_shear_peak", "base_shear_rms", "base_moment_peak",
                  "base_moment_rms"]
#: The beam parameter group that scales both Rayleigh coefficients (or zeta).
DAMPING = "damping"
#: The unit of every result column ("-": dimensionless or a label; ``param.<name>``
#: columns have the plant FMU's unit of that parameter).
COLUMN_UNITS = {"run": "-", "seed": "-", "mean_speed": "m/s", "turbulence_intensity": "-",
                "beam": "-", "controller": "-", "param.<name>": "FMU",
                "tip_peak": "m", "tip_rms": "m", "peak_voltage": "V", "saturation_time": "s",
                "saturation_count": "-", "base_shear_peak": "N", "base_shear_rms": "N",
                "base_moment_peak": "N m", "base_moment_rms": "N m"}


def _wind_default(name: str):
    """A field's default of :class:`smartbeam.WindSpec` (the config's ``[wind]``)."""
    from . import WindSpec
    return getattr(WindSpec(), name)


class SweepError(ValueError):
    """A sweep file that cannot be run; the message names the file, key and value."""


@dataclass
class Sweep:
    """A parsed, validated sweep file (see the module doc and the README)."""

    path: pathlib.Path
    text: str
    plant: pathlib.Path
    controllers: dict  # name -> path or None (uncontrolled)
    duration: float = 60.0
    step: float = 1e-3
    ramp: float = 1.0
    # Without [wind] keys: the config's wind (WindSpec's defaults).
    seeds: list = field(default_factory=lambda: [_wind_default("seed")])
    mean_speeds: list = field(default_factory=lambda: [_wind_default("mean_speed")])
    intensities: list = field(default_factory=lambda: [_wind_default("turbulence_intensity")])
    wind_extra: dict = field(default_factory=dict)
    beam_method: str = "nominal"
    beam_samples: int = 0
    beam_seed: int = 1
    parameters: dict = field(default_factory=dict)  # name -> relative half-range
    chunk_size: int = 8


def _err(path, key, value, why) -> SweepError:
    return SweepError(f"{path}: `{key}` = {value!r}: {why}")


def _number(path, key, v, *, positive=True, allow_zero=False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _err(path, key, v, "must be a finite number")
    if positive and not (v > 0 or (allow_zero and v == 0)):
        raise _err(path, key, v, "must be >= 0" if allow_zero else "must be > 0")
    return float(v)


def _number_list(path, key, v, **kw) -> list:
    items = v if isinstance(v, list) else [v]
    if not items:
        raise _err(path, key, v, "must not be empty")
    return [_number(path, f"{key}[{i}]", x, **kw) for i, x in enumerate(items)]


def load(path: str | os.PathLike) -> Sweep:
    """Reads and validates a sweep file; relative FMU paths are relative to the file."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
        doc = tomllib.loads(text)
    except OSError as e:
        raise SweepError(f"{path}: cannot read the sweep file: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{path}: not valid TOML: {e}") from None
    for section, keys in _KEYS.items():
        table = doc if section == "" else doc.get(section, {})
        if not isinstance(table, dict):
            raise _err(path, section, table, "must be a table")
        for k in table:
            if k not in keys:
                where = k if section == "" else f"{section}.{k}"
                raise _err(path, where, table[k], f"unknown key (known: {', '.join(sorted(keys))})")
    base = path.parent

    def fmu(key, v) -> pathlib.Path:
        if not isinstance(v, str) or not v:
            raise _err(path, key, v, "must be the path of an .fmu file")
        p = (base / v) if not os.path.isabs(v) else pathlib.Path(v)
        if not p.is_file():
            raise _err(path, key, v, f"no such file ({p})")
        return p

    if "plant" not in doc:
        raise SweepError(f"{path}: `plant` (the plant FMU) is missing")
    plant = fmu("plant", doc["plant"])
    controllers = {}
    for name, v in doc.get("controllers", {"open": ""}).items():
        controllers[name] = None if v == "" else fmu(f"controllers.{name}", v)
    if not controllers:
        raise _err(path, "controllers", {}, "must name at least one controller ('' = open loop)")
    s = Sweep(path=path, text=text, plant=plant, controllers=controllers)
    sim = doc.get("simulation", {})
    s.duration = _number(path, "simulation.duration", sim.get("duration", s.duration))
    s.step = _number(path, "simulation.step", sim.get("step", s.step))
    s.ramp = _number(path, "simulation.ramp", sim.get("ramp", s.ramp), allow_zero=True)
    if s.duration / s.step > 1e8:
        raise _err(path, "simulation.duration", s.duration,
                   f"{s.duration / s.step:.3g} steps of {s.step} s is over the limit of 1e8")
    w = doc.get("wind", {})
    seeds = w.get("seeds", s.seeds)
    if isinstance(seeds, dict):
        unknown = set(seeds) - {"first", "count"}
        if unknown or "count" not in seeds:
            raise _err(path, "wind.seeds", seeds, "must be a list or {first = N, count = M}")
        first, count = seeds.get("first", 1), seeds["count"]
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in (first, count)) \
                or count < 1 or first < 0:
            raise _err(path, "wind.seeds", seeds, "first >= 0 and count >= 1 must be integers")
        seeds = list(range(first, first + count))
    if not isinstance(seeds, list) or not seeds or not all(
            isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in seeds):
        raise _err(path, "wind.seeds", seeds, "must be a non-empty list of integers >= 0")
    s.seeds = seeds
    s.mean_speeds = _number_list(path, "wind.mean_speed", w.get("mean_speed", s.mean_speeds))
    s.intensities = _number_list(path, "wind.turbulence_intensity",
                                 w.get("turbulence_intensity", s.intensities))
    for k in ("length_scale", "sample_time", "air_density", "pressure_coefficient"):
        if k in w:
            s.wind_extra[k] = _number(path, f"wind.{k}", w[k])
    b = doc.get("beams", {})
    s.beam_method = b.get("method", "nominal")
    if s.beam_method not in ("nominal", "vertices", "grid", "lhs"):
        raise _err(path, "beams.method", s.beam_method, "must be nominal, vertices, grid or lhs")
    params = b.get("parameters", {})
    if not isinstance(params, dict):
        raise _err(path, "beams.parameters", params, "must be a table NAME = relative range")
    for k, v in params.items():
        r = _number(path, f"beams.parameters.{k}", v)
        if r >= 1:
            raise _err(path, f"beams.parameters.{k}", v, "a relative range must be < 1")
        s.parameters[k] = r
    if s.beam_method != "nominal" and not s.parameters:
        raise _err(path, "beams.parameters", params, f"method {s.beam_method} needs parameters")
    if s.beam_method in ("grid", "lhs"):
        n = b.get("samples")
        if not isinstance(n, int) or isinstance(n, bool) or n < (2 if s.beam_method == "grid" else 1):
            raise _err(path, "beams.samples", n, "must be an integer (>= 2 per parameter for grid)")
        s.beam_samples = n
    seed = b.get("seed", 1)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise _err(path, "beams.seed", seed, "must be an integer >= 0")
    s.beam_seed = seed
    cs = doc.get("execution", {}).get("chunk_size", s.chunk_size)
    if not isinstance(cs, int) or isinstance(cs, bool) or cs < 1:
        raise _err(path, "execution.chunk_size", cs, "must be an integer >= 1")
    s.chunk_size = cs
    return s


def beam_factors(s: Sweep) -> list:
    """The beams of the sweep as dicts of relative factors (1 + r·x, x in [-1, 1]) per
    parameter, in a deterministic order; the nominal beam is ``{}``."""
    names = sorted(s.parameters)
    if s.beam_method == "nominal":
        return [{}]
    if s.beam_method == "vertices":
        xs = itertools.product((-1.0, 1.0), repeat=len(names))
    elif s.beam_method == "grid":
        pts = np.linspace(-1.0, 1.0, s.beam_samples)
        xs = itertools.product(pts, repeat=len(names))
    else:  # Latin hypercube: one sample per stratum and parameter, strata permuted.
        rng = np.random.default_rng(s.beam_seed)
        n = s.beam_samples
        u = np.empty((n, len(names)))
        for j in range(len(names)):
            u[:, j] = (rng.permutation(n) + rng.random(n)) / n
        xs = (2.0 * row - 1.0 for row in u)
    return [{k: 1.0 + s.parameters[k] * float(x) for k, x in zip(names, row)} for row in xs]


def expand(s: Sweep, nominal: dict) -> list:
    """Every run of the sweep as a row dict (inputs only), in run order: wind cases
    (seed, mean speed, intensity) x beams x controllers. ``nominal`` gives the plant's
    parameter start values; a row holds the absolute parameter values it runs with."""
    runs = []
    beams = beam_factors(s)
    for k in s.parameters:
        if k != DAMPING and k not in nominal:
            raise _err(s.path, f"beams.parameters.{k}", s.parameters[k],
                       f"the plant FMU has no parameter `{k}` (it has {', '.join(sorted(nominal))})")
    damping_keys = [k for k in ("alpha", "beta", "zeta") if k in nominal]
    for seed, u, ti in itertools.product(s.seeds, s.mean_speeds, s.intensities):
        for b, factors in enumerate(beams):
            values = {}
            for k, f in factors.items():
                for name in (damping_keys if k == DAMPING else [k]):
                    values[name] = nominal[name] * f
            for ctrl in s.controllers:
                runs.append({"run": len(runs), "seed": seed, "mean_speed": u,
                             "turbulence_intensity": ti, "beam": b, "controller": ctrl,
                             **{f"param.{k}": v for k, v in sorted(values.items())}})
    return runs


def sweep_key(s: Sweep, fmu_bytes: dict) -> str:
    """Hash of everything a run's result depends on: the sweep file and the FMUs."""
    h = hashlib.sha256(s.text.encode())
    for name in sorted(fmu_bytes):
        h.update(name.encode() + b"\0" + hashlib.sha256(fmu_bytes[name]).digest())
    return h.hexdigest()[:16]


# ---------------------------------------------------------------- worker side

_WORKER_DIR: Optional[pathlib.Path] = None
_WORKER_FILES: dict = {}
_WORKER_MASTERS: dict = {}


def _local_fmu(data: bytes) -> pathlib.Path:
    """The FMU bytes written once per process to a local file (keyed by content)."""
    global _WORKER_DIR
    key = hashlib.sha256(data).hexdigest()
    if key not in _WORKER_FILES:
        if _WORKER_DIR is None:
            import atexit
            import shutil
            _WORKER_DIR = pathlib.Path(tempfile.mkdtemp(prefix="smartbeam-sweep-"))
            atexit.register(shutil.rmtree, _WORKER_DIR, ignore_errors=True)
        p = _WORKER_DIR / f"{key}.fmu"
        p.write_bytes(data)
        _WORKER_FILES[key] = p
    return _WORKER_FILES[key]


def _master(plant: bytes, controller: Optional[bytes]):
    """A Master for the FMU pair, opened once per process."""
    from . import Master
    key = (hashlib.sha256(plant).digest(), None if controller is None else hashlib.sha256(controller).digest())
    if key not in _WORKER_MASTERS:
        _WORKER_MASTERS[key] = Master(str(_local_fmu(plant)),
                                      None if controller is None else str(_local_fmu(controller)))
    return _WORKER_MASTERS[key]


def run_chunk(fmus: dict, settings: dict, rows: list) -> tuple:
    """Runs the rows of one chunk (on a worker): returns (result rows, timing dict with
    the wall time of the chunk and the co-simulation loops' share of it)."""
    from . import WindSpec
    t0 = time.perf_counter()
    loop = 0.0
    out = []
    for row in rows:
        ctrl_bytes = fmus.get(f"controller:{row['controller']}")
        m = _master(fmus["plant"], ctrl_bytes)
        wind = WindSpec(seed=row["seed"], mean_speed=row["mean_speed"],
                        turbulence_intensity=row["turbulence_intensity"],
                        **settings["wind_extra"])
        params = {k[len("param."):]: v for k, v in row.items() if k.startswith("param.")}
        r = m.run(duration=settings["duration"], step=settings["step"], wind=wind,
                  ramp=settings["ramp"], plant_set=params)
        loop += r.summary["loop_seconds"]
        out.append({**row, **{c: float(r.summary[c]) for c in RESULT_COLUMNS}})
    return out, {"chunk_seconds": time.perf_counter() - t0, "loop_seconds": loop,
                 "runs": len(rows), "pid": os.getpid()}


# ---------------------------------------------------------------- client side

def _write_atomic(path: pathlib.Path, write) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _remove_orphans(d: pathlib.Path) -> None:
    """Deletes the temporary files `_write_atomic` left in `d` when its process was
    killed mid-write (the pid in the name is no longer alive)."""
    for p in d.glob(".*.tmp-*"):
        try:
            pid = int(p.name.rsplit("-", 1)[1])
            os.kill(pid, 0)
        except ProcessLookupError:
            p.unlink(missing_ok=True)
        except (ValueError, PermissionError):
            pass


def _table(rows: list):
    import pyarrow as pa
    cols = list(rows[0].keys())
    return pa.table({c: [r[c] for r in rows] for c in cols})


def _write_chunk(path: pathlib.Path, rows: list) -> None:
    import pyarrow.parquet as pq
    _write_atomic(path, lambda p: pq.write_table(_table(rows), p))


def _read_chunk(path: pathlib.Path) -> list:
    import pyarrow.parquet as pq
    return pq.read_table(path).to_pylist()


@dataclass
class Progress:
    """Chunks done / total, shown as a progress bar on stderr."""

    total: int
    done: int = 0
    quiet: bool = False
    bar: object = None

    def __post_init__(self):
        if not self.quiet:
            from tqdm import tqdm
            self.bar = tqdm(total=self.total, unit="chunk", desc="sweep", file=sys.stderr)

    def advance(self, n: int = 1):
        self.done += n
        if self.bar is not None:
            self.bar.update(n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _index_html(out: pathlib.Path, title: str, body: str, refresh: bool) -> None:
    meta = '<meta http-equiv="refresh" content="5">' if refresh else ""
    html = (f"<!DOCTYPE html><html><head><meta charset='utf-8'>{meta}<title>{title}</title>"
            f"</head><body style='font-family:sans-serif;max-width:60em;margin:2em auto'>"
            f"<h1>{title}</h1>{body}</body></html>\n")
    _write_atomic(out / "index.html", lambda p: p.write_text(html))


def run(sweep: Sweep, out: pathlib.Path, *, scheduler: Optional[str] = None,
        workers: Optional[int] = None, serial: bool = False, quiet: bool = False,
        max_chunks: Optional[int] = None) -> dict:
    """Runs (or resumes) a sweep into `out`; returns the timing summary. `max_chunks`
    stops after that many new chunks (to test resuming)."""
    from . import Master
    out.mkdir(parents=True, exist_ok=True)
    fmu_bytes = {"plant": sweep.plant.read_bytes()}
    for name, p in sweep.controllers.items():
        if p is not None:
            fmu_bytes[f"controller:{name}"] = p.read_bytes()
    nominal = Master(str(sweep.plant)).nominal_parameters()
    rows = expand(sweep, nominal)
    key = sweep_key(sweep, fmu_bytes)
    chunk_dir = out / "chunks" / key
    chunk_dir.mkdir(parents=True, exist_ok=True)
    _remove_orphans(out)
    _remove_orphans(chunk_dir)
    chunks = [rows[i:i + sweep.chunk_size] for i in range(0, len(rows), sweep.chunk_size)]
    path_of = lambda i: chunk_dir / f"chunk-{i:05d}.parquet"  # noqa: E731
    todo = [i for i in range(len(chunks)) if not path_of(i).exists()]
    progress = Progress(total=len(chunks), quiet=quiet)
    progress.advance(len(chunks) - len(todo))
    if max_chunks is not None:
        todo = todo[:max_chunks]
    settings = {"duration": sweep.duration, "step": sweep.step, "ramp": sweep.ramp,
                "wind_extra": sweep.wind_extra}
    timings = []
    t0 = time.perf_counter()
    title = f"smartbeam sweep: {sweep.path.name}"
    if serial:
        _index_html(out, title, f"<p>running {len(rows)} runs serially …</p>", True)
        for i in todo:
            res, tm = run_chunk(fmu_bytes, settings, chunks[i])
            _write_chunk(path_of(i), res)
            timings.append(tm)
            progress.advance()
        n_workers = 0
    else:
        from dask.distributed import Client, LocalCluster, as_completed
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1,
                                   threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=40)
            client = Client(cluster)
        else:
            client = Client(scheduler)
        try:
            _index_html(out, title,
                        f"<p>{len(rows)} runs in {len(chunks)} chunks; live progress on the "
                        f"<a href='{client.dashboard_link}'>Dask dashboard</a>.</p>", True)
            n_workers = len(client.scheduler_info()["workers"])
            shared = client.scatter(fmu_bytes, broadcast=True)
            futures = {client.submit(run_chunk, shared, settings, chunks[i], pure=False,
                                     key=f"smartbeam-chunk-{key}-{i}"): i for i in todo}
            for fut in as_completed(futures):
                res, tm = fut.result()
                _write_chunk(path_of(futures[fut]), res)
                timings.append(tm)
                progress.advance()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    progress.close()
    wall = time.perf_counter() - t0
    done = all(path_of(i).exists() for i in range(len(chunks)))
    timing = {"runs": len(rows), "chunks": len(chunks), "new_chunks": len(timings),
              "workers": n_workers, "wall_seconds": wall,
              "chunk_seconds": sum(t["chunk_seconds"] for t in timings),
              "loop_seconds": sum(t["loop_seconds"] for t in timings),
              "complete": done}
    if done:
        table = [r for i in range(len(chunks)) for r in _read_chunk(path_of(i))]
        _write_results(out, table)
        _write_figures(out, table)
        _index_html(out, title, _report_body(table, timing), False)
    _write_atomic(out / "timing.json", lambda p: p.write_text(json.dumps(timing, indent=2)))
    return timing


def _write_results(out: pathlib.Path, table: list) -> None:
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq
    t = _table(table)
    _write_atomic(out / "results.parquet", lambda p: pq.write_table(t, p))
    _write_atomic(out / "results.csv", lambda p: pcsv.write_csv(t, p))


def _by_controller(table: list, col: str) -> dict:
    groups: dict = {}
    for r in table:
        groups.setdefault(r["controller"], []).append(r[col])
    return {k: np.asarray(v) for k, v in groups.items()}


def _write_figures(out: pathlib.Path, table: list) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for col, label in (("tip_peak", "tip peak deflection [mm]"), ("tip_rms", "tip RMS deflection [mm]")):
        fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
        for name, v in _by_controller(table, col).items():
            v = np.sort(v) * 1e3
            a.hist(v, bins=max(5, int(np.sqrt(len(v)))), alpha=0.6, label=name)
            b.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=name)
        a.set_xlabel(label), a.set_ylabel("runs"), a.legend()
        b.set_xlabel(label), b.set_ylabel("empirical CDF"), b.legend(), b.grid(alpha=0.3)
        fig.tight_layout()
        _write_atomic(out / f"fig_{col}.png", lambda p: fig.savefig(p, format="png", dpi=110))
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    volts, sats = _by_controller(table, "peak_voltage"), _by_controller(table, "saturation_time")
    for name in volts:
        ax.scatter(volts[name], sats[name], s=12, label=name)
    ax.set_xlabel("peak actuator voltage [V]"), ax.set_ylabel("saturation time [s]")
    ax.legend(), ax.grid(alpha=0.3)
    fig.tight_layout()
    _write_atomic(out / "fig_voltage_saturation.png", lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)


def _report_body(table: list, timing: dict) -> str:
    rows = []
    for name, v in _by_controller(table, "tip_peak").items():
        rms = _by_controller(table, "tip_rms")[name]
        rows.append(f"<tr><td>{name}</td><td>{len(v)}</td><td>{np.median(v) * 1e3:.4f}</td>"
                    f"<td>{np.percentile(v, 95) * 1e3:.4f}</td><td>{v.max() * 1e3:.4f}</td>"
                    f"<td>{np.median(rms) * 1e3:.4f}</td></tr>")
    figs = "".join(f"<p><img src='{f}' style='max-width:100%'></p>" for f in
                   ("fig_tip_peak.png", "fig_tip_rms.png", "fig_voltage_saturation.png"))
    return (f"<p>{timing['runs']} runs; {timing['wall_seconds']:.1f} s wall in this invocation "
            f"({timing['new_chunks']} new chunks on {timing['workers']} workers).</p>"
            "<table border=1 cellpadding=3><tr><th>controller</th><th>runs</th>"
            "<th>median tip peak [mm]</th><th>95 % tip peak [mm]</th><th>max tip peak [mm]</th>"
            "<th>median tip RMS [mm]</th></tr>" + "".join(rows) + "</table>" + figs +
            "<p>Table: <a href='results.csv'>results.csv</a>, "
            "<a href='results.parquet'>results.parquet</a>.</p>")


def main(argv: Optional[Iterable[str]] = None) -> int:
    """The command line (see the module doc)."""
    ap = argparse.ArgumentParser(prog="python -m smartbeam.sweep", description=__doc__.split("\n")[0])
    ap.add_argument("sweep", help="the sweep file (TOML)")
    ap.add_argument("--out", required=True, help="output directory (created; resumable)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    ap.add_argument("--workers", type=int, help="LocalCluster workers (default: one per core)")
    ap.add_argument("--serial", action="store_true", help="run in this process, without Dask")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    if a.workers is not None and a.workers < 1:
        ap.error(f"--workers {a.workers}: must be >= 1")
    try:
        s = load(a.sweep)
        t = run(s, pathlib.Path(a.out), scheduler=a.scheduler, workers=a.workers,
                serial=a.serial, quiet=a.quiet)
    except (SweepError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: finished chunks are kept; rerun the same command to resume",
              file=sys.stderr)
        return 130
    print(json.dumps(t))
    return 0


if __name__ == "__main__":
    sys.exit(main())
