"""The path-following driver: it follows what it is given, within its limits, and mirrors."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import Scenario
from evdiff.simulation import Simulation

# a 3.5 m lane change over 30 m, held 30 m, and back
LANE_X = [0.0, 40.0, 70.0, 100.0, 130.0, 200.0]
LANE_Y = [0.0, 0.0, 3.5, 3.5, 0.0, 0.0]


def _run(y, speed=16.7, duration=11.0, x=LANE_X, **settings):
    sc = Scenario(kind="step", amplitude_rad=0.0, onset_s=0.0, speed_mps=speed, duration_s=duration,
                  driver="path-following", driver_settings={"path_x_m": x, "path_y_m": y, **settings})
    return Simulation(load_vehicle("fsae-ev"), "equal-torque", sc).solve()


def test_it_follows_a_lane_change_and_ends_in_the_lane():
    """The car's rear-axle centre (the law's reference point) stays near the path through
    a lane change at 60 km/h and is back on the lane's centre line after it."""
    sol = _run(LANE_Y)
    assert sol.stable
    car = load_vehicle("fsae-ev")
    px = sol["x_m"] - car.chassis.lr_m * np.cos(sol["heading_rad"])
    py = sol["y_m"] - car.chassis.lr_m * np.sin(sol["heading_rad"])
    dev = np.abs(py - np.interp(px, LANE_X, LANE_Y))
    assert dev.max() < 0.25
    assert px[-1] > 175.0 and dev[px > 175.0].max() < 0.05
    assert np.max(py) > 3.3  # it did change lanes


def test_mirrored_path_mirrored_run():
    """A path mirrored about the x axis gives the mirrored steer and lateral position
    (the car and its tyres are left-right symmetric)."""
    a, b = _run(LANE_Y, duration=5.0), _run([-v for v in LANE_Y], duration=5.0)
    assert np.max(np.abs(a["steer_rad"])) > 0.01
    np.testing.assert_allclose(b["steer_rad"], -a["steer_rad"], atol=1e-9)
    np.testing.assert_allclose(b["y_m"], -a["y_m"], atol=1e-8)


def test_the_steering_rate_and_the_steer_stay_within_their_limits():
    """A sharp step in the path asks for more than the limits allow: the steer moves at the
    rate limit at most, and never beyond the steer limit."""
    sol = _run([0.0, 0.0, 4.0, 4.0], x=[0.0, 20.0, 20.5, 200.0], duration=3.0,
               max_steer_rate_radps=0.5, max_steer_rad=0.08, reaction_time_s=0.0)
    d = sol["steer_rad"]
    rate = np.abs(np.diff(d)) / np.diff(sol.t)
    assert rate.max() <= 0.5 * (1 + 1e-9) and rate.max() > 0.45  # the limit was reached
    assert np.abs(d).max() <= 0.08 + 1e-12 and np.abs(d).max() > 0.079


def test_it_converges_onto_an_offset_lane():
    """Started 1 m to the right of a straight lane, the car reaches the lane and stays."""
    sol = _run([1.0, 1.0], x=[0.0, 500.0], duration=6.0)
    assert sol.stable and abs(sol["y_m"][-1] - 1.0) < 0.02


@pytest.mark.parametrize("settings, message", [
    ({"path_x_m": [0.0, 10.0], "path_y_m": [0.0]}, "same number of points"),
    ({"path_x_m": [0.0, 10.0], "path_y_m": [0.0, float("nan")]}, "finite"),
    ({"path_x_m": [0.0, 0.0, 10.0], "path_y_m": [0.0, 0.0, 1.0]}, "coincide"),
    ({"path_x_m": [0.0, 10.0], "path_y_m": [0.0, 0.0], "preview_s": 1.0}, "preview_s"),
    ({"path_x_m": [0.0, 10.0], "path_y_m": [0.0, 0.0], "max_steer_rad": 0.7}, "max_steer_rad"),
])
def test_bad_settings_get_one_clear_error(settings, message):
    with pytest.raises(ValueError, match=message):
        Scenario(kind="step", driver="path-following", driver_settings=settings)


def test_the_open_loop_driver_takes_no_settings():
    with pytest.raises(ValueError, match="takes no driver_settings"):
        Scenario(kind="step", driver_settings={"gain": 1.0})
