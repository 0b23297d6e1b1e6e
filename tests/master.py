"""Reusable fmpy master loop coupling the SmartBeamPlant and SmartBeamController FMUs.

The loop is a fixed-step, sampled-data (Jacobi-free, Gauss-Seidel at the
communication points) co-simulation. With communication step h and
t_k = t0 + k h, the order of operations at every t_k is:

1. set the plant's ``p_wind`` = p(t_k) (zero-order hold of the wind series at
   the communication points);
2. read the plant deflections ``w[i]`` = y_k (they have no direct feedthrough,
   so they do not depend on the inputs being set at t_k);
3. set the controller inputs ``y[i]`` = y_k;
4. read the controller outputs u_k (after 3: the controller may have direct
   feedthrough, u_k = sat(C x_k + D y_k)) and its Integer outputs
   (``saturation_count``);
5. set the plant inputs ``u[i]`` = u_k;
6. read every plant output (now consistent with the inputs of t_k, also the
   support reactions, which do have feedthrough) and record everything at t_k;
7. ``doStep(t_k, h)`` on the plant, then on the controller (both hold their
   inputs over [t_k, t_k + h)).

t_k is computed as t0 + k·h (never accumulated), so every master passes the
FMUs the same communication points. After the last step 1–6 run once more so
the record ends at t_N. ``order="step_first"`` deliberately reads the outputs,
steps, and only then sets the inputs (so over [t_k, t_k+h) each FMU sees the
other's outputs of t_{k-1}): the one-step-delay mistake the tests must detect.
The native master (``smartbeam cosim``, ``smartbeam/src/cosim``) runs the same
sequence of calls, so the two give identical numbers.

Without a controller (``controller_fmu=None``) the plant's ``u[i]`` stay 0.

The loop drives FMI 2.0 and FMI 3.0 archives alike: an FMI 3.0 FMU3Slave is seen
through its FMI 2.0 element names (``w[1]`` is element 1 of the array ``w``;
``Fmi3Elements``), so both versions run the very same sequence of calls.

Public API
----------
``Slave``                    an instantiated, initialized FMU2Slave or FMU3Slave with a
                             name → vr map
``run_loop(...) -> Record``  the loop above, returning numpy arrays
``wind_pressure(speed)``     p = ½ ρ_air C_u V|V|, ρ_air = 1.225 kg/m³, C_u = 1.5
``zoh_series(times, values)`` callable t ↦ value of the last sample at or before t
"""

from __future__ import annotations

import shutil
from types import SimpleNamespace
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

RHO_AIR = 1.225
"""Air density [kg/m³] (DESIGN.md §3)."""
C_U = 1.5
"""Pressure coefficient of the beam face (DESIGN.md §3)."""


def wind_pressure(speed):
    """Wind pressure p = ½ ρ_air C_u V|V| [Pa] for wind speed(s) V [m/s] (paper Eq. 48;
    evaluated as ((½ ρ_air C_u) V) |V|, the order smartbeam::wind uses, so both give
    the same bits)."""
    v = np.asarray(speed, dtype=float)
    return (0.5 * RHO_AIR * C_U) * v * np.abs(v)


def zoh_series(times: Sequence[float], values: Sequence[float]) -> Callable[[float], float]:
    """Zero-order hold of a sampled series: t ↦ values[i] for the last times[i] <= t.

    Before the first sample the first value is used. ``times`` must be increasing.
    A tiny relative slack (1e-12) makes t_k = k·h land on a sample at k·h despite
    round-off in accumulating the communication points.
    """
    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    if t.ndim != 1 or t.shape != v.shape or t.size == 0:
        raise ValueError(f"zoh_series: times {t.shape} and values {v.shape} must be equal 1-D")
    if np.any(np.diff(t) <= 0):
        raise ValueError("zoh_series: times must be strictly increasing")

    def at(time: float) -> float:
        slack = 1e-12 * max(1.0, abs(time))
        i = int(np.searchsorted(t, time + slack, side="right")) - 1
        return float(v[max(i, 0)])

    return at


