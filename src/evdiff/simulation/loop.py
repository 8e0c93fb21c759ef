"""The closed loop, written once: a per-sample stepper and the compiled loop around it.

A sample ``k`` at ``t = k ts`` has two halves, both compiled:

- :func:`stepper`'s ``begin``: the driver gives the steer and the target speed; the plant's
  outputs (tyre forces, loads, accelerations) are evaluated **at the state of the sample
  instant**; the run stops if that state is lost (side slip, spin, speed collapse, wheel lock
  or flare, non-finite) or the scenario is over; else the measurement is taken from it.
- the controller turns the measurement into a motor command;
- ``finish``: the command enters the input, the first Runge-Kutta stage reuses the outputs
  of ``begin`` (the commanded torques change only the derivatives), a log row is written if
  due, and the control period is integrated with the inputs held.

The compiled path (:func:`closed_loop`), the Python-controller path and the Gymnasium
environment (:class:`Stepper`) all run these same two functions; only who calls the
controller differs. Each is built for one plant, driver and controller and compiled once
per combination (and cached on disk: ``evdiff._jit``).

Integrator: explicit Runge-Kutta at a fixed step ``h``, Heun's method (order 2, the
default) or the classical RK4; each control period is split into ``n`` equal sub-steps
with ``h = ts / n <= h_max``. The stages carry only the state rows the plant has
(:attr:`~evdiff.models.plant.Plant.integrated`), copied run by run of consecutive rows.

Accuracy. On the paper's 0.1 rad step at 15 m/s, Heun at h = 1 ms differs from RK4 at
h = 0.125 ms (converged to 1e-9 rad) by at most 1.5e-6 rad in side slip and 4e-5 rad/s in
yaw rate (tests/models/test_nonlinear.py keeps the halving check); RK4 at 1 ms by
2e-8 rad. Heun at 1 ms costs half of RK4 and is the default.

Validity. The wheel-spin modes are the stiff part of the model: their rate is
lambda = Kx R^2 / (J vx) (docs/tyre.md section 10), ~700 1/s for the fsae-ev front wheels at
15 m/s. Before every control period the loop asks the plant for lambda at the present loads
and speed and raises ``n`` until lambda * h <= 1.0 (Heun, stable to 2.0 on the real axis)
or 1.5 (RK4, stable to 2.78), so the mode is always integrated stably and damped; it
refuses a period that would need more than N_SUB_MAX sub-steps. Below 1 m/s the slip
ratio's denominator and lambda grow without bound: the plant reports a speed collapse
instead of returning wrong numbers.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from evdiff._jit import compile_notice, njit
from evdiff.layout import Layout, Row
from evdiff.models.layout import (
    CAUSE_COMMAND, CAUSE_NONFINITE, CAUSE_STIFF, COMMAND, D_TIME, DRIVER, INPUT, L_AUX, L_INPUT, L_STATE, L_T,
    LOG, MEASURED, MEASUREMENT, STABLE, STATE, STATUS, ST_CAUSE, ST_ROWS, ST_STEPS, ST_T_LOSS, AUX,
)

LAMBDA_H_MAX = 1.5
LAMBDA_H_MAX_RK2 = 1.0
N_SUB_MAX = 200

SETTINGS = Layout("loop settings", [
    Row("sample_time_s", "s", "controller sample time ts"),
    Row("max_step_s", "s", "largest integrator step"),
    Row("order", "-", "Runge-Kutta order: 2 Heun, 4 classical"),
    Row("log_every", "-", "a log row every this many samples"),
    Row("samples", "-", "control samples of the run"),
])
CF_TS, CF_HMAX, CF_ORDER, CF_LOG_EVERY, CF_SAMPLES = (SETTINGS[r.name] for r in SETTINGS)


def log_map(plant, measured: bool = False):
    """The state, input and output rows a run of ``plant`` logs
    (:attr:`~evdiff.models.plant.Plant.logged`, in that order; column 0 is the time), and,
    if the run ``measured`` (sensors and an estimator between the car and the controller),
    the :data:`~evdiff.models.layout.MEASURED` rows after them: runs ``(column, index,
    length)`` of consecutive rows, one array per block of ``STATE``, ``INPUT``, ``AUX`` and
    ``MEASUREMENT``, copied run by run (an index per value cost ~3 % of a sample)."""
    maps = []
    names = logged_columns(plant, measured)
    for base, size in ((L_STATE, STATE.size), (L_INPUT, INPUT.size), (L_AUX, AUX.size)):
        maps.append(_runs([(j, LOG[n] - base) for j, n in enumerate(names) if base <= LOG[n] < base + size]))
    maps.append(_runs([(j, MEASUREMENT[n[len("measured_"):]]) for j, n in enumerate(names) if n in MEASURED.names]))
    return maps


def logged_columns(plant, measured: bool = False) -> tuple:
    """The log's columns of a run of ``plant`` (with the measured rows if it senses)."""
    return tuple(plant.logged) + (MEASURED.names if measured else ())


