"""Extended Kalman filter on the nonlinear single-track model with the Magic Formula lateral
forces (docs/sensing.md section 3.3).

State x = (vx, vy, r); inputs the sensed steer delta and longitudinal acceleration ax;
measurements the sensed yaw rate, lateral acceleration and the wheels' (or GNSS) speed::

    dvx/dt = ax + r vy
    dvy/dt = Fy(x, delta) / m - r vx          Fy = sum_i Fy_i cos(delta_i)
    dr/dt  = Mz(x, delta) / Iz                Mz = sum_i x_i Fy_i cos(delta_i)
    z = [r, ay, vx]:  h(x) = [r, Fy / m, vx]

Fy_i is evdiff's compiled Magic Formula (:func:`evdiff.tyre.mf61.mf_fx_fy`, the plant's
tyre, its coefficients packed at the start of the parameter vector) at each wheel's slip
angle from the wheel-centre velocity, as the plant computes it, with no longitudinal slip
and no camber. The loads add to the static ones the longitudinal transfer m h ax / l and a
lateral transfer per axle proportional to the sensed ay (each axle's share of the roll
moment by its roll stiffness, as in a steady corner). Discretised by forward Euler at ts;
the Jacobians by finite differences; the three measurements are taken one after the other.
The torque difference a controller applies is not known here: its yaw moment is covered by
the process noise on r. beta = atan(vy / vx).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import CheckedModel, plausible
from evdiff.layout import Layout, Row
from evdiff.models.layout import (
    M_AX, M_AY, M_BETA, M_DELTA, M_R, M_VX, M_VY, V_DF, V_DR, V_EF, V_ER, V_GRAV, V_H, V_HS, V_HUF,
    V_HUR, V_IZ, V_KF, V_KR, V_LF, V_LR, V_M, V_MS, V_MUF, V_MUR, V_PRES, V_SIDE_L, V_SIDE_R)
from evdiff.sensing.estimators.kinematic import SP_TS, SP_VMIN, SPEED, speed, speed_values
from evdiff.tyre.coefficients import NAMES as TYRE_NAMES
from evdiff.tyre.mf61 import mf_fx_fy

NAME = "ekf"
G = 9.81  # m/s^2, as the plant


class Settings(CheckedModel):
    """The ekf estimator's settings (finite, within their physical bounds). Plausible: each noise std from 1e-6 (a filter trusting a value 1e6 x more than
    another is numerically singular) up to the size of the signal itself (process noise to
    100, 1 rad/s of gyro noise, 10 m/s^2 of ay noise, 10 m/s of speed noise); a minimum
    speed of 0.1 to 20 m/s."""

    process_noise_vx: float = Field(default=0.5, gt=0, json_schema_extra=plausible(1e-6, 100.0), description="m/s^1.5: on dvx/dt (ax sensor error, "
                                    "grade); per-sample variance q^2 ts")
    process_noise_vy: float = Field(default=0.5, gt=0, json_schema_extra=plausible(1e-6, 100.0), description="m/s^1.5: on dvy/dt, the tyre model's "
                                    "error in Fy/m (no camber, no drive slip, approximate loads)")
    process_noise_yaw_rate: float = Field(default=1.0, gt=0, json_schema_extra=plausible(1e-6, 100.0), description="rad/s^1.5: on dr/dt, large: "
                                          "the yaw moment of the unknown torque difference enters there")
    yaw_rate_noise: float = Field(default=0.005, gt=0, json_schema_extra=plausible(1e-6, 1.0), description="rad/s: std of the r measurement as taken "
                                  "(an automotive gyro's noise 0.0017 and bias 0.0035)")
    lateral_acceleration_noise: float = Field(default=0.3, gt=0, json_schema_extra=plausible(1e-6, 10.0), description="m/s^2: std of the ay "
                                              "measurement, sensor error (~0.1) plus the model's in Fy/m")
    speed_noise: float = Field(default=0.1, gt=0, json_schema_extra=plausible(1e-6, 10.0), description="m/s: std of the wheel-speed vx (slip of the "
                               "undriven wheels, quantisation 0.017 m/s, the steer correction)")
    min_speed_mps: float = Field(default=2.0, gt=0, json_schema_extra=plausible(0.1, 20.0), description="below this beta is held at 0")
    speed_source: Literal["wheels", "gnss"] = Field(default="wheels", description="as the kinematic estimator")


TYRE = Layout("tyre coefficients", [Row(n, "-", "Magic Formula coefficient (mf61)") for n in TYRE_NAMES])
CAR = Layout("ekf vehicle", [
    Row("mass_kg", "kg", "m"), Row("yaw_inertia_kgm2", "kg m^2", "Iz"),
    Row("lf_m", "m", "CG to front axle"), Row("lr_m", "m", "CG to rear axle"),
    Row("track_front_m", "m", "df"), Row("track_rear_m", "m", "dr"), Row("cg_height_m", "m", "h"),
    Row("pressure_Pa", "Pa", "tyre inflation"), Row("side_left", "-", "tyre side of the left wheels"),
    Row("side_right", "-", "tyre side of the right wheels"),
    Row("transfer_front_kg", "kg", "front lateral load transfer per m/s^2 of ay (N per m/s^2)"),
    Row("transfer_rear_kg", "kg", "rear lateral load transfer per m/s^2 of ay"),
])
(E_M, E_IZ, E_LF, E_LR, E_DF, E_DR, E_H, E_PRES, E_SL, E_SR, E_TF, E_TR) = (CAR[r.name] for r in CAR)
NOISE = Layout("ekf noise", [
    Row("process_noise_vx", "m/s^1.5", "q_vx"), Row("process_noise_vy", "m/s^1.5", "q_vy"),
    Row("process_noise_yaw_rate", "rad/s^1.5", "q_r"), Row("yaw_rate_noise", "rad/s", "sigma_r"),
    Row("lateral_acceleration_noise", "m/s^2", "sigma_ay"), Row("speed_noise", "m/s", "sigma_vx"),
])
N_QVX, N_QVY, N_QR, N_RR, N_RAY, N_RVX = (NOISE[r.name] for r in NOISE)
# the tyre first: the Magic Formula kernel reads its coefficients at their own indices
PARAMS = Layout.join("ekf parameters", [("tyre", TYRE), ("car", CAR), ("speed", SPEED), ("noise", NOISE)])
P_CAR, P_SPEED, P_NOISE = PARAMS.offset("car"), PARAMS.offset("speed"), PARAMS.offset("noise")
assert PARAMS.offset("tyre") == 0

STATE = Layout("ekf state", [
    Row("vx_mps", "m/s", "estimated vx"), Row("vy_mps", "m/s", "estimated vy"),
    Row("yaw_rate_radps", "rad/s", "estimated r"),
    *(Row(f"p_{i}{j}", "-", "covariance entry (row, column)") for i in range(3) for j in range(3)),
    *(Row(f"tmp_{i}{j}", "-", "scratch for F P", signal=False) for i in range(3) for j in range(3)),
    *(Row(f"f_{i}{j}", "-", "scratch: the transition Jacobian", signal=False) for i in range(3) for j in range(3)),
])
K_X, K_P, K_T, K_F = STATE["vx_mps"], STATE["p_00"], STATE["tmp_00"], STATE["f_00"]


def pack(vehicle, ts: float, settings: Settings | None = None) -> np.ndarray:
    from evdiff.models.vehicle import pack_vehicle

    s = settings or Settings()
    tyre = vehicle.magic_formula()
    vp = pack_vehicle(vehicle, tyre)
    # steady lateral load transfer per axle, per m/s^2 of ay (as the plant's E10 in a steady corner):
    # the sprung mass's roll moment shared by roll stiffness, plus the roll-centre and unsprung parts
    l = vp[V_LF] + vp[V_LR]
    k_eff = vp[V_KF] + vp[V_KR] - vp[V_GRAV] * vp[V_MS] * G * vp[V_HS]
    roll_per_ay = vp[V_MS] * vp[V_HS] / k_eff
    tf = (vp[V_KF] * roll_per_ay + vp[V_MS] * vp[V_EF] * vp[V_LR] / l + vp[V_MUF] * vp[V_HUF]) / vp[V_DF]
    tr = (vp[V_KR] * roll_per_ay + vp[V_MS] * vp[V_ER] * vp[V_LF] / l + vp[V_MUR] * vp[V_HUR]) / vp[V_DR]
    values = {f"tyre.{n}": v for n, v in zip(TYRE_NAMES, tyre.params)}
    values.update({"car.mass_kg": vp[V_M], "car.yaw_inertia_kgm2": vp[V_IZ], "car.lf_m": vp[V_LF],
                   "car.lr_m": vp[V_LR], "car.track_front_m": vp[V_DF], "car.track_rear_m": vp[V_DR],
                   "car.cg_height_m": vp[V_H], "car.pressure_Pa": vp[V_PRES], "car.side_left": vp[V_SIDE_L],
                   "car.side_right": vp[V_SIDE_R], "car.transfer_front_kg": tf, "car.transfer_rear_kg": tr})
    values.update({f"speed.{k}": v for k, v in speed_values(vehicle, ts, s.speed_source, s.min_speed_mps).items()})
    values.update({f"noise.{r.name}": getattr(s, r.name) for r in NOISE})
    return PARAMS.pack(values)


P0 = (0.1, 0.05, 0.01)  # m/s, m/s, rad/s: the car starts straight at a known speed, to about this


def initial_state(ep: np.ndarray, vx0: float) -> np.ndarray:
    values = {name: 0.0 for name in STATE.names}
    values["vx_mps"] = vx0
    for i in range(3):
        values[f"p_{i}{i}"] = P0[i] ** 2
    return STATE.pack(values)


@njit
def forces(ep, vx, vy, r, delta, ax, ay):
    """(sum of the lateral forces in the body frame (N), their yaw moment (N m)) of the four
    tyres at the state (vx, vy, r) under the steer ``delta``, loads from ax and ay."""
    m, lf, lr = ep[P_CAR + E_M], ep[P_CAR + E_LF], ep[P_CAR + E_LR]
    df, dr, h = ep[P_CAR + E_DF], ep[P_CAR + E_DR], ep[P_CAR + E_H]
    l = lf + lr
    nf = m / (2.0 * l) * (G * lr - h * ax)
    nr = m / (2.0 * l) * (G * lf + h * ax)
    dnf = ep[P_CAR + E_TF] * ay
    dnr = ep[P_CAR + E_TR] * ay
    cd, sd = math.cos(delta), math.sin(delta)
    fy_sum = 0.0
    mz = 0.0
    for i in range(4):
        if i < 2:
            xi = lf
            yi = 0.5 * df if i == 0 else -0.5 * df
            c, s = cd, sd
            fz = nf - dnf if i == 0 else nf + dnf
        else:
            xi = -lr
            yi = -0.5 * dr if i == 2 else 0.5 * dr
            c, s = 1.0, 0.0
            fz = nr + dnr if i == 2 else nr - dnr
        ux = vx - yi * r
        uy = vy + xi * r
        vxi = ux * c + uy * s
        vyi = -ux * s + uy * c
        den = max(abs(vxi), 0.5)
        alpha = math.atan(vyi / den)
        side = ep[P_CAR + E_SL] if (i == 0 or i == 3) else ep[P_CAR + E_SR]
        fx, fy = mf_fx_fy(ep, max(fz, 0.0), 0.0, alpha, 0.0, vxi, ep[P_CAR + E_PRES], side)
        fyb = fx * s + fy * c
        fy_sum += fyb
        mz += xi * fyb - yi * (fx * c - fy * s)
    return fy_sum, mz


@njit
def _update(es, h0, h1, h2, innovation, var):
    """Scalar measurement update: x += K e, P -= K h P, with h = (h0, h1, h2)."""
    ph0 = es[K_P + 0] * h0 + es[K_P + 1] * h1 + es[K_P + 2] * h2
    ph1 = es[K_P + 3] * h0 + es[K_P + 4] * h1 + es[K_P + 5] * h2
    ph2 = es[K_P + 6] * h0 + es[K_P + 7] * h1 + es[K_P + 8] * h2
    s = h0 * ph0 + h1 * ph1 + h2 * ph2 + var
    k0, k1, k2 = ph0 / s, ph1 / s, ph2 / s
    es[K_X + 0] += k0 * innovation
    es[K_X + 1] += k1 * innovation
    es[K_X + 2] += k2 * innovation
    for j in range(3):
        phj = ph0 if j == 0 else (ph1 if j == 1 else ph2)
        es[K_P + 0 + j] -= k0 * phj
        es[K_P + 3 + j] -= k1 * phj
        es[K_P + 6 + j] -= k2 * phj


@njit
def estimate(ep, es, meas):
    """EKF estimate of beta, vy, vx, written over the measurement's rows."""
    ts = ep[P_SPEED + SP_TS]
    vx, vy, r = es[K_X], es[K_X + 1], es[K_X + 2]
    vx_meas = speed(ep, P_SPEED, meas, vy)
    if vx_meas < ep[P_SPEED + SP_VMIN]:
        es[K_X], es[K_X + 1], es[K_X + 2] = vx_meas, 0.0, meas[M_R]
        meas[M_VX], meas[M_VY], meas[M_BETA] = vx_meas, 0.0, 0.0
        return
    d, ax, ay = meas[M_DELTA], meas[M_AX], meas[M_AY]
    m, iz = ep[P_CAR + E_M], ep[P_CAR + E_IZ]
    fy, mz = forces(ep, vx, vy, r, d, ax, ay)
    # Jacobians of (Fy, Mz) by forward differences
    ex, ey, er = 1e-3, 1e-4, 1e-4
    fy1, mz1 = forces(ep, vx + ex, vy, r, d, ax, ay)
    fy2, mz2 = forces(ep, vx, vy + ey, r, d, ax, ay)
    fy3, mz3 = forces(ep, vx, vy, r + er, d, ax, ay)
    dfy0, dfy1, dfy2 = (fy1 - fy) / ex, (fy2 - fy) / ey, (fy3 - fy) / er
    dmz0, dmz1, dmz2 = (mz1 - mz) / ex, (mz2 - mz) / ey, (mz3 - mz) / er
    # predict (forward Euler)
    es[K_X] = vx + ts * (ax + r * vy)
    es[K_X + 1] = vy + ts * (fy / m - r * vx)
    es[K_X + 2] = r + ts * mz / iz
    f = K_F
    es[f + 0], es[f + 1], es[f + 2] = 1.0, ts * r, ts * vy
    es[f + 3], es[f + 4], es[f + 5] = ts * (dfy0 / m - r), 1.0 + ts * dfy1 / m, ts * (dfy2 / m - vx)
    es[f + 6], es[f + 7], es[f + 8] = ts * dmz0 / iz, ts * dmz1 / iz, 1.0 + ts * dmz2 / iz
    for i in range(3):  # T = F P
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += es[f + 3 * i + k] * es[K_P + 3 * k + j]
            es[K_T + 3 * i + j] = acc
    for i in range(3):  # P = T F^T + Q
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += es[K_T + 3 * i + k] * es[f + 3 * j + k]
            es[K_P + 3 * i + j] = acc
    es[K_P + 0] += ep[P_NOISE + N_QVX] ** 2 * ts
    es[K_P + 4] += ep[P_NOISE + N_QVY] ** 2 * ts
    es[K_P + 8] += ep[P_NOISE + N_QR] ** 2 * ts
    # update, linearised at the prediction: e_i = z_i - h_i(x_pred) - H_i (x - x_pred)
    xp0, xp1, xp2 = es[K_X], es[K_X + 1], es[K_X + 2]
    fyp, _ = forces(ep, xp0, xp1, xp2, d, ax, ay)
    _update(es, 0.0, 0.0, 1.0, meas[M_R] - es[K_X + 2], ep[P_NOISE + N_RR] ** 2)
    h0, h1, h2 = dfy0 / m, dfy1 / m, dfy2 / m
    pred = fyp / m + h0 * (es[K_X] - xp0) + h1 * (es[K_X + 1] - xp1) + h2 * (es[K_X + 2] - xp2)
    _update(es, h0, h1, h2, ay - pred, ep[P_NOISE + N_RAY] ** 2)
    _update(es, 1.0, 0.0, 0.0, vx_meas - es[K_X], ep[P_NOISE + N_RVX] ** 2)
    vx, vy = es[K_X], es[K_X + 1]
    meas[M_VX] = vx
    meas[M_VY] = vy
    meas[M_BETA] = math.atan(vy / max(vx, 1e-3))
