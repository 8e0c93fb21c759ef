"""Steering inputs of the scenarios as a compiled function of time (the simulator samples
it every controller period, zero-order hold)."""

from __future__ import annotations

import math

from evdiff._jit import njit
from evdiff._tables import interp_clamped

STEP, SINE, TABLE = 0, 1, 2

P_KIND, P_AMP, P_ONSET, P_RAMP, P_FREQ, P_NTAB = 0, 1, 2, 3, 4, 5
P_TAB = 6  # then NTAB times, then NTAB steer angles
N_SPARAM_FIXED = 6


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
    return interp_clamped(sp, P_TAB, int(sp[P_NTAB]), t, 1)
