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
>>> r.signals["w[4]"].max()                                           # doctest: +SKIP

See Also
--------
smartbeam.sweep : Monte-Carlo sweeps on Dask (``python -m smartbeam.sweep``).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

import numpy as np

from . import _native

__all__ = ["CosimResult", "Master", "WindSpec", "cosim", "default_config", "model",
           "synthesize", "__version__"]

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
        Scalar results (peaks, RMS, saturation), when computed by :class:`Master`.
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


def cosim(plant: str, controller: Optional[str] = None, *, wind: Optional[str] = None,
          step: Optional[float] = None, duration: Optional[float] = None,
          config: Optional[str] = None, plant_set: Optional[Mapping[str, float]] = None,
          controller_set: Optional[Mapping[str, float]] = None) -> CosimResult:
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

    Returns
    -------
    CosimResult

    Raises
    ------
    SmartbeamError
        Bad arguments, unreadable FMUs or records, FMU errors.
    """
    try:
        columns, data, secs = _native.cosim(str(plant), None if controller is None else str(controller),
                                            None if wind is None else str(wind), step, duration,
                                            None if config is None else str(config),
                                            _pairs(plant_set), _pairs(controller_set))
    except RuntimeError as e:
        raise SmartbeamError(str(e)) from None
    return CosimResult(list(columns), data, secs)


@dataclass(frozen=True)
class WindSpec:
    """A synthetic Kaimal wind record (the ``[wind]`` section of the config), as seeded
    input of :meth:`Master.run`. Defaults are the config's."""

    seed: int = 1
    mean_speed: float = 6.0
    turbulence_intensity: float = 0.15
    length_scale: Optional[float] = None
    sample_time: Optional[float] = None
    air_density: Optional[float] = None
    pressure_coefficient: Optional[float] = None

    def as_dict(self) -> dict:
        """The non-default fields, as :meth:`Master.run` takes them."""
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

    def run(self, *, duration: float, step: float = 1e-3, wind: Optional[WindSpec] = None,
            ramp: float = 1.0, plant_set: Optional[Mapping[str, float]] = None,
            controller_set: Optional[Mapping[str, float]] = None,
            signals: bool = False) -> CosimResult:
        """One co-simulation in synthetic Kaimal wind.

        Parameters
        ----------
        duration, step : float
            Duration and communication step [s].
        wind : WindSpec, optional
            The seeded wind record; omit for no wind.
        ramp : float
            Raised-cosine fade-in of the wind pressure [s] (as ``smartbeam demo``).
        plant_set, controller_set : dict, optional
            Parameters set before initialization (e.g. ``{"E": 1.4e11, "d31": 2e-10}``).
        signals : bool
            Also return every signal (else only :attr:`CosimResult.summary`).

        Returns
        -------
        CosimResult
            ``summary`` has ``tip_peak`` and ``tip_rms`` [m] (last node), ``peak_voltage``
            [V], ``saturation_time`` [s], ``saturation_count``, ``base_shear_peak`` [N],
            ``steps`` and ``loop_seconds``.
        """
        try:
            summary, columns, data = self._m.run(
                float(duration), float(step), None if wind is None else wind.as_dict(),
                float(ramp), _pairs(plant_set), _pairs(controller_set), bool(signals))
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


def model(config: Optional[str] = None) -> dict:
    """The beam model of a config file (``smartbeam model``'s ``model.json`` as a dict:
    M, K, D, A, B, … as nested lists, ``frequencies_hz``, ``plant``)."""
    try:
        return json.loads(_native.model_json(None if config is None else str(config)))
    except RuntimeError as e:
        raise SmartbeamError(str(e)) from None


def synthesize(config: Optional[str] = None) -> dict:
    """H-infinity synthesis with verification (``smartbeam synth``): the controller file
    (``controller.json`` as a dict, with ``provenance.gamma``)."""
    try:
        return json.loads(_native.synthesize(None if config is None else str(config)))
    except RuntimeError as e:
        raise SmartbeamError(str(e)) from None
