"""Two-FMU co-simulation (plant + controller) through the fmpy master loop (master.py),
checked against an independent numpy model of the same sampled-data loop, and the
native master (`smartbeam cosim`) checked against the fmpy loop.

The controller is an LQG designed here with scipy's Riccati solver on model.json:
state feedback F from the CARE for (A, B_u, Q = C_wᵀC_w / w_ref², R = I / u_ref²),
a Kalman filter L from the dual CARE with the wind column as process noise, and
u = K y with K = (A − B_u F − L C_w, L, −F, 0) (positive feedback, Eq. 23).
"""
from __future__ import annotations

import csv
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest
import scipy.linalg

import fmu_build
import master

H = 1e-3          # communication step [s]
N = 1500          # steps (1.5 s: the wind pulse and about 15 periods of mode 1)
PULSE = 0.2       # wind pressure on for t < PULSE [s]
P0 = 50.0         # wind pressure during the pulse [Pa]


def wind(t: float) -> float:
    return P0 if t < PULSE - 1e-12 else 0.0


def lqg(model: dict, w_ref=1e-4, u_ref=100.0):
    a, b, c, d, ins, outs = fmu_build.plant_matrices(model)
    iu = [i for i, n in enumerate(ins) if n.startswith("u[")]
    ip = ins.index("p_wind")
    iw = [i for i, n in enumerate(outs) if n.startswith("w[")]
    bu, bp, cw = b[:, iu], b[:, [ip]], c[iw, :]
    assert np.all(d[iw, :] == 0), "deflections must have no feedthrough"
    q = cw.T @ cw / w_ref**2
    r = np.eye(len(iu)) / u_ref**2
    x = scipy.linalg.solve_continuous_are(a, bu, q, r)
    f = np.linalg.solve(r, bu.T @ x)
    wproc = bp @ bp.T * P0**2 + 1e-12 * np.eye(a.shape[0])
    vmeas = np.eye(len(iw)) * (1e-5) ** 2
    y = scipy.linalg.solve_continuous_are(a.T, cw.T, wproc, vmeas)
    l = y @ cw.T @ np.linalg.inv(vmeas)
    ak = a - bu @ f - l @ cw
    return ak, l, -f, np.zeros((len(iu), len(iw)))


def write_controller(path: pathlib.Path, k, u_max=500.0):
    ak, bk, ck, dk = k
    ny, nu = bk.shape[1], ck.shape[0]
    path.write_text(json.dumps({
        "format": "smartbeam-controller", "version": 1,
        "A": ak.tolist(), "B": bk.tolist(), "C": ck.tolist(), "D": dk.tolist(),
        "inputs": [f"y[{j + 1}]" for j in range(ny)],
        "outputs": [f"u[{i + 1}]" for i in range(nu)],
        "u_max": u_max,
        "provenance": {"gamma": None, "method": "lqg", "created": "2026-12-14T00:00:00Z",
                       "plant_config_hash": "", "order": ak.shape[0],
                       "notes": "test_cosim.py LQG"},
    }))
    return path


def reference(model: dict, k, u_max, n=N, h=H, delay=False):
    """The sampled-data loop in numpy: plant and controller ZOH-discretized with scipy
    expm; at t_k: w_k = C_w x_k, u_k = sat(C_K ξ_k + D_K w_k), then both advance
    with (u_k, p_k) and w_k held. Records every plant output (with the inputs of t_k),
    the controller outputs and the saturation count before the step."""
    a, b, c, d, ins, outs = fmu_build.plant_matrices(model)
    ak, bk, ck, dk = k
    iu = [i for i, nme in enumerate(ins) if nme.startswith("u[")]
    ip = ins.index("p_wind")
    iw = [i for i, nme in enumerate(outs) if nme.startswith("w[")]
    pad, pbd = fmu_build.zoh(a, b, h)
    kad, kbd = fmu_build.zoh(ak, bk, h)
    x = np.zeros(a.shape[0])
    xi = np.zeros(ak.shape[0])
    inp = np.zeros(b.shape[1])
    w_prev = np.zeros(len(iw))
    count = 0
    ys, us, counts = [], [], []
    for kk in range(n + 1):
        t = kk * h
        w = c[iw] @ x
        w_in = w_prev if delay else w
        raw = ck @ xi + dk @ w_in
        u = np.clip(raw, -u_max, u_max)
        new_inp = np.zeros(b.shape[1])
        new_inp[iu] = u
        new_inp[ip] = wind(t)
        if not delay:
            inp = new_inp
        ys.append(c @ x + d @ inp)
        us.append(u)
        counts.append(count)
        count += int(np.sum(np.abs(raw) > u_max))
        x = pad @ x + pbd @ inp
        xi = kad @ xi + kbd @ w_in
        if delay:
            inp, w_prev = new_inp, w
    return np.array(ys), np.array(us), np.array(counts)


