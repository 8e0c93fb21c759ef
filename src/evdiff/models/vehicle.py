"""The nonlinear vehicle model (PAPER.md E2-E10, E19): the right-hand side the simulator
integrates, written once as scalar code and compiled with numba.

Body frame at the mass centre, ISO 8855 (x forward, y left, z up). Wheels 1 FL, 2 FR,
3 RR, 4 RL; index ``i`` below is wheel ``i + 1``. Roll ``phi > 0``: right side down.

States (``x``, length :data:`N_STATE`)::

    X, Y, psi            global pose (m, m, rad)
    vx, vy, r            body velocities (m/s) and yaw rate (rad/s)
    phi, p               roll angle (rad) and roll rate (rad/s)
    w1, w2, w3, w4       wheel spin speeds (rad/s)
    T3, T4               motor torques at the rear wheels (N m; states only with a motor lag)
    ax_lag, ay_lag       accelerations entering the load transfer E10 (m/s^2, lagged)

Inputs (``u``): front steer delta (rad), commanded torque of wheel 3 (RR) and 4 (RL), N m,
and, derived from delta by :func:`set_inputs` once per sample (the steer is held over a
control period), the two front-wheel angles and their cosines and sines.

The normal loads E10 need ax and ay, which depend on the tyre forces, which depend on the
loads. Rather than iterate, ax and ay enter E10 through a first-order lag with the
vehicle's ``load_transfer_time_constant_s`` (10 ms for fsae-ev: the wheel-hop mode carries
that transfer in a real car). In steady state the lag is exact.
"""

from __future__ import annotations

import math

import numpy as np

from evdiff._jit import njit
from evdiff.tyre.mf61 import mf_fx_fy, mf_slip_stiffness

G = 9.81  # m/s^2

# --- state layout -------------------------------------------------------------------
S_X, S_Y, S_PSI, S_VX, S_VY, S_R, S_PHI, S_P = 0, 1, 2, 3, 4, 5, 6, 7
S_W1, S_W2, S_W3, S_W4 = 8, 9, 10, 11
S_T3, S_T4 = 12, 13
S_AX, S_AY = 14, 15
N_STATE = 16
STATE_NAMES = (
    "x_m", "y_m", "heading_rad", "vx_mps", "vy_mps", "yaw_rate_radps", "roll_rad",
    "roll_rate_radps", "wheel_speed_fl_radps", "wheel_speed_fr_radps", "wheel_speed_rr_radps",
    "wheel_speed_rl_radps", "torque_rr_state_Nm", "torque_rl_state_Nm", "ax_lag_mps2", "ay_lag_mps2",
)

# --- inputs -------------------------------------------------------------------------
U_DELTA, U_T3, U_T4 = 0, 1, 2
U_D1, U_D2, U_C1, U_S1, U_C2, U_S2 = 3, 4, 5, 6, 7, 8  # derived by set_inputs
N_INPUT = 9

# --- auxiliary outputs written by the right-hand side (per wheel: index + i) ----------
A_FX, A_FY, A_FZ, A_KAPPA, A_ALPHA, A_GAMMA, A_DELTA = 0, 4, 8, 12, 16, 20, 24
A_TQ3, A_TQ4, A_AX, A_AY, A_RDOT = 28, 29, 30, 31, 32
N_AUX = 33

# --- packed vehicle parameters ------------------------------------------------------
(V_M, V_LF, V_LR, V_DF, V_DR, V_H, V_IX, V_IZ, V_MS, V_MUF, V_MUR, V_HUF, V_HUR,
 V_KF, V_KR, V_CF, V_CR, V_EF, V_ER, V_CDF, V_CDR, V_CGF, V_CGR, V_GRAV, V_HS,
 V_RW, V_JF, V_JR, V_ARR, V_ACK, V_PMAX, V_TCAP, V_TAUM, V_REGEN, V_TAUA,
 V_PRES, V_SIDE_L, V_SIDE_R) = range(38)
N_VPARAM = 38

VX_FLOOR = 0.5  # m/s: slip denominators never go below this (the simulator refuses < 1 m/s)


