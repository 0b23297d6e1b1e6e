"""The path a user takes: install smartbeam into a prefix, then export and run the demo
from an empty directory with no toolchain, no source tree and no build-time variables.

Independent truths: fmpy's own validator for both FMUs; the in-tree build's demo run for
the numbers (same inputs, same code: they must be equal to the last bit); the ELF symbol
and dependency tables (objdump/readelf) for the portability of the FMU binaries; the
workspace Cargo.toml for the metadata the FMUs carry.
"""
from __future__ import annotations

import json
import os
import pathlib
import re
import shutil
import subprocess
import tomllib
import zipfile

import pytest

from fmu_build import ROOT

BUILD_DIR = pathlib.Path(os.environ.get(
    "SMARTBEAM_BUILD_DIR", ROOT / "target" / "x86_64-unknown-linux-gnu" / "release"))
WIN64_DIR = pathlib.Path(os.environ.get(
    "SMARTBEAM_WIN64_DIR", ROOT / "target" / "cross" / "x86_64-pc-windows-gnu" / "release"))

#: The libraries an FMU binary may need at run time: the C runtime and nothing else
#: (FMI tools load FMUs on machines that have no Rust, no zig and no libclang).
ALLOWED_NEEDED = {"libc.so.6", "libm.so.6", "libgcc_s.so.1", "libpthread.so.0", "libdl.so.2",
                  "ld-linux-x86-64.so.2", "librt.so.1"}
#: The newest glibc symbol version the FMU binaries may reference.
MAX_GLIBC = (2, 17)


