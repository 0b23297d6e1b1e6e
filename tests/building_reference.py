"""Independent numpy references for the building coupling tests (test_building.py).

* ``FullBeam``: the beam's finite-element matrices *including the clamped node*,
  assembled here from the config in model.json (Hermite cubic elements,
  consistent mass, laminated sections under the patches), so the support
  reaction can be written out from the clamped rows. Checked against
  model.json's free-DOF matrices by the tests.
* ``Monolithic``: building + beam (+ controller) as one linear system,
  simulated exactly: the ground acceleration linear between its samples
  (first-order hold), the wind pressure and nothing else held, all on one
  grid that contains every breakpoint, one matrix exponential per step size.

The monolithic model (DOFs: floors u relative to the ground, beam q relative
to the roof, velocities, controller state ξ):

    roof absolute acceleration   a_N = ü_N + a_g
    building                     M_b ü + C_b u̇ + K_b u = −M_b 1 a_g + e_N S
    beam (free rows)             M q̈ + D q̇ + K q = f_w p + F_a V − m_r a_N,   m_r = M_f: r
    reaction (clamped w row c)   S = −( M_c: (r a_N + [0; q̈]) + D_cf q̇ + K_cf q − f_w,c p − F_a,c V )
    controller                   ξ̇ = A_K ξ + B_K y,  V = C_K ξ + D_K y,  y = q_w (deflections)

with r the rigid translation (1 on every w, 0 on every ψ, clamped node
included). S is the force the beam transmits into the roof in +w: minus the
reaction the support exerts on the beam, straight from the clamped row of the
full equations M_full Ẅ + D_full [0; q̇] + K_full [0; q] = F + [R; 0].
"""
from __future__ import annotations

import numpy as np
import scipy.linalg


class FullBeam:
    """The beam's full matrices (2(ne+1) DOFs [w0, ψ0, w1, ψ1, …]) from a beam config."""

    def __init__(self, beam_cfg: dict):
        c = beam_cfg
        ne, length = c["elements"], c["length"]
        b, h = c["width"], c["thickness"]
        p = c["piezo"]
        le = length / ne
        ei_host = c["host"]["youngs_modulus"] * b * h**3 / 12
        rho_a_host = c["host"]["density"] * b * h

        def layer_ei(bp, hp):
            return p["youngs_modulus"] * bp * ((h / 2 + hp) ** 3 - (h / 2) ** 3) / 3

        ei_patch = layer_ei(p["sensor_width"], p["sensor_thickness"]) + \
            layer_ei(p["actuator_width"], p["actuator_thickness"])
        rho_a_patch = p["density"] * (p["sensor_width"] * p["sensor_thickness"]
                                      + p["actuator_width"] * p["actuator_thickness"])
        spans = [(int(round(pt["start"] / le)), int(round(pt["end"] / le))) for pt in c["patches"]]
        ei = np.full(ne, ei_host)
        rho_a = np.full(ne, rho_a_host)
        for s, e in spans:
            ei[s:e] += ei_patch
            rho_a[s:e] += rho_a_patch
        nd = 2 * (ne + 1)
        m = np.zeros((nd, nd))
        k = np.zeros((nd, nd))
        fw = np.zeros(nd)
        l = le
        ke0 = np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l * l, -6 * l, 2 * l * l],
                        [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l * l, -6 * l, 4 * l * l]]) / l**3
        me0 = np.array([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                        [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l * l, -22 * l, 4 * l * l]]) * l / 420
        fe = b * l * np.array([0.5, l / 12, 0.5, -l / 12])
        for el in range(ne):
            sl = slice(2 * el, 2 * el + 4)
            k[sl, sl] += ei[el] * ke0
            m[sl, sl] += rho_a[el] * me0
            fw[sl] += fe
        ma = p["youngs_modulus"] * p["d31"] * p["actuator_width"] * (h + p["actuator_thickness"]) / 2
        fa = np.zeros((nd, len(spans)))
        for j, (s, e) in enumerate(spans):
            fa[2 * s + 1, j] -= ma
            fa[2 * e + 1, j] += ma
        d = c["damping"]
        if d["model"] != "rayleigh":
            raise ValueError("FullBeam: only Rayleigh damping is modelled here")
        self.ne, self.length = ne, length
        self.m_full, self.k_full, self.f_wind, self.f_act = m, k, fw, fa
        self.d_full = d["alpha"] * m + d["beta"] * k
        self.r = np.array([1.0 if i % 2 == 0 else 0.0 for i in range(nd)])
        self.mass_per_length = rho_a
        self.element_length = le

    # free (f) and clamped (c) partitions
    def ff(self, a):
        return a[2:, 2:]

    def total_mass(self) -> float:
        """∫ρA dx [kg] (element by element)."""
        return float(np.sum(self.mass_per_length) * self.element_length)

    def first_moment(self) -> float:
        """∫ρA x dx [kg·m] about the support."""
        le = self.element_length
        mids = (np.arange(self.ne) + 0.5) * le
        return float(np.sum(self.mass_per_length * le * mids))


