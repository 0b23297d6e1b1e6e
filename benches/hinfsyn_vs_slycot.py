#!/usr/bin/env python3
"""Anchor benchmark: our H-infinity synthesis vs python-control/slycot (SB10AD).

For the default beam (ne = 4, the paper's problem) and refined meshes
(ne = 10, 20, 50) this script

1. builds the weighted generalized plant with ``smartbeam synth --plant-only``
   (so both synthesizers see exactly the same plant_generalized.json);
2. runs python-control ``hinfsyn`` (SLICOT SB10AD, gamma iteration inside) and
   times it;
3. runs ``smartbeam synth --plant FILE`` (our lti::hinfsyn + verification) and
   reads its in-process synthesis time from synth_summary.json;
4. verifies BOTH controllers independently of both codes: the lower LFT is
   formed here with numpy, its poles checked, and its H-infinity norm found by
   a dense log sweep of sigma_max (scipy SVD per point) refined by a bounded
   scalar search around every local peak (a lower bound that converges to the
   norm; resonance peaks are resolved by the refinement);
5. prints gamma from each, each verified norm, and the time ratio.

Targets: our gamma within 1 % of slycot's wherever slycot's
controller verifies; ours verifies everywhere; ours >= 5x faster on the
default; ne = 50 under 10 s.

For fine meshes the measured/regulated nodes are the four patch-end nodes and
the disturbance enters at their force and moment DOFs (2*4 = 8 channels), and
the design model keeps every mode (design_modes = "all": the kernels are
compared on the large problem), so P has 4*ne + 4 + 4 + 4 + 8 states (220 at
ne = 50). The patches sit on
[0, .2], [.2, .5], [.5, .8], [.8, 1] so their ends are element boundaries for
every ne in the sweep.

Usage: python benches/hinfsyn_vs_slycot.py [--bin target/release/smartbeam]
           [--ne 4 10 20 50] [--points 4000]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

PATCH_ENDS = [0.2, 0.5, 0.8, 1.0]


def config_text(ne):
    """Config for mesh ne; ne = 4 is the untouched default problem."""
    if ne == 4:
        return ""
    nodes = [round(x * ne) for x in PATCH_ENDS]
    dofs = []
    for k in nodes:
        dofs += [2 * k - 1, 2 * k]
    starts = [0.0] + PATCH_ENDS[:-1]
    patches = "".join(
        f"[[beam.patches]]\nstart = {a}\nend = {b}\n\n" for a, b in zip(starts, PATCH_ENDS)
    )
    return (
        f"[beam]\nelements = {ne}\n\n{patches}"
        f"[control]\ndesign_modes = \"all\"\ndisturbance = {{ dofs = {dofs} }}\n"
        f"measured = {{ nodes = {nodes} }}\nregulated = {{ nodes = {nodes} }}\n"
    )


def load_plant(path):
    with open(path) as f:
        d = json.load(f)
    m = {k: np.array(d[k], dtype=float).reshape(
        {"A": (d["nstates"], d["nstates"]), "B1": (d["nstates"], d["nw"]),
         "B2": (d["nstates"], d["nu"]), "C1": (d["nz"], d["nstates"]),
         "C2": (d["ny"], d["nstates"]), "D11": (d["nz"], d["nw"]),
         "D12": (d["nz"], d["nu"]), "D21": (d["ny"], d["nw"]),
         "D22": (d["ny"], d["nu"])}[k]) for k in
         ["A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22"]}
    return m, d["ny"], d["nu"]


def load_controller(path):
    with open(path) as f:
        k = json.load(f)
    ny, nu = len(k["inputs"]), len(k["outputs"])
    n = len(k["A"])
    A = np.array(k["A"], dtype=float).reshape(n, n)
    B = np.array(k["B"], dtype=float).reshape(n, ny)
    C = np.array(k["C"], dtype=float).reshape(nu, n)
    D = np.array(k["D"], dtype=float).reshape(nu, ny)
    return A, B, C, D


def lft(p, k):
    """Lower LFT F_l(P, K) with u = K y (positive feedback), D22 allowed."""
    Ak, Bk, Ck, Dk = k
    A, B1, B2, C1, C2 = p["A"], p["B1"], p["B2"], p["C1"], p["C2"]
    D11, D12, D21, D22 = p["D11"], p["D12"], p["D21"], p["D22"]
    R = np.linalg.inv(np.eye(D22.shape[0]) - D22 @ Dk)
    yx, yk, yw = R @ C2, R @ D22 @ Ck, R @ D21
    ux, uk, uw = Dk @ yx, Ck + Dk @ yk, Dk @ yw
    Acl = np.block([[A + B2 @ ux, B2 @ uk], [Bk @ yx, Ak + Bk @ yk]])
    Bcl = np.vstack([B1 + B2 @ uw, Bk @ yw])
    Ccl = np.hstack([C1 + D12 @ ux, D12 @ uk])
    Dcl = D11 + D12 @ uw
    return Acl, Bcl, Ccl, Dcl


def verified_norm(sys, points):
    """(stable, max Re pole, H-inf norm estimate) by sweep + peak refinement.

    The transfer matrix is evaluated through a Hessenberg form of A (computed
    once, scipy) so each point costs O(n^2); the sweep covers 1e-3..1e6 rad/s
    beyond every pole's modulus."""
    A, B, C, D = sys
    poles = np.linalg.eigvals(A)
    maxre = float(np.max(poles.real))
    if maxre >= 0:
        return False, maxre, float("inf")
    # Exact (power-of-two) diagonal balancing first: the plant's states range
    # from 1e-6 m to 1e4 rad/s and unbalanced solves of jwI - H are needlessly
    # ill-conditioned. Remaining rcond warnings at resonances are expected.
    Ab, (T, _) = sla.matrix_balance(A, permute=False, separate=True)
    B, C, A = B / T[:, None], C * T[None, :], Ab
    H, Q = sla.hessenberg(A, calc_q=True)
    Bq, Cq = Q.T @ B, C @ Q
    n = A.shape[0]

    def sig(w):
        M = 1j * w * np.eye(n) - H
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            X = sla.solve(M, Bq)
        G = Cq @ X + D
        return np.linalg.norm(G, 2)

    mods = np.abs(poles)
    lo = max(1e-3, mods.min() / 100)
    hi = min(1e7, mods.max() * 100)
    ws = np.logspace(np.log10(lo), np.log10(hi), points)
    # add every lightly damped pole's frequency (resonances)
    ws = np.unique(np.concatenate([ws, np.abs(poles.imag[poles.imag > 0])]))
    s = np.array([sig(w) for w in ws])
    best = max(float(s.max()), float(np.linalg.norm(D, 2)))
    for i in np.argsort(s)[::-1][:12]:
        a = ws[max(i - 1, 0)]
        b = ws[min(i + 1, len(ws) - 1)]
        r = minimize_scalar(lambda lw: -sig(np.exp(lw)), bounds=(np.log(a), np.log(b)),
                            method="bounded", options={"xatol": 1e-10})
        best = max(best, -r.fun)
    return True, maxre, best


