"""Sine with dwell: the evaluation on synthetic signals with known answers, the steering
profile's shape, the amplitude series, a few short real runs (stable car, mirror symmetry,
A against the linear model, coasting from the steer start) and the refusals."""

import math

import numpy as np
import pytest

from evdiff.errors import ManeuverError
from evdiff.maneuvers import run_maneuver
from evdiff.maneuvers import sine_with_dwell as swd
from evdiff.models.linear import LinearModel
from evdiff.parameters.vehicle import load_vehicle
from evdiff.simulation import Simulation

DT = 0.001


def _synthetic_yaw(direction, peak, t_peak, cos, tau):
    """A made-up yaw-rate trace: a first lobe in the first steer's direction (larger than
    the peak, so taking it would be wrong), then in the reversal's direction a half-sine
    rise to ``peak`` at ``t_peak`` and an exponential decay with ``tau``."""
    t = np.arange(0.0, cos + 3.0, DT)
    r_s = np.zeros_like(t)                        # positive = the reversal's direction
    lobe = (t >= 0.2) & (t < 0.9)
    r_s[lobe] = -1.5 * peak * np.sin(math.pi * (t[lobe] - 0.2) / 0.7)
    rise = (t >= 0.9) & (t < t_peak)
    r_s[rise] = peak * np.sin(0.5 * math.pi * (t[rise] - 0.9) / (t_peak - 0.9))
    decay = t >= t_peak
    r_s[decay] = peak * np.exp(-(t[decay] - t_peak) / tau)
    return t, -direction * r_s


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_yaw_ratios_on_a_synthetic_trace(direction):
    """The ratios are the trace at COS+1.00 s and COS+1.75 s over its first peak after the
    reversal, whatever the first direction: a wrong peak (the first lobe), a wrong sign or
    a wrong instant gives other numbers than the exponential's."""
    peak, t_peak, cos, tau = 0.8, 1.6, 2.0, 0.9
    t, r = _synthetic_yaw(direction, peak, t_peak, cos, tau)
    out = swd.yaw_ratios(t, r, reversal_s=0.9, cos_s=cos, direction=direction)
    assert out["peak_yaw_rate_radps"] == pytest.approx(-direction * peak, rel=1e-6)
    assert out["peak_time_s"] == pytest.approx(t_peak, abs=DT)
    assert out["yaw_ratio_1s"] == pytest.approx(math.exp(-(cos + 1.0 - t_peak) / tau), rel=1e-4)
    assert out["yaw_ratio_1_75s"] == pytest.approx(math.exp(-(cos + 1.75 - t_peak) / tau), rel=1e-4)


def test_yaw_ratio_is_negative_when_the_yaw_rate_has_reversed_again():
    """A yaw rate that swings back past zero (to the first steer's side) gives a negative
    ratio, which passes: the limits bound the rate still turning the car the reversal's way."""
    t, r = _synthetic_yaw(1.0, 0.8, 1.6, 2.0, 0.3)
    r = r + np.where(t > 2.5, 0.2, 0.0)           # the car yaws back to the left
    out = swd.yaw_ratios(t, r, reversal_s=0.9, cos_s=2.0, direction=1.0)
    assert out["yaw_ratio_1s"] < 0 and out["yaw_ratio_1_75s"] < 0


def test_displacement_of_a_constant_acceleration_is_a_t_squared_over_2():
    """Constant a_y with velocity and displacement zeroed at BOS (an instant between
    samples): a (1.07 s)^2 / 2 at BOS + 1.07 s, whatever the signal before BOS."""
    t = np.arange(0.0, 3.0, DT)
    ay = np.full_like(t, 3.0)
    ay[t < 0.2] = -5.0                             # before BOS: must not count
    bos = 0.33371
    d = swd.displacement_by_integration(t, ay, bos, bos + 1.07)
    assert d == pytest.approx(3.0 * 1.07 ** 2 / 2, rel=1e-9)


def test_zero_phase_filter_keeps_the_timing():
    """The phaseless Butterworth (forward and backward) leaves a slow sine's zero crossing
    where it is (a causal 6 Hz 6-pole filter would delay a 0.7 Hz sine by ~0.1 s)."""
    t = np.arange(0.0, 6.0, DT)
    x = np.sin(2 * math.pi * 0.7 * t)
    y = swd.zero_phase_lowpass(x, DT, 6.0, 6)
    tc = swd.crossing_time(t, y, 0.0, 2.0, rising=False)
    assert tc == pytest.approx(1.5 / 0.7, abs=1e-3)


