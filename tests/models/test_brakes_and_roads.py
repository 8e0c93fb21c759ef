"""Friction brakes and roads whose grip changes under the car."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.models.vehicle import G
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import Scenario
from evdiff.simulation import Simulation, StabilityLimits

NO_LOCK = StabilityLimits(slip_ratio_lock=1.01)  # braking tests: a locked wheel is allowed


def _stop(demand, road=None, **kw):
    """Straight at 15 m/s, then at 0.5 s the driver brakes with ``demand`` and asks for rest."""
    extra = {} if road is None else {"road": road}
    return Scenario(kind="step", amplitude_rad=0.0, onset_s=0.5, speed_mps=15.0, duration_s=6.0,
                    speed_profile={"times_s": [0.0, 0.5, 0.51], "speed_mps": [15.0, 15.0, 0.0]},
                    brake_profile={"times_s": [0.0, 0.5, 0.51], "demand": [0.0, 0.0, demand]}, **extra, **kw)


@pytest.mark.parametrize("demand", [0.6, 1.0])
def test_braking_to_rest_stops_no_shorter_than_friction_allows(demand):
    car = load_vehicle("fsae-ev")
    sol = Simulation(car, "equal-torque", _stop(demand), limits=NO_LOCK).solve()
    assert sol.cause == "stopped" and sol.stable
    i0 = np.searchsorted(sol.t, 0.5)
    v0, v1 = sol["vx_mps"][i0], sol["vx_mps"][-1]
    distance = sol["x_m"][-1] - sol["x_m"][i0]
    # the most any of the tyres can give at any load it could carry: no stop can be shorter
    mu_max = max(float(car.magic_formula().peak_friction(fz)[0]) for fz in np.linspace(20.0, 4000.0, 200))
    shortest = (v0**2 - v1**2) / (2.0 * mu_max * G)
    assert distance >= shortest
    assert distance < 2.0 * shortest  # and the brakes really brake


def test_a_wheel_braked_to_rest_is_held_without_chatter():
    """Rear-biased brakes lock the rear wheels: once at rest a wheel stays at exactly 0 (never
    backwards, no sign flips), the brake giving what holds it (the tyre's Fx R)."""
    car = load_vehicle("fsae-ev", **{"brakes.front_bias": 0.2})
    sol = Simulation(car, "equal-torque", _stop(1.0), limits=NO_LOCK).solve()
    w = sol["wheel_speed_rl_radps"]
    assert np.min(w) >= 0.0
    held = np.nonzero(w == 0.0)[0]
    assert len(held) > 100 and np.all(w[held[0]:] == 0.0)
    holding = sol["brake_torque_rl_Nm"][held] - sol["fx_rl_N"][held] * car.wheels.radius_m  # J dw = -Fx R + brake = 0
    assert np.max(np.abs(holding)) < 1e-6 * car.brakes.max_torque_Nm  # what it holds, not all it could


def test_on_split_grip_the_car_yaws_towards_the_high_grip_side():
    """Braking with the left wheels on grip and the right on ice, no steering correction: the
    left brakes pull harder and the car turns left (r > 0)."""
    car = load_vehicle("fsae-ev")
    road = {"kind": "split", "left_friction": 1.0, "right_friction": 0.3}
    sol = Simulation(car, "equal-torque", _stop(0.6, road=road), limits=NO_LOCK).solve()
    braking = sol.t > 0.6
    assert sol["road_friction_fl"][0] == 1.0 and sol["road_friction_fr"][0] == 0.3
    assert np.all(sol["yaw_rate_radps"][braking] > 0.0)
    assert sol["heading_rad"][-1] > 0.05
    mirrored = Simulation(car, "equal-torque", _stop(0.6, road={**road, "left_friction": 0.3, "right_friction": 1.0}),
                          limits=NO_LOCK).solve()
    n = min(len(sol), len(mirrored))
    np.testing.assert_allclose(mirrored["yaw_rate_radps"][:n], -sol["yaw_rate_radps"][:n], atol=1e-9)


def test_a_friction_step_reaches_each_wheel_as_it_crosses():
    """Each wheel reads the friction at its own contact point: the fronts cross a step in the
    road one wheelbase before the rears."""
    car = load_vehicle("fsae-ev")
    sc = Scenario(kind="step", amplitude_rad=0.0, onset_s=0.1, speed_mps=15.0, duration_s=1.5,
                  road={"kind": "step", "x_m": 10.0, "before_friction": 1.0, "after_friction": 0.5})
    sol = Simulation(car, "equal-torque", sc).solve()
    t_front = sol.t[np.argmax(sol["road_friction_fl"] < 1.0)]
    t_rear = sol.t[np.argmax(sol["road_friction_rl"] < 1.0)]
    assert t_rear - t_front == pytest.approx(car.wheelbase_m / 15.0, abs=2e-3)


def test_a_road_with_friction_out_of_range_is_refused():
    with pytest.raises(ValueError, match="friction"):
        Scenario(kind="step", amplitude_rad=0.0, road={"kind": "uniform", "friction": 0.0})
    with pytest.raises(ValueError, match="overlap"):
        Scenario(kind="step", amplitude_rad=0.0, road={"kind": "patches", "friction": 1.0, "patches": [
            {"x_min_m": 0, "x_max_m": 10, "y_min_m": -2, "y_max_m": 2, "friction": 0.5},
            {"x_min_m": 5, "x_max_m": 15, "y_min_m": -2, "y_max_m": 2, "friction": 0.4}]})
