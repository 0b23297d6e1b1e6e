"""Co-simulation speed: the fmpy master loop (tests/master.py) vs the native master
(`smartbeam cosim --bench`), on the default beam with the same controller, in one run.

Prints steps/s of both and their ratio, and for the native master (best of three
runs, measured by the same binary in the same run) its time per step split into
  - the FMUs' own bare fmi2DoStep cost (plant + controller, each stepped alone), and
  - the exchange: the same loop without doStep (the fmi2Get/SetReal/Integer calls
    through the FMUs' C ABI plus the master's bookkeeping),
with the ratios loop / doStep and loop / (doStep + exchange). The second near 1 means
the loop costs what its FMU calls cost and nothing more.

Usage (after `cargo build --release -p smartbeam-cli`):
    python benches/cosim_bench.py [--steps 200000] [--fmpy-steps 5000]
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import fmu_build  # noqa: E402
import master  # noqa: E402
import test_cosim  # noqa: E402  (the LQG design and controller.json writer)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200000, help="native master steps")
    ap.add_argument("--fmpy-steps", type=int, default=5000, help="fmpy loop steps")
    ap.add_argument("--step", type=float, default=1e-3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as td:
        d = pathlib.Path(td)
        plant = fmu_build.export_plant(d)
        model = fmu_build.model_json(d)
        ctrl = test_cosim.export_controller(d / "ctrl", test_cosim.lqg(model))

        t0 = time.perf_counter()
        master.run_loop(str(plant), str(ctrl), step=args.step, n_steps=args.fmpy_steps,
                        wind=test_cosim.wind)
        fmpy_sps = args.fmpy_steps / (time.perf_counter() - t0)

        r = fmu_build.run_smartbeam("cosim", "--plant", str(plant), "--controller", str(ctrl),
                                    "--step", repr(args.step),
                                    "--duration", repr(args.steps * args.step),
                                    "--bench", "--out", str(d / "native"))
        nat = json.loads(r.stdout.strip().splitlines()[-1])
    us = 1e6
    do_step = nat["plant_do_step_seconds"] + nat["controller_do_step_seconds"]
    print(f"fmpy loop     : {fmpy_sps:12.0f} steps/s  ({args.fmpy_steps} steps)")
    print(f"native master : {nat['steps_per_second']:12.0f} steps/s  ({nat['steps']} steps)")
    print(f"native / fmpy : {nat['steps_per_second'] / fmpy_sps:12.1f} x")
    print(f"native per step {nat['loop_seconds_per_step'] * us:7.3f} us = bare doStep plant "
          f"{nat['plant_do_step_seconds'] * us:.3f} us + controller "
          f"{nat['controller_do_step_seconds'] * us:.3f} us ({do_step * us:.3f} us) "
          f"+ exchange {nat['exchange_seconds_per_step'] * us:.3f} us + rest")
    print(f"loop / doStep {nat['do_step_ratio']:.2f}; "
          f"loop / (doStep + exchange) {nat['overhead_ratio']:.2f}")


if __name__ == "__main__":
    main()
