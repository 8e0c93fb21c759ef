"""The side-slip estimators by name."""

from __future__ import annotations

from types import ModuleType

from evdiff.errors import EvdiffInputError
from evdiff.sensing.estimators import blend, ekf, kinematic, linear_kf

_REGISTRY: dict[str, ModuleType] = {m.NAME: m for m in (kinematic, linear_kf, ekf, blend)}


def names() -> tuple[str, ...]:
    """The estimators' names."""
    return tuple(_REGISTRY)


def estimator(name: str) -> ModuleType:
    """The estimator module ``name`` (NAME, Settings, pack, initial_state, estimate)."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise EvdiffInputError(f"unknown estimator '{name}' (estimators: {', '.join(_REGISTRY)})") from None