class Fmi3Elements:
    """An FMU3Slave with the FMI 2.0 calls ``run_loop`` makes (setReal, getReal,
    getInteger, doStep, terminate, freeInstance) on FMI 2.0 element names: element k of
    an FMI 3.0 array ``w`` is the scalar ``w[k]``, numbered by its position in
    ``elements``. A set must give every element of each array it touches (FMI 3.0 sets
    an array whole)."""

    #: The FMI 2.0 type name of each FMI 3.0 type the FMUs use.
    TYPES = {"Float64": "Real", "Int32": "Integer"}

    def __init__(self, md, fmu3: FMU3Slave):
        self.fmu3 = fmu3
        #: (FMI 2.0 name, FMI 3.0 value reference, element position, FMI 2.0 type)
        self.elements = []
        self.sizes = {}
        for v in md.modelVariables:
            if v.causality == "independent":
                continue
            shape = v.shape or ()
            size = int(np.prod(shape)) if shape else 1
            self.sizes[v.valueReference] = size
            for k in range(size):
                name = f"{v.name}[{k + 1}]" if shape else v.name
                self.elements.append((name, v.valueReference, k, self.TYPES.get(v.type, v.type)))

    def _layout(self, ids):
        vrs = list(dict.fromkeys(self.elements[i][1] for i in ids))
        offset, at = {}, 0
        for vr in vrs:
            offset[vr] = at
            at += self.sizes[vr]
        return vrs, [offset[self.elements[i][1]] + self.elements[i][2] for i in ids], at

    def setReal(self, ids, values):
        vrs, pos, n = self._layout(ids)
        if sorted(pos) != list(range(n)):
            raise ValueError("Fmi3Elements.setReal: every element of each array at once")
        flat = [0.0] * n
        for p, v in zip(pos, values):
            flat[p] = float(v)
        self.fmu3.setFloat64(vrs, flat)

    def getReal(self, ids):
        vrs, pos, n = self._layout(ids)
        flat = self.fmu3.getFloat64(vrs, n)
        return [flat[p] for p in pos]

    def getInteger(self, ids):
        vrs, pos, n = self._layout(ids)
        flat = self.fmu3.getInt32(vrs, n)
        return [flat[p] for p in pos]

    def doStep(self, currentCommunicationPoint, communicationStepSize):
        self.fmu3.doStep(currentCommunicationPoint=currentCommunicationPoint,
                         communicationStepSize=communicationStepSize)

    def terminate(self):
        self.fmu3.terminate()

    def freeInstance(self):
        self.fmu3.freeInstance()


