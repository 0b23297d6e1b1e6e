"""Monte-Carlo sweeps on Dask (`python -m smartbeam.sweep`).

Independent truths: the serial in-process run of the same sweep (every run is
deterministic from its row, so any schedule must give the identical table), single runs
of `smartbeam.Master` for individual rows, and the sweep file's own arithmetic (the
number of runs, the parameter values written in the rows).
"""
from __future__ import annotations

import os
import pathlib
import signal
import threading
import time

import numpy as np
import pytest

from fmu_build import run_smartbeam

import pyarrow.parquet as pq  # scripts/requirements.txt

import smartbeam  # installed into the venv by scripts/build.sh
import smartbeam.sweep as sweep


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> pathlib.Path:
    d = tmp_path_factory.mktemp("sweep fmus")
    run_smartbeam("synth", "--out", str(d))
    run_smartbeam("export", "all", "--controller", str(d / "controller.json"), "--out", str(d))
    return d


def _sweep_file(fmus: pathlib.Path, d: pathlib.Path, *, seeds=3, chunk=2, duration=1.0) -> pathlib.Path:
    p = d / "sweep.toml"
    p.write_text(f"""
plant = "{fmus / 'SmartBeamPlant.fmu'}"
[controllers]
open = ""
hinf = "{fmus / 'SmartBeamController.fmu'}"
[simulation]
duration = {duration}
step = 0.001
ramp = 0.2
[wind]
seeds = {{ first = 10, count = {seeds} }}
mean_speed = [6.0, 9.0]
[beams]
method = "vertices"
[beams.parameters]
E = 0.25
damping = 0.25
[execution]
chunk_size = {chunk}
""")
    return p


def _table(out: pathlib.Path) -> list:
    return pq.read_table(out / "results.parquet").to_pylist()


def test_expansion_counts_and_parameter_values(fmus, tmp_path):
    s = sweep.load(_sweep_file(fmus, tmp_path))
    nominal = smartbeam.Master(str(s.plant)).nominal_parameters()
    rows = sweep.expand(s, nominal)
    assert len(rows) == 3 * 2 * 4 * 2  # seeds x speeds x vertices of (E, damping) x controllers
    assert [r["run"] for r in rows] == list(range(len(rows)))
    es = sorted({r["param.E"] for r in rows})
    assert es == [nominal["E"] * 0.75, nominal["E"] * 1.25]
    for r in rows:  # damping scales both Rayleigh coefficients by the same factor
        assert r["param.alpha"] / nominal["alpha"] == pytest.approx(r["param.beta"] / nominal["beta"], rel=1e-15)


def test_serial_equals_two_worker_cluster_and_single_runs(fmus, tmp_path):
    f = _sweep_file(fmus, tmp_path)
    s = sweep.load(f)
    sweep.run(s, tmp_path / "serial", serial=True, quiet=True)
    t = sweep.run(s, tmp_path / "dask", workers=2, quiet=True)
    assert t["workers"] == 2 and t["complete"]
    a, b = _table(tmp_path / "serial"), _table(tmp_path / "dask")
    assert a == b
    assert len(a) == 48
    assert (tmp_path / "dask" / "results.csv").read_bytes() == (tmp_path / "serial" / "results.csv").read_bytes()
    # one row against a single Master run of the same inputs
    r = a[13]
    m = smartbeam.Master(str(fmus / "SmartBeamPlant.fmu"),
                         None if r["controller"] == "open" else str(fmus / "SmartBeamController.fmu"))
    one = m.run(duration=1.0, step=1e-3, ramp=0.2,
                wind=smartbeam.WindSpec(seed=r["seed"], mean_speed=r["mean_speed"],
                                        turbulence_intensity=r["turbulence_intensity"]),
                plant_set={k[6:]: v for k, v in r.items() if k.startswith("param.")}).summary
    for c in sweep.RESULT_COLUMNS:
        assert r[c] == one[c], c
    # control helps in every wind case and on every beam
    by = {}
    for row in a:
        by.setdefault((row["seed"], row["mean_speed"], row["beam"]), {})[row["controller"]] = row
    assert all(v["hinf"]["tip_rms"] < v["open"]["tip_rms"] for v in by.values())
    for fig in ("fig_tip_peak.png", "fig_tip_rms.png", "fig_voltage_saturation.png"):
        assert (tmp_path / "dask" / fig).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "results.csv" in (tmp_path / "dask" / "index.html").read_text()