def test_steering_profile_has_the_standard_shape():
    """0.7 Hz: peak A at T/4, zero at T/2; the second peak -A held from 3T/4 for 0.5 s;
    back to zero (COS) at T + 0.5 s = 1.9286 s and zero afterwards; the clockwise run is the
    mirror image. The table scenario reproduces it at the road wheels (angle / ratio)."""
    a, period = 20.0, 1.0 / 0.7
    t = np.arange(0.0, 3.0, DT)
    sw = swd.steering_wheel_profile_deg(t, a, 1.0)
    assert sw.max() == pytest.approx(a, rel=1e-5)
    assert t[np.argmax(sw)] == pytest.approx(period / 4, abs=DT)
    assert swd.crossing_time(t, sw, 0.0, 0.1, rising=False) == pytest.approx(period / 2, abs=1e-6)
    held = t[np.isclose(sw, -a, rtol=0, atol=1e-9)]
    assert held.min() == pytest.approx(0.75 * period, abs=DT)
    assert held.max() - held.min() == pytest.approx(0.5, abs=2 * DT)
    cos = swd.crossing_time(t, -sw, 0.0, 1.6, rising=False)
    assert cos == pytest.approx(period + 0.5, abs=DT)
    assert np.all(sw[t > period + 0.5 + DT] == 0.0)
    np.testing.assert_array_equal(swd.steering_wheel_profile_deg(t, a, -1.0), -sw)

    opts = swd.Options()
    sc = swd.swd_scenario(a, 1.0, 5.0, opts)
    tt = np.arange(0.0, 3.0, 0.01)
    expected = np.radians(swd.steering_wheel_profile_deg(tt, a, 1.0)) / 5.0
    np.testing.assert_allclose(sc.steer(opts.onset_s + tt), expected, atol=1e-3 * np.radians(a) / 5.0)
    assert np.all(sc.steer(np.arange(0.0, opts.onset_s, 0.05)) == 0.0)


def test_amplitude_series_follows_the_standard():
    """1.5 A to 6.5 A in steps of 0.5 A (11 runs); the passenger-car rule ends at 270 deg
    when 6.5 A is smaller, and at 300 deg when 6.5 A is larger, never beyond."""
    series = swd.amplitude_series_deg(4.0, swd.Options())
    assert [k for k, _ in series] == pytest.approx([1.5 + 0.5 * i for i in range(11)])
    std = swd.amplitude_series_deg(30.0, swd.Options(final_amplitude_rule="standard"))
    amps = [a for _, a in std]
    assert amps[0] == 45.0 and amps[-1] == 270.0 and np.all(np.diff(amps) > 0)
    assert np.allclose(np.diff(amps)[:-1], 15.0)
    big = swd.amplitude_series_deg(50.0, swd.Options(final_amplitude_rule="standard"))
    assert big[-1][1] == 300.0 and max(a for _, a in big) == 300.0


def test_small_amplitude_run_is_stable_with_finite_ratios():
    """1.5 A to the left with equal torque: the car stays stable, both ratios are finite
    and within the limits, COS and BOS fall where the profile puts them, and the run passes
    (the displacement limit does not apply below 5 A). A from the slowly increasing steer
    lies between the linear model's steady-state value and that plus the lag the 13.5 deg/s
    ramp adds (rate x a yaw time constant, under 0.2 s)."""
    car = load_vehicle("fsae-ev")
    res = run_maneuver("sine-with-dwell", car, "equal-torque", amplitudes=[1.5], directions="left")
    a = res.values["A_deg"]
    (r,) = res.values["runs"]
    assert r["stable"] and r["passed"] and res.passed
    assert math.isfinite(r["yaw_ratio_1s"]) and math.isfinite(r["yaw_ratio_1_75s"])
    assert r["yaw_ratio_1s"] <= 0.35 and r["yaw_ratio_1_75s"] <= 0.20
    assert r["peak_yaw_rate_radps"] < 0                 # the reversal yaws the car right
    assert r["lateral_displacement_m"] > 0              # to the left, the first steer's side
    assert not r["displacement_required"]
    onset = res.options["onset_s"]
    # COS from the 10 Hz-filtered angle: the smoothed corner at the end of the profile
    # crosses zero a little after the command does (~14 ms), never before
    assert 0.0 <= r["t_cos_s"] - (onset + 1 / 0.7 + 0.5) <= 0.02
    assert r["t_bos_s"] == pytest.approx(onset + math.asin(5.0 / (1.5 * a)) / (2 * math.pi * 0.7), abs=0.005)
    lm = LinearModel.from_vehicle(car, 80 / 3.6)
    a_lin = math.degrees(0.3 * 9.80665 / (80 / 3.6 * lm.yaw_rate_per_delta)) * 5.0
    assert a_lin < a < a_lin + 13.5 * 0.2
    assert res.values["max_yaw_ratio_1s"] == r["yaw_ratio_1s"]
    fig = res.figure()
    assert len(fig.axes) == 2


