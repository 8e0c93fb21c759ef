"""LQR side-slip controller (not in the paper): state feedback on the linear roll model's
states, with integral action on the side slip, designed by ``control.lqr`` at each speed of
a schedule and interpolated on the measured speed in the kernel (docs/controllers.md, the
LQR section).

At speed vx the linear model (:mod:`evdiff.models.linear`) with the input dT (N m,
right minus left, rear-track terms) is augmented with the side-slip integral xi:

    x = [beta, r, phi, p, xi],   dxi/dt = beta

and the LQ servo about the zero-side-slip equilibrium of the steer delta is

    dT = f(vx) [ dT*(vx) delta - K(vx) (x - x_eq(vx) delta) ]     (dT* only if feedforward)
    x_eq / delta = [0, r0/delta, phi0/delta, 0, 0]       (beta = 0 in the steady turn, E24)

so in the linear model the feedback has nothing to do in a steady turn, and the integral
removes what the nonlinear tyres add. K minimises the integral of x' Q x + R dT^2 with Q, R
from Bryson's rule (each term divided by the square of its acceptable size). The speed
unit gives T_base; :func:`~evdiff.controllers.split.split` shares dT over the car's axles;
the integral is held while the motors cannot give the asked difference; below the
hand-over speed the unit fades to an open differential (the linear model degenerates as
vx -> 0).
"""

from __future__ import annotations

import functools

import numpy as np
from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import plausible
from evdiff._tables import interp_clamped
from evdiff.controllers import slip_limit, speed, yaw_moment
from evdiff.controllers.base import COMMON, COMMON_STATE, K_FIRST, P_TS, TorqueVectoring
from evdiff.errors import EvdiffInputError
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import M_BETA, M_DELTA, M_P, M_PHI, M_R, M_VX


class LQRSettings(yaw_moment.TailSettings):
    """LQR on (beta, r, phi, p, integral of beta); Q, R by Bryson's rule (1 / acceptable^2);
    the hand-over, |dT| limit and front share are the shared tail's (yaw_moment.TailSettings).

    Plausible scales: a side slip or roll of 1e-4 to 1 rad (1 rad is 57 deg, past any grip),
    a yaw rate of 1e-4 to 10 rad/s, a side-slip integral of 1e-5 to 10 rad s, a torque
    difference of 1 to 1e5 N m (as the |dT| limit); outside them the Riccati equation is
    solved for weights 1e8 apart, which says a unit slip more often than a design."""

    side_slip_scale_rad: float = Field(
        default=0.01, gt=0, json_schema_extra=plausible(1e-4, 1.0),
        description="acceptable side slip (rad), Q_beta = 1/scale^2: 0.01 rad, about the passive (equal-torque) side "
                    "slip of fsae-ev in the 0.1 rad step at 15 m/s; 0.005 rad asks the inner rear wheel for a "
                    "braking step it cannot carry (it locks in step-0.1)")
    yaw_rate_scale_radps: float = Field(
        default=2.0, gt=0, json_schema_extra=plausible(1e-4, 10.0),
        description="acceptable yaw-rate error from the zero-side-slip yaw rate (rad/s), Q_r = 1/scale^2: 2 rad/s, "
                    "twice the yaw rate of the 0.1 rad step at 15 m/s, i.e. the yaw rate is barely a goal (it is the "
                    "driver's); 0.1 rad/s makes the design fight the yaw transient and locks the inner wheel")
    side_slip_integral_scale_rad_s: float = Field(
        default=0.005, gt=0, json_schema_extra=plausible(1e-5, 10.0),
        description="acceptable integral of the side slip (rad s), Q_xi = 1/scale^2: 0.005 rad s (0.01 rad held "
                    "for 0.5 s) removes the steady side slip in a few tenths of a second; 0.002 rad s makes the "
                    "inner wheel flare in step-0.12")
    roll_scale_rad: float | None = Field(
        default=None, gt=0, json_schema_extra=plausible(1e-4, 1.0),
        description="acceptable roll (rad), Q_phi = 1/scale^2; None (the default): roll is not a goal (Q_phi = 0), "
                    "the roll states are still fed back with what the design finds")
    torque_difference_scale_Nm: float = Field(
        default=500.0, gt=0, json_schema_extra=plausible(1.0, 1e5),
        description="acceptable torque difference (N m), R = 1/scale^2: 500 N m, one motor's cap on fsae-ev; the "
                    "motors can give up to twice this (T_R = +cap, T_L = -cap) but not while they also drive")
    feedforward: bool = Field(
        default=False,
        description="add the zero-side-slip torque difference dT* delta (E24) of the equilibrium the states are "
                    "referred to; off (the default): the integral builds it up. On, the linear dT* (~490 N m at "
                    "0.1 rad and 15 m/s) arrives as a step with the steer and locks the inner rear wheel in step-0.1")


