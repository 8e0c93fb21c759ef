"""The drivers by name: what turns a scenario into the steer, target speed and brake
demand of every sample. Adding one is its module (a compiled ``drive(dp, x, t, drv)``, a
``PARAMS`` layout and ``pack(scenario)``) and a line here."""

from __future__ import annotations

from evdiff.drivers import open_loop, path_following

_REGISTRY = {open_loop.NAME: open_loop, path_following.NAME: path_following}


def names() -> list[str]:
    return list(_REGISTRY)


def driver(name: str):
    """The driver module ``name``."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown driver '{name}' (drivers: {', '.join(_REGISTRY)})") from None
