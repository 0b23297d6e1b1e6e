"""fmpy-driven tests of SmartBeamPlant.fmu.

Truths used: an independent exact-ZOH solution of the same continuous-time system
(model.json's `plant` A, B, C, D; scipy.linalg.expm of the augmented matrix), the
uniform-cantilever frequency (β₁L)²√(EI/ρA)/(2πL²), and mass-proportional Rayleigh
damping decaying every mode like e^{-αt/2}. The archive offers FMI 2.0 Co-Simulation
and Model Exchange: fmpy's CVode integrating it is held against the exact solution, its
directional derivatives against A, B, C, D themselves.
"""
from __future__ import annotations

import re

import numpy as np
import pytest
import fmpy
import fmpy.util
from fmpy.validation import validate_fmu

import fmu_build
from fmu_build import LoggedSlave, free_all, plant_matrices, reference_run, model_json, unzip

# Exact ZOH on both sides: the FMU (Padé-13 expm in Rust) and the reference (scipy's
# expm) differ only by round-off amplified by the scaling-and-squaring of ‖A h‖ ~ 1e8
# (≈27 squarings) — ~1e-13 relative in practice; 1e-9 is the bound asked of it.
RTOL = 1e-9


def rel_err(y, ref):
    """max |y − ref| / max |ref| per column, columns with a zero reference skipped."""
    scale = np.max(np.abs(ref), axis=0)
    ok = scale > 0
    return np.max(np.abs(y - ref)[:, ok] / scale[ok], axis=0)


def test_validate_reports_no_problems(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []
    info = fmpy.util.fmu_info(str(plant_fmu))  # what `fmpy dump` prints
    assert re.search(r"FMI Version\s+2\.0$", info, re.M), info
    assert re.search(r"FMI Type\s+Model Exchange, Co-Simulation$", info, re.M), info
    assert re.search(r"Platforms\s+(.*)", info).group(1).split(", ") == ["linux64", "win64"]
    md = fmpy.read_model_description(str(plant_fmu))
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "SmartBeamPlant"
    assert md.modelExchange.providesDirectionalDerivative
    assert md.numberOfContinuousStates == 16


def test_model_exchange_matches_the_exact_solution(plant_fmu, plant_model):
    names, y, ref = fmu_build.model_exchange_vs_exact(plant_fmu, plant_model, **fmu_build.ME_RUN)
    fmu_build.assert_model_exchange_close(plant_model, names, y, ref)


def test_directional_derivatives_are_the_model_matrices(plant_fmu, plant_unzipped, plant_model):
    a, b, c, d, _i, _o = plant_matrices(plant_model)
    jac = fmu_build.directional_jacobian(plant_fmu, plant_unzipped, plant_model)
    print(f"FMI 2.0 directional derivatives vs model.json: largest difference "
          f"{np.max(np.abs(jac - np.block([[a, b], [c, d]]))):.3e}")
    # the entries of the built matrices, times a unit seed, summed with zeros: exact
    assert np.array_equal(jac, np.block([[a, b], [c, d]]))


def test_description_declares_every_variable_and_attribute(plant_fmu, plant_model):
    md = fmpy.read_model_description(str(plant_fmu))
    cs = md.coSimulation
    assert cs.modelIdentifier == "SmartBeamPlant"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    names = [v.name for v in md.modelVariables]
    _, _, _, _, inputs, outputs = plant_matrices(plant_model)
    for n in inputs + outputs:
        assert n in names
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["u[1]"] == "V" and units["p_wind"] == "Pa" and units["a_base"] == "m/s2"
    assert units["w[1]"] == "m" and units["psi[1]"] == "rad" and units["base_moment"] == "N.m"
    # deflections have no feedthrough (they depend on states only); the reactions do
    deps = {o.variable.name: [d.causality for d in o.dependencies] for o in md.outputs}
    assert deps["w[1]"] and "input" not in deps["w[1]"]
    assert "input" in deps["base_shear"]


def simulate(fmu, t_end, h, table, outputs, start_values=None):
    return fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=t_end, output_interval=h,
                             input=table, output=outputs, start_values=start_values or {},
                             fmi_type="CoSimulation")