SECTION = "lqr"
OWN = Layout("LQR settings", [
    Row("side_slip_scale_rad", "rad", "Bryson scale of beta (design only)"),
    Row("yaw_rate_scale_radps", "rad/s", "Bryson scale of r (design only)"),
    Row("side_slip_integral_scale_rad_s", "rad s", "Bryson scale of the beta integral (design only)"),
    Row("torque_difference_scale_Nm", "N m", "Bryson scale of dT (design only)"),
    Row("feedforward", "flag", "1: add dT* delta"),
    *yaw_moment.TAIL,
    Row("schedule_n", "-", "rows of the speed schedule"),
], table=Table("schedule_n", (
    Row("speed_mps", "m/s", "schedule speed"),
    Row("k_beta_Nm_per_rad", "N m/rad", "K on beta"),
    Row("k_yaw_rate_Nms_per_rad", "N m s/rad", "K on r - r_eq"),
    Row("k_roll_Nm_per_rad", "N m/rad", "K on phi - phi_eq"),
    Row("k_roll_rate_Nms_per_rad", "N m s/rad", "K on p"),
    Row("k_integral_Nm_per_rad_s", "N m/(rad s)", "K on the integral of beta"),
    Row("feedforward_Nm_per_rad", "N m/rad", "dT* per rad of steer (E24)"),
    Row("yaw_rate_eq_per_rad", "1/s", "r of the zero-side-slip equilibrium per rad of steer"),
    Row("roll_eq_per_rad", "-", "phi of the zero-side-slip equilibrium per rad of steer"),
)))
FF, NSCHED = OWN["feedforward"], OWN["schedule_n"]
C_KB, C_KR, C_KPHI, C_KP, C_KI, C_FF, C_REQ, C_PHIEQ = range(1, 9)

PARAMS = Layout.join("LQR parameters", [
    ("", COMMON), (speed.SECTION, speed.PARAMS), (slip_limit.SECTION, slip_limit.PARAMS), (SECTION, OWN)])
P_SPEED, P_SLIP, P_OWN = (PARAMS.offset(b) for b in (speed.SECTION, slip_limit.SECTION, SECTION))
P_TAIL = P_OWN + yaw_moment.tail_at(OWN)
P_TABLE = PARAMS.size

STATE = Layout.join("LQR state", [
    ("", COMMON_STATE), (speed.SECTION, speed.STATE),
    (SECTION, Layout("LQR unit", [Row("integral_rad_s", "rad s", "integral of beta")]))])
S_SPEED = STATE.offset(speed.SECTION)
K_XI = STATE["lqr.integral_rad_s"]


@njit
def step(cp, cs, vp, meas, cmd):
    """One sample of the LQR (see the module docstring)."""
    ts = cp[P_TS]
    n = int(cp[P_OWN + NSCHED])
    vx = meas[M_VX]
    kb = interp_clamped(cp, P_TABLE, n, vx, C_KB)
    kr = interp_clamped(cp, P_TABLE, n, vx, C_KR)
    kphi = interp_clamped(cp, P_TABLE, n, vx, C_KPHI)
    kp = interp_clamped(cp, P_TABLE, n, vx, C_KP)
    ki = interp_clamped(cp, P_TABLE, n, vx, C_KI)
    delta = meas[M_DELTA]
    beta = meas[M_BETA]
    first = cs[K_FIRST] != 0.0
    xi_new = cs[K_XI] + beta * ts
    r_err = meas[M_R] - interp_clamped(cp, P_TABLE, n, vx, C_REQ) * delta
    phi_err = meas[M_PHI] - interp_clamped(cp, P_TABLE, n, vx, C_PHIEQ) * delta
    ff = 0.0
    if cp[P_OWN + FF] != 0.0:
        ff = interp_clamped(cp, P_TABLE, n, vx, C_FF) * delta
    fade = yaw_moment.fade(cp, P_TAIL, vx)
    dt_cmd = fade * (ff - kb * beta - kr * r_err - kphi * phi_err - kp * meas[M_P] - ki * xi_new)
    dt_cmd, achieved = yaw_moment.command(cp, cs, vp, meas, cmd, P_SPEED, S_SPEED, P_SLIP, P_TAIL, first, dt_cmd)
    cs[K_XI] = yaw_moment.kept_integral(xi_new, cs[K_XI], -ki * beta, dt_cmd, achieved, fade)


