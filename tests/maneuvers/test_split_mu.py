"""Split-grip manoeuvres (evdiff.maneuvers.split_mu): laws of split-mu braking on every
drive layout, mirror symmetry, the uniform-grip bounds, and the refusal of bad options."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from evdiff.errors import ManeuverError
from evdiff.maneuvers import run_maneuver

PRESETS = ("fsae-ev", "fsae-ev-fwd", "fsae-ev-awd", "fsae-ev-lsd")


@functools.lru_cache(maxsize=None)
def braking(vehicle="fsae-ev", mu_left=1.0, mu_right=0.3):
    return run_maneuver("split-mu-braking", vehicle, "equal-torque", mu_left=mu_left, mu_right=mu_right)


@pytest.mark.parametrize("vehicle", PRESETS)
def test_braking_stops_on_every_layout(vehicle):
    """With the default demand (below the high-grip wheels' locking limit) every drive layout
    comes to rest on 1.0/0.3 split grip without spinning, and the result reports a finite
    stopping distance and finite deviations: the manoeuvre is usable for all presets."""
    res = braking(vehicle)
    v = res.values
    assert v["end_cause"] == "stopped" and v["stable"] is True
    for key in ("stopping_distance_m", "max_yaw_rate_radps", "max_heading_deviation_deg", "max_lateral_deviation_m"):
        assert math.isfinite(v[key]), key
    assert v["stopping_distance_m"] > 0.0
    # a split road does turn the car: a zero deviation would mean the split was not applied
    assert abs(v["max_heading_deviation_deg"]) > 0.1


def test_braking_yaws_towards_high_grip():
    """The high-grip (left) wheels carry more brake force than the low-grip ones, so the
    braking yaw moment turns the car to the high-grip side: positive (left) yaw rate early
    in the stop, before the driver's correction (0.3 s after brake onset)."""
    res = braking()
    sol = res.solutions[0]
    t0 = res.options["brake_onset_s"]
    early = (sol.t > t0) & (sol.t <= t0 + 0.3)
    r = sol["yaw_rate_radps"][early]
    assert r.mean() > 0.0 and r.max() > 0.05
    assert sol["heading_rad"][early][-1] > 0.0
    # the left wheels are on the high grip (the split line is the path, y = 0)
    assert np.all(sol["road_friction_fl"][early] == 1.0) and np.all(sol["road_friction_fr"][early] == 0.3)


def test_stopping_distance_between_uniform_bounds():
    """Split grip stops the car no shorter than uniform high grip and no longer than
    uniform low grip (each side's brake force lies between the two uniform cases)."""
    d_split = braking(mu_left=1.0, mu_right=0.3).values["stopping_distance_m"]
    d_high = braking(mu_left=1.0, mu_right=1.0).values["stopping_distance_m"]
    d_low = braking(mu_left=0.3, mu_right=0.3).values["stopping_distance_m"]
    assert d_high < d_split < d_low
    # uniform grip: a symmetric car on a symmetric road does not turn at all
    assert braking(mu_left=1.0, mu_right=1.0).values["max_yaw_rate_radps"] == pytest.approx(0.0, abs=1e-9)


def test_braking_mirror_symmetry():
    """Swapping the left and right grip mirrors the run: yaw rate, heading and lateral
    offset change sign, the stopping distance stays (the car is left-right symmetric)."""
    a, b = braking(mu_left=1.0, mu_right=0.3), braking(mu_left=0.3, mu_right=1.0)
    for key in ("max_yaw_rate_radps", "max_heading_deviation_deg", "max_lateral_deviation_m"):
        assert b.values[key] == pytest.approx(-a.values[key], rel=1e-6, abs=1e-9), key
    assert b.values["stopping_distance_m"] == pytest.approx(a.values["stopping_distance_m"], rel=1e-6)
    sa, sb = a.solutions[0], b.solutions[0]
    n = min(sa.t.size, sb.t.size)
    np.testing.assert_allclose(sb["yaw_rate_radps"][:n], -sa["yaw_rate_radps"][:n], atol=1e-6)


@pytest.mark.parametrize("name, option, value", [
    ("split-mu-braking", "mu_left", 0.0),
    ("split-mu-braking", "mu_right", -0.3),
    ("split-mu-braking", "mu_left", 5.0),
    ("split-mu-braking", "speed_mps", 0.0),
    ("split-mu-braking", "speed_mps", -5.0),
    ("split-mu-acceleration", "mu_right", 0.0),
    ("mu-step-turn", "mu_low", 4.0),
])
def test_bad_options_are_one_clear_error(name, option, value):
    """A friction factor <= 0 or beyond the road bound (3), or a speed <= 0, is refused
    before anything runs, with one ManeuverError naming the option."""
    with pytest.raises(ManeuverError, match=option):
        run_maneuver(name, "fsae-ev", "equal-torque", **{option: value})


def test_acceleration_between_uniform_bounds():
    """Full drive on split grip covers no more distance than on uniform high grip and no
    less than on uniform low grip in the same time, and the split turns the car (the
    high-grip side pushes harder: it yaws towards the low-grip side at first)."""
    d = {}
    for ml, mr in ((1.0, 1.0), (1.0, 0.3), (0.3, 0.3)):
        res = run_maneuver("split-mu-acceleration", "fsae-ev", "equal-torque", mu_left=ml, mu_right=mr)
        assert res.values["stable"], res.values
        d[ml, mr] = res.values["distance_m"]
        if ml != mr:
            sol = res.solutions[0]
            early = (sol.t > 0.5) & (sol.t <= 0.8)
            assert sol["yaw_rate_radps"][early].mean() < 0.0
    assert d[1.0, 1.0] > d[1.0, 0.3] > d[0.3, 0.3]


def test_mu_step_turn_patch_raises_side_slip():
    """A patch of the same grip as the road is no patch: the side slip on it equals the
    pre-patch value and recovery takes no time. A low-grip patch makes the rear slide
    more: the peak side slip exceeds the pre-patch value in size."""
    same = run_maneuver("mu-step-turn", "fsae-ev", "equal-torque", speed_mps=20.0, mu_low=1.0).values
    low = run_maneuver("mu-step-turn", "fsae-ev", "equal-torque", speed_mps=20.0, mu_low=0.5).values
    assert same["stable"] and low["stable"]
    assert same["entry_time_s"] < same["exit_time_s"]
    assert same["peak_side_slip_rad"] == pytest.approx(same["pre_patch_side_slip_rad"], abs=2e-4)
    assert same["time_to_recover_s"] == 0.0
    assert abs(low["peak_side_slip_rad"]) > abs(low["pre_patch_side_slip_rad"]) + 2e-3
