"""The package's shape holds: imports point down the layers with no cycle (the import-linter
contracts in pyproject.toml), every subpackage imports first and alone, and every document
the sources or the help texts cite is in the repository."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import evdiff

ROOT = Path(__file__).resolve().parents[1]
SRC = Path(evdiff.__file__).resolve().parent


def test_import_contracts_are_kept():
    """Layers top to bottom: cli; experiments | sweeps | env; simulation; solution; metrics;
    parameters; controllers | scenarios; models; tyre; the utilities. No cycle anywhere."""
    pytest.importorskip("importlinter")
    done = subprocess.run([sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command; "
                           "sys.argv = ['lint-imports']; lint_imports_command()"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "broken" not in done.stdout.split("Contracts:")[-1].split(",")[0]


def _subpackages():
    return sorted("evdiff." + ".".join(p.parent.relative_to(SRC).parts) if p.parent != SRC else "evdiff"
                  for p in SRC.rglob("__init__.py"))


def test_every_subpackage_imports_first_and_alone():
    """Each in a fresh interpreter (all at once, they are independent)."""
    procs = {name: subprocess.Popen([sys.executable, "-c", f"import {name}"], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True) for name in _subpackages()}
    failed = {}
    for name, p in procs.items():
        _, err = p.communicate(timeout=300)
        if p.returncode != 0:
            failed[name] = err.strip().splitlines()[-1] if err.strip() else f"exit {p.returncode}"
    assert len(procs) >= 12 and not failed, failed


# a cited document: a name ending in .md, as the code, the YAML and the help texts write them
_CITED = re.compile(r"\b[\w/.-]*?([A-Za-z_][\w-]*\.md)\b")
# files evdiff writes (named in the code as outputs, not as references)
_OUTPUTS = {"REPORT.md", "table2.md", "RESULTS.md", "summary.md", "stability_map.md", "league.md", "calibration.md"}


def test_every_cited_document_is_in_the_repository():
    in_repo = {p.name for p in ROOT.rglob("*.md") if ".venv" not in p.parts and ".git" not in p.parts}
    missing = {}
    for path in [*SRC.rglob("*.py"), *SRC.rglob("*.yaml"), *SRC.rglob("*.md")]:
        for name in _CITED.findall(path.read_text(errors="replace")):
            if name not in in_repo and name not in _OUTPUTS:
                missing.setdefault(name, set()).add(path.relative_to(SRC).as_posix())
    assert not missing, missing
