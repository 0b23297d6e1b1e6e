"""smartbeam from Python: the native co-simulation master, the beam model and the
H-infinity synthesis of the `smartbeam` tool, for numpy users and Dask workers.

The heavy lifting is the Rust extension module :mod:`smartbeam._native`; this module
gives it numpy-friendly signatures. Results are bit-for-bit those of the command-line
tool (the same library code runs).

Examples
--------
>>> import smartbeam
>>> r = smartbeam.cosim("out/SmartBeamPlant.fmu", "out/SmartBeamController.fmu",
...                     wind="out/wind.csv", duration=10.0)          # doctest: +SKIP
>>> r.summary["tip_peak"]                                             # doctest: +SKIP
>>> P = smartbeam.model().to_control()     # python-control StateSpace  # doctest: +SKIP

See Also
--------
smartbeam.sweep : Monte-Carlo sweeps on Dask (``python -m smartbeam.sweep``).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence, Union

import numpy as np

from . import _native

__all__ = ["DEFAULT_RAMP", "Controller", "CosimResult", "Master", "Model", "SmartbeamError",
           "WindSpec", "cosim", "default_config", "model", "synthesize", "__version__"]

__version__: str = _native.version()


class SmartbeamError(RuntimeError):
    """An error reported by the smartbeam library (its message names the file, key or
    value concerned)."""


@dataclass
class CosimResult:
    """The signals of one co-simulation, one row per communication point.

    Attributes
    ----------
    columns : list of str
        Signal names: ``time``, ``p_wind``, every plant output, every controller
        output, in the order of ``smartbeam cosim``'s CSV.
    data : numpy.ndarray
        ``(rows, len(columns))`` float64 array.
    loop_seconds : float
        Wall-clock seconds of the stepping loop.
    summary : dict
        The run's scalar results (the summary ``smartbeam demo`` reports):
        ``tip_peak`` and ``tip_rms`` [m] (deflection of the last node), ``peak_voltage``
        [V] (over all actuators; 0 without a controller), ``saturation_time`` [s] (time
        with at least one actuator at ``u_max``), ``saturation_count`` (the controller's
        count at the end), ``base_shear_peak``, ``base_shear_rms`` [N] and
        ``base_moment_peak``, ``base_moment_rms`` [N m] (the support reactions at the
        clamped end), ``steps`` and ``loop_seconds``.
    """

    columns: list
    data: np.ndarray
    loop_seconds: float
    summary: dict = field(default_factory=dict)

    @property
    def signals(self) -> dict:
        """The columns as a dict of 1-D arrays (views into :attr:`data`)."""
        return {c: self.data[:, j] for j, c in enumerate(self.columns)}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]


def _pairs(values: Optional[Mapping[str, float]]) -> list:
    return [(str(k), float(v)) for k, v in (values or {}).items()]


#: A ground-motion input: the path of a record (PEER ``.AT2`` or CSV ``time,
#: acceleration``), or the absolute base acceleration [m/s²] at the communication
#: points t_k = k·step, k = 0 … N, as a 1-D array.
GroundMotion = Union[str, os.PathLike, Sequence[float], np.ndarray]


def _ground(ground_motion) -> tuple:
    """(file, samples) for the extension, one of them None."""
    if ground_motion is None:
        return None, None
    if isinstance(ground_motion, (str, os.PathLike)):
        return os.fspath(ground_motion), None
    a = np.asarray(ground_motion, dtype=float)
    if a.ndim != 1:
        raise SmartbeamError(f"ground_motion: a 1-D array of accelerations is needed, not shape {a.shape}")
    return None, a.tolist()


def cosim(plant: str, controller: Optional[str] = None, *, wind: Optional[str] = None,
          step: Optional[float] = None, duration: Optional[float] = None,
          config: Optional[str] = None, plant_set: Optional[Mapping[str, float]] = None,
          controller_set: Optional[Mapping[str, float]] = None, ramp: float = 0.0,
          ground_motion: Optional[GroundMotion] = None) -> CosimResult:
    """Co-simulate the plant FMU and the controller FMU with the native master, exactly
    as ``smartbeam cosim`` does (same arguments, same numbers).

    Parameters
    ----------
    plant : str
        Path of ``SmartBeamPlant.fmu``.
    controller : str, optional
        Path of ``SmartBeamController.fmu``; omit for the uncontrolled beam.
    wind : str, optional
        A wind-speed record (time, speed), interpolated at the communication points;
        omit for no wind.
    step, duration : float, optional
        Communication step and duration [s]; default from the config's ``[simulation]``.
    config : str, optional
        A smartbeam TOML config (``[simulation]`` and ``[wind]`` are used).
    plant_set, controller_set : dict, optional
        Real start values / parameters set before initialization, e.g. ``{"E": 1.4e11}``.
    ramp : float
        Raised-cosine fade-in of the wind pressure [s]; 0 (the default) applies the
        record as it is, as ``smartbeam cosim`` does. ``smartbeam demo`` fades in over
        :data:`DEFAULT_RAMP`.
    ground_motion : str, path or 1-D array, optional
        The base acceleration driving the plant's ``a_base`` [m/s²]: a record file
        (``.AT2`` or CSV, as ``smartbeam ground-motion`` reads and writes them) or the
        samples at the communication points; held between samples like the wind. It must
        cover the duration. The record gets an ``a_base`` column after ``p_wind``.

    Returns
    -------
    CosimResult
        With :attr:`CosimResult.summary` (the voltage limit is ``controller_set``'s
        ``u_max``, else the controller FMU's).

    Raises
    ------
    SmartbeamError
        Bad arguments, unreadable FMUs or records, FMU errors.
    """
    g_file, g_samples = _ground(ground_motion)
    try:
        columns, data, secs, summary = _native.cosim(
            str(plant), None if controller is None else str(controller),
            None if wind is None else str(wind), step, duration,
            None if config is None else str(config), _pairs(plant_set),
            _pairs(controller_set), float(ramp), g_file, g_samples)
    except RuntimeError as e:
        raise SmartbeamError(str(e)) from None
    return CosimResult(list(columns), data, secs, dict(summary))


#: The default fade-in of the wind pressure [s] of ``smartbeam demo`` and
#: :meth:`Master.run`.
DEFAULT_RAMP: float = _native.default_ramp()

#: The config's ``[wind]`` defaults (``smartbeam config``), read from the library.
_WIND = _native.wind_defaults()


@dataclass(frozen=True)
class WindSpec:
    """A synthetic Kaimal wind record (the ``[wind]`` section of the config), as seeded
    input of :meth:`Master.run`.

    The defaults are the config's (``smartbeam config``), read from the library, except
    ``sample_time``: None samples the record at the run's communication step.

    Attributes
    ----------
    seed : int
        Seed of the random phases (same seed, same record).
    mean_speed : float
        Mean wind speed U [m/s].
    turbulence_intensity : float
        sigma_u / U [-].
    length_scale : float
        Kaimal integral length scale L_u [m].
    sample_time : float, optional
        Sample time of the record [s]; None: the run's step.
    air_density : float
        rho_air [kg/m^3].
    pressure_coefficient : float
        C_u [-] in p = 1/2 rho_air C_u V|V|.
    """

    seed: int = _WIND["seed"]
    mean_speed: float = _WIND["mean_speed"]
    turbulence_intensity: float = _WIND["turbulence_intensity"]
    length_scale: float = _WIND["length_scale"]
    sample_time: Optional[float] = None
    air_density: float = _WIND["air_density"]
    pressure_coefficient: float = _WIND["pressure_coefficient"]

    def as_dict(self) -> dict:
        """The fields that are set, as :meth:`Master.run` takes them."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


class Master:
    """A plant FMU (and optionally a controller FMU) opened once, run many times: what a
    sweep worker keeps between runs. Each :meth:`run` instantiates both FMUs afresh, so
    runs are independent and deterministic.

    Parameters
    ----------
    plant : str
        Path of ``SmartBeamPlant.fmu``.
    controller : str, optional
        Path of ``SmartBeamController.fmu``; omit for the uncontrolled beam.
    """

    def __init__(self, plant: str, controller: Optional[str] = None):
        try:
            self._m = _native.Master(str(plant), None if controller is None else str(controller))
        except RuntimeError as e:
            raise SmartbeamError(str(e)) from None

    def run(self, *, duration: float, step: float = 1e-3,
            wind: Union[WindSpec, str, os.PathLike, None] = None,
            ramp: float = DEFAULT_RAMP, plant_set: Optional[Mapping[str, float]] = None,
            controller_set: Optional[Mapping[str, float]] = None,
            signals: bool = False,
            ground_motion: Optional[GroundMotion] = None) -> CosimResult:
        """One co-simulation in wind and/or ground motion.

        Parameters
        ----------
        duration, step : float
            Duration and communication step [s].
        wind : WindSpec or str, optional
            The seeded synthetic Kaimal record, or the path of a wind-speed record
            (time, speed; interpolated at the communication points, converted to
            pressure with the default air density and pressure coefficient); omit for
            no wind.
        ramp : float
            Raised-cosine fade-in of the wind pressure [s] (as ``smartbeam demo``).
        ground_motion : str, path or 1-D array, optional
            The base acceleration [m/s²] driving ``a_base``, as in :func:`cosim`.
        plant_set, controller_set : dict, optional
            Parameters set before initialization (e.g. ``{"E": 1.4e11, "d31": 2e-10}``).
        signals : bool
            Also return every signal (else only :attr:`CosimResult.summary`).

        Returns
        -------
        CosimResult
            ``summary`` has ``tip_peak`` and ``tip_rms`` [m] (last node), ``peak_voltage``
            [V], ``saturation_time`` [s], ``saturation_count``, ``base_shear_peak``,
            ``base_shear_rms`` [N], ``base_moment_peak``, ``base_moment_rms`` [N m],
            ``steps`` and ``loop_seconds``.
        """
        spec, wind_file = (wind.as_dict(), None) if isinstance(wind, WindSpec) else (
            None, None if wind is None else os.fspath(wind))
        g_file, g_samples = _ground(ground_motion)
        try:
            summary, columns, data = self._m.run(
                float(duration), float(step), spec, float(ramp), _pairs(plant_set),
                _pairs(controller_set), bool(signals), wind_file, g_file, g_samples)
        except RuntimeError as e:
            raise SmartbeamError(str(e)) from None
        if data is None:
            data = np.zeros((0, 0))
        return CosimResult(list(columns or []), data, summary["loop_seconds"], dict(summary))

    def nominal_parameters(self) -> dict:
        """The plant FMU's parameters and their start (nominal) values."""
        return dict(self._m.nominal_parameters())


def default_config() -> str:
    """The default configuration as commented TOML (``smartbeam config``)."""
    return _native.default_config()


def _matrix(rows) -> np.ndarray:
    """A JSON matrix (a list of rows) as a 2-D float64 array."""
    if len(rows) == 0:
        return np.zeros((0, 0))
    return np.array(rows, dtype=float).reshape(len(rows), -1)


def _state_space(A, B, C, D, inputs, outputs, name):
    try:
        import control
    except ImportError as e:
        raise ImportError("to_control() needs python-control: pip install control"
                          " (or the extra smartbeam[control])") from e
    return control.StateSpace(A, B, C, D, inputs=list(inputs), outputs=list(outputs),
                              name=name)


class Model(dict):
    """The beam model (``smartbeam model``'s ``model.json`` as a dict).

    Keys ``M``, ``K``, ``D`` (mass, stiffness, damping), ``A``, ``B``, ``G``, ``C``,
    ``J``, ``B_wind``, ``B_base`` (the paper's state space) and ``plant`` (``A``, ``B``,
    ``C``, ``D``, ``inputs``, ``outputs``: the plant FMU's system) hold 2-D float64
    arrays; ``frequencies_hz`` and ``node_x`` 1-D arrays; ``config`` the configuration.
    """

    def to_control(self):
        """The plant as a continuous-time python-control ``StateSpace``, with the
        plant FMU's input names (``u[i]`` [V], ``p_wind`` [Pa], ``d[i]``, ``a_base``
        [m/s²]) and output names (``w[i]`` [m], ``psi[i]``, ``v_sensor[i]``,
        ``base_shear`` [N], ``base_moment`` [N m]).

        Raises
        ------
        ImportError
            python-control is not installed.
        """
        p = self["plant"]
        return _state_space(p["A"], p["B"], p["C"], p["D"], p["inputs"], p["outputs"],
                            "plant")


class Controller(dict):
    """A controller file (``controller.json`` as a dict): ``A``, ``B``, ``C``, ``D`` as
    2-D float64 arrays (u = K y, positive feedback, continuous time), ``inputs``,
    ``outputs``, ``u_max`` [V] and ``provenance``."""

    def to_control(self):
        """The controller as a continuous-time python-control ``StateSpace`` from its
        measurements (``y[i]``, the plant's ``w`` at the sensor nodes [m]) to its
        actuator voltages (``u[i]`` [V]); close the loop with positive feedback
        (``control.feedback(P, K, sign=+1)``).

        Raises
        ------
        ImportError
            python-control is not installed.
        """
        return _state_space(self["A"], self["B"], self["C"], self["D"], self["inputs"],
                            self["outputs"], "controller")


def model(config: Optional[str] = None) -> Model:
    """The beam model of a config file (``smartbeam model``); None: the defaults.

    Returns
    -------
    Model
        ``model.json`` as a dict with numpy arrays; :meth:`Model.to_control` gives the
        python-control system.
    """
    try:
        d = json.loads(_native.model_json(None if config is None else str(config)))
    except RuntimeError as e:
        raise SmartbeamError(str(e)) from None
    for k in ("M", "K", "D", "A", "B", "G", "C", "J", "B_wind", "B_base"):
        d[k] = _matrix(d[k])
    for k in ("A", "B", "C", "D"):
        d["plant"][k] = _matrix(d["plant"][k])
    for k in ("frequencies_hz", "node_x"):
        d[k] = np.array(d[k], dtype=float)
    return Model(d)


def synthesize(config: Optional[str] = None) -> Controller:
    """H-infinity synthesis with verification (``smartbeam synth``); None: the defaults.

    Returns
    -------
    Controller
        ``controller.json`` as a dict with numpy arrays (``provenance.gamma`` the
        achieved H-infinity level); :meth:`Controller.to_control` gives the
        python-control system.
    """
    try:
        d = json.loads(_native.synthesize(None if config is None else str(config)))
    except RuntimeError as e:
        raise SmartbeamError(str(e)) from None
    for k in ("A", "B", "C", "D"):
        d[k] = _matrix(d[k])
    return Controller(d)
