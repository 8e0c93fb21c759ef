"""The scenario as the driver of the closed loop: steering as a compiled function of time
and the target speed (the loop samples it every controller period, zero-order hold)."""

from __future__ import annotations

import math

from evdiff._jit import njit
from evdiff._tables import interp_clamped
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import D_STEER, D_VX_TARGET

KINDS = ("step", "sine", "table")
STEP, SINE, TABLE = range(len(KINDS))

PARAMS = Layout("scenario", [
    Row("kind", "choice", "0 step, 1 sine, 2 table"),
    Row("amplitude_rad", "rad", "step height or sine amplitude"),
    Row("onset_s", "s", "when the steer starts"),
    Row("ramp_s", "s", "a step reaches its height over this time"),
    Row("frequency_Hz", "Hz", "sine frequency"),
    Row("speed_mps", "m/s", "target speed the speed unit holds"),
    Row("table_n", "-", "rows of the steer table"),
], table=Table("table_n", (Row("times_s", "s", "table time"), Row("steer_rad", "rad", "steer at that time"))))
P_KIND, P_AMP, P_ONSET, P_RAMP, P_FREQ, P_SPEED, P_NTAB = (PARAMS[r.name] for r in PARAMS)
P_TAB = PARAMS.size  # the table follows the fixed rows
STEER_COLUMN = 1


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
    return interp_clamped(sp, P_TAB, int(sp[P_NTAB]), t, STEER_COLUMN)


@njit
def drive(sp, x, t, drv):
    """The driver of a scenario: open-loop steer of time and a constant target speed
    (``x``, the state, is there for drivers that look at the car)."""
    drv[D_STEER] = steer_angle(sp, t)
    drv[D_VX_TARGET] = sp[P_SPEED]
