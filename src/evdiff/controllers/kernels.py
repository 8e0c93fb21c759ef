"""The built-in electronic differentials as compiled kernels (PAPER.md sections 1 and 5).

One source for both paths: the compiled closed loop calls these kernels directly, and the
Python controller classes (``evdiff.controllers``) call the very same kernels, so a
controller behaves the same whichever loop drives it.

Every controller reads a measurement vector (``M_*`` indices), keeps its memory in a state
vector (``K_*``) and writes the rear torques ``out[0] = T_L`` (wheel 4, rear-left) and
``out[1] = T_R`` (wheel 3, rear-right), N m at the wheel.
"""

from __future__ import annotations

import math

from evdiff._jit import njit
from evdiff._tables import interp_clamped

EQUAL_TORQUE, ACKERMANN, SIDE_SLIP_PID = 0, 1, 2

# --- measurement vector ---------------------------------------------------------------
(M_T, M_VX, M_VY, M_BETA, M_R, M_DELTA, M_VX_TARGET,
 M_W1, M_W2, M_W3, M_W4, M_AX, M_AY, M_PHI, M_P) = range(15)
N_MEAS = 15
MEAS_NAMES = ("t_s", "vx_mps", "vy_mps", "side_slip_rad", "yaw_rate_radps", "steer_rad",
              "vx_target_mps", "wheel_speed_fl_radps", "wheel_speed_fr_radps",
              "wheel_speed_rr_radps", "wheel_speed_rl_radps", "ax_mps2", "ay_mps2",
              "roll_rad", "roll_rate_radps")

# --- parameter vector -----------------------------------------------------------------
(C_TS, C_L, C_DR, C_RW, C_TCAP, C_PMAX, C_REGEN,
 C_SP_KP, C_SP_KI, C_SP_KD,
 C_AK_KP, C_AK_KI, C_AK_SRC,
 C_SS_KP, C_SS_KI, C_SS_KD, C_SS_FF, C_SS_VH, C_SS_VW, C_SS_DTMAX, C_SS_TF,
 C_SL_ON, C_SL_KAPPA, C_SL_WIDTH,
 C_NSCHED) = range(25)
C_SCHED = 25      # then NSCHED speeds, NSCHED gains Z0 R/Z2, NSCHED dT*/delta values
N_CPARAM_FIXED = 25

# --- controller state -----------------------------------------------------------------
(K_SP_I, K_SP_EPREV, K_AK_IL, K_AK_IR, K_SS_I, K_SS_EPREV, K_SS_D, K_FIRST) = range(8)
N_CSTATE = 8


@njit(inline="always")
def _interp(cp, n, x, col):
    """Linear interpolation in the speed schedule (column ``col``), clamped at the ends."""
    return interp_clamped(cp, C_SCHED, n, x, col)


@njit(inline="always")
def _torque_limit(cp, omega):
    """What the motor can give at wheel speed ``omega``: cap and peak power."""
    cap = cp[C_TCAP]
    w = abs(omega)
    if w * cap > cp[C_PMAX]:
        cap = cp[C_PMAX] / w
    return cap


@njit
def controller_reset(kind, cp, cs, trim_torque):
    """Clear the memory. Integrators start at ``trim_torque`` (N m per wheel, the torque
    that holds the initial speed), so straight running starts trimmed."""
    for i in range(N_CSTATE):
        cs[i] = 0.0
    if cp[C_SP_KI] != 0.0:
        cs[K_SP_I] = trim_torque / cp[C_SP_KI]
    if kind == ACKERMANN and cp[C_AK_SRC] == 0.0 and cp[C_AK_KI] != 0.0:
        cs[K_AK_IL] = trim_torque / cp[C_AK_KI]
        cs[K_AK_IR] = trim_torque / cp[C_AK_KI]
    cs[K_FIRST] = 1.0


