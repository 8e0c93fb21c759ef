"""ISO 7401 step and frequency-response manoeuvres: consistency with the linear model,
the metric functions on synthetic responses with known answers, mirror symmetry, and one
clear error per bad option."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from evdiff.errors import ManeuverError
from evdiff.maneuvers import run_maneuver
from evdiff.maneuvers.iso7401 import linear_frequency_response, step_response_metrics
from evdiff.models.linear import LinearModel
from evdiff.parameters.vehicle import load_vehicle

SPEED = 22.22


@functools.lru_cache(maxsize=None)
def _run(name, **options):
    return run_maneuver(name, "fsae-ev", "equal-torque", **options)


@functools.lru_cache(maxsize=None)
def _linear(speed):
    return LinearModel.from_vehicle(load_vehicle("fsae-ev"), speed)


# ------------------------------------------------------------------ metric functions alone
def test_metrics_first_order_known_answers():
    """x = K (1 - exp(-(t - t0)/tau)): the 90 % response time is tau ln 10, there is no
    overshoot (the highest sample is the last, just below K), hence no peak response time,
    and the steady state is K."""
    tau, t0, k = 0.15, 0.5, 3.0
    t = np.arange(0.0, 5.0, 0.001)
    x = np.where(t < t0, 0.0, k * (1.0 - np.exp(-(t - t0) / tau)))
    m = step_response_metrics(t, x, t0, steady_window_s=1.0)
    assert m["steady_state"] == pytest.approx(k, rel=1e-6)
    assert m["response_time_s"] == pytest.approx(tau * math.log(10.0), abs=1e-4)
    assert abs(m["overshoot"]) < 1e-6
    assert m["peak_response_time_s"] is None


def test_metrics_second_order_known_answers_and_mirror():
    """An underdamped second-order step response (zeta 0.4, 1.2 Hz) has overshoot
    exp(-pi zeta / sqrt(1 - zeta^2)) at the peak time pi / omega_d; its 90 % time is the
    root of x = 0.9 found independently by brentq. The mirrored response (-x) gives the
    same metrics: a right turn is measured like a left one."""
    zeta, wn, t0 = 0.4, 2 * np.pi * 1.2, 0.3
    wd = wn * math.sqrt(1 - zeta**2)

    def resp(tau):
        tau = np.maximum(tau, 0.0)
        return 1 - np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau))

    t = np.arange(0.0, 8.0, 0.0005)
    x = 2.0 * np.where(t < t0, 0.0, resp(t - t0))
    t90 = brentq(lambda s: resp(s) - 0.9, 1e-6, math.pi / wd)
    for sign in (1.0, -1.0):
        m = step_response_metrics(t, sign * x, t0, steady_window_s=1.0)
        assert m["steady_state"] == pytest.approx(sign * 2.0, rel=1e-4)
        assert m["overshoot"] == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-3)
        assert m["peak_response_time_s"] == pytest.approx(math.pi / wd, abs=1e-3)
        assert m["response_time_s"] == pytest.approx(t90, abs=1e-4)


# ------------------------------------------------------------------ step against the linear model
def test_step_steady_gain_matches_linear_model_at_low_ay():
    """At 1 m/s^2 the car is nearly linear: the steady yaw-rate gain of the step must agree
    with LinearModel.yaw_rate_per_delta within 3 % (the Magic Formula tyre is slightly
    softer than its slope at zero slip, the load transfer and the roll model differ a
    little from the linearisation; measured about -1 %). The lateral-acceleration gain
    must equal vx times the yaw-rate gain (steady turning, ay = vx r) within 1 %."""
    r = _run("iso7401-step", ay_mps2=1.0, speed_mps=SPEED)
    v = r.values
    assert v["stable"] is True and r.passed is None
    lin = _linear(SPEED).yaw_rate_per_delta
    assert v["yaw_rate"]["steady_gain_per_rad"] == pytest.approx(lin, rel=0.03)
    assert v["lateral_acceleration"]["steady_gain_per_rad"] == pytest.approx(
        SPEED * v["yaw_rate"]["steady_gain_per_rad"], rel=0.01)


def test_step_reaches_reference_ay_and_reports_standard_values():
    """At the standard 4 m/s^2 the linear first guess falls short (the tyre saturates a
    little): the secant correction must bring the nonlinear steady ay within 2 % of 4 m/s^2.
    The steer passes 50 % at the middle of the linear ramp (t0), its 10-90 % rise is
    0.8 ramp_s, and the response times are positive and shorter than the hold."""
    v = _run("iso7401-step").values
    assert v["stable"] is True
    assert v["lateral_acceleration_ss_mps2"] == pytest.approx(4.0, rel=0.02)
    runs = v["lateral_acceleration_runs_mps2"]
    assert runs[-1] == v["lateral_acceleration_ss_mps2"]
    assert abs(runs[-1] - 4.0) <= abs(runs[0] - 4.0)  # the correction did not move away
    assert v["t0_s"] == pytest.approx(0.5 + 0.05, abs=2e-3)
    assert v["steer_rise_10_90_s"] == pytest.approx(0.08, abs=2e-3)
    for key in ("yaw_rate", "lateral_acceleration"):
        assert 0.0 < v[key]["response_time_s"] < 4.0
    # a yaw rate leads the lateral acceleration it produces (ay also needs the side slip to build)
    assert v["yaw_rate"]["response_time_s"] < v["lateral_acceleration"]["response_time_s"]
    assert v["yaw_rate_response_time_s"] == v["yaw_rate"]["response_time_s"]
    ratio = load_vehicle("fsae-ev").steering.ratio
    assert v["steering_wheel_angle_deg"] == pytest.approx(math.degrees(v["steer_rad"]) * ratio)


def test_step_mirror_symmetry():
    """The car is symmetric: a step to the right gives the mirrored steer and the same
    response times, overshoots and gains (gains per rad keep their sign: r/delta > 0)."""
    left = _run("iso7401-step", ay_mps2=1.0).values
    right = _run("iso7401-step", ay_mps2=1.0, direction="right").values
    assert right["steer_rad"] == pytest.approx(-left["steer_rad"], rel=1e-3)
    for key in ("yaw_rate", "lateral_acceleration"):
        assert right[key]["response_time_s"] == pytest.approx(left[key]["response_time_s"], abs=2e-3)
        assert right[key]["steady_gain_per_rad"] == pytest.approx(left[key]["steady_gain_per_rad"], rel=1e-3)


# ------------------------------------------------------------------ frequency response
def test_frequency_response_matches_linear_transfer_function():
    """At 2 m/s^2 the swept-sine FRF must agree with the linear model's transfer function
    (C (sI - A)^-1 B + D, steer input): gain at the low-frequency end (0.1 Hz) within 3 %
    (the same nonlinear-tyre and roll-model differences as the step; measured about -1 %),
    yaw-rate phase lag at 1 Hz within 3 deg, and coherence above 0.99 over 0.1-3 Hz (the
    response is linear and noise-free, so a lower coherence would mean a bad estimate)."""
    v = _run("iso7401-frequency").values
    assert v["stable"] is True
    lm = _linear(SPEED)
    h = linear_frequency_response(lm, [v["frequency_Hz"][0], 1.0])
    assert v["frequency_Hz"][0] == pytest.approx(0.1)
    assert v["steady_gain_per_s"] == pytest.approx(abs(h[0, 1]), rel=0.03)
    assert v["lateral_acceleration_steady_gain_mps2_per_rad"] == pytest.approx(abs(h[0, 3]), rel=0.03)
    assert v["side_slip_gain"][0] == pytest.approx(abs(h[0, 0]), rel=0.05)
    assert v["roll_gain"][0] == pytest.approx(abs(h[0, 2]), rel=0.05)
    assert v["phase_lag_1Hz_deg"] == pytest.approx(-math.degrees(np.angle(h[1, 1])), abs=3.0)
    assert min(v["coherence"]) > 0.99
    assert len(v["frequency_Hz"]) == 40
    assert v["resonance_peak_ratio"] >= 1.0


# ------------------------------------------------------------------ bad options
@pytest.mark.parametrize("name, options, words", [
    ("iso7401-step", {"speed_mps": 0.0}, "speed_mps"),
    ("iso7401-step", {"speed_mps": 60.0}, "speed_mps"),
    ("iso7401-step", {"ay_mps2": 0.0}, "ay_mps2"),
    ("iso7401-step", {"ay_mps2": -2.0}, "ay_mps2"),
    ("iso7401-frequency", {"speed_mps": -5.0}, "speed_mps"),
    ("iso7401-frequency", {"ay_mps2": 0.0}, "ay_mps2"),
    ("iso7401-frequency", {"f_min_Hz": 2.0, "f_max_Hz": 1.0}, "f_min_Hz"),
    ("iso7401-frequency", {"f_min_Hz": 1.0, "f_max_Hz": 1.0}, "f_min_Hz"),
])
def test_bad_options_one_clear_error(name, options, words):
    """Each bad option is one ManeuverError that names the option (before any run)."""
    with pytest.raises(ManeuverError, match=words):
        run_maneuver(name, "fsae-ev", "equal-torque", **options)


@pytest.mark.parametrize("name", ["iso7401-step", "iso7401-frequency"])
def test_ay_beyond_reach_is_refused(name):
    """On a low-grip road (road_friction_scale 0.25) the tyres cannot give 10 m/s^2: the
    manoeuvre refuses ay_mps2 with the friction limit in the message, before any run."""
    car = load_vehicle("fsae-ev").replace(**{"tyre.road_friction_scale": 0.25})
    with pytest.raises(ManeuverError, match=r"ay_mps2 = 10 .*friction limit"):
        run_maneuver(name, car, "equal-torque", ay_mps2=10.0)