def pack_vehicle(vehicle, tyre) -> np.ndarray:
    """Pack a :class:`~evdiff.parameters.vehicle.Vehicle` and its tyre into the float64
    array the compiled kernels read."""
    c, s, w, pt = vehicle.chassis, vehicle.suspension, vehicle.wheels, vehicle.powertrain
    vp = np.zeros(N_VPARAM)
    vp[V_M], vp[V_LF], vp[V_LR] = c.mass_kg, c.lf_m, c.lr_m
    vp[V_DF], vp[V_DR], vp[V_H] = c.track_front_m, c.track_rear_m, c.cg_height_m
    vp[V_IX], vp[V_IZ] = c.roll_inertia_kgm2, c.yaw_inertia_kgm2
    vp[V_MS] = c.sprung_mass_kg
    vp[V_MUF], vp[V_MUR] = c.unsprung_mass_front_kg, c.unsprung_mass_rear_kg
    vp[V_HUF], vp[V_HUR] = c.unsprung_cg_height_front_m, c.unsprung_cg_height_rear_m
    k, cr = s.roll_stiffness_Nm_per_rad, s.roll_damping_Nms_per_rad
    vp[V_KF], vp[V_KR] = k * s.roll_stiffness_front_fraction, k * (1 - s.roll_stiffness_front_fraction)
    vp[V_CF], vp[V_CR] = cr * s.roll_damping_front_fraction, cr * (1 - s.roll_damping_front_fraction)
    vp[V_EF], vp[V_ER] = s.roll_centre_height_front_m, s.roll_centre_height_rear_m
    vp[V_CDF], vp[V_CDR] = s.roll_steer_front_rad_per_rad, s.roll_steer_rear_rad_per_rad
    vp[V_CGF], vp[V_CGR] = s.camber_per_roll_front_rad_per_rad, s.camber_per_roll_rear_rad_per_rad
    vp[V_GRAV] = 1.0 if s.gravity_roll_moment else 0.0
    vp[V_HS] = sprung_height_above_roll_axis(vehicle)
    vp[V_RW], vp[V_JF], vp[V_JR] = w.radius_m, w.spin_inertia_front_kgm2, w.spin_inertia_rear_kgm2
    vp[V_ARR] = w.rolling_resistance_arm_m
    vp[V_ACK] = 1.0 if vehicle.steering.mode == "ackermann" else 0.0
    vp[V_PMAX], vp[V_TCAP], vp[V_TAUM] = pt.peak_power_W, pt.torque_cap_Nm, pt.time_constant_s
    vp[V_REGEN] = 1.0 if pt.regenerative else 0.0
    vp[V_TAUA] = s.load_transfer_time_constant_s
    vp[V_PRES] = vehicle.tyre.pressure_Pa if vehicle.tyre.pressure_Pa else tyre.inflation_pressure
    # the .tir describes a tyre measured on one side; wheels on the other side mirror it
    left = 1.0 if tyre.tyre_side == "left" else -1.0
    vp[V_SIDE_L], vp[V_SIDE_R] = left, -left
    return vp


@njit(inline="always")
def motor_torque_limit(vp, omega):
    """The largest |torque| (N m) a motor can give at wheel speed ``omega`` (rad/s): its
    torque cap, or its peak power over the speed, |T w| <= Pmax, whichever is smaller."""
    cap = vp[V_TCAP]
    w = abs(omega)
    if w * cap > vp[V_PMAX]:
        cap = vp[V_PMAX] / w
    return cap


@njit(inline="always")
def limit_torque(vp, t_cmd, omega):
    """Motor limits at the wheel: :func:`motor_torque_limit`, and no negative torque if
    the motor cannot regenerate."""
    cap = motor_torque_limit(vp, omega)
    t = min(max(t_cmd, -cap), cap)
    if vp[V_REGEN] == 0.0 and t * omega < 0.0:
        t = 0.0
    return t


