"""The optional wheel-slip limiter (traction control and ABS on each motor; not in the
paper), which any built-in method applies after its own step."""

from __future__ import annotations

import math

from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import plausible
from evdiff.controllers.base import Section
from evdiff.layout import Layout, Row
from evdiff.models.layout import (
    AXLE_DIFF, AXLE_UNDRIVEN, AXLE_WHEELS, C_TM, M_DELTA, M_R, M_VX, M_VY, M_W1, MOT_FRONT, V_AXDRIVE, V_DF, V_DR,
    V_LF, V_RW,
)


class SlipLimit(Section):
    """Optional wheel-slip limiter on every motor, for every method (not in the paper).

    Each sample, the slip ratio of a driven wheel is measured from its speed and its
    wheel-centre speed (rear: vx -/+ (dr/2) r; front: the same along the steer); when a
    torque pushes the slip beyond ``slip_ratio`` (driving) or below ``-slip_ratio``
    (braking), the torque fades linearly to zero over the next ``fade_width`` of slip. An
    axle motor fades by the worse of its two wheels.

    Plausible: a slip ratio of 0.01 to 0.5 (tyres peak at 0.05-0.2; a limit at 0.5 lets the
    wheel spin or lock), a fade of 0.005 to 0.5 (narrower is a switch the sampling makes
    chatter)."""

    enabled: bool = Field(default=False, description="off: the paper's controllers have no slip limit")
    slip_ratio: float = Field(default=0.1, gt=0, lt=1, json_schema_extra=plausible(0.01, 0.5),
                              description="|slip| where the fade starts")
    fade_width: float = Field(default=0.05, gt=0, lt=1, json_schema_extra=plausible(0.005, 0.5),
                              description="slip over which the torque fades to 0")


SECTION = "slip_limit"

PARAMS = Layout("wheel-slip limiter", [
    Row("enabled", "flag", "1: the limiter acts"),
    Row("slip_ratio", "-", "|slip| where the fade starts"),
    Row("fade_width", "-", "slip over which the torque fades to zero"),
])
ON, KAPPA, WIDTH = PARAMS["enabled"], PARAMS["slip_ratio"], PARAMS["fade_width"]


@njit(inline="always")
def _fade(cp, p0, rw, torque, omega, v_wheel):
    """Factor in [0, 1] on a wheel's torque from its measured slip."""
    kappa = (rw * omega - v_wheel) / max(abs(v_wheel), 1.0)
    push = kappa if torque > 0.0 else -kappa  # slip in the direction the torque drives it
    return min(max(1.0 - (push - cp[p0 + KAPPA]) / cp[p0 + WIDTH], 0.0), 1.0)


@njit(inline="always")
def _centre_speeds(vp, meas, a):
    """Speeds of the (left, right) wheel centres of axle ``a`` along the wheels: rear
    vx -/+ (dr/2) r; front the same components along the steer delta (both fronts at delta)."""
    if a == 1:
        half = 0.5 * vp[V_DR] * meas[M_R]
        return meas[M_VX] - half, meas[M_VX] + half
    half = 0.5 * vp[V_DF] * meas[M_R]
    c, s = math.cos(meas[M_DELTA]), math.sin(meas[M_DELTA])
    lateral = (meas[M_VY] + vp[V_LF] * meas[M_R]) * s
    return (meas[M_VX] - half) * c + lateral, (meas[M_VX] + half) * c + lateral


@njit(inline="always")
def apply(cp, p0, vp, meas, cmd):
    """If on, fade each motor torque that drives its wheel's slip beyond the limit."""
    if cp[p0 + ON] == 0.0:
        return
    rw = vp[V_RW]
    for a in range(2):
        drive = vp[V_AXDRIVE + a]
        if drive == AXLE_UNDRIVEN:
            continue
        left, right = AXLE_WHEELS[a]
        v_l, v_r = _centre_speeds(vp, meas, a)
        if drive == AXLE_DIFF:
            m = MOT_FRONT + a
            t = cmd[C_TM + m]
            cmd[C_TM + m] = t * min(_fade(cp, p0, rw, t, meas[M_W1 + left], v_l),
                                    _fade(cp, p0, rw, t, meas[M_W1 + right], v_r))
            continue
        cmd[C_TM + left] *= _fade(cp, p0, rw, cmd[C_TM + left], meas[M_W1 + left], v_l)
        cmd[C_TM + right] *= _fade(cp, p0, rw, cmd[C_TM + right], meas[M_W1 + right], v_r)
