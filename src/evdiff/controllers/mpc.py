"""Linear model-predictive side-slip control (not in the paper; docs/controllers.md section
"Linear MPC").

At its own rate (``mpc.period_s``, a whole multiple of the controller sample time ts) the
controller predicts the linear roll model of :mod:`evdiff.models.linear` (states beta, r,
phi, p; the steer delta a measured disturbance held over the horizon; the torque
difference dT = R dFx the decision variable, held between MPC samples) over
``mpc.horizon_steps`` periods and solves, with OSQP, the quadratic programme

    min  sum_k (beta_k / s_beta)^2 + w_r ((r_k - r*) / s_r)^2
               + (dT_k / s_T)^2 + ((dT_k - dT_(k-1)) / s_dT)^2
    s.t. lo <= dT_k <= hi        (motor headroom at the present speed, and |dT| <= dT_max)

warm-started from the previous solution. The QP matrices are built once per speed band
(``mpc.relinearise_speed_mps``); each sample updates only the vectors. dT_0 is held until
the next MPC sample. The base torque comes from the shared speed unit every sample, and the
torques are shared out over the motors by :func:`evdiff.controllers.split.split` (then the
optional slip limiter), called from Python through small compiled helpers, so the per-motor
torques are exactly those the built-ins would make from the same T_base and dT.

The optimisation runs in Python, so this controller has no compiled kernel (``kernel =
None``): the simulator runs it through its Python-controller path.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import plausible
from evdiff.controllers import slip_limit, speed, yaw_moment
from evdiff.controllers.base import COMMON, COMMON_STATE, K_FIRST, P_TS, TorqueVectoring, command_dict
from evdiff.controllers.split import split
from evdiff.errors import EvdiffInputError
from evdiff.layout import Layout
from evdiff.models.layout import (
    AXLE_WHEEL_MOTORS, AXLE_WHEELS, M_BETA, M_DELTA, M_P, M_PHI, M_R, M_T, M_VX, M_W1, V_AXDRIVE, V_MREGEN,
    V_REAR_PER_TRACK,
)
from evdiff.models.vehicle import motor_torque_limit, vector_share


class MPCSettings(yaw_moment.TailSettings):
    """Linear MPC on the side slip (settings section ``mpc``); the hand-over (here: the |dT|
    bound fades to 0), the |dT| limit and the front share are the shared tail's
    (yaw_moment.TailSettings).

    Plausible: an MPC period of 0.1 ms to 0.5 s (slower than 0.5 s cannot follow the
    ~0.2 s side-slip modes), a horizon of up to 500 periods (the QP grows with it, and 500
    default periods are 10 s, longer than any test: 1e6 would build a QP of 4e6 states), scales as the LQR's, a yaw-rate weight
    up to 1e4, a speed band of 0.01 to 20 m/s, up to 1e6 OSQP iterations per solve."""

    period_s: float = Field(
        default=0.02, gt=0, json_schema_extra=plausible(1e-4, 0.5),
        description="MPC sample period (s): 50 Hz, ten times faster than the ~0.2 s side-slip/yaw modes at "
                    "15 m/s, yet 20 ms leaves time for a QP on an embedded processor; must be a whole multiple "
                    "of the controller sample time")
    horizon_steps: int = Field(
        default=15, ge=1, json_schema_extra=plausible(1, 500),
        description="prediction horizon N in MPC periods: 15 x 20 ms = 0.3 s spans the settling of the "
                    "side-slip and yaw modes (time constants ~0.1-0.2 s) without a large QP")
    side_slip_scale_rad: float = Field(
        default=0.005, gt=0, json_schema_extra=plausible(1e-4, 1.0),
        description="s_beta (rad), Bryson scale of the side-slip cost: a side slip of 5 mrad costs as much "
                    "as s_T of torque difference (the paper's goal beta -> 0; a quarter of the passive peak "
                    "in the 0.1 rad step). Tuned on fsae-ev: 3 mrad asks the outer wheel for more drive than "
                    "it carries in the 0.12 rad step (it flares), 10 mrad halves the benefit")
    yaw_rate_weight: float = Field(
        default=0.0, ge=0, json_schema_extra=plausible(0.0, 1e4),
        description="w_r, weight of the yaw-rate tracking term ((r - r*)/s_r)^2 with r* = vx delta / l; "
                    "0 (off): the paper's goal is beta -> 0 alone")
    yaw_rate_scale_radps: float = Field(
        default=0.05, gt=0, json_schema_extra=plausible(1e-4, 10.0),
        description="s_r (rad/s), Bryson scale of the yaw-rate term when it is on")
    torque_difference_scale_Nm: float = Field(
        default=400.0, gt=0, json_schema_extra=plausible(1.0, 1e5),
        description="s_T (N m), Bryson scale of the effort: about the motors' headroom for a difference at "
                    "15 m/s (2 x 436 N m power limit) halved, so the effort costs before the limit bites")
    torque_rate_scale_Nm: float = Field(
        default=30.0, gt=0, json_schema_extra=plausible(0.01, 1e5),
        description="s_dT (N m per MPC period), Bryson scale of the change of dT between periods: 30 N m "
                    "per 20 ms (1.5 kN m/s); with 100 the first torque step after the 0.1 rad step (~700 N m) "
                    "spins the outer rear wheel up, with 30 the peak stays below ~300 N m")
    relinearise_speed_mps: float = Field(
        default=1.0, gt=0, json_schema_extra=plausible(0.01, 20.0),
        description="width of a speed band (m/s): the QP matrices are rebuilt from the linear model at the "
                    "nearest band speed when vx leaves the present band; 1 m/s changes the model's gains "
                    "by a few % at 15 m/s")
    disturbance_gain: float = Field(
        default=0.5, ge=0, le=1,
        description="gain of the model-error estimate w += g (x - x_predicted) per MPC period (0: off); the "
                    "linear model is far from the car at 1.5 g (its beta per dT is ~5x too small there), w "
                    "makes the prediction offset-free; 0.5 settles w in a few periods (0.15 and 0.5 gave "
                    "e_beta within 15 %, 0 gave 4x more)")
    max_iterations: int = Field(
        default=4000, ge=1, json_schema_extra=plausible(1, 1_000_000),
        description="OSQP iteration cap per solve (warm-started solves take a few tens)")


SECTION = "mpc"

PARAMS = Layout.join("MPC parameters (the compiled helpers')", [
    ("", COMMON), (speed.SECTION, speed.PARAMS), (slip_limit.SECTION, slip_limit.PARAMS)])
P_SPEED, P_SLIP = PARAMS.offset(speed.SECTION), PARAMS.offset(slip_limit.SECTION)

STATE = Layout.join("MPC state (the speed unit's; the MPC's own memory is in Python)", [
    ("", COMMON_STATE), (speed.SECTION, speed.STATE)])
S_SPEED = STATE.offset(speed.SECTION)


# --- compiled helpers (the shared speed unit, split and slip limiter) --------------------
@njit
def _base_torque(cp, cs, vp, meas):
    """The speed unit's base torque per driven wheel at this sample (advances its state)."""
    return speed.base_torque(cp, P_SPEED, cs, S_SPEED, cs[K_FIRST] != 0.0, cp[P_TS], vp, meas)


