"""The shipped example specs load: a user who copies one gets runs, not a schema error."""

from __future__ import annotations

from pathlib import Path

import pytest

from evdiff.sweeps.spec import load_spec

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples" / "sweeps").glob("*.yaml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_sweep_specs_load_and_count_their_runs(path):
    """Each example resolves against the current schema (a renamed field breaks it) and
    makes at least one run."""
    spec = load_spec(path)
    assert spec.n_runs >= 1