class Slave:
    """An FMU2Slave (or, for an FMI 3.0 archive, an FMU3Slave seen through
    ``Fmi3Elements``) extracted, instantiated, and initialized, with name lookup.

    Parameters
    ----------
    path : str
        The ``.fmu`` file.
    instance_name : str
        The instance name passed to fmi2Instantiate.
    start_values : mapping of name → float, optional
        Real parameters / start values set between instantiate and
        initialization (e.g. ``{"u_max": 50.0}``).
    start_time : float
        The experiment start time.
    logger : callable, optional
        fmpy logger callback ``(component, instanceName, status, category, message)``
        (FMI 2.0 archives only); by default messages are dropped.
    """

    def __init__(self, path, instance_name, start_values: Mapping[str, float] | None = None,
                 start_time: float = 0.0, logger=None):
        self.path = str(path)
        self.md = read_model_description(self.path)
        self.unzip_dir = extract(self.path)
        if self.md.fmiVersion == "3.0":
            self._init_fmi3(instance_name, start_values, start_time, logger)
            return
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzip_dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        callbacks = None
        if logger is not None:
            from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, \
                fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
            from fmpy import calloc, free
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = fmi2CallbackLoggerTYPE(logger)
            callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self._callbacks = callbacks  # keep alive
        self.fmu.instantiate(callbacks=callbacks)
        self.fmu.setupExperiment(startTime=start_time)
        for name, value in (start_values or {}).items():
            self.set_real([name], [value])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def _init_fmi3(self, instance_name, start_values, start_time, logger):
        if logger is not None:
            raise ValueError("Slave: the logger callback is FMI 2.0's; not for an FMI 3.0 FMU")
        fmu3 = FMU3Slave(guid=self.md.guid, unzipDirectory=self.unzip_dir,
                         modelIdentifier=self.md.coSimulation.modelIdentifier,
                         instanceName=instance_name)
        fmu3.instantiate()
        self.fmu = Fmi3Elements(self.md, fmu3)
        self.vr = {name: i for i, (name, *_rest) in enumerate(self.fmu.elements)}
        self.variables = {name: SimpleNamespace(type=ty)
                          for name, _vr, _k, ty in self.fmu.elements}
        causality = {v.valueReference: v.causality for v in self.md.modelVariables}
        self.outputs = [name for name, vr, _k, _ty in self.fmu.elements
                        if causality[vr] == "output"]
        for name, value in (start_values or {}).items():
            self.set_real([name], [value])
        fmu3.enterInitializationMode(startTime=start_time)
        fmu3.exitInitializationMode()

    def vrs(self, names: Iterable[str]) -> list[int]:
        """Value references of ``names`` (KeyError naming the missing variable)."""
        out = []
        for n in names:
            if n not in self.vr:
                raise KeyError(f"{self.path}: no variable named {n!r}")
            out.append(self.vr[n])
        return out

    def set_real(self, names, values):
        """fmi2SetReal by names."""
        self.fmu.setReal(self.vrs(names), [float(v) for v in values])

    def get_real(self, names):
        """fmi2GetReal by names."""
        return self.fmu.getReal(self.vrs(names))

    def close(self):
        """fmi2Terminate, fmi2FreeInstance, and remove the extracted files."""
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.unzip_dir, ignore_errors=True)


def indexed(prefix: str, names: Iterable[str]) -> list[str]:
    """The names ``prefix[1]``, ``prefix[2]``, … present in ``names``, in index order."""
    found = []
    for n in names:
        if n.startswith(prefix + "[") and n.endswith("]"):
            found.append((int(n[len(prefix) + 1:-1]), n))
    return [n for _, n in sorted(found)]


@dataclass
class Record:
    """Everything a master loop recorded at t_0 … t_N (arrays of length N + 1)."""

    time: np.ndarray
    p_wind: np.ndarray
    plant: dict[str, np.ndarray] = field(default_factory=dict)
    """Every plant output by name (``w[1]``, ``psi[1]``, ``v_sensor[1]``, …)."""
    controller: dict[str, np.ndarray] = field(default_factory=dict)
    """Every controller output by name (``u[1]``, …, ``saturation_count``)."""

    def matrix(self, names: Sequence[str], source: str = "plant") -> np.ndarray:
        """The named signals as columns of an (N+1) × len(names) array."""
        d = self.plant if source == "plant" else self.controller
        return np.column_stack([d[n] for n in names])