@njit(inline="always")
def _headroom(vp, meas, m, t_base):
    """(up, down): how far wheel motor ``m`` can go above and below ``t_base`` within its
    limit at its wheel's speed (down to 0 only, if it cannot regenerate)."""
    lim = motor_torque_limit(vp, m, meas[M_W1 + m])
    low = -lim if vp[V_MREGEN + m] != 0.0 else 0.0
    return max(lim - t_base, 0.0), max(t_base - low, 0.0)


@njit
def _difference_bounds(vp, meas, t_base, front_share):
    """(lo, hi) of the torque difference dT (rear-track terms) that every vectoring wheel can
    give around ``t_base`` within its motor's limit (and >= 0 if it cannot regenerate), as
    :func:`split` shares dT out: an axle a makes dT_a = dT share_a dr/d_a, its right wheel
    T_base + dT_a/2, its left T_base - dT_a/2."""
    lo, hi = -math.inf, math.inf
    for a in range(2):
        if vp[V_AXDRIVE + a] != AXLE_WHEEL_MOTORS:
            continue
        k = vector_share(vp, a, front_share) * vp[V_REAR_PER_TRACK + a]
        if k <= 0.0:
            continue
        left, right = AXLE_WHEELS[a]
        up_l, down_l = _headroom(vp, meas, left, t_base)
        up_r, down_r = _headroom(vp, meas, right, t_base)
        hi = min(hi, 2.0 * min(up_r, down_l) / k)   # dT > 0: the right wheel up, the left down
        lo = max(lo, -2.0 * min(up_l, down_r) / k)  # dT < 0: the left wheel up, the right down
    return lo, hi