def test_simulate_step_and_sine_matches_independent_zoh(plant_fmu, plant_model):
    a, b, c, d, inputs, outputs = plant_matrices(plant_model)
    h, t_end = 1e-3, 0.2
    tt = np.linspace(0.0, t_end, 4001)
    # a step of 100 V on u[1] at t = 0 and a 12 Hz sine of 40 Pa on p_wind, a sine on u[3]
    table = np.zeros(len(tt), dtype=[("time", float), ("u[1]", float), ("u[3]", float), ("p_wind", float)])
    table["time"] = tt
    table["u[1]"] = 100.0
    table["u[3]"] = 50.0 * np.sin(2 * np.pi * 30.0 * tt)
    table["p_wind"] = 40.0 * np.sin(2 * np.pi * 12.0 * tt)
    res = simulate(plant_fmu, t_end, h, table, outputs)
    t = res["time"]
    assert len(t) == round(t_end / h) + 1
    u = np.zeros((len(t) - 1, len(inputs)))
    for name in ("u[1]", "u[3]", "p_wind"):
        u[:, inputs.index(name)] = np.interp(t[:-1], tt, table[name])
    ref = reference_run(a, b, c, d, np.diff(t), u)
    y = np.column_stack([res[n] for n in outputs])
    err = rel_err(y, ref)
    assert np.max(err) <= RTOL, dict(zip(outputs, err))
    assert np.max(np.abs(res["w[4]"])) > 1e-6  # the run did deflect the beam


def test_variable_step_sizes_match_independent_zoh(plant_unzipped, plant_fmu, plant_model):
    a, b, c, d, inputs, outputs = plant_matrices(plant_model)
    rng = np.random.default_rng(7)
    steps = rng.choice([1e-3, 2.5e-3, 4e-4, 1.7e-3], size=120)
    u = rng.normal(size=(len(steps), len(inputs)))
    u[:, [inputs.index(f"u[{i}]") for i in range(1, 5)]] *= 100.0
    u[:, inputs.index("p_wind")] *= 30.0
    s = LoggedSlave(plant_fmu, plant_unzipped)
    try:
        s.init()
        t = 0.0
        ys = [s.get(outputs)]
        for h, uk in zip(steps, u):
            s.fmu.setReal([s.vr[n] for n in inputs], list(uk))
            if len(ys) == 1:  # y₀ with the first input applied, as the reference defines it
                ys[0] = s.get(outputs)
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=float(h))
            t += float(h)
            ys.append(s.get(outputs))
    finally:
        s.free()
    ref = reference_run(a, b, c, d, steps, u)
    err = rel_err(np.array(ys), ref)
    assert np.max(err) <= RTOL, dict(zip(outputs, err))


def tip_free_response(fmu, n, start_values, t_end=2.0, h=2e-4, load="tip"):
    """w_tip(t) − w_static after a step load (deflection about the new equilibrium)."""
    name = f"d[{2 * n - 1}]" if load == "tip" else "p_wind"
    table = np.array([(0.0, 1.0), (t_end, 1.0)], dtype=[("time", float), (name, float)])
    res = simulate(fmu, t_end, h, table, [f"w[{n}]"], start_values)
    return res["time"], res[f"w[{n}]"]


def zero_crossing_frequency(t, z):
    """Mean frequency from the first and last upward zero crossings (linear interpolation)."""
    s = np.sign(z)
    k = np.where((s[:-1] < 0) & (s[1:] >= 0))[0]
    tc = t[k] - z[k] * (t[k + 1] - t[k]) / (z[k + 1] - z[k])
    return (len(tc) - 1) / (tc[-1] - tc[0])


def test_youngs_modulus_scales_frequency_as_sqrt_e(bare_fmu, bare_config, tmp_path):
    model = model_json(tmp_path, bare_config)
    cfg = model["config"]["beam"]
    n = cfg["elements"]
    e0 = cfg["host"]["youngs_modulus"]
    freqs = []
    for e in (e0, 4.0 * e0):
        sv = {"E": e, "alpha": 0.0, "beta": 0.0}
        t, w = tip_free_response(bare_fmu, n, sv)
        # undamped: the response oscillates about the static deflection P L³/(3EI)
        ei = e * cfg["width"] * cfg["thickness"] ** 3 / 12.0
        w_static = cfg["length"] ** 3 / (3.0 * ei)
        freqs.append(zero_crossing_frequency(t, w - w_static))
    # mode-2..4 content shifts single crossings by ≲ 4e-4 s over a ~2 s span (≤ 5e-4
    # relative); the FE mode-1 error for 4 Hermite elements is ~1e-5.
    assert freqs[1] / freqs[0] == pytest.approx(2.0, rel=2e-3)
    rho_a = cfg["host"]["density"] * cfg["width"] * cfg["thickness"]
    ei0 = e0 * cfg["width"] * cfg["thickness"] ** 3 / 12.0
    f1 = 1.8751040687119611 ** 2 * np.sqrt(ei0 / rho_a) / (2 * np.pi * cfg["length"] ** 2)
    assert freqs[0] == pytest.approx(f1, rel=2e-3)
    assert freqs[0] == pytest.approx(model["frequencies_hz"][0], rel=2e-3)


