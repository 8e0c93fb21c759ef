"""A Gymnasium environment: learn or test a torque-vectoring policy on the evdiff car.

The plant is stepped by the same compiled stepper as :class:`~evdiff.simulation.Simulation`
(:class:`~evdiff.simulation.loop.Stepper`: one source of the physics and of the loop); the
policy acts at ``policy_frequency_Hz`` (100 Hz by default) while the plant and its torque
hold run at the vehicle's controller rate (1 kHz), as HighwayEnv separates its simulation
and policy frequencies.

- Observation (float32, :data:`OBS_NAMES`): the controller's measurement at the sample
  instant (:data:`evdiff.models.layout.MEASUREMENT` without the time) and the
  neutral-steer yaw rate r* after the yaw rate.
- Action (float32, in [-1, 1]^n, ``env.action_names``): the torque of each motor of the
  car (``torque_<motor>_Nm``: rear-right, rear-left on the paper's car), as fractions of
  that motor's torque cap; the motors' power and torque limits apply as in the simulator.
- Reward per policy step: -(beta / 0.01 rad)^2 - w_r ((r - r*) / 0.1 rad/s)^2, averaged
  over the plant samples of the step; w_r = ``yaw_rate_weight``. The paper's two errors,
  made dimensionless by a side slip and a yaw-rate error a driver would notice.
- ``terminated`` when the car loses stability (``info["cause"]`` says how: side slip,
  spin, wheel lock or flare, speed collapse), with a final reward of -100 (below any
  running step's); ``truncated`` at the scenario's end.
- ``info["measurement"]``: the measurement in full precision, by name.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from evdiff.layout import WHEELS, Layout, Row
from evdiff.models.layout import (
    AUX, CAUSE_NAMES, COMMAND, M_DELTA, M_VX, MEASUREMENT, MOTORS, NORMAL_ENDS, S_R, S_VX, S_VY, ST_CAUSE,
)
from evdiff.parameters.vehicle import Vehicle
from evdiff.scenarios.scenario import Scenario
from evdiff.simulation.simulation import Simulation, StabilityLimits

_rows = [r for r in MEASUREMENT if r.name not in ("t_s", "speed_over_ground_mps")]  # GNSS: only with sensors
_at = [r.name for r in _rows].index("yaw_rate_radps") + 1
OBSERVATION = Layout("observation", _rows[:_at] + [
    Row("yaw_rate_target_radps", "rad/s", "neutral-steer yaw rate r* = vx delta / l (E36)")] + _rows[_at:])
OBS_NAMES = OBSERVATION.names

# bounds of the observation: beyond any state a running car reaches (observations clip here)
_BOUND = {"vx_mps": 100.0, "vy_mps": 50.0, "side_slip_rad": np.pi, "yaw_rate_radps": 20.0,
          "yaw_rate_target_radps": 20.0, "steer_rad": 1.0, "vx_target_mps": 100.0, "brake_demand": 1.0,
          "throttle_released": 1.0,
          **{f"wheel_speed_{w}_radps": 1000.0 for w in WHEELS},
          "ax_mps2": 200.0, "ay_mps2": 200.0, "roll_rad": 1.0, "roll_rate_radps": 50.0,
          **{f"torque_{m}_Nm": 5000.0 for m in MOTORS}}
OBS_HIGH = np.array([_BOUND[n] for n in OBS_NAMES], dtype=np.float32)
OBS_LOW = -OBS_HIGH
OBS_LOW[OBSERVATION["vx_mps"]] = OBS_LOW[OBSERVATION["brake_demand"]] = OBS_LOW[OBSERVATION["throttle_released"]] = 0.0
BETA_SCALE = 0.01  # rad
YAW_SCALE = 0.1  # rad/s
_FROM_MEAS = np.array([MEASUREMENT[n] if n in MEASUREMENT else -1 for n in OBS_NAMES])


class TorqueVectoringEnv(gym.Env):
    """The car of ``vehicle`` running ``scenario``; the agent sets the motor torques.

    Parameters
    ----------
    vehicle : Vehicle or str
        A vehicle, preset name or YAML path.
    scenario : Scenario or str
        The steering and speed of an episode (built-in name, YAML path or Scenario).
    policy_frequency_Hz : float
        How often the agent acts; must divide the vehicle's controller rate.
    yaw_rate_weight : float
        Weight of the yaw-rate error in the reward.
    limits : StabilityLimits, optional
        When an episode counts as lost.
    record : bool
        Keep the episode's log: :meth:`solution` returns it as a Solution.
    """

    metadata = {"render_modes": []}

    def __init__(self, vehicle: Vehicle | str = "fsae-ev", scenario: Scenario | str = "step-0.1", *,
                 policy_frequency_Hz: float = 100.0, yaw_rate_weight: float = 1.0,
                 limits: StabilityLimits | None = None, record: bool = False, sensors=None,
                 estimator: str | None = None):
        # sensors / estimator: what the agent observes (evdiff.simulation.sensing); the reward
        # stays on the true states
        self._sim = Simulation(vehicle, None, scenario, limits=limits, sensors=sensors, estimator=estimator)
        self.vehicle, self.scenario, self.ts = self._sim.vehicle, self._sim.scenario, self._sim.ts
        ratio = 1.0 / (policy_frequency_Hz * self.ts)
        self.n_plant = int(round(ratio))
        if self.n_plant < 1 or abs(ratio - self.n_plant) > 1e-9:
            raise ValueError(f"policy_frequency_Hz = {policy_frequency_Hz} must divide the controller rate "
                             f"{1 / self.ts:g} Hz")
        self.yaw_rate_weight = float(yaw_rate_weight)
        self.record = bool(record)
        motors = self.vehicle.powertrain.motor_names
        self.action_names = tuple(f"torque_{m}_Nm" for m in motors)
        self._slots = np.array([COMMAND[n] for n in self.action_names])
        self._applied = np.array([AUX[n] for n in self.action_names])
        self._cap = np.array([getattr(self.vehicle.powertrain.motors, m).torque_cap_Nm for m in motors])
        self._l = self.vehicle.wheelbase_m
        self.observation_space = spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(len(motors),), dtype=np.float32)
        self._stepper = None

    def _observe(self) -> np.ndarray:
        m = self._ws.meas
        obs = np.where(_FROM_MEAS >= 0, m[np.maximum(_FROM_MEAS, 0)], m[M_VX] * m[M_DELTA] / self._l)
        return np.clip(np.nan_to_num(obs.astype(np.float32), nan=0.0), OBS_LOW, OBS_HIGH)

    def _info(self) -> dict:
        ws = self._ws
        return {"t_s": self._stepper.t, "cause": CAUSE_NAMES[int(ws.status[ST_CAUSE])],
                "measurement": MEASUREMENT.unpack(ws.meas),
                **{n: float(ws.aux[i]) for n, i in zip(self.action_names, self._applied)}}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._ws = self._sim.workspace(None if self.record else 0)
        self._stepper = self._sim.stepper(self._ws)
        self._stepper.begin()
        return self._observe(), {"t_s": 0.0, "measurement": MEASUREMENT.unpack(self._ws.meas)}

    def step(self, action):
        if self._stepper is None:
            raise RuntimeError("call reset() before step()")
        ws = self._ws
        ws.cmd[self._slots] = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0) * self._cap
        cost, n, running = 0.0, 0, True
        for _ in range(self.n_plant):
            running = self._stepper.advance()
            if not running:
                break
            x = ws.x  # the reward is on the true states, whatever the agent observes
            vx, beta = x[S_VX], math.atan(x[S_VY] / max(x[S_VX], 1e-3))
            r_err = vx * ws.meas[M_DELTA] / self._l - x[S_R]
            cost += (beta / BETA_SCALE) ** 2 + self.yaw_rate_weight * (r_err / YAW_SCALE) ** 2
            n += 1
        terminated = CAUSE_NAMES[int(ws.status[ST_CAUSE])] not in NORMAL_ENDS
        truncated = not terminated and not running
        info = self._info()
        if terminated:
            # a lost car: its state may be far outside the observation's sense
            return self._observe(), -100.0, True, False, info
        return self._observe(), float(-cost / max(n, 1)), False, truncated, info

    def solution(self):
        """The episode so far as a :class:`~evdiff.solution.Solution` (``record=True``)."""
        if not self.record:
            raise RuntimeError("make the environment with record=True to keep the episode's log")
        return self._sim.solution(self._ws)
