"""Couple the smartbeam plant and controller FMUs with a building model in OpenSees.

The case: a smart cantilever (a roof-mounted mast, sign or antenna: the
ordinary smartbeam beam) is fixed on the roof of an N-storey building. The
ground shakes the building, the wind loads the beam, the H∞ controller damps
the beam, and the beam's base shear acts back on the roof.

The building is a shear frame in OpenSeesPy: one horizontal DOF per floor
(floor i at node i, the ground at node 0, fixed), a lumped mass per floor and
a linear spring (``zeroLength`` element, ``Elastic`` material) per storey,
Rayleigh damping C = α M + β K with the damping ratio ζ on two chosen modes.
The ground motion a_g(t) is a ``UniformExcitation`` pattern on a ``Path``
time series (linear interpolation between samples), so OpenSees' DOFs are
relative to the ground; the roof's absolute acceleration is ü_N + a_g. The
beam's load on the roof is a nodal load on node N, changed every step through
an OpenSees parameter. Newmark's average-acceleration rule integrates the
building, ``substeps`` steps per communication step.

Ports and signs (the plant FMU's conventions, README "Coupling with a building
model"):

* ``a_base`` [m/s²] ← the roof's absolute acceleration ü_N + a_g, in the
  beam's +w direction (the building's DOF direction is the beam's w);
* ``base_shear`` [N] → a horizontal force on the roof in the same direction:
  the load the beam puts into its support (quasi-statically −m_beam · a_base);
* ``base_moment`` is not carried: a shear frame has no floor rotations (its
  floors are rigid in rotation), so the moment goes into the idealization.

Order of operations
-------------------
With communication step h and t_k = k h (computed from k, never accumulated),
at every t_k:

1. read the roof's absolute acceleration a_N(t_k) = ü_N(t_k) + a_g(t_k) from
   OpenSees (its state at t_k, in equilibrium with the roof load of step k−1);
2. set the plant's ``a_base`` ← a_N(t_k) and ``p_wind`` ← p(t_k);
3. the plant/controller exchange of ``tests/master.py`` (steps 2–5 there):
   read ``w[i]`` (no feedthrough), set the controller's ``y[i]``, read its
   ``u[i]`` and ``saturation_count``, set the plant's ``u[i]``;
4. read every plant output, now consistent with the inputs of t_k (the support
   reactions have feedthrough from ``a_base``, ``u`` and ``p_wind``), and
   record the row of t_k;
5. set the OpenSees roof load F_k ← ``base_shear``(t_k) (0 with
   ``feedback=False``);
6. ``doStep(t_k, h)`` on the plant, then the controller, then advance OpenSees
   from t_k to t_k + h (``substeps`` Newmark steps, all with the load F_k).

After the last step 1–4 run once more, so the record covers t_0 … t_N.

Coupling delay
--------------
The exchange is explicit (Jacobi between the building and the beam): over
[t_k, t_k + h) the beam sees the roof acceleration of t_k held (zero-order
hold: on average a delay of h/2), and the building sees the base shear of t_k
as a constant load (Newmark weights the load at both ends of each step, so
the first substep still carries F_{k−1}: a delay between h/2 and h). Both are
O(h): the co-simulation converges to the monolithic solution at first order
in h (``tests/test_building.py`` measures it). ``base_shear`` feeds
−m_beam · a_base straight through, so with a beam-to-roof mass ratio μ the
explicit exchange also carries a parasitic mode that decays as (−μ)^k; it is
stable for μ < 1 (a heavy beam needs an implicit / iterated coupling beyond).

Model Exchange variant
----------------------
``integrate_model_exchange`` couples without a delay: the building (its numpy
matrices, the equations OpenSees integrates above) and the plant FMU's Model
Exchange interface are one ODE, z = [u; u̇; x], integrated by scipy's
``solve_ivp`` (Radau, the constant Jacobian passed) at a tight tolerance. Each
evaluation of the right-hand side sets the plant's continuous states and inputs
and reads ``base_shear`` and ẋ through fmpy's ``FMU2Model``. The roof
acceleration and the base shear form an algebraic loop (``base_shear`` feeds
``a_base`` straight through); both are linear, so it is solved exactly: with
d = ∂base_shear/∂a_base (``fmi2GetDirectionalDerivative``, once) and S₀ the base
shear read with ``a_base`` = 0, a_N = (f_N + g S₀)/(1 − g d), f = M⁻¹(−C u̇ − K u),
g = (M⁻¹)_NN, and S = S₀ + d a_N. The error against the monolithic solution is
then the solver's (``tests/test_building.py``: below 10 (rtol + atol/s) relative,
s the response's RMS, at rtol = 1e-10, atol = 1e-12), not first order in h. The
controller FMU has no Model Exchange: the variant runs the beam open loop.

Public API
----------
``ShearBuilding``               storey masses and stiffnesses, Rayleigh damping, numpy matrices
``GroundMotion``                a uniformly sampled a_g(t) [m/s²]; ``read_csv`` reads ``smartbeam ground-motion``
``OpenSeesBuilding``            the building in openseespy (one per process: OpenSees is a global)
``cosimulate(...)``             the loop above → ``BuildingRecord``
``integrate_model_exchange(...)`` building + plant Model Exchange as one ODE → ``BuildingRecord``
``response_spectrum(...)``      pseudo-acceleration spectrum (exact piecewise-linear SDOF integration)
``wind_pressure(speed)``        p = ½ ρ_air C_u V|V| (the smartbeam [wind] defaults)
"""

