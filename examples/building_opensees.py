#!/usr/bin/env python3
"""The building demo: a smart mast on the roof of a 10-storey OpenSees building.

    python examples/building_opensees.py --out D [--fmus DIR] [--config C]
        [--ground F] [--duration T] [--step H] [--storeys N] [--no-wind] [--quiet]

The ground motion (``smartbeam ground-motion``: the config's synthetic
Clough–Penzien accelerogram, or ``--ground`` a PEER .AT2 / CSV record) shakes
the building (``smartbeam_building.ShearBuilding`` defaults: 10 storeys,
T₁ = 1 s, 5 % Rayleigh damping), the wind (``smartbeam wind``, faded in over
1 s like ``smartbeam demo``) loads the beam, and the plant FMU rides on the
roof: each communication step the roof's absolute acceleration goes to
``a_base`` and ``base_shear`` comes back as a roof load (order of operations
and coupling delay: ``examples/smartbeam_building.py``). It runs twice,
without control (the plant's voltages stay 0) and with the H∞ controller FMU.

Without ``--fmus`` it makes the FMUs with the ``smartbeam`` binary
(``$SMARTBEAM_BIN``, the product build in ``$SMARTBEAM_BUILD_DIR`` or
``target/x86_64-unknown-linux-gnu/release``, or ``smartbeam`` on PATH):
``smartbeam synth``, then ``smartbeam export all``. With ``--fmus DIR`` it takes
``DIR/SmartBeamPlant.fmu`` and ``DIR/SmartBeamController.fmu`` as they are.

D receives: ``ground_motion.csv``, ``wind.csv``, ``building_open.csv`` /
``building_closed.csv`` (time, a_g, roof acceleration, storey drifts, beam tip
deflection relative to the roof, base shear, voltages, saturation count),
``floor_spectrum.csv`` (5 %-damped pseudo-acceleration spectra of the ground
and the roof), ``building_*.png``, ``building_report.html`` and
``building_summary.json`` (the report's numbers, and the timing), ``model.json``.
"""
from __future__ import annotations

import argparse
import html
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import smartbeam_building as sb  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RAMP = 1.0
"""Wind fade-in [s], as ``smartbeam demo --ramp``'s default."""
SPECTRUM_FREQS = np.geomspace(0.2, 50.0, 120)
"""Frequencies of the floor response spectrum [Hz]."""
SPECTRUM_DAMPING = 0.05


def smartbeam_bin() -> str:
    """$SMARTBEAM_BIN, else the product build ($SMARTBEAM_BUILD_DIR, set by
    scripts/env.sh, or its default target/x86_64-unknown-linux-gnu/release), else
    `smartbeam` on PATH (an installed one)."""
    env = os.environ.get("SMARTBEAM_BIN")
    if env:
        return env
    build = os.environ.get("SMARTBEAM_BUILD_DIR",
                           str(ROOT / "target" / "x86_64-unknown-linux-gnu" / "release"))
    local = Path(build) / "smartbeam"
    if local.exists():
        return str(local)
    found = shutil.which("smartbeam")
    if found:
        return found
    sys.exit("smartbeam binary not found: run scripts/demo.sh or scripts/install.sh, "
             "or set SMARTBEAM_BIN")


def run(args: list[str], quiet: bool) -> None:
    r = subprocess.run([smartbeam_bin(), *args], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"smartbeam {' '.join(args)} failed:\n{r.stderr}")
    if not quiet and r.stdout.strip():
        print("  " + r.stdout.strip().splitlines()[-1])


def write_atomic(path: Path, text: str) -> None:
    """Writes text to a temporary file beside ``path``, syncs, renames."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], float) for n in names])
    lines = [",".join(names)] + [",".join(repr(float(v)) for v in row) for row in data]
    write_atomic(path, "\n".join(lines) + "\n")


def wind_series(path: Path):
    """p(t) [Pa] from ``smartbeam wind``'s CSV, faded in over RAMP, held between samples."""
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    t, p = data[:, 0], data[:, 2]
    dt = t[1] - t[0]
    fade = np.where(t < RAMP, 0.5 * (1 - np.cos(np.pi * np.clip(t, 0, RAMP) / RAMP)), 1.0)
    p = p * fade

    def at(time_s: float) -> float:
        return float(p[min(int(np.floor(time_s / dt + 1e-9)), p.size - 1)])
    return at