def run_loop(plant_fmu, controller_fmu=None, *, step: float, n_steps: int,
             wind: Callable[[float], float] | None = None,
             plant_start: Mapping[str, float] | None = None,
             controller_start: Mapping[str, float] | None = None,
             order: str = "exchange_first", start_time: float = 0.0) -> Record:
    """Runs the plant (and controller) for ``n_steps`` steps of size ``step``.

    Parameters
    ----------
    plant_fmu, controller_fmu : str
        Paths of the ``.fmu`` files (``controller_fmu=None``: open loop, u = 0).
    step : float
        Fixed communication step h [s].
    n_steps : int
        Number of steps N; the record has N + 1 points.
    wind : callable t ↦ p_wind [Pa], optional
        Sampled (zero-order hold) at each t_k; default 0.
    plant_start, controller_start : mapping, optional
        Start values set before initialization.
    order : ``"exchange_first"`` (correct, see module doc) or ``"step_first"``
        (the one-step-delay mistake).

    Returns
    -------
    Record
    """
    if order not in ("exchange_first", "step_first"):
        raise ValueError(f"run_loop: unknown order {order!r}")
    if not (step > 0) or n_steps < 0:
        raise ValueError(f"run_loop: need step > 0 and n_steps >= 0, got {step}, {n_steps}")
    plant = Slave(plant_fmu, "plant", plant_start, start_time)
    ctrl = Slave(controller_fmu, "controller", controller_start, start_time) \
        if controller_fmu is not None else None
    try:
        w_names = indexed("w", plant.outputs)
        pu_names = indexed("u", plant.vr)
        plant_out_vr = plant.vrs(plant.outputs)
        p_vr = plant.vrs(["p_wind"])
        pu_vr = plant.vrs(pu_names)
        if ctrl is not None:
            cy_names = indexed("y", ctrl.vr)
            cu_names = indexed("u", ctrl.outputs)
            if len(cy_names) != len(w_names) or len(cu_names) != len(pu_names):
                raise ValueError(
                    f"controller has {len(cy_names)} inputs / {len(cu_names)} outputs, "
                    f"plant has {len(w_names)} deflections / {len(pu_names)} actuators")
            cy_vr = ctrl.vrs(cy_names)
            c_real = [n for n in ctrl.outputs if ctrl.variables[n].type == "Real"]
            c_int = [n for n in ctrl.outputs if ctrl.variables[n].type == "Integer"]
            c_real_vr, c_int_vr = ctrl.vrs(c_real), ctrl.vrs(c_int)
            w_idx = [plant.outputs.index(n) for n in w_names]
            cu_idx = [c_real.index(n) for n in cu_names]
        n_pts = n_steps + 1
        times = np.empty(n_pts)
        p_rec = np.empty(n_pts)
        plant_rec = np.empty((n_pts, len(plant_out_vr)))
        if ctrl is not None:
            c_rec = np.empty((n_pts, len(c_real_vr) + len(c_int_vr)))

        w_vr = plant.vrs(w_names)

        def exchange(k, t):
            p = wind(t) if wind is not None else 0.0
            plant.fmu.setReal(p_vr, [p])
            if ctrl is not None:
                ctrl.fmu.setReal(cy_vr, plant.fmu.getReal(w_vr))
                cr = ctrl.fmu.getReal(c_real_vr)
                ci = ctrl.fmu.getInteger(c_int_vr) if c_int_vr else []
                plant.fmu.setReal(pu_vr, [cr[i] for i in cu_idx])
                c_rec[k, :len(cr)] = cr
                c_rec[k, len(cr):] = ci
            times[k] = t
            p_rec[k] = p
            plant_rec[k] = plant.fmu.getReal(plant_out_vr)

        def do_step(t):
            plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            if ctrl is not None:
                ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)

        def lagged(k, t):
            # The mistake: read the outputs at t_k, step with the inputs that are
            # still set from t_{k-1}, and only then pass y_k, u_k, p_k on. Over
            # [t_k, t_k + h) each FMU sees the other's outputs of t_{k-1}.
            y = plant.fmu.getReal(plant_out_vr)
            p = wind(t) if wind is not None else 0.0
            if ctrl is not None:
                cr = ctrl.fmu.getReal(c_real_vr)
                ci = ctrl.fmu.getInteger(c_int_vr) if c_int_vr else []
                c_rec[k, :len(cr)] = cr
                c_rec[k, len(cr):] = ci
            times[k] = t
            p_rec[k] = p
            plant_rec[k] = y
            if k < n_steps:
                do_step(t)
            plant.fmu.setReal(p_vr, [p])
            if ctrl is not None:
                ctrl.fmu.setReal(cy_vr, [y[i] for i in w_idx])
                plant.fmu.setReal(pu_vr, [cr[i] for i in cu_idx])

        for k in range(n_steps + 1):
            # t_k computed from k, not accumulated, so it is the same in every master.
            t = start_time + k * step
            if order == "exchange_first":
                exchange(k, t)
                if k < n_steps:
                    do_step(t)
            else:
                lagged(k, t)
        rec = Record(time=times, p_wind=p_rec,
                     plant={n: plant_rec[:, i] for i, n in enumerate(plant.outputs)})
        if ctrl is not None:
            for i, n in enumerate(c_real + c_int):
                rec.controller[n] = c_rec[:, i]
        return rec
    finally:
        plant.close()
        if ctrl is not None:
            ctrl.close()
