"""The product build compiles every crate once: maturin builds the Python package with
`cargo rustc -p smartbeam-python`, the workspace build with `--workspace`, and cargo gives
a crate a second compilation whenever the two resolve different feature lists for it (and
then every crate above it too). This compares the feature lists `cargo tree` resolves for
both selections, for the Linux target the build uses."""
from __future__ import annotations

import collections
import re
import subprocess

from fmu_build import ROOT

TARGET = "x86_64-unknown-linux-gnu"


def features(*selection: str, edges: str = "normal,build") -> dict[str, set[str]]:
    """Package name → its enabled features, over the EDGES of SELECTION."""
    out = subprocess.run(
        ["cargo", "tree", "--target", TARGET, *selection, "-e", f"features,{edges}",
         "--prefix", "none", "-f", "{p} {f}"],
        cwd=ROOT, capture_output=True, text=True, check=True).stdout
    found: dict[str, set[str]] = collections.defaultdict(set)
    for line in out.splitlines():
        line = line.strip()
        m = re.match(r'^(\S+) feature "([^"]+)"', line)
        if m:
            found[m.group(1)].add(m.group(2))
            continue
        m = re.match(r"^(\S+) v\S+(?: \([^)]*\))?(?: ([a-z0-9_,-]+))?(?: \(\*\))?$", line)
        if m:
            # a package without features is in the selection too: its empty list counts
            found[m.group(1)].update(m.group(2).split(",") if m.group(2) else ())
    return found


def test_the_python_package_resolves_the_workspace_features():
    python = features("-p", "smartbeam-python")
    # the test suite's build compiles the test targets in the same graph: their
    # dev-dependencies take part in the unification
    workspace = features("--workspace", edges="normal,build,dev")
    assert len(python) > 50, python
    differ = {name: (sorted(python[name] - workspace[name]), sorted(workspace[name] - python[name]))
              for name in python if python[name] != workspace.get(name, set())}
    assert not differ, ("features only in the Python package's / only in the workspace's "
                        f"build (python/Cargo.toml aligns them): {differ}")