from __future__ import annotations

import ctypes
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
import scipy.linalg
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave

RHO_AIR = 1.225
"""Air density [kg/m³] (smartbeam ``[wind] air_density`` default)."""
C_U = 1.5
"""Pressure coefficient (smartbeam ``[wind] pressure_coefficient`` default)."""


def wind_pressure(speed):
    """Wind pressure p = ½ ρ_air C_u V|V| [Pa] for wind speed(s) V [m/s]."""
    v = np.asarray(speed, dtype=float)
    return (0.5 * RHO_AIR * C_U) * v * np.abs(v)


# --------------------------------------------------------------------------- building


@dataclass
class ShearBuilding:
    """An N-storey shear frame: floor masses, storey stiffnesses, Rayleigh damping.

    Defaults (our choices, a generic mid-rise frame, not a particular building):
    10 storeys of 1.0e5 kg (a floor of ~25 m × 25 m at ~160 kg/m²), storey
    stiffness 1.77e8 N/m, which gives T₁ = 1.0 s (the T ≈ 0.1 N rule of thumb),
    5 % Rayleigh damping on modes 1 and 3 (the band that carries the roof's
    response), storey height 3.5 m (used only for drift ratios). ``storey_mass`` / ``storey_stiffness`` may be a number (uniform)
    or one value per floor / storey, ground floor first.
    """

    storeys: int = 10
    storey_mass: float | Sequence[float] = 1.0e5
    storey_stiffness: float | Sequence[float] = 1.77e8
    damping_ratio: float = 0.05
    damping_modes: tuple[int, int] = (1, 3)
    storey_height: float = 3.5

    def __post_init__(self):
        if int(self.storeys) != self.storeys or self.storeys < 1:
            raise ValueError(f"ShearBuilding.storeys = {self.storeys!r}: must be an integer >= 1")
        for name in ("storey_mass", "storey_stiffness"):
            v = self._per_storey(name)
            if not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(f"ShearBuilding.{name} = {getattr(self, name)!r}: must be positive")
        if not (self.damping_ratio >= 0 and np.isfinite(self.damping_ratio)):
            raise ValueError(f"ShearBuilding.damping_ratio = {self.damping_ratio!r}: must be >= 0")
        i, j = self.damping_modes
        if not (1 <= i <= self.storeys and 1 <= j <= self.storeys):
            raise ValueError(f"ShearBuilding.damping_modes = {self.damping_modes!r}: "
                             f"must be two mode numbers in 1..{self.storeys}")

    def _per_storey(self, name) -> np.ndarray:
        v = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
        if v.size == 1:
            v = np.full(self.storeys, v[0])
        if v.size != self.storeys:
            raise ValueError(f"ShearBuilding.{name} has {v.size} values for {self.storeys} storeys")
        return v

    def masses(self) -> np.ndarray:
        """Floor masses m_1 … m_N [kg] (m_N the roof)."""
        return self._per_storey("storey_mass")

    def stiffnesses(self) -> np.ndarray:
        """Storey stiffnesses k_1 … k_N [N/m] (k_1 between ground and floor 1)."""
        return self._per_storey("storey_stiffness")

    def mass_matrix(self) -> np.ndarray:
        """M = diag(m) [kg]."""
        return np.diag(self.masses())

    def stiffness_matrix(self) -> np.ndarray:
        """K of the chain ground–1–2–…–N [N/m] (DOFs relative to the ground)."""
        k = self.stiffnesses()
        n = self.storeys
        kk = np.zeros((n, n))
        for s in range(n):  # storey s joins floor s-1 (ground for s = 0) and floor s
            kk[s, s] += k[s]
            if s > 0:
                kk[s - 1, s - 1] += k[s]
                kk[s, s - 1] -= k[s]
                kk[s - 1, s] -= k[s]
        return kk

    def omegas(self) -> np.ndarray:
        """Undamped angular frequencies ω_1 < … < ω_N [rad/s]."""
        lam = scipy.linalg.eigh(self.stiffness_matrix(), self.mass_matrix(), eigvals_only=True)
        return np.sqrt(lam)

    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies [Hz]."""
        return self.omegas() / (2 * np.pi)

    def rayleigh(self) -> tuple[float, float]:
        """(α, β) of C = α M + β K with damping ratio ζ on both ``damping_modes``:
        ζ = α/(2ω) + βω/2 at ω_i and ω_j gives α = 2ζ ω_i ω_j/(ω_i + ω_j),
        β = 2ζ/(ω_i + ω_j)."""
        w = self.omegas()
        wi, wj = w[self.damping_modes[0] - 1], w[self.damping_modes[1] - 1]
        z = self.damping_ratio
        return 2 * z * wi * wj / (wi + wj), 2 * z / (wi + wj)

    def damping_matrix(self) -> np.ndarray:
        """C = α M + β K [N·s/m]."""
        a, b = self.rayleigh()
        return a * self.mass_matrix() + b * self.stiffness_matrix()


@dataclass
class GroundMotion:
    """A uniformly sampled absolute ground acceleration a_g(k dt) [m/s²], k = 0 … n−1.

    Between samples a_g is linear (as OpenSees' ``Path`` series interpolates);
    one zero sample is appended at the end, so a_g ramps to 0 over the step
    after the record and stays 0 (``at``; OpenSees gets the same samples).
    """

    dt: float
    accel: np.ndarray

    def __post_init__(self):
        self.accel = np.asarray(self.accel, dtype=float)
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise ValueError(f"GroundMotion.dt = {self.dt!r}: must be positive")
        if self.accel.ndim != 1 or self.accel.size < 2 or not np.all(np.isfinite(self.accel)):
            raise ValueError("GroundMotion.accel: needs at least 2 finite samples")
        self._samples = np.append(self.accel, 0.0)
        self._times = self.dt * np.arange(self._samples.size)

    @classmethod
    def read_csv(cls, path) -> "GroundMotion":
        """Reads ``smartbeam ground-motion``'s ``time [s],acceleration [m/s^2]`` CSV."""
        path = Path(path)
        header = path.read_text().splitlines()[0]
        if header.strip() != "time [s],acceleration [m/s^2]":
            raise ValueError(f"{path}: expected the header 'time [s],acceleration [m/s^2]', "
                             f"found {header!r} (convert records with `smartbeam ground-motion`)")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        t, a = data[:, 0], data[:, 1]
        dt = (t[-1] - t[0]) / (len(t) - 1)
        if np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
            raise ValueError(f"{path}: times are not uniformly spaced")
        return cls(dt=float(dt), accel=a)

    def samples(self) -> np.ndarray:
        """The samples OpenSees receives: the record and one trailing zero."""
        return self._samples.copy()

    def at(self, t):
        """a_g(t) [m/s²]: linear between samples, 0 from one step after the record."""
        return np.interp(t, self._times, self._samples, left=self._samples[0], right=0.0)

    @property
    def duration(self) -> float:
        """(n − 1) dt [s]."""
        return (self.accel.size - 1) * self.dt

    def pga(self) -> float:
        """Peak |a_g| [m/s²]."""
        return float(np.max(np.abs(self.accel)))

    def scaled(self, factor: float) -> "GroundMotion":
        """The same record times ``factor``."""
        return GroundMotion(self.dt, self.accel * factor)


class OpenSeesBuilding:
    """The shear building in OpenSeesPy under uniform excitation, with a roof load.

    OpenSees keeps one model per process: building a second instance wipes the
    first. DOFs are relative to the ground (``UniformExcitation``).

    Parameters
    ----------
    building : ShearBuilding
    ground : GroundMotion, optional
        The excitation (none: the building is loaded only at the roof).
    substeps : int
        Newmark steps per call of ``advance``.
    """

    _ROOF_LOAD_PARAM = 1

    def __init__(self, building: ShearBuilding, ground: GroundMotion | None = None,
                 substeps: int = 1):
        try:  # imported here: only this class needs it
            import openseespy.opensees as ops
        except (ImportError, OSError) as e:
            raise RuntimeError(
                f"openseespy cannot be loaded ({e}); it needs the system's BLAS and LAPACK: "
                "install, as root, apt-get install libblas3 liblapack3") from e
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps = {substeps!r}: must be an integer >= 1")
        self.ops = ops
        self.building = building
        self.ground = ground
        self.substeps = int(substeps)
        n = building.storeys
        ops.wipe()
        ops.logFile("/dev/null", "-noEcho")  # no console chatter from OpenSees
        ops.model("basic", "-ndm", 1, "-ndf", 1)
        ops.node(0, 0.0)
        ops.fix(0, 1)
        for i, (m, k) in enumerate(zip(building.masses(), building.stiffnesses()), start=1):
            ops.node(i, 0.0)
            ops.mass(i, float(m))
            ops.uniaxialMaterial("Elastic", i, float(k))
            # zeroLength elements leave out stiffness-proportional Rayleigh
            # damping unless asked to (-doRayleigh 1).
            ops.element("zeroLength", i, i - 1, i, "-mat", i, "-dir", 1, "-doRayleigh", 1)
        alpha, beta = building.rayleigh()
        # Stiffness-proportional on the current tangent (= the initial one: linear).
        ops.rayleigh(alpha, beta, 0.0, 0.0)
        ops.timeSeries("Constant", 2)
        ops.pattern("Plain", 2, 2)
        ops.load(n, 0.0)
        ops.parameter(self._ROOF_LOAD_PARAM, "loadPattern", 2, "loadAtNode", n, 1)
        if ground is not None:
            ops.timeSeries("Path", 1, "-dt", ground.dt, "-values", *ground.samples().tolist())
            ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
        ops.constraints("Plain")
        ops.numberer("Plain")
        ops.system("FullGeneral")
        ops.algorithm("Linear")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.analysis("Transient")
        self.roof = n

    def eigen_frequencies_hz(self) -> np.ndarray:
        """Natural frequencies from ``ops.eigen`` (all N modes, LAPACK generalized solver)."""
        lam = np.asarray(self.ops.eigen("-fullGenLapack", self.building.storeys), dtype=float)
        return np.sqrt(lam) / (2 * np.pi)

    def time(self) -> float:
        """OpenSees' current time [s]."""
        return float(self.ops.getTime())

    def set_roof_load(self, force: float) -> None:
        """Sets the horizontal roof load [N] (+ in the DOF direction)."""
        self.ops.updateParameter(self._ROOF_LOAD_PARAM, float(force))

    def advance(self, h: float) -> None:
        """Integrates from t to t + h in ``substeps`` Newmark steps."""
        code = self.ops.analyze(self.substeps, h / self.substeps)
        if code != 0:
            raise RuntimeError(f"OpenSees analyze failed at t = {self.time()} s (code {code})")

    def displacements(self) -> np.ndarray:
        """Floor displacements relative to the ground [m], floor 1 … N."""
        return np.array([self.ops.nodeDisp(i, 1) for i in range(1, self.roof + 1)])

    def relative_accelerations(self) -> np.ndarray:
        """Floor accelerations relative to the ground [m/s²]."""
        return np.array([self.ops.nodeAccel(i, 1) for i in range(1, self.roof + 1)])

    def roof_absolute_acceleration(self, t: float) -> float:
        """ü_N(t) + a_g(t) [m/s²] (call when OpenSees is at time t)."""
        a_g = self.ground.at(t) if self.ground is not None else 0.0
        return float(self.ops.nodeAccel(self.roof, 1)) + float(a_g)


# --------------------------------------------------------------------------- co-simulation


class _Slave:
    """An FMU2Slave extracted, instantiated and initialized, with name → vr lookup."""

    def __init__(self, path, name: str, start_values: Mapping[str, float] | None = None):
        self.md = read_model_description(str(path))
        self.unzip_dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip_dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for k, v in (start_values or {}).items():
            if k not in self.vr:
                raise KeyError(f"{path}: no variable named {k!r}")
            self.fmu.setReal([self.vr[k]], [float(v)])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def indexed(self, prefix: str, names) -> list[str]:
        found = sorted((int(n[len(prefix) + 1:-1]), n) for n in names
                       if n.startswith(prefix + "[") and n.endswith("]"))
        return [n for _, n in found]

    def close(self):
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.unzip_dir, ignore_errors=True)


