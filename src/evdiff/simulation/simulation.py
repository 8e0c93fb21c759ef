"""``Simulation(vehicle, controller, scenario)``: the nonlinear car in closed loop.

Fixed-step Heun (or RK4; see :mod:`evdiff.simulation.loop` for the step size and the speed
range it is valid for), the controller sampled every ``ts`` with zero-order hold, motor
limits and the optional motor lag inside the plant. Built-in controllers run in the
compiled loop; any other object with ``reset``/``step`` is called from Python between the
same two compiled halves of each sample (:class:`~evdiff.simulation.loop.Stepper`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from evdiff.controllers.base import BuiltinController, Measurement
from evdiff.controllers.registry import make_controller
from evdiff.errors import EvdiffInputError, RunSizeError
from evdiff.models import vehicle as V
from evdiff.models.layout import (
    CAUSE_COMMAND, CAUSE_NAMES, COMMAND, LIMITS, NORMAL_ENDS, ST_CAUSE, ST_STEPS, ST_T_LOSS,
)
from evdiff.parameters.vehicle import Vehicle, load_vehicle
from evdiff.scenarios.scenario import Scenario, load_scenario
from evdiff.simulation.loop import SETTINGS, Stepper, Workspace, logged_columns, run_compiled
from evdiff.simulation.sensing import SensingSpec, _check as _check_sensing, build as build_sensing
from evdiff.solution import Solution


MAX_LOG_BYTES = 1 << 30
"""Largest log a run may allocate (1 GiB, ~35 min of a 59-column log at 1 kHz); raise it
with ``Simulation(..., max_log_bytes=...)``."""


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
        """The vector of :data:`evdiff.models.layout.LIMITS`."""
        # |beta| < pi/2 whenever vx > 0, so a limit at or beyond it never trips
        beta = self.side_slip_rad
        return LIMITS.pack({
            "tan_side_slip": math.tan(beta) if beta < 0.5 * math.pi else math.inf,
            "yaw_rate_radps": self.yaw_rate_radps, "speed_fraction": self.speed_fraction,
            "slip_ratio_lock": self.slip_ratio_lock, "slip_ratio_flare": self.slip_ratio_flare})


def motor_commands(vehicle) -> tuple[tuple[int, str], ...]:
    """(index in :data:`~evdiff.models.layout.COMMAND`, name) of each motor the car has: the
    torques a controller returns by name."""
    return tuple((COMMAND[f"torque_{m}_Nm"], f"torque_{m}_Nm") for m in vehicle.powertrain.motor_names)


def command_vector(torques, controller_name: str, t: float, out: np.ndarray, motors) -> None:
    """A Python controller's torques by name into the command vector ``out``: anything but
    a mapping of every motor's torque (``motors``, from :func:`motor_commands`) is refused,
    naming the sample (the loop itself refuses a non-finite torque, at no cost per sample)."""
    try:
        for i, name in motors:
            out[i] = torques[name]
        if len(torques) == len(motors):
            return
    except (KeyError, TypeError, IndexError, ValueError):
        pass
    names = [n for _, n in motors]
    wanted = ", ".join(f"'{n}': ..." for n in names)
    raise EvdiffInputError(
        f"controller {controller_name} returned {torques!r} at t = {t:.3f} s; step() returns the torque of each "
        f"motor by name, {{{wanted}}} (N m at the wheel, an axle motor's at the axle; this car's motors are {', '.join(names)})")


class Simulation:
    """The closed loop of a vehicle, a controller and a scenario.

    Parameters
    ----------
    vehicle : Vehicle or str
        A :class:`~evdiff.parameters.vehicle.Vehicle`, a preset name or a YAML path.
    controller : object or str
        A built-in name ('equal-torque', 'ackermann', 'side-slip-pid'), a built-in
        controller object, or any object with ``reset(*, vehicle, sample_time_s,
        trim_torque_Nm)`` and ``step(measurement) -> {"torque_rr_Nm": ..., "torque_rl_Nm": ...}``;
        None for a run stepped from outside through :meth:`stepper`.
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
    max_log_bytes : int, optional
        Largest log the run may allocate (default :data:`MAX_LOG_BYTES`); a longer run is
        refused (:class:`~evdiff.errors.RunSizeError`) before anything is allocated.
    """

    def __init__(self, vehicle, controller, scenario, *, sample_time_s: float | None = None,
                 max_step_s: float | None = None, log_every: int = 1,
                 limits: StabilityLimits | None = None, compiled: bool | None = None,
                 method: str = "rk2", sensors=None, estimator: str | None = None,
                 max_log_bytes: int | None = None):
        self.vehicle: Vehicle = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
        # None: the run is stepped from outside (.stepper(); the Gymnasium environment's agent)
        self.controller = make_controller(controller) if isinstance(controller, str) else controller
        self.scenario: Scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if sample_time_s is None and isinstance(self.controller, BuiltinController):
            sample_time_s = self.controller.overrides.get("sample_time_s")
        self.ts = float(sample_time_s or self.vehicle.controllers.sample_time_s)
        self.h_max = float(max_step_s or self.ts)
        if not (math.isfinite(self.ts) and self.ts > 0 and math.isfinite(self.h_max) and self.h_max > 0):
            raise EvdiffInputError(f"sample_time_s and max_step_s must be finite and > 0, got {self.ts!r}, "
                                   f"{self.h_max!r}")
        if int(log_every) < 1:
            raise EvdiffInputError(f"log_every must be >= 1, got {log_every!r}")
        self.log_every = int(log_every)
        if method not in ("rk4", "rk2"):
            raise EvdiffInputError(f"method must be 'rk4' or 'rk2', got {method!r}")
        self.method = method
        self.order = 4 if method == "rk4" else 2
        self.limits = limits or StabilityLimits()
        self.tyre = self.vehicle.magic_formula()
        self.vp = V.pack_vehicle(self.vehicle, self.tyre)
        self.tp = V.tyre_params(self.tyre, self.scenario.road)
        self.plant = V.plant_for(self.vehicle, self.scenario.road, braking=self.scenario.may_brake)
        # the packed inputs of every solve (the scenario, the road and the limits are frozen)
        self.dp, self.rp, self.lim = self.scenario.packed(self.vehicle), self.scenario.road.packed(), self.limits.packed()
        self.trim_torque_Nm = V.trim_torque_per_wheel(self.vehicle)
        builtin = isinstance(self.controller, BuiltinController)
        if builtin:
            self.controller.check_vehicle(self.vehicle)  # before anything runs: a layout it cannot drive
        # what the controller sees of the car: sensors and an estimator (simulation/sensing.py),
        # given here or carried by the controller (with_sensing); none: the truth, as in the paper
        if sensors is not None or estimator is not None:
            self.sensing = SensingSpec("ideal" if sensors is None else sensors, estimator)
            _check_sensing(self.sensing)
        else:
            self.sensing = getattr(self.controller, "sensing", None)
        self.logged = logged_columns(self.plant, self.sensing is not None)
        self._check_size(MAX_LOG_BYTES if max_log_bytes is None else max_log_bytes)
        # a built-in without a compiled kernel (kernel = None, e.g. 'mpc') runs in the Python path
        has_kernel = builtin and self.controller.kernel is not None
        self.compiled = has_kernel if compiled is None else bool(compiled)
        if self.compiled and not has_kernel:
            raise ValueError("only the built-in controllers with a compiled kernel run in the compiled loop")

    def _check_size(self, max_log_bytes: int) -> None:
        """Refuse a run with fewer than two samples (its metrics would be of nothing) or
        whose log would exceed ``max_log_bytes``, before anything is allocated."""
        duration = self.scenario.total_duration_s
        if self.samples < 2:
            raise RunSizeError(f"sample_time_s = {self.ts:g} s: a run of {duration:g} s needs at least two controller "
                               "samples; give a shorter sample time or a longer run")
        rows = self.log_rows
        size = rows * len(self.logged) * 8
        if size > max_log_bytes:
            raise RunSizeError(
                f"duration_s = {duration:g} s at sample_time_s = {self.ts:g} s logs {rows} rows of {len(self.logged)} "
                f"values, {size / 2**20:.0f} MiB, above the limit of {max_log_bytes / 2**20:.0f} MiB: shorten the run, "
                "log fewer rows (log_every) or raise max_log_bytes")

    @property
    def log_rows(self) -> int:
        """Rows the log of a whole run takes: one every ``log_every`` samples, and the last."""
        return self.samples // self.log_every + 2

    def reset_controller(self) -> None:
        """Reset the controller for this run (its car, sample time and trim torque)."""
        self.controller.reset(vehicle=self.vehicle, sample_time_s=self.ts, trim_torque_Nm=self.trim_torque_Nm)

    @property
    def controller_name(self) -> str:
        if self.controller is None:
            return "external"
        return getattr(self.controller, "name", None) or type(self.controller).__name__

    @property
    def samples(self) -> int:
        """Control samples of the run."""
        return int(round(self.scenario.total_duration_s / self.ts))

    def initial_state(self) -> np.ndarray:
        return V.straight_running_state(self.vehicle, self.scenario.speed_mps, self.tyre, self.vp)

    def settings(self) -> np.ndarray:
        """The loop's settings vector (:data:`evdiff.simulation.loop.SETTINGS`)."""
        return SETTINGS.pack({"sample_time_s": self.ts, "max_step_s": self.h_max, "order": self.order,
                              "log_every": self.log_every, "samples": self.samples})

    def workspace(self, log_rows: int | None = None) -> Workspace:
        """The arrays of a run from the initial state; room for every logged row by default."""
        return Workspace(self.initial_state(), self.log_rows if log_rows is None else log_rows,
                         len(self.logged))

    def _sensing(self):
        return build_sensing(self.sensing, self.vehicle, self.ts, self.scenario.speed_mps)

    def stepper(self, ws: Workspace) -> Stepper:
        """This run sample by sample (see :class:`~evdiff.simulation.loop.Stepper`)."""
        return Stepper(self.plant, self.scenario.drive, ws, self.vp, self.tp, self.rp, self.dp, self.lim,
                       self.settings(), self._sensing())

    def solve(self) -> Solution:
        """Run the scenario; returns a :class:`~evdiff.solution.Solution`."""
        if self.controller is None:
            raise ValueError("this Simulation has no controller: step it with .stepper(), or give one")
        t0 = time.perf_counter()
        ws = self.workspace()
        self.reset_controller()
        if self.compiled:
            c = self.controller
            run_compiled(self.plant, self.scenario.drive, c.kernel, ws, self.vp, self.tp, self.rp, self.dp, c.cp,
                         c.cs, self.lim, self.settings(), self._sensing())
        else:
            self._python_loop(ws)
        return self.solution(ws, time.perf_counter() - t0)

    def _python_loop(self, ws: Workspace) -> None:
        """The controller called from Python between the compiled halves of each sample."""
        stepper = self.stepper(ws)
        meas = Measurement(ws.meas)
        step, name, cmd = self.controller.step, self.controller_name, ws.cmd
        motors = motor_commands(self.vehicle)
        running = stepper.begin()
        while running:
            command_vector(step(meas), name, stepper.t, cmd, motors)
            running = stepper.advance()
        if int(ws.status[ST_CAUSE]) == CAUSE_COMMAND:
            bad = {n: float(v) for n, v in zip(COMMAND.names, cmd) if not math.isfinite(v)}
            raise EvdiffInputError(f"controller {name} returned a non-finite torque at t = "
                                   f"{ws.status[ST_T_LOSS]:.3f} s: {bad}")

    def solution(self, ws: Workspace, wall_time_s: float = 0.0) -> Solution:
        """The :class:`~evdiff.solution.Solution` of a workspace this simulation ran."""
        cause = CAUSE_NAMES[int(ws.status[ST_CAUSE])]
        fixed = {n: (self.scenario.road.friction if n.startswith("road_friction_") else 0.0) for n in self.plant.fixed}
        return Solution(
            log=ws.rows, columns=self.logged, fixed=fixed, wheelbase_m=self.vehicle.wheelbase_m, cause=cause,
            t_loss_s=None if cause in NORMAL_ENDS else float(ws.status[ST_T_LOSS]), controller=self.controller_name,
            scenario=self.scenario, vehicle_name=self.vehicle.name, rk_steps=int(ws.status[ST_STEPS]),
            wall_time_s=wall_time_s,
            motors=self.vehicle.powertrain.motor_names, driven=self.vehicle.powertrain.driven_wheels(),
            meta={"sample_time_s": self.ts, "max_step_s": self.h_max, "compiled": self.compiled,
                  "method": self.method,
                  "sensors": None if self.sensing is None else _sensors_name(self.sensing.sensors),
                  "estimator": None if self.sensing is None else self.sensing.estimator,
                  "vehicle": self.vehicle})  # what the energy ledger needs (docs/energy.md)


def _sensors_name(sensors) -> str:
    return sensors if isinstance(sensors, str) else getattr(sensors, "name", type(sensors).__name__)


def simulate(vehicle="fsae-ev", controller="side-slip-pid", scenario="step-0.1", **kwargs) -> Solution:
    """Shortcut: ``Simulation(vehicle, controller, scenario, **kwargs).solve()``."""
    return Simulation(vehicle, controller, scenario, **kwargs).solve()
