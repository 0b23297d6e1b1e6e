#!/usr/bin/env python3
"""Co-simulate the smartbeam plant and controller FMUs with fmpy, plot with matplotlib.

A self-contained example to copy into your own project. It needs only
``fmpy``, ``numpy`` and ``matplotlib`` and the files ``smartbeam demo`` writes:

    smartbeam demo --out out            # or: smartbeam synth --out out
                                        #     smartbeam export all --controller out/controller.json --out out
                                        #     smartbeam wind --out out/wind.csv
    python examples/cosim_fmpy.py out   # writes out/example_fmpy.png

The loop (fixed communication step h, the same order as the native master):
at each t_k set the wind pressure, read the plant deflections w[i], pass them
to the controller's y[i], read its voltages u[i] and pass them to the plant,
then step both FMUs from t_k to t_k + h.

Like ``smartbeam demo`` (default ``--ramp 1``), the beam starts at rest and the
wind pressure is faded in over the first RAMP seconds with a raised cosine
1/2 (1 - cos(pi t / RAMP)), so both programs load the beam identically.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402


def open_slave(fmu_path, name):
    """Extract, instantiate and initialize a Co-Simulation FMU; return (slave, vr-by-name)."""
    md = read_model_description(fmu_path)
    unzipdir = extract(fmu_path)
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    return slave, vrs


RAMP = 1.0  # s, the demo's default --ramp


def fade_in(times, ramp=RAMP):
    """The demo's fade-in factor: 1/2 (1 - cos(pi t / ramp)) for t < ramp, else 1."""
    t = np.asarray(times, dtype=float)
    if ramp <= 0:
        return np.ones_like(t)
    return np.where(t < ramp, 0.5 * (1 - np.cos(np.pi * np.clip(t, 0, ramp) / ramp)), 1.0)


def read_wind(csv_path):
    """Read `smartbeam wind` output: columns time [s], speed [m/s], pressure [Pa]."""
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    return data[:, 0], data[:, 2]


def cosimulate(plant_fmu, controller_fmu, times, pressure, controlled=True):
    """Run the sampled-data loop; return time, deflections w[i], voltages u[i]."""
    plant, pv = open_slave(plant_fmu, "plant")
    w_vr = [pv[n] for n in sorted((n for n in pv if n.startswith("w[")), key=lambda s: int(s[2:-1]))]
    u_vr = [pv[f"u[{i + 1}]"] for i in range(sum(n.startswith("u[") for n in pv))]
    ctrl = None
    if controlled:
        ctrl, cv = open_slave(controller_fmu, "controller")
        y_vr = [cv[f"y[{i + 1}]"] for i in range(len(w_vr))]
        cu_vr = [cv[f"u[{i + 1}]"] for i in range(len(u_vr))]
    h = times[1] - times[0]
    w_log, u_log = [], []
    for k, t in enumerate(times):
        plant.setReal([pv["p_wind"]], [float(pressure[k])])
        w = plant.getReal(w_vr)
        u = [0.0] * len(u_vr)
        if ctrl is not None:
            ctrl.setReal(y_vr, w)
            u = ctrl.getReal(cu_vr)
            plant.setReal(u_vr, u)
        w_log.append(w)
        u_log.append(u)
        plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        if ctrl is not None:
            ctrl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    for s in (plant, ctrl):
        if s is not None:
            s.terminate()
            s.freeInstance()
    return np.asarray(w_log), np.asarray(u_log)


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
    plant_fmu = str(out / "SmartBeamPlant.fmu")
    controller_fmu = str(out / "SmartBeamController.fmu")
    t, p = read_wind(out / "wind.csv")
    p = p * fade_in(t)
    if len(sys.argv) > 2:  # optional duration limit [s]
        keep = t <= float(sys.argv[2])
        t, p = t[keep], p[keep]
    w_open, _ = cosimulate(plant_fmu, controller_fmu, t, p, controlled=False)
    w_closed, u = cosimulate(plant_fmu, controller_fmu, t, p, controlled=True)
    n = w_open.shape[1]
    fig, axes = plt.subplots(n + 1, 1, figsize=(9, 2.2 * (n + 1)), sharex=True)
    for i in range(n):
        ax = axes[i]
        ax.plot(t, w_open[:, i] * 1e3, label="without control")
        ax.plot(t, w_closed[:, i] * 1e3, label="with H∞ control")
        ax.set_ylabel(f"w[{i + 1}] [mm]")
        ax.legend(loc="upper right")
    axes[n].plot(t, u)
    axes[n].axhline(500, ls="--", color="k")
    axes[n].axhline(-500, ls="--", color="k")
    axes[n].set_ylabel("u [V]")
    axes[n].set_xlabel("time [s]")
    fig.suptitle("smartbeam: plant + controller FMUs co-simulated with fmpy")
    fig.tight_layout()
    png = out / "example_fmpy.png"
    fig.savefig(png, dpi=100)
    tip = n - 1
    print(f"tip peak |w|: open {np.abs(w_open[:, tip]).max():.3e} m, "
          f"closed {np.abs(w_closed[:, tip]).max():.3e} m; peak |u| {np.abs(u).max():.1f} V")
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
