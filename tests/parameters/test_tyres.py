"""Tyres named by a vehicle file: shipped names and paths resolved in the parameters layer,
and the tyre layer reading only the file it is handed."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import evdiff.tyre
from evdiff.errors import TirError
from evdiff.parameters.tyres import resolve_tyre_path, shipped_tyre_dir, shipped_tyre_path
from evdiff.tyre import MagicFormula

MINIMAL = "[MODEL]\nFITTYP = 61\n[DIMENSION]\nUNLOADED_RADIUS = 0.3\n[OPERATING_CONDITIONS]\nNOMPRES = 2e5\n" \
          "[VERTICAL]\nFNOMIN = 4000\n"


def test_shipped_names():
    path = shipped_tyre_path("FSAE_Defaults.tir")
    assert path.is_file() and path.parent == shipped_tyre_dir()
    assert shipped_tyre_path("FSAE_Defaults") == path
    with pytest.raises(TirError, match="no such shipped tyre file.*FSAE_Defaults.tir"):
        shipped_tyre_path("none.tir")


def test_resolve_tyre_path(tmp_path, monkeypatch):
    shipped = resolve_tyre_path("FSAE_Defaults.tir")
    assert shipped == shipped_tyre_path("FSAE_Defaults.tir")
    assert resolve_tyre_path("FSAE_Defaults") == shipped
    local = tmp_path / "FSAE_Defaults.tir"
    local.write_text(MINIMAL)
    # a file next to the vehicle file wins over the shipped one of the same name
    assert resolve_tyre_path("FSAE_Defaults.tir", relative_to=tmp_path) == local
    monkeypatch.chdir(tmp_path)
    assert resolve_tyre_path("FSAE_Defaults.tir") == Path("FSAE_Defaults.tir")
    with pytest.raises(TirError, match="sub/none.tir: tyre property file not found"):
        resolve_tyre_path("sub/none.tir", relative_to=tmp_path)


def test_tyre_layer_reads_only_the_path_it_is_given(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no FSAE_Defaults.tir here: a bare name is not looked up
    with pytest.raises(TirError, match="FSAE_Defaults.tir: tyre property file not found"):
        MagicFormula.from_tir("FSAE_Defaults.tir")
    assert MagicFormula.from_tir(resolve_tyre_path("FSAE_Defaults.tir")).nominal_load == 1000.0


def test_tyre_layer_imports_nothing_above_it():
    for path in Path(evdiff.tyre.__file__).parent.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                assert not name.startswith("evdiff.") or name.startswith(("evdiff.tyre", "evdiff.errors",
                                                                           "evdiff._jit")), (path.name, name)
        assert "evdiff.parameters" not in path.read_text(), path.name