def _slycot_child(p, ny, nu, q):
    import control as ct
    B = np.hstack([p["B1"], p["B2"]])
    C = np.vstack([p["C1"], p["C2"]])
    D = np.block([[p["D11"], p["D12"]], [p["D21"], p["D22"]]])
    P = ct.ss(p["A"], B, C, D)
    t0 = time.perf_counter()
    try:
        K, _, gam, _ = ct.hinfsyn(P, ny, nu)
    except Exception as e:  # SB10AD refuses some plants; that is a result
        q.put((None, None, time.perf_counter() - t0, str(e).splitlines()[0][:60]))
        return
    q.put((float(gam), (K.A, K.B, K.C, K.D), time.perf_counter() - t0, ""))


def run_slycot(p, ny, nu, timeout):
    """python-control/SB10AD in a child process, killed after `timeout` s
    (its gamma iteration can run for tens of minutes on the larger plants)."""
    import multiprocessing as mp
    q = mp.Queue()
    child = mp.Process(target=_slycot_child, args=(p, ny, nu, q))
    t0 = time.perf_counter()
    child.start()
    try:
        return q.get(timeout=timeout)
    except Exception:
        return None, None, time.perf_counter() - t0, f"timeout after {timeout:.0f} s"
    finally:
        child.terminate()
        child.join()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join("target", "release", "smartbeam"))
    ap.add_argument("--ne", type=int, nargs="+", default=[4, 10, 20, 50])
    ap.add_argument("--points", type=int, default=3000)
    ap.add_argument("--slycot-timeout", type=float, default=120.0,
                    help="seconds before slycot is given up on (reported as timeout)")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for ne in a.ne:
            d = os.path.join(tmp, f"ne{ne}")
            os.makedirs(d)
            cfgp = os.path.join(d, "cfg.toml")
            with open(cfgp, "w") as f:
                f.write(config_text(ne))
            subprocess.run([a.bin, "synth", "--config", cfgp, "--plant-only", "--out", d],
                           check=True, stdout=subprocess.DEVNULL)
            pf = os.path.join(d, "plant_generalized.json")
            p, ny, nu = load_plant(pf)
            g_s, k_s, t_s, err = run_slycot(p, ny, nu, a.slycot_timeout)
            ours = os.path.join(d, "ours")
            t0 = time.perf_counter()
            r = subprocess.run([a.bin, "synth", "--config", cfgp, "--plant", pf, "--out", ours],
                               capture_output=True, text=True)
            t_wall = time.perf_counter() - t0
            if r.returncode != 0:
                rows.append((ne, p["A"].shape[0], g_s, None, None, None, t_s, None, t_wall,
                             err, "ours failed: " + r.stderr.strip()[:80]))
                continue
            with open(os.path.join(ours, "synth_summary.json")) as f:
                summ = json.load(f)
            g_o = summ["verification"]["gamma"]
            t_o = summ["verification"]["synthesis_time_s"]
            ok_o, _, n_o = verified_norm(lft(p, load_controller(os.path.join(ours, "controller.json"))), a.points)
            n_s = None
            if k_s is not None:
                ok_s, _, n_s = verified_norm(lft(p, k_s), a.points)
            rows.append((ne, p["A"].shape[0], g_s, n_s, g_o, n_o if ok_o else float("inf"),
                         t_s, t_o, t_wall, err, ""))
    print(f"{'ne':>3} {'n':>4} | {'slycot gamma':>12} {'verified':>10} | {'ours gamma':>10} "
          f"{'verified':>10} | {'t_slycot':>9} {'t_ours':>8} {'ratio':>6} {'wall':>6} | notes")
    for ne, n, gs, ns, go, no, ts, to, tw, err, note in rows:
        f = lambda v, w=10: f"{v:{w}.5g}" if v is not None else f"{'-':>{w}}"
        notes = []
        if gs is not None and ns is not None:
            sv = ns <= gs * 1.01
            notes.append("slycot " + ("verifies" if sv else f"FAILS ({ns / gs:.2f}x its gamma)"))
            if sv and go is not None:
                notes.append(f"dgamma {100 * (go - gs) / gs:+.2f}%")
        if err:
            notes.append("slycot error: " + err)
        if go is not None and no is not None:
            notes.append("ours " + ("verifies" if no <= go * (1 + 1e-5) else f"FAILS ({no / go:.3f}x)"))
        if note:
            notes.append(note)
        ratio = ts / to if (to and ts) else None
        print(f"{ne:>3} {n:>4} | {f(gs, 12)} {f(ns)} | {f(go)} {f(no)} | {f(ts, 9)} {f(to, 8)} "
              f"{f(ratio, 6)} {f(tw, 6)} | {'; '.join(notes)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