def record_columns(rec: sb.BuildingRecord, building: sb.ShearBuilding) -> dict[str, np.ndarray]:
    cols = {"time [s]": rec.time, "a_g [m/s^2]": rec.ground_acceleration,
            "a_roof [m/s^2]": rec.roof_acceleration, "p_wind [Pa]": rec.p_wind}
    drift = rec.storey_drift
    for i in range(building.storeys):
        cols[f"drift[{i + 1}] [m]"] = drift[:, i]
    cols["w_tip [m]"] = rec.tip()
    cols["base_shear [N]"] = rec.plant["base_shear"]
    v = rec.voltages()
    for i in range(v.shape[1]):
        cols[f"u[{i + 1}] [V]"] = v[:, i]
    if "saturation_count" in rec.controller:
        cols["saturation_count"] = rec.controller["saturation_count"]
    return cols


def stats(x: np.ndarray) -> tuple[float, float]:
    return float(np.max(np.abs(x))), float(np.sqrt(np.mean(np.square(x))))


def plot_all(out: Path, building, open_rec, closed_rec, spectra, beam_f1, u_max):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = open_rec.time
    figs = {}
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax[0].plot(t, open_rec.ground_acceleration, lw=0.6, color="0.4", label="ground a_g")
    ax[0].set_ylabel("a_g [m/s²]")
    ax[0].legend(loc="upper right")
    ax[1].plot(t, open_rec.roof_acceleration, lw=0.6, label="roof, uncontrolled")
    ax[1].plot(t, closed_rec.roof_acceleration, lw=0.6, ls="--", label="roof, controlled")
    ax[1].set_ylabel("roof absolute acceleration [m/s²]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend(loc="upper right")
    fig.suptitle("Ground and roof acceleration")
    figs["building_roof.png"] = fig

    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.plot(t, 1e3 * open_rec.tip(), lw=0.6, label="uncontrolled")
    ax.plot(t, 1e3 * closed_rec.tip(), lw=0.6, label="H∞ controlled")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tip deflection relative to the roof [mm]")
    ax.legend(loc="upper right")
    ax.set_title("Beam tip")
    figs["building_tip.png"] = fig

    fig, ax = plt.subplots(figsize=(10, 4.5))
    v = closed_rec.voltages()
    for i in range(v.shape[1]):
        ax.plot(t, v[:, i], lw=0.5, label=f"u[{i + 1}]")
    for s in (1, -1):
        ax.axhline(s * u_max, color="k", ls=":", lw=1)
    ax.set_ylim(-1.3 * u_max, 1.3 * u_max)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("actuator voltage [V]")
    ax.legend(loc="upper right", ncol=v.shape[1])
    ax.set_title(f"Actuator voltages (limits ±{u_max:g} V)")
    figs["building_voltages.png"] = fig

    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    floors = np.arange(1, building.storeys + 1)
    peak_open = np.max(np.abs(open_rec.storey_drift), axis=0)
    peak_closed = np.max(np.abs(closed_rec.storey_drift), axis=0)
    ax[0].plot(100 * peak_open / building.storey_height, floors, "o-", label="uncontrolled")
    ax[0].plot(100 * peak_closed / building.storey_height, floors, "x--", label="controlled")
    ax[0].set_xlabel("peak inter-storey drift ratio [%]")
    ax[0].set_ylabel("storey")
    ax[0].legend()
    top = open_rec.storey_drift
    ax[1].plot(t, 1e3 * top[:, 0], lw=0.6, label="storey 1")
    ax[1].plot(t, 1e3 * top[:, -1], lw=0.6, label=f"storey {building.storeys}")
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("drift [mm]")
    ax[1].legend()
    fig.suptitle("Storey drifts")
    figs["building_drifts.png"] = fig

    fig, ax = plt.subplots(figsize=(9, 5))
    f = spectra["freq [Hz]"]
    ax.loglog(f, spectra["Sa_ground [m/s^2]"], color="0.5", label="ground")
    ax.loglog(f, spectra["Sa_roof_open [m/s^2]"], label="roof, uncontrolled")
    ax.loglog(f, spectra["Sa_roof_closed [m/s^2]"], ls="--", label="roof, controlled")
    ax.axvline(beam_f1, color="r", ls=":", label=f"beam mode 1 ({beam_f1:.1f} Hz)")
    for i, fb in enumerate(building.frequencies_hz()[:3]):
        ax.axvline(fb, color="0.7", ls="-.", lw=0.8, label="building modes 1-3" if i == 0 else None)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"pseudo-acceleration S_a [m/s²], ζ = {SPECTRUM_DAMPING:.0%}")
    ax.legend()
    ax.set_title("Floor response spectrum of the roof")
    figs["building_spectrum.png"] = fig

    for name, fig in figs.items():
        fig.tight_layout()
        tmp = out / f".{name}.tmp-{os.getpid()}.png"
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, out / name)
        plt.close(fig)
    return list(figs)


