"""What a controller sees of the car: the sensors (:mod:`evdiff.sensing.sensors`) and an
estimator of side slip and speed (:mod:`evdiff.sensing.estimators`) between the car's true
measurement and the controller, as one compiled step of the loop (docs/sensing.md).

A run is given its sensing by ``Simulation(..., sensors=..., estimator=...)`` or by a
controller that carries it (:func:`with_sensing`: the sensors and the estimator are part of
the car's control unit, so a manoeuvre, a sweep or the league that builds its own runs
takes them along with the controller). Without either the controller sees the truth, as
in the paper.
"""

from __future__ import annotations

import copy
import functools
import math
from typing import NamedTuple

import numpy as np

from evdiff._jit import njit
from evdiff.errors import EvdiffInputError
from evdiff.models.layout import M_SOG, M_VX, M_VY
from evdiff.simulation.loop import NO_SENSING, Sensing


class SensingSpec(NamedTuple):
    """Which sensors (a preset name, a file or a ``Sensors``) and which estimator (a name,
    or None: the true side slip and speed, an oracle that isolates the sensors' effect)."""

    sensors: object = "ideal"
    estimator: str | None = None


def with_sensing(controller, sensors="ideal", estimator: str | None = None):
    """A copy of ``controller`` (a name or an object) that sees the car through ``sensors``
    and ``estimator`` wherever it runs."""
    if isinstance(controller, str):
        from evdiff.controllers.registry import make_controller

        controller = make_controller(controller)
    out = copy.copy(controller)
    spec = SensingSpec(sensors, estimator)
    _check(spec)
    out.sensing = spec
    return out


def _check(spec: SensingSpec) -> None:
    from evdiff.sensing.estimators.registry import estimator
    from evdiff.sensing.sensors import load_sensors

    try:
        if not hasattr(spec.sensors, "model_dump"):
            load_sensors(spec.sensors)
        if spec.estimator is not None:
            estimator(spec.estimator)
    except EvdiffInputError:
        raise
    except (ValueError, OSError) as exc:  # one clear line, whoever raised it
        raise EvdiffInputError(f"sensing: {exc}") from None


@njit(inline="always")
def _no_estimate(ep, es, meas):
    """No estimator: the true side slip and speed stay in the measurement."""


@functools.cache
def _kernel(sense, estimate):
    @njit
    def sensing(sp, ss, ep, es, meas):
        """The sensors, then the estimator, on the measurement of one sample (the speed over
        ground, which only a GNSS receiver reads, is formed here, not in every run)."""
        meas[M_SOG] = math.sqrt(meas[M_VX] * meas[M_VX] + meas[M_VY] * meas[M_VY])
        sense(sp, ss, meas)
        estimate(ep, es, meas)

    return sensing


def build(spec: SensingSpec | None, vehicle, ts: float, vx0: float) -> Sensing:
    """The run's :class:`~evdiff.simulation.loop.Sensing` (fresh sensor and estimator
    states) for ``spec`` (None: none, the controller sees the truth)."""
    if spec is None:
        return NO_SENSING
    from evdiff.sensing import sensors as S
    from evdiff.sensing.estimators.registry import estimator

    sensors = spec.sensors if hasattr(spec.sensors, "model_dump") else S.load_sensors(spec.sensors)
    sp = S.pack(sensors, ts)
    ss = S.initial_state(sp)
    if spec.estimator is None:
        est, ep, es = _no_estimate, np.zeros(1), np.zeros(1)
    else:
        module = estimator(spec.estimator)
        ep = module.pack(vehicle, ts, module.Settings())
        es = module.initial_state(ep, vx0)
        est = module.estimate
    return Sensing(_kernel(S.sense, est), sp, ss, ep, es)
