"""Misuse of SmartBeamPlant.fmu through fmpy: each error gives fmpy's exception and a
log line through the logger callback, and the process survives."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_build import LoggedSlave, free_all, plant_matrices


@pytest.fixture
def slave(plant_fmu, plant_unzipped):
    s = LoggedSlave(plant_fmu, plant_unzipped)
    yield s
    s.free()


def test_do_step_before_initialization(slave):
    with pytest.raises(FMICallException):
        slave.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    assert any("illegal call sequence: fmi2DoStep in state Instantiated" in m for m in slave.errors())


def test_wrong_value_reference(slave):
    slave.init()
    with pytest.raises(FMICallException):
        slave.fmu.getReal([123456])
    assert any("unknown Real value reference 123456" in m for m in slave.errors())


def test_nan_and_inf_inputs(plant_fmu, plant_unzipped):
    for bad in (math.nan, math.inf, -math.inf):
        s = LoggedSlave(plant_fmu, plant_unzipped)
        try:
            s.init()
            with pytest.raises(FMICallException):
                s.set("p_wind", bad)
            assert any("not finite" in m for m in s.errors())
        finally:
            s.free()


def test_wrong_guid(plant_fmu, plant_unzipped):
    with pytest.raises(Exception, match="Failed to instantiate"):
        LoggedSlave(plant_fmu, plant_unzipped, guid="{00000000-0000-8000-8000-000000000000}")
    # the process is alive and a correct instance still works
    s = LoggedSlave(plant_fmu, plant_unzipped)
    s.init()
    s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    s.free()


def test_wrong_guid_is_logged(plant_fmu, plant_unzipped):
    import fmu_build
    log = []
    orig = fmu_build.LoggedSlave.__init__

    # instantiate fails inside __init__; capture the log list it filled before raising
    class Probe(fmu_build.LoggedSlave):
        def __init__(self, *a, **k):
            try:
                orig(self, *a, **k)
            finally:
                log.extend(self.log)

    with pytest.raises(Exception):
        Probe(plant_fmu, plant_unzipped, guid="{wrong}")
    assert any("GUID mismatch" in m for _s, _c, m in log)


@pytest.mark.parametrize("h", [-1e-3, 0.0])
def test_non_positive_step(slave, h):
    slave.init()
    with pytest.raises(FMICallException):
        slave.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
    assert any("must be > 0" in m for m in slave.errors())


def test_non_contiguous_step(slave):
    slave.init()
    slave.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    with pytest.raises(FMICallException):
        slave.fmu.doStep(currentCommunicationPoint=0.5, communicationStepSize=1e-3)
    assert any("contiguous" in m for m in slave.errors())


def test_parameter_after_initialization(slave):
    slave.init()
    with pytest.raises(FMICallException):
        slave.set("E", 1e9)
    assert any("after initialization" in m for m in slave.errors())


def test_percent_in_messages_is_escaped(slave):
    slave.init()
    cat = "log%s%n"
    from ctypes import c_char_p
    arr = (c_char_p * 1)(cat.encode())
    with pytest.raises(FMICallException):
        slave.fmu.fmi2SetDebugLogging(slave.fmu.component, 1, 1, arr)
    assert any("log%%s%%n" in m for m in slave.errors())


def test_two_instances_alternating_equal_each_alone(plant_fmu, plant_unzipped, plant_model):
    outputs = plant_matrices(plant_model)[5]
    params = [{"E": 150e9, "alpha": 5e-4}, {"E": 100e9, "alpha": 2e-2}]

    def drive(slaves, n=40):
        ys = [[] for _ in slaves]
        for k in range(n):
            for i, s in enumerate(slaves):
                s.set("u[1]", 100.0 * np.sin(0.1 * k + i))
                s.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
                ys[i].append(s.get(outputs))
        return [np.array(y) for y in ys]

    pair = [LoggedSlave(plant_fmu, plant_unzipped, name=f"p{i}") for i in range(2)]
    for s, p in zip(pair, params):
        s.init(p)
    together = drive(pair)
    free_all(pair)
    alone = []
    for i, p in enumerate(params):
        s = LoggedSlave(plant_fmu, plant_unzipped, name=f"p{i}")
        s.init(p)
        # same input sequence as instance i saw when alternating
        ys = []
        for k in range(40):
            s.set("u[1]", 100.0 * np.sin(0.1 * k + i))
            s.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
            ys.append(s.get(outputs))
        s.free()
        alone.append(np.array(ys))
    for a, b in zip(together, alone):
        assert np.array_equal(a, b)
    assert not np.array_equal(together[0], together[1])  # the parameters did differ
