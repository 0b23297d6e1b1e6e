"""The bounded FMI fuzz run of the suite: random call sequences against both FMUs as the
installed tool packages them, as FMI 2.0 (all 34 functions) and as FMI 3.0 (instantiation
of both interfaces, initialization, fmi3GetFloat64/SetFloat64 on the arrays with wrong
value references, wrong nValues and NULL pointers, fmi3DoStep, fmi3Reset, fmi3FreeInstance,
and the plant's Model Exchange: fmi3SetTime, fmi3SetContinuousStates,
fmi3GetContinuousStateDerivatives, fmi3GetDirectionalDerivative), each batch of trials in
a child process of `smartbeam-fuzz` (fmi2/fuzz), so a crash or a hang is reported with the
seed of the trial that caused it. Invariants (fmi2/fuzz/src/trial.rs, trial3.rs): no
crash, no hang, no Fatal, no Error without a log message, no OK with a non-finite output;
for FMI 2.0 also bit-identical restores (also through serialization and across threads)
and corrupted states refused.

The seeds are fixed (1 .. TRIALS), so a failure here reproduces with
`smartbeam-fuzz --fmu … --seed S --trials 1`; `scripts/fuzz.sh N SEED` runs other and
longer ranges. The run time of the suite's 12,000 FMI 2.0 trials (about 70 s on two
loaded shared cores) is split between the versions by what a trial costs there
(measured: 5.7 ms for FMI 2.0, 10 ms for FMI 3.0, which instantiates and builds the beam
more often): 7,000 and 3,000 trials. A hang is detected by each batch's own timeout.
"""
from __future__ import annotations

import json
import os
import pathlib
import subprocess
import zipfile

import pytest

import fmu_build
from fmu_build import ROOT

BUILD_DIR = pathlib.Path(os.environ.get(
    "SMARTBEAM_BUILD_DIR", ROOT / "target" / "x86_64-unknown-linux-gnu" / "release"))
#: Trials per FMI version: (2.0, 3.0).
TRIALS = {"2": 7000, "3": 3000}
#: Seconds a batch (25 trials, about 0.05 s of work) may take before it counts as hung.
BATCH_TIMEOUT = 30


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_fuzz_both_fmus(tmp_path, fmi):
    trials = TRIALS[fmi]
    fmu_build.run_smartbeam("export", "plant", "--fmi", fmi, "--out", str(tmp_path))
    fmu_build.run_smartbeam("export", "controller", "--controller",
                            str(ROOT / "fmi2" / "fuzz" / "controller.json"), "--fmi", fmi,
                            "--out", str(tmp_path))
    fmus = sorted(tmp_path.glob("*.fmu"))
    assert len(fmus) == 2, fmus
    for f in fmus:
        with zipfile.ZipFile(f) as z:
            assert f'fmiVersion="{fmi}.0"' in z.read("modelDescription.xml").decode()
    r = subprocess.run([str(BUILD_DIR / "smartbeam-fuzz"),
                        *(a for f in fmus for a in ("--fmu", str(f))),
                        "--trials", str(trials), "--seed", "1",
                        "--timeout", str(BATCH_TIMEOUT)],
                       capture_output=True, text=True, timeout=300)
    lines = r.stdout.strip().splitlines()
    print("\n".join(lines[-2:]))
    failures = [ln for ln in lines if ln.startswith("FAIL")]
    assert r.returncode == 0 and not failures, "\n".join(failures[:20]) + r.stderr
    summary = json.loads(lines[-1])
    assert summary["trials"] == trials and summary["failures"] == 0
    # Every trial makes its calls (a trial that stopped early would make far fewer).
    assert summary["calls"] >= 150 * trials, summary
