"""The fixed-step integrator and the closed loop, compiled.

Integrator: explicit Runge-Kutta at a fixed step ``h``, Heun's method (order 2, the
default) or the classical RK4. The controller is sampled every ``ts`` (zero-order hold on
its torques and on the scenario's steer angle); each control period is split into ``n``
equal sub-steps with ``h = ts / n <= h_max``.

Accuracy. On the paper's 0.1 rad step at 15 m/s, Heun at h = 1 ms differs from RK4 at
h = 0.125 ms (converged to 1e-9 rad) by at most 1.5e-6 rad in side slip and 4e-5 rad/s in
yaw rate (tests/simulation/test_integrator.py keeps the halving check); RK4 at 1 ms by
2e-8 rad. Heun at 1 ms costs half of RK4 and is the default.

Validity. The wheel-spin modes are the stiff part of the model: their rate is
lambda = Kx R^2 / (J vx) (TYRE.md section 10), ~700 1/s for the fsae-ev front wheels at
15 m/s. Before every control period the loop evaluates lambda at the present loads and
speed and raises ``n`` until lambda * h <= 1.0 (Heun, stable to 2.0 on the real axis) or
1.5 (RK4, stable to 2.78), so the mode is always integrated stably and damped. Below
V_MIN_VALID (1 m/s) the slip ratio's denominator and lambda grow without bound: the loop
stops and reports a speed collapse instead of returning wrong numbers; it also refuses a
period that would need more than N_SUB_MAX sub-steps.
"""

from __future__ import annotations

import math

import numpy as np

from evdiff._jit import njit
from evdiff.controllers.kernels import (
    M_AX, M_AY, M_BETA, M_DELTA, M_P, M_PHI, M_R, M_T, M_VX, M_VX_TARGET, M_VY, M_W1,
    N_MEAS, controller_step,
)
from evdiff.models.vehicle import (
    A_AX, A_AY, A_KAPPA, A_TQ3, A_TQ4, N_AUX, N_INPUT, N_STATE, S_P, S_PHI, S_R, S_T3,
    S_T4, S_VX, S_VY, S_W1, V_TAUM, set_inputs, spin_mode_rate, vehicle_rhs,
)
from evdiff.scenarios.kernels import steer_angle

LAMBDA_H_MAX = 1.5
LAMBDA_H_MAX_RK2 = 1.0
N_SUB_MAX = 200
V_MIN_VALID = 1.0  # m/s

# log row: t, state, inputs, aux
L_T = 0
L_STATE = 1
L_INPUT = L_STATE + N_STATE
L_AUX = L_INPUT + N_INPUT
N_LOG = L_AUX + N_AUX

# stability limits vector
# (the side-slip limit is stored as its tangent: see check_stability)
(LIM_TAN_BETA, LIM_YAW, LIM_VX_FRAC, LIM_KAPPA_LOCK, LIM_KAPPA_FLARE) = range(5)
N_LIM = 5

# loss-of-stability causes
STABLE, CAUSE_SIDE_SLIP, CAUSE_SPIN, CAUSE_SPEED, CAUSE_LOCK, CAUSE_FLARE, CAUSE_NONFINITE, CAUSE_STIFF = range(8)
CAUSE_NAMES = ("stable", "side slip beyond limit", "spin", "speed collapse", "wheel lock",
               "wheel flare", "non-finite state", "integrator refused: too stiff")


@njit
def rk_step(x, u, vp, tp, h, order, work, aux, k1_done):
    """One explicit Runge-Kutta step of ``h`` seconds, in place: ``order`` 4 is the
    classical RK4, 2 is Heun's method. ``work`` is a (5, N_STATE) scratch array whose
    row 0 holds the derivative at ``x`` when ``k1_done`` (it was evaluated to log)."""
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    n = x.shape[0]
    if not k1_done:
        vehicle_rhs(x, u, vp, tp, k1, aux)
    if order == 2:
        for i in range(n):
            xt[i] = x[i] + h * k1[i]
        vehicle_rhs(xt, u, vp, tp, k2, aux)
        for i in range(n):
            x[i] += 0.5 * h * (k1[i] + k2[i])
        return
    for i in range(n):
        xt[i] = x[i] + 0.5 * h * k1[i]
    vehicle_rhs(xt, u, vp, tp, k2, aux)
    for i in range(n):
        xt[i] = x[i] + 0.5 * h * k2[i]
    vehicle_rhs(xt, u, vp, tp, k3, aux)
    for i in range(n):
        xt[i] = x[i] + h * k3[i]
    vehicle_rhs(xt, u, vp, tp, k4, aux)
    for i in range(n):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(inline="always")
def substeps(x, vp, tp, aux, ts, h_max, order):
    """How many sub-steps the next control period needs (see module docstring)."""
    n = int(math.ceil(ts / h_max - 1e-9))
    lam = spin_mode_rate(x, vp, tp, aux)
    n_stiff = int(math.ceil(ts * lam / (LAMBDA_H_MAX if order == 4 else LAMBDA_H_MAX_RK2)))
    return max(n, n_stiff, 1)


@njit
def advance(x, u, vp, tp, ts, h_max, order, work, aux, log, row, t):
    """Integrate one control period with constant inputs. If ``row >= 0`` the log row
    ``row`` is written at the period's start from the first stage's evaluation (logging
    costs no extra right-hand side). Returns the number of sub-steps used, or -1 if it
    would need more than N_SUB_MAX (the state is then left as it was)."""
    n = substeps(x, vp, tp, aux, ts, h_max, order)
    if n > N_SUB_MAX:
        return -1
    h = ts / n
    for j in range(n):
        k1_done = False
        if j == 0 and row >= 0:
            vehicle_rhs(x, u, vp, tp, work[0], aux)
            write_log(log, row, t, x, u, aux)
            k1_done = True
        rk_step(x, u, vp, tp, h, order, work, aux, k1_done)
    if vp[V_TAUM] <= 0.0:
        # torque applied (E20): the torque states just record what was applied
        x[S_T3] = aux[A_TQ3]
        x[S_T4] = aux[A_TQ4]
    return n