def _runs(pairs) -> np.ndarray:
    runs = []
    for j, i in pairs:
        if runs and runs[-1][0] + runs[-1][2] == j and runs[-1][1] + runs[-1][2] == i:
            runs[-1][2] += 1
        else:
            runs.append([j, i, 1])
    return np.array(runs, dtype=np.int64).reshape(-1, 3)


def state_runs(plant):
    """The runs ``(first, length)`` of consecutive state rows the loop integrates for
    ``plant`` (:attr:`~evdiff.models.plant.Plant.integrated`; all rows if it names none): a
    car pays only for the rows it has (the paper's car 16 of 26)."""
    rows = sorted(STATE[n] for n in plant.integrated) if plant.integrated else range(STATE.size)
    runs = []
    for i in rows:
        if runs and runs[-1][0] + runs[-1][1] == i:
            runs[-1][1] += 1
        else:
            runs.append([i, 1])
    return np.array(runs, dtype=np.int64).reshape(-1, 2)


@njit(inline="always")
def substeps(rate, ts, h_max, order):
    """How many sub-steps a control period needs (see the module docstring)."""
    n = int(math.ceil(ts / h_max - 1e-9))
    n_stiff = int(math.ceil(ts * rate / (LAMBDA_H_MAX if order == 4 else LAMBDA_H_MAX_RK2)))
    return max(n, n_stiff, 1)


@njit(inline="always")
def _no_sensing(sp, ss, ep, es, meas):
    """Ideal sensing and no estimator: the controller sees the true measurement."""


