"""What every torque-vectoring kernel does with its torque difference (written once):
the low-speed hand-over to an open differential, the bound |dT| <= dT_max, the speed
unit's base torque and both shared out over the motors (:func:`~evdiff.controllers.split.split`),
the wheel-slip limiter, and the anti-windup of an integrator whose dT the motors cannot give
(docs/controllers.md). The controllers differ only in how they make dT."""

from __future__ import annotations

from evdiff._jit import njit
from evdiff.controllers import slip_limit, speed
from evdiff.controllers.base import K_FIRST, P_TS
from evdiff.controllers.split import split


@njit(inline="always")
def handover(vx, v_h, width):
    """1 above v_h + width, 0 below v_h, linear in between: below the hand-over speed the
    linear model degenerates (Z2 -> 0), so the unit fades to an open differential."""
    return min(max((vx - v_h) / width, 0.0), 1.0)


@njit(inline="always")
def command(cp, cs, vp, meas, cmd, p_speed, s_speed, p_slip, first, dt_cmd, dt_max, front_share):
    """The motors' commands for the torque difference ``dt_cmd`` (N m, rear-track terms):
    bounded to +/- ``dt_max``, with the speed unit's base torque (its block at ``p_speed`` /
    ``s_speed``), shared out with ``front_share`` of it on the front axle, then the slip
    limiter (block ``p_slip``); clears the first-sample flag. Returns (dT asked within its
    bound, dT the motors achieve)."""
    dt_cmd = min(max(dt_cmd, -dt_max), dt_max)
    t_base = speed.base_torque(cp, p_speed, cs, s_speed, first, cp[P_TS], vp, meas)
    achieved = split(vp, meas, t_base, dt_cmd, front_share, cmd)
    slip_limit.apply(cp, p_slip, vp, meas, cmd)
    cs[K_FIRST] = 0.0
    return dt_cmd, achieved


@njit(inline="always")
def kept_integral(i_new, i_old, push, dt_cmd, achieved, fade):
    """The integrator's next value: held at ``i_old`` while the motors cannot give the asked
    difference and integrating (``push``: the direction in which it moves dT) would ask for
    more of it; 0 while handed over (an open differential: hand back in from zero)."""
    if abs(achieved) < abs(dt_cmd) - 1e-9 and push * dt_cmd > 0.0:
        i_new = i_old
    if fade == 0.0:
        i_new = 0.0
    return i_new


class SpeedTrimmed:
    """Mixin of a controller with the speed unit: its integrator trimmed at the start to the
    torque that holds the initial speed."""

    def initial_state(self, trim_torque_Nm):
        ki = self.cp[self.PARAMS.offset(speed.SECTION) + speed.KI]
        return speed.initial_state(speed.SECTION, ki, trim_torque_Nm)
