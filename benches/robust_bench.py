#!/usr/bin/env python3
"""Benchmark of `smartbeam robust` against the stored result of the code before
the fast μ bounds.

Runs the release binary on the default beam and grid,

    smartbeam robust --quiet --out OUT            (analysis of the H-inf controller)
    smartbeam robust --quiet --dk --order N ...   (with --dk)

times each run (with --dk also printing every K-step's γ over the μ peak
of the loop it produced, against the 1.10 target), prints the old figures
stored beside the reference data
(benches/data/mu_reference_ca5700e.json: wall and CPU time of the same
commands at commit ca5700e) and checks the μ bounds of `mu.csv` at every grid
point against benches/data/mu_reference_ca5700e.csv:

    new upper <= old upper * 1.01   and   new lower >= old lower * 0.99

for RP and RS, and that a 4-thread pool gives the same mu.csv byte for
byte (the bounds must not depend on the machine). It prints every
violation and says whether the check passed;
the exit code is 1 if it did not. `--baseline` also rebuilds the reference
commit in a temporary git worktree and times it in the same run (about 10
minutes of build and 5 of analysis on 2 cores), so the ratio is measured on
one machine state rather than against the stored figure.

The machine may be shared: each run prints the load average before and
after it, and the CPU time (user + system of the child) beside the wall time.

Usage: python benches/robust_bench.py [--bin target/release/smartbeam]
           [--dk] [--order 40] [--baseline]
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "benches", "data")
REF_COMMIT = "ca5700e"


def read_mu(path):
    with open(path) as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def load():
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def run(cmd, cwd=None, env=None):
    print(f"[{load()} before: {' '.join(os.path.basename(c) if i == 0 else c for i, c in enumerate(cmd))}]")
    t0 = time.time()
    r0 = os.times()
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env)
    r1 = os.times()
    wall = time.time() - t0
    cpu = (r1.children_user - r0.children_user) + (r1.children_system - r0.children_system)
    print(f"[{load()} after]")
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return wall, cpu, p.stdout


def check(new, old):
    """Pointwise check; returns the list of violations (text)."""
    bad = []
    by_f = {round(r["freq_hz"], 4): r for r in old}
    matched = 0
    for r in new:
        o = by_f.get(round(r["freq_hz"], 4))
        if o is None:
            continue
        matched += 1
        for up, lo, name in (("upper", "lower", "RP"), ("rs_upper", "rs_lower", "RS")):
            if r[up] > o[up] * 1.01:
                bad.append(f"{r['freq_hz']:10.4f} Hz {name} upper {r[up]:.5g} > 1.01 x old {o[up]:.5g}")
            if r[lo] < o[lo] * 0.99:
                bad.append(f"{r['freq_hz']:10.4f} Hz {name} lower {r[lo]:.5g} < 0.99 x old {o[lo]:.5g}")
    return matched, bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "x86_64-unknown-linux-gnu", "release", "smartbeam"),
                    help="the smartbeam binary (default: the product build of scripts/build.sh)")
    ap.add_argument("--dk", action="store_true", help="also time robust --dk --order N")
    ap.add_argument("--order", type=int, default=40)
    ap.add_argument("--baseline", action="store_true", help="rebuild and time the reference commit too")
    args = ap.parse_args()
    with open(os.path.join(DATA, f"mu_reference_{REF_COMMIT}.json")) as f:
        meta = json.load(f)
    old = read_mu(os.path.join(DATA, f"mu_reference_{REF_COMMIT}.csv"))
    out = tempfile.mkdtemp(prefix="robust_bench_")
    wall, cpu, stdout = run([args.bin, "robust", "--quiet", "--out", os.path.join(out, "an")])
    print(stdout.strip())
    new = read_mu(os.path.join(out, "an", "mu.csv"))
    # The bounds must not depend on the machine: the same analysis in a
    # 4-thread pool gives the same mu.csv, byte for byte.
    run([args.bin, "robust", "--quiet", "--out", os.path.join(out, "an4")],
        env=dict(os.environ, RAYON_NUM_THREADS="4"))
    with open(os.path.join(out, "an", "mu.csv"), "rb") as a, open(os.path.join(out, "an4", "mu.csv"), "rb") as b:
        same_on_4_threads = a.read() == b.read()
    print(f"mu.csv with 4 worker threads {'identical' if same_on_4_threads else 'DIFFERS'} (default pool)")
    o = meta["analysis"]
    print(f"\nsmartbeam robust            new: {wall:7.1f} s wall {cpu:7.1f} s CPU"
          f"   old ({REF_COMMIT}): {o['wall_s']:7.1f} s wall {o['cpu_s']:7.1f} s CPU"
          f"   speed-up x{o['cpu_s'] / max(cpu, 1e-9):.1f} (CPU)   target <= 10 s wall")
    if args.dk:
        wall_dk, cpu_dk, stdout_dk = run([args.bin, "robust", "--quiet", "--dk", "--order", str(args.order),
                                          "--out", os.path.join(out, "dk")])
        print(stdout_dk.strip())
        d = meta["dk"]
        print(f"smartbeam robust --dk --order {args.order}  new: {wall_dk:7.1f} s wall {cpu_dk:7.1f} s CPU"
              f"   old (--order {d['order']}): {d['wall_s']:7.1f} s wall {d['cpu_s']:7.1f} s CPU   target <= 90 s wall")
        # every K-step's gamma against the mu peak of the loop it produced
        with open(os.path.join(out, "dk", "robust_summary.json")) as f:
            its = json.load(f)["dk"]["iterations"][1:]
        ratios = [it["gamma"] / it["mu_peak"] for it in its]
        print("K-step gamma / mu peak it produces: " + ", ".join(f"{r:.3f}" for r in ratios)
              + f"   target <= 1.10 at every K-step: {'met' if max(ratios) <= 1.10 else 'NOT met'}")
    if args.baseline:
        wt = tempfile.mkdtemp(prefix="robust_bench_ref_")
        subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", wt, REF_COMMIT], check=True)
        try:
            subprocess.run(["cargo", "build", "--release", "-p", "smartbeam-tools"], cwd=wt, check=True)
            bw, bc, _ = run([os.path.join(wt, "target", "release", "smartbeam"), "robust",
                             "--out", os.path.join(out, "ref")])
            print(f"baseline {REF_COMMIT} measured now: {bw:.1f} s wall {bc:.1f} s CPU; "
                  f"ratio old/new x{bw / max(wall, 1e-9):.1f} (wall)")
        finally:
            subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", wt])
    matched, bad = check(new, old)
    print(f"\nμ bounds at {matched} grid points (of {len(new)} new, {len(old)} stored):")
    for b in bad:
        print("  " + b)
    peak = lambda rows, k: max(r[k] for r in rows)
    print(f"  RP upper peak new {peak(new, 'upper'):.4f} old {peak(old, 'upper'):.4f}; "
          f"RS upper peak new {peak(new, 'rs_upper'):.4f} old {peak(old, 'rs_upper'):.4f}")
    if not same_on_4_threads:
        bad.append("mu.csv differs between the default and a 4-thread pool")
    if bad:
        print(f"CHECK FAILED: {len(bad)} violations of new upper <= 1.01 old upper / new lower >= 0.99 old lower")
        sys.exit(1)
    print("CHECK PASSED: at every grid point new upper <= 1.01 x old upper and new lower >= 0.99 x old lower")


if __name__ == "__main__":
    main()