def report_html(summary: dict, figures: list[str]) -> str:
    def table(rows, head):
        h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                       for r in rows)
        return f"<table><tr>{h}</tr>{body}</table>"

    s = summary
    resp = s["response"]
    rows = [
        ["ground PGA [m/s²]", f"{s['ground']['pga']:.3f}", f"{s['ground']['pga']:.3f}", ""],
        ["roof peak absolute acceleration [m/s²]", f"{resp['roof_acc_peak']['open']:.3f}",
         f"{resp['roof_acc_peak']['closed']:.3f}", ""],
        ["tip peak deflection rel. roof [mm]", f"{1e3 * resp['tip_peak']['open']:.3f}",
         f"{1e3 * resp['tip_peak']['closed']:.3f}", f"{resp['tip_peak']['reduction_percent']:.1f} %"],
        ["tip RMS deflection rel. roof [mm]", f"{1e3 * resp['tip_rms']['open']:.3f}",
         f"{1e3 * resp['tip_rms']['closed']:.3f}", f"{resp['tip_rms']['reduction_percent']:.1f} %"],
        ["peak base shear [N]", f"{resp['base_shear_peak']['open']:.2f}",
         f"{resp['base_shear_peak']['closed']:.2f}", ""],
        ["peak storey drift ratio [%]", f"{resp['drift_ratio_peak_percent']['open']:.4f}",
         f"{resp['drift_ratio_peak_percent']['closed']:.4f}", ""],
        ["peak |u| [V]", "0", f"{resp['peak_voltage']:.1f}", f"limit ±{s['u_max']:g} V"],
        ["time at the voltage limit [s]", "", f"{resp['saturation_time']:.3f}", ""],
        ["roof S_a at beam mode 1 [m/s²]", f"{resp['roof_sa_at_beam_f1']['open']:.3f}",
         f"{resp['roof_sa_at_beam_f1']['closed']:.3f}", ""],
    ]
    b = s["building"]
    parts = [
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        "<title>smartbeam on a building</title><style>body{font-family:sans-serif;"
        "max-width:1200px;margin:2em auto;color:#222}table{border-collapse:collapse;margin:1em 0}"
        "td,th{border:1px solid #bbb;padding:4px 10px;text-align:right}th{background:#eee}"
        "td:first-child,th:first-child{text-align:left}img{max-width:100%;border:1px solid #ddd}"
        "</style></head><body>",
        "<h1>smartbeam on a building: OpenSees + plant FMU + controller FMU</h1>",
        f"<p>{b['storeys']}-storey shear frame (floor mass {b['storey_mass']:g} kg, storey "
        f"stiffness {b['storey_stiffness']:g} N/m, {100 * b['damping_ratio']:g} % Rayleigh damping "
        f"on modes {b['damping_modes']}), natural frequencies "
        f"{', '.join(f'{x:.2f}' for x in b['frequencies_hz'][:4])} … Hz; beam-to-roof mass ratio "
        f"{s['mass_ratio']:.2e}; beam modes {', '.join(f'{x:.1f}' for x in s['beam_frequencies_hz'][:3])} Hz. "
        f"Communication step {1e3 * s['step']:g} ms, {s['duration']:g} s, explicit (Jacobi) "
        f"exchange: roof acceleration → a_base, base_shear → roof load.</p>",
        table(rows, ["quantity", "uncontrolled", "H∞ controlled", ""]),
        table([[k, f"{v:.2f}"] for k, v in s["timing"].items()], ["stage", "wall-clock [s]"]),
    ]
    for f in figures:
        parts.append(f"<figure><img src=\"{html.escape(f)}\" alt=\"{html.escape(f)}\"></figure>")
    parts.append("</body></html>\n")
    return "\n".join(parts)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, type=Path, help="output directory")
    ap.add_argument("--fmus", type=Path, help="directory with SmartBeamPlant.fmu and "
                    "SmartBeamController.fmu to use instead of making them")
    ap.add_argument("--config", type=Path, help="smartbeam config (TOML)")
    ap.add_argument("--ground", type=Path, help="a recorded ground motion (PEER .AT2 or CSV)")
    ap.add_argument("--duration", type=float, help="simulated time [s] (default: the record's)")
    ap.add_argument("--step", type=float, default=1e-3, help="communication step [s]")
    ap.add_argument("--storeys", type=int, default=sb.ShearBuilding.storeys)
    ap.add_argument("--no-wind", action="store_true", help="ground motion only")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    out = a.out
    out.mkdir(parents=True, exist_ok=True)
    timing: dict[str, float] = {}
    t0 = time.perf_counter()

    def stage(name):
        nonlocal t0
        now = time.perf_counter()
        timing[name] = timing.get(name, 0.0) + now - t0
        t0 = now

    cfg = ["--config", str(a.config)] if a.config else []
    if a.fmus:
        fmu_dir = a.fmus
    else:
        if not a.quiet:
            print("making the FMUs (smartbeam synth, smartbeam export all) ...")
        run(["synth", *cfg, "--out", str(out)], a.quiet)
        run(["export", "all", *cfg, "--controller", str(out / "controller.json"),
             "--out", str(out)], a.quiet)
        fmu_dir = out
    plant_fmu, ctrl_fmu = fmu_dir / "SmartBeamPlant.fmu", fmu_dir / "SmartBeamController.fmu"
    for f in (plant_fmu, ctrl_fmu):
        if not f.exists():
            sys.exit(f"{f} not found")
    stage("FMUs")

    gm_args = ["ground-motion", *cfg, "--out", str(out / "ground_motion.csv")]
    if a.ground:
        gm_args += ["--record", str(a.ground)]
    run(gm_args, a.quiet)
    ground = sb.GroundMotion.read_csv(out / "ground_motion.csv")
    duration = a.duration if a.duration is not None else ground.duration
    wind = None
    if not a.no_wind:
        run(["wind", *cfg, "--out", str(out / "wind.csv"), "--duration", f"{duration + 1.0}"],
            a.quiet)
        wind = wind_series(out / "wind.csv")
    stage("inputs")

    building = sb.ShearBuilding(storeys=a.storeys)
    from fmpy import read_model_description
    u_max = float(next(v.start for v in read_model_description(str(ctrl_fmu)).modelVariables
                       if v.name == "u_max"))
    recs = {}
    for name, ctrl in (("open", None), ("closed", ctrl_fmu)):
        if not a.quiet:
            print(f"co-simulating {duration:g} s at h = {a.step:g} s, {name} loop ...")
        recs[name] = sb.cosimulate(building, plant_fmu, ctrl, ground=ground, step=a.step,
                                   duration=duration, wind=wind)
        stage(f"co-simulation ({name} loop)")

    beam_f1, beam_freqs, beam_mass = beam_facts(out, cfg)
    spectra = {"freq [Hz]": SPECTRUM_FREQS,
               "Sa_ground [m/s^2]": sb.response_spectrum(ground.accel, ground.dt, SPECTRUM_FREQS,
                                                         SPECTRUM_DAMPING)}
    for name, rec in recs.items():
        spectra[f"Sa_roof_{name} [m/s^2]"] = sb.response_spectrum(
            rec.roof_acceleration, a.step, SPECTRUM_FREQS, SPECTRUM_DAMPING)
    stage("floor response spectrum")

    for name, rec in recs.items():
        write_csv(out / f"building_{name}.csv", record_columns(rec, building))
    write_csv(out / "floor_spectrum.csv", spectra)
    figures = plot_all(out, building, recs["open"], recs["closed"], spectra, beam_f1, u_max)
    stage("CSV and plots")

    o, c = recs["open"], recs["closed"]
    v = c.voltages()
    sat = np.any(np.abs(v) >= u_max * (1 - 1e-12), axis=1)

    def pair(fn):
        return {"open": fn(o), "closed": fn(c)}

    def reduction(d):
        d["reduction_percent"] = 100.0 * (1.0 - d["closed"] / d["open"]) if d["open"] > 0 else 0.0
        return d

    sa = {name: float(np.interp(beam_f1, SPECTRUM_FREQS, spectra[f"Sa_roof_{name} [m/s^2]"]))
          for name in recs}
    summary = {
        "building": {"storeys": building.storeys, "storey_mass": float(building.masses()[0]),
                     "storey_stiffness": float(building.stiffnesses()[0]),
                     "storey_height": building.storey_height,
                     "damping_ratio": building.damping_ratio,
                     "damping_modes": list(building.damping_modes),
                     "frequencies_hz": building.frequencies_hz().tolist()},
        "beam_frequencies_hz": beam_freqs, "beam_mass": beam_mass,
        "mass_ratio": beam_mass / float(building.masses()[-1]),
        "ground": {"pga": ground.pga(), "dt": ground.dt, "duration": ground.duration},
        "step": a.step, "duration": duration, "wind": not a.no_wind, "wind_ramp": RAMP,
        "u_max": u_max,
        "response": {
            "roof_acc_peak": pair(lambda r: stats(r.roof_acceleration)[0]),
            "tip_peak": reduction(pair(lambda r: stats(r.tip())[0])),
            "tip_rms": reduction(pair(lambda r: stats(r.tip())[1])),
            "base_shear_peak": pair(lambda r: stats(r.plant["base_shear"])[0]),
            "drift_peak": pair(lambda r: float(np.max(np.abs(r.storey_drift)))),
            "drift_ratio_peak_percent": pair(
                lambda r: 100.0 * float(np.max(np.abs(r.storey_drift))) / building.storey_height),
            "peak_voltage": float(np.max(np.abs(v))) if v.size else 0.0,
            "saturation_time": float(np.sum(sat) * a.step),
            "saturation_count": float(c.controller.get("saturation_count", [0])[-1]),
            "roof_sa_at_beam_f1": sa,
        },
        "files": sorted(["ground_motion.csv", "building_open.csv", "building_closed.csv",
                         "floor_spectrum.csv", "building_report.html", "building_summary.json",
                         "model.json",
                         *figures] + ([] if a.no_wind else ["wind.csv"])),
    }
    stage("summary")
    summary["timing"] = dict(timing)
    summary["timing"]["total"] = sum(timing.values())
    write_atomic(out / "building_report.html", report_html(summary, figures))
    write_atomic(out / "building_summary.json", json.dumps(summary, indent=2) + "\n")
    if not a.quiet:
        r = summary["response"]
        print(f"tip peak {1e3 * r['tip_peak']['open']:.3f} -> {1e3 * r['tip_peak']['closed']:.3f} mm "
              f"({r['tip_peak']['reduction_percent']:.1f} % less), RMS "
              f"{1e3 * r['tip_rms']['open']:.3f} -> {1e3 * r['tip_rms']['closed']:.3f} mm "
              f"({r['tip_rms']['reduction_percent']:.1f} % less)")
        print(f"peak voltage {r['peak_voltage']:.1f} V (limit ±{u_max:g} V), at the limit "
              f"{r['saturation_time']:.3f} s; peak drift ratio "
              f"{r['drift_ratio_peak_percent']['open']:.3f} %")
        print("time " + ", ".join(f"{k} {v:.2f} s" for k, v in summary["timing"].items()))
        print(f"report: {out / 'building_report.html'}")
    return summary


def beam_facts(out: Path, cfg: list[str]):
    """(f₁ [Hz], frequencies [Hz], total mass [kg]) of the beam of the config, from
    ``smartbeam model`` (with ``--fmus``, the FMUs must come from the same config)."""
    run(["model", *cfg, "--out", str(out)], True)
    model = json.loads((out / "model.json").read_text())
    freqs = [float(f) for f in model["frequencies_hz"]]
    return freqs[0], freqs, mass_of(model)


def mass_of(model: dict) -> float:
    """The beam's total mass ∫ρA dx [kg] from model.json's config."""
    c = model["config"]["beam"]
    p = c["piezo"]
    le = c["length"] / c["elements"]
    rho_a = np.full(c["elements"], c["host"]["density"] * c["width"] * c["thickness"])
    extra = p["density"] * (p["sensor_width"] * p["sensor_thickness"]
                            + p["actuator_width"] * p["actuator_thickness"])
    for pt in c["patches"]:
        rho_a[int(round(pt["start"] / le)):int(round(pt["end"] / le))] += extra
    return float(np.sum(rho_a) * le)


if __name__ == "__main__":
    main()
