"""What a car can reach at all: a lower bound on the yaw-rate error after a steer step, from
the largest yaw moment its tyres can produce (docs/paper.md section 3).

The yaw balance E2, Iz dr/dt = sum Mz, with sum Mz = sum_i (x_i Fyb_i - y_i Fxb_i) (E3d),
bounds the yaw acceleration by M_max / Iz. Each tyre's force lies inside its friction
ellipse, so abs(Fxb_i, Fyb_i) <= mu_max(Fz_i) Fz_i with mu_max = max(mu_x, mu_y), the Magic
Formula's peak coefficients at that load (camber only lowers mu_y), and the moment of wheel
i is at most rho_i mu_max(Fz_i) Fz_i, rho_i = sqrt(x_i^2 + y_i^2) its distance from the
mass centre. The loads may be shared out in any way that sums to m g (the model has no
downforce, model.md section 3.8): M_max is the largest sum over every such share
(:func:`max_yaw_moment_Nm`).

After an instantaneous step of r* at t0 from a yaw rate r0 (Delta = r* - r0 > 0), r(t) <=
r0 + M_max (t - t0) / Iz, so abs(r* - r) >= Delta - M_max (t - t0) / Iz until that reaches
zero at T = Delta Iz / M_max, and over a window of length W

    integral of abs(r* - r) dt >= Delta^2 Iz / (2 M_max)                 (T <= W)
                                 Delta W - M_max W^2 / (2 Iz)           (T > W)

and e_r (E35, the mean over the window) >= that integral / W.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from evdiff.models.vehicle import G


def wheel_lever_arms_m(vehicle) -> np.ndarray:
    """rho_i = sqrt(x_i^2 + y_i^2) of wheels fl, fr, rr, rl from the mass centre (m)."""
    c = vehicle.chassis
    front = math.hypot(c.lf_m, c.track_front_m / 2)
    rear = math.hypot(c.lr_m, c.track_rear_m / 2)
    return np.array([front, front, rear, rear])


def peak_tyre_force_N(vehicle, fz) -> np.ndarray:
    """mu_max(Fz) Fz: the largest force magnitude the vehicle's tyre can carry at load ``fz``
    (N) on the vehicle's road (its road_friction_scale), at zero camber and the file's
    pressure; 0 for a lifted wheel."""
    tyre = vehicle.magic_formula()
    kw = {} if vehicle.tyre.pressure_Pa is None else {"pressure": vehicle.tyre.pressure_Pa}
    fz = np.maximum(np.asarray(fz, dtype=float), 0.0)
    mux, muy = tyre.peak_friction(np.maximum(fz, 1.0), **kw)
    return np.maximum(np.atleast_1d(mux), np.atleast_1d(muy)) * fz


LOAD_GRID_POINTS = 1000
"""Steps of m g in :func:`max_yaw_moment_Nm`'s load grid (about 3 N for the 318 kg car); the
grid's error is added to the result, so it stays an upper bound."""


def _max_plus(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """c[k] = max over j <= k of a[j] + b[k - j] (the best split of k grid steps)."""
    n = len(a)
    j = np.arange(n)
    k = j[:, None]
    pair = np.where(j[None, :] <= k, a[None, :] + b[np.clip(k - j[None, :], 0, n - 1)], -np.inf)
    return pair.max(axis=1)


def max_yaw_moment_Nm(vehicle) -> float:
    """M_max: the largest yaw moment about the mass centre the four tyres can produce
    together, over every share of the weight m g among the wheels (module docstring).

    The share is searched exactly on a grid of :data:`LOAD_GRID_POINTS` steps of m g (a
    max-plus split over the wheels, since the moment is a sum of one term per wheel), and
    the grid's error, at most the steepest slope of a wheel's term times one step per
    wheel, is added: the result is an upper bound, whatever the shape of mu_max(Fz) Fz."""
    rho = wheel_lever_arms_m(vehicle)
    weight = vehicle.chassis.mass_kg * G
    fz = np.linspace(0.0, weight, LOAD_GRID_POINTS + 1)
    force = peak_tyre_force_N(vehicle, fz)
    terms = [r * force for r in rho]
    best = terms[0]
    for term in terms[1:]:
        best = _max_plus(best, term)
    step = fz[1] - fz[0]
    slope = float(np.max(np.abs(np.diff(force)))) / step
    return float(best[-1] + np.sum(rho) * slope * step)


@dataclass(frozen=True)
class StepBound:
    """The lower bound on the yaw-rate error after a step of r* (module docstring)."""

    delta_r_radps: float  # r* - r0
    yaw_inertia_kgm2: float
    max_yaw_moment_Nm: float
    window_s: float

    @property
    def rise_time_s(self) -> float:
        """T: the shortest time in which the yaw rate can reach r*."""
        return self.delta_r_radps * self.yaw_inertia_kgm2 / self.max_yaw_moment_Nm

    @property
    def integral_rad(self) -> float:
        """Lower bound on the integral of abs(r* - r) over the window (rad)."""
        d, iz, m, w = self.delta_r_radps, self.yaw_inertia_kgm2, self.max_yaw_moment_Nm, self.window_s
        if d <= 0:
            return 0.0
        if self.rise_time_s <= w:
            return d * d * iz / (2 * m)
        return d * w - m * w * w / (2 * iz)

    @property
    def e_r_radps(self) -> float:
        """Lower bound on e_r, the mean of abs(r* - r) over the window (rad/s)."""
        return self.integral_rad / self.window_s

    def window_needed_s(self, e_r: float) -> float:
        """The window over which a mean error ``e_r`` would be reachable: integral / e_r."""
        return self.integral_rad / e_r if e_r > 0 else math.inf


def step_bound(vehicle, r_star_radps: float, window_s: float, r0_radps: float = 0.0,
               m_max: float | None = None) -> StepBound:
    """The bound after a step of r* to ``r_star_radps`` from ``r0_radps``, for a window of
    ``window_s`` s (M_max from :func:`max_yaw_moment_Nm` unless given)."""
    m_max = max_yaw_moment_Nm(vehicle) if m_max is None else m_max
    return StepBound(abs(r_star_radps) - abs(r0_radps), vehicle.chassis.yaw_inertia_kgm2, m_max, window_s)


def scenario_step_bound(vehicle, scenario, m_max: float | None = None) -> StepBound:
    """The bound for a step scenario at its nominal speed: r* = vx delta / l (E36) from r = 0
    (straight running), over the scenario's metric window."""
    t0, t1 = scenario.window
    r_star = scenario.speed_mps * abs(scenario.amplitude_rad) / vehicle.wheelbase_m
    return step_bound(vehicle, r_star, t1 - t0, 0.0, m_max)