@njit
def _apply(cp, cs, vp, meas, t_base, dt, front_share, cmd):
    """Every motor's torque from T_base and dT (split, then the optional slip limiter);
    returns the achieved difference in rear-track terms."""
    achieved = split(vp, meas, t_base, dt, front_share, cmd)
    slip_limit.apply(cp, P_SLIP, vp, meas, cmd)
    cs[K_FIRST] = 0.0
    return achieved


# --- the QP ----------------------------------------------------------------------------
def discretise(lin, period_s: float):
    """Zero-order-hold discretisation of the linear model at ``period_s``: (Ad, Bd_delta,
    Bd_dT) with x = [beta, r, phi, p], the steer delta (rad) and dT = R dFx (N m)."""
    a, b, _, _ = lin.state_space()
    bt = np.column_stack([b[:, 0], b[:, 1] / lin.wheel_radius_m])
    n = a.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n], m[:n, n:] = a, bt
    e = scipy.linalg.expm(m * period_s)
    return e[:n, :n], e[:n, n], e[:n, n + 1]


class QP:
    """The condensed QP of one speed band, in the scaled variable v = dT / s_T (one per
    horizon step): minimise 1/2 v' P v + q' v subject to lo <= v <= hi, with

        q = Fx x0 + Fd delta + Fr r* + Fu dT_prev / s_T + Fw w

    (w: the estimated model error per period, held over the horizon).

    P, Fx, Fd, Fr, Fu are built once per band; each MPC sample only forms q and the bounds."""

    def __init__(self, vehicle, speed_mps: float, s: dict):
        from evdiff.models.linear import LinearModel

        self.speed_mps = speed_mps
        n_h = int(s["horizon_steps"])
        ad, bd, bu = discretise(LinearModel.from_vehicle(vehicle, speed_mps), s["period_s"])
        st = s["torque_difference_scale_Nm"]
        bu = bu * st  # per unit of v
        nx = 4
        # predicted states x_1..x_N: X = Sx x0 + Su v + Sd delta
        sx = np.zeros((n_h * nx, nx))
        su = np.zeros((n_h * nx, n_h))
        sd = np.zeros(n_h * nx)
        sw = np.zeros((n_h * nx, nx))
        ak = np.eye(nx)
        acc_d = np.zeros(nx)
        acc_w = np.zeros((nx, nx))
        powers = [np.eye(nx)]
        for k in range(n_h):
            acc_d = ad @ acc_d + bd
            acc_w = ad @ acc_w + np.eye(nx)
            ak = ad @ ak
            sx[k * nx:(k + 1) * nx] = ak
            sd[k * nx:(k + 1) * nx] = acc_d
            sw[k * nx:(k + 1) * nx] = acc_w
            powers.append(ak)
        for k in range(n_h):
            for j in range(k + 1):
                su[k * nx:(k + 1) * nx, j] = powers[k - j] @ bu
        q = np.zeros(nx)
        q[0] = 1.0 / s["side_slip_scale_rad"] ** 2
        q[1] = s["yaw_rate_weight"] / s["yaw_rate_scale_radps"] ** 2
        qbar = np.kron(np.eye(n_h), np.diag(q))
        rate = (st / s["torque_rate_scale_Nm"]) ** 2  # cost of a unit change of v
        diff = np.eye(n_h) - np.eye(n_h, k=-1)      # v_k - v_(k-1), v_(-1) = dT_prev / s_T
        h = 2.0 * (su.T @ qbar @ su + np.eye(n_h) + rate * diff.T @ diff)
        self.P = 0.5 * (h + h.T)
        self.Fx = 2.0 * su.T @ qbar @ sx
        self.Fd = 2.0 * su.T @ qbar @ sd
        self.Fw = 2.0 * su.T @ qbar @ sw
        self.ad, self.bd, self.bu = ad, bd, bu / st  # one-step prediction (dT in N m)
        xref = np.kron(np.ones(n_h), np.array([0.0, 1.0, 0.0, 0.0]))
        self.Fr = -2.0 * su.T @ qbar @ xref
        self.Fu = -2.0 * rate * diff.T[:, 0]
        self.scale = st
        self.n = n_h
        import osqp

        self.solver = osqp.OSQP()
        self.solver.setup(sp.triu(sp.csc_matrix(self.P), format="csc"), np.zeros(n_h), sp.identity(n_h, format="csc"),
                          -np.ones(n_h), np.ones(n_h), verbose=False, warm_starting=True, polishing=False,
                          eps_abs=1e-7, eps_rel=1e-7, max_iter=int(s["max_iterations"]))
        self.v = np.zeros(n_h)

    def vector(self, x0, delta, r_ref, dt_prev, w):
        return self.Fx @ x0 + self.Fd * delta + self.Fr * r_ref + self.Fu * (dt_prev / self.scale) + self.Fw @ w

    def predict(self, x0, delta, dt, w):
        """The state one MPC period on: Ad x0 + Bd delta + Bu dT + w."""
        return self.ad @ x0 + self.bd * delta + self.bu * dt + w

    def solve(self, q, lo_Nm: float, hi_Nm: float):
        """The optimal sequence dT_0..dT_(N-1) (N m), OSQP's status and its iterations."""
        lo = np.full(self.n, lo_Nm / self.scale)
        hi = np.full(self.n, hi_Nm / self.scale)
        self.solver.update(q=q, l=lo, u=hi)
        self.solver.warm_start(x=np.clip(np.r_[self.v[1:], self.v[-1]], lo, hi))  # shifted previous plan
        res = self.solver.solve(raise_error=False)  # a failed solve is reported below, by speed band
        v = res.x
        if v is None or not np.all(np.isfinite(v)):
            raise RuntimeError(f"mpc: OSQP failed at {self.speed_mps} m/s ({res.info.status})")
        v = np.clip(v, lo, hi)  # OSQP meets the bounds to its tolerance; the command meets them exactly
        self.v = v
        return v * self.scale, res.info.status, int(res.info.iter)