@njit(inline="always")
def front_steer(vp, delta):
    """Left and right front steer angles with their cosines and sines,
    ``(d1, c1, s1, d2, c2, s2)``. Ackermann geometry keeps the paper's single delta as the
    cot-average: cot(delta) = (cot d1 + cot d2)/2 (PAPER.md section 2)."""
    if vp[V_ACK] == 0.0:
        c, s = math.cos(delta), math.sin(delta)
        return delta, c, s, delta, c, s
    l = vp[V_LF] + vp[V_LR]
    t = math.tan(delta)
    half = 0.5 * vp[V_DF] * t
    y1 = l * t / (l - half)  # tan d1, front-left: inner wheel of a left turn
    y2 = l * t / (l + half)  # tan d2, front-right
    # cos(atan y) = 1/sqrt(1 + y^2) and sin(atan y) = y cos(atan y): the same numbers
    # (to rounding) for every y, without four transcendentals per control sample
    c1 = 1.0 / math.sqrt(1.0 + y1 * y1)
    c2 = 1.0 / math.sqrt(1.0 + y2 * y2)
    return math.atan(y1), c1, y1 * c1, math.atan(y2), c2, y2 * c2


@njit
def set_inputs(u, vp, delta, torque_rr, torque_rl):
    """Fill the input vector: steer, commanded rear torques, and the front-wheel angles
    (Ackermann split) with their cosines and sines, which the right-hand side reuses."""
    u[U_DELTA] = delta
    u[U_T3] = torque_rr
    u[U_T4] = torque_rl
    u[U_D1], u[U_C1], u[U_S1], u[U_D2], u[U_C2], u[U_S2] = front_steer(vp, delta)


