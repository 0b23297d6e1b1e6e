#!/usr/bin/env python3
"""Speed targets of the reduced design on finer meshes, each beside its
baseline measured in the same run.

    smartbeam synth  at beam.elements = 64                 target <= 3 s wall
    smartbeam robust at beam.elements = 20                 target <= 15 s wall
    smartbeam robust --dk --order 40 at the default beam   target <= 60 s wall

The baseline of `synth` is the same command with `[control] design_modes = "all"`
(the design model is the whole FE model). The baseline of `robust` is the same
command on the default 4-element beam, where the default `design_modes = 8` keeps
every mode: the 20-element run's uncertain plant is the same size (the design
model's modes and the cover of the others), so the ratio shows what the mesh
costs; `--robust-full` also runs it with `[uncertainty] model = "full"` (every FE
mode in the LFT: about 13 minutes at 20 elements). On the default beam the D-K
baseline (`design_modes = "all"`) is the same computation: it is run only with
`--dk-baseline`; without it the D-K row shows its ratio to the default beam's
`robust` of the same run, a figure that carries over between machines.

Each run prints the load average before and after it and the CPU time (user +
system of the child) beside the wall time: the machine may be shared, and a
wall time measured while others build is an upper bound. The robust runs also
print the stage split of `robust_summary.json` (where the time went) and the
sampled plants' state count (the full plant's).

Usage: python benches/mesh_bench.py [--bin target/.../smartbeam] [--skip synth,robust,dk]
           [--dk-baseline] [--robust-full] [--robust-elements 20] [--synth-elements 64]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load():
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def run(cmd):
    print(f"[{load()} before: {' '.join(os.path.basename(c) if i == 0 else c for i, c in enumerate(cmd))}]",
          flush=True)
    t0 = time.time()
    r0 = os.times()
    p = subprocess.run(cmd, capture_output=True, text=True)
    r1 = os.times()
    wall = time.time() - t0
    cpu = (r1.children_user - r0.children_user) + (r1.children_system - r0.children_system)
    print(f"[{load()} after]", flush=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return wall, cpu, p.stdout


def config(path, elements=None, design_modes=None, lft_model=None):
    lines = []
    if elements is not None:
        lines += ["[beam]", f"elements = {elements}"]
    if design_modes is not None:
        lines += ["[control]", f"design_modes = {design_modes}"]
    if lft_model is not None:
        lines += ["[uncertainty]", f'model = "{lft_model}"']
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def stages(out):
    with open(os.path.join(out, "robust_summary.json")) as f:
        s = json.load(f)
    split = ", ".join(f"{name} {sec:.1f} s" for name, sec in s["stage_seconds"])
    hinf = s["hinf"]
    up = s["uncertain_plant"]
    line = (f"    P_Delta: model {up['model']}, {up['modes_kept']} of {up['modes_total']} modes, {up['states']} states,"
            f" {up['uncertainty_channels']} parameter channels"
            + (f", cover {up['cover']['outputs']}x{up['cover']['inputs']} valid below {up['cover']['valid_below_hz']:.0f} Hz"
               if up.get("cover") else "") + "\n")
    line += (f"    RS mu [{hinf['rs']['peak_lower']:.4f}, {hinf['rs']['peak_upper']:.4f}]"
            f"  RP mu [{hinf['rp']['peak_lower']:.4f}, {hinf['rp']['peak_upper']:.4f}]"
            f"  H-inf order {hinf['controller_order']}; sampled plants {s['hinf_samples']['plant_states']} states,"
            f" {s['hinf_samples']['unstable']} of {s['hinf_samples']['samples']} unstable")
    if s.get("dk") and s["dk"].get("report"):
        r = s["dk"]["report"]
        line += (f"\n    D-K: RS mu [{r['rs']['peak_lower']:.4f}, {r['rs']['peak_upper']:.4f}]"
                 f"  RP mu [{r['rp']['peak_lower']:.4f}, {r['rp']['peak_upper']:.4f}]  order {r['controller_order']}")
    return line + "\n    stages: " + split


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "x86_64-unknown-linux-gnu", "release", "smartbeam"),
                    help="the smartbeam binary (default: the product build of scripts/build.sh)")
    ap.add_argument("--skip", default="", help="comma-separated: synth, robust, dk")
    ap.add_argument("--dk-baseline", action="store_true",
                    help="also run the D-K command with design_modes = \"all\" (the same computation on the default beam)")
    ap.add_argument("--robust-full", action="store_true",
                    help='also run the robust command with [uncertainty] model = "full" (every FE mode in the LFT)')
    ap.add_argument("--synth-elements", type=int, default=64)
    ap.add_argument("--robust-elements", type=int, default=20)
    args = ap.parse_args()
    skip = set(filter(None, args.skip.split(",")))
    tmp = tempfile.mkdtemp(prefix="mesh_bench_")
    rows = []

    def measure(name, target, cmd_for, baseline=True, report=None, base_label='design_modes = "all"'):
        """cmd_for(base) -> (command, output directory)."""
        cmd, out = cmd_for(False)
        wall, cpu, _ = run(cmd)
        if report:
            print(report(out))
        row = [name, target, wall, cpu, None, None, base_label]
        if baseline:
            cmd, out = cmd_for(True)
            bw, bc, _ = run(cmd)
            if report:
                print(report(out))
            row[4:6] = [bw, bc]
        rows.append(row)

    def command(tag, base, *args_, elements=None, design_modes=None, lft_model=None):
        name = f"{tag}_{'base' if base else 'new'}"
        c = config(os.path.join(tmp, name + ".toml"), elements, design_modes, lft_model)
        out = os.path.join(tmp, name)
        return [args.bin, *args_, "--config", c, "--out", out], out

    if "synth" not in skip:
        n = args.synth_elements

        def synth(base):
            return command("synth", base, "synth", elements=n, design_modes='"all"' if base else None)
        measure(f"synth, {n} elements", 3.0, synth)
    if "robust" not in skip:
        n = args.robust_elements

        def robust(base):
            return command("robust", base, "robust", "--quiet", elements=None if base else n)
        measure(f"robust, {n} elements", 15.0, robust, report=stages, base_label="default beam")
        if args.robust_full:
            def robust_full(base):
                return command("robust_full", base, "robust", "--quiet", elements=n, lft_model="full")
            measure(f'robust, {n} elements, model = "full"', 15.0, robust_full, baseline=False, report=stages)
    if "dk" not in skip:
        def dk(base):
            return command("dk", base, "robust", "--quiet", "--dk", "--order", "40",
                           design_modes='"all"' if base else None)
        measure("robust --dk --order 40, default beam", 60.0, dk, baseline=args.dk_baseline, report=stages)
        # Without its own baseline, the D-K row stands beside the default beam's
        # `robust` of this run (the H-inf analysis the D-K command starts with): a
        # ratio that carries over to a faster or slower machine.
        robust_base = next((r for r in rows if r[0].startswith("robust, ") and r[4] is not None), None)
        if not args.dk_baseline and robust_base is not None:
            rows[-1][4:7] = [robust_base[4], robust_base[5], "default-beam robust"]

    print(f"\n{'command':46s} {'wall':>8s} {'CPU':>8s} {'target':>8s}   baseline")
    failed = False
    for name, target, wall, cpu, bw, bc, label in rows:
        met = wall <= target
        failed |= not met
        base = f"{label}: {bw:7.1f} s ({bc:6.1f} s CPU), ratio {wall / bw:.2f}" if bw is not None else "-"
        print(f"{name:46s} {wall:7.1f}s {cpu:7.1f}s {'<= %.0f s' % target:>8s} {'met' if met else 'NOT met':8s} {base}")
    print(f"({load()}; wall times measured while others use the machine are upper bounds)")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
