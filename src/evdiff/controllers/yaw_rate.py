"""Yaw-rate controllers: a reference yaw rate from a target understeer gradient, bounded by
the grip, tracked by a torque difference dT (docs/controllers.md section 10).

    r_ref = vx delta / (l + K_t vx^2),   abs(r_ref) <= mu g / vx

* ``yaw-rate-pi``: dT = H(vx) (kp e + ki integral(e dt)) + dT_ff, e = r_ref - r, with
  H = R / (dr/dFx) the linear model's steady torque per yaw rate and the feed-forward
  dT_ff = H (r_ref - (dr/ddelta) delta) the steady torque difference that makes r_ref in
  the linear model; anti-windup and the low-speed hand-over as the side-slip PID.
* ``yaw-rate-smc``: sliding mode on s = r - r_ref: dT = dT_eq - K sat(s / Phi), dT_eq
  the torque difference that makes dr/dt = 0 in the linear model's yaw equation
  (dr/dt = a21 beta + a22 r + a23 phi + a24 p + b21 delta + b22 dFx), with the boundary
  layer Phi against chattering.

Both schedule the linear model (:mod:`evdiff.models.linear`) over speed, share dT over
the axles with :func:`~evdiff.controllers.split.split` and take the base torque from the
speed unit.
"""

from __future__ import annotations

import functools

import numpy as np
from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import plausible
from evdiff._tables import interp_clamped
from evdiff.controllers import slip_limit, speed, yaw_moment
from evdiff.controllers.base import COMMON, COMMON_STATE, K_FIRST, P_TS, Section, TorqueVectoring
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import M_BETA, M_DELTA, M_P, M_PHI, M_R, M_VX, VEHICLE
from evdiff.models.vehicle import G

V_LF, V_LR = VEHICLE["lf_m"], VEHICLE["lr_m"]
#: below this speed the grip bound mu g / vx is taken at this speed (m/s): the model's
#: valid range starts at 1 m/s (docs/metrics.md section 4), and the hand-over has faded
#: the controller out long before
_V_FLOOR_MPS = 1.0


# ---------------------------------------------------------------------------- settings
class YawReference(yaw_moment.TailSettings):
    """The reference yaw rate and what both yaw-rate controllers share (the hand-over, |dT|
    limit and front share are the shared tail's, yaw_moment.TailSettings).

    Plausible: an understeer gradient up to 0.1 rad/(m/s^2) (road cars 0.002-0.01; 0.1 is
    a car that hardly turns above 5 m/s), a mu of 0.05 (ice) to 5 (fsae-ev's rig fit has
    3.1), a reference lag up to 1 s (longer than any steering manoeuvre's rise)."""

    understeer_gradient_rad_per_mps2: float = Field(
        default=0.0, ge=0, json_schema_extra=plausible(0.0, 0.1),
        description="target understeer gradient K_t (rad per m/s^2): r_ref = vx delta / (l + K_t vx^2). "
                    "Default 0: neutral steer, the paper's reference r* = vx delta / l. Not below 0: an "
                    "oversteering target has a critical speed sqrt(l/-K_t) where r_ref becomes infinite")
    friction_coefficient: float | None = Field(
        default=None, gt=0, json_schema_extra=plausible(0.05, 5.0),
        description="mu of the grip bound abs(r_ref) <= mu g / vx (a steady turn has ay = vx r <= mu g). "
                    "Default (none given): the tyre's peak lateral friction mu_y at the static wheel load, "
                    "the smaller of the two axles' (3.1 for fsae-ev's rig fit): no steady turn can exceed it")
    reference_time_constant_s: float = Field(
        default=0.05, ge=0, json_schema_extra=plausible(0.0, 1.0),
        description="tau of the first-order filter the reference passes through (0: none). Default 0.05 s: the "
                    "linear car's own start, (dr/ddelta) / b21 = 51 ms at 15 m/s for fsae-ev (the steady yaw rate "
                    "over the yaw acceleration a steer step gives), so the reference does not ask for a faster "
                    "turn-in than the steering gives, which would ask the inner wheels for more braking than "
                    "they can carry (a step reference locks a wheel of fsae-ev-awd)")