@njit
def vehicle_rhs(x, u, vp, tp, dx, aux):
    """Time derivative ``dx`` of the state ``x`` under inputs ``u``; fills ``aux`` with
    the tyre forces, loads, slips and accelerations (for logging). Returns nothing."""
    m, lf, lr = vp[V_M], vp[V_LF], vp[V_LR]
    df, dr, h = vp[V_DF], vp[V_DR], vp[V_H]
    l = lf + lr
    vx, vy, r = x[S_VX], x[S_VY], x[S_R]
    phi, p = x[S_PHI], x[S_P]
    ax_l, ay_l = x[S_AX], x[S_AY]

    # --- normal loads with longitudinal and lateral transfer (E10) ---
    # The unsprung masses see the lateral acceleration of the mass centre (ayf = ayr = ay:
    # the yaw-acceleration parts lf r', -lr r' are left out; they vanish in steady state).
    nf = m / (2.0 * l) * (G * lr - h * ax_l)
    nr = m / (2.0 * l) * (G * lf + h * ax_l)
    dnf = (vp[V_KF] * phi + vp[V_CF] * p + vp[V_MS] * ay_l * vp[V_EF] * lr / l
           + vp[V_MUF] * ay_l * vp[V_HUF]) / df
    dnr = (vp[V_KR] * phi + vp[V_CR] * p + vp[V_MS] * ay_l * vp[V_ER] * lf / l
           + vp[V_MUR] * ay_l * vp[V_HUR]) / dr
    # a lifted wheel carries no load (never a negative one)
    aux[A_FZ + 0] = max(nf - dnf, 0.0)
    aux[A_FZ + 1] = max(nf + dnf, 0.0)
    aux[A_FZ + 2] = max(nr + dnr, 0.0)
    aux[A_FZ + 3] = max(nr - dnr, 0.0)

    # --- steer per wheel, roll steer included (E9's -Cdelta phi enters as extra steer) ---
    aux[A_DELTA + 0] = u[U_D1] + vp[V_CDF] * phi
    aux[A_DELTA + 1] = u[U_D2] + vp[V_CDF] * phi
    aux[A_DELTA + 2] = vp[V_CDR] * phi
    aux[A_DELTA + 3] = vp[V_CDR] * phi

    # --- motor torques at the rear wheels (E20: applied; optional first-order lag) ---
    t3c = limit_torque(vp, u[U_T3], x[S_W3])
    t4c = limit_torque(vp, u[U_T4], x[S_W4])
    if vp[V_TAUM] > 0.0:
        t3 = limit_torque(vp, x[S_T3], x[S_W3])
        t4 = limit_torque(vp, x[S_T4], x[S_W4])
        dx[S_T3] = (t3c - x[S_T3]) / vp[V_TAUM]
        dx[S_T4] = (t4c - x[S_T4]) / vp[V_TAUM]
    else:
        t3, t4 = t3c, t4c
        dx[S_T3] = 0.0
        dx[S_T4] = 0.0
    aux[A_TQ3] = t3
    aux[A_TQ4] = t4

    rw = vp[V_RW]
    sum_fx = 0.0
    sum_fy = 0.0
    mz = 0.0
    mx = 0.0
    for i in range(4):
        # wheel positions (PAPER.md section 2)
        if i < 2:
            xi = lf
            yi = 0.5 * df if i == 0 else -0.5 * df
            lever = h - vp[V_EF]  # -z_i of E3c: CG height above the front roll centre
            gamma = vp[V_CGF] * phi
            j_spin = vp[V_JF]
        else:
            xi = -lr
            yi = -0.5 * dr if i == 2 else 0.5 * dr
            lever = h - vp[V_ER]
            gamma = vp[V_CGR] * phi
            j_spin = vp[V_JR]
        di = aux[A_DELTA + i]
        if di == 0.0:  # unsteered wheel: skip two transcendentals, same numbers
            cd, sd = 1.0, 0.0
        elif i == 0 and vp[V_CDF] == 0.0:  # front wheels without roll steer: held input
            cd, sd = u[U_C1], u[U_S1]
        elif i == 1 and vp[V_CDF] == 0.0:
            cd, sd = u[U_C2], u[U_S2]
        else:
            cd, sd = math.cos(di), math.sin(di)
        # wheel-centre velocity in the wheel frame (E8 and its lateral companion)
        ux = vx - yi * r
        uy = vy + xi * r
        vxi = ux * cd + uy * sd
        vyi = -ux * sd + uy * cd
        # slip ratio (E7), with R the effective rolling radius: a free-rolling wheel has 0
        den = max(abs(vxi), VX_FLOOR)
        kappa = (rw * x[S_W1 + i] - vxi) / den
        # ISO slip angle (E9): atan of the wheel-frame velocity = atan(...) - delta_i
        # (den > 0, so atan(vyi/den) is atan2(vyi, den), at two thirds of its cost)
        alpha = math.atan(vyi / den)
        fz = aux[A_FZ + i]
        side = vp[V_SIDE_L] if (i == 0 or i == 3) else vp[V_SIDE_R]
        fx, fy = mf_fx_fy(tp, fz, kappa, alpha, gamma, vxi, vp[V_PRES], side)  # E5, E6
        aux[A_FX + i] = fx
        aux[A_FY + i] = fy
        aux[A_KAPPA + i] = kappa
        aux[A_ALPHA + i] = alpha
        aux[A_GAMMA + i] = gamma
        # wheel forces in the body frame (E3a, E3b)
        fxb = fx * cd - fy * sd
        fyb = fx * sd + fy * cd
        sum_fx += fxb
        sum_fy += fyb
        mz += xi * fyb - yi * fxb  # E3d
        mx += lever * fyb          # E3c
        # wheel spin (E19); rolling resistance opposes the spin, smoothed through w = 0
        w = x[S_W1 + i]
        t_drive = t3 if i == 2 else (t4 if i == 3 else 0.0)
        rr = vp[V_ARR] * fz * w / max(abs(w), 1.0)
        dx[S_W1 + i] = (t_drive - fx * rw - rr) / j_spin

    # roll spring, damper (E4) and the sprung weight's moment when it moves sideways
    mx += -(vp[V_KF] + vp[V_KR]) * phi - (vp[V_CF] + vp[V_CR]) * p
    mx += vp[V_GRAV] * vp[V_MS] * G * vp[V_HS] * math.sin(phi)

    ax = sum_fx / m
    ay = sum_fy / m
    # rigid body (E2)
    dx[S_VX] = ax + r * vy
    dx[S_VY] = ay - r * vx
    dx[S_R] = mz / vp[V_IZ]
    dx[S_PHI] = p
    dx[S_P] = mx / vp[V_IX]
    # global pose
    psi = x[S_PSI]
    dx[S_X] = vx * math.cos(psi) - vy * math.sin(psi)
    dx[S_Y] = vx * math.sin(psi) + vy * math.cos(psi)
    dx[S_PSI] = r
    # accelerations seen by the load transfer, lagged (module docstring)
    dx[S_AX] = (ax - ax_l) / vp[V_TAUA]
    dx[S_AY] = (ay - ay_l) / vp[V_TAUA]
    aux[A_AX] = ax
    aux[A_AY] = ay
    aux[A_RDOT] = dx[S_R]


