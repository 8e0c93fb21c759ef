"""The nonlinear vehicle model (docs/model.md E2-E10, E19): the right-hand side the simulator
integrates, written once as scalar code and compiled with numba.

Body frame at the mass centre, ISO 8855 (x forward, y left, z up). Wheels 1 FL, 2 FR,
3 RR, 4 RL; index ``i`` below is wheel ``i + 1``. Roll ``phi > 0``: right side down. The
state, inputs and outputs are declared in :mod:`evdiff.models.layout`.

The right-hand side is two kernels (see :mod:`evdiff.models.plant`): :func:`outputs`, the
tyre forces, loads and accelerations at a state under the held steer, and the derivatives,
which add the motor and brake torques through the drive layout; :func:`roll_model` compiles
them per layout (:func:`plant_for` a vehicle), :func:`rhs_for` gives both as one function.

The normal loads E10 need ax and ay, which depend on the tyre forces, which depend on the
loads. Rather than iterate, ax and ay enter E10 through a first-order lag with the
vehicle's ``load_transfer_time_constant_s`` (10 ms for fsae-ev: the wheel-hop mode carries
that transfer in a real car). In steady state the lag is exact.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from evdiff._jit import njit
from evdiff.models.layout import (
    A_AX, A_AY, A_ALPHA, A_DELTA, A_FX, A_FY, A_FZ, A_GAMMA, A_KAPPA, A_MU, A_PDOT, A_RDOT, A_TBRK, A_TDRV,
    A_TQ, A_TRANSFER, AXLE_DIFF, AXLE_NAMES, AXLE_UNDRIVEN, AXLE_WHEEL_MOTORS, C_TM, CAUSE_FLARE,
    CAUSE_LOCK, CAUSE_NONFINITE, CAUSE_SIDE_SLIP, CAUSE_SPEED, CAUSE_SPIN, CAUSE_STOPPED, D_BRAKE, D_RELEASED, D_STEER,
    D_VX_TARGET, DIFF_LOCKED, DIFF_LSD, DIFF_NONE, DIFF_OPEN, LIM_KAPPA_FLARE, LIM_KAPPA_LOCK, LIM_TAN_BETA,
    LIM_VX_FRAC, LIM_YAW, M_AX, M_AY, M_BETA, M_BRAKE, M_DELTA, M_P, M_PHI, M_R, M_RELEASED, M_T, M_VX, M_VX_TARGET, M_VY,
    M_TQ, M_W1, MOT_FRONT, MOTORS, N_MOTORS, N_STATE, S_AX, S_AY, S_LOCK, S_P, S_PHI, S_PSI, S_R, S_TB, S_TM, S_VX,
    S_VY, S_W1, S_X, S_Y, STABLE, U_BRAKE, U_C1, U_C2, U_D1, U_D2, U_DELTA, U_S1, U_S2, U_TCMD, V_ACK, V_ARR,
    V_AXDRIVE, V_BMAXF, V_BMAXR, V_BTAU, V_CDF, V_CDR, V_CF, V_CGF, V_CGR, V_CR, V_DF, V_DLOCK, V_DPRE,
    V_DR, V_EF, V_ER, V_GRAV, V_H, V_HS, V_HUF, V_HUR, V_IX, V_IZ, V_JF, V_JR, V_KF, V_KR, V_LF, V_LR, V_LRS, V_M,
    V_MPMAX, V_MPRES, V_MREGEN, V_MS, V_MTAU, V_MTCAP, V_MUF, V_MUR, V_PRES, V_RW, V_SIDE_L, V_SIDE_R, V_TAUA,
    STATE, VEHICLE, LOG, L_MEAS,
)
from evdiff.models.plant import Plant
from evdiff.roads import UniformRoad
from evdiff.roads.kernels import R_FRICTION, friction_at
from evdiff.tyre.mf61 import mf_fx_fy, mf_slip_stiffness

G = 9.81  # m/s^2

VX_FLOOR = 0.5  # m/s: slip denominators never go below this (the simulator refuses < 1 m/s)
V_MIN_VALID = 1.0  # m/s: below this the slip ratio's denominator and the spin-mode rate blow up


def pack_vehicle(vehicle, tyre) -> np.ndarray:
    """Pack a :class:`~evdiff.parameters.vehicle.Vehicle` and its tyre into the float64
    array the compiled kernels read (:data:`evdiff.models.layout.VEHICLE`)."""
    c, s, w, pt = vehicle.chassis, vehicle.suspension, vehicle.wheels, vehicle.powertrain
    k, cr = s.roll_stiffness_Nm_per_rad, s.roll_damping_Nms_per_rad
    # the .tir describes a tyre measured on one side; wheels on the other side mirror it
    left = 1.0 if tyre.tyre_side == "left" else -1.0
    return VEHICLE.pack({
        "mass_kg": c.mass_kg, "lf_m": c.lf_m, "lr_m": c.lr_m,
        "track_front_m": c.track_front_m, "track_rear_m": c.track_rear_m, "cg_height_m": c.cg_height_m,
        "roll_inertia_kgm2": c.roll_inertia_kgm2, "yaw_inertia_kgm2": c.yaw_inertia_kgm2,
        "sprung_mass_kg": c.sprung_mass_kg,
        "unsprung_mass_front_kg": c.unsprung_mass_front_kg, "unsprung_mass_rear_kg": c.unsprung_mass_rear_kg,
        "unsprung_cg_height_front_m": c.unsprung_cg_height_front_m,
        "unsprung_cg_height_rear_m": c.unsprung_cg_height_rear_m,
        "roll_stiffness_front_Nm_per_rad": k * s.roll_stiffness_front_fraction,
        "roll_stiffness_rear_Nm_per_rad": k * (1 - s.roll_stiffness_front_fraction),
        "roll_damping_front_Nms_per_rad": cr * s.roll_damping_front_fraction,
        "roll_damping_rear_Nms_per_rad": cr * (1 - s.roll_damping_front_fraction),
        "roll_centre_height_front_m": s.roll_centre_height_front_m,
        "roll_centre_height_rear_m": s.roll_centre_height_rear_m,
        "roll_steer_front_rad_per_rad": s.roll_steer_front_rad_per_rad,
        "roll_steer_rear_rad_per_rad": s.roll_steer_rear_rad_per_rad,
        "camber_per_roll_front_rad_per_rad": s.camber_per_roll_front_rad_per_rad,
        "camber_per_roll_rear_rad_per_rad": s.camber_per_roll_rear_rad_per_rad,
        "gravity_roll_moment": 1.0 if s.gravity_roll_moment else 0.0,
        "sprung_height_above_roll_axis_m": sprung_height_above_roll_axis(vehicle),
        "roll_coupling_inertial": 1.0 if c.roll_coupling == "inertial" else 0.0,
        # E10b's lr_s, as the kernel computed it per evaluation (the same operations, the same bits)
        "sprung_cg_to_rear_axle_m": (c.mass_kg * c.lr_m - c.unsprung_mass_front_kg * (c.lf_m + c.lr_m))
        / c.sprung_mass_kg,
        "wheel_radius_m": w.radius_m,
        "spin_inertia_front_kgm2": w.spin_inertia_front_kgm2, "spin_inertia_rear_kgm2": w.spin_inertia_rear_kgm2,
        "rolling_resistance_arm_m": w.rolling_resistance_arm_m,
        "ackermann_steering": 1.0 if vehicle.steering.mode == "ackermann" else 0.0,
        "load_transfer_time_constant_s": s.load_transfer_time_constant_s,
        "tyre_pressure_Pa": vehicle.tyre.pressure_Pa if vehicle.tyre.pressure_Pa else tyre.inflation_pressure,
        "tyre_side_left": left, "tyre_side_right": -left,
        **_pack_drive(pt), **_pack_brakes(vehicle.brakes),
        # computed once, not per sample (the rear's ratio is 1 exactly)
        "track_front_per_rear": c.track_front_m / c.track_rear_m, "track_rear_per_rear": c.track_rear_m / c.track_rear_m,
        "rear_per_track_front": c.track_rear_m / c.track_front_m, "rear_per_track_rear": c.track_rear_m / c.track_rear_m,
    })


_DIFF_TYPES = {"open": DIFF_OPEN, "locked": DIFF_LOCKED, "limited-slip": DIFF_LSD}


def _pack_drive(pt) -> dict:
    """The drive layout's rows: each motor slot, which wheels are driven, each axle's drive
    and differential."""
    out = {}
    for m in MOTORS:
        motor = getattr(pt.motors, m)
        out[f"motor_{m}_present"] = 0.0 if motor is None else 1.0
        out[f"motor_{m}_peak_power_W"] = 0.0 if motor is None else motor.peak_power_W
        out[f"motor_{m}_torque_cap_Nm"] = 0.0 if motor is None else motor.torque_cap_Nm
        out[f"motor_{m}_time_constant_s"] = 0.0 if motor is None else motor.time_constant_s
        out[f"motor_{m}_regenerative"] = 1.0 if motor is not None and motor.regenerative else 0.0
    driven = pt.driven_wheels()
    for w in ("fl", "fr", "rr", "rl"):
        out[f"driven_{w}"] = 1.0 if w in driven else 0.0
    for a in AXLE_NAMES:
        diff = getattr(pt.differentials, a)
        if getattr(pt.motors, a) is not None:
            out[f"axle_{a}_drive"] = AXLE_DIFF
        elif any(w in driven for w in ({"front": ("fl", "fr"), "rear": ("rl", "rr")}[a])):
            out[f"axle_{a}_drive"] = AXLE_WHEEL_MOTORS
        else:
            out[f"axle_{a}_drive"] = AXLE_UNDRIVEN
        out[f"diff_{a}_type"] = DIFF_NONE if diff is None else _DIFF_TYPES[diff.type]
        out[f"diff_{a}_preload_Nm"] = (diff.preload_Nm or 0.0) if diff is not None else 0.0
        out[f"diff_{a}_locking"] = diff.locking if diff is not None else 0.0
    return out


def _pack_brakes(brakes) -> dict:
    if brakes is None:  # no friction brakes: the brake demand does nothing
        return {"brake_max_front_wheel_Nm": 0.0, "brake_max_rear_wheel_Nm": 0.0, "brake_time_constant_s": 0.0}
    return {"brake_max_front_wheel_Nm": 0.5 * brakes.max_torque_Nm * brakes.front_bias,
            "brake_max_rear_wheel_Nm": 0.5 * brakes.max_torque_Nm * (1.0 - brakes.front_bias),
            "brake_time_constant_s": brakes.time_constant_s}


@njit(inline="always")
def motor_speed(m, w, w0):
    """Speed (rad/s) of motor slot ``m`` at the wheel, from the four wheel speeds stored in
    ``w`` from index ``w0`` on: its wheel's, or the mean of its axle's (an axle motor turns
    the differential's carrier)."""
    if m < 4:
        return w[w0 + m]
    left, right = (0, 1) if m == MOT_FRONT else (3, 2)
    return 0.5 * (w[w0 + left] + w[w0 + right])


@njit(inline="always")
def motor_torque_limit(vp, m, omega):
    """The largest |torque| (N m) motor ``m`` can give at speed ``omega`` (rad/s): its
    torque cap, or its peak power over the speed, |T w| <= Pmax, whichever is smaller."""
    cap = vp[V_MTCAP + m]
    w = abs(omega)
    if w * cap > vp[V_MPMAX + m]:
        cap = vp[V_MPMAX + m] / w
    return cap


@njit(inline="always")
def drive_limit_per_wheel(vp, w, w0):
    """The smallest drive torque (N m) a driven wheel can get from its motor at the wheel
    speeds in ``w`` from ``w0`` on: an individual motor's limit, half an axle motor's."""
    lim = math.inf
    for m in range(N_MOTORS):
        if vp[V_MPRES + m] != 0.0:
            cap = motor_torque_limit(vp, m, motor_speed(m, w, w0))
            lim = min(lim, cap if m < 4 else 0.5 * cap)
    return lim


@njit(inline="always")
def vector_share(vp, a, front_share):
    """The share of a yaw moment that axle ``a`` makes by a torque difference: 0 unless it
    has a motor per wheel; all of it if it is the only such axle; else ``front_share`` for
    the front axle and the rest for the rear (docs/controllers.md)."""
    if vp[V_AXDRIVE + a] != AXLE_WHEEL_MOTORS:
        return 0.0
    other = vp[V_AXDRIVE + (1 - a)] == AXLE_WHEEL_MOTORS
    if not other:
        return 1.0
    return front_share if a == 0 else 1.0 - front_share


@njit(inline="always")
def limit_torque(vp, m, t_cmd, omega):
    """Motor limits: :func:`motor_torque_limit`, and no negative torque if the motor cannot
    regenerate."""
    cap = motor_torque_limit(vp, m, omega)
    t = min(max(t_cmd, -cap), cap)
    if vp[V_MREGEN + m] == 0.0 and t * omega < 0.0:
        t = 0.0
    return t


@njit(inline="always")
def front_steer(vp, delta):
    """Left and right front steer angles with their cosines and sines,
    ``(d1, c1, s1, d2, c2, s2)``. Ackermann geometry keeps the paper's single delta as the
    cot-average: cot(delta) = (cot d1 + cot d2)/2 (docs/model.md section 2)."""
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
def apply_driver(u, vp, drv):
    """The driver's command (:data:`~evdiff.models.layout.DRIVER`) into the input: the steer
    with the front-wheel angles (Ackermann split) and their cosines and sines, which every
    evaluation of the held period reuses, and the brake demand (0-1)."""
    delta = drv[D_STEER]
    u[U_DELTA] = delta
    u[U_D1], u[U_C1], u[U_S1], u[U_D2], u[U_C2], u[U_S2] = front_steer(vp, delta)
    u[U_BRAKE] = min(max(drv[D_BRAKE], 0.0), 1.0)


@functools.cache
def _make_outputs(road_varies: bool, coupled: bool = False):
    """The :func:`outputs` kernel: with ``road_varies`` each wheel reads the road's friction
    at its contact point every evaluation and hands it to the tyre; on a uniform road (the
    common case) the road's factor is in the tyre's scaling already (:func:`tyre_params`),
    so the tyre is evaluated as it always is, at no cost. ``coupled``: the inertial roll
    coupling (E2c) of a vehicle whose ``chassis.roll_coupling`` is ``inertial``, compiled in
    or left out (no branch per evaluation)."""

    @njit
    def outputs(x, u, vp, tp, rp, aux):
        """Tyre forces, normal loads, slips and the body accelerations at state ``x`` under the
        held steer of ``u`` (E3, E5-E10, E2 divided through) on the road ``rp``: everything of
        the right-hand side that the motor torques do not change. Fills ``aux``."""
        m, lf, lr = vp[V_M], vp[V_LF], vp[V_LR]
        df, dr, h = vp[V_DF], vp[V_DR], vp[V_H]
        l = lf + lr
        vx, vy, r = x[S_VX], x[S_VY], x[S_R]
        phi, p = x[S_PHI], x[S_P]
        ax_l, ay_l = x[S_AX], x[S_AY]

        # --- normal loads with longitudinal and lateral transfer (E10a-E10e) ---
        # The unsprung masses see the lateral acceleration of the mass centre (ayf = ayr = ay:
        # the yaw-acceleration parts lf r', -lr r' are left out; they vanish in steady state).
        # E10a, with the wheels' spin-up sum J dw/dt (dw/dt ~ dvx/dt / R = (ax + r vy) / R)
        # pitching the car as the body's m ax h does
        spin_up = 2.0 * (vp[V_JF] + vp[V_JR]) * (ax_l + r * vy) / vp[V_RW]
        nf = (m * (G * lr - h * ax_l) - spin_up) / (2.0 * l)
        nr = (m * (G * lf + h * ax_l) + spin_up) / (2.0 * l)
        # E10b: the sprung mass's lateral force reaches each axle through its roll centre, in
        # the share of the sprung mass the axle carries (lr_s / l to the front)
        ms = vp[V_MS]
        lr_s = vp[V_LRS]  # (m lr - m_uf l) / m_s, packed once
        sprung_f = ms * ay_l * lr_s / l
        sprung_r = ms * ay_l - sprung_f
        # E10c: each axle's transfer moment: its roll spring and damper, the sprung force at
        # its roll centre,
        # its unsprung mass's own inertial force at its height, and the gyroscopic moment
        # r J (w_l + w_r) of its spinning wheels, which their axle carries
        tf = (vp[V_KF] * phi + vp[V_CF] * p + sprung_f * vp[V_EF] + vp[V_MUF] * ay_l * vp[V_HUF]
              + r * vp[V_JF] * (x[S_W1 + 0] + x[S_W1 + 1]))
        tr = (vp[V_KR] * phi + vp[V_CR] * p + sprung_r * vp[V_ER] + vp[V_MUR] * ay_l * vp[V_HUR]
              + r * vp[V_JR] * (x[S_W1 + 2] + x[S_W1 + 3]))
        # E10f: an axle carries at most its own load n d as transfer moment (its inner wheel
        # then lifts); what it cannot carry goes to the other axle while that one can; what
        # neither can carry is not carried: it stays on the body as roll moment (below)
        cap_f, cap_r = max(nf, 0.0) * df, max(nr, 0.0) * dr
        demand = tf + tr
        carried = min(max(demand, -(cap_f + cap_r)), cap_f + cap_r)
        tf_c = min(max(tf, -cap_f), cap_f)
        tr_c = min(max(carried - tf_c, -cap_r), cap_r)
        tf_c = carried - tr_c
        dnf = tf_c / df
        dnr = tr_c / dr
        aux[A_FZ + 0] = max(nf - dnf, 0.0)  # max: rounding only (and a car on its nose, nf < 0)
        aux[A_FZ + 1] = max(nf + dnf, 0.0)
        aux[A_FZ + 2] = max(nr + dnr, 0.0)
        aux[A_FZ + 3] = max(nr - dnr, 0.0)

        # --- steer per wheel, roll steer included (E9's -Cdelta phi enters as extra steer) ---
        aux[A_DELTA + 0] = u[U_D1] + vp[V_CDF] * phi
        aux[A_DELTA + 1] = u[U_D2] + vp[V_CDF] * phi
        aux[A_DELTA + 2] = vp[V_CDR] * phi
        aux[A_DELTA + 3] = vp[V_CDR] * phi

        rw = vp[V_RW]
        sum_fx = 0.0
        sum_fy = 0.0
        mz = 0.0
        mx = 0.0
        # the road's friction at each contact point (under the wheel centre, roll neglected)
        mu_uniform, cpsi, spsi = rp[R_FRICTION], 1.0, 0.0
        if road_varies:
            cpsi, spsi = math.cos(x[S_PSI]), math.sin(x[S_PSI])
        for i in range(4):
            # wheel positions (docs/model.md section 2)
            if i < 2:
                xi = lf
                yi = 0.5 * df if i == 0 else -0.5 * df
                gamma = vp[V_CGF] * phi
            else:
                xi = -lr
                yi = -0.5 * dr if i == 2 else 0.5 * dr
                gamma = vp[V_CGR] * phi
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
            if road_varies:
                mu = friction_at(rp, x[S_X] + xi * cpsi - yi * spsi, x[S_Y] + xi * spsi + yi * cpsi)
                aux[A_MU + i] = mu
                fx, fy = mf_fx_fy(tp, fz, kappa, alpha, gamma, vxi, vp[V_PRES], side, mu)  # E5, E6
            else:
                aux[A_MU + i] = mu_uniform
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

        if not coupled:
            # E3c: the sprung mass's inertial force m_s ay acts at h_s above the roll axis; the
            # forces at the roll centres have no moment about it (ay = sum Fy / m, this instant's).
            # With the inertial coupling the sprung mass's own acceleration does it (E2c, below)
            mx += ms * vp[V_HS] * sum_fy / m
        # roll spring, damper (E4) and the sprung weight's moment when it moves sideways
        mx += -(vp[V_KF] + vp[V_KR]) * phi - (vp[V_CF] + vp[V_CR]) * p
        mx += demand - carried  # E10f: the springs' moment the wheels could not carry (0 unless both axles lift)
        mx += vp[V_GRAV] * vp[V_MS] * G * vp[V_HS] * math.sin(phi)

        aux[A_AX] = sum_fx / m
        aux[A_AY] = sum_fy / m
        if not coupled:
            aux[A_RDOT] = mz / vp[V_IZ]
            aux[A_PDOT] = mx / vp[V_IX]
        else:
            aux[A_RDOT], aux[A_PDOT] = coupled_accelerations(x, vp, sum_fx, sum_fy, mz, mx, lr_s - lr)

    return outputs


@njit(inline="always")
def coupled_accelerations(x, vp, sum_fx, sum_fy, mz, mx, xs):
    """Yaw and roll acceleration (dr/dt, dp/dt) of the inertially coupled model (docs/model.md
    E2c): the mass matrix of (dvx/dt, dvy/dt, dr/dt, dp/dt) solved in closed form. ``mx`` is
    the roll moment of the springs, dampers and gravity; ``xs`` the sprung mass centre's
    distance ahead of C (m). S = m_s h_s sin(phi), S' = m_s h_s cos(phi); the roll inertia
    about the roll axis is Ix + m_s h_s^2 (Ix about the sprung mass centre, parallel axes)."""
    m, iz = vp[V_M], vp[V_IZ]
    vx, vy, r, phi, p = x[S_VX], x[S_VY], x[S_R], x[S_PHI], x[S_P]
    sh = vp[V_MS] * vp[V_HS]
    ix = vp[V_IX] + sh * vp[V_HS]
    s0 = sh * math.sin(phi)
    s1 = sh * math.cos(phi)
    # E2c, right-hand sides of the four rows (the velocity terms moved across)
    bx = sum_fx + m * r * vy - 2.0 * r * s1 * p          # m dvx/dt + S dr/dt = bx
    by = sum_fy - m * r * vx - s0 * (p * p + r * r)      # m dvy/dt - S' dp/dt = by
    br = mz + s0 * r * vy - xs * s0 * p * p              # S dvx/dt + Iz dr/dt - xs S' dp/dt = br
    bp = mx + s1 * r * vx                                # -S' dvy/dt - xs S' dr/dt + Ix dp/dt = bp
    # eliminate dvx/dt and dvy/dt (rows 1, 2), then the 2 x 2 in (dr/dt, dp/dt)
    br2 = br - s0 * bx / m
    bp2 = bp + s1 * by / m
    a11 = iz - s0 * s0 / m
    a12 = -xs * s1
    a22 = ix - s1 * s1 / m
    det = a11 * a22 - a12 * a12
    return (a22 * br2 - a12 * bp2) / det, (a11 * bp2 - a12 * br2) / det


@njit(inline="always")
def brake_capacity(x, u, vp, i):
    """The friction brake torque wheel ``i`` can give now (N m, >= 0): the demand times its
    share, or with a brake lag the torque the caliper has built up."""
    if vp[V_BTAU] > 0.0:
        return max(x[S_TB + i], 0.0)
    return u[U_BRAKE] * (vp[V_BMAXF] if i < 2 else vp[V_BMAXR])


@njit(inline="always")
def _free_wheel(x, vp, aux, dx, i, t_drive, tb):
    """Spin of wheel ``i`` on its own (E19): drive torque ``t_drive``, the tyre's Fx R, rolling
    resistance (opposing the spin, smoothed through w = 0) and a friction brake of up to
    ``tb`` N m against the rotation; a wheel at rest is held as long as the brake can."""
    j = vp[V_JF] if i < 2 else vp[V_JR]
    w = x[S_W1 + i]
    rr = vp[V_ARR] * aux[A_FZ + i] * w / max(abs(w), 1.0)
    n = t_drive - aux[A_FX + i] * vp[V_RW] - rr  # net torque without the brake
    b = _brake(w, n, tb)
    aux[A_TDRV + i] = t_drive
    aux[A_TBRK + i] = b
    dx[S_W1 + i] = (n + b) / j


@njit(inline="always")
def _brake(w, n, tb):
    """Friction brake torque on a body spinning at ``w`` with net torque ``n`` otherwise: up
    to ``tb`` against the rotation; at rest, what holds it (if ``tb`` can)."""
    if w > 0.0:
        return -tb
    if w < 0.0:
        return tb
    if abs(n) <= tb:
        return -n
    return -tb if n > 0.0 else tb


@njit(inline="always")
def _locked_axle(x, vp, aux, dx, left, right, t_motor, tb_l, tb_r):
    """The two wheels of an axle turning as one (a locked differential, or a limited-slip
    one whose clutch sticks): one spin equation for both, inertia J_l + J_r, so their speeds
    stay equal exactly, with no stiff coupling. Returns the torque the differential passes
    from the right to the left wheel to keep them together."""
    j = vp[V_JF] if left < 2 else vp[V_JR]
    rw, arr = vp[V_RW], vp[V_ARR]
    w = x[S_W1 + left]
    scale = w / max(abs(w), 1.0)
    load_l = aux[A_FX + left] * rw + arr * aux[A_FZ + left] * scale
    load_r = aux[A_FX + right] * rw + arr * aux[A_FZ + right] * scale
    n = t_motor - load_l - load_r
    b = _brake(w, n, tb_l + tb_r)
    acc = (n + b) / (2.0 * j)
    share_l = 0.5 if tb_l + tb_r == 0.0 else tb_l / (tb_l + tb_r)
    b_l, b_r = b * share_l, b * (1.0 - share_l)
    t_l = j * acc + load_l - b_l  # what the left wheel must get to turn with the right one
    aux[A_TDRV + left], aux[A_TDRV + right] = t_l, t_motor - t_l
    aux[A_TBRK + left], aux[A_TBRK + right] = b_l, b_r
    dx[S_W1 + left] = acc
    dx[S_W1 + right] = acc
    return t_l - 0.5 * t_motor


@njit(inline="always")
def _motor(x, u, vp, aux, dx, m):
    """Motor ``m``'s applied torque within its limits (E20), through an optional first-order
    lag."""
    w = motor_speed(m, x, S_W1)
    tc = limit_torque(vp, m, u[U_TCMD + m], w)
    if vp[V_MTAU + m] > 0.0:
        t = limit_torque(vp, m, x[S_TM + m], w)
        dx[S_TM + m] = (tc - x[S_TM + m]) / vp[V_MTAU + m]
    else:
        t = tc
        dx[S_TM + m] = 0.0
    aux[A_TQ + m] = t


@njit(inline="always")
def _brakes(x, u, vp, aux, dx):
    """Friction brakes: the demand times each wheel's share, optional first-order lag."""
    for i in range(4):
        if u[U_BRAKE] == 0.0 and x[S_TB + i] == 0.0:  # released (the common case): nothing to lag
            dx[S_TB + i] = 0.0
            aux[A_TBRK + i] = 0.0
            continue
        if vp[V_BTAU] > 0.0:
            target = u[U_BRAKE] * (vp[V_BMAXF] if i < 2 else vp[V_BMAXR])
            dx[S_TB + i] = (target - x[S_TB + i]) / vp[V_BTAU]
        else:
            dx[S_TB + i] = 0.0
        aux[A_TBRK + i] = brake_capacity(x, u, vp, i)


@njit(inline="always")
def _axle(x, vp, aux, dx, a, left, right, drive, diff, brakes):
    """Wheel spin (E19) of axle ``a`` (wheels ``left``, ``right``) as it is driven: ``drive``
    (undriven, wheel motors, axle motor), ``diff`` (DIFF_*) and ``brakes`` are constants of
    the layout. Returns the torque the differential passes from the right to the left wheel."""
    tb_l = aux[A_TBRK + left] if brakes else 0.0
    tb_r = aux[A_TBRK + right] if brakes else 0.0
    if drive == AXLE_UNDRIVEN:  # free-rolling wheels
        _free_wheel(x, vp, aux, dx, left, 0.0, tb_l)
        _free_wheel(x, vp, aux, dx, right, 0.0, tb_r)
        return 0.0
    if drive != AXLE_DIFF:  # a motor per wheel: each wheel on its own
        _free_wheel(x, vp, aux, dx, left, aux[A_TQ + left], tb_l)
        _free_wheel(x, vp, aux, dx, right, aux[A_TQ + right], tb_r)
        return 0.0
    t_motor = aux[A_TQ + MOT_FRONT + a]
    if diff == DIFF_LOCKED:
        return _locked_axle(x, vp, aux, dx, left, right, t_motor, tb_l, tb_r)
    if diff == DIFF_OPEN:
        _free_wheel(x, vp, aux, dx, left, 0.5 * t_motor, tb_l)
        _free_wheel(x, vp, aux, dx, right, 0.5 * t_motor, tb_r)
        return 0.0
    # limited slip: the clutch holds a torque difference between the wheels of up to
    # preload + locking |T| (so T_high / T_low <= TBR without preload), i.e. it passes up to
    # half of that from one wheel to the other
    capacity = 0.5 * (vp[V_DPRE + a] + vp[V_DLOCK + a] * abs(t_motor))
    dx[S_LOCK + a] = 0.0  # the clutch's mode changes between steps only (end_step)
    if x[S_LOCK + a] >= 0.5:  # stuck: locked, as long as the clutch can hold it
        transfer = _locked_axle(x, vp, aux, dx, left, right, t_motor, tb_l, tb_r)
        if abs(transfer) <= capacity:
            return transfer
        transfer = capacity if transfer > 0.0 else -capacity  # it cannot: it slips, passing all it can
    else:  # slipping: the clutch drags the faster wheel towards the slower
        slip = x[S_W1 + left] - x[S_W1 + right]
        transfer = -capacity if slip > 0.0 else (capacity if slip < 0.0 else 0.0)
    _free_wheel(x, vp, aux, dx, left, 0.5 * t_motor + transfer, tb_l)
    _free_wheel(x, vp, aux, dx, right, 0.5 * t_motor - transfer, tb_r)
    return transfer


@njit(inline="always")
def _body(x, vp, aux, dx, coupled):
    """The rigid body (E2), the global pose and the lagged accelerations of E10; ``coupled``
    (a constant of the plant): with the inertial roll coupling's terms (E2c)."""
    vx, vy, r = x[S_VX], x[S_VY], x[S_R]
    ax, ay = aux[A_AX], aux[A_AY]
    dx[S_VX] = ax + r * vy
    dx[S_VY] = ay - r * vx
    if coupled:
        # E2c, rows 1 and 2: C is not the mass centre while the sprung mass rolls off it
        sh = vp[V_MS] * vp[V_HS]
        s0 = sh * math.sin(x[S_PHI])
        s1 = sh * math.cos(x[S_PHI])
        p = x[S_P]
        dx[S_VX] -= (2.0 * r * s1 * p + s0 * aux[A_RDOT]) / vp[V_M]
        dx[S_VY] += (s1 * aux[A_PDOT] - s0 * (p * p + r * r)) / vp[V_M]
    dx[S_R] = aux[A_RDOT]
    dx[S_PHI] = x[S_P]
    dx[S_P] = aux[A_PDOT]
    psi = x[S_PSI]
    dx[S_X] = vx * math.cos(psi) - vy * math.sin(psi)
    dx[S_Y] = vx * math.sin(psi) + vy * math.cos(psi)
    dx[S_PSI] = r
    # accelerations seen by the load transfer, lagged (module docstring)
    dx[S_AX] = (ax - x[S_AX]) / vp[V_TAUA]
    dx[S_AY] = (ay - x[S_AY]) / vp[V_TAUA]


outputs = _make_outputs(False, False)  # on a uniform road, without the roll coupling

UNIFORM_ROAD = UniformRoad().packed()
"""The packed road of the tyre as scaled, everywhere: for evaluating the right-hand side on
its own."""


@njit
def measure(x, u, aux, drv, t, meas):
    """What the controllers see at a sample: the true states (docs/model.md section 5: no
    estimation error), the accelerations of :func:`outputs` at that very state, and the
    driver's steer, target speed, brake demand and throttle release."""
    meas[M_T] = t
    meas[M_VX] = x[S_VX]
    meas[M_VY] = x[S_VY]
    meas[M_BETA] = math.atan(x[S_VY] / max(x[S_VX], 1e-3))  # = atan2, the denominator is > 0
    meas[M_R] = x[S_R]
    meas[M_DELTA] = drv[D_STEER]
    meas[M_VX_TARGET] = drv[D_VX_TARGET]
    meas[M_BRAKE] = drv[D_BRAKE]
    meas[M_RELEASED] = drv[D_RELEASED]
    for i in range(4):
        meas[M_W1 + i] = x[S_W1 + i]
    meas[M_AX] = aux[A_AX]
    meas[M_AY] = aux[A_AY]
    meas[M_PHI] = x[S_PHI]
    meas[M_P] = x[S_P]
    for m in range(N_MOTORS):
        meas[M_TQ + m] = x[S_TM + m]  # what each motor applies (E20): an inverter reports it


@njit
def loss_cause(x, aux, lim, drv):
    """First loss-of-stability cause that holds for the state and its outputs (STABLE if
    none): a non-finite state, a speed collapse, a spin, side slip beyond the limit, a
    locked or flared wheel; or CAUSE_STOPPED, the car below the model's valid speed because
    the driver braked it, let it coast (throttle released) or asked for rest (target 0).
    While the driver brakes or coasts, falling below the speed fraction of the target is
    what the driver meant, not a collapse."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return CAUSE_NONFINITE
    vx, vx_target = x[S_VX], drv[D_VX_TARGET]
    braking = drv[D_BRAKE] > 0.0 or drv[D_RELEASED] != 0.0  # braking or coasting: meant to slow
    if vx < V_MIN_VALID and (vx_target == 0.0 or braking):
        return CAUSE_STOPPED  # the driver brought it to rest: the end of the run, not a loss
    if vx < V_MIN_VALID or (vx < lim[LIM_VX_FRAC] * vx_target and not braking):  # slowing is what it meant
        return CAUSE_SPEED
    if abs(x[S_R]) > lim[LIM_YAW]:
        return CAUSE_SPIN
    # |atan2(vy, vx)| > limit with vx > 0 (checked above) is |vy| > tan(limit) vx: the
    # same test without a transcendental per sample
    if abs(x[S_VY]) > lim[LIM_TAN_BETA] * vx:
        return CAUSE_SIDE_SLIP
    for i in range(4):
        k = aux[A_KAPPA + i]
        if k < -lim[LIM_KAPPA_LOCK]:
            return CAUSE_LOCK
        if k > lim[LIM_KAPPA_FLARE]:
            return CAUSE_FLARE
    return STABLE


@functools.cache
def _make_spin_mode_rate(coupled: bool):
    """The :func:`spin_mode_rate` kernel, with the coupled roll mode's rate if ``coupled``
    (a constant of the plant, as in :func:`_make_outputs`)."""

    @njit
    def spin_mode_rate(x, vp, tp, aux):
        """Largest rate (1/s) of the wheel-spin modes, Kx R^2 / (J vx) (docs/tyre.md section 10),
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
        if coupled:
            # the coupled roll mode's fast, real root is below c / (Ix + m_s h_s^2 - (m_s h_s)^2 / m)
            # (E2c; 315 1/s for fsae-ev, below the wheels'): weighted 0.6, so that it may reach 1.67 h
            # (Heun) or 2.5 h (RK4), within their limits 2 and 2.78, damped and without a sign flip
            sh = vp[V_MS] * vp[V_HS]
            roll = 0.6 * (vp[V_CF] + vp[V_CR]) / (vp[V_IX] + sh * vp[V_HS] * (1.0 - vp[V_MS] / vp[V_M]))
            if roll > lam:
                lam = roll
        return lam

    return spin_mode_rate


spin_mode_rate = _make_spin_mode_rate(False)  # without the roll coupling


@njit(inline="always")
def _stops(x, x0, u, vp, aux, h, wheels_l, wheels_r):
    """True if the braked body of the wheels ``wheels_l`` .. ``wheels_r`` (one wheel, or both
    wheels of a locked axle) comes to rest within the step of ``h`` s that led from ``x0``
    to ``x``: its speed crossed zero, or is so small that the brake, holding against the rest
    of the torque, takes it to zero in less than a step."""
    tb = brake_capacity(x, u, vp, wheels_l)
    if wheels_r != wheels_l:
        tb += brake_capacity(x, u, vp, wheels_r)
    w, w0 = x[S_W1 + wheels_l], x0[S_W1 + wheels_l]
    if tb == 0.0 or w == 0.0:  # no brake on it (the common case), or held already
        return False
    n, j = 0.0, 0.0
    for i in (wheels_l, wheels_r):
        rr = vp[V_ARR] * aux[A_FZ + i] * w / max(abs(w), 1.0)
        n += aux[A_TDRV + i] - aux[A_FX + i] * vp[V_RW] - rr
        j += vp[V_JF] if i < 2 else vp[V_JR]
        if wheels_l == wheels_r:
            break
    if w * w0 < 0.0:
        return True
    return abs(n) < tb and abs(w) * j <= (tb - abs(n)) * h


@njit(inline="always")
def _axle_events(x, x0, u, vp, aux, h, a, left, right, diff, brakes):
    """After a step, the events of axle ``a`` (``diff`` and ``brakes`` constants of the
    layout): a limited-slip clutch whose two sides meet grabs (the wheel speeds become their
    mean: equal inertias on an axle; the relative energy is lost in the clutch, as when a real
    clutch locks), one that was stuck and now slips lets go; a braked wheel (or a locked
    pair) that comes to rest within the step stops there and is held."""
    if diff == DIFF_LSD:
        slip0 = x0[S_W1 + left] - x0[S_W1 + right]
        slip = x[S_W1 + left] - x[S_W1 + right]
        if x[S_LOCK + a] >= 0.5 and slip != 0.0:
            x[S_LOCK + a] = 0.0
        elif x[S_LOCK + a] < 0.5 and (slip == 0.0 or slip * slip0 < 0.0):
            w = 0.5 * (x[S_W1 + left] + x[S_W1 + right])
            x[S_W1 + left] = w
            x[S_W1 + right] = w
            x[S_LOCK + a] = 1.0
    if not brakes:
        return
    if diff == DIFF_LOCKED or (diff == DIFF_LSD and x[S_LOCK + a] >= 0.5):
        if _stops(x, x0, u, vp, aux, h, left, right):
            x[S_W1 + left] = 0.0
            x[S_W1 + right] = 0.0
        return
    for i in (left, right):
        if _stops(x, x0, u, vp, aux, h, i, i):
            x[S_W1 + i] = 0.0


class DriveLayout(NamedTuple):
    """What of the drive layout the compiled model is specialised on: the motor slots the car
    has, how each axle is driven (AXLE_*) and by which differential (DIFF_*), and whether it
    has friction brakes. The values (powers, preloads, ...) stay in the vehicle block."""

    motors: tuple
    front: int
    rear: int
    front_diff: int
    rear_diff: int
    brakes: bool


def drive_layout(vehicle, braking: bool = True) -> DriveLayout:
    """The :class:`DriveLayout` of ``vehicle``; ``braking`` False: its friction brakes are
    never asked for in this run (the brake code is left out)."""
    d = _pack_drive(vehicle.powertrain)
    return DriveLayout(motors=tuple(MOTORS.index(m) for m in vehicle.powertrain.motor_names),
                       front=int(d["axle_front_drive"]), rear=int(d["axle_rear_drive"]),
                       front_diff=int(d["diff_front_type"]) if d["axle_front_drive"] == AXLE_DIFF else DIFF_NONE,
                       rear_diff=int(d["diff_rear_type"]) if d["axle_rear_drive"] == AXLE_DIFF else DIFF_NONE,
                       brakes=vehicle.brakes is not None and braking)


@functools.cache
def roll_model(layout: DriveLayout, road_varies: bool = False, coupled: bool = False) -> Plant:
    """The nonlinear roll model of a drive layout as a :class:`~evdiff.models.plant.Plant`:
    the right-hand side is written once (above), and compiled per layout (and for a uniform
    or a varying road, and with or without the inertial roll coupling E2c, ``coupled``: the
    vehicle's ``chassis.roll_coupling == "inertial"``), so a car pays only for the motors,
    differentials, brakes, road and roll model it has."""
    motors, brakes = layout.motors, layout.brakes
    outputs = _make_outputs(road_varies, coupled)
    front, rear, front_diff, rear_diff = layout.front, layout.rear, layout.front_diff, layout.rear_diff

    @njit
    def derivatives(x, u, vp, tp, aux, dx):
        """Time derivative ``dx`` of the state from :func:`outputs`' ``aux``, the commanded
        motor torques and the brake demand of ``u`` (E2, E19, E20): the motors (optional
        lag), the brakes (optional lag), the wheels through the drive layout, the rigid
        body. Writes the applied torques into ``aux``. (A motor slot the car has not is never
        written: its entries stay 0.)"""
        for m in motors:
            _motor(x, u, vp, aux, dx, m)
        if brakes:
            _brakes(x, u, vp, aux, dx)
        aux[A_TRANSFER + 0] = _axle(x, vp, aux, dx, 0, 0, 1, front, front_diff, brakes)
        aux[A_TRANSFER + 1] = _axle(x, vp, aux, dx, 1, 3, 2, rear, rear_diff, brakes)
        _body(x, vp, aux, dx, coupled)

    @njit
    def end_step(x, x0, u, vp, aux, h):
        """After each integration step of ``h`` s from ``x0``, the events the smooth
        equations cannot carry (:func:`_axle_events`); without a motor lag the torque states
        record what was applied (E20)."""
        for m in motors:
            if vp[V_MTAU + m] <= 0.0:
                x[S_TM + m] = aux[A_TQ + m]
        _axle_events(x, x0, u, vp, aux, h, 0, 0, 1, front_diff, brakes)
        _axle_events(x, x0, u, vp, aux, h, 1, 3, 2, rear_diff, brakes)

    @njit
    def apply_command(u, vp, cmd):
        """The motor torque command (:data:`~evdiff.models.layout.COMMAND`) into the input:
        the car's motors' (the other slots stay 0)."""
        for m in motors:
            u[U_TCMD + m] = cmd[C_TM + m]

    events = brakes or front_diff == DIFF_LSD or rear_diff == DIFF_LSD
    logged, fixed = _log_plan(layout, road_varies)
    # the rows this layout has, which the right-hand side reads or writes: the body and the
    # wheels, the car's motors, the brakes if it brakes, a limited-slip clutch's stuck flag
    # (read at every stage, changed only in end_step, its derivative 0)
    lsd = {S_LOCK + a for a, d in enumerate((front_diff, rear_diff)) if d == DIFF_LSD}
    integrated = tuple(n for i, n in enumerate(STATE.names)
                       if i < S_TM or i in {S_AX, S_AY} or i in {S_TM + m for m in motors}
                       or (brakes and S_TB <= i < S_TB + 4) or i in lsd)
    return Plant(outputs=outputs, derivatives=derivatives, apply_driver=apply_driver,
                 apply_command=apply_command, measure=measure, loss_cause=loss_cause,
                 stiffness=_make_spin_mode_rate(coupled), end_step=end_step, step_events=events,
                 integrated=integrated, logged=logged, fixed=fixed)


def _log_plan(layout: DriveLayout, road_varies: bool) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Which rows of the log row (:data:`~evdiff.models.layout.LOG`) a run of this layout can
    change (logged), and which signals it holds fixed (not logged: the brakes of a run that
    never brakes are 0, a uniform road's friction is its factor). Rows of motor slots the car
    has not, of differentials it has not and the held steer's cosines are neither."""
    present = {MOTORS[m] for m in layout.motors}
    absent = {f"{p}{m}{q}" for m in MOTORS if m not in present
              for p, q in (("torque_", "_state_Nm"), ("torque_cmd_", "_Nm"), ("torque_", "_Nm"))}
    for a, drive, diff in (("front", layout.front, layout.front_diff), ("rear", layout.rear, layout.rear_diff)):
        if drive != AXLE_DIFF:
            absent.add(f"diff_{a}_transfer_Nm")
        if diff != DIFF_LSD:
            absent.add(f"diff_{a}_locked")
    fixed = set()
    if not layout.brakes:
        fixed |= {"brake_demand", *(f"brake_torque_{w}_Nm" for w in ("fl", "fr", "rr", "rl")),
                  *(f"brake_torque_{w}_state_Nm" for w in ("fl", "fr", "rr", "rl"))}
    if not road_varies:
        fixed |= {f"road_friction_{w}" for w in ("fl", "fr", "rr", "rl")}
    plant_rows = LOG.rows[:L_MEAS]  # the time, state, input and output rows (the measured ones are the loop's)
    logged = tuple(r.name for r in plant_rows if r.signal and r.name not in absent and r.name not in fixed)
    return logged, tuple(r.name for r in plant_rows if r.name in fixed)


def plant_for(vehicle, road=None, braking: bool = True) -> Plant:
    """The compiled model of ``vehicle``'s drive layout on ``road`` (an
    :mod:`evdiff.roads` road; default uniform), with its friction brakes unless ``braking``
    is False (a run whose driver never brakes). Evaluate it with :func:`tyre_params`."""
    return roll_model(drive_layout(vehicle, braking), road is not None and road.kind != "uniform",
                      vehicle.chassis.roll_coupling == "inertial")


def tyre_params(tyre, road=None) -> np.ndarray:
    """The tyre coefficients the model is evaluated with on ``road``: on a uniform road its
    friction factor scales LMUX and LMUY (as the per-wheel factor would, to rounding)."""
    if road is None or road.kind != "uniform" or road.friction == 1.0:
        return tyre.params
    return tyre.with_scaling(LMUX=tyre.coefficient("LMUX") * road.friction,
                             LMUY=tyre.coefficient("LMUY") * road.friction).params


@functools.cache
def _rhs(plant: Plant):
    outputs_, derivatives_ = plant.outputs, plant.derivatives

    @njit
    def rhs(x, u, vp, tp, rp, dx, aux):
        outputs_(x, u, vp, tp, rp, aux)
        derivatives_(x, u, vp, tp, aux, dx)

    return rhs


def rhs_for(vehicle, road=None, braking: bool = True):
    """The whole right-hand side of ``vehicle``'s model on ``road`` (default uniform),
    ``rhs(x, u, vp, tp, rp, dx, aux)``: the outputs, then the layout's derivatives. Time
    derivative ``dx`` of the state ``x`` under inputs ``u`` on the packed road ``rp``, with
    ``tp`` from :func:`tyre_params`; fills ``aux``."""
    return _rhs(plant_for(vehicle, road, braking))


@njit
def _motor_torque_limits(vp, m, omega, out):
    for i in range(omega.size):
        out[i] = motor_torque_limit(vp, m, omega[i])


def motor_torque_limits(vehicle, motor: str, omega) -> np.ndarray:
    """:func:`motor_torque_limit` of ``vehicle``'s motor ``motor`` (``"rr"``, ``"rear"``, ...)
    at its speeds ``omega`` (rad/s, any shape): the kernel the simulation uses, for analysis
    in Python."""
    if motor not in vehicle.powertrain.motor_names:
        raise ValueError(f"{vehicle.name} has no motor '{motor}' (its motors: {', '.join(vehicle.powertrain.motor_names)})")
    w = np.ascontiguousarray(omega, dtype=np.float64)
    out = np.empty(w.size)
    _motor_torque_limits(pack_vehicle(vehicle, vehicle.magic_formula()), MOTORS.index(motor), w.ravel(), out)
    return out.reshape(w.shape)


def sprung_height_above_roll_axis(vehicle) -> float:
    """h_s: height of the sprung-mass CG above the roll axis at the sprung CG's station (m,
    docs/model.md section 3.5, E10d): the lever of the sprung mass's inertial force m_s ay
    and of its weight m_s g sin(phi) about the roll axis. Negative if the roll axis is above
    the sprung CG (the body then leans into the turn)."""
    c, s = vehicle.chassis, vehicle.suspension
    l = c.wheelbase_m
    h_ms = (c.mass_kg * c.cg_height_m - c.unsprung_mass_front_kg * c.unsprung_cg_height_front_m
            - c.unsprung_mass_rear_kg * c.unsprung_cg_height_rear_m) / c.sprung_mass_kg
    lr_s = (c.mass_kg * c.lr_m - c.unsprung_mass_front_kg * l) / c.sprung_mass_kg  # sprung CG to rear axle
    e_s = (s.roll_centre_height_front_m * lr_s + s.roll_centre_height_rear_m * (l - lr_s)) / l
    return h_ms - e_s


def axle_transfer_per_ay(vehicle) -> tuple[float, float]:
    """(front, rear) load-transfer moment of each axle per m/s^2 of ay that does not pass the
    roll springs (kg m, E10b-E10c): the sprung mass's share m_s lr_s / l (front) or
    m_s lf_s / l (rear) at the roll centre, plus the unsprung mass at its height."""
    c, s = vehicle.chassis, vehicle.suspension
    l = c.wheelbase_m
    lr_s = (c.mass_kg * c.lr_m - c.unsprung_mass_front_kg * l) / c.sprung_mass_kg
    share_f = c.sprung_mass_kg * lr_s / l
    share_r = c.sprung_mass_kg - share_f
    return (share_f * s.roll_centre_height_front_m + c.unsprung_mass_front_kg * c.unsprung_cg_height_front_m,
            share_r * s.roll_centre_height_rear_m + c.unsprung_mass_rear_kg * c.unsprung_cg_height_rear_m)


def roll_lever_arms(vehicle) -> tuple[float, float]:
    """(front, rear) lever of the lateral tyre forces in the roll equation E3c (m): the roll
    moment is m_s h_s ay = (m_s h_s / m) sum Fy, so every tyre force has the lever
    m_s h_s / m (docs/model.md section 3.7); the forces at the roll centres add none."""
    c = vehicle.chassis
    lever = c.sprung_mass_kg * sprung_height_above_roll_axis(vehicle) / c.mass_kg
    return lever, lever


def static_loads(vehicle) -> np.ndarray:
    """Static normal load of each wheel (N), wheels 1..4."""
    c = vehicle.chassis
    l = c.wheelbase_m
    nf = c.mass_kg * G * c.lr_m / (2 * l)
    nr = c.mass_kg * G * c.lf_m / (2 * l)
    return np.array([nf, nf, nr, nr])


def straight_running_state(vehicle, speed_mps: float, tyre=None, vp: np.ndarray | None = None) -> np.ndarray:
    """Initial state: straight running at ``speed_mps`` as a fixed point of the model
    (docs/model.md section 3.11): the motors at :func:`drive_trim` (together they balance
    the rolling resistance of all four wheels), each wheel at the slip whose tyre force
    balances its own drive and rolling-resistance torques, so sum Fx = 0 and nothing
    changes; a limited-slip clutch stuck (the wheels of the axle turn alike). ``tyre`` and
    ``vp``: the vehicle's tyre model and packed parameters if the caller has them already
    (a Simulation does; packing them again was most of this function's time)."""
    x = np.zeros(N_STATE)
    x[S_VX] = speed_mps
    tyre = vehicle.magic_formula() if tyre is None else tyre
    vp = pack_vehicle(vehicle, tyre) if vp is None else vp
    tp = tyre.params
    rw, arm = vehicle.wheels.radius_m, vehicle.wheels.rolling_resistance_arm_m
    per_wheel = trim_torque_per_wheel(vehicle)
    driven = vehicle.powertrain.driven_wheels()
    for i, (w, fz) in enumerate(zip(("fl", "fr", "rr", "rl"), static_loads(vehicle))):
        fx = ((per_wheel if w in driven else 0.0) - arm * fz) / rw  # E19 with dw/dt = 0
        side = vp[V_SIDE_L] if i in (0, 3) else vp[V_SIDE_R]
        kappa = _trim_slip(tp, fz, fx, speed_mps, vp[V_PRES], side)
        x[S_W1 + i] = speed_mps * (1.0 + kappa) / rw  # E7 solved for w
    for m, torque in drive_trim(vehicle).items():
        x[S_TM + MOTORS.index(m)] = torque
    for a, axle in enumerate(AXLE_NAMES):
        diff = getattr(vehicle.powertrain.differentials, axle)
        x[S_LOCK + a] = 1.0 if diff is not None and diff.type == "limited-slip" else 0.0
    return x


@njit
def _trim_slip(tp, fz, fx, speed_mps, pressure, side):
    """The slip ratio at which the tyre gives ``fx`` (N) at load ``fz``, no side slip or
    camber: Newton on the tyre's own Fx(kappa) with a forward difference, 8 steps (it
    converges in 2-3). Compiled, as every start of a run calls it four times (in Python its
    64 tyre calls were ~50 us of a 5 ms run)."""
    kappa = 0.0
    for _ in range(8):
        f0 = mf_fx_fy(tp, fz, kappa, 0.0, 0.0, speed_mps, pressure, side)[0]
        f1 = mf_fx_fy(tp, fz, kappa + 1e-6, 0.0, 0.0, speed_mps, pressure, side)[0]
        kappa -= (f0 - fx) * 1e-6 / (f1 - f0)
    return kappa


def drive_trim(vehicle) -> dict[str, float]:
    """Torque of each motor (N m) for straight running at constant speed: together they
    balance the rolling resistance a N of all four wheels at static load, a m g, shared
    equally by the driven wheels (an axle motor drives two)."""
    per_wheel = vehicle.wheels.rolling_resistance_arm_m * vehicle.chassis.mass_kg * G / len(
        vehicle.powertrain.driven_wheels())
    return {m: per_wheel * (2.0 if m in AXLE_NAMES else 1.0) for m in vehicle.powertrain.motor_names}


def trim_torque_per_wheel(vehicle) -> float:
    """The drive torque per driven wheel of :func:`drive_trim` (what a speed unit's
    integrator starts from)."""
    return vehicle.wheels.rolling_resistance_arm_m * vehicle.chassis.mass_kg * G / len(
        vehicle.powertrain.driven_wheels())