class YawRatePI(Section):
    """yaw-rate-pi: PI on e = r_ref - r, gains per unit of the scheduled torque per yaw rate H.
    Plausible: kp up to 100, ki up to 1000 1/s (1/ki down to one 1 kHz sample), as side_slip's."""

    kp: float = Field(
        default=1.0, ge=0, json_schema_extra=plausible(0.0, 100.0),
        description="proportional gain, times H (N m per rad/s): 1 halves a static yaw-rate error before the "
                    "integral acts, a torque the inner wheel can carry in the 0.1 rad step")
    ki_per_s: float = Field(
        default=5.0, ge=0, json_schema_extra=plausible(0.0, 1000.0),
        description="integral gain (1/s), times H: the error decays at about ki/(1+kp) = 2.5 1/s, so a step's "
                    "error is under 1 % of r_ref one second after the onset")
    feedforward: bool = Field(
        default=True, description="add the linear model's steady torque difference that makes r_ref")


class YawRateSMC(Section):
    """yaw-rate-smc: sliding mode on s = r - r_ref. Plausible: K from 1 N m to 1e5 N m (as the
    |dT| limit), Phi from 1e-7 rad/s (in effect the bare sign switch, which one may want to
    compare with) to 10 rad/s (past any car's yaw rate: no switch at all)."""

    switching_gain_Nm: float = Field(
        default=400.0, gt=0, json_schema_extra=plausible(1.0, 1e5),
        description="K (N m): the switching torque difference; about twice the ~200 N m the nonlinear car's "
                    "understeer in the 0.1 rad step needs beyond the linear equivalent control, and below the "
                    "motors' cap, so the switching term dominates the model error without saturating")
    boundary_layer_radps: float = Field(
        default=0.02, gt=0, json_schema_extra=plausible(1e-7, 10.0),
        description="Phi (rad/s): inside abs(s) < Phi the switch is the linear K/Phi (20000 N m s/rad, a yaw "
                    "pole near -(b22/R)(K/Phi) = -210 1/s, a fifth of the 1 kHz sampling rate), which stops "
                    "the chattering of a pure sign switch; 2 % of the 0.1 rad step's r*")


# ---------------------------------------------------------------------------- layouts
REF_SECTION, PI_SECTION, SMC_SECTION = "yaw_reference", "yaw_rate_pi", "yaw_rate_smc"
REF = Layout("yaw reference", [
    Row("understeer_gradient_rad_per_mps2", "rad/(m/s^2)", "target understeer gradient K_t"),
    Row("friction_coefficient", "-", "mu of the grip bound mu g / vx"),
    Row("reference_time_constant_s", "s", "tau of the reference filter"),
    *yaw_moment.TAIL,
    Row("schedule_n", "-", "rows of the speed schedule"),
], table=Table("schedule_n", (
    Row("speed_mps", "m/s", "schedule speed"),
    Row("yaw_rate_per_steer_per_s", "1/s", "linear model's steady dr/ddelta (Z3/Z0)"),
    Row("torque_per_yaw_rate_Nms_per_rad", "N m s/rad", "H = R / (dr/dFx): steady dT per rad/s of yaw rate"),
    Row("a21_per_s2", "1/s^2", "yaw equation: dr/dt per rad of beta"),
    Row("a22_per_s", "1/s", "yaw equation: dr/dt per rad/s of r"),
    Row("a23_per_s2", "1/s^2", "yaw equation: dr/dt per rad of roll"),
    Row("a24_per_s", "1/s", "yaw equation: dr/dt per rad/s of roll rate"),
    Row("b21_per_s2", "1/s^2", "yaw equation: dr/dt per rad of steer"),
    Row("b22_per_Nms2", "1/(N m s^2)", "yaw equation: dr/dt per N m of dT (b22 / R)"),
)))
RK, RMU, RTAU, RN = (REF[n] for n in (
    "understeer_gradient_rad_per_mps2", "friction_coefficient", "reference_time_constant_s", "schedule_n"))
R_TAIL = yaw_moment.tail_at(REF)
C_RPD, C_H, C_A21, C_A22, C_A23, C_A24, C_B21, C_B22 = range(1, 9)

PI_OWN = Layout("yaw-rate PI gains", [
    Row("kp", "-", "proportional gain, times H"),
    Row("ki_per_s", "1/s", "integral gain, times H"),
    Row("feedforward", "flag", "1: add the steady dT of r_ref")])
SMC_OWN = Layout("yaw-rate SMC gains", [
    Row("switching_gain_Nm", "N m", "K"),
    Row("boundary_layer_radps", "rad/s", "Phi")])
PI_KP, PI_KI, PI_FF = PI_OWN["kp"], PI_OWN["ki_per_s"], PI_OWN["feedforward"]
SMC_K, SMC_PHI = SMC_OWN["switching_gain_Nm"], SMC_OWN["boundary_layer_radps"]


