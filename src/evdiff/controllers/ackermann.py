"""The Ackermann differential (E1): each driven wheel tracks its slip-free Ackermann speed
with a PI loop and anti-windup (E1 is the rear wheels'; a front wheel's target follows
from the same turn centre, docs/controllers.md)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import plausible
from evdiff.controllers import slip_limit, speed
from evdiff.controllers.base import COMMON, COMMON_STATE, K_FIRST, P_TS, BuiltinController, Section
from evdiff.errors import EvdiffInputError
from evdiff.layout import WHEELS, Layout, Row, per_wheel
from evdiff.models.layout import (
    C_TM, M_BRAKE, M_DELTA, M_RELEASED, M_VX, M_VX_TARGET, M_W1, V_DF, V_DR, V_LF, V_LR, V_MPRES, V_MREGEN, V_RW,
)
from evdiff.models.vehicle import motor_torque_limit


class AckermannGains(Section):
    """Per-wheel PI loops on (w* - w), E1. The gains are >= 0 (a negative one is positive
    feedback on the wheel speed). Plausible up to 1e5 N m s/rad and 1e6 N m/rad: the tyre's
    own speed stiffness Kx R^2 / vx is ~125 N m s/rad for fsae-ev at 15 m/s and a few
    thousand for a truck wheel, and a wheel loop far stiffer than its tyre fights it."""

    kp_Nms_per_rad: float = Field(ge=0, json_schema_extra=plausible(0.0, 1e5),
                                  description="proportional gain of each wheel loop")
    ki_Nm_per_rad: float = Field(ge=0, json_schema_extra=plausible(0.0, 1e6),
                                 description="integral gain of each wheel loop")
    speed_source: Literal["demanded", "measured"] = Field(description="which speed feeds vr in E1")


SECTION = "ackermann"
OWN = Layout("Ackermann gains", [
    Row("kp_Nms_per_rad", "N m s/rad", "proportional gain of each wheel loop"),
    Row("ki_Nm_per_rad", "N m/rad", "integral gain of each wheel loop"),
    Row("speed_source", "choice", "0 'demanded': vr = vx*; 1 'measured': the rear-axle centre's ground speed vx"),
])
KP, KI, SRC = OWN["kp_Nms_per_rad"], OWN["ki_Nm_per_rad"], OWN["speed_source"]
PARAMS = Layout.join("Ackermann parameters", [
    ("", COMMON), (speed.SECTION, speed.PARAMS), (slip_limit.SECTION, slip_limit.PARAMS), (SECTION, OWN)])
P_SPEED, P_SLIP, P_OWN = (PARAMS.offset(b) for b in (speed.SECTION, slip_limit.SECTION, SECTION))

STATE = Layout.join("Ackermann state", [
    ("", COMMON_STATE), (speed.SECTION, speed.STATE),
    (SECTION, Layout("wheel loops", per_wheel("integral_{w}_rad", "rad", "integral of w*_i - w_i")))])
S_SPEED = STATE.offset(speed.SECTION)
K_I = STATE.wheels("ackermann.integral_{w}_rad")


@njit(inline="always")
def _target_factor(vp, i, t):
    """w*_i R / vr: the slip-free speed of wheel ``i`` in a turn of steer tan(delta) = ``t``
    about the rear-axle line, per unit of the rear-axle-centre speed: rear wheels
    1 -/+ dr t / (2 l) (E1); front wheels, on the longer radius to the turn centre,
    sqrt(t^2 + (1 -/+ df t / (2 l))^2)."""
    l = vp[V_LF] + vp[V_LR]
    if i >= 2:
        k = vp[V_DR] * t / (2.0 * l)
        return 1.0 + k if i == 2 else 1.0 - k
    k = vp[V_DF] * t / (2.0 * l)
    q = 1.0 - k if i == 0 else 1.0 + k
    return math.sqrt(t * t + q * q)


@njit
def step(cp, cs, vp, meas, cmd):
    """Every driven wheel tracks its slip-free Ackermann speed (E1, extended to the fronts)
    with a PI loop per wheel and anti-windup.

    speed source 0 ('demanded'): vr = vx*, the wheel loops also hold the speed and give the
    whole torque (the speed unit is not added: its integrator would fight theirs).
    Source 1 ('measured'): vr = vx, the measured ground speed of the rear-axle centre along
    the car (E1; the rear-axle centre's forward velocity is the mass centre's, vx - y r with
    y = 0), so the targets are the slip-free speeds and the loops act on the wheels' drive
    slip as well as on their difference; the speed unit gives T_base."""
    ts = cp[P_TS]
    rw = vp[V_RW]
    # the driver brakes or coasts (throttle released): the drive is off, the wheel loops
    # hold their integrals (their torque is the drive itself: with either speed source a
    # loop on a free-rolling wheel would push against its rolling resistance)
    if meas[M_BRAKE] > 0.0 or meas[M_RELEASED] != 0.0:
        for i in range(4):
            cmd[C_TM + i] = 0.0
        cs[K_FIRST] = 0.0
        return
    t = math.tan(meas[M_DELTA])
    if cp[P_OWN + SRC] == 0.0:
        vr = meas[M_VX_TARGET]
        t_base = 0.0
    else:
        vr = meas[M_VX]  # not R (w3 + w4)/2: that carries the drive slip (docs/controllers.md section 4)
        t_base = speed.base_torque(cp, P_SPEED, cs, S_SPEED, cs[K_FIRST] != 0.0, ts, vp, meas)
    kp, ki = cp[P_OWN + KP], cp[P_OWN + KI]
    for i in range(4):
        if vp[V_MPRES + i] == 0.0:
            continue
        e = vr / rw * _target_factor(vp, i, t) - meas[M_W1 + i]
        lim = motor_torque_limit(vp, i, meas[M_W1 + i])
        integral = cs[K_I + i] + e * ts
        torque = t_base + kp * e + ki * integral
        # anti-windup: no integration while saturated in the direction of the error
        if (torque > lim and e > 0.0) or (torque < -lim and e < 0.0):
            integral = cs[K_I + i]
            torque = t_base + kp * e + ki * integral
        cs[K_I + i] = integral
        torque = min(max(torque, -lim), lim)
        if vp[V_MREGEN + i] == 0.0:
            torque = max(torque, 0.0)
        cmd[C_TM + i] = torque
    slip_limit.apply(cp, P_SLIP, vp, meas, cmd)
    cs[K_FIRST] = 0.0


class Ackermann(BuiltinController):
    """Every driven wheel tracks its slip-free Ackermann speed (E1) with a PI loop: a motor
    per driven wheel needed."""

    name = "ackermann"
    PARAMS, STATE = PARAMS, STATE
    SECTIONS = {SECTION: AckermannGains, speed.SECTION: speed.SpeedUnit, slip_limit.SECTION: slip_limit.SlipLimit}
    kernel = staticmethod(step)

    def check_vehicle(self, vehicle) -> None:
        axles = [a for a in ("front", "rear") if getattr(vehicle.powertrain.motors, a) is not None]
        if axles:
            raise EvdiffInputError(
                f"ackermann drives each wheel to its own speed, which needs a motor per driven wheel; "
                f"{vehicle.name} drives its {' and '.join(axles)} axle through a differential "
                f"(use equal-torque: the differential shares the torque)")

    def initial_state(self, trim_torque_Nm):
        out = speed.initial_state(speed.SECTION, self.cp[P_SPEED + speed.KI], trim_torque_Nm)
        ki = self.cp[P_OWN + KI]
        if self.cp[P_OWN + SRC] == 0.0 and ki != 0.0:  # the wheel loops hold the speed: trim them
            out.update({f"ackermann.integral_{w}_rad": trim_torque_Nm / ki for w in WHEELS})
        return out
