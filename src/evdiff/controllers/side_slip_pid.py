"""The paper's side-slip PID (E25-E30): a PID on e_beta = beta* - beta with beta* = 0, its
gain scheduled on speed by Z0 R / Z2 from the linear model, an optional feed-forward
dT* = -Z1 R delta / Z2 (E24), anti-windup, and a fade to an open differential below the
hand-over speed. T_R = T_base + dT/2, T_L = T_base - dT/2 on the rear axle; on other
layouts the same yaw moment is shared out over the axles with a motor per wheel
(:func:`evdiff.controllers.split.split`, docs/controllers.md)."""

from __future__ import annotations

import functools

import numpy as np
from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import plausible
from evdiff._tables import interp_clamped
from evdiff.controllers import slip_limit, speed, yaw_moment
from evdiff.controllers.base import COMMON, COMMON_STATE, K_FIRST, P_TS, TorqueVectoring
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import M_BETA, M_DELTA, M_VX


class SideSlipGains(yaw_moment.TailSettings):
    """Side-slip PID (E25-E30), gains per unit of the scheduled plant gain Z0 R / Z2; the
    hand-over, |dT| limit and front share are the shared tail's (yaw_moment.TailSettings).

    Bounds: the gains are >= 0 (a negative one is positive feedback on beta). Plausible
    ranges, for fsae-ev's kp 0.3, ki 3 1/s, kd 0.01 s: kp up to 100 and ki up to 1000 1/s
    (a design time constant 1/ki of 1 ms, one sample at 1 kHz: faster cannot be sampled),
    kd and the D filter up to 1 s (longer than the side-slip transients of ~0.2 s)."""

    kp: float = Field(ge=0, json_schema_extra=plausible(0.0, 100.0),
                      description="proportional gain, dimensionless (times Z0 R/Z2)")
    ki_per_s: float = Field(ge=0, json_schema_extra=plausible(0.0, 1000.0),
                            description="integral gain (1/s), times Z0 R/Z2; 1/ki is the design time constant")
    kd_s: float = Field(ge=0, json_schema_extra=plausible(0.0, 1.0), description="derivative gain (s), times Z0 R/Z2")
    feedforward: bool = Field(description="add the zero-side-slip torque difference dT* (E24)")
    derivative_filter_s: float = Field(ge=0, json_schema_extra=plausible(0.0, 1.0),
                                       description="time constant of the D-term filter")


SECTION = "side_slip"
OWN = Layout("side-slip PID gains", [
    Row("kp", "-", "proportional gain, times Z0 R/Z2"),
    Row("ki_per_s", "1/s", "integral gain, times Z0 R/Z2"),
    Row("kd_s", "s", "derivative gain, times Z0 R/Z2"),
    Row("feedforward", "flag", "1: add dT* (E24)"),
    Row("derivative_filter_s", "s", "D-term filter time constant"),
    *yaw_moment.TAIL,
    Row("schedule_n", "-", "rows of the speed schedule"),
], table=Table("schedule_n", (
    Row("speed_mps", "m/s", "schedule speed"),
    Row("gain_Nm_per_rad", "N m/rad", "Z0 R / Z2 at that speed"),
    Row("feedforward_Nm_per_rad", "N m/rad", "dT* per rad of steer at that speed (E24)"),
)))
KP, KI, KD, FF, TF, NSCHED = (OWN[n] for n in (
    "kp", "ki_per_s", "kd_s", "feedforward", "derivative_filter_s", "schedule_n"))
GAIN_COLUMN, FF_COLUMN = 1, 2

PARAMS = Layout.join("side-slip PID parameters", [
    ("", COMMON), (speed.SECTION, speed.PARAMS), (slip_limit.SECTION, slip_limit.PARAMS), (SECTION, OWN)])
P_SPEED, P_SLIP, P_OWN = (PARAMS.offset(b) for b in (speed.SECTION, slip_limit.SECTION, SECTION))
P_TAIL = P_OWN + yaw_moment.tail_at(OWN)
P_TABLE = PARAMS.size  # the schedule follows the fixed rows

STATE = Layout.join("side-slip PID state", [
    ("", COMMON_STATE), (speed.SECTION, speed.STATE),
    (SECTION, Layout("side-slip unit", [
        Row("integral_rad_s", "rad s", "integral of e_beta"),
        Row("error_prev_rad", "rad", "e_beta at the previous sample"),
        Row("derivative_radps", "rad/s", "filtered derivative of e_beta")]))])
S_SPEED = STATE.offset(speed.SECTION)
K_I, K_EPREV, K_D = (STATE[f"side_slip.{n}"] for n in ("integral_rad_s", "error_prev_rad", "derivative_radps"))


@njit
def step(cp, cs, vp, meas, cmd):
    """One sample of the side-slip PID (see the module docstring)."""
    ts = cp[P_TS]
    n = int(cp[P_OWN + NSCHED])
    vx = meas[M_VX]
    gain = interp_clamped(cp, P_TABLE, n, vx, GAIN_COLUMN)
    e = -meas[M_BETA]
    first = cs[K_FIRST] != 0.0
    # derivative of the error through a first-order filter (time constant TF)
    raw = 0.0 if first else (e - cs[K_EPREV]) / ts
    cs[K_EPREV] = e
    a = ts / (cp[P_OWN + TF] + ts)
    cs[K_D] += a * (raw - cs[K_D])
    i_new = cs[K_I] + e * ts
    ff = 0.0
    if cp[P_OWN + FF] != 0.0:
        ff = interp_clamped(cp, P_TABLE, n, vx, FF_COLUMN) * meas[M_DELTA]
    fade = yaw_moment.fade(cp, P_TAIL, vx)
    dt_cmd = fade * (gain * (cp[P_OWN + KP] * e + cp[P_OWN + KI] * i_new + cp[P_OWN + KD] * cs[K_D]) + ff)
    dt_cmd, achieved = yaw_moment.command(cp, cs, vp, meas, cmd, P_SPEED, S_SPEED, P_SLIP, P_TAIL, first, dt_cmd)
    cs[K_I] = yaw_moment.kept_integral(i_new, cs[K_I], gain * e, dt_cmd, achieved, fade)


class SideSlipPID(yaw_moment.SpeedTrimmed, TorqueVectoring):
    """The paper's controller: PID on the side-slip error, gain scheduled on speed."""

    name = "side-slip-pid"
    PARAMS, STATE = PARAMS, STATE
    SECTIONS = {SECTION: SideSlipGains, speed.SECTION: speed.SpeedUnit, slip_limit.SECTION: slip_limit.SlipLimit}
    kernel = staticmethod(step)


    def table(self, vehicle):
        speeds, gain, ff = _gain_schedule(vehicle)
        return np.column_stack([speeds, gain, ff])


@functools.lru_cache(maxsize=64)
def _gain_schedule(vehicle):
    """The linear model's schedule (Z0 R/Z2 and dT* over speed) of a vehicle, computed once
    per vehicle (~2 ms; a sweep builds many controllers for few vehicles)."""
    from evdiff.models.linear import gain_schedule

    speeds, gain, ff = gain_schedule(vehicle)
    for a in (speeds, gain, ff):
        a.flags.writeable = False
    return speeds, gain, ff