class MPC(TorqueVectoring):
    """Linear MPC of the side slip by the torque difference, solved by OSQP (module docstring)."""

    name = "mpc"
    PARAMS, STATE = PARAMS, STATE
    SECTIONS = {SECTION: MPCSettings, speed.SECTION: speed.SpeedUnit, slip_limit.SECTION: slip_limit.SlipLimit}
    kernel = None  # the optimisation runs in Python: the simulator uses its Python-controller path

    def __init__(self, **overrides):
        super().__init__(**overrides)
        self.log: list[dict] = []  # one row per MPC sample: t, speed band, bounds, dT, status

    def check_vehicle(self, vehicle) -> None:
        super().check_vehicle(vehicle)
        self._mpc_settings(vehicle, vehicle.controllers.sample_time_s)

    def _mpc_settings(self, vehicle, ts: float) -> dict:
        s = {k.split(".", 1)[1]: v for k, v in self.settings(vehicle).items() if k.startswith(SECTION + ".")}
        ratio = s["period_s"] / ts
        if abs(ratio - round(ratio)) > 1e-6 * max(ratio, 1.0) or round(ratio) < 1:
            raise EvdiffInputError(
                f"mpc: setting 'mpc.period_s' = {s['period_s']} s must be a whole multiple (>= 1) of the controller "
                f"sample time {ts} s (the MPC holds its torque difference over whole samples)")
        s["samples_per_period"] = int(round(ratio))
        return s

    def initial_state(self, trim_torque_Nm):
        return speed.initial_state(speed.SECTION, self.cp[P_SPEED + speed.KI], trim_torque_Nm)

    def reset(self, *, vehicle, sample_time_s: float | None = None, trim_torque_Nm: float = 0.0) -> None:
        ts = float(sample_time_s if sample_time_s is not None else vehicle.controllers.sample_time_s)
        s = self._mpc_settings(vehicle, ts)  # refuses a bad period before anything runs
        fresh = self.cp is None or self._packed_for[1] != sample_time_s or not (
            self._packed_for[0] is vehicle or self._packed_for[0] == vehicle)
        super().reset(vehicle=vehicle, sample_time_s=sample_time_s, trim_torque_Nm=trim_torque_Nm)
        if fresh or self.vp is None:
            from evdiff.models.vehicle import pack_vehicle

            self.vp = pack_vehicle(vehicle, vehicle.magic_formula())
            self._bands: dict[float, QP] = {}
        self.s = s
        self._wheelbase = vehicle.wheelbase_m
        self._k = 0
        self._dt = 0.0
        self._qp = None
        self._meas4 = np.zeros(4)
        self._w = np.zeros(4)      # estimated model error per period (state units)
        self._x_pred = None        # the state predicted for this sample at the previous one
        self.log = []

    def qp_for(self, vx: float) -> QP:
        """The QP of the speed band containing ``vx`` (built at the band's speed the first time)."""
        w = self.s["relinearise_speed_mps"]
        v_lin = max(w * round(vx / w), self.s["handover_speed_mps"], w)
        qp = self._bands.get(v_lin)
        if qp is None:
            qp = self._bands[v_lin] = QP(self._vehicle, v_lin, self.s)
        return qp

    def step(self, measurement) -> dict[str, float]:
        if self.cp is None:
            raise RuntimeError("MPC.step() called before reset()")
        meas = measurement.array
        cp, cs, vp, s = self.cp, self.cs, self.vp, self.s
        share = s["yaw_moment_front_share"]
        t_base = _base_torque(cp, cs, vp, meas)
        if self._k % s["samples_per_period"] == 0:
            vx = meas[M_VX]
            qp = self._qp
            if qp is None or abs(vx - qp.speed_mps) > s["relinearise_speed_mps"]:
                qp = self._qp = self.qp_for(vx)
            lo, hi = _difference_bounds(vp, meas, t_base, share)
            fade = yaw_moment.handover(vx, s["handover_speed_mps"], s["handover_width_mps"])
            dt_max = s["max_torque_difference_Nm"]
            lo, hi = fade * max(lo, -dt_max), fade * min(hi, dt_max)
            x0 = self._meas4
            x0[0], x0[1], x0[2], x0[3] = meas[M_BETA], meas[M_R], meas[M_PHI], meas[M_P]
            delta = meas[M_DELTA]
            r_ref = vx * delta / self._wheelbase
            if self._x_pred is not None:  # offset-free: the model error, filtered
                self._w += s["disturbance_gain"] * (x0 - self._x_pred)
            dt_prev = self._dt
            q = qp.vector(x0, delta, r_ref, dt_prev, self._w)
            plan, status, iterations = qp.solve(q, lo, hi)
            self._dt = float(plan[0])
            self._x_pred = qp.predict(x0, delta, self._dt, self._w)
            self.log.append({"t_s": float(meas[M_T]), "band_mps": qp.speed_mps, "lo_Nm": lo, "hi_Nm": hi,
                             "dT_Nm": self._dt, "status": status, "iterations": iterations, "x0": x0.copy(), "delta": float(delta),
                             "r_ref": r_ref, "dT_prev_Nm": dt_prev, "w": self._w.copy(), "plan_Nm": plan})
        self._k += 1
        _apply(cp, cs, vp, meas, t_base, self._dt, share, self._cmd)
        return command_dict(self._cmd, self._motors)