def test_slow_sis_gives_the_linear_model_A():
    """With a slow steering ramp (1 deg/s) the SIS is quasi-steady, so A approaches the
    linear model's steady-state steer at 0.3 g (within 10 %: the tyres are only mildly
    nonlinear at 0.3 g). A faster ramp gives a larger A (the response lags the steer)."""
    car = load_vehicle("fsae-ev")
    opts = swd.Options(sis_rate_degps=1.0)
    a_slow, sides, _ = swd._find_A(car, "equal-torque", opts, 5.0)
    lm = LinearModel.from_vehicle(car, opts.speed_mps)
    a_lin = math.degrees(opts.ay_mps2 / (opts.speed_mps * lm.yaw_rate_per_delta)) * 5.0
    assert a_slow == pytest.approx(a_lin, rel=0.10)
    a_fast, _, _ = swd._find_A(car, "equal-torque", swd.Options(), 5.0)
    assert a_fast > a_slow


def test_mirror_symmetry_left_and_right_first():
    """The car and the controller are left/right symmetric: the clockwise-first run is the
    mirror of the counter-clockwise-first one, same ratios and displacement, opposite peak.
    Side-slip PID at 4 A, whose yaw rate swings back after COS (ratios not trivially 0)."""
    res = run_maneuver("sine-with-dwell", "fsae-ev", "side-slip-pid", amplitudes=[4.0], directions="both")
    left, right = res.values["runs"]
    assert (left["direction"], right["direction"]) == ("left", "right")
    assert left["stable"] and right["stable"]
    assert abs(left["yaw_ratio_1s"]) > 1e-3             # something to compare
    for key in ("yaw_ratio_1s", "yaw_ratio_1_75s"):
        assert right[key] == pytest.approx(left[key], abs=1e-4)
    assert right["lateral_displacement_m"] == pytest.approx(left["lateral_displacement_m"], rel=1e-4)
    assert right["peak_yaw_rate_radps"] == pytest.approx(-left["peak_yaw_rate_radps"], rel=1e-4)
    assert [s["A_deg"] for s in res.values["sis"]] == [res.values["A_deg"]] * 2


def test_runs_coast_from_the_steer_start_unless_told_not_to():
    """The standard's sine with dwell coasts: from the steer start (``onset_s``) equal
    torque asks no drive torque and the car loses at least what its rolling resistance
    takes on a straight (a m g / (R (m + sum J / R^2)) = 0.1235 m/s^2; the turn's tyre
    scrub adds to it), while before the steer it held the test speed. ``coast=False``
    holds the speed through the run (the speed unit's drive on, the speed back near 80
    km/h at the end). The SIS is not a sine-with-dwell run and holds its speed."""
    car = load_vehicle("fsae-ev")
    ends = {}
    for coast in (True, False):
        opts = swd.Options(coast=coast)
        sc = swd.swd_scenario(6.0, 1.0, 5.0, opts)
        assert sc.coast_from_s == (opts.onset_s if coast else None)
        sol = Simulation(car, "equal-torque", sc).solve()
        assert sol.stable
        t, on = sol.t, sol.t >= opts.onset_s
        cmd = np.abs(sol["torque_cmd_rr_Nm"]) + np.abs(sol["torque_cmd_rl_Nm"])
        assert np.all(cmd[~on] > 0.0)
        assert np.all(cmd[on] == 0.0) if coast else np.all(cmd[on] > 0.0)
        ends[coast] = (sol["vx_mps"][-1], t[-1] - opts.onset_s)
    (v_coast, coasted_s), (v_held, _) = ends[True], ends[False]
    assert v_coast < opts.speed_mps - 0.1235 * coasted_s
    assert v_held == pytest.approx(opts.speed_mps, abs=0.05)
    assert swd.sis_scenario(1.0, 5.0, swd.Options(), 20.0).coast_from_s is None


def test_road_wheel_bound_is_refused():
    """An amplitude whose road-wheel steer reaches 0.6 rad is one ManeuverError naming
    the run's amplitude and the bound (60 A of ~4 deg at 5:1 is ~0.84 rad); 40 A
    (~0.56 rad) alone would be accepted, so the message names the 60 A run."""
    with pytest.raises(ManeuverError, match=r"60 A.*0\.6 rad"):
        run_maneuver("sine-with-dwell", "fsae-ev", "equal-torque", amplitudes=[40.0, 60.0], directions="left")


def test_speed_must_be_positive():
    """speed_mps <= 0: one ManeuverError naming the option."""
    with pytest.raises(ManeuverError, match="speed_mps"):
        run_maneuver("sine-with-dwell", "fsae-ev", "equal-torque", speed_mps=0.0)