def test_interrupted_sweep_resumes_without_repeating(fmus, tmp_path):
    s = sweep.load(_sweep_file(fmus, tmp_path))
    sweep.run(s, tmp_path / "ref", serial=True, quiet=True)
    out = tmp_path / "resumed"
    t1 = sweep.run(s, out, serial=True, quiet=True, max_chunks=5)
    assert not t1["complete"] and t1["new_chunks"] == 5 and not (out / "results.parquet").exists()
    t2 = sweep.run(s, out, serial=True, quiet=True)
    assert t2["complete"] and t2["new_chunks"] == t2["chunks"] - 5  # finished chunks skipped
    assert _table(out) == _table(tmp_path / "ref")
    # a changed sweep file does not reuse the old chunks
    s.text += "\n# changed\n"
    t3 = sweep.run(s, out, serial=True, quiet=True, max_chunks=1)
    assert t3["new_chunks"] == 1


def test_killed_sweep_process_resumes(fmus, tmp_path):
    """`python -m smartbeam.sweep` killed (SIGKILL, no chance to clean up) after some chunks
    and rerun on the same file: it skips the finished chunks and the table is the
    uninterrupted one; no partial file is left behind."""
    import subprocess
    import sys
    f = _sweep_file(fmus, tmp_path, seeds=4, chunk=2, duration=2.0)
    sweep.run(sweep.load(f), tmp_path / "ref", serial=True, quiet=True)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "smartbeam.sweep", str(f), "--out", str(out), "--serial", "--quiet"]
    p = subprocess.Popen(cmd)
    t0 = time.time()
    while time.time() - t0 < 120 and len(list(out.glob("chunks/*/chunk-*.parquet"))) < 2:
        time.sleep(0.02)
    p.kill()
    p.wait()
    before = len(list(out.glob("chunks/*/chunk-*.parquet")))
    assert not (out / "results.parquet").exists() and before >= 2
    assert subprocess.run(cmd).returncode == 0
    t = __import__("json").loads((out / "timing.json").read_text())
    assert t["complete"] and t["new_chunks"] == t["chunks"] - before
    assert _table(out) == _table(tmp_path / "ref")
    assert not [q for q in out.rglob("*") if ".tmp" in q.name or q.name.endswith(".partial")]


def test_killed_worker_is_rescheduled(fmus, tmp_path):
    """A 2-worker LocalCluster loses a worker (SIGKILL) mid-sweep: Dask reruns its tasks
    on the survivor (or the restarted worker) and the table is the serial one."""
    from dask.distributed import Client, LocalCluster
    s = sweep.load(_sweep_file(fmus, tmp_path, seeds=4, chunk=2, duration=2.0))
    sweep.run(s, tmp_path / "ref", serial=True, quiet=True)
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=50)
    client = Client(cluster)
    try:
        pids = list(client.run(os.getpid).values())
        out = tmp_path / "killed"
        result = {}
        th = threading.Thread(target=lambda: result.update(
            sweep.run(s, out, scheduler=cluster.scheduler_address, quiet=True)))
        th.start()
        chunk_dir = out / "chunks"
        t0 = time.time()
        while time.time() - t0 < 120 and not any(chunk_dir.glob("*/chunk-*.parquet")):
            time.sleep(0.05)
        at_kill = len(list(chunk_dir.glob("*/chunk-*.parquet")))
        os.kill(pids[0], signal.SIGKILL)
        th.join(timeout=300)
        assert not th.is_alive()
        assert result["complete"]
        done = len(list(chunk_dir.glob("*/chunk-*.parquet")))
        assert 0 < at_kill < done == result["chunks"]  # killed mid-sweep, then completed
        assert _table(out) == _table(tmp_path / "ref")
    finally:
        client.close()
        cluster.close()