def _bare_env(tmp: pathlib.Path) -> dict[str, str]:
    """An environment in which no toolchain can be found, on any machine: PATH is one
    empty directory made here (the installed tool is started by its absolute path and
    starts no other program), and nothing from the build (SMARTBEAM_*, LIBCLANG_PATH,
    CARGO_*, RUSTC*) leaks."""
    keep = {"HOME", "LANG", "LC_ALL", "TMPDIR", "USER"}
    env = {k: v for k, v in os.environ.items() if k in keep}
    bare_bin = tmp / "bare-bin"
    bare_bin.mkdir(exist_ok=True)
    env["PATH"] = str(bare_bin)
    for tool in ("cargo", "rustc", "zig", "cargo-zigbuild", "gcc", "cc", "x86_64-w64-mingw32-gcc"):
        assert shutil.which(tool, path=env["PATH"]) is None, f"{tool} is on the bare PATH"
    return env


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> pathlib.Path:
    """A fresh install by scripts/install.sh into a prefix with a space in its path."""
    prefix = tmp_path_factory.mktemp("install") / "pre fix"
    r = subprocess.run(["bash", str(ROOT / "scripts" / "install.sh"), str(prefix)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return prefix


def _run(exe: pathlib.Path, args: list[str], cwd: pathlib.Path, env=None):
    r = subprocess.run([str(exe), *args], capture_output=True, text=True, cwd=cwd, env=env)
    assert r.returncode == 0, f"{exe} {' '.join(args)}:\n{r.stderr}"
    return r


@pytest.fixture(scope="module")
def installed_run(installed, tmp_path_factory):
    """From an empty directory with a bare environment: `smartbeam demo --out D2`, then
    `smartbeam export all --controller D2/controller.json --out D`."""
    work = tmp_path_factory.mktemp("empty cwd")
    env = _bare_env(tmp_path_factory.mktemp("bare"))
    exe = installed / "bin" / "smartbeam"
    _run(exe, ["demo", "--out", "D2", "--quiet"], work, env)
    _run(exe, ["export", "all", "--controller", "D2/controller.json", "--out", "D"], work, env)
    assert sorted(p.name for p in (work / "D").iterdir()) == [
        "SmartBeamController.fmu", "SmartBeamPlant.fmu"]
    return work


def test_install_layout(installed):
    assert (installed / "bin" / "smartbeam").stat().st_mode & 0o111
    libs = sorted(p.name for p in (installed / "lib" / "smartbeam" / "linux64").iterdir())
    assert libs == ["SmartBeamController.so", "SmartBeamPlant.so"]
    dlls = sorted(p.name for p in (installed / "lib" / "smartbeam" / "win64").iterdir())
    assert dlls == ["SmartBeamController.dll", "SmartBeamPlant.dll"]
    # The installed libraries are the ones the build produced, byte for byte.
    assert (installed / "lib/smartbeam/linux64/SmartBeamPlant.so").read_bytes() == \
        (BUILD_DIR / "libfmu_plant_cdylib.so").read_bytes()
    assert (installed / "lib/smartbeam/win64/SmartBeamController.dll").read_bytes() == \
        (WIN64_DIR / "fmu_controller_cdylib.dll").read_bytes()
    # The FMI 3.0 libraries, under the FMI 3.0 platform tuples.
    for tuple_dir, ext in (("x86_64-linux", "so"), ("x86_64-windows", "dll")):
        names = sorted(p.name for p in (installed / "lib" / "smartbeam" / tuple_dir).iterdir())
        assert names == [f"SmartBeamController.{ext}", f"SmartBeamPlant.{ext}"], tuple_dir
    assert (installed / "lib/smartbeam/x86_64-linux/SmartBeamPlant.so").read_bytes() == \
        (BUILD_DIR / "libfmu_plant_cdylib3.so").read_bytes()
    assert (installed / "lib/smartbeam/x86_64-windows/SmartBeamController.dll").read_bytes() == \
        (WIN64_DIR / "fmu_controller_cdylib3.dll").read_bytes()


def test_installed_fmus_carry_both_platforms(installed_run):
    for ident in ("SmartBeamPlant", "SmartBeamController"):
        with zipfile.ZipFile(installed_run / "D" / f"{ident}.fmu") as z:
            names = set(z.namelist())
        assert {f"binaries/linux64/{ident}.so", f"binaries/win64/{ident}.dll"} <= names


def test_installed_fmus_pass_fmpy_validate(installed_run):
    from fmpy.validation import validate_fmu
    for name in ("SmartBeamPlant.fmu", "SmartBeamController.fmu"):
        problems = validate_fmu(str(installed_run / "D" / name))
        assert problems == [], f"{name}: {problems}"


def _numbers(summary: dict) -> dict:
    """The demo summary without what legitimately differs between two runs: the date,
    wall-clock times and the paths of the libraries."""
    return {k: v for k, v in summary.items() if k not in ("date", "timing", "fmu_libraries")}


def test_installed_demo_equals_the_in_tree_demo(installed_run, tmp_path):
    in_tree = BUILD_DIR / "smartbeam"
    _run(in_tree, ["demo", "--out", str(tmp_path / "ref"), "--quiet"], ROOT)
    ref = json.loads((tmp_path / "ref" / "demo_summary.json").read_text())
    got = json.loads((installed_run / "D2" / "demo_summary.json").read_text())
    assert _numbers(got) == _numbers(ref)
    # and the recorded signals are identical too
    for f in ("cosim_open.csv", "cosim_closed.csv"):
        assert (installed_run / "D2" / f).read_bytes() == (tmp_path / "ref" / f).read_bytes()


def _elf_tables(so: pathlib.Path) -> tuple[set[str], set[tuple[int, ...]]]:
    """(DT_NEEDED libraries, GLIBC_x.y versions referenced) of an ELF shared object."""
    for tool in ("readelf", "objdump"):
        assert shutil.which(tool), f"{tool} (binutils) is needed for this test"
    dyn = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True,
                         check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", dyn))
    syms = subprocess.run(["objdump", "-T", str(so)], capture_output=True, text=True,
                          check=True).stdout
    versions = {tuple(int(x) for x in v.split("."))
                for v in re.findall(r"GLIBC_([0-9]+(?:\.[0-9]+)+)", syms)}
    return needed, versions


def test_packaged_binaries_are_portable(installed_run, tmp_path):
    for ident in ("SmartBeamPlant", "SmartBeamController"):
        with zipfile.ZipFile(installed_run / "D" / f"{ident}.fmu") as z:
            so = tmp_path / f"{ident}.so"
            so.write_bytes(z.read(f"binaries/linux64/{ident}.so"))
        needed, versions = _elf_tables(so)
        assert needed <= ALLOWED_NEEDED, f"{ident}: needs {sorted(needed - ALLOWED_NEEDED)}"
        assert versions, f"{ident}: no GLIBC symbol versions found (not a glibc binary?)"
        assert max(versions) <= MAX_GLIBC, f"{ident}: needs GLIBC_{'.'.join(map(str, max(versions)))}"


def test_fmu_metadata_and_documentation(installed_run):
    from fmpy import read_model_description
    ws = tomllib.loads((ROOT / "Cargo.toml").read_text())["workspace"]["package"]
    for ident in ("SmartBeamPlant", "SmartBeamController"):
        fmu = installed_run / "D" / f"{ident}.fmu"
        md = read_model_description(str(fmu))
        assert md.version == ws["version"]
        assert md.license == ws["license"]
        assert md.author == ", ".join(ws["authors"])
        assert md.copyright and ws["authors"][0] in md.copyright
        assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", md.generationDateAndTime)
        with zipfile.ZipFile(fmu) as z:
            page = z.read("documentation/index.html").decode()
        for v in md.modelVariables:  # every variable, with its unit
            unit = getattr(v, "unit", None) or ""
            assert f"<td>{v.name}</td><td>{v.valueReference}</td>" in page
            if unit:
                assert f"<td>{unit}</td>" in page
        assert md.guid in page
    plant_page = zipfile.ZipFile(installed_run / "D" / "SmartBeamPlant.fmu").read(
        "documentation/index.html").decode()
    assert "Beam configuration" in plant_page and "youngs_modulus" in plant_page
    ctrl_page = zipfile.ZipFile(installed_run / "D" / "SmartBeamController.fmu").read(
        "documentation/index.html").decode()
    k = json.loads((installed_run / "D2" / "controller.json").read_text())
    assert "Controller provenance" in ctrl_page
    assert k["provenance"]["method"] in ctrl_page


def test_export_without_libraries_says_what_to_do(installed, tmp_path):
    """A binary copied away from its libraries fails with a message naming the paths it
    tried and how to install, and writes nothing."""
    lonely = tmp_path / "bin" / "smartbeam"
    lonely.parent.mkdir()
    shutil.copy2(installed / "bin" / "smartbeam", lonely)
    r = subprocess.run([str(lonely), "export", "plant", "--out", "o"], capture_output=True,
                       text=True, cwd=tmp_path, env=_bare_env(tmp_path))
    assert r.returncode != 0
    assert "SmartBeamPlant" in r.stderr and "install.sh" in r.stderr, r.stderr
    assert "lib/smartbeam/linux64/SmartBeamPlant.so" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_export_without_the_windows_libraries_is_an_error_not_a_linux_only_fmu(
        installed, tmp_path):
    """An install whose win64 DLLs are missing refuses the default export (naming the
    missing path and `--platform linux64`) and writes nothing; `--platform linux64`
    then exports a Linux-only FMU, as asked."""
    prefix = tmp_path / "linux only"
    shutil.copytree(installed / "bin", prefix / "bin")
    shutil.copytree(installed / "lib" / "smartbeam" / "linux64",
                    prefix / "lib" / "smartbeam" / "linux64")
    exe = prefix / "bin" / "smartbeam"
    env = _bare_env(tmp_path)
    r = subprocess.run([str(exe), "export", "plant", "--out", "o"], capture_output=True,
                       text=True, cwd=tmp_path, env=env)
    assert r.returncode != 0
    assert "lib/smartbeam/win64/SmartBeamPlant.dll" in r.stderr, r.stderr
    assert "--platform linux64" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()
    _run(exe, ["export", "plant", "--platform", "linux64", "--out", "o"], tmp_path, env)
    with zipfile.ZipFile(tmp_path / "o" / "SmartBeamPlant.fmu") as z:
        binaries = sorted(n for n in z.namelist() if n.startswith("binaries/") and not n.endswith("/"))
    assert binaries == ["binaries/linux64/SmartBeamPlant.so"]
