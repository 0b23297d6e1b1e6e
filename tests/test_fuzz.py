"""The bounded FMI fuzz run of the suite: random call sequences over all 34 FMI
2.0 functions against both FMUs as the installed tool packages them, each batch of trials
in a child process of `smartbeam-fuzz` (fmi2/fuzz), so a crash or a hang is reported with
the seed of the trial that caused it. Invariants (fmi2/fuzz/src/trial.rs): no crash, no
hang, no fmi2Fatal, no fmi2Error without a log message, no fmi2OK with a non-finite
output, bit-identical restores (also through serialization and across threads), corrupted
states refused.

The seeds are fixed (1 .. TRIALS), so a failure here reproduces with
`smartbeam-fuzz --fmu … --seed S --trials 1`; `scripts/fuzz.sh N SEED` runs other and
longer ranges. TRIALS is sized for about 15-30 s on two shared cores (about 130,000 calls/s
with two children); a hang is detected by each batch's own timeout.
"""
from __future__ import annotations

import json
import os
import pathlib
import subprocess

import fmu_build
from fmu_build import ROOT

BUILD_DIR = pathlib.Path(os.environ.get(
    "SMARTBEAM_BUILD_DIR", ROOT / "target" / "x86_64-unknown-linux-gnu" / "release"))
TRIALS = 12000
#: Seconds a batch (25 trials, about 0.05 s of work) may take before it counts as hung.
BATCH_TIMEOUT = 30


def test_fuzz_both_fmus(tmp_path):
    fmu_build.export_plant(tmp_path)
    fmu_build.run_smartbeam("export", "controller", "--controller",
                            str(ROOT / "fmi2" / "fuzz" / "controller.json"), "--out",
                            str(tmp_path))
    fmus = sorted(tmp_path.glob("*.fmu"))
    assert len(fmus) == 2, fmus
    r = subprocess.run([str(BUILD_DIR / "smartbeam-fuzz"),
                        *(a for f in fmus for a in ("--fmu", str(f))),
                        "--trials", str(TRIALS), "--seed", "1",
                        "--timeout", str(BATCH_TIMEOUT)],
                       capture_output=True, text=True, timeout=300)
    lines = r.stdout.strip().splitlines()
    print("\n".join(lines[-2:]))
    failures = [ln for ln in lines if ln.startswith("FAIL")]
    assert r.returncode == 0 and not failures, "\n".join(failures[:20]) + r.stderr
    summary = json.loads(lines[-1])
    assert summary["trials"] == TRIALS and summary["failures"] == 0
    # Every trial makes its calls (a trial that stopped early would make far fewer).
    assert summary["calls"] >= 150 * TRIALS, summary
