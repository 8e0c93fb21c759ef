"""ISO 3888-1 / -2: the course from the width, the footprint-cone test, the runs with the
path-following driver, the highest passing speed, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evdiff.errors import ManeuverError
from evdiff.maneuvers import run_maneuver
from evdiff.maneuvers.iso3888 import (cones, cones_hit, centre_line, double_lane_change_lanes,
                                      obstacle_avoidance_lanes)


def test_double_lane_change_lanes_follow_the_width():
    """ISO 3888-1: the lane widths are 1.1 w + 0.25, 1.2 w + 0.25, 1.3 w + 0.25; the
    sections span 0-15, 45-70, 95-110, 110-125 m; section 3's right line is the offset left
    of section 1's, and the exit's right line is aligned with the entry's."""
    w = 1.4
    s1, s3, s5, s6 = double_lane_change_lanes(w)
    assert [(a.x0_m, a.x1_m) for a in (s1, s3, s5, s6)] == [(0, 15), (45, 70), (95, 110), (110, 125)]
    assert s1.width_m == pytest.approx(1.1 * w + 0.25) and s1.centre_m == pytest.approx(0.0)
    assert s3.width_m == pytest.approx(1.2 * w + 0.25)
    assert s5.width_m == pytest.approx(1.3 * w + 0.25) and s6.width_m == pytest.approx(1.3 * w + 0.25)
    assert s3.y_right_m - s1.y_right_m == pytest.approx(3.5)
    assert s5.y_right_m == pytest.approx(s1.y_right_m)
    # the other reading: the offset from section 1's centre line
    c3 = double_lane_change_lanes(w, offset_reference="centre-line")[1]
    assert c3.y_right_m == pytest.approx(3.5)


def test_obstacle_avoidance_lanes_follow_the_width():
    """ISO 3888-2: sections 12, 13.5, 11, 12.5, 12 m (61 m); widths 1.1 w + 0.25, w + 1 and
    at the exit 1.3 w + 0.25 but at least 3 m; section 3's right line 1 m left of section
    1's left line; the exit's right line aligned with the entry's."""
    s1, s3, s5 = obstacle_avoidance_lanes(1.4)
    assert (s1.x0_m, s1.x1_m, s3.x0_m, s3.x1_m, s5.x0_m, s5.x1_m) == (0, 12, 25.5, 36.5, 49, 61)
    assert s1.width_m == pytest.approx(1.79) and s3.width_m == pytest.approx(2.4)
    assert s5.width_m == pytest.approx(3.0)  # 1.3 * 1.4 + 0.25 = 2.07 < 3 m
    assert s3.y_right_m - s1.y_left_m == pytest.approx(1.0)
    assert s5.y_right_m == pytest.approx(s1.y_right_m)
    wide = obstacle_avoidance_lanes(2.5)[2]
    assert wide.width_m == pytest.approx(1.3 * 2.5 + 0.25)  # above the 3 m floor
    assert obstacle_avoidance_lanes(1.4, exit_lane_width_m=2.07)[2].width_m == pytest.approx(2.07)


def test_cones_on_the_lines_and_the_path_through_the_centres():
    """Cones sit on both boundary lines at most the spacing apart, the shared cone of
    sections 5 and 6 counted once; the path is on each lane's centre inside it and changes
    smoothly (no jump) through the transitions."""
    lanes = double_lane_change_lanes(1.4)
    c = cones(lanes, 2.0)
    # 15 m -> 8 intervals (9 cones) per line; 25 m -> 13 intervals; 5+6 as one 30 m line of 8+8
    assert len(c) == 2 * 9 + 2 * 14 + 2 * 17
    for lane in lanes:
        on = (c[:, 0] >= lane.x0_m) & (c[:, 0] <= lane.x1_m)
        assert set(np.round(c[on, 1], 9)) <= {round(lane.y_right_m, 9), round(lane.y_left_m, 9)}
    x = np.arange(-5.0, 130.0, 0.01)
    y = centre_line(lanes, x)
    for lane in lanes:
        inside = (x >= lane.x0_m) & (x <= lane.x1_m)
        np.testing.assert_allclose(y[inside], lane.centre_m)
    # a cosine blend's steepest slope is pi |dy| / (2 L) over a transition L long
    steepest = max(math.pi * abs(b.centre_m - a.centre_m) / (2 * (b.x0_m - a.x1_m))
                   for a, b in zip(lanes[:-1], lanes[1:]) if b.x0_m > a.x1_m)
    slope = np.abs(np.diff(y)) / 0.01
    assert slope.max() <= steepest * (1 + 1e-6) and slope.max() > 0.99 * steepest


