"""The mechanical baselines by name: the same car with the wheel motors of each driven axle
replaced by one axle motor through an open, a locked or a limited-slip differential
(docs/controllers.md section 13).

A torque-vectoring controller is only worth its cost against the differentials a car
could have without it, so every comparison (the league table, ``evdiff run``, ``evdiff
maneuver``) takes these names where it takes a controller:

- ``open-differential`` (alias ``open``): an open differential, equal wheel torques;
- ``locked-differential`` (alias ``spool``): a spool, one spin for both wheels;
- ``limited-slip-differential`` (alias ``lsd``): a clutch-pack LSD with the fsae-ev-lsd
  preset's preload and torque-bias ratio.

The car of a baseline is :func:`baseline_vehicle`; its controller is ``equal-torque``,
whose command on an axle motor is the motor torque (the speed unit's) and whose sharing
is the differential's. :func:`resolve` turns a (car, controller name) into the
(car, controller name) to run, for every caller, so there is one resolver.
"""

from __future__ import annotations

from evdiff.errors import EvdiffInputError
from evdiff.parameters.vehicle import AXLES, Vehicle, validate_vehicle

CONTROLLER = "equal-torque"
"""The controller a baseline runs with: the motor command, shared by the differential."""

_DIFFERENTIALS = {
    "open-differential": {"type": "open"},
    "locked-differential": {"type": "locked"},
    # the fsae-ev-lsd preset's clutch-pack settings (its file gives the reasons):
    "limited-slip-differential": {
        "type": "limited-slip",
        "preload_Nm": 30.0,        # FSAE plate LSDs are set at ~10-40 N m, enough to keep an unloaded inner wheel turning
        "torque_bias_ratio": 2.5,  # the gripping wheel may get 2.5 times the other's torque (locking 0.43), a mid ramp setting
    },
}

ALIASES = {"open": "open-differential", "spool": "locked-differential", "lsd": "limited-slip-differential"}
"""Short names, each for one baseline."""


class BaselineError(EvdiffInputError):
    """A baseline name that does not exist, or a car it cannot be built on."""


def names() -> list[str]:
    """The baselines' names (without the aliases)."""
    return list(_DIFFERENTIALS)


def canonical(name: str) -> str:
    """The baseline's full name for a name or an alias; a name that is neither: one error
    that lists them."""
    key = ALIASES.get(name, name)
    if key not in _DIFFERENTIALS:
        raise BaselineError(f"'{name}' is not a mechanical baseline (baselines: {', '.join(names())}; "
                            f"aliases: {', '.join(f'{a}={n}' for a, n in ALIASES.items())})")
    return key


def is_baseline(name: str) -> bool:
    """Whether ``name`` names a mechanical baseline (its full name or an alias)."""
    return isinstance(name, str) and ALIASES.get(name, name) in _DIFFERENTIALS


def baseline_vehicle(car: Vehicle, name: str) -> Vehicle:
    """``car`` with the two wheel motors of each axle that has them replaced by one axle
    motor through the differential ``name`` (a baseline name or alias).

    The axle motor has the two motors' summed peak power and torque cap (so the axle can
    give what it gave before, only no longer split at will), the slower of their time
    constants, and regenerates if both did. Everything else is the car's; its name
    becomes ``'<car>+<baseline>'``.

    Raises
    ------
    BaselineError
        An unknown name, or a car without wheel motors on any axle (it has a
        differential there already, or no motor there), naming the axle.
    """
    full = canonical(name)
    pt = car.powertrain
    data = car.model_dump()
    motors, diffs = data["powertrain"]["motors"], data["powertrain"]["differentials"]
    converted = []
    for axle, (left, right) in AXLES.items():
        ml, mr = getattr(pt.motors, left), getattr(pt.motors, right)
        if ml is None or mr is None:  # an axle motor (and its differential) or no motor: left as it is
            continue
        motors[axle] = {
            "peak_power_W": ml.peak_power_W + mr.peak_power_W,
            "torque_cap_Nm": ml.torque_cap_Nm + mr.torque_cap_Nm,
            "time_constant_s": max(ml.time_constant_s, mr.time_constant_s),
            "regenerative": ml.regenerative and mr.regenerative,
        }
        motors[left] = motors[right] = None
        diffs[axle] = dict(_DIFFERENTIALS[full])
        converted.append(axle)
    if not converted:
        held = [f"a {getattr(pt.differentials, a).type} differential on the {a} axle"
                for a in AXLES if getattr(pt.differentials, a) is not None]
        raise BaselineError(
            f"{full} on {car.name}: no axle of the car is driven by two wheel motors to replace "
            f"(it has {', '.join(held) or 'no wheel motors'}); give a car with motors at rl and rr "
            "(or fl and fr), such as fsae-ev")
    data["name"] = f"{car.name}+{full}"
    data["source"] = (f"{car.source}; evdiff's {full} baseline: the {' and '.join(converted)} axle's two motors "
                      "replaced by one of their summed power and torque cap")
    return validate_vehicle(data, origin=f"vehicle {data['name']}")


def resolve(car: Vehicle, controller: str) -> tuple[Vehicle, str]:
    """The (car, controller name) to run for ``controller``: a baseline name gives its car
    (:func:`baseline_vehicle`) and ``equal-torque``; any other name is returned with
    ``car`` unchanged (the controller registry checks it)."""
    if is_baseline(controller):
        return baseline_vehicle(car, controller), CONTROLLER
    return car, controller