@functools.cache
def stepper(plant, driver, sense=None):
    """The compiled ``(begin, finish, advance)`` of one sample for ``plant`` (a
    :class:`~evdiff.models.plant.Plant`) and ``driver`` (``driver(dp, x, t, drv)``), and
    ``sense(sp, ss, ep, es, meas)``, the sensors and the estimator between the car's true
    measurement and the controller (:mod:`evdiff.sensing`; None: the controller sees the
    truth, and the measured rows are not logged)."""
    measured = sense is not None
    if sense is None:
        sense = _no_sensing
    outputs, derivatives = plant.outputs, plant.derivatives
    apply_driver, apply_command, measure = plant.apply_driver, plant.apply_command, plant.measure
    loss_cause, stiffness, end_step = plant.loss_cause, plant.stiffness, plant.end_step
    keep_x0 = plant.step_events
    runs_x, runs_u, runs_a, runs_m = log_map(plant, measured)
    rows = state_runs(plant)

    @njit(inline="always")
    def append_row(log, status, t, x, u, aux, meas):
        """The next log row, if there is room: time, and the rows of the state, inputs and
        outputs at that state that this plant's runs log (and the measurement the controller
        saw, if the run senses)."""
        row = int(status[ST_ROWS])
        if row >= log.shape[0]:
            return
        log[row, L_T] = t
        for r in range(runs_x.shape[0]):
            c, j = runs_x[r, 0], runs_x[r, 1]
            for i in range(runs_x[r, 2]):
                log[row, c + i] = x[j + i]
        for r in range(runs_u.shape[0]):
            c, j = runs_u[r, 0], runs_u[r, 1]
            for i in range(runs_u[r, 2]):
                log[row, c + i] = u[j + i]
        for r in range(runs_a.shape[0]):
            c, j = runs_a[r, 0], runs_a[r, 1]
            for i in range(runs_a[r, 2]):
                log[row, c + i] = aux[j + i]
        for r in range(runs_m.shape[0]):
            c, j = runs_m[r, 0], runs_m[r, 1]
            for i in range(runs_m[r, 2]):
                log[row, c + i] = meas[j + i]
        status[ST_ROWS] = row + 1

    @njit(inline="always")
    def rhs(x, u, vp, tp, rp, aux, dx):
        outputs(x, u, vp, tp, rp, aux)
        derivatives(x, u, vp, tp, aux, dx)

    @njit(inline="always")
    def rk_step(x, u, vp, tp, rp, aux, k1, work, h, order):
        """One explicit Runge-Kutta step of ``h`` s in place from the derivative ``k1`` at
        ``x``: ``order`` 4 is the classical RK4, 2 Heun's method; then the plant's events.
        ``work`` holds k2, k3, k4, the stage state and the state the step started from."""
        k2, k3, k4, xt, x0 = work[0], work[1], work[2], work[3], work[4]
        if keep_x0:
            for r in range(rows.shape[0]):
                for i in range(rows[r, 0], rows[r, 0] + rows[r, 1]):
                    x0[i] = x[i]
        if order == 2:
            for r in range(rows.shape[0]):
                for i in range(rows[r, 0], rows[r, 0] + rows[r, 1]):
                    xt[i] = x[i] + h * k1[i]
            rhs(xt, u, vp, tp, rp, aux, k2)
            for r in range(rows.shape[0]):
                for i in range(rows[r, 0], rows[r, 0] + rows[r, 1]):
                    x[i] += 0.5 * h * (k1[i] + k2[i])
            end_step(x, x0, u, vp, aux, h)
            return
        for r in range(rows.shape[0]):
            for i in range(rows[r, 0], rows[r, 0] + rows[r, 1]):
                xt[i] = x[i] + 0.5 * h * k1[i]
        rhs(xt, u, vp, tp, rp, aux, k2)
        for r in range(rows.shape[0]):
            for i in range(rows[r, 0], rows[r, 0] + rows[r, 1]):
                xt[i] = x[i] + 0.5 * h * k2[i]
        rhs(xt, u, vp, tp, rp, aux, k3)
        for r in range(rows.shape[0]):
            for i in range(rows[r, 0], rows[r, 0] + rows[r, 1]):
                xt[i] = x[i] + h * k3[i]
        rhs(xt, u, vp, tp, rp, aux, k4)
        for r in range(rows.shape[0]):
            for i in range(rows[r, 0], rows[r, 0] + rows[r, 1]):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        end_step(x, x0, u, vp, aux, h)

    # begin and finish are inlined where they are called (numba IR): the compiled loop around
    # them measured ~5 % faster than with two calls per sample (benchmarks/compare_revisions.py)
    @njit(inline="always")
    def begin(k, x, u, aux, dx, drv, meas, vp, tp, rp, dp, lim, cfg, log, status, sp, ss, ep, es):
        """Sample ``k``: driver, outputs at the sample instant, loss check, measurement
        (through the sensors and the estimator). Returns True if the run goes on; else the
        last row is logged (unless the state is not finite) and ``status`` says why it ended."""
        t = k * cfg[CF_TS]
        driver(dp, x, t, drv)
        apply_driver(u, vp, drv)
        outputs(x, u, vp, tp, rp, aux)
        cause = loss_cause(x, aux, lim, drv)
        if cause == STABLE and k < cfg[CF_SAMPLES]:
            measure(x, u, aux, drv, t, meas)
            sense(sp, ss, ep, es, meas)
            return True
        if cause != STABLE:
            status[ST_CAUSE] = cause
            status[ST_T_LOSS] = t
        if cause != CAUSE_NONFINITE:
            derivatives(x, u, vp, tp, aux, dx)  # the applied torques of the held command
            if measured:  # what the controller would have seen at the last row
                measure(x, u, aux, drv, t, meas)
                sense(sp, ss, ep, es, meas)
            append_row(log, status, t, x, u, aux, meas)
        return False

    @njit(inline="always")
    def finish(k, x, u, aux, dx, work, cmd, meas, vp, tp, rp, cfg, log, status):
        """Sample ``k``, after the controller: its command into the input, a log row if
        due, the control period integrated. Returns False if the command is not finite or the
        integrator refused."""
        ts, order = cfg[CF_TS], int(cfg[CF_ORDER])
        t = k * ts
        for i in range(cmd.shape[0]):
            if not math.isfinite(cmd[i]):  # a controller's NaN would only show up later, as a lost state
                status[ST_CAUSE] = CAUSE_COMMAND
                status[ST_T_LOSS] = t
                return False
        apply_command(u, vp, cmd)
        derivatives(x, u, vp, tp, aux, dx)  # the first stage: begin's outputs are at this state
        n = substeps(stiffness(x, vp, tp, aux), ts, cfg[CF_HMAX], order)
        if n > N_SUB_MAX:
            status[ST_CAUSE] = CAUSE_STIFF
            status[ST_T_LOSS] = t
            append_row(log, status, t, x, u, aux, meas)
            return False
        if k % int(cfg[CF_LOG_EVERY]) == 0:
            append_row(log, status, t, x, u, aux, meas)
        h = ts / n
        for j in range(n):
            if j > 0:
                rhs(x, u, vp, tp, rp, aux, dx)
            rk_step(x, u, vp, tp, rp, aux, dx, work, h, order)
        status[ST_STEPS] += n
        return True

    @njit
    def advance(k, x, u, aux, dx, work, drv, meas, cmd, vp, tp, rp, dp, lim, cfg, log, status, sp, ss, ep, es):
        """``finish`` of sample ``k`` and ``begin`` of the next, in one call: what a caller
        in Python does between two calls of its controller."""
        if not finish(k, x, u, aux, dx, work, cmd, meas, vp, tp, rp, cfg, log, status):
            return False
        return begin(k + 1, x, u, aux, dx, drv, meas, vp, tp, rp, dp, lim, cfg, log, status, sp, ss, ep, es)

    return begin, finish, advance


