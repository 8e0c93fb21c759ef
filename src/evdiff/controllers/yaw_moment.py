"""What every torque-vectoring kernel does with its torque difference (written once):
the low-speed hand-over to an open differential, the bound |dT| <= dT_max, the speed
unit's base torque and both shared out over the motors (:func:`~evdiff.controllers.split.split`),
the wheel-slip limiter, and the anti-windup of an integrator whose dT the motors cannot give
(docs/controllers.md). The controllers differ only in how they make dT.

The settings of that tail (hand-over speed and width, the |dT| bound, the front axle's
share) are declared once here, as a settings base (:class:`TailSettings`) and as the rows
(:data:`TAIL`) each controller's own parameter block carries."""

from __future__ import annotations

from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import plausible
from evdiff.controllers import slip_limit, speed
from evdiff.controllers.base import K_FIRST, P_TS, Section
from evdiff.controllers.split import split
from evdiff.layout import Layout, Row


class TailSettings(Section):
    """What every torque-vectoring controller's section holds for the tail above; the
    defaults are the values all of them used (fsae-ev's side_slip section gives the same)."""

    handover_speed_mps: float = Field(
        default=5.0, ge=0, json_schema_extra=plausible(0.0, 30.0),
        description="below this, fade to an open differential: as vx -> 0 the linear model degenerates "
                    "(Z2 -> 0), its gains and dT* explode, and a yaw moment does little at walking pace. "
                    "Plausible up to 30 m/s: above it the controller is off in every test of the paper")
    handover_width_mps: float = Field(
        default=2.0, gt=0, json_schema_extra=plausible(0.01, 30.0),
        description="width of the linear fade (5-7 m/s by default: no torque step at the switch); under "
                    "0.01 m/s the fade is a step, over 30 m/s it never completes")
    max_torque_difference_Nm: float = Field(
        default=1000.0, gt=0, json_schema_extra=plausible(1.0, 1e5),
        description="|dT| limit: twice fsae-ev's motor cap, so the motors' own limits bind first. Plausible "
                    "1 N m to 1e5 N m: five times the largest plausible motor cap (2e4 N m), so N mm or kN m "
                    "written as N m is caught")
    yaw_moment_front_share: float = Field(
        default=0.5, ge=0, le=1,
        description="on a car with a motor per wheel on both axles, the front axle's share of the yaw moment "
                    "(0.5: each axle's tyres carry half of what the torque difference asks)")


TAIL = Layout("torque-vectoring tail", [
    Row("handover_speed_mps", "m/s", "below this, an open differential"),
    Row("handover_width_mps", "m/s", "width of the fade"),
    Row("max_torque_difference_Nm", "N m", "|dT| limit"),
    Row("yaw_moment_front_share", "-", "front axle's share of the yaw moment, both axles vectoring"),
])
T_VH, T_VW, T_DTMAX, T_FRONT = (TAIL[n] for n in TAIL.names)
assert set(TAIL.names) == set(TailSettings.model_fields)


def tail_at(own: Layout) -> int:
    """Where the :data:`TAIL` rows start in a controller's own block ``own`` (checked: they
    are there, consecutive and in order, so the kernels can read them from that offset)."""
    first = own[TAIL.names[0]]
    if any(own[n] != first + i for i, n in enumerate(TAIL.names)):
        raise ValueError(f"layout '{own.title}': the torque-vectoring tail's rows are not consecutive")
    return first


@njit(inline="always")
def handover(vx, v_h, width):
    """1 above v_h + width, 0 below v_h, linear in between: below the hand-over speed the
    linear model degenerates (Z2 -> 0), so the unit fades to an open differential."""
    return min(max((vx - v_h) / width, 0.0), 1.0)


@njit(inline="always")
def fade(cp, p_tail, vx):
    """:func:`handover` with the settings of the :data:`TAIL` rows at ``p_tail``."""
    return handover(vx, cp[p_tail + T_VH], cp[p_tail + T_VW])


@njit(inline="always")
def command(cp, cs, vp, meas, cmd, p_speed, s_speed, p_slip, p_tail, first, dt_cmd):
    """The motors' commands for the torque difference ``dt_cmd`` (N m, rear-track terms):
    bounded to +/- the |dT| limit of the :data:`TAIL` rows at ``p_tail``, with the speed
    unit's base torque (its block at ``p_speed`` / ``s_speed``), shared out with the tail's
    front share of it on the front axle, then the slip limiter (block ``p_slip``); clears
    the first-sample flag. Returns (dT asked within its bound, dT the motors achieve)."""
    dt_max = cp[p_tail + T_DTMAX]
    dt_cmd = min(max(dt_cmd, -dt_max), dt_max)
    t_base = speed.base_torque(cp, p_speed, cs, s_speed, first, cp[P_TS], vp, meas)
    achieved = split(vp, meas, t_base, dt_cmd, cp[p_tail + T_FRONT], cmd)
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