class LQR(yaw_moment.SpeedTrimmed, TorqueVectoring):
    """LQ servo on the linear model's states with integral action on beta, scheduled on speed."""

    name = "lqr"
    PARAMS, STATE = PARAMS, STATE
    SECTIONS = {SECTION: LQRSettings, speed.SECTION: speed.SpeedUnit, slip_limit.SECTION: slip_limit.SlipLimit}
    kernel = staticmethod(step)


    def table(self, vehicle):
        s = self.settings(vehicle)
        return schedule(vehicle, **{k: s[f"{SECTION}.{k}"] for k in _DESIGN})


_DESIGN = ("side_slip_scale_rad", "yaw_rate_scale_radps", "side_slip_integral_scale_rad_s", "roll_scale_rad",
           "torque_difference_scale_Nm")


def design(lin, *, side_slip_scale_rad, yaw_rate_scale_radps, side_slip_integral_scale_rad_s,
           torque_difference_scale_Nm, roll_scale_rad=None):
    """(K, A_aug, B_aug) of the LQR at one speed: ``lin`` a
    :class:`~evdiff.models.linear.LinearModel`; K = [k_beta, k_r, k_phi, k_p, k_xi] (N m per
    unit of each state) for dT = -K x on x = [beta, r, phi, p, xi], dxi/dt = beta."""
    import control

    sys = lin.to_control()
    a = np.zeros((5, 5))
    a[:4, :4] = sys.A
    a[4, 0] = 1.0
    b = np.zeros((5, 1))
    b[:4, 0] = np.asarray(sys.B)[:, 1]  # the torque-difference column
    q_phi = 0.0 if roll_scale_rad is None else 1.0 / roll_scale_rad**2
    q = np.diag([1.0 / side_slip_scale_rad**2, 1.0 / yaw_rate_scale_radps**2, q_phi, 0.0,
                 1.0 / side_slip_integral_scale_rad_s**2])
    r = np.array([[1.0 / torque_difference_scale_Nm**2]])
    try:
        k, _, _ = control.lqr(a, b, q, r)
    except Exception as err:  # noqa: BLE001 - python-control raises several kinds
        raise EvdiffInputError(f"lqr: no LQR design at {lin.speed_mps:g} m/s ({err})") from None
    return np.asarray(k, dtype=np.float64).ravel(), a, b


@functools.lru_cache(maxsize=64)
def schedule(vehicle, **weights) -> np.ndarray:
    """The speed schedule: one row per speed of the linear model's grid (3-45 m/s every
    0.5 m/s), columns as the table of :data:`OWN` (speed, K, dT*/delta, r_eq/delta,
    phi_eq/delta). Cached per vehicle and weights (~0.1 s to design)."""
    from evdiff.models.linear import DEFAULT_SCHEDULE_SPEEDS, LinearModel

    base = LinearModel.from_vehicle(vehicle, float(DEFAULT_SCHEDULE_SPEEDS[0]))
    rows = []
    for v in DEFAULT_SCHEDULE_SPEEDS:
        lin = base.with_speed(float(v))
        k, _, _ = design(lin, **weights)
        ff = lin.dT_star_per_delta
        eq = lin.steady_state(1.0, ff / lin.wheel_radius_m)  # beta = 0 there (E24)
        rows.append([float(v), *k, ff, eq["yaw_rate_radps"], eq["roll_rad"]])
    out = np.array(rows, dtype=np.float64)
    out.flags.writeable = False
    return out
