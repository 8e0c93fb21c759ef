"""The manoeuvres by name. Adding one is its module (see :mod:`evdiff.maneuvers.base`) and
a line in ``_BUILTIN``; :func:`register` adds one at run time."""

from __future__ import annotations

import importlib

from pydantic import ValidationError

from evdiff.errors import ManeuverError

# module names in this folder, in the order the league table lists them
_BUILTIN = ("sine_with_dwell",)
_REGISTRY: dict = {}


def _load() -> None:
    if _REGISTRY or not _BUILTIN:
        return
    for mod in _BUILTIN:
        m = importlib.import_module(f"evdiff.maneuvers.{mod}")
        for item in getattr(m, "MANEUVERS", (m,)):
            _REGISTRY.setdefault(item.NAME, item)


def register(item) -> None:
    """Add a manoeuvre (a module or object with NAME, DESCRIPTION, Options, run, figure, KEY)."""
    _load()
    for attr in ("NAME", "DESCRIPTION", "Options", "run", "figure", "KEY"):
        if not hasattr(item, attr):
            raise TypeError(f"a manoeuvre needs {attr}; {item!r} has none")
    _REGISTRY[item.NAME] = item


def names() -> list[str]:
    _load()
    return list(_REGISTRY)


def maneuver(name: str):
    """The manoeuvre ``name``; an unknown name is a ManeuverError listing the known ones."""
    _load()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ManeuverError(f"unknown manoeuvre '{name}' (manoeuvres: {', '.join(_REGISTRY) or 'none'})") from None


def options(name: str, **values):
    """The validated options of manoeuvre ``name``; a bad or foreign option is a
    ManeuverError naming it and what is wrong."""
    m = maneuver(name)
    try:
        return m.Options(**values)
    except ValidationError as exc:
        parts = []
        for err in exc.errors():
            field = ".".join(str(p) for p in err["loc"]) or "options"
            msg = "not an option of this manoeuvre" if err["type"] == "extra_forbidden" else err["msg"]
            parts.append(f"{field}: {msg}")
        raise ManeuverError(f"{name}: " + "; ".join(parts)) from None


def run_maneuver(name: str, vehicle="fsae-ev", controller="equal-torque", **option_values):
    """Run manoeuvre ``name`` with ``vehicle`` (a preset name, a file or a Vehicle) and
    ``controller`` (a name or a controller object); options by keyword (SI units)."""
    from evdiff.parameters.vehicle import Vehicle, load_vehicle

    opts = options(name, **option_values)
    car = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    return maneuver(name).run(car, controller, opts)
