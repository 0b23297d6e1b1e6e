#!/usr/bin/env python3
"""Cross-check of smartbeam's μ bounds and D-K iteration against dkpy 0.1.9
(python-control + cvxpy), on the same uncertain plant, block structure and
frequency grid.

The script installs benches/requirements-dkpy.txt into its own venv
(`.venv-dkpy/` beside the repository's `.venv/`) and re-runs itself there.
It then

1. runs `smartbeam synth` (the H-inf controller) and `smartbeam robust` (the
   μ analysis, which also writes `uncertain_plant.json`), timing the latter;
2. closes P_Δ of uncertain_plant.json with the controller (numpy), evaluates
   N(jω) on the file's grid, and computes dkpy's `SsvLmiBisection` upper bound
   (an LMI solved by Clarabel per frequency). dkpy 0.1.9 has no real blocks
   ("Real diagonal perturbations are not yet supported"), so it gets the
   complex relaxation: each repeated real scalar `δ I_k` becomes k
   independent complex scalars (1×1 `ComplexFullBlock`s; its
   `ComplexDiagonalBlock` fails on this plant with a dimension error). That
   structure contains ours, so dkpy's value bounds the mixed μ from above
   and smartbeam's mixed lower bound must not exceed it;
3. prints, per frequency, smartbeam's RS/RP lower and upper bounds beside
   dkpy's complex RS/RP upper bound, the orderings, and both wall times;
4. with --dk, runs dkpy's `DkIterFixedOrder` (HinfSynSlicot, fit order 1)
   and `smartbeam robust --dk` and prints both μ peaks and times.

Usage: python benches/dkpy_compare.py [--bin target/release/smartbeam]
           [--stride 1] [--dk] [--iterations 3]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, ".venv-dkpy")
REQ = os.path.join(ROOT, "benches", "requirements-dkpy.txt")


def ensure_venv():
    if os.environ.get("SMARTBEAM_DKPY_VENV") == "1":
        return
    py = os.path.join(VENV, "bin", "python")
    if not os.path.exists(py):
        subprocess.run([sys.executable, "-m", "venv", VENV], check=True)
    stamp = os.path.join(VENV, ".requirements")
    want = open(REQ).read()
    if not os.path.exists(stamp) or open(stamp).read() != want:
        subprocess.run([py, "-m", "pip", "install", "--quiet", "-r", REQ], check=True)
        open(stamp, "w").write(want)
    env = dict(os.environ, SMARTBEAM_DKPY_VENV="1")
    sys.exit(subprocess.run([py, os.path.abspath(__file__)] + sys.argv[1:], env=env).returncode)


def main():
    ensure_venv()
    import numpy as np
    import control
    import dkpy

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "smartbeam"))
    ap.add_argument("--stride", type=int, default=1, help="use every n-th grid point for dkpy")
    ap.add_argument("--dk", action="store_true")
    ap.add_argument("--iterations", type=int, default=3)
    args = ap.parse_args()
    out = tempfile.mkdtemp(prefix="dkpy_compare_")
    subprocess.run([args.bin, "synth", "--out", os.path.join(out, "synth")], check=True, capture_output=True)
    t0 = time.time()
    subprocess.run([args.bin, "robust", "--quiet", "--out", os.path.join(out, "rob")], check=True)
    t_ours = time.time() - t0
    up = json.load(open(os.path.join(out, "rob", "uncertain_plant.json")))
    k = json.load(open(os.path.join(out, "synth", "controller.json")))
    A, B, C, D = (np.array(up[x]) for x in "ABCD")
    p = up["partition"]
    ny, nu = p["y"], p["u"]
    P = control.ss(A, B, C, D)
    K = control.ss(*(np.array(k[x]) for x in "ABCD"))
    # u = K y in the positive-feedback convention of controller.json
    N = P.lft(K, nu, ny) if hasattr(P, "lft") else control.lft(P, K, nu, ny)
    ours = np.genfromtxt(os.path.join(out, "rob", "mu.csv"), delimiter=",", names=True)
    freqs = ours["freq_hz"][:: args.stride]
    nzd, nwd = p["z_delta"], p["w_delta"]

    def blocks(perf):
        bl = []
        for b in up["blocks"]:
            if b["kind"] == "full":
                bl.append(dkpy.ComplexFullBlock(b["w_dim"], b["z_dim"]))
            else:  # repeated real scalar -> independent complex scalars
                bl.extend(dkpy.ComplexFullBlock(1, 1) for _ in range(b["size"]))
        if perf:
            bl.append(dkpy.ComplexFullBlock(p["w"], p["z"]))
        return bl

    resp = np.stack([N(2j * np.pi * f) if callable(N) else N.__call__(2j * np.pi * f) for f in freqs])
    ssv = dkpy.SsvLmiBisection(n_jobs=-1) if "n_jobs" in dkpy.SsvLmiBisection.__init__.__code__.co_varnames else dkpy.SsvLmiBisection()
    t0 = time.time()
    # dkpy wants N_omega as (outputs, inputs, frequencies)
    rp = ssv.compute_ssv(np.moveaxis(resp, 0, -1), blocks(True))[0]
    rs = ssv.compute_ssv(np.moveaxis(resp[:, :nzd, :nwd], 0, -1), blocks(False))[0]
    t_dkpy = time.time() - t0
    print(f"{'freq_hz':>10} | {'RS lo':>8} {'RS up':>8} {'dkpy RS':>8} | {'RP lo':>8} {'RP up':>8} {'dkpy RP':>8}")
    bad = 0
    idx = {round(f, 6): i for i, f in enumerate(ours["freq_hz"])}
    for j, f in enumerate(freqs):
        i = idx[round(f, 6)]
        row = ours[i]
        ok = row["rs_lower"] <= rs[j] * (1 + 1e-6) and row["lower"] <= rp[j] * (1 + 1e-6)
        bad += not ok
        print(f"{f:10.4f} | {row['rs_lower']:8.4f} {row['rs_upper']:8.4f} {rs[j]:8.4f} | "
              f"{row['lower']:8.4f} {row['upper']:8.4f} {rp[j]:8.4f}{'' if ok else '  <- lower > complex mu'}")
    print(f"\npeaks: smartbeam RS [{ours['rs_lower'].max():.4f}, {ours['rs_upper'].max():.4f}] "
          f"RP [{ours['lower'].max():.4f}, {ours['upper'].max():.4f}]; dkpy complex RS {rs.max():.4f} RP {rp.max():.4f}")
    print(f"wall time: smartbeam robust (whole analysis, {len(ours)} points, mixed μ) {t_ours:.1f} s; "
          f"dkpy SsvLmiBisection ({len(freqs)} points, complex μ, RS + RP) {t_dkpy:.1f} s")
    print("ordering smartbeam mixed lower <= dkpy complex upper: " + ("holds everywhere" if bad == 0 else f"VIOLATED at {bad} points"))
    if args.dk:
        omega = 2 * np.pi * freqs
        dk = dkpy.DkIterFixedOrder(
            controller_synthesis=dkpy.HinfSynSlicot(),
            structured_singular_value=dkpy.SsvLmiBisection(),
            d_scale_fit=dkpy.DScaleFitSlicot(),
            n_iterations=args.iterations,
            fit_order=1,
        )
        t0 = time.time()
        Kd, Nd, mu_d, _, _ = dk.synthesize(P, ny, nu, omega, blocks(True))
        t_dk = time.time() - t0
        t0 = time.time()
        r = subprocess.run([args.bin, "robust", "--quiet", "--dk", "--order", "40", "--out", os.path.join(out, "dk")],
                           check=True, capture_output=True, text=True)
        t_ours_dk = time.time() - t0
        print(r.stdout)
        print(f"dkpy D-K ({args.iterations} iterations, complex μ): μ peak {float(np.max(mu_d)):.4f}, "
              f"controller order {Kd.nstates}, {t_dk:.1f} s; smartbeam robust --dk --order 40: {t_ours_dk:.1f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