@pytest.fixture(scope="module")
def lqg_k(plant_model):
    return lqg(plant_model)


def export_controller(out_dir: pathlib.Path, k, u_max=500.0) -> pathlib.Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    cj = write_controller(out_dir / "controller.json", k, u_max)
    fmu_build.run_smartbeam("export", "controller", "--controller", str(cj),
                            "--out", str(out_dir))
    fmu = out_dir / "SmartBeamController.fmu"
    assert fmu.exists()
    return fmu


@pytest.fixture(scope="module")
def ctrl_fmu(lqg_k, tmp_path_factory):
    return export_controller(tmp_path_factory.mktemp("ctrl"), lqg_k)


def rel_err(got, ref):
    return np.max(np.abs(got - ref)) / np.max(np.abs(ref))


def run_fmpy(plant_fmu, ctrl_fmu, **kw):
    return master.run_loop(str(plant_fmu), str(ctrl_fmu) if ctrl_fmu else None, step=H,
                           n_steps=N, wind=wind, **kw)


def test_closed_loop_matches_numpy_reference_and_is_stable(plant_fmu, plant_model, lqg_k,
                                                         ctrl_fmu):
    rec = run_fmpy(plant_fmu, ctrl_fmu)
    _, _, _, _, _, outs = fmu_build.plant_matrices(plant_model)
    ys, us, _ = reference(plant_model, lqg_k, 500.0)
    got = rec.matrix(outs)
    wcols = [i for i, n in enumerate(outs) if n.startswith("w[")]
    # Both sides compute the same products of exact ZOH matrices; they differ only by the
    # two expm implementations (~1e-14 relative each) propagated through a stable loop
    # over N steps: well under 1e-9.
    assert rel_err(got[:, wcols], ys[:, wcols]) < 1e-9
    for i, n in enumerate(outs):
        assert rel_err(got[:, i], ys[:, i]) < 1e-9, n
    ucols = [f"u[{i + 1}]" for i in range(us.shape[1])]
    assert rel_err(rec.matrix(ucols, "controller"), us) < 1e-9
    # Stable: the sampled closed-loop matrix has spectral radius < 1 ...
    a, b, c, d, ins, _ = fmu_build.plant_matrices(plant_model)
    iu = [i for i, nme in enumerate(ins) if nme.startswith("u[")]
    ak, bk, ck, dk = lqg_k
    pad, pbd = fmu_build.zoh(a, b[:, iu], H)
    kad, kbd = fmu_build.zoh(ak, bk, H)
    cw = c[wcols]
    acl = np.block([[pad + pbd @ dk @ cw, pbd @ ck], [kbd @ cw, kad]])
    assert np.max(np.abs(np.linalg.eigvals(acl))) < 1
    # ... and the response decays after the pulse, faster than the open loop.
    w = got[:, wcols]
    tail = rec.time > 1.0
    assert np.max(np.abs(w[tail])) < 0.05 * np.max(np.abs(w))
    open_loop = run_fmpy(plant_fmu, None).matrix([outs[i] for i in wcols])
    assert np.max(np.abs(w[tail])) < 0.5 * np.max(np.abs(open_loop[tail]))


def test_saturation_limits_outputs_and_counts(plant_fmu, plant_model, lqg_k, ctrl_fmu):
    _, us, _ = reference(plant_model, lqg_k, 500.0)
    u_max = 0.2 * np.max(np.abs(us))
    rec = run_fmpy(plant_fmu, ctrl_fmu, controller_start={"u_max": u_max})
    u = rec.matrix([f"u[{i + 1}]" for i in range(us.shape[1])], "controller")
    assert np.max(np.abs(u)) <= u_max
    count = rec.controller["saturation_count"]
    assert count[-1] > 0 and np.all(np.diff(count) >= 0)
    ys, us_sat, counts = reference(plant_model, lqg_k, u_max)
    np.testing.assert_array_equal(count, counts)
    assert rel_err(u, us_sat) < 1e-9


