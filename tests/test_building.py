"""The beam on a building: OpenSees shear frame + plant FMU (+ H∞ controller FMU), coupled by
examples/smartbeam_building.py, against an independent monolithic numpy model
(tests/building_reference.py) simulated exactly.

What the coupling scheme predicts: the exchange is explicit (the beam holds the roof
acceleration of t_k over the step, the building the base shear of t_k), so the
co-simulated responses differ from the monolithic ones by e(h) = C h + O(h²): halving h
halves the error. The next term is relative O(ω_c h), with ω_c the fastest dynamics
that carry the coupled response (the building's highest mode or the beam's first,
whichever is faster); Newmark's own error in OpenSees is O((ωh)²) (checked alone).

Error measure throughout: RMS over the communication points of (co-sim − monolithic),
relative to the RMS of the monolithic signal.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import fmu_build
from building_reference import FullBeam, Monolithic, foh_zoh_step

sys.path.insert(0, str(fmu_build.ROOT / "examples"))
import smartbeam_building as sb  # noqa: E402

H0 = 1e-3
"""The default communication step (the config's [simulation] step)."""
T = 2.0
"""Simulated time of every comparison [s]."""
GRID = 2.5e-4
"""Grid of the monolithic reference: the finest co-simulation step, which divides the
ground record's 5 ms and the wind's 1 ms, so both inputs are exact on it."""
WIND_DT = 1e-3
LAB = sb.ShearBuilding(storeys=3, storey_mass=20.0, storey_stiffness=6.4e4,
                       damping_ratio=0.02, damping_modes=(1, 2))
"""A laboratory-scale frame (3 × 20 kg, modes 4.0, 11.2, 16.2 Hz): the default beam's
4.64 kg is 23 % of its roof mass, and mode 2 sits near the beam's 12.1 Hz, so the base
shear matters."""


def rel_rms(got, ref, scale=None):
    """RMS of got − ref relative to the RMS of ``scale`` (default: of ref)."""
    scale = ref if scale is None else scale
    return float(np.sqrt(np.mean((np.asarray(got) - ref) ** 2)) / np.sqrt(np.mean(scale ** 2)))


@pytest.fixture(scope="module")
def ground(tmp_path_factory) -> sb.GroundMotion:
    """`smartbeam ground-motion`: 3 s of the synthetic accelerogram, 0.05 g (the beam stays
    linear and the controller below its voltage limit), strong phase 0.5–1.5 s."""
    d = tmp_path_factory.mktemp("ground")
    cfg = d / "gm.toml"
    cfg.write_text("[ground_motion]\npga_g = 0.05\nduration = 3.0\nrise_time = 0.5\n"
                   "strong_motion_end = 1.5\ndecay_rate = 1.0\n")
    fmu_build.run_smartbeam("ground-motion", "--config", str(cfg), "--out", str(d / "gm.csv"))
    g = sb.GroundMotion.read_csv(d / "gm.csv")
    assert g.dt == pytest.approx(0.005, rel=1e-12) and abs(g.pga() - 0.05 * 9.80665) < 1e-9
    return g


@pytest.fixture(scope="module")
def wind():
    """A wind pressure on a 1 ms grid (held): faded in over 0.5 s to 20 Pa, ±30 % at 3 Hz."""
    t = np.arange(0.0, T + 2 * WIND_DT, WIND_DT)
    p = 20.0 * 0.5 * (1 - np.cos(np.pi * np.minimum(t, 0.5) / 0.5)) \
        * (1 + 0.3 * np.sin(2 * np.pi * 3 * t))

    def at(time_s):
        return float(p[min(int(np.floor(time_s / WIND_DT + 1e-9)), p.size - 1)])
    return p, at


@pytest.fixture(scope="module")
def beam(plant_model) -> FullBeam:
    return FullBeam(plant_model["config"]["beam"])


@pytest.fixture(scope="module")
def hinf(tmp_path_factory):
    """The default H∞ controller (`smartbeam synth`) as an FMU and as matrices."""
    d = tmp_path_factory.mktemp("hinf")
    fmu_build.run_smartbeam("synth", "--out", str(d))
    fmu_build.run_smartbeam("export", "controller", "--controller", str(d / "controller.json"),
                            "--out", str(d))
    k = json.loads((d / "controller.json").read_text())
    return d / "SmartBeamController.fmu", tuple(np.array(k[x], float) for x in "ABCD"), k["u_max"]


def signals(rec: sb.BuildingRecord):
    return {"roof acceleration": rec.roof_acceleration,
            "roof displacement": rec.floor_displacement[:, -1],
            "tip": rec.tip(), "base shear": rec.plant["base_shear"]}


def reference_signals(ref: dict, h: float):
    s = int(round(h / GRID))
    return {"roof acceleration": ref["roof_acceleration"][::s],
            "roof displacement": ref["roof_displacement"][::s],
            "tip": ref["tip"][::s], "base shear": ref["base_shear"][::s]}


def errors(rec, ref, h):
    r = reference_signals(ref, h)
    return {k: rel_rms(v, r[k]) for k, v in signals(rec).items()}


def omega_c(building: sb.ShearBuilding, plant_model) -> float:
    """The fastest dynamics carrying the coupled response [rad/s]."""
    return 2 * np.pi * max(building.frequencies_hz()[-1], plant_model["frequencies_hz"][0])


# ------------------------------------------------------------------ the pieces alone


def test_ground_motion_cli_converts_a_peer_record(tmp_path):
    """`smartbeam ground-motion --record F.AT2` on a file in the PEER NGA-West2 layout:
    the values come out in m/s² (× 9.80665) at the file's DT; a file whose NPTS does not
    match its values is refused naming the file, and no output is written."""
    vals = [0.0, 1.25e-3, -2.5e-3, 3.75e-3, 0.01, -0.02, 0.005]
    lines = ["PEER NGA STRONG MOTION DATABASE RECORD",
             "TEST QUAKE 01/02/2003, SOME STATION, 090",
             "ACCELERATION TIME SERIES IN UNITS OF G",
             f"NPTS=    {len(vals)}, DT=   .0200 SEC"]
    lines += ["".join(f"{v:15.7E}" for v in vals[i:i + 5]) for i in range(0, len(vals), 5)]
    at2 = tmp_path / "RSN1_TEST_090.AT2"
    at2.write_text("\n".join(lines) + "\n")
    fmu_build.run_smartbeam("ground-motion", "--record", str(at2), "--out", str(tmp_path / "g.csv"))
    g = sb.GroundMotion.read_csv(tmp_path / "g.csv")
    assert g.dt == 0.02
    np.testing.assert_allclose(g.accel, np.array(vals) * 9.80665, rtol=1e-15, atol=0)
    at2.write_text("\n".join(lines).replace(f"NPTS=    {len(vals)}", "NPTS=    9") + "\n")
    with pytest.raises(RuntimeError, match=r"RSN1_TEST_090\.AT2.*NPTS = 9 \(line 4\) but the file has 7"):
        fmu_build.run_smartbeam("ground-motion", "--record", str(at2), "--out",
                                str(tmp_path / "bad.csv"))
    assert not (tmp_path / "bad.csv").exists()


def test_full_beam_assembly_matches_model_json(plant_model, beam):
    """The reference's own assembly (clamped node included) against model.json's free-DOF
    matrices and load columns: the same beam, so it may carry the reaction."""
    m = np.array(plant_model["M"])
    for name, mine in (("M", beam.ff(beam.m_full)), ("K", beam.ff(beam.k_full)),
                       ("D", beam.ff(beam.d_full))):
        theirs = np.array(plant_model[name])
        assert np.max(np.abs(mine - theirs)) <= 1e-13 * np.max(np.abs(theirs)), name
    n2 = m.shape[0]
    # The load columns are [0; M⁻¹ f]: M times the lower half gives f back (to the round-off
    # of one solve and one product, cond(M) ε ~ 1e-12 here).
    lower = lambda key: m @ np.array(plant_model[key])[n2:]  # noqa: E731
    assert np.allclose(lower("B"), beam.f_act[2:], rtol=0, atol=1e-10 * np.abs(beam.f_act).max())
    assert np.allclose(lower("B_wind")[:, 0], beam.f_wind[2:], rtol=0, atol=1e-12)
    m_r = beam.m_full[2:, :] @ beam.r
    assert np.allclose(lower("B_base")[:, 0], -m_r, rtol=0, atol=1e-12)
    assert beam.total_mass() == pytest.approx(4.64, rel=1e-12)  # 1.6 + 4 × 0.76 kg


def test_plant_support_reaction_conventions(plant_fmu, beam):
    """Static limits through the FMU, against hand formulas: a tip force P gives
    (base_shear, base_moment) = (+P, +P L); a constant support acceleration a gives
    (−m a, −a ∫ρA x dx). Mass-proportional damping α = 150/s (mode 1 critically damped)
    makes 3 s static to e^{-76·3}; the FMU steps exactly, so 10 ms steps are fine."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(plant_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    n = beam.ne
    tip_force = f"d[{2 * n - 1}]"
    cases = [({tip_force: 2.0}, (2.0, 2.0 * beam.length)),
             ({"a_base": 3.0}, (-3.0 * beam.total_mass(), -3.0 * beam.first_moment()))]
    for inputs, (shear, moment) in cases:
        d = extract(str(plant_fmu))
        s = FMU2Slave(guid=md.guid, unzipDirectory=d,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="static")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.setReal([vr["alpha"]], [150.0])
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.setReal([vr[k] for k in inputs], list(inputs.values()))
        for k in range(300):
            s.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
        got = s.getReal([vr["base_shear"], vr["base_moment"]])
        s.terminate()
        s.freeInstance()
        assert got[0] == pytest.approx(shear, rel=1e-9), inputs
        assert got[1] == pytest.approx(moment, rel=1e-9), inputs


@pytest.mark.parametrize("building", [sb.ShearBuilding(), LAB], ids=["default", "lab"])
def test_opensees_modes_match_numpy(building):
    """`ops.eigen` on the OpenSees model against the eigenvalues of the numpy chain
    (assembled here, storey by storey), to the eigensolvers' round-off; and the Rayleigh
    coefficients give ζ on both chosen modes."""
    n = building.storeys
    m, k = building.masses(), building.stiffnesses()
    kk = np.diag(k + np.append(k[1:], 0.0)) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(np.diag(m), kk)).real)
    ops_f = sb.OpenSeesBuilding(building).eigen_frequencies_hz()
    assert np.allclose(ops_f, np.sqrt(lam) / (2 * np.pi), rtol=1e-10, atol=0)
    if n == 10:
        assert 1.0 / ops_f[0] == pytest.approx(1.0, abs=2e-3)  # the documented T1 = 1 s
    alpha, beta = building.rayleigh()
    w = np.sqrt(lam)
    for mode in building.damping_modes:
        wi = w[mode - 1]
        assert alpha / (2 * wi) + beta * wi / 2 == pytest.approx(building.damping_ratio, rel=1e-12)


def test_opensees_ground_response_is_newmark_second_order(ground):
    """The default building alone under the ground motion in OpenSees (Newmark average
    acceleration) against the exact solution of M ü + C u̇ + K u = −M 1 a_g (a_g linear
    between samples): roof displacement relative to the ground and roof absolute
    acceleration ü_N + a_g. Newmark is second order: halving h divides the error by
    4 (1 + O((ω_N h)²)), ω_N h = 0.084 at 1 ms, so 4 ± 0.1; and the error at 1 ms is
    below (ω_N h)²/12 (the rule's relative period error) times the ω_N T phase it builds up."""
    b = sb.ShearBuilding()
    n = b.storeys
    m, c, k = b.mass_matrix(), b.damping_matrix(), b.stiffness_matrix()
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -np.linalg.solve(m, k)
    a[n:, n:] = -np.linalg.solve(m, c)
    bg = np.zeros((2 * n, 1))
    bg[n:, 0] = -1.0
    errs = []
    for h in (H0, H0 / 2):
        phi, g0, g1, _ = foh_zoh_step(a, bg, np.zeros((2 * n, 1)), h)
        steps = int(round(T / h))
        t = h * np.arange(steps + 1)
        ag = ground.at(t)
        z = np.zeros((steps + 1, 2 * n))
        for j in range(steps):
            z[j + 1] = phi @ z[j] + g0[:, 0] * ag[j] + g1[:, 0] * (ag[j + 1] - ag[j])
        acc_ref = (z @ a.T)[:, -1]  # ü_N + a_g: the −a_g of the forcing cancels
        ob = sb.OpenSeesBuilding(b, ground)
        disp, acc = [ob.displacements()[-1]], [ob.roof_absolute_acceleration(0.0)]
        for j in range(steps):
            ob.advance(h)
            disp.append(ob.displacements()[-1])
            acc.append(ob.roof_absolute_acceleration((j + 1) * h))
        errs.append((rel_rms(disp, z[:, n - 1]), rel_rms(acc, acc_ref)))
    wn = b.omegas()[-1]
    bound = (wn * H0) ** 2 / 12 * wn * T
    for i, what in enumerate(("roof displacement", "roof acceleration")):
        ratio = errs[0][i] / errs[1][i]
        assert 3.9 < ratio < 4.1, (what, errs, ratio)
        assert errs[0][i] < bound, (what, errs[0][i], bound)


# ------------------------------------------------------------------ coupled vs monolithic


@pytest.fixture(scope="module")
def lab_runs(plant_fmu, beam, ground, wind):
    """The heavy-beam case, open loop: co-simulations at h, h/2, h/4 (with feedback) and at
    h, h/2 without, and the monolithic reference."""
    p, wind_at = wind
    mono = Monolithic(LAB.mass_matrix(), LAB.damping_matrix(), LAB.stiffness_matrix(), beam)
    ref = mono.simulate(ground, p, WIND_DT, GRID, T)
    runs = {}
    for h in (H0, H0 / 2, H0 / 4):
        runs[h, True] = sb.cosimulate(LAB, plant_fmu, ground=ground, step=h, duration=T,
                                      wind=wind_at)
    for h in (H0, H0 / 2):
        runs[h, False] = sb.cosimulate(LAB, plant_fmu, ground=ground, step=h, duration=T,
                                       wind=wind_at, feedback=False)
    return ref, runs


def test_cosimulation_converges_at_first_order(lab_runs, beam, plant_model):
    """Heavy beam (mass ratio ≥ 0.2): halving the step halves every error.

    With e(h) = C h (1 + κ h + …) the ratio is e(h)/e(h/2) = 2 (1 + κh)/(1 + κh/2) ≈ 2 + κh.
    κ is the relative rate of the second-order term: a signal held over a step deviates by
    (t − t_k) ṡ + (t − t_k)² s̈/2 + …, successive terms in the ratio ω h/2 for content at ω,
    and Newmark adds O((ωh)²); the tip and the base shear also carry some of the beam's
    second mode. So |ratio − 2| ≤ 2 ω_c h for the pair (h, h/2), ω_c = 2π · 16.2 Hz the
    lab frame's top mode: 0.20 at 1 ms, 0.10 at 0.5 ms (measured: at most 0.12 and 0.05,
    the tip)."""
    assert beam.total_mass() / LAB.masses()[-1] >= 0.2
    ref, runs = lab_runs
    wc = omega_c(LAB, plant_model)
    e = {h: errors(runs[h, True], ref, h) for h in (H0, H0 / 2, H0 / 4)}
    for what in e[H0]:
        for h in (H0, H0 / 2):
            ratio = e[h][what] / e[h / 2][what]
            assert abs(ratio - 2.0) <= 2 * wc * h, (what, h, ratio, e)


def test_leaving_out_the_base_shear_is_detectably_wrong(lab_runs, plant_model):
    """Without the feedback the roof and the tip are O(1) wrong: the error is at least ten
    times the first-order coupling error at the same step and does not fall with h."""
    ref, runs = lab_runs
    for what in ("roof acceleration", "roof displacement", "tip"):
        right = errors(runs[H0, True], ref, H0)[what]
        wrong = errors(runs[H0, False], ref, H0)[what]
        wrong_half = errors(runs[H0 / 2, False], ref, H0 / 2)[what]
        assert wrong > 10 * right, (what, wrong, right)
        assert wrong_half > 0.9 * wrong, (what, wrong, wrong_half)


def test_default_building_closed_loop_at_the_default_step(plant_fmu, beam, ground, wind, hinf,
                                                          plant_model):
    """The default building and beam with the H∞ controller at the default step h₀ = 1 ms.
    First order means e(h₀) = 2 |y_{h₀} − y_{h₀/2}| (1 + O(ω_c h₀)) (Richardson: the error
    estimate from two co-simulations alone), so the difference to the monolithic model
    must be below that estimate times (1 + ω_c h₀) (ω_c = 2π · 13.3 Hz: 8 %). The roof
    barely feels the beam (mass ratio 4.6e-5): its error is Newmark's, second order, for
    which the first-order estimate is a bound too (it overestimates by 3/2). The beam's
    signals (tip, base shear, voltages) must also be above estimate × (1 − ω_c h₀): their
    error is first order, not merely small (measured: the tip's 4.1 % against an estimate
    of 4.2 %)."""
    ctrl_fmu, k, u_max = hinf
    p, wind_at = wind
    b = sb.ShearBuilding()
    mono = Monolithic(b.mass_matrix(), b.damping_matrix(), b.stiffness_matrix(), beam, k)
    ref = mono.simulate(ground, p, WIND_DT, GRID, T)
    assert np.max(np.abs(ref["voltages"])) < u_max  # linear: below the saturation
    recs = {h: sb.cosimulate(b, plant_fmu, ctrl_fmu, ground=ground, step=h, duration=T,
                             wind=wind_at) for h in (H0, H0 / 2)}
    assert recs[H0].controller["saturation_count"][-1] == 0
    wc = omega_c(b, plant_model)
    err = errors(recs[H0], ref, H0)
    coarse, fine = signals(recs[H0]), signals(recs[H0 / 2])
    r = reference_signals(ref, H0)
    # The voltages are exchanged too: the co-simulated u follows the continuous controller.
    coarse["voltages"], fine["voltages"] = recs[H0].voltages(), recs[H0 / 2].voltages()
    r["voltages"] = ref["voltages"][::int(round(H0 / GRID))]
    err["voltages"] = rel_rms(coarse["voltages"], r["voltages"])
    for what, e in err.items():
        estimate = 2 * rel_rms(coarse[what], fine[what][::2], scale=r[what])
        assert e <= estimate * (1 + wc * H0), (what, e, estimate)
        if what not in ("roof acceleration", "roof displacement"):
            # First order, not merely small: the estimate is the error, to O(ω_c h₀).
            assert e >= estimate * (1 - wc * H0), (what, e, estimate)


ME_RTOL, ME_ATOL = 1e-10, 1e-12
"""solve_ivp's tolerances in the Model Exchange test (atol in the states' SI units)."""
ME_T = 1.0
"""Simulated time of the Model Exchange test [s]: the rise and half the strong phase."""


def test_model_exchange_has_no_coupling_delay(plant_fmu, beam, ground, lab_runs):
    """The lab frame and the heavy beam as one ODE (`integrate_model_exchange`: numpy
    building + the plant FMU's Model Exchange under Radau, the base-shear loop solved
    exactly) against the monolithic model, open loop, ground motion only (a wind held
    over each step jumps at every t_k, and each jump starts transients in the beam's
    stiff modes that the solver must resolve: many times the run time, and no coupling
    in it). Outputs every h = 5 ms, the ground record's dt, where the integration
    restarts (a_g has its kinks there).

    No coupling delay is left, so the error is the solver's: Radau keeps each step's
    local error below rtol |z_i| + atol per state, i.e. below rtol + atol / s relative
    for a response of RMS s. The outputs are linear in the states, so their relative
    error is that of the states they carry; s is the smallest RMS among the
    displacement outputs (the tip relative to the roof, the roof). The system is
    damped: an error made in one step does not grow; a factor 10 allows for those of
    successive steps adding up before they decay. The bound does not involve h; the
    co-simulation's first-order errors at h = 1, 0.5, 0.25 ms are printed beside it."""
    h = 5e-3
    mono = Monolithic(LAB.mass_matrix(), LAB.damping_matrix(), LAB.stiffness_matrix(), beam)
    ref = mono.simulate(ground, np.zeros(int(round(ME_T / WIND_DT)) + 2), WIND_DT, GRID, ME_T)
    rec = sb.integrate_model_exchange(LAB, plant_fmu, ground=ground, step=h, duration=ME_T,
                                      rtol=ME_RTOL, atol=ME_ATOL)
    r = reference_signals(ref, h)
    s = min(np.sqrt(np.mean(r[k] ** 2)) for k in ("tip", "roof displacement"))
    bound = 10 * (ME_RTOL + ME_ATOL / s)
    err = errors(rec, ref, h)
    ref_cs, runs = lab_runs
    cosim = {hh: errors(runs[hh, True], ref_cs, hh) for hh in (H0, H0 / 2, H0 / 4)}
    for what, e in err.items():
        print(f"{what}: Model Exchange {e:.2e} (bound {bound:.2e}); co-simulation "
              + ", ".join(f"{cosim[hh][what]:.2e} at {1e3 * hh:g} ms" for hh in cosim))
    assert all(e <= bound for e in err.values()), (err, bound)


# ------------------------------------------------------------------ the demo


def test_building_demo_end_to_end(plant_fmu, hinf, tmp_path):
    """`examples/building_opensees.py` on the default building for 3 s of the default
    ground motion: every file, the summary's numbers recomputed from its CSVs, voltages
    within ±u_max, control reduces the tip's RMS deflection."""
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    shutil.copy(plant_fmu, fmus / "SmartBeamPlant.fmu")
    shutil.copy(hinf[0], fmus / "SmartBeamController.fmu")
    out = tmp_path / "demo out"
    r = subprocess.run([sys.executable, str(fmu_build.ROOT / "examples" / "building_opensees.py"),
                        "--out", str(out), "--fmus", str(fmus), "--duration", "3", "--quiet"],
                       capture_output=True, text=True,
                       env={**os.environ, "SMARTBEAM_BIN": str(fmu_build.smartbeam_bin())})
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "building_summary.json").read_text())
    for f in s["files"]:
        assert (out / f).stat().st_size > 0, f
    for png in [f for f in s["files"] if f.endswith(".png")]:
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len([f for f in s["files"] if f.endswith(".png")]) == 5

    def load(name):
        with open(out / name) as f:
            head = f.readline().strip().split(",")
        return head, np.loadtxt(out / name, delimiter=",", skiprows=1)

    resp = s["response"]
    u_max = s["u_max"]
    for loop in ("open", "closed"):
        head, d = load(f"building_{loop}.csv")
        assert d.shape[0] == 3001 and d[-1, head.index("time [s]")] == pytest.approx(3.0)
        tip = d[:, head.index("w_tip [m]")]
        assert resp["tip_peak"][loop] == pytest.approx(np.max(np.abs(tip)), rel=1e-12)
        assert resp["tip_rms"][loop] == pytest.approx(np.sqrt(np.mean(tip ** 2)), rel=1e-12)
        drifts = d[:, [i for i, n in enumerate(head) if n.startswith("drift[")]]
        assert drifts.shape[1] == 10
        assert resp["drift_peak"][loop] == pytest.approx(np.max(np.abs(drifts)), rel=1e-12)
    head, d = load("building_closed.csv")
    v = d[:, [i for i, n in enumerate(head) if n.startswith("u[")]]
    assert np.max(np.abs(v)) <= u_max and resp["peak_voltage"] == pytest.approx(np.max(np.abs(v)))
    assert resp["tip_rms"]["closed"] < resp["tip_rms"]["open"]
    head, sp = load("floor_spectrum.csv")
    # The spectrum's high-frequency end is the roof's peak acceleration (a stiff oscillator
    # follows its support), to the 5 %-damped oscillator's residual at 50 Hz.
    zpa = sp[-1, head.index("Sa_roof_open [m/s^2]")]
    assert zpa == pytest.approx(resp["roof_acc_peak"]["open"], rel=0.05)
    html = (out / "building_report.html").read_text()
    assert f"{1e3 * resp['tip_peak']['closed']:.3f}" in html and "building_spectrum.png" in html


def test_response_spectrum_of_a_step():
    """A step a₀ (from rest) gives the SDOF peak x = (a₀/ω²)(1 + e^{−πζ/√(1−ζ²)}) at
    t = π/ω_d, so S_a = a₀ (1 + e^{−πζ/√(1−ζ²)}) at every frequency. Two O((ω dt)²) effects
    lower it: the record rises over its first step (linear from 0 at t = −dt), a box of width
    dt that scales the oscillation by sinc(ω dt/2) ≈ 1 − (ω dt)²/24; and the peak is taken
    at the samples, within dt/2 of the true one: at most 1 − cos(ω dt/2) ≈ (ω dt)²/8 off.
    So S_a / want − 1 ∈ [−(ω dt)²/6, 0] (2.6e-3 at 20 Hz, dt = 1 ms)."""
    dt, a0, zeta = 1e-3, 2.0, 0.05
    a = np.full(4000, a0)
    f = np.array([0.5, 2.0, 5.0, 20.0])
    sa = sb.response_spectrum(a, dt, f, zeta)
    want = a0 * (1 + np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)))
    dev = sa / want - 1
    assert np.all(dev <= 1e-12) and np.all(dev >= -(2 * np.pi * f * dt) ** 2 / 6), dev