@functools.cache
def closed_loop(plant, driver, control, sense=None):
    """The compiled loop of ``plant``, ``driver`` and a compiled controller step
    ``control(cp, cs, vp, meas, cmd)`` (seeing the car through ``sense``, see
    :func:`stepper`): the stepper's two halves around the controller.

    It runs a *batch* of runs: every argument has one more leading axis than a run's own
    array, and run ``b`` owns row ``b`` of each (its state, parameters, settings, log,
    status). The runs go one after the other, each through the same begin / control /
    finish as alone, so a run's numbers do not depend on the batch it is in; a run that
    ends early (lost, stopped) just ends, and the next begins. A run alone is a batch of
    one (:func:`run_compiled`), so there is one compiled loop per combination, not two
    (:mod:`evdiff.simulation.batch` packs the batches)."""
    begin, finish, _ = stepper(plant, driver) if sense is None else stepper(plant, driver, sense)

    @njit
    def run(X, U, AUX, DX, WORK, DRV, MEAS, CMD, VP, TP, RP, DP, CP, CS, LIM, CFG, LOG, STATUS, SP, SS, EP, ES):
        for b in range(X.shape[0]):
            x, u, aux, dx, work, drv, meas, cmd = X[b], U[b], AUX[b], DX[b], WORK[b], DRV[b], MEAS[b], CMD[b]
            vp, tp, rp, dp, cp, cs, lim, cfg = VP[b], TP[b], RP[b], DP[b], CP[b], CS[b], LIM[b], CFG[b]
            log, status, sp, ss, ep, es = LOG[b], STATUS[b], SP[b], SS[b], EP[b], ES[b]
            k = 0
            while begin(k, x, u, aux, dx, drv, meas, vp, tp, rp, dp, lim, cfg, log, status, sp, ss, ep, es):
                control(cp, cs, vp, meas, cmd)
                if not finish(k, x, u, aux, dx, work, cmd, meas, vp, tp, rp, cfg, log, status):
                    break
                k += 1

    return run


class Workspace:
    """The arrays of one run, allocated from the layouts: state ``x`` (copied from ``x0``),
    input ``u``, outputs ``aux``, derivative ``dx``, Runge-Kutta ``work``, driver command
    ``drv``, measurement ``meas``, motor command ``cmd``, ``status`` and the ``log`` of
    ``log_rows`` rows of ``log_width`` columns (the plant's logged rows), allocated and not
    zeroed: only the rows written are kept."""

    def __init__(self, x0: np.ndarray, log_rows: int, log_width: int = LOG.size):
        self.x = np.array(x0, dtype=np.float64)
        self.u = INPUT.zeros()
        self.aux = AUX.zeros()
        self.dx = STATE.zeros()
        self.work = np.zeros((5, STATE.size))
        self.drv = DRIVER.zeros()
        self.drv[D_TIME] = -1.0  # no driver sample yet
        self.meas = MEASUREMENT.zeros()
        self.cmd = COMMAND.zeros()
        self.status = STATUS.zeros()
        self.status[ST_T_LOSS] = -1.0
        self.log = np.empty((max(int(log_rows), 0), log_width))

    @property
    def rows(self) -> np.ndarray:
        return self.log[:int(self.status[ST_ROWS])]


