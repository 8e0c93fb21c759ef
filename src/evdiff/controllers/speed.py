"""The speed unit every built-in method shares (docs/controllers.md): a PID from the
speed error vx* - vx to the base torque of each driven wheel, with anti-windup by
conditional integration against the motor limit (the tightest driven wheel's); off while
the driver brakes or coasts."""

from __future__ import annotations

from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import plausible
from evdiff.controllers.base import Section
from evdiff.layout import Layout, Row
from evdiff.models.layout import M_BRAKE, M_RELEASED, M_VX, M_VX_TARGET, M_W1
from evdiff.models.vehicle import drive_limit_per_wheel


class SpeedUnit(Section):
    """PID from (vx* - vx) to the base torque of each driven wheel. The gains are >= 0 (a
    negative one drives the car away from its target speed). Plausible: kp up to 1e6
    N m s/m (the closed-loop speed time constant m R / (2 kp) of a 10 t truck on 0.5 m
    wheels is then 2.5 ms, a few 1 kHz samples: a stiffer loop cannot be sampled), ki up
    to 1e7 N m/m, kd up to 1e4 N m s^2/m (fsae-ev: 200, 400, 0)."""

    kp_Nm_per_mps: float = Field(ge=0, json_schema_extra=plausible(0.0, 1e6), description="proportional gain, per wheel")
    ki_Nm_per_m: float = Field(ge=0, json_schema_extra=plausible(0.0, 1e7), description="integral gain, per wheel")
    kd_Nms2_per_m: float = Field(default=0.0, ge=0, json_schema_extra=plausible(0.0, 1e4),
                                 description="derivative gain, per wheel")


SECTION = "speed"

PARAMS = Layout("speed unit", [
    Row("kp_Nm_per_mps", "N m s/m", "proportional gain, per wheel"),
    Row("ki_Nm_per_m", "N m/m", "integral gain, per wheel"),
    Row("kd_Nms2_per_m", "N m s^2/m", "derivative gain, per wheel"),
])
KP, KI, KD = PARAMS["kp_Nm_per_mps"], PARAMS["ki_Nm_per_m"], PARAMS["kd_Nms2_per_m"]

STATE = Layout("speed unit state", [
    Row("integral_m", "m", "integral of the speed error"),
    Row("error_prev_mps", "m/s", "speed error at the previous sample"),
])
K_I, K_EPREV = STATE["integral_m"], STATE["error_prev_mps"]


def initial_state(prefix: str, settings_ki: float, trim_torque_Nm: float) -> dict[str, float]:
    """The integrator trimmed to ``trim_torque_Nm`` per wheel (the torque that holds the
    initial speed), so straight running starts in equilibrium."""
    return {f"{prefix}.integral_m": trim_torque_Nm / settings_ki} if settings_ki != 0.0 else {}


@njit(inline="always")
def base_torque(cp, p0, cs, s0, first, ts, vp, meas):
    """Base torque of each driven wheel (N m). ``p0``/``s0``: where this block starts in the
    controller's parameter and state vectors; ``first``: the run's first sample. While the
    driver brakes or has released the throttle (coasting), the drive is off (no torque, the
    integrator held): the speed unit stands for the driver's right foot, which is on the
    brake pedal or off the throttle then."""
    if meas[M_BRAKE] > 0.0 or meas[M_RELEASED] != 0.0:
        cs[s0 + K_EPREV] = meas[M_VX_TARGET] - meas[M_VX]
        return 0.0
    e = meas[M_VX_TARGET] - meas[M_VX]
    de = 0.0 if first else (e - cs[s0 + K_EPREV]) / ts
    cs[s0 + K_EPREV] = e
    lim = drive_limit_per_wheel(vp, meas, M_W1)
    i_new = cs[s0 + K_I] + e * ts
    t = cp[p0 + KP] * e + cp[p0 + KI] * i_new + cp[p0 + KD] * de
    if (t > lim and e > 0.0) or (t < -lim and e < 0.0):
        i_new = cs[s0 + K_I]  # saturated and the error would wind it further: hold
        t = cp[p0 + KP] * e + cp[p0 + KI] * i_new + cp[p0 + KD] * de
    cs[s0 + K_I] = i_new
    return min(max(t, -lim), lim)
