"""Session fixtures for the fmpy tests: the plant FMU is exported once per session with
the release `smartbeam` binary (`cargo build --release -p smartbeam-cli` first)."""
from __future__ import annotations

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import fmu_build  # noqa: E402


@pytest.fixture(scope="session")
def plant_dir(tmp_path_factory) -> pathlib.Path:
    """A directory holding SmartBeamPlant.fmu (default config) and model.json."""
    d = tmp_path_factory.mktemp("plant default")  # a space in the path on purpose
    fmu_build.export_plant(d)
    return d


@pytest.fixture(scope="session")
def plant_fmu(plant_dir) -> pathlib.Path:
    """Path of the default SmartBeamPlant.fmu."""
    return plant_dir / "SmartBeamPlant.fmu"


@pytest.fixture(scope="session")
def plant_model(plant_dir) -> dict:
    """model.json of the default configuration."""
    return fmu_build.model_json(plant_dir)


@pytest.fixture(scope="session")
def plant_unzipped(plant_fmu, tmp_path_factory) -> pathlib.Path:
    """The default plant FMU extracted (for FMU2Slave-driven tests)."""
    return fmu_build.unzip(plant_fmu, tmp_path_factory.mktemp("plant unzipped") / "fmu")


@pytest.fixture(scope="session")
def bare_config(tmp_path_factory) -> pathlib.Path:
    """A config for a bare (unpatched) beam: its frequencies scale exactly as √E."""
    d = tmp_path_factory.mktemp("bare")
    return fmu_build.write_config(d / "bare.toml", "patches = []\n")


@pytest.fixture(scope="session")
def bare_fmu(bare_config, tmp_path_factory) -> pathlib.Path:
    """SmartBeamPlant.fmu for the bare beam."""
    d = tmp_path_factory.mktemp("bare fmu")
    return fmu_build.export_plant(d, bare_config)