@dataclass
class BuildingRecord:
    """Everything ``cosimulate`` recorded at t_0 … t_N (arrays of length N + 1)."""

    time: np.ndarray
    ground_acceleration: np.ndarray
    """a_g(t_k) [m/s²]."""
    roof_acceleration: np.ndarray
    """The roof's absolute acceleration a_N(t_k) [m/s²] (= the plant's ``a_base``)."""
    floor_displacement: np.ndarray
    """(N+1) × storeys, relative to the ground [m]."""
    p_wind: np.ndarray
    plant: dict[str, np.ndarray] = field(default_factory=dict)
    """Every plant output by name (``w[i]``, ``psi[i]``, ``v_sensor[i]``, ``base_shear``, …)."""
    controller: dict[str, np.ndarray] = field(default_factory=dict)
    """Every controller output by name (``u[i]``, ``saturation_count``); empty open loop."""

    @property
    def storey_drift(self) -> np.ndarray:
        """(N+1) × storeys inter-storey drifts x_i − x_{i−1} [m] (x_0 = 0, the ground)."""
        x = self.floor_displacement
        return np.diff(np.hstack([np.zeros((x.shape[0], 1)), x]), axis=1)

    def tip(self) -> np.ndarray:
        """The beam tip's deflection relative to the roof [m] (the last ``w[i]``)."""
        names = sorted((int(n[2:-1]), n) for n in self.plant if n.startswith("w["))
        return self.plant[names[-1][1]]

    def voltages(self) -> np.ndarray:
        """(N+1) × n_a actuator voltages [V] (zeros open loop)."""
        names = [n for _, n in sorted((int(n[2:-1]), n) for n in self.controller
                                      if n.startswith("u["))]
        if not names:
            return np.zeros((self.time.size, 0))
        return np.column_stack([self.controller[n] for n in names])


