"""The built-in controllers by name, and the one resolver of a controller name
(:func:`resolve`) that ``evdiff run``, ``evdiff maneuver``, sweeps and stability maps use.
Adding a built-in one is its module and a line here.

A name is a registered controller (``side-slip-pid``) or a user's class given as
``"package.module:Class"``; the second imports that module, which runs its code, so it is
refused unless the caller opts in (``allow_import=True``; ``--allow-import`` on the
command line). The imported object must be a controller: a class with ``reset`` and
``step`` methods.

A third party (or a test) adds a controller at run time with :func:`register`; its
settings sections join the vehicle file's ``controllers`` section from then on (a section
a file does not give takes the section's defaults, so a new section must have a default
for every value, with its reason).
"""

from __future__ import annotations

from evdiff.controllers.ackermann import Ackermann
from evdiff.controllers.base import BuiltinController, Section
from evdiff.controllers.equal_torque import EqualTorque
from evdiff.controllers.lqr import LQR
from evdiff.controllers.mpc import MPC
from evdiff.controllers.side_slip_pid import SideSlipPID
from evdiff.controllers.yaw_rate import YawRatePIController, YawRateSMCController
from evdiff.errors import EvdiffInputError


class ControllerNameError(EvdiffInputError, ValueError):
    """A controller name that names no controller, or an import that was not allowed or
    failed (a ValueError too, as the registry's lookups always raised)."""

_REGISTRY: dict[str, type[BuiltinController]] = {
    EqualTorque.name: EqualTorque,
    Ackermann.name: Ackermann,
    SideSlipPID.name: SideSlipPID,
    YawRatePIController.name: YawRatePIController, YawRateSMCController.name: YawRateSMCController,
    LQR.name: LQR,
    MPC.name: MPC,
}


def register(cls: type[BuiltinController]) -> type[BuiltinController]:
    """Add a controller class (usable as a decorator). Its ``name`` must be new, its
    sections must not clash with another controller's section of the same name."""
    if not (isinstance(cls, type) and issubclass(cls, BuiltinController)) or not cls.name:
        raise TypeError(f"{cls!r} is not a named BuiltinController subclass")
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise ValueError(f"a controller named '{cls.name}' is already registered")
    known = sections()
    for sec, model in cls.SECTIONS.items():
        if sec in known and known[sec] is not model:
            raise ValueError(f"{cls.__name__}: section '{sec}' is another controller's ({known[sec].__name__})")
    _REGISTRY[cls.name] = cls
    return cls


def names() -> list[str]:
    """Names of the registered controllers."""
    return list(_REGISTRY)


def controller_class(name: str) -> type[BuiltinController]:
    """The registered class of ``name`` (no imports: see :func:`resolve`)."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ControllerNameError(f"unknown controller '{name}' (built-in: {', '.join(_REGISTRY)}; or give a "
                                  "Python class as 'package.module:Class')") from None


def import_controller(name: str) -> type:
    """The class ``"package.module:Class"`` names, checked to be a controller (a class with
    ``reset`` and ``step``); a :class:`ControllerNameError` says what is wrong. This imports
    the module: callers decide whether that is allowed (:func:`resolve`)."""
    import importlib

    mod, _, attr = name.partition(":")
    if not mod or not attr:
        raise ControllerNameError(f"'{name}' is not of the form 'package.module:Class'")
    try:
        obj = importlib.import_module(mod)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise ControllerNameError(f"cannot import '{name}': {type(exc).__name__}: {exc}") from None
    if not (isinstance(obj, type) and callable(getattr(obj, "reset", None)) and callable(getattr(obj, "step", None))):
        raise ControllerNameError(f"'{name}' is not a controller: a controller is a class with 'reset' and 'step' "
                                  "methods")
    return obj


def resolve(name: str, allow_import: bool = False) -> type:
    """The controller class a name gives: a registered name, or ``"package.module:Class"``
    (imported only with ``allow_import``; without it the error says how to allow it)."""
    if ":" not in name:
        return controller_class(name)
    if not allow_import:
        raise ControllerNameError(f"controller '{name}' would import and run the Python module "
                                  f"'{name.partition(':')[0]}': allow it with --allow-import (allow_import=True "
                                  "in Python)")
    return import_controller(name)


def make_controller(name: str, **overrides) -> BuiltinController:
    """A registered controller by name: 'equal-torque', 'ackermann', 'side-slip-pid'."""
    return controller_class(name)(**overrides)


def sections() -> dict[str, type[Section]]:
    """Every settings section of the registered controllers, by section name."""
    out: dict[str, type[Section]] = {}
    for cls in _REGISTRY.values():
        for sec, model in cls.SECTIONS.items():
            out.setdefault(sec, model)
    return out


def version() -> int:
    """Changes when a controller is registered (for caches of the schema)."""
    return len(_REGISTRY)
