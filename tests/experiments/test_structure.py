"""The modules of evdiff.experiments import each other only downward (paper <- runs <-
claims <- figures, sensitivity <- report <- reproduce): each imports first and alone, and
nothing but the command line imports reproduce."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import evdiff.experiments

FOLDER = Path(evdiff.experiments.__file__).parent
RANK = {"paper": 0, "runs": 1, "claims": 2, "figures": 3, "sensitivity": 3, "report": 4, "reproduce": 5}
"""Layer of each module: it may import the experiments modules of a lower layer only."""


def _experiments_imports(path: Path) -> set[str]:
    """Names of the evdiff.experiments modules ``path`` imports (at any depth of its code)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[:2] == ["evdiff", "experiments"] and len(parts) > 2 and parts[2] in RANK:
                out.add(parts[2])
    return out


def test_every_module_has_a_layer():
    assert {p.stem for p in FOLDER.glob("*.py")} - {"__init__"} == set(RANK)


@pytest.mark.parametrize("module", sorted(RANK))
def test_imports_point_down(module):
    imported = _experiments_imports(FOLDER / f"{module}.py") - {module}
    assert all(RANK[m] < RANK[module] for m in imported), (module, imported)


def test_only_the_cli_imports_reproduce():
    src = FOLDER.parent
    users = {p.relative_to(src).as_posix() for p in src.rglob("*.py")
             if p.stem != "reproduce" and "reproduce" in _experiments_imports(p)}
    assert users <= {"cli/reproduce.py"}, users
    assert "reproduce" in _experiments_imports(src / "cli" / "reproduce.py")


@pytest.mark.parametrize("module", sorted(RANK))
def test_imports_first_and_alone(module):
    done = subprocess.run([sys.executable, "-c", f"import evdiff.experiments.{module}"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