def _params(title, own_section, own):
    p = Layout.join(title, [("", COMMON), (speed.SECTION, speed.PARAMS), (slip_limit.SECTION, slip_limit.PARAMS),
                            (own_section, own), (REF_SECTION, REF)])
    return p, p.offset(speed.SECTION), p.offset(slip_limit.SECTION), p.offset(own_section), p.offset(REF_SECTION)


PI_PARAMS, PI_P_SPEED, PI_P_SLIP, PI_P_OWN, PI_P_REF = _params("yaw-rate PI parameters", PI_SECTION, PI_OWN)
SMC_PARAMS, SMC_P_SPEED, SMC_P_SLIP, SMC_P_OWN, SMC_P_REF = _params("yaw-rate SMC parameters", SMC_SECTION, SMC_OWN)
PI_P_TABLE, SMC_P_TABLE = PI_PARAMS.size, SMC_PARAMS.size

PI_STATE = Layout.join("yaw-rate PI state", [
    ("", COMMON_STATE), (speed.SECTION, speed.STATE),
    (PI_SECTION, Layout("yaw-rate unit", [Row("integral_rad", "rad", "integral of e = r_ref - r"),
                                          Row("reference_radps", "rad/s", "filtered reference r_ref")]))])
PI_S_SPEED = PI_STATE.offset(speed.SECTION)
K_I, PI_K_REF = PI_STATE[f"{PI_SECTION}.integral_rad"], PI_STATE[f"{PI_SECTION}.reference_radps"]
SMC_STATE = Layout.join("yaw-rate SMC state", [
    ("", COMMON_STATE), (speed.SECTION, speed.STATE),
    (SMC_SECTION, Layout("yaw-rate unit", [Row("reference_radps", "rad/s", "filtered reference r_ref")]))])
SMC_S_SPEED = SMC_STATE.offset(speed.SECTION)
SMC_K_REF = SMC_STATE[f"{SMC_SECTION}.reference_radps"]


# ---------------------------------------------------------------------------- kernels
@njit(inline="always")
def reference(cp, p_ref, cs, k_ref, vp, meas, first):
    """The reference, its rate and its steady value (rad/s, rad/s^2, rad/s): r_ss = vx delta / (l + K_t vx^2) within
    +/- mu g / max(vx, 1 m/s), through the first-order filter tau dr_ref/dt = r_ss - r_ref
    (backward Euler; it starts at the measured yaw rate)."""
    vx = meas[M_VX]
    l = vp[V_LF] + vp[V_LR]
    r_ss = vx * meas[M_DELTA] / (l + cp[p_ref + RK] * vx * vx)
    r_max = cp[p_ref + RMU] * G / max(abs(vx), _V_FLOOR_MPS)
    r_ss = min(max(r_ss, -r_max), r_max)
    tau = cp[p_ref + RTAU]
    if tau <= 0.0:
        cs[k_ref] = r_ss
        return r_ss, 0.0, r_ss
    if first:
        cs[k_ref] = meas[M_R]
    ts = cp[P_TS]
    cs[k_ref] += ts / (tau + ts) * (r_ss - cs[k_ref])
    return cs[k_ref], (r_ss - cs[k_ref]) / tau, r_ss


@njit
def step_pi(cp, cs, vp, meas, cmd):
    """One sample of yaw-rate-pi (see the module docstring)."""
    ts = cp[P_TS]
    n = int(cp[PI_P_REF + RN])
    vx, delta = meas[M_VX], meas[M_DELTA]
    first = cs[K_FIRST] != 0.0
    r_ref, _, r_ss = reference(cp, PI_P_REF, cs, PI_K_REF, vp, meas, first)
    e = r_ref - meas[M_R]
    h = interp_clamped(cp, PI_P_TABLE, n, vx, C_H)
    i_new = cs[K_I] + e * ts
    ff = 0.0
    if cp[PI_P_OWN + PI_FF] != 0.0:
        # the steady dT for the steady target: the filter shapes the feedback's target only
        ff = h * (r_ss - interp_clamped(cp, PI_P_TABLE, n, vx, C_RPD) * delta)
    fade = yaw_moment.fade(cp, PI_P_REF + R_TAIL, vx)
    dt_cmd = fade * (h * (cp[PI_P_OWN + PI_KP] * e + cp[PI_P_OWN + PI_KI] * i_new) + ff)
    dt_cmd, achieved = yaw_moment.command(cp, cs, vp, meas, cmd, PI_P_SPEED, PI_S_SPEED, PI_P_SLIP,
                                          PI_P_REF + R_TAIL, first, dt_cmd)
    cs[K_I] = yaw_moment.kept_integral(i_new, cs[K_I], h * e, dt_cmd, achieved, fade)