def test_bad_sweep_files_are_named(fmus, tmp_path):
    good = _sweep_file(fmus, tmp_path).read_text()
    cases = [
        (good.replace("mean_speed = [6.0, 9.0]", "mean_speed = [6.0, -1.0]"), "wind.mean_speed[1]"),
        (good.replace("E = 0.25", "E = 1.5"), "beams.parameters.E"),
        (good.replace("E = 0.25", "Young = 0.25"), "Young"),
        (good.replace("chunk_size = 2", "chunk_size = 0"), "execution.chunk_size"),
        (good.replace("[execution]", "[execution]\nthreads = 4"), "execution.threads"),
        (good.replace("SmartBeamPlant.fmu", "Missing.fmu"), "plant"),
        (good.replace("duration = 1.0", "duration = nan"), "simulation.duration"),
    ]
    for text, key in cases:
        p = tmp_path / "bad.toml"
        p.write_text(text)
        with pytest.raises(sweep.SweepError) as e:
            s = sweep.load(p)
            sweep.expand(s, smartbeam.Master(str(s.plant)).nominal_parameters())
        assert str(p) in str(e.value) and key in str(e.value), str(e.value)


def test_command_line(fmus, tmp_path):
    import subprocess
    import sys
    f = _sweep_file(fmus, tmp_path, seeds=1)
    r = subprocess.run([sys.executable, "-m", "smartbeam.sweep", str(f), "--out", str(tmp_path / "o"),
                        "--serial", "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert len(_table(tmp_path / "o")) == 16
    r = subprocess.run([sys.executable, "-m", "smartbeam.sweep", str(tmp_path / "none.toml"),
                        "--out", str(tmp_path / "o2"), "--serial"], capture_output=True, text=True)
    assert r.returncode == 1 and "none.toml" in r.stderr
    # the console script of the wheel is the same entry point
    exe = pathlib.Path(sys.executable).parent / "smartbeam-sweep"
    r = subprocess.run([str(exe), str(tmp_path / "none.toml"), "--out", str(tmp_path / "o3")],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "none.toml" in r.stderr


def test_the_example_sweep_file_runs(fmus, tmp_path):
    """examples/sweep.toml, as the README workflow lays it out (the FMUs in out/ beside
    examples/), run by `python -m smartbeam.sweep`. Truths: the file's own arithmetic
    (runs = seeds x speeds x vertices x controllers), the documented column units, and
    the physics (the controller lowers the tip's RMS in every case)."""
    import shutil
    import subprocess
    import sys
    from fmu_build import ROOT
    (tmp_path / "examples").mkdir()
    (tmp_path / "out").mkdir()
    f = tmp_path / "examples" / "sweep.toml"
    shutil.copy(ROOT / "examples" / "sweep.toml", f)
    for name in ("SmartBeamPlant.fmu", "SmartBeamController.fmu"):
        shutil.copy(fmus / name, tmp_path / "out" / name)
    out = tmp_path / "out" / "sweep"
    r = subprocess.run([sys.executable, "-m", "smartbeam.sweep", str(f), "--out", str(out),
                        "--serial", "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    s = sweep.load(f)
    assert len(s.seeds) * len(s.mean_speeds) * 2 ** len(s.parameters) * len(s.controllers) == 48
    t = _table(out)
    assert len(t) == 48
    for col in t[0]:
        assert (col if not col.startswith("param.") else "param.<name>") in sweep.COLUMN_UNITS, col
    for c in sweep.RESULT_COLUMNS:
        assert f"``{c}``" in sweep.__doc__, c
    by_case = {}
    for row in t:
        by_case.setdefault((row["seed"], row["mean_speed"], row["beam"]), {})[row["controller"]] = row
    assert len(by_case) == 24
    for case in by_case.values():
        assert case["hinf"]["tip_rms"] < case["open"]["tip_rms"]
        assert case["open"]["peak_voltage"] == 0.0 < case["hinf"]["peak_voltage"]
