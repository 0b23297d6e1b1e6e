"""The documentation runs: every ```sh / ```bash / ```python block of README.md and
docs/*.md is executed, in the order it appears, one page at a time.

How a page runs:
- all its blocks share one fresh temporary directory (the reader's working directory),
  so a block can use what an earlier block of the same page wrote;
- `smartbeam` is the one installed into a temporary prefix by scripts/install.sh
  (fmu_build.install_prefix()), first on PATH, then the venv's `python`;
- HOME is the temporary directory too (so `~/.local` is a scratch prefix), with cargo's,
  rustup's and the caches' locations kept where they were;
- `examples/` and `benches/` of the source tree are linked into the directory, so
  `python examples/…` works as it does from the clone's root; a shell block that runs a
  script of `scripts/` runs from the clone's root itself (those scripts find the
  project from their own path);
- a block whose first line is `# file: NAME` (any language, e.g. a TOML sweep file) is
  written to NAME instead of being run;
- shell blocks run with `bash -e -o pipefail`, Python blocks with the venv's python.

Lines listed in EXCLUDED are not run (each with its reason); every other line is. Any
block that is not meant to run is marked with a non-executable language (```text,
```toml, ```json), and a fence without a language is an error, so nothing is skipped
by accident.
"""
from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys

import pytest

from fmu_build import ROOT, install_prefix

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RUN = {"sh", "bash", "shell", "python", "py"}
TEXT = {"text", "toml", "json", "xml", "c", "rust"}

# Shell lines that cannot run inside the suite, matched after stripping a trailing
# `# comment`; the rest of their block runs.
EXCLUDED = {
    "bash scripts/test.sh":
        "the whole suite, which runs this test: it would run itself recursively",
    "bash scripts/demo.sh":
        "writes ./out inside the source tree (a user's own demo output); the same "
        "`smartbeam demo` runs in README's quick start, tests/test_demo.py and "
        "tests/test_install.py",
}

# Words that narrate the code's history; the pages say what is (dated measurements
# belong to docs/benchmarks.md, which may name dates but not the history either).
NARRATION = [r"\bissue \d+", r"\bthis session\b", r"\bthe code before\b",
             r"\bcommit [0-9a-f]{7}", r"\.\./shared/", r"\bused to be\b"]


def blocks(page: pathlib.Path):
    """(language, first line number, text) of every fenced block of a page."""
    out, lang, start, body = [], None, 0, []
    for n, line in enumerate(page.read_text().splitlines(), 1):
        m = re.match(r"^\s*```(\S*)", line)
        if m and lang is None:
            lang, start, body = m.group(1).lower() or "", n, []
        elif m and lang is not None and line.strip() == "```":
            out.append((lang, start, "\n".join(body) + "\n"))
            lang = None
        elif lang is not None:
            body.append(line)
    assert lang is None, f"{page.name}:{start}: unterminated code fence"
    return out


def _strip(line: str) -> str:
    return re.sub(r"\s+#.*$", "", line).strip()


def _env(work: pathlib.Path) -> dict:
    env = dict(os.environ)
    home = pathlib.Path.home()
    env.setdefault("CARGO_HOME", str(home / ".cargo"))
    env.setdefault("RUSTUP_HOME", str(home / ".rustup"))
    env.setdefault("XDG_CACHE_HOME", str(home / ".cache"))
    env["HOME"] = str(work)
    env["MPLBACKEND"] = "Agg"
    env["PATH"] = os.pathsep.join([str(install_prefix() / "bin"),
                                   str(pathlib.Path(sys.executable).parent), env["PATH"]])
    env.pop("SMARTBEAM_BIN", None)
    return env


def _run(page, lang, line, text, work, env):
    if lang in ("python", "py"):
        script = work / f".block-{line}.py"
        script.write_text(text)
        cmd, cwd = [sys.executable, str(script)], work
    else:
        kept = []
        for ln in text.splitlines():
            if _strip(ln) in EXCLUDED:
                kept.append(f": excluded from the docs test: {_strip(ln)}")
            else:
                kept.append(ln)
        script = work / f".block-{line}.sh"
        script.write_text("\n".join(kept) + "\n")
        cwd = ROOT if re.search(r"(^|[\s'\"])scripts/", text) else work
        cmd = ["bash", "-e", "-o", "pipefail", str(script)]
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (
        f"{page.relative_to(ROOT)}:{line}: the ```{lang} block failed ({r.returncode}) "
        f"in {cwd}:\n{text}\n--- stdout\n{r.stdout[-3000:]}\n--- stderr\n{r.stderr[-3000:]}")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_page_snippets_run(page, tmp_path):
    work = tmp_path / "work dir"  # a space in the path on purpose
    work.mkdir()
    for d in ("examples", "benches"):
        (work / d).symlink_to(ROOT / d, target_is_directory=True)
    env = _env(work)
    for lang, line, text in blocks(page):
        first = text.splitlines()[0] if text.strip() else ""
        m = re.match(r"^#\s*file:\s*(\S+)\s*$", first)
        if m:
            (work / m.group(1)).write_text(text)
        elif lang in RUN:
            _run(page, lang, line, text, work, env)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_block_says_what_it_is(page):
    for lang, line, _ in blocks(page):
        assert lang in RUN | TEXT, (
            f"{page.relative_to(ROOT)}:{line}: a fence with language {lang!r}: use sh, "
            f"bash or python for what runs, text (or toml, json) for what does not")


def test_every_exclusion_names_a_documented_line():
    lines = {_strip(ln) for p in PAGES for lang, _, t in blocks(p) if lang in RUN
             for ln in t.splitlines()}
    stale = set(EXCLUDED) - lines
    assert not stale, f"EXCLUDED lists lines no page has: {stale}"


def test_readme_is_short_and_keeps_the_two_commands_first():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200, len(text.splitlines())
    first = [t for lang, _, t in blocks(ROOT / "README.md") if lang in RUN][0]
    assert [_strip(ln) for ln in first.splitlines() if _strip(ln)] == [
        "bash scripts/demo.sh", "bash scripts/test.sh"]
    assert "bash scripts/test.sh" in (ROOT / ".ci" / "run").read_text()


def test_links_to_files_exist():
    for page in PAGES:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.relative_to(ROOT)}: {target}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_pages_say_what_is(page):
    text = page.read_text()
    for pattern in NARRATION:
        m = re.search(pattern, text, re.IGNORECASE)
        assert m is None, f"{page.relative_to(ROOT)}: {m.group(0)!r} narrates history"


def _help(*cmd: str) -> str:
    exe = install_prefix() / "bin" / "smartbeam"
    return subprocess.run([str(exe), *cmd, "--help"], capture_output=True, text=True,
                          check=True).stdout


def test_command_table_matches_help():
    """Every command of `smartbeam --help` has a row, and every option a row names is in
    that command's --help."""
    readme = (ROOT / "README.md").read_text()
    rows = {m.group(1): m.group(2) for m in
            re.finditer(r"^\| `smartbeam ([a-z-]+)([^|]*(?:\\\|[^|]*)*)` \|", readme, re.M)}
    top = _help()
    commands = re.findall(r"^  ([a-z][a-z-]+)\s", top.split("Commands:")[1].split("Options:")[0],
                          re.M)
    commands = [c for c in commands if c != "help"]
    assert set(commands) <= set(rows), f"no README row for {set(commands) - set(rows)}"
    for cmd, row in rows.items():
        opts = set(re.findall(r"--[a-z][a-z-]*", row))
        h = _help(cmd)
        missing = {o for o in opts if o not in h}
        assert not missing, f"README's `smartbeam {cmd}` names {missing}, not in its --help"
