"""Monte-Carlo sweep throughput: runs/s serially, on 1 and 2 Dask workers, and through fmpy.

    python benches/sweep_bench.py [--runs N] [--duration S] [--fmpy-runs M]

Builds the default plant and H∞ controller FMUs, writes a sweep of N runs (seeds x the
vertices of the uncertainty box, closed loop, `--duration` s at 1 kHz, default 60 s), and times it three ways in this one process:

- serially in this process (`smartbeam.sweep.run(serial=True)`);
- on a `LocalCluster` of 1 worker and of 2 workers (one thread each), started and
  warmed before the clock starts (cluster start-up is printed separately);
- M runs of the same rows driven through fmpy's `FMU2Slave` loop (tests/master.py,
  the same FMUs, the same seeded wind pressure) for the ratio native / fmpy.

It prints runs/s, the speed-up from 1 to 2 workers (target >= 1.7 on 2 cores) and the
per-run overhead on a worker: (chunk wall time - co-simulation loop time) / loop time
(target <= 20 %), where the chunk time covers everything a worker does per run (FMU
instantiation and set-up, the wind synthesis, the summary) and the loop time is the
master's stepping loop itself. The three tables must be identical (checked).
"""
from __future__ import annotations

import argparse
import os
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import numpy as np  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402

import fmu_build  # noqa: E402
import master  # noqa: E402
import smartbeam  # noqa: E402
import smartbeam.sweep as sweep  # noqa: E402


def write_sweep(d: pathlib.Path, fmus: pathlib.Path, runs: int, duration: float, chunk: int) -> pathlib.Path:
    seeds = max(1, runs // 16)  # 16 vertices of (E, rho, damping, d31)
    p = d / "bench_sweep.toml"
    p.write_text(f"""
plant = "{fmus / 'SmartBeamPlant.fmu'}"
[controllers]
hinf = "{fmus / 'SmartBeamController.fmu'}"
[simulation]
duration = {duration}
step = 0.001
ramp = 2.0
[wind]
seeds = {{ first = 1, count = {seeds} }}
mean_speed = [9.0]
[beams]
method = "vertices"
[beams.parameters]
E = 0.25
rho = 0.25
damping = 0.25
d31 = 0.25
[execution]
chunk_size = {chunk}
""")
    return p


def table(out: pathlib.Path) -> list:
    return pq.read_table(out / "results.parquet").to_pylist()


def timed_cluster(s, out: pathlib.Path, n: int) -> tuple[dict, float]:
    from dask.distributed import Client, LocalCluster
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=50)
    client = Client(cluster)
    client.run(lambda: None)
    start = time.perf_counter() - t0
    try:
        t = sweep.run(s, out, scheduler=cluster.scheduler_address, quiet=True)
    finally:
        client.close()
        cluster.close()
    return t, start


def fmpy_runs(s, rows: list, fmus: pathlib.Path, m: int) -> float:
    """Seconds per run of the first `m` rows through fmpy's FMU2Slave loop."""
    plant, ctrl = fmus / "SmartBeamPlant.fmu", fmus / "SmartBeamController.fmu"
    native = smartbeam.Master(str(plant), str(ctrl))
    h = s.step
    n = int(round(s.duration / h))
    total = 0.0
    for row in rows[:m]:
        params = {k[len("param."):]: v for k, v in row.items() if k.startswith("param.")}
        wind = smartbeam.WindSpec(seed=row["seed"], mean_speed=row["mean_speed"],
                                  turbulence_intensity=row["turbulence_intensity"], **s.wind_extra)
        ref = native.run(duration=s.duration, step=h, wind=wind, ramp=s.ramp,
                         plant_set=params, signals=True)
        p = ref["p_wind"]
        t0 = time.perf_counter()
        rec = master.run_loop(str(plant), str(ctrl), step=h, n_steps=n,
                              wind=lambda t: float(p[min(int(round(t / h)), len(p) - 1)]),
                              plant_start=params)
        total += time.perf_counter() - t0
        tip = f"w[{sum(c.startswith('w[') for c in ref.columns)}]"
        # Same FMUs, same inputs: the fmpy loop must reproduce the native tip record.
        err = np.max(np.abs(rec.plant[tip] - ref[tip])) / np.max(np.abs(ref[tip]))
        if not err < 1e-9:
            raise SystemExit(f"fmpy loop differs from the native master: relative {err:.2e}")
    return total / max(1, m)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=32, help="runs per mode (a multiple of 16)")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds per run")
    ap.add_argument("--chunk", type=int, default=4, help="runs per Dask task")
    ap.add_argument("--fmpy-runs", type=int, default=1)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as td:
        d = pathlib.Path(td)
        fmu_build.run_smartbeam("synth", "--out", str(d))
        fmu_build.run_smartbeam("export", "all", "--controller", str(d / "controller.json"),
                                "--out", str(d))
        s = sweep.load(write_sweep(d, d, args.runs, args.duration, args.chunk))
        rows = sweep.expand(s, smartbeam.Master(str(s.plant)).nominal_parameters())
        n = len(rows)

        t_ser = sweep.run(s, d / "serial", serial=True, quiet=True)
        t_1, start_1 = timed_cluster(s, d / "w1", 1)
        t_2, start_2 = timed_cluster(s, d / "w2", 2)
        if not (table(d / "serial") == table(d / "w1") == table(d / "w2")):
            raise SystemExit("the three tables differ")
        fmpy_s = fmpy_runs(s, rows, d, args.fmpy_runs) if args.fmpy_runs > 0 else float("nan")

    def rate(t):
        return t["runs"] / t["wall_seconds"]

    def overhead(t):
        return (t["chunk_seconds"] - t["loop_seconds"]) / t["loop_seconds"]

    print(f"{n} runs of {args.duration:g} s at 1 kHz ({int(args.duration * 1000)} steps), "
          f"chunks of {args.chunk}; {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.2f}")
    print(f"serial (in process) : {rate(t_ser):8.2f} runs/s   overhead {overhead(t_ser):6.1%}")
    print(f"dask, 1 worker      : {rate(t_1):8.2f} runs/s   overhead {overhead(t_1):6.1%}"
          f"   (cluster start {start_1:.1f} s, not timed)")
    print(f"dask, 2 workers     : {rate(t_2):8.2f} runs/s   overhead {overhead(t_2):6.1%}"
          f"   (cluster start {start_2:.1f} s, not timed)")
    print(f"speed-up 1 -> 2 workers: {rate(t_2) / rate(t_1):.2f} x (target >= 1.7)")
    print(f"co-simulation loop per run: {t_2['loop_seconds'] / n * 1e3:.1f} ms; "
          f"worker overhead per run {(t_2['chunk_seconds'] - t_2['loop_seconds']) / n * 1e3:.1f} ms "
          f"(target <= 20 % of the loop)")
    if args.fmpy_runs > 0:
        print(f"fmpy FMU2Slave loop : {1 / fmpy_s:8.3f} runs/s ({args.fmpy_runs} run(s), same "
              f"tip record to 1e-9); native serial / fmpy = {rate(t_ser) * fmpy_s:.0f} x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