def test_one_step_delay_is_detected(plant_fmu, plant_model, lqg_k, ctrl_fmu):
    _, _, _, _, _, outs = fmu_build.plant_matrices(plant_model)
    wn = [n for n in outs if n.startswith("w[")]
    ys, _, _ = reference(plant_model, lqg_k, 500.0)
    wi = [outs.index(n) for n in wn]
    bad = run_fmpy(plant_fmu, ctrl_fmu, order="step_first").matrix(wn)
    # Far outside the 1e-9 agreement of the correct loop.
    assert rel_err(bad, ys[:, wi]) > 1e-4
    # The lagged loop is what the delayed reference predicts (the reference is sharp).
    yd, _, _ = reference(plant_model, lqg_k, 500.0, delay=True)
    assert rel_err(bad, yd[:, wi]) < 1e-9


def test_native_master_equals_fmpy(plant_fmu, ctrl_fmu, tmp_path):
    # A wind-speed record (what `smartbeam cosim --wind` reads, through smartbeam::wind's
    # record reader) sampled at every communication point, so its resampling at the
    # step h is the identity; a gust of V0 for t < PULSE, calm after.
    v0 = 7.5  # m/s → p = ½ ρ C_u V0² ≈ 51.7 Pa
    times = np.arange(N + 1) * H
    speed = np.where(times < PULSE - 1e-12, v0, 0.0)
    wind_csv = tmp_path / "wind.csv"
    with open(wind_csv, "w") as f:
        f.write("time [s],speed [m/s]\n")
        for t, v in zip(times, speed):
            f.write(f"{float(t)!r},{float(v)!r}\n")
    out = tmp_path / "out"
    fmu_build.run_smartbeam("cosim", "--plant", str(plant_fmu), "--controller", str(ctrl_fmu),
                            "--wind", str(wind_csv), "--step", repr(H),
                            "--duration", repr(N * H), "--out", str(out))
    with open(out / "cosim.csv") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    rec = master.run_loop(str(plant_fmu), str(ctrl_fmu), step=H, n_steps=N,
                          wind=master.zoh_series(times, master.wind_pressure(speed)))
    assert data.shape[0] == N + 1
    assert sorted(header) == sorted(["time", "p_wind", *rec.plant, *rec.controller])
    np.testing.assert_array_equal(data[:, header.index("time")], rec.time)
    # The native master's pressure: ½ ρ_air C_u V|V| with the default [wind] constants.
    np.testing.assert_array_equal(data[:, header.index("p_wind")], rec.p_wind)
    assert rec.p_wind[0] == pytest.approx(0.5 * 1.225 * 1.5 * v0**2, rel=1e-15)
    assert rec.p_wind[-1] == 0.0
    # Same FMUs, same sequence of calls, numbers printed round-trip: identical bits.
    for name, col in list(rec.plant.items()) + list(rec.controller.items()):
        np.testing.assert_array_equal(data[:, header.index(name)], col, err_msg=name)
    # And the run is not trivial: the gust moved the beam and the controller acted.
    w = rec.matrix(master.indexed("w", rec.plant))
    assert np.max(np.abs(w)) > 1e-6
    assert np.max(np.abs(rec.matrix(master.indexed("u", rec.controller), "controller"))) > 1.0


def test_base_reactions_settle_to_the_static_cantilever_values(plant_fmu, plant_model, tmp_path):
    """A steady wind on the default beam without a controller: once the response has
    settled, the plant's support reactions are those of a cantilever under the uniform
    line load q = p·b, base_shear = q L and base_moment = q L²/2 (the load the beam puts
    into its support at x = 0, positive for a load along +w). The FE model gives them
    exactly for any mesh: the consistent nodal loads have the line load's resultant and
    moment about x = 0, and K's rigid-body modes carry them to the clamped rows. And
    cosim_summary.json's peaks and RMS of both are those of cosim.csv's columns."""
    v, duration = 6.0, 20.0
    p = 0.5 * 1.225 * 1.5 * v * v  # the default [wind] constants
    times = np.arange(round(duration / H) + 1) * H
    wind_csv = tmp_path / "wind.csv"
    with open(wind_csv, "w") as f:
        f.write("time [s],speed [m/s]\n")
        for t in times:
            f.write(f"{float(t)!r},{v!r}\n")
    out = tmp_path / "out"
    fmu_build.run_smartbeam("cosim", "--plant", str(plant_fmu), "--wind", str(wind_csv),
                            "--ramp", "0", "--step", repr(H), "--duration", repr(duration),
                            "--out", str(out))
    with open(out / "cosim.csv") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    shear, moment = data[:, header.index("base_shear")], data[:, header.index("base_moment")]
    beam = plant_model["config"]["beam"]
    q = p * beam["width"]
    length = beam["length"]
    # The step load starts a transient in every mode; the slowest, mode 1, decays as
    # exp(-ζ₁ω₁ t) with ζ₁ω₁ = (α + β ω₁²)/2 for Rayleigh damping (1.44 1/s here): after
    # 20 s that is 3e-13. Each mode's share of a reaction is below a few times the static
    # value, and the exact ZOH steps add round-off of order eps·‖(I − A_d)⁻¹‖ ≈ 1e-12:
    # 1e-9 of the static value bounds what is left.
    damping = beam["damping"]
    w1 = 2 * np.pi * plant_model["frequencies_hz"][0]
    decay = np.exp(-(damping["alpha"] + damping["beta"] * w1**2) / 2 * duration)
    assert decay < 1e-12
    assert shear[-1] == pytest.approx(q * length, rel=1e-9)
    assert moment[-1] == pytest.approx(q * length**2 / 2, rel=1e-9)
    # before it settles the beam overshoots: the peak is above the static value
    assert np.max(np.abs(moment)) > q * length**2 / 2
    s = json.loads((out / "cosim_summary.json").read_text())
    for name, col in (("base_shear", shear), ("base_moment", moment)):
        # the CSV prints round-trip digits: the same doubles as the summary's
        assert s[f"{name}_peak"] == np.max(np.abs(col)), name
        # RMS: the summary sums in row order, numpy pairwise; both within n·eps
        assert s[f"{name}_rms"] == pytest.approx(np.sqrt(np.mean(col**2)), rel=len(col) * 2.3e-16)


