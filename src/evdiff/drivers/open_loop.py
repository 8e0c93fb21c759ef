"""The open-loop driver: the scenario's steer as a function of time (step, sine or table),
its target speed (constant, or a profile over time: accelerate, coast, brake), its brake
demand (a profile over time) and its throttle (released from the scenario's
``coast_from_s`` on), sampled every controller period with zero-order hold. It does not
look at the car; a path-following driver does (its own module)."""

from __future__ import annotations

import math

import numpy as np

from evdiff._jit import njit
from evdiff._tables import interp_clamped
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import D_BRAKE, D_RELEASED, D_STEER, D_VX_TARGET

NAME = "open-loop"
COASTS = True
"""This driver can release the throttle (a scenario's ``coast_from_s``); a driver without
``COASTS`` refuses such a scenario."""
KINDS = ("step", "sine", "table")
STEP, SINE, TABLE = range(len(KINDS))

PARAMS = Layout("open-loop driver", [
    Row("kind", "choice", "0 step, 1 sine, 2 table"),
    Row("amplitude_rad", "rad", "step height or sine amplitude"),
    Row("onset_s", "s", "when the steer starts"),
    Row("ramp_s", "s", "a step reaches its height over this time"),
    Row("frequency_Hz", "Hz", "sine frequency"),
    Row("speed_mps", "m/s", "target speed without a speed profile"),
    Row("table_n", "-", "rows of the steer table"),
    Row("table_at", "-", "where the steer table starts"),
    Row("speed_n", "-", "rows of the speed profile (0: constant speed_mps)"),
    Row("speed_at", "-", "where the speed profile starts"),
    Row("brake_n", "-", "rows of the brake profile (0: no braking)"),
    Row("brake_at", "-", "where the brake profile starts"),
    Row("coast_from_s", "s", "from this time the throttle is released (the scenario's coast_from_s; -1: never)"),
], table=(
    Table("table_n", (Row("times_s", "s", "table time"), Row("steer_rad", "rad", "steer at that time")), "table_at"),
    Table("speed_n", (Row("speed_times_s", "s", "profile time"), Row("target_mps", "m/s", "target speed")), "speed_at"),
    Table("brake_n", (Row("brake_times_s", "s", "profile time"), Row("demand", "-", "brake demand 0-1")), "brake_at"),
))
P_KIND, P_AMP, P_ONSET, P_RAMP, P_FREQ, P_SPEED = (PARAMS[n] for n in (
    "kind", "amplitude_rad", "onset_s", "ramp_s", "frequency_Hz", "speed_mps"))
P_NTAB, P_TAB, P_NSPEED, P_SPEED_AT, P_NBRAKE, P_BRAKE_AT = (PARAMS[n] for n in (
    "table_n", "table_at", "speed_n", "speed_at", "brake_n", "brake_at"))
P_COAST = PARAMS["coast_from_s"]
NEVER = -1.0
"""``coast_from_s`` of a scenario that holds its speed throughout."""
VALUE_COLUMN = 1


@njit
def steer_angle(sp, t):
    """Front-wheel steer angle (rad) at time ``t`` (s)."""
    kind = int(sp[P_KIND])
    t0 = sp[P_ONSET]
    if kind == STEP:
        if t < t0:
            return 0.0
        ramp = sp[P_RAMP]
        if ramp > 0.0 and t < t0 + ramp:
            return sp[P_AMP] * (t - t0) / ramp
        return sp[P_AMP]
    if kind == SINE:
        if t < t0:
            return 0.0
        return sp[P_AMP] * math.sin(2.0 * math.pi * sp[P_FREQ] * (t - t0))
    # TABLE: linear interpolation, held at the ends
    return interp_clamped(sp, int(sp[P_TAB]), int(sp[P_NTAB]), t, VALUE_COLUMN)


@njit(inline="always")
def longitudinal(sp, b, t, drv):
    """Target speed, brake demand and throttle at time ``t`` from this driver's vector
    packed at ``sp[b:]``: the speed profile (or the constant speed), the brake profile and
    the release of the throttle from ``coast_from_s`` on. A closed-loop driver that steers
    by itself shares this part."""
    n = int(sp[b + P_NSPEED])
    drv[D_VX_TARGET] = sp[b + P_SPEED] if n == 0 else interp_clamped(sp, b + int(sp[b + P_SPEED_AT]), n, t,
                                                                      VALUE_COLUMN)
    n = int(sp[b + P_NBRAKE])
    drv[D_BRAKE] = 0.0 if n == 0 else interp_clamped(sp, b + int(sp[b + P_BRAKE_AT]), n, t, VALUE_COLUMN)
    coast = sp[b + P_COAST]
    drv[D_RELEASED] = 1.0 if coast >= 0.0 and t >= coast else 0.0


@njit
def drive(sp, x, t, drv):
    """Steer, target speed, brake demand and throttle at time ``t`` (``x``, the state, is
    not read)."""
    drv[D_STEER] = steer_angle(sp, t)
    longitudinal(sp, 0, t, drv)


def pack(scenario, vehicle=None) -> np.ndarray:
    """The parameter vector of a :class:`~evdiff.scenarios.Scenario` for :func:`drive`
    (``vehicle`` is not read)."""
    tables = {}
    if scenario.kind == "table":
        tables["table_n"] = np.column_stack([scenario.times_s, scenario.steer_rad])
    if scenario.speed_profile is not None:
        tables["speed_n"] = np.column_stack([scenario.speed_profile.times_s, scenario.speed_profile.speed_mps])
    if scenario.brake_profile is not None:
        tables["brake_n"] = np.column_stack([scenario.brake_profile.times_s, scenario.brake_profile.demand])
    return PARAMS.pack({"kind": KINDS.index(scenario.kind), "amplitude_rad": scenario.amplitude_rad,
                        "onset_s": scenario.onset_s, "ramp_s": scenario.ramp_s,
                        "frequency_Hz": scenario.frequency_Hz, "speed_mps": scenario.speed_mps,
                        "coast_from_s": NEVER if scenario.coast_from_s is None else scenario.coast_from_s}, tables)