class Sensing(NamedTuple):
    """The sensors and the estimator of a run: the compiled ``kernel(sp, ss, ep, es, meas)``
    (None: the controller sees the truth) and its arrays (sensor parameters and state,
    estimator parameters and state)."""

    kernel: object = None
    sp: np.ndarray = np.zeros(1)
    ss: np.ndarray = np.zeros(1)
    ep: np.ndarray = np.zeros(1)
    es: np.ndarray = np.zeros(1)


NO_SENSING = Sensing()


class Stepper:
    """A run driven sample by sample from Python (a Python controller, the Gymnasium
    environment), through the same compiled halves as the compiled loop::

        running = stepper.begin()       # the first measurement is in ws.meas
        while running:
            ws.cmd[:] = ...             # the controller's command
            running = stepper.advance() # finish this sample, begin the next
    """

    def __init__(self, plant, driver, ws: Workspace, vp, tp, rp, dp, lim, cfg, sensing: Sensing = NO_SENSING):
        self._begin, _, self._advance = (stepper(plant, driver) if sensing.kernel is None
                                         else stepper(plant, driver, sensing.kernel))
        self.ws, self.vp, self.tp, self.rp, self.dp, self.lim, self.cfg = ws, vp, tp, rp, dp, lim, cfg
        self._z = (sensing.sp, sensing.ss, sensing.ep, sensing.es)
        self.k = 0

    def begin(self) -> bool:
        """Begin the first sample; True if the run goes on (the measurement is in ``ws.meas``)."""
        w = self.ws
        with compile_notice(self._begin, "the sample stepper of this car and driver"):
            return bool(self._begin(self.k, w.x, w.u, w.aux, w.dx, w.drv, w.meas, self.vp, self.tp, self.rp,
                                    self.dp, self.lim, self.cfg, w.log, w.status, *self._z))

    def _first_advance(self) -> bool:
        with compile_notice(self._advance, "the sample stepper of this car and driver"):
            return self._advance_now()

    def advance(self) -> bool:
        """Finish this sample with the command in ``ws.cmd`` and begin the next; True if the
        run goes on."""
        if self.k == 0:
            return self._first_advance()
        return self._advance_now()

    def _advance_now(self) -> bool:
        w = self.ws
        self.k += 1
        return bool(self._advance(self.k - 1, w.x, w.u, w.aux, w.dx, w.work, w.drv, w.meas, w.cmd, self.vp,
                                  self.tp, self.rp, self.dp, self.lim, self.cfg, w.log, w.status, *self._z))

    @property
    def t(self) -> float:
        """Time of the sample being begun or finished (s)."""
        return self.k * float(self.cfg[CF_TS])


def run_compiled(plant, driver, control, ws: Workspace, vp, tp, rp, dp, cp, cs, lim, cfg,
                 sensing: Sensing = NO_SENSING) -> None:
    """The whole run in the compiled loop (a batch of one: each array as its only row)."""
    run_batch(plant, driver, control, sensing.kernel,
              *(a[None] for a in (ws.x, ws.u, ws.aux, ws.dx, ws.work, ws.drv, ws.meas, ws.cmd, vp, tp, rp, dp, cp,
                                  cs, lim, cfg, ws.log, ws.status, sensing.sp, sensing.ss, sensing.ep, sensing.es)))


def run_batch(plant, driver, control, sense, *arrays) -> None:
    """Run the batch held by ``arrays`` (the 22 stacked arrays of :func:`closed_loop`'s
    ``run``, in its order) in the compiled loop of the combination."""
    # the cached loop without sensing is keyed on three arguments (as every caller asks for it)
    run = closed_loop(plant, driver, control) if sense is None else closed_loop(plant, driver, control, sense)
    with compile_notice(run, "the closed loop of this car, driver and controller"):
        run(*arrays)
