"""Sharing a base torque and a torque difference between the two rear motors."""

from __future__ import annotations

from evdiff._jit import njit
from evdiff.models.layout import C_RL, C_RR, M_W3, M_W4, V_REGEN
from evdiff.models.vehicle import motor_torque_limit


@njit(inline="always")
def split(vp, meas, t_base, dt, cmd):
    """T_R = T_base + dT/2, T_L = T_base - dT/2, each saturated at its motor's limit (and
    not negative if the motors cannot regenerate). Returns the torque difference achieved."""
    lim_r = motor_torque_limit(vp, meas[M_W3])
    lim_l = motor_torque_limit(vp, meas[M_W4])
    t_r = min(max(t_base + 0.5 * dt, -lim_r), lim_r)
    t_l = min(max(t_base - 0.5 * dt, -lim_l), lim_l)
    if vp[V_REGEN] == 0.0:
        t_r = max(t_r, 0.0)
        t_l = max(t_l, 0.0)
    cmd[C_RL] = t_l
    cmd[C_RR] = t_r
    return t_r - t_l