def cosimulate(building: ShearBuilding, plant_fmu, controller_fmu=None, *,
               ground: GroundMotion | None, step: float, duration: float,
               wind: Callable[[float], float] | None = None, feedback: bool = True,
               substeps: int = 1, plant_start: Mapping[str, float] | None = None,
               controller_start: Mapping[str, float] | None = None) -> BuildingRecord:
    """Runs the building (OpenSees), the plant FMU and the controller FMU together.

    The order of operations and the coupling delay are in the module doc.

    Parameters
    ----------
    building : ShearBuilding
    plant_fmu, controller_fmu : path
        ``SmartBeamPlant.fmu`` and ``SmartBeamController.fmu`` (``None``: open
        loop, the plant's ``u[i]`` stay 0).
    ground : GroundMotion or None
        The ground acceleration (``None``: no ground motion).
    step : float
        Communication step h [s].
    duration : float
        Simulated time T [s]; N = round(T / h) steps.
    wind : callable t ↦ p_wind [Pa], optional
        Sampled at each t_k and held over the step; default 0.
    feedback : bool
        ``False`` leaves the base shear out of the building (the beam is then
        carried without acting back: the mistake a test must detect).
    substeps : int
        Newmark steps of OpenSees per communication step.
    plant_start, controller_start : mapping, optional
        Start values / parameters set before initialization (e.g. ``{"u_max": 50}``).

    Returns
    -------
    BuildingRecord
    """
    if not (step > 0 and np.isfinite(step)):
        raise ValueError(f"cosimulate: step = {step!r} must be positive")
    n_steps = int(round(duration / step))
    if n_steps < 0 or not np.isfinite(duration):
        raise ValueError(f"cosimulate: duration = {duration!r} must be >= 0")
    bld = OpenSeesBuilding(building, ground, substeps)
    plant = _Slave(plant_fmu, "plant", plant_start)
    ctrl = _Slave(controller_fmu, "controller", controller_start) \
        if controller_fmu is not None else None
    try:
        out_names = plant.outputs
        out_vr = [plant.vr[n] for n in out_names]
        i_shear = out_names.index("base_shear")
        in_vr = [plant.vr["a_base"], plant.vr["p_wind"]]
        w_vr = [plant.vr[n] for n in plant.indexed("w", plant.outputs)]
        pu_vr = [plant.vr[n] for n in plant.indexed("u", plant.vr)]
        if ctrl is not None:
            cy_vr = [ctrl.vr[n] for n in ctrl.indexed("y", ctrl.vr)]
            c_real = [n for n in ctrl.outputs if ctrl.variables[n].type == "Real"]
            c_int = [n for n in ctrl.outputs if ctrl.variables[n].type == "Integer"]
            c_real_vr = [ctrl.vr[n] for n in c_real]
            c_int_vr = [ctrl.vr[n] for n in c_int]
            cu_idx = [c_real.index(n) for n in ctrl.indexed("u", c_real)]
            if len(cy_vr) != len(w_vr) or len(cu_idx) != len(pu_vr):
                raise ValueError(f"{controller_fmu}: {len(cy_vr)} inputs / {len(cu_idx)} outputs "
                                 f"for a plant with {len(w_vr)} deflections / {len(pu_vr)} actuators")
            c_rec = np.zeros((n_steps + 1, len(c_real) + len(c_int)))
        rows = n_steps + 1
        times = np.empty(rows)
        a_g = np.empty(rows)
        a_roof = np.empty(rows)
        p_rec = np.empty(rows)
        disp = np.empty((rows, building.storeys))
        plant_rec = np.empty((rows, len(out_vr)))
        for k in range(rows):
            t = k * step
            a_n = bld.roof_absolute_acceleration(t)
            p = float(wind(t)) if wind is not None else 0.0
            plant.fmu.setReal(in_vr, [a_n, p])
            if ctrl is not None:
                ctrl.fmu.setReal(cy_vr, plant.fmu.getReal(w_vr))
                cr = ctrl.fmu.getReal(c_real_vr)
                plant.fmu.setReal(pu_vr, [cr[i] for i in cu_idx])
                c_rec[k, :len(cr)] = cr
                if c_int_vr:
                    c_rec[k, len(cr):] = ctrl.fmu.getInteger(c_int_vr)
            y = plant.fmu.getReal(out_vr)
            times[k], a_roof[k], p_rec[k] = t, a_n, p
            a_g[k] = ground.at(t) if ground is not None else 0.0
            disp[k] = bld.displacements()
            plant_rec[k] = y
            if k < n_steps:
                bld.set_roof_load(y[i_shear] if feedback else 0.0)
                plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
                if ctrl is not None:
                    ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
                bld.advance(step)
        rec = BuildingRecord(time=times, ground_acceleration=a_g, roof_acceleration=a_roof,
                             floor_displacement=disp, p_wind=p_rec,
                             plant={n: plant_rec[:, i] for i, n in enumerate(out_names)})
        if ctrl is not None:
            for i, n in enumerate(c_real + c_int):
                rec.controller[n] = c_rec[:, i]
        return rec
    finally:
        plant.close()
        if ctrl is not None:
            ctrl.close()


