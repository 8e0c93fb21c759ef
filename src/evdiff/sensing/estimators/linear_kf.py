"""Kalman filter on the linear single-track model, scheduled on vx (docs/sensing.md section 3.2).

State x = (beta, r), input delta (the sensed steer), measurements the sensed yaw rate and
lateral acceleration::

    x' = x + ts (A(vx) x + B(vx) delta) + w        (forward Euler at the controller's ts)
    z  = [r, ay]:  r = r,  ay = c_beta beta + c_r r + d delta

A, B, c, d are those of :class:`evdiff.models.linear.LinearModel` without roll coupling
(the bicycle model: roll neither steers nor cambers the tyres), tabulated over speed and
interpolated at the estimated vx. The torque difference a controller applies is not an
input here (the estimator does not see the command): its yaw moment is what the process
noise on r stands for, and the measured r corrects it. The two measurements are taken one
after the other (scalar updates, same result as the joint update with a diagonal R).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import CheckedModel, plausible
from evdiff._tables import interp_clamped
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import M_AY, M_BETA, M_DELTA, M_R, M_VX, M_VY
from evdiff.sensing.estimators.kinematic import SP_TS, SP_VMIN, SPEED, speed, speed_values

NAME = "linear-kf"


class Settings(CheckedModel):
    """The linear_kf estimator's settings (finite, within their physical bounds). Plausible: each noise std from 1e-6 (a filter trusting a value 1e6 x more than
    another is numerically singular) up to the size of the signal itself (1 rad/s of
    gyro noise, 10 m/s^2 of ay noise, process noise to 10 rad/sqrt(s) and 100 rad/s/sqrt(s));
    a minimum speed of 0.1 to 20 m/s."""

    process_noise_beta: float = Field(
        default=0.05, gt=0, json_schema_extra=plausible(1e-6, 10.0), description="rad/sqrt(s): white noise on dbeta/dt, what the linear tyre misses "
        "(tyres beyond their linear range, load transfer); per sample variance q^2 ts")
    process_noise_yaw_rate: float = Field(
        default=1.0, gt=0, json_schema_extra=plausible(1e-6, 100.0), description="rad/s/sqrt(s): white noise on dr/dt, large because the yaw moment of "
        "the torque difference (unknown here) enters there")
    yaw_rate_noise: float = Field(
        default=0.005, gt=0, json_schema_extra=plausible(1e-6, 1.0), description="rad/s: std of the r measurement as the filter takes it (gyro noise "
        "0.0017 and bias 0.0035 of an automotive gyro)")
    lateral_acceleration_noise: float = Field(
        default=0.5, gt=0, json_schema_extra=plausible(1e-6, 10.0), description="m/s^2: std of the ay measurement, sensor noise and bias (0.1) plus "
        "the linear model's own error in ay, which grows with |ay|")
    min_speed_mps: float = Field(default=2.0, gt=0, json_schema_extra=plausible(0.1, 20.0), description="below this beta is held at 0")
    speed_source: Literal["wheels", "gnss"] = Field(default="wheels", description="vx from the wheels or the GNSS, as the kinematic estimator")


OWN = Layout("linear Kalman filter", [
    Row("process_noise_beta", "rad/s^0.5", "q_beta"),
    Row("process_noise_yaw_rate", "rad/s^1.5", "q_r"),
    Row("yaw_rate_noise", "rad/s", "sigma_r"),
    Row("lateral_acceleration_noise", "m/s^2", "sigma_ay"),
    Row("schedule_at", "-", "index where the schedule table starts in the packed vector"),
    Row("schedule_n", "-", "rows of the schedule"),
])
Q_B, Q_R, R_R, R_AY, TAB_AT, TAB_N = (OWN[r.name] for r in OWN)
COLUMNS = (
    Row("speed_mps", "m/s", "schedule speed"),
    Row("a_bb", "1/s", "A[beta, beta]"), Row("a_br", "-", "A[beta, r]"),
    Row("a_rb", "1/s^2", "A[r, beta]"), Row("a_rr", "1/s", "A[r, r]"),
    Row("b_b", "1/s", "B[beta, delta]"), Row("b_r", "1/s^2", "B[r, delta]"),
    Row("c_b", "m/s^2", "ay per rad of beta"), Row("c_r", "m/s", "ay per rad/s of r"),
    Row("d", "m/s^2", "ay per rad of steer"))
C_ABB, C_ABR, C_ARB, C_ARR, C_BB, C_BR, C_CB, C_CR, C_D = range(1, 10)
PARAMS = Layout.join("linear-kf parameters", [("speed", SPEED), ("linear_kf", Layout("linear kf", OWN.rows,
                                                                                    Table("schedule_n", COLUMNS)))])
P_SPEED, P_OWN = PARAMS.offset("speed"), PARAMS.offset("linear_kf")

STATE = Layout("linear-kf state", [
    Row("vx_mps", "m/s", "estimated vx"),
    Row("beta_rad", "rad", "estimated side slip"),
    Row("yaw_rate_radps", "rad/s", "estimated yaw rate"),
    Row("p_bb", "rad^2", "covariance beta beta"),
    Row("p_br", "rad^2/s", "covariance beta r"),
    Row("p_rr", "rad^2/s^2", "covariance r r"),
])
K_VX, K_B, K_R, K_PBB, K_PBR, K_PRR = (STATE[r.name] for r in STATE)


def schedule(vehicle) -> np.ndarray:
    """The bicycle model's (A, B, c, d) over 3-45 m/s (every 0.5 m/s), one row per speed."""
    from evdiff.models.linear import DEFAULT_SCHEDULE_SPEEDS, LinearModel

    base = LinearModel.from_vehicle(vehicle, float(DEFAULT_SCHEDULE_SPEEDS[0]), roll_coupling=False)
    rows = []
    for v in DEFAULT_SCHEDULE_SPEEDS:
        a, b, c, d = base.with_speed(float(v)).state_space()
        rows.append([v, a[0, 0], a[0, 1], a[1, 0], a[1, 1], b[0, 0], b[1, 0], c[3, 0], c[3, 1], d[3, 0]])
    return np.array(rows, dtype=np.float64)


