"""The Ackermann differential (E1): each rear wheel tracks its slip-free Ackermann speed
with a PI loop and anti-windup."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from evdiff._jit import njit
from evdiff.controllers import slip_limit, speed
from evdiff.controllers.base import COMMON, COMMON_STATE, K_FIRST, P_TS, BuiltinController, Section
from evdiff.layout import Layout, Row
from evdiff.models.layout import C_RL, C_RR, M_DELTA, M_VX_TARGET, M_W3, M_W4, V_DR, V_LF, V_LR, V_REGEN, V_RW
from evdiff.models.vehicle import motor_torque_limit


class AckermannGains(Section):
    """Per-wheel PI loops on (w* - w), E1."""

    kp_Nms_per_rad: float
    ki_Nm_per_rad: float
    speed_source: Literal["demanded", "measured"] = Field(description="which speed feeds vr in E1")


SECTION = "ackermann"
OWN = Layout("Ackermann gains", [
    Row("kp_Nms_per_rad", "N m s/rad", "proportional gain of each wheel loop"),
    Row("ki_Nm_per_rad", "N m/rad", "integral gain of each wheel loop"),
    Row("speed_source", "choice", "0 'demanded': vr = vx*; 1 'measured': the rear-axle speed"),
])
KP, KI, SRC = OWN["kp_Nms_per_rad"], OWN["ki_Nm_per_rad"], OWN["speed_source"]
PARAMS = Layout.join("Ackermann parameters", [
    ("", COMMON), (speed.SECTION, speed.PARAMS), (slip_limit.SECTION, slip_limit.PARAMS), (SECTION, OWN)])
P_SPEED, P_SLIP, P_OWN = (PARAMS.offset(b) for b in (speed.SECTION, slip_limit.SECTION, SECTION))

STATE = Layout.join("Ackermann state", [
    ("", COMMON_STATE), (speed.SECTION, speed.STATE),
    (SECTION, Layout("wheel loops", [Row("integral_rl_rad", "rad", "integral of w*_L - w_L"),
                                     Row("integral_rr_rad", "rad", "integral of w*_R - w_R")]))])
S_SPEED = STATE.offset(speed.SECTION)
K_IL, K_IR = STATE["ackermann.integral_rl_rad"], STATE["ackermann.integral_rr_rad"]


@njit
def step(cp, cs, vp, meas, cmd):
    """w_L,R = (vr/R)(1 -/+ dr tan(delta)/(2 l)) tracked by a PI loop per wheel (E1).

    speed source 0 ('demanded'): vr = vx*, the wheel loops also hold the speed and give the
    whole torque (the speed unit is not added: its integrator would fight theirs).
    Source 1 ('measured'): vr = R (w3 + w4)/2, the measured rear-axle speed, so the two
    targets straddle the wheels' own mean: the loops act only on the left/right difference
    and the speed unit gives T_base."""
    ts = cp[P_TS]
    rw = vp[V_RW]
    k = vp[V_DR] * math.tan(meas[M_DELTA]) / (2.0 * (vp[V_LF] + vp[V_LR]))
    if cp[P_OWN + SRC] == 0.0:
        vr = meas[M_VX_TARGET]
        t_base = 0.0
    else:
        vr = 0.5 * rw * (meas[M_W3] + meas[M_W4])
        t_base = speed.base_torque(cp, P_SPEED, cs, S_SPEED, cs[K_FIRST] != 0.0, ts, vp, meas)
    e_l = vr / rw * (1.0 - k) - meas[M_W4]
    e_r = vr / rw * (1.0 + k) - meas[M_W3]
    lim_l = motor_torque_limit(vp, meas[M_W4])
    lim_r = motor_torque_limit(vp, meas[M_W3])
    kp, ki = cp[P_OWN + KP], cp[P_OWN + KI]
    il = cs[K_IL] + e_l * ts
    ir = cs[K_IR] + e_r * ts
    t_l = t_base + kp * e_l + ki * il
    t_r = t_base + kp * e_r + ki * ir
    # anti-windup: no integration while saturated in the direction of the error
    if (t_l > lim_l and e_l > 0.0) or (t_l < -lim_l and e_l < 0.0):
        il = cs[K_IL]
        t_l = t_base + kp * e_l + ki * il
    if (t_r > lim_r and e_r > 0.0) or (t_r < -lim_r and e_r < 0.0):
        ir = cs[K_IR]
        t_r = t_base + kp * e_r + ki * ir
    cs[K_IL] = il
    cs[K_IR] = ir
    t_l = min(max(t_l, -lim_l), lim_l)
    t_r = min(max(t_r, -lim_r), lim_r)
    if vp[V_REGEN] == 0.0:
        t_l = max(t_l, 0.0)
        t_r = max(t_r, 0.0)
    cmd[C_RL] = t_l
    cmd[C_RR] = t_r
    slip_limit.apply(cp, P_SLIP, vp, meas, cmd)
    cs[K_FIRST] = 0.0


class Ackermann(BuiltinController):
    """Each rear wheel tracks its slip-free Ackermann speed (E1) with a PI loop."""

    name = "ackermann"
    PARAMS, STATE = PARAMS, STATE
    SECTIONS = {SECTION: AckermannGains, speed.SECTION: speed.SpeedUnit, slip_limit.SECTION: slip_limit.SlipLimit}
    kernel = staticmethod(step)

    def initial_state(self, trim_torque_Nm):
        out = speed.initial_state(speed.SECTION, self.cp[P_SPEED + speed.KI], trim_torque_Nm)
        ki = self.cp[P_OWN + KI]
        if self.cp[P_OWN + SRC] == 0.0 and ki != 0.0:  # the wheel loops hold the speed: trim them
            out.update({"ackermann.integral_rl_rad": trim_torque_Nm / ki,
                        "ackermann.integral_rr_rad": trim_torque_Nm / ki})
        return out