# --------------------------------------------------------------------------- model exchange


class _ModelExchangePlant:
    """The plant FMU's Model Exchange interface (an fmpy FMU2Model), extracted,
    instantiated, initialized and in continuous-time mode, with name → vr lookup."""

    def __init__(self, path, start_values: Mapping[str, float] | None = None):
        self.md = read_model_description(str(path))
        if self.md.modelExchange is None:
            raise ValueError(f"{path}: the FMU has no Model Exchange interface")
        self.unzip_dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=self.unzip_dir,
                             modelIdentifier=self.md.modelExchange.modelIdentifier,
                             instanceName="plant")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for k, v in (start_values or {}).items():
            if k not in self.vr:
                raise KeyError(f"{path}: no variable named {k!r}")
            self.fmu.setReal([self.vr[k]], [float(v)])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        # No events in the plant: one event iteration, then continuous time.
        self.fmu.newDiscreteStates()
        self.fmu.enterContinuousTimeMode()
        self.n_states = len(self.md.derivatives)
        self._x = np.zeros(self.n_states)
        self._dx = np.zeros(self.n_states)
        self.fmu.getContinuousStates(self._pointer(self._x), self.n_states)
        self.states = self._x.copy()

    @staticmethod
    def _pointer(a: np.ndarray):
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def set_states(self, x) -> None:
        """fmi2SetContinuousStates(x)."""
        self._x[:] = x
        self.fmu.setContinuousStates(self._pointer(self._x), self.n_states)

    def derivatives(self) -> np.ndarray:
        """fmi2GetDerivatives: ẋ (a new array)."""
        self.fmu.getDerivatives(self._pointer(self._dx), self.n_states)
        return self._dx.copy()

    def close(self):
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.unzip_dir, ignore_errors=True)


