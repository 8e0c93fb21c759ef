"""``Simulation(vehicle, controller, scenario)``: the nonlinear car in closed loop.

Fixed-step Heun (or RK4; see :mod:`evdiff.simulation.kernels` for the step size and the
speed range it is valid for), the controller sampled every ``ts`` with zero-order hold, motor limits and
the optional motor lag inside the plant. Built-in controllers run in the compiled loop;
any other object with ``reset``/``step`` runs through a Python loop that calls the same
compiled plant once per sample.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from evdiff.controllers.controller import BuiltinController, Measurement, make_controller
from evdiff.controllers.kernels import N_MEAS
from evdiff.models import vehicle as V
from evdiff.parameters.vehicle import Vehicle, load_vehicle
from evdiff.scenarios.kernels import steer_angle
from evdiff.scenarios.scenario import Scenario, load_scenario
from evdiff.simulation import kernels as SK
from evdiff.solution import Solution


@dataclass(frozen=True)
class StabilityLimits:
    """When a run counts as lost (and stops). Defaults and why:

    - ``side_slip_rad`` 0.35 (20 deg): no race car recovers a drift like that; the paper's
      stable runs stay below 0.05 rad.
    - ``yaw_rate_radps`` 3.0: three times the neutral-steer yaw rate of the paper's
      largest test (0.13 rad at 15 m/s: 1.26 rad/s), only reached in a spin.
    - ``speed_fraction`` 0.5: the car has lost half its target speed (it has spun or
      ploughed off); below 1 m/s the integrator refuses anyway.
    - ``slip_ratio_lock`` 0.8 / ``slip_ratio_flare`` 0.8: a wheel at -80 % slip is as good
      as locked, one at +80 % has flared (spun up) far beyond the tyre's peak (~0.1).
    """

    side_slip_rad: float = 0.35
    yaw_rate_radps: float = 3.0
    speed_fraction: float = 0.5
    slip_ratio_lock: float = 0.8
    slip_ratio_flare: float = 0.8

    def packed(self) -> np.ndarray:
        lim = np.zeros(SK.N_LIM)
        # |beta| < pi/2 whenever vx > 0, so a limit at or beyond it never trips
        beta = self.side_slip_rad
        lim[SK.LIM_TAN_BETA] = math.tan(beta) if beta < 0.5 * math.pi else math.inf
        lim[SK.LIM_YAW] = self.yaw_rate_radps
        lim[SK.LIM_VX_FRAC] = self.speed_fraction
        lim[SK.LIM_KAPPA_LOCK], lim[SK.LIM_KAPPA_FLARE] = self.slip_ratio_lock, self.slip_ratio_flare
        return lim


class Simulation:
    """The closed loop of a vehicle, a controller and a scenario.

    Parameters
    ----------
    vehicle : Vehicle or str
        A :class:`~evdiff.parameters.vehicle.Vehicle`, a preset name or a YAML path.
    controller : object or str
        A built-in name ('equal-torque', 'ackermann', 'side-slip-pid'), a built-in
        controller object, or any object with ``reset(*, vehicle, sample_time_s,
        trim_torque_Nm)`` and ``step(measurement) -> (torque_rl_Nm, torque_rr_Nm)``.
    scenario : Scenario or str
        A :class:`~evdiff.scenarios.Scenario`, a built-in name ('step-0.1') or a YAML path.
    sample_time_s : float, optional
        Controller sampling time ts; default: a built-in controller's ``sample_time_s``
        setting, else the vehicle file's ``controllers.sample_time_s``.
    max_step_s : float, optional
        Largest integrator step; default ``ts`` (one step per sample when the wheel modes allow).
    log_every : int
        Log one row every ``log_every`` samples (1: every sample).
    limits : StabilityLimits
        When a run counts as lost.
    compiled : bool or None
        Force the compiled (True) or Python (False) loop for a built-in controller;
        None picks the compiled loop for built-ins.
    method : {'rk4', 'rk2'}
        Explicit Runge-Kutta of order 4 (classical) or 2 (Heun).
    """

    def __init__(self, vehicle, controller, scenario, *, sample_time_s: float | None = None,
                 max_step_s: float | None = None, log_every: int = 1,
                 limits: StabilityLimits | None = None, compiled: bool | None = None,
                 method: str = "rk2"):
        self.vehicle: Vehicle = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
        self.controller = make_controller(controller) if isinstance(controller, str) else controller
        self.scenario: Scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if sample_time_s is None and isinstance(self.controller, BuiltinController):
            sample_time_s = self.controller.overrides.get("sample_time_s")
        self.ts = float(sample_time_s or self.vehicle.controllers.sample_time_s)
        self.h_max = float(max_step_s or self.ts)
        if self.ts <= 0 or self.h_max <= 0:
            raise ValueError("sample_time_s and max_step_s must be > 0")
        if int(log_every) < 1:
            raise ValueError("log_every must be >= 1")
        self.log_every = int(log_every)
        if method not in ("rk4", "rk2"):
            raise ValueError(f"method must be 'rk4' or 'rk2', got {method!r}")
        self.method = method
        self.order = 4 if method == "rk4" else 2
        self.limits = limits or StabilityLimits()
        self.tyre = self.vehicle.magic_formula()
        self.vp = V.pack_vehicle(self.vehicle, self.tyre)
        self.tp = self.tyre.params
        builtin = isinstance(self.controller, BuiltinController)
        self.compiled = builtin if compiled is None else bool(compiled)
        if self.compiled and not builtin:
            raise ValueError("only the built-in controllers run in the compiled loop")

    @property
    def controller_name(self) -> str:
        return getattr(self.controller, "name", None) or type(self.controller).__name__

    def initial_state(self) -> np.ndarray:
        return V.straight_running_state(self.vehicle, self.scenario.speed_mps)

    def solve(self) -> Solution:
        """Run the scenario; returns a :class:`~evdiff.solution.Solution`."""
        t0 = time.perf_counter()
        x = self.initial_state()
        trim = float(x[V.S_T3])
        n_ctrl = int(round(self.scenario.total_duration_s / self.ts))
        n_rows = n_ctrl // self.log_every + 2
        # every row the loop writes is written whole, and only those rows are kept
        # (log[:rows]), so the 7 MB of a 15 s run need not be zeroed first
        log = np.empty((n_rows, SK.N_LOG))
        lim = self.limits.packed()
        sp = self.scenario.packed()
        vx_target = self.scenario.speed_mps
        self.controller.reset(vehicle=self.vehicle, sample_time_s=self.ts, trim_torque_Nm=trim)
        status = np.zeros(3)
        if self.compiled:
            c = self.controller
            rows = SK.closed_loop(x, self.vp, self.tp, c.kind, c.cp, c.cs, sp, vx_target, self.ts,
                                  self.h_max, self.order, n_ctrl, self.log_every, lim, log, status)
        else:
            rows = self._python_loop(x, sp, vx_target, n_ctrl, lim, log, status)
        cause, t_loss, steps = int(status[0]), float(status[1]), int(status[2])
        return Solution(
            log=log[:rows], wheelbase_m=self.vehicle.wheelbase_m, cause=SK.CAUSE_NAMES[cause],
            t_loss_s=None if cause == SK.STABLE else float(t_loss), controller=self.controller_name,
            scenario=self.scenario, vehicle_name=self.vehicle.name, rk4_steps=int(steps),
            wall_time_s=time.perf_counter() - t0,
            meta={"sample_time_s": self.ts, "max_step_s": self.h_max, "compiled": self.compiled,
                  "method": self.method})

    def _python_loop(self, x, sp, vx_target, n_ctrl, lim, log, status):
        """The loop of ``kernels.closed_loop`` with the controller called from Python;
        the plant still runs compiled (``kernels.plant_period``)."""
        u = np.zeros(V.N_INPUT)
        aux = np.zeros(V.N_AUX)
        dx = np.zeros(V.N_STATE)
        work = np.zeros((5, V.N_STATE))
        meas_arr = np.zeros(N_MEAS)
        meas = Measurement(meas_arr)
        rows = 0
        status[:] = (SK.STABLE, -1.0, 0.0)
        V.set_inputs(u, self.vp, steer_angle(sp, 0.0), 0.0, 0.0)
        V.vehicle_rhs(x, u, self.vp, self.tp, dx, aux)
        for k in range(n_ctrl):
            t = k * self.ts
            delta = steer_angle(sp, t)
            SK.measure(x, t, delta, vx_target, aux, meas_arr)
            t_l, t_r = self.controller.step(meas)
            if not (math.isfinite(t_l) and math.isfinite(t_r)):
                raise ValueError(f"controller {self.controller_name} returned a non-finite torque "
                                 f"at t = {t:.3f} s: ({t_l}, {t_r})")
            V.set_inputs(u, self.vp, delta, t_r, t_l)
            rows = SK.plant_period(k, t, x, u, self.vp, self.tp, self.ts, self.h_max, self.order,
                                   self.log_every, lim, vx_target, log, rows, work, dx, aux, status)
            if status[0] != SK.STABLE:
                break
        if status[0] == SK.STABLE:
            rows = SK.log_state(x, u, self.vp, self.tp, n_ctrl * self.ts, log, rows, dx, aux)
        return rows


def simulate(vehicle="fsae-ev", controller="side-slip-pid", scenario="step-0.1", **kwargs) -> Solution:
    """Shortcut: ``Simulation(vehicle, controller, scenario, **kwargs).solve()``."""
    return Simulation(vehicle, controller, scenario, **kwargs).solve()