@njit
def step_smc(cp, cs, vp, meas, cmd):
    """One sample of yaw-rate-smc (see the module docstring)."""
    n = int(cp[SMC_P_REF + RN])
    vx, delta, r = meas[M_VX], meas[M_DELTA], meas[M_R]
    first = cs[K_FIRST] != 0.0
    r_ref, r_ref_rate, _ = reference(cp, SMC_P_REF, cs, SMC_K_REF, vp, meas, first)
    s = r - r_ref
    # the linear model's yaw acceleration without a torque difference, and the dT that makes
    # it the reference's (ds/dt = 0)
    b = SMC_P_TABLE
    free = (interp_clamped(cp, b, n, vx, C_A21) * meas[M_BETA] + interp_clamped(cp, b, n, vx, C_A22) * r
            + interp_clamped(cp, b, n, vx, C_A23) * meas[M_PHI] + interp_clamped(cp, b, n, vx, C_A24) * meas[M_P]
            + interp_clamped(cp, b, n, vx, C_B21) * delta)
    dt_eq = (r_ref_rate - free) / interp_clamped(cp, b, n, vx, C_B22)
    sat = min(max(s / cp[SMC_P_OWN + SMC_PHI], -1.0), 1.0)
    dt_cmd = yaw_moment.fade(cp, SMC_P_REF + R_TAIL, vx) * (dt_eq - cp[SMC_P_OWN + SMC_K] * sat)
    yaw_moment.command(cp, cs, vp, meas, cmd, SMC_P_SPEED, SMC_S_SPEED, SMC_P_SLIP, SMC_P_REF + R_TAIL, first,
                       dt_cmd)


# ---------------------------------------------------------------------------- classes
class _YawRateBase(yaw_moment.SpeedTrimmed, TorqueVectoring):
    """What the two share: the refusal, the schedule, the derived grip, the trimmed start."""



    def settings(self, vehicle) -> dict:
        s = super().settings(vehicle)
        key = f"{REF_SECTION}.friction_coefficient"
        if s[key] is None:
            s[key] = tyre_peak_friction(vehicle)
        return s

    def table(self, vehicle):
        return _schedule(vehicle)


class YawRatePIController(_YawRateBase):
    """PI on the yaw-rate error with the linear model's feed-forward, gain scheduled on speed."""

    name = "yaw-rate-pi"
    PARAMS, STATE = PI_PARAMS, PI_STATE
    SECTIONS = {PI_SECTION: YawRatePI, REF_SECTION: YawReference, speed.SECTION: speed.SpeedUnit,
                slip_limit.SECTION: slip_limit.SlipLimit}
    kernel = staticmethod(step_pi)


class YawRateSMCController(_YawRateBase):
    """Sliding mode on s = r - r_ref with the linear model's equivalent control."""

    name = "yaw-rate-smc"
    PARAMS, STATE = SMC_PARAMS, SMC_STATE
    SECTIONS = {SMC_SECTION: YawRateSMC, REF_SECTION: YawReference, speed.SECTION: speed.SpeedUnit,
                slip_limit.SECTION: slip_limit.SlipLimit}
    kernel = staticmethod(step_smc)


def tyre_peak_friction(vehicle) -> float:
    """The default mu: the tyre's peak lateral friction at the static wheel load, the
    smaller of the front and rear axles' (at the vehicle's pressure and road grip)."""
    from evdiff.models.vehicle import static_loads

    tyre = vehicle.magic_formula()
    at = {} if vehicle.tyre.pressure_Pa is None else {"pressure": vehicle.tyre.pressure_Pa}
    loads = static_loads(vehicle)
    return float(min(tyre.peak_friction(float(loads[i]), **at)[1] for i in (0, 2)))


@functools.lru_cache(maxsize=64)
def _schedule(vehicle) -> np.ndarray:
    """The linear model over speed (columns of :data:`REF`'s table), once per vehicle."""
    from evdiff.models.linear import DEFAULT_SCHEDULE_SPEEDS, LinearModel

    base = LinearModel.from_vehicle(vehicle, float(DEFAULT_SCHEDULE_SPEEDS[0]))
    rows = []
    for v in DEFAULT_SCHEDULE_SPEEDS:
        lm = base.with_speed(float(v))
        a, b, _, _ = lm.state_space()
        per_dT = b[1, 1] / lm.wheel_radius_m  # dT = R dFx
        rows.append([v, lm.yaw_rate_per_delta, lm.wheel_radius_m / lm.yaw_rate_per_dFx,
                     a[1, 0], a[1, 1], a[1, 2], a[1, 3], b[1, 0], per_dT])
    out = np.array(rows, dtype=np.float64)
    out.flags.writeable = False
    return out