def test_a_footprint_over_a_cone_hits_it_and_one_clear_of_it_does_not():
    """The hit test on synthetic footprints: a 2.65 x 1.4 m car centred over a cone hits it
    (1); moved 0.8 m sideways (beyond its half width) it is clear (0); rotated by 90 deg the
    same offset is within its half length, so it hits again; two footprints over two cones
    count each cone once."""
    cone = np.array([[10.0, 0.0]])
    assert cones_hit([10.0], [0.0], [0.0], 2.65, 1.4, cone).sum() == 1
    assert cones_hit([10.0], [0.8], [0.0], 2.65, 1.4, cone).sum() == 0
    assert cones_hit([10.0], [0.8], [math.pi / 2], 2.65, 1.4, cone).sum() == 1
    two = np.array([[10.0, 0.0], [20.0, 0.0]])
    assert cones_hit([10.0, 10.1, 20.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 2.65, 1.4, two).sum() == 2


@pytest.mark.parametrize("name", ["iso3888-1", "iso3888-2"])
def test_fsae_passes_at_60_kmh_and_the_search_finds_more(name):
    """fsae-ev with equal torque through the course at 60 km/h: the driver stays in the
    lanes (no cone hit, stable, through the course, the path tracked within the lane's
    slack of about half a metre); the highest passing speed lies above 60 km/h and
    below the 35 m/s bound (the car does fail somewhere)."""
    r = run_maneuver(name, "fsae-ev", "equal-torque", speed_mps=16.67, find_max_speed=True,
                     search_min_speed_mps=14.0, search_step_mps=4.0, speed_tolerance_mps=1.0)
    v = r.values
    assert r.passed and v["passed"] and v["stable"] and v["completed"] and v["cone_hits"] == 0
    assert 0.0 < v["max_lateral_deviation_m"] < 0.6
    assert 16.67 < v["max_speed_mps"] < 35.0 and not v["max_speed_at_search_bound"]
    # and 6 m/s above it the car hits cones (the search's bracket is real)
    fast = run_maneuver(name, "fsae-ev", "equal-torque", speed_mps=v["max_speed_mps"] + 6.0)
    assert fast.values["cone_hits"] > 0 and not fast.passed
    fig = r.figure()
    assert fig.axes[0].get_xlabel() == "x (m)" and fig.axes[0].get_ylabel() == "y (m)"


def test_the_throttle_release_slows_the_car_as_a_coast_down():
    """ISO 3888-2 with the throttle released at the entry, modelled as the target speed
    falling at 1 m/s2 from the entry on: the car enters at the entry speed, and at the
    course's exit its speed is the uniform deceleration's sqrt(v^2 - 2 a 61 m) (the speed
    unit follows the ramp within 0.2 m/s)."""
    r = run_maneuver("iso3888-2", "fsae-ev", "equal-torque", coast_decel_mps2=1.0)
    sol, x0 = r.solutions[0], r.options["run_up_m"]
    v_entry, v_exit = np.interp([x0, x0 + 61.0], sol["x_m"], sol["vx_mps"])
    assert v_entry == pytest.approx(16.67, abs=0.05)
    assert v_exit == pytest.approx(math.sqrt(16.67 ** 2 - 2 * 1.0 * 61.0), abs=0.2)
    assert r.passed


@pytest.mark.parametrize("options, message", [
    ({"speed_mps": 0.0}, "speed_mps"),
    ({"speed_mps": 41.0}, "speed_mps"),
    ({"vehicle_width_m": 0.0}, "vehicle_width_m"),
    ({"vehicle_width_m": 3.5}, "vehicle_width_m = 3.5 m is not a plausible car width"),
    ({"vehicle_width_m": 1.0}, "narrower than the car's track"),
    ({"vehicle_length_m": 1.0}, "shorter than the wheelbase"),
    ({"find_max_speed": True, "search_min_speed_mps": 30.0, "search_max_speed_mps": 20.0}, "search_min_speed_mps"),
])
def test_bad_input_gets_one_clear_error(options, message):
    """Each bad value is one ManeuverError naming the option (and its bound)."""
    with pytest.raises(ManeuverError, match=message):
        run_maneuver("iso3888-1", "fsae-ev", "equal-torque", **options)
