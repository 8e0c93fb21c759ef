"""Shared fixtures. Simulations are cached per session: several tests read one run."""

from __future__ import annotations

import functools

import pytest

from evdiff.parameters.vehicle import load_vehicle


@pytest.fixture(scope="session")
def fsae():
    return load_vehicle("fsae-ev")


@functools.lru_cache(maxsize=None)
def cached_run(controller: str, scenario: str, **kwargs):
    from evdiff.simulation import simulate

    return simulate("fsae-ev", controller, scenario, **kwargs)


@pytest.fixture(scope="session")
def run():
    """run(controller, scenario) -> Solution, cached over the session."""
    return cached_run