def integrate_model_exchange(building: ShearBuilding, plant_fmu, *,
                             ground: GroundMotion | None, step: float, duration: float,
                             wind: Callable[[float], float] | None = None,
                             feedback: bool = True,
                             plant_start: Mapping[str, float] | None = None,
                             rtol: float = 1e-10, atol: float = 1e-15,
                             method: str = "Radau") -> BuildingRecord:
    """The building and the plant FMU's Model Exchange interface as one ODE, integrated
    by ``scipy.integrate.solve_ivp``: no coupling delay, the error is the solver's.

    The building is the numpy model of ``ShearBuilding`` (M ü + C u̇ + K u = −M 1 a_g +
    e_N S, DOFs relative to the ground: the equations OpenSees integrates in
    ``cosimulate``); the state is z = [u; u̇; x], x the plant's continuous states. The
    right-hand side at (t, z) sets x (``fmi2SetContinuousStates``) and the inputs
    (``fmi2SetReal``), reads ``base_shear`` (``fmi2GetReal``) and the plant's ẋ
    (``fmi2GetDerivatives``).

    The algebraic loop: ``base_shear`` has direct feedthrough from ``a_base``,
    S = S₀(x, p, u) + d · a_N with d = ∂S/∂a_base (the plant's D entry, from
    ``fmi2GetDirectionalDerivative`` once: the plant is linear), and the roof's
    absolute acceleration depends on S: a_N = ü_N + a_g = f_N + g S, with
    f = M⁻¹(−C u̇ − K u) and g = (M⁻¹)_NN (the −1 a_g of the forcing cancels a_g). So
    each evaluation reads S₀ with ``a_base`` = 0, solves a_N = (f_N + g S₀)/(1 − g d)
    exactly, sets ``a_base`` = a_N and reads ẋ; the building gets S = S₀ + d a_N.
    1 − g d > 0: d < 0 (a support acceleration pulls the beam's inertia against it).

    Inputs as ``cosimulate`` couples them: ``a_base`` is the roof's absolute
    acceleration (here at every solver time, exactly); a_g(t) is ``ground.at`` (linear
    between samples); ``p_wind`` is ``wind(t_k)`` held over [t_k, t_k + h). The
    integration restarts at every t_k = k h (the wind changes there; with h dividing
    the ground record's dt its kinks fall there too), and records the row of t_k as
    ``cosimulate`` does (``BuildingRecord``; ``controller`` stays empty).

    The controller FMU has Co-Simulation only, so the beam runs open loop here: its
    ``u[i]`` keep their start values (``plant_start``); ``cosimulate`` couples the
    controller.

    Parameters
    ----------
    building, plant_fmu, ground, step, duration, wind, feedback, plant_start
        As for ``cosimulate`` (``step`` is the output interval h).
    rtol, atol : float
        solve_ivp's tolerances (atol in the states' SI units: m, m/s, rad, rad/s).
    method : str
        solve_ivp's method; the default Radau (implicit, order 5) because the beam's
        highest modes make the ODE stiff (|λ| ~ 2e5 /s for the default beam). The
        Jacobian is constant (everything is linear) and passed to the solver.
    """
    import scipy.integrate
    if not (step > 0 and np.isfinite(step)):
        raise ValueError(f"integrate_model_exchange: step = {step!r} must be positive")
    n_steps = int(round(duration / step))
    if n_steps < 0 or not np.isfinite(duration):
        raise ValueError(f"integrate_model_exchange: duration = {duration!r} must be >= 0")
    m_inv = np.linalg.inv(building.mass_matrix())
    stiff = m_inv @ building.stiffness_matrix()
    damp = m_inv @ building.damping_matrix()
    nb = building.storeys
    g = m_inv[nb - 1, nb - 1] if feedback else 0.0
    plant = _ModelExchangePlant(plant_fmu, plant_start)
    try:
        fmu = plant.fmu
        vr_a, vr_p, vr_s = plant.vr["a_base"], plant.vr["p_wind"], plant.vr["base_shear"]
        d = fmu.getDirectionalDerivative([vr_s], [vr_a], [1.0])[0]
        out_vr = [plant.vr[n] for n in plant.outputs]

        def evaluate(t, z, p):
            """(ż, a_N, S) at (t, z) with the wind p: the loop solved as documented."""
            u, v, x = z[:nb], z[nb:2 * nb], z[2 * nb:]
            a_g = float(ground.at(t)) if ground is not None else 0.0
            fmu.setTime(t)
            plant.set_states(x)
            fmu.setReal([vr_a, vr_p], [0.0, p])
            s0 = fmu.getReal([vr_s])[0]
            f = -stiff @ u - damp @ v
            a_n = (f[-1] + g * s0) / (1.0 - g * d)
            fmu.setReal([vr_a], [a_n])
            shear = s0 + d * a_n
            acc = f - a_g + (m_inv[:, -1] * shear if feedback else 0.0)
            return np.concatenate([v, acc, plant.derivatives()]), a_n, shear

        z0 = np.concatenate([np.zeros(2 * nb), plant.states])
        # ż = J z + b(t): the columns of J are differences of two evaluations.
        base = evaluate(0.0, np.zeros_like(z0), 0.0)[0]
        jac = np.column_stack([evaluate(0.0, e, 0.0)[0] - base for e in np.eye(z0.size)])
        rows = n_steps + 1
        times, a_g, a_roof, p_rec = (np.empty(rows) for _ in range(4))
        disp = np.empty((rows, nb))
        plant_rec = np.empty((rows, len(out_vr)))
        z = z0
        for k in range(rows):
            t = k * step
            p = float(wind(t)) if wind is not None else 0.0
            _, a_roof[k], _ = evaluate(t, z, p)  # leaves the plant's inputs those of t_k
            times[k], p_rec[k] = t, p
            a_g[k] = ground.at(t) if ground is not None else 0.0
            disp[k] = z[:nb]
            plant_rec[k] = fmu.getReal(out_vr)
            if k < n_steps:
                sol = scipy.integrate.solve_ivp(lambda tt, zz: evaluate(tt, zz, p)[0],
                                                (t, (k + 1) * step), z, method=method,
                                                rtol=rtol, atol=atol, jac=jac)
                if not sol.success:
                    raise RuntimeError(f"solve_ivp failed on [{t}, {(k + 1) * step}] s: "
                                       f"{sol.message}")
                z = sol.y[:, -1]
        return BuildingRecord(time=times, ground_acceleration=a_g, roof_acceleration=a_roof,
                              floor_displacement=disp, p_wind=p_rec,
                              plant={n: plant_rec[:, i] for i, n in enumerate(plant.outputs)})
    finally:
        plant.close()