def own_values(settings: Settings) -> dict[str, float]:
    return {k: getattr(settings, k) for k in ("process_noise_beta", "process_noise_yaw_rate", "yaw_rate_noise",
                                              "lateral_acceleration_noise")}


def pack(vehicle, ts: float, settings: Settings | None = None) -> np.ndarray:
    s = settings or Settings()
    values = {f"speed.{k}": v for k, v in speed_values(vehicle, ts, s.speed_source, s.min_speed_mps).items()}
    values.update({f"linear_kf.{k}": v for k, v in own_values(s).items()})
    values["linear_kf.schedule_at"] = PARAMS.size
    return PARAMS.pack(values, schedule(vehicle))


P0_BETA, P0_R = 0.01, 0.01  # rad, rad/s: the car starts straight, known to about this


def initial_values(vx0: float) -> dict[str, float]:
    return {"vx_mps": vx0, "beta_rad": 0.0, "yaw_rate_radps": 0.0, "p_bb": P0_BETA ** 2, "p_br": 0.0,
            "p_rr": P0_R ** 2}


def initial_state(ep: np.ndarray, vx0: float) -> np.ndarray:
    return STATE.pack(initial_values(vx0))


@njit(inline="always")
def filter_step(ep, ps, po, es, ks, meas, vx):
    """One predict-update of the filter (speed block at ``ps``, own rows at ``po``, state
    at ``ks``) at the speed ``vx``. Returns beta."""
    ts = ep[ps + SP_TS]
    if vx < ep[ps + SP_VMIN]:
        es[ks + K_B] = 0.0
        es[ks + K_R] = meas[M_R]
        return 0.0
    at, n = int(ep[po + TAB_AT]), int(ep[po + TAB_N])
    abb = interp_clamped(ep, at, n, vx, C_ABB)
    abr = interp_clamped(ep, at, n, vx, C_ABR)
    arb = interp_clamped(ep, at, n, vx, C_ARB)
    arr = interp_clamped(ep, at, n, vx, C_ARR)
    bb = interp_clamped(ep, at, n, vx, C_BB)
    br = interp_clamped(ep, at, n, vx, C_BR)
    cb = interp_clamped(ep, at, n, vx, C_CB)
    cr = interp_clamped(ep, at, n, vx, C_CR)
    dd = interp_clamped(ep, at, n, vx, C_D)
    d = meas[M_DELTA]
    b, r = es[ks + K_B], es[ks + K_R]
    # predict: x' = F x + G delta, F = I + ts A
    f11, f12, f21, f22 = 1.0 + ts * abb, ts * abr, ts * arb, 1.0 + ts * arr
    b, r = f11 * b + f12 * r + ts * bb * d, f21 * b + f22 * r + ts * br * d
    p11, p12, p22 = es[ks + K_PBB], es[ks + K_PBR], es[ks + K_PRR]
    t11, t12 = f11 * p11 + f12 * p12, f11 * p12 + f12 * p22
    t21, t22 = f21 * p11 + f22 * p12, f21 * p12 + f22 * p22
    p11 = t11 * f11 + t12 * f12 + ep[po + Q_B] ** 2 * ts
    p12 = t11 * f21 + t12 * f22
    p22 = t21 * f21 + t22 * f22 + ep[po + Q_R] ** 2 * ts
    # update with r: h = (0, 1)
    s = p22 + ep[po + R_R] ** 2
    k1, k2 = p12 / s, p22 / s
    e = meas[M_R] - r
    b, r = b + k1 * e, r + k2 * e
    p11, p12, p22 = p11 - k1 * p12, p12 - k1 * p22, p22 - k2 * p22
    # update with ay: h = (cb, cr)
    h1, h2 = cb, cr
    ph1, ph2 = p11 * h1 + p12 * h2, p12 * h1 + p22 * h2
    s = h1 * ph1 + h2 * ph2 + ep[po + R_AY] ** 2
    k1, k2 = ph1 / s, ph2 / s
    e = meas[M_AY] - (cb * b + cr * r + dd * d)
    b, r = b + k1 * e, r + k2 * e
    p11, p12, p22 = p11 - k1 * ph1, p12 - k1 * ph2, p22 - k2 * ph2
    es[ks + K_B], es[ks + K_R] = b, r
    es[ks + K_PBB], es[ks + K_PBR], es[ks + K_PRR] = p11, p12, p22
    return b


@njit
def estimate(ep, es, meas):
    """Linear Kalman filter estimate of beta, vy, vx, written over the measurement's rows."""
    vx = speed(ep, P_SPEED, meas, es[K_VX] * math.tan(es[K_B]))
    es[K_VX] = vx
    b = filter_step(ep, P_SPEED, P_OWN, es, 0, meas, vx)
    meas[M_VX] = vx
    meas[M_VY] = vx * math.tan(b)
    meas[M_BETA] = b
