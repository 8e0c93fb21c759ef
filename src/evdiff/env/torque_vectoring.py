"""A Gymnasium environment: learn or test a torque-vectoring policy on the evdiff car.

The plant is the same compiled model and integrator as :class:`~evdiff.simulation.Simulation`
(one source of the physics); the policy acts at ``policy_frequency_Hz`` (100 Hz by default)
while the plant and its torque hold run at the vehicle's controller rate (1 kHz), as
HighwayEnv separates its simulation and policy frequencies.

- Observation (float32): vx, vy (m/s), side slip (rad), yaw rate and its neutral-steer
  target r* (rad/s), steer (rad), target speed (m/s), the four wheel speeds (rad/s), ax, ay
  (m/s^2), roll (rad), roll rate (rad/s).
- Action (float32, in [-1, 1]^2): (T_L, T_R) as fractions of the motor torque cap; the
  motors' power and torque limits apply as in the simulator.
- Reward per policy step: -(beta / 0.01 rad)^2 - w_r ((r - r*) / 0.1 rad/s)^2, averaged
  over the plant samples of the step; w_r = ``yaw_rate_weight``. The paper's two errors,
  made dimensionless by a side slip and a yaw-rate error a driver would notice.
- ``terminated`` when the car loses stability (``info["cause"]`` says how: side slip,
  spin, wheel lock or flare, speed collapse), with a final reward of -100 (below any
  running step's); ``truncated`` at the scenario's end.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from evdiff.controllers import kernels as CK
from evdiff.models import vehicle as V
from evdiff.parameters.vehicle import Vehicle, load_vehicle
from evdiff.scenarios.kernels import steer_angle
from evdiff.scenarios.scenario import Scenario, load_scenario
from evdiff.simulation import kernels as SK
from evdiff.simulation.simulation import StabilityLimits

OBS_NAMES = ("vx_mps", "vy_mps", "side_slip_rad", "yaw_rate_radps", "yaw_rate_target_radps",
             "steer_rad", "vx_target_mps", "wheel_speed_fl_radps", "wheel_speed_fr_radps",
             "wheel_speed_rr_radps", "wheel_speed_rl_radps", "ax_mps2", "ay_mps2", "roll_rad",
             "roll_rate_radps")
# bounds of the observation: beyond any state a running car reaches (observations clip here)
OBS_HIGH = np.array([100.0, 50.0, math.pi, 20.0, 20.0, 1.0, 100.0, 1000.0, 1000.0, 1000.0, 1000.0,
                     200.0, 200.0, 1.0, 50.0], dtype=np.float32)
OBS_LOW = -OBS_HIGH
OBS_LOW[0] = 0.0
BETA_SCALE = 0.01  # rad
YAW_SCALE = 0.1  # rad/s


class TorqueVectoringEnv(gym.Env):
    """The car of ``vehicle`` running ``scenario``; the agent sets both rear torques.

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
    """

    metadata = {"render_modes": []}

    def __init__(self, vehicle: Vehicle | str = "fsae-ev", scenario: Scenario | str = "step-0.1", *,
                 policy_frequency_Hz: float = 100.0, yaw_rate_weight: float = 1.0,
                 limits: StabilityLimits | None = None):
        self.vehicle = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        self.ts = self.vehicle.controllers.sample_time_s
        ratio = 1.0 / (policy_frequency_Hz * self.ts)
        self.n_plant = int(round(ratio))
        if self.n_plant < 1 or abs(ratio - self.n_plant) > 1e-9:
            raise ValueError(f"policy_frequency_Hz = {policy_frequency_Hz} must divide the controller rate "
                             f"{1 / self.ts:g} Hz")
        self.yaw_rate_weight = float(yaw_rate_weight)
        tyre = self.vehicle.magic_formula()
        self._vp, self._tp = V.pack_vehicle(self.vehicle, tyre), tyre.params
        self._sp = self.scenario.packed()
        self._lim = (limits or StabilityLimits()).packed()
        self._cap = self.vehicle.powertrain.torque_cap_Nm
        self._l = self.vehicle.wheelbase_m
        self._n_total = int(round(self.scenario.total_duration_s / self.ts))
        self.observation_space = spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._u = np.zeros(V.N_INPUT)
        self._aux = np.zeros(V.N_AUX)
        self._dx = np.zeros(V.N_STATE)
        self._work = np.zeros((5, V.N_STATE))
        self._meas = np.zeros(CK.N_MEAS)
        self._status = np.zeros(3)
        self._nolog = np.zeros((0, SK.N_LOG))
        self._x = None

    def _observe(self, k: int) -> np.ndarray:
        t = k * self.ts
        delta = steer_angle(self._sp, t)
        SK.measure(self._x, t, delta, self.scenario.speed_mps, self._aux, self._meas)
        m = self._meas
        r_star = m[CK.M_VX] * delta / self._l
        obs = np.array([m[CK.M_VX], m[CK.M_VY], m[CK.M_BETA], m[CK.M_R], r_star, delta, m[CK.M_VX_TARGET],
                        m[CK.M_W1], m[CK.M_W2], m[CK.M_W3], m[CK.M_W4], m[CK.M_AX], m[CK.M_AY],
                        m[CK.M_PHI], m[CK.M_P]], dtype=np.float32)
        return np.clip(np.nan_to_num(obs, nan=0.0), OBS_LOW, OBS_HIGH)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._x = V.straight_running_state(self.vehicle, self.scenario.speed_mps)
        self._k = 0
        self._status[:] = (SK.STABLE, -1.0, 0.0)
        V.set_inputs(self._u, self._vp, steer_angle(self._sp, 0.0), self._x[V.S_T3], self._x[V.S_T4])
        V.vehicle_rhs(self._x, self._u, self._vp, self._tp, self._dx, self._aux)
        return self._observe(0), {"t_s": 0.0}

    def step(self, action):
        if self._x is None:
            raise RuntimeError("call reset() before step()")
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        t_l, t_r = float(a[0]) * self._cap, float(a[1]) * self._cap
        cost = 0.0
        n = 0
        for _ in range(self.n_plant):
            if self._k >= self._n_total:
                break
            t = self._k * self.ts
            delta = steer_angle(self._sp, t)
            V.set_inputs(self._u, self._vp, delta, t_r, t_l)
            SK.plant_period(self._k, t, self._x, self._u, self._vp, self._tp, self.ts, self.ts, 2, 1,
                            self._lim, self.scenario.speed_mps, self._nolog, 0, self._work, self._dx,
                            self._aux, self._status)
            self._k += 1
            n += 1
            if self._status[0] != SK.STABLE:
                break
            beta = math.atan2(self._x[V.S_VY], self._x[V.S_VX])
            r_err = self._x[V.S_VX] * delta / self._l - self._x[V.S_R]
            cost += (beta / BETA_SCALE) ** 2 + self.yaw_rate_weight * (r_err / YAW_SCALE) ** 2
        terminated = self._status[0] != SK.STABLE
        truncated = (not terminated) and self._k >= self._n_total
        info = {"t_s": self._k * self.ts, "cause": SK.CAUSE_NAMES[int(self._status[0])],
                "torque_rl_Nm": float(self._aux[V.A_TQ4]), "torque_rr_Nm": float(self._aux[V.A_TQ3])}
        if terminated:
            # a lost car: its state may be far outside the observation's sense
            return self._observe(self._k - 1), -100.0, True, False, info
        reward = -cost / max(n, 1)
        return self._observe(self._k), float(reward), False, truncated, info