def test_native_master_bench_report(plant_fmu, ctrl_fmu, tmp_path):
    r = fmu_build.run_smartbeam("cosim", "--plant", str(plant_fmu), "--controller", str(ctrl_fmu),
                                "--step", repr(H), "--duration", "2", "--bench",
                                "--out", str(tmp_path))
    b = json.loads(r.stdout.strip().splitlines()[-1])
    assert b["steps"] == 2000
    per = b["loop_seconds_per_step"]
    assert b["steps_per_second"] == pytest.approx(1 / per, rel=1e-12)
    do_step = b["plant_do_step_seconds"] + b["controller_do_step_seconds"]
    assert b["do_step_ratio"] == pytest.approx(per / do_step, rel=1e-12)
    assert b["overhead_ratio"] == pytest.approx(
        per / (do_step + b["exchange_seconds_per_step"]), rel=1e-12)
    assert min(b["plant_do_step_seconds"], b["controller_do_step_seconds"],
               b["exchange_seconds_per_step"]) > 0


@pytest.mark.parametrize("step", ["6e298", "7.94e302"])
def test_huge_step_answers_instead_of_hanging(plant_fmu, ctrl_fmu, tmp_path, step):
    """`cosim --step 6e298` would run expm's squaring loop 2^31 times: the
    plant refuses the step (‖[A B]·h‖₁ overflows) with fmi2Error, and cosim exits with an
    error naming it. The 60 s timeout is a hang detector (the answer takes milliseconds)."""
    r = subprocess.run([str(fmu_build.smartbeam_bin()), "cosim", "--plant", str(plant_fmu),
                        "--controller", str(ctrl_fmu), "--step", step, "--duration",
                        repr(2 * float(step)), "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert "fmi2DoStep" in r.stderr and "too long" in r.stderr, r.stderr


def test_a_cosim_that_cannot_finish_its_csv_leaves_the_old_one_and_no_temporaries(
        plant_fmu, ctrl_fmu, tmp_path):
    """`smartbeam cosim` with the file-size limit below the CSV's size (`ulimit -f`,
    SIGXFSZ ignored, so the write fails with EFBIG): the run fails, the existing
    `cosim.csv` is byte for byte the old one, no `cosim.csv.tmp-*` is left in the output
    directory and no `smartbeam-fmu-*` scratch directory in TMPDIR."""
    out = tmp_path / "out"
    out.mkdir()
    old = b"time,p_wind\n0,0\n"
    (out / "cosim.csv").write_bytes(old)
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    cmd = (f"trap '' XFSZ; ulimit -f 64; exec '{fmu_build.smartbeam_bin()}' cosim "
           f"--plant '{plant_fmu}' --controller '{ctrl_fmu}' --duration 5 --out '{out}'")
    r = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True,
                       env={**os.environ, "TMPDIR": str(scratch)})
    assert r.returncode != 0, r.stdout  # 5 s of every signal is ~1 MB > 64 blocks of 512 B
    assert (out / "cosim.csv").read_bytes() == old
    assert sorted(p.name for p in out.iterdir()) == ["cosim.csv"], list(out.iterdir())
    assert list(scratch.iterdir()) == [], list(scratch.iterdir())
