"""Sharing a base torque and a torque difference out over the car's motors."""

from __future__ import annotations

from evdiff._jit import njit
from evdiff.models.layout import (
    AXLE_DIFF, AXLE_UNDRIVEN, AXLE_WHEELS, C_TM, M_W1, MOT_FRONT, V_AXDRIVE, V_MREGEN, V_REAR_PER_TRACK,
    V_TRACK_PER_REAR,
)
from evdiff.models.vehicle import motor_speed, motor_torque_limit, vector_share


@njit(inline="always")
def _within(vp, m, t, omega):
    """``t`` within motor ``m``'s limit at ``omega``, and not negative if it cannot regenerate."""
    lim = motor_torque_limit(vp, m, omega)
    t = min(max(t, -lim), lim)
    if vp[V_MREGEN + m] == 0.0:
        t = max(t, 0.0)
    return t


@njit(inline="always")
def split(vp, meas, t_base, dt, front_share, cmd):
    """Every motor's torque: ``t_base`` per driven wheel (an axle motor gets two wheels'
    worth), and the torque difference ``dt``, right minus left as across the rear track
    (the yaw moment dt dr / (2 R)), shared out over the axles with a motor per wheel by
    :func:`~evdiff.models.vehicle.vector_share`: an axle of track d makes its share with
    a difference share dt dr / d. T_R = T_base + dT/2, T_L = T_base - dT/2, each within its
    motor's limits. Returns the difference achieved, in the same rear-track terms."""
    achieved = 0.0
    for a in range(2):
        drive = vp[V_AXDRIVE + a]
        if drive == AXLE_UNDRIVEN:
            continue
        if drive == AXLE_DIFF:  # no difference through a differential: its motor drives both wheels
            m = MOT_FRONT + a
            cmd[C_TM + m] = _within(vp, m, 2.0 * t_base, motor_speed(m, meas, M_W1))
            continue
        left, right = AXLE_WHEELS[a]
        dta = dt * vector_share(vp, a, front_share) * vp[V_REAR_PER_TRACK + a]
        t_r = _within(vp, right, t_base + 0.5 * dta, meas[M_W1 + right])
        t_l = _within(vp, left, t_base - 0.5 * dta, meas[M_W1 + left])
        cmd[C_TM + left] = t_l
        cmd[C_TM + right] = t_r
        achieved += (t_r - t_l) * vp[V_TRACK_PER_REAR + a]
    return achieved