@njit
def spin_mode_rate(x, vp, tp, aux):
    """Largest rate (1/s) of the wheel-spin modes, Kx R^2 / (J vx) (TYRE.md section 10),
    at the loads in ``aux``: the integrator sub-steps so that rate * h stays bounded."""
    rw = vp[V_RW]
    vx = max(abs(x[S_VX]), VX_FLOOR)
    lam = 0.0
    for i in range(4):
        j_spin = vp[V_JF] if i < 2 else vp[V_JR]
        kx = abs(mf_slip_stiffness(tp, max(aux[A_FZ + i], 1.0), vp[V_PRES]))
        rate = kx * rw * rw / (j_spin * vx)
        if rate > lam:
            lam = rate
    return lam


@njit
def _motor_torque_limits(vp, omega, out):
    for i in range(omega.size):
        out[i] = motor_torque_limit(vp, omega[i])


def motor_torque_limits(vehicle, omega) -> np.ndarray:
    """:func:`motor_torque_limit` of ``vehicle``'s motors at the wheel speeds ``omega``
    (rad/s, any shape): the kernel the simulation uses, for analysis in Python."""
    w = np.ascontiguousarray(omega, dtype=np.float64)
    out = np.empty(w.size)
    _motor_torque_limits(pack_vehicle(vehicle, vehicle.magic_formula()), w.ravel(), out)
    return out.reshape(w.shape)


def sprung_height_above_roll_axis(vehicle) -> float:
    """h_s: height of the sprung-mass CG above the roll axis at the CG station (m); the
    arm of the gravity roll moment m_s g h_s sin(phi)."""
    c, s = vehicle.chassis, vehicle.suspension
    l = c.wheelbase_m
    h_s = (c.mass_kg * c.cg_height_m - c.unsprung_mass_front_kg * c.unsprung_cg_height_front_m
           - c.unsprung_mass_rear_kg * c.unsprung_cg_height_rear_m) / c.sprung_mass_kg
    e_cg = s.roll_centre_height_front_m * c.lr_m / l + s.roll_centre_height_rear_m * c.lf_m / l
    return max(h_s - e_cg, 0.0)


def roll_lever_arms(vehicle) -> tuple[float, float]:
    """(front, rear) lever of the lateral tyre forces about the roll axis, -z_i of E3c:
    CG height minus the roll-centre height of the axle (m)."""
    c, s = vehicle.chassis, vehicle.suspension
    return c.cg_height_m - s.roll_centre_height_front_m, c.cg_height_m - s.roll_centre_height_rear_m


def static_loads(vehicle) -> np.ndarray:
    """Static normal load of each wheel (N), wheels 1..4."""
    c = vehicle.chassis
    l = c.wheelbase_m
    nf = c.mass_kg * G * c.lr_m / (2 * l)
    nr = c.mass_kg * G * c.lf_m / (2 * l)
    return np.array([nf, nf, nr, nr])


def straight_running_state(vehicle, speed_mps: float) -> np.ndarray:
    """Initial state: straight running at ``speed_mps``, free-rolling wheels."""
    x = np.zeros(N_STATE)
    x[S_VX] = speed_mps
    w = speed_mps / vehicle.wheels.radius_m
    x[S_W1:S_W4 + 1] = w
    # the torque that balances rolling resistance, so the run starts in equilibrium
    loads = static_loads(vehicle)
    x[S_T3] = vehicle.wheels.rolling_resistance_arm_m * loads[2]
    x[S_T4] = vehicle.wheels.rolling_resistance_arm_m * loads[3]
    return x
