"""The built-in controllers by name. Adding one is its module and a line here.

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
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown controller '{name}' (built-in: {', '.join(_REGISTRY)})") from None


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