def foh_zoh_step(a, b_lin, b_hold, dt):
    """Exact one-step maps of ż = A z + B_lin v(t) + B_hold w for v linear over the
    step and w constant: z⁺ = Φ z + G0 v_k + G1 (v_{k+1} − v_k) + Gh w_k."""
    n, nl, nh = a.shape[0], b_lin.shape[1], b_hold.shape[1]
    size = n + 2 * nl + nh
    m = np.zeros((size, size))
    m[:n, :n] = a
    m[:n, n:n + nl] = b_lin
    m[:n, n + nl:n + nl + nh] = b_hold
    m[n:n + nl, n + nl + nh:] = np.eye(nl)  # v̇ = slope
    e = scipy.linalg.expm(m * dt)
    return (e[:n, :n], e[:n, n:n + nl], e[:n, n + nl + nh:] / dt, e[:n, n + nl:n + nl + nh])


class Monolithic:
    """Building + beam (+ controller) assembled as one linear system (module doc).

    Parameters
    ----------
    m_b, c_b, k_b : (N, N) arrays
        The building's mass, damping and stiffness (DOFs relative to the ground).
    beam : FullBeam
    controller : (A_K, B_K, C_K, D_K) or None
    """

    def __init__(self, m_b, c_b, k_b, beam: FullBeam, controller=None):
        nb = m_b.shape[0]
        fb = beam
        nq = fb.m_full.shape[0] - 2
        mff, kff, dff = fb.ff(fb.m_full), fb.ff(fb.k_full), fb.ff(fb.d_full)
        m_r = fb.m_full[2:, :] @ fb.r            # M_f: r
        mc = fb.m_full[0, :]                      # clamped w row
        kcf, dcf = fb.k_full[0, 2:], fb.d_full[0, 2:]
        fwf, fwc = fb.f_wind[2:], fb.f_wind[0]
        faf, fac = fb.f_act[2:, :], fb.f_act[0, :]
        na = faf.shape[1]
        iy = np.arange(0, nq, 2)                  # deflection DOFs of q
        e_n = np.zeros(nb)
        e_n[-1] = 1.0
        nk = 0 if controller is None else controller[0].shape[0]
        npos = nb + nq
        nz = 2 * npos + nk
        # Second-order rows: Ms · [ü; q̈] = −Ks [u; q] − Cs [u̇; q̇] + Bv V + Bg a_g + Bp p.
        # Roof row: S = −(mc·r a_N + mc_f q̈ + dcf q̇ + kcf q − fwc p − fac V), a_N = ü_N + a_g.
        mcr = mc @ fb.r
        ms = np.zeros((npos, npos))
        ms[:nb, :nb] = m_b + mcr * np.outer(e_n, e_n)
        ms[:nb, nb:] = np.outer(e_n, mc[2:])
        ms[nb:, :nb] = np.outer(m_r, e_n)
        ms[nb:, nb:] = mff
        ks = np.zeros((npos, npos))
        ks[:nb, :nb] = k_b
        ks[:nb, nb:] = np.outer(e_n, kcf)
        ks[nb:, nb:] = kff
        cs = np.zeros((npos, npos))
        cs[:nb, :nb] = c_b
        cs[:nb, nb:] = np.outer(e_n, dcf)
        cs[nb:, nb:] = dff
        bg = np.concatenate([-m_b @ np.ones(nb) - mcr * e_n, -m_r])
        bp = np.concatenate([fwc * e_n, fwf])
        bv = np.vstack([np.outer(e_n, fac), faf])
        msi = np.linalg.inv(ms)
        a = np.zeros((nz, nz))
        a[:npos, npos:2 * npos] = np.eye(npos)
        a[npos:2 * npos, :npos] = -msi @ ks
        a[npos:2 * npos, npos:2 * npos] = -msi @ cs
        b = np.zeros((nz, 2))
        b[npos:2 * npos, 0] = msi @ bg
        b[npos:2 * npos, 1] = msi @ bp
        sel_y = np.zeros((len(iy), nz))
        sel_y[np.arange(len(iy)), nb + iy] = 1.0
        if controller is not None:
            ak, bk, ck, dk = (np.asarray(x, float) for x in controller)
            # V = C_K ξ + D_K y enters the acceleration rows through Ms⁻¹ Bv.
            vmap = np.zeros((na, nz))
            vmap[:, 2 * npos:] = ck
            vmap += dk @ sel_y
            a[npos:2 * npos, :] += msi @ bv @ vmap
            a[2 * npos:, 2 * npos:] = ak
            a[2 * npos:, :] += bk @ sel_y
            self.vmap = vmap
        else:
            self.vmap = np.zeros((na, nz))
        self.a, self.b = a, b
        self.nb, self.nq, self.npos = nb, nq, npos
        self.beam = fb
        self._mc, self._kcf, self._dcf, self._fwc, self._fac = mc, kcf, dcf, fwc, fac

    def simulate(self, ground, wind_samples, wind_dt, grid_dt, t_end):
        """The exact response on the grid t_j = j grid_dt, 0 ≤ t_j ≤ t_end.

        ground : GroundMotion (a_g linear between samples; its dt a multiple of grid_dt)
        wind_samples, wind_dt : p held over [i wind_dt, (i+1) wind_dt) (multiple of grid_dt)

        Returns a dict of arrays on the grid: time, roof_acceleration (absolute),
        roof_displacement, tip (w at the last node), base_shear, voltages, z.
        """
        for name, dt in (("ground.dt", ground.dt), ("wind_dt", wind_dt)):
            ratio = dt / grid_dt
            if abs(ratio - round(ratio)) > 1e-9:
                raise ValueError(f"{name} = {dt} is not a multiple of grid_dt = {grid_dt}")
        n = int(round(t_end / grid_dt))
        t = grid_dt * np.arange(n + 1)
        ag = ground.at(t)
        widx = np.minimum(np.floor(t / wind_dt + 1e-9).astype(int), len(wind_samples) - 1)
        p = np.asarray(wind_samples, float)[widx]
        phi, g0, g1, gh = foh_zoh_step(self.a, self.b[:, [0]], self.b[:, [1]], grid_dt)
        z = np.zeros((n + 1, self.a.shape[0]))
        for j in range(n):
            z[j + 1] = phi @ z[j] + g0[:, 0] * ag[j] + g1[:, 0] * (ag[j + 1] - ag[j]) + gh[:, 0] * p[j]
        zdot = z @ self.a.T + np.outer(ag, self.b[:, 0]) + np.outer(p, self.b[:, 1])
        nb, nq, npos = self.nb, self.nq, self.npos
        udd = zdot[:, npos:npos + nb]
        qdd = zdot[:, npos + nb:2 * npos]
        q = z[:, nb:npos]
        qd = z[:, npos + nb:2 * npos]
        a_roof = udd[:, -1] + ag
        volts = z @ self.vmap.T
        shear = -(a_roof * (self._mc @ self.beam.r) + qdd @ self._mc[2:]
                  + qd @ self._dcf + q @ self._kcf - self._fwc * p - volts @ self._fac)
        return {"time": t, "roof_acceleration": a_roof, "roof_displacement": z[:, nb - 1],
                "floor_displacement": z[:, :nb], "tip": q[:, nq - 2], "base_shear": shear,
                "voltages": volts, "z": z}