@njit(inline="always")
def speed_unit(cp, cs, meas):
    """Speed unit (all methods): PID from (vx* - vx) to the base torque of each rear wheel,
    with anti-windup by conditional integration against the motor limit."""
    ts = cp[C_TS]
    e = meas[M_VX_TARGET] - meas[M_VX]
    de = 0.0 if cs[K_FIRST] != 0.0 else (e - cs[K_SP_EPREV]) / ts
    cs[K_SP_EPREV] = e
    lim = min(_torque_limit(cp, meas[M_W3]), _torque_limit(cp, meas[M_W4]))
    i_new = cs[K_SP_I] + e * ts
    t = cp[C_SP_KP] * e + cp[C_SP_KI] * i_new + cp[C_SP_KD] * de
    if (t > lim and e > 0.0) or (t < -lim and e < 0.0):
        i_new = cs[K_SP_I]  # saturated and the error would wind it further: hold
        t = cp[C_SP_KP] * e + cp[C_SP_KI] * i_new + cp[C_SP_KD] * de
    cs[K_SP_I] = i_new
    return min(max(t, -lim), lim)


@njit(inline="always")
def _split(cp, meas, t_base, dt, out):
    """T_L = T_base - dT/2, T_R = T_base + dT/2, each saturated at its motor's limit.
    Returns the torque difference actually achieved."""
    lim_r = _torque_limit(cp, meas[M_W3])
    lim_l = _torque_limit(cp, meas[M_W4])
    t_r = min(max(t_base + 0.5 * dt, -lim_r), lim_r)
    t_l = min(max(t_base - 0.5 * dt, -lim_l), lim_l)
    if cp[C_REGEN] == 0.0:
        t_r = max(t_r, 0.0)
        t_l = max(t_l, 0.0)
    out[0] = t_l
    out[1] = t_r
    return t_r - t_l


@njit
def equal_torque(cp, cs, meas, out):
    """Open differential: T_L = T_R = T_base."""
    _split(cp, meas, speed_unit(cp, cs, meas), 0.0, out)


@njit
def ackermann(cp, cs, meas, out):
    """Ackermann differential (E1): each rear wheel tracks the slip-free wheel speed
    w_L,R = (vr/R)(1 -/+ dr tan(delta)/(2 l)) with a PI loop and anti-windup.

    speed source 0 ('demanded'): vr = vx*, the wheel loops also hold the speed and give the
    whole torque (the speed unit is not added: its integrator would fight theirs).
    Source 1 ('measured'): vr = R (w3 + w4)/2, the measured rear-axle speed, so the two
    targets straddle the wheels' own mean: the loops act only on the left/right difference
    and the speed unit gives T_base."""
    ts = cp[C_TS]
    rw = cp[C_RW]
    k = cp[C_DR] * math.tan(meas[M_DELTA]) / (2.0 * cp[C_L])
    if cp[C_AK_SRC] == 0.0:
        vr = meas[M_VX_TARGET]
        t_base = 0.0
    else:
        vr = 0.5 * rw * (meas[M_W3] + meas[M_W4])
        t_base = speed_unit(cp, cs, meas)
    e_l = vr / rw * (1.0 - k) - meas[M_W4]
    e_r = vr / rw * (1.0 + k) - meas[M_W3]
    lim_l = _torque_limit(cp, meas[M_W4])
    lim_r = _torque_limit(cp, meas[M_W3])
    kp, ki = cp[C_AK_KP], cp[C_AK_KI]
    il = cs[K_AK_IL] + e_l * ts
    ir = cs[K_AK_IR] + e_r * ts
    t_l = t_base + kp * e_l + ki * il
    t_r = t_base + kp * e_r + ki * ir
    # anti-windup: no integration while saturated in the direction of the error
    if (t_l > lim_l and e_l > 0.0) or (t_l < -lim_l and e_l < 0.0):
        il = cs[K_AK_IL]
        t_l = t_base + kp * e_l + ki * il
    if (t_r > lim_r and e_r > 0.0) or (t_r < -lim_r and e_r < 0.0):
        ir = cs[K_AK_IR]
        t_r = t_base + kp * e_r + ki * ir
    cs[K_AK_IL] = il
    cs[K_AK_IR] = ir
    out[0] = min(max(t_l, -lim_l), lim_l)
    out[1] = min(max(t_r, -lim_r), lim_r)
    if cp[C_REGEN] == 0.0:
        out[0] = max(out[0], 0.0)
        out[1] = max(out[1], 0.0)