def test_alpha_sets_the_decay_rate(bare_fmu, bare_config, tmp_path):
    model = model_json(tmp_path, bare_config)
    cfg = model["config"]["beam"]
    n = cfg["elements"]
    alpha = 2.0
    t, w = tip_free_response(bare_fmu, n, {"alpha": alpha, "beta": 0.0}, t_end=2.0, load="wind")
    # Hermite elements with consistent loads are nodally exact: under a uniform line
    # load q = p·b the tip settles at q L⁴/(8EI).
    ei = cfg["host"]["youngs_modulus"] * cfg["width"] * cfg["thickness"] ** 3 / 12.0
    w_static = 1.0 * cfg["width"] * cfg["length"] ** 4 / (8.0 * ei)
    z = w - w_static
    # D = αM gives every mode ζᵢωᵢ = α/2: the envelope of z falls like e^{-αt/2}.
    # Fit log of the per-cycle maxima of |z| (mode 1 dominates a uniform load; the
    # higher modes decay at the same rate, so they only add a few % scatter).
    f1 = model["frequencies_hz"][0]
    cycle = int(round(1.0 / f1 / (t[1] - t[0])))
    peaks_t, peaks_z = [], []
    for k0 in range(0, len(z) - cycle, cycle):
        j = k0 + int(np.argmax(np.abs(z[k0:k0 + cycle])))
        peaks_t.append(t[j])
        peaks_z.append(abs(z[j]))
    slope = np.polyfit(peaks_t, np.log(peaks_z), 1)[0]
    assert -2.0 * slope == pytest.approx(alpha, rel=0.03)


def run_steps(s, outputs, n_steps, t0, h=1e-3, u_amp=100.0):
    """n_steps steps with a deterministic input pattern; returns the outputs after each."""
    ys = []
    t = t0
    for k in range(n_steps):
        s.set("u[2]", u_amp * np.sin(0.3 * k))
        s.set("p_wind", 10.0 * np.cos(0.2 * k))
        s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        ys.append(s.get(outputs))
    return np.array(ys)


def test_fmu_state_rollback_and_serialization_are_bit_exact(plant_fmu, plant_unzipped, plant_model):
    outputs = plant_matrices(plant_model)[5]
    s = LoggedSlave(plant_fmu, plant_unzipped)
    s2 = LoggedSlave(plant_fmu, plant_unzipped, name="second")
    try:
        s.init()
        run_steps(s, outputs, 10, 0.0)
        state = s.fmu.getFMUstate()
        first = run_steps(s, outputs, 25, 0.01)
        s.fmu.setFMUstate(state)
        again = run_steps(s, outputs, 25, 0.01)
        assert np.array_equal(first, again)  # bit for bit
        blob = s.fmu.serializeFMUstate(state)
        # restore into another instance (also in StepComplete) and re-step
        s2.init()
        st2 = s2.fmu.deSerializeFMUstate(blob)
        s2.fmu.setFMUstate(st2)
        third = run_steps(s2, outputs, 25, 0.01)
        assert np.array_equal(first, third)
        # corruption anywhere is refused with a reason, the instance is not touched
        for pos in (0, len(blob) // 2, len(blob) - 1):
            bad = bytearray(blob)
            bad[pos] ^= 0x10
            with pytest.raises(Exception):
                s.fmu.deSerializeFMUstate(bytes(bad))
        assert any("corrupted" in m or "magic" in m for m in s.errors())
        with pytest.raises(Exception):
            s2.fmu.deSerializeFMUstate(blob[:-5])
        assert any("truncated" in m or "header says" in m for m in s2.errors())
        s.fmu.freeFMUstate(state)
    finally:
        free_all([s, s2])


def test_serialized_state_from_another_model_is_refused(plant_fmu, plant_unzipped, bare_fmu, tmp_path):
    s = LoggedSlave(plant_fmu, plant_unzipped)
    bare = LoggedSlave(bare_fmu, unzip(bare_fmu, tmp_path / "bare"))
    try:
        bare.init()
        blob = bare.fmu.serializeFMUstate(bare.fmu.getFMUstate())
        s.init()
        with pytest.raises(Exception):
            s.fmu.deSerializeFMUstate(blob)
        assert any("belongs to model GUID" in m for m in s.errors())
    finally:
        s.free()
        bare.free()