# --------------------------------------------------------------------------- spectra


def response_spectrum(accel, dt: float, freqs_hz, zeta: float = 0.05) -> np.ndarray:
    """Pseudo-acceleration response spectrum S_a(f) = ω² max_t |x(t)| [m/s²].

    For each frequency, the SDOF oscillator ẍ + 2ζωẋ + ω²x = −a(t) is driven by the
    record a(k dt), linear between samples and rising linearly from rest (a = 0 at
    t = −dt, the oscillator at rest), and integrated exactly: over a step [x; ẋ]
    advances by the first-order-hold maps Φ, Γ₀, Γ₁ from one matrix exponential of
    [[A, b, 0], [0, 0, 1], [0, 0, 0]] dt, x_{k+1} = Φ x_k + (Γ₀ − Γ₁) a_k + Γ₁ a_{k+1}.
    That recursion is a second-order digital filter of a, run with
    ``scipy.signal.lfilter``. Used on a floor's absolute acceleration this is the
    floor response spectrum.
    """
    import scipy.signal
    a = np.asarray(accel, dtype=float)
    f = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    peak = np.empty(f.size)
    for i, fi in enumerate(f):
        w = 2 * np.pi * fi
        m = np.zeros((4, 4))
        m[:2, :2] = [[0.0, 1.0], [-w * w, -2 * zeta * w]]
        m[1, 2] = -1.0
        m[2, 3] = 1.0
        e = scipy.linalg.expm(m * dt)
        # [x; ẋ; a; ȧ] with ȧ = (a_{k+1} − a_k)/dt constant over the step.
        phi, g0, g1 = e[:2, :2], e[:2, 2], e[:2, 3] / dt
        # s_k = x_k − Γ₁ a_k obeys s_{k+1} = Φ s_k + (Φ Γ₁ + Γ₀ − Γ₁) a_k, x = s + Γ₁ a.
        num, den = scipy.signal.ss2tf(phi, (phi @ g1 + g0 - g1)[:, None], [[1.0, 0.0]],
                                      [[g1[0]]])
        peak[i] = np.max(np.abs(scipy.signal.lfilter(num[0], den, a)))
    return (2 * np.pi * f) ** 2 * peak