@njit
def side_slip_pid(cp, cs, meas, out):
    """The paper's method (E25-E30): PID on e_beta = beta* - beta with beta* = 0, its gain
    scheduled on speed by Z0 R / Z2 (the sign comes from the model: negative for fsae-ev),
    optional feed-forward dT* = -Z1 R delta / Z2 (E24), anti-windup, and a fade to an open
    differential below the hand-over speed. T_R = T_base + dT/2, T_L = T_base - dT/2."""
    ts = cp[C_TS]
    n = int(cp[C_NSCHED])
    vx = meas[M_VX]
    gain = _interp(cp, n, vx, 1)
    e = -meas[M_BETA]
    # derivative of the error through a first-order filter (time constant C_SS_TF)
    raw = 0.0 if cs[K_FIRST] != 0.0 else (e - cs[K_SS_EPREV]) / ts
    cs[K_SS_EPREV] = e
    tf = cp[C_SS_TF]
    a = ts / (tf + ts)
    cs[K_SS_D] += a * (raw - cs[K_SS_D])
    i_new = cs[K_SS_I] + e * ts
    ff = 0.0
    if cp[C_SS_FF] != 0.0:
        ff = _interp(cp, n, vx, 2) * meas[M_DELTA]
    fade = min(max((vx - cp[C_SS_VH]) / cp[C_SS_VW], 0.0), 1.0)
    dt_max = cp[C_SS_DTMAX]
    dt_cmd = fade * (gain * (cp[C_SS_KP] * e + cp[C_SS_KI] * i_new + cp[C_SS_KD] * cs[K_SS_D]) + ff)
    dt_cmd = min(max(dt_cmd, -dt_max), dt_max)
    t_base = speed_unit(cp, cs, meas)
    achieved = _split(cp, meas, t_base, dt_cmd, out)
    # anti-windup: when the motors cannot give the asked difference, and integrating would
    # ask for more of it, keep the integrator where it was
    push = gain * e  # direction in which integration moves dT
    if abs(achieved) < abs(dt_cmd) - 1e-9 and push * dt_cmd > 0.0:
        i_new = cs[K_SS_I]
    if fade == 0.0:
        i_new = 0.0  # open differential: forget the integral, hand back in from zero
    cs[K_SS_I] = i_new


@njit(inline="always")
def _slip_fade(cp, torque, omega, v_wheel):
    """Factor in [0, 1] on a wheel's torque from its measured slip (the optional limiter)."""
    kappa = (cp[C_RW] * omega - v_wheel) / max(abs(v_wheel), 1.0)
    push = kappa if torque > 0.0 else -kappa  # slip in the direction the torque drives it
    return min(max(1.0 - (push - cp[C_SL_KAPPA]) / cp[C_SL_WIDTH], 0.0), 1.0)


@njit
def slip_limit(cp, meas, out):
    """The optional wheel-slip limiter (vehicle file ``controllers.slip_limit``): fade each
    rear torque that drives its wheel's slip beyond the limit. Wheel-centre speeds of the
    rear wheels: vx -/+ (dr/2) r (left, right)."""
    half = 0.5 * cp[C_DR] * meas[M_R]
    out[0] *= _slip_fade(cp, out[0], meas[M_W4], meas[M_VX] - half)
    out[1] *= _slip_fade(cp, out[1], meas[M_W3], meas[M_VX] + half)


@njit
def controller_step(kind, cp, cs, meas, out):
    """One sample of the built-in controller ``kind`` (then the slip limiter, if on)."""
    if kind == EQUAL_TORQUE:
        equal_torque(cp, cs, meas, out)
    elif kind == ACKERMANN:
        ackermann(cp, cs, meas, out)
    else:
        side_slip_pid(cp, cs, meas, out)
    if cp[C_SL_ON] != 0.0:
        slip_limit(cp, meas, out)
    cs[K_FIRST] = 0.0