@njit(inline="always")
def measure(x, t, delta, vx_target, aux, meas):
    """What the controllers see: the true states (PAPER.md section 5: no estimation
    error) and the steer angle."""
    meas[M_T] = t
    meas[M_VX] = x[S_VX]
    meas[M_VY] = x[S_VY]
    meas[M_BETA] = math.atan(x[S_VY] / max(x[S_VX], 1e-3))  # = atan2, the denominator is > 0
    meas[M_R] = x[S_R]
    meas[M_DELTA] = delta
    meas[M_VX_TARGET] = vx_target
    for i in range(4):
        meas[M_W1 + i] = x[S_W1 + i]
    meas[M_AX] = aux[A_AX]
    meas[M_AY] = aux[A_AY]
    meas[M_PHI] = x[S_PHI]
    meas[M_P] = x[S_P]


@njit(inline="always")
def check_stability(x, aux, vx_target, lim):
    """First loss-of-stability cause that holds for the state (STABLE if none)."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return CAUSE_NONFINITE
    vx = x[S_VX]
    if vx < max(lim[LIM_VX_FRAC] * vx_target, V_MIN_VALID):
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


@njit(inline="always")
def write_log(log, row, t, x, u, aux):
    """One log row at time t: state, inputs and the right-hand side's outputs ``aux``
    evaluated at that state."""
    log[row, L_T] = t
    for i in range(N_STATE):
        log[row, L_STATE + i] = x[i]
    for i in range(N_INPUT):
        log[row, L_INPUT + i] = u[i]
    for i in range(N_AUX):
        log[row, L_AUX + i] = aux[i]


@njit
def plant_period(k, t, x, u, vp, tp, ts, h_max, order, log_every, lim, vx_target, log, rows, work, dx, aux, status):
    """Everything after the controller in one sample: integrate the period (logging its
    start if due), check stability. ``status`` = [cause, t_loss, RK steps]. Returns the
    rows written so far. Shared by the compiled loop and the Python-controller loop."""
    row = -1
    if k % log_every == 0 and rows < log.shape[0]:
        row = rows
    n = advance(x, u, vp, tp, ts, h_max, order, work, aux, log, row, t)
    if n < 0:
        status[0] = CAUSE_STIFF
        status[1] = t
        return rows
    if row >= 0:
        rows += 1
    status[2] += n
    cause = check_stability(x, aux, vx_target, lim)
    if cause != STABLE:
        status[0] = cause
        status[1] = t + ts
        if math.isfinite(x[S_VX]):
            rows = log_state(x, u, vp, tp, t + ts, log, rows, dx, aux)
    return rows


@njit(allocates=True)
def closed_loop(x, vp, tp, kind, cp, cs, sp, vx_target, ts, h_max, order, n_ctrl, log_every, lim, log, status):
    """Run ``n_ctrl`` control periods of the built-in controller ``kind`` against the
    plant, entirely compiled. Fills ``log`` every ``log_every`` periods and ``status``
    (cause, time of loss of stability or -1, Runge-Kutta steps); returns the rows written.

    Only this shell allocates (its scratch arrays); the loop itself runs in
    :func:`_closed_loop_run`, compiled without reference counting (``evdiff._jit``)."""
    return _closed_loop_run(x, vp, tp, kind, cp, cs, sp, vx_target, ts, h_max, order, n_ctrl, log_every,
                            lim, log, status, np.zeros(N_INPUT), np.zeros(N_AUX), np.zeros(N_STATE),
                            np.zeros((5, N_STATE)), np.zeros(N_MEAS), np.zeros(2))


@njit
def _closed_loop_run(x, vp, tp, kind, cp, cs, sp, vx_target, ts, h_max, order, n_ctrl, log_every, lim, log,
                     status, u, aux, dx, work, meas, out):
    """The body of :func:`closed_loop`, on scratch arrays it is given."""
    rows = 0
    status[0], status[1], status[2] = STABLE, -1.0, 0.0
    set_inputs(u, vp, steer_angle(sp, 0.0), 0.0, 0.0)
    vehicle_rhs(x, u, vp, tp, dx, aux)  # loads and accelerations at the start
    for k in range(n_ctrl):
        t = k * ts
        delta = steer_angle(sp, t)
        measure(x, t, delta, vx_target, aux, meas)
        controller_step(kind, cp, cs, meas, out)
        set_inputs(u, vp, delta, out[1], out[0])
        rows = plant_period(k, t, x, u, vp, tp, ts, h_max, order, log_every, lim, vx_target, log, rows,
                            work, dx, aux, status)
        if status[0] != STABLE:
            break
    if status[0] == STABLE:
        rows = log_state(x, u, vp, tp, n_ctrl * ts, log, rows, dx, aux)
    return rows


@njit
def log_state(x, u, vp, tp, t, log, rows, dx, aux):
    """Append the state ``x`` at time ``t`` (its right-hand side evaluated for the loads and
    forces) as the next log row if there is room: the end of a run, or the state in which
    it lost stability. Returns the rows written."""
    if rows < log.shape[0]:
        vehicle_rhs(x, u, vp, tp, dx, aux)
        write_log(log, rows, t, x, u, aux)
        rows += 1
    return rows
