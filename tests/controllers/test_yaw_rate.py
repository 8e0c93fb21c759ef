"""The yaw-rate controllers (yaw-rate-pi, yaw-rate-smc; docs/controllers.md section 10) in
closed loop on the shipped cars."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.controllers import make_controller
from evdiff.controllers.yaw_rate import tyre_peak_friction
from evdiff.errors import EvdiffInputError
from evdiff.models.vehicle import G
from evdiff.scenarios import step
from evdiff.simulation import Simulation

BOTH = ("yaw-rate-pi", "yaw-rate-smc")
ONSET_S = 1.0  # the paper's steps come at 1 s (docs/metrics.md section 6.1)


def _tracking_error(sol, t_from):
    """Largest abs(r - r*) / abs(r*) from ``t_from`` to the end of the run (the metric window's end)."""
    w = sol.t >= t_from
    return float(np.max(np.abs(sol["yaw_rate_radps"][w] - sol["yaw_rate_target_radps"][w])
                        / np.abs(sol["yaw_rate_target_radps"][w])))


def _reversals_per_s(sol, t_from):
    """Sign changes per second of the increments of the commanded dT = T_R - T_L from ``t_from``:
    a chattering command reverses every sample or two (hundreds per second at 1 kHz)."""
    w = sol.t >= t_from
    inc = np.diff(sol["torque_rr_Nm"][w] - sol["torque_rl_Nm"][w])
    inc = inc[np.abs(inc) > 1e-6]  # rounding-level increments are no command change
    return np.count_nonzero(np.diff(np.sign(inc)) != 0) / (sol.t[w][-1] - sol.t[w][0])


def test_pi_with_the_neutral_target_holds_r_within_5_percent_of_r_star(run):
    """The issue's claim: with K_t = 0 the reference is the paper's r* = vx delta / l, and in
    the 0.1 rad step r stays within 5 % of it from 1 s after the onset to the end of the metric
    window (onset + 5 s). Equal torque, on the same car and window, does not (it understeers),
    so the test measures the controller, not the car."""
    sol = run("yaw-rate-pi", "step-0.1")
    assert sol.stable and sol.t[-1] == pytest.approx(ONSET_S + 5.0, abs=2e-3)
    assert _tracking_error(sol, ONSET_S + 1.0) < 0.05
    assert _tracking_error(run("equal-torque", "step-0.1"), ONSET_S + 1.0) > 0.05
    # what it costs in side slip, for the record (the final report): finite and small
    assert 0.0 < sol.metrics()["e_beta"] < 0.02


def test_smc_tracks_comparably_and_its_command_does_not_chatter(run):
    """Sliding mode: the same 5 % band in the same window, and a steady torque command (from
    2 s after the onset) that reverses direction at most a few times a second. The same
    count on a near-zero boundary layer (a pure sign switch) finds the chattering the layer
    removes, so the count can fail."""
    sol = run("yaw-rate-smc", "step-0.1")
    assert sol.stable
    assert _tracking_error(sol, ONSET_S + 1.0) < 0.05
    assert _reversals_per_s(sol, ONSET_S + 2.0) < 5.0
    bare = Simulation("fsae-ev", make_controller("yaw-rate-smc", boundary_layer_radps=1e-5), "step-0.1").solve()
    assert _reversals_per_s(bare, ONSET_S + 2.0) > 100.0


@pytest.mark.parametrize("name", BOTH)
def test_a_mirrored_step_gives_the_mirrored_torques(fsae, name):
    """Mirror symmetry of a symmetric car: steering -0.1 rad instead of +0.1 swaps the left
    and right torques (to rounding) and negates the yaw rate."""
    left = Simulation(fsae, name, step(0.1, duration_s=2.5)).solve()
    right = Simulation(fsae, name, step(-0.1, duration_s=2.5)).solve()
    assert left.stable and right.stable
    np.testing.assert_allclose(right["torque_rl_Nm"], left["torque_rr_Nm"], atol=1e-6)
    np.testing.assert_allclose(right["torque_rr_Nm"], left["torque_rl_Nm"], atol=1e-6)
    np.testing.assert_allclose(right["yaw_rate_radps"], -left["yaw_rate_radps"], atol=1e-9)
    assert np.max(np.abs(left["torque_rr_Nm"] - left["torque_rl_Nm"])) > 50.0  # it did vector


@pytest.mark.parametrize("name", BOTH)
def test_the_axle_motor_car_is_refused_with_the_reason(name):
    """fsae-ev-lsd has one motor and a differential: no torque difference to command."""
    with pytest.raises(EvdiffInputError, match=f"{name} makes a yaw moment.*fsae-ev-lsd.*equal-torque"):
        Simulation("fsae-ev-lsd", name, "step-0.1")


@pytest.mark.parametrize("name", BOTH)
def test_four_motors_run_the_step_stable_with_the_slip_limiter(name):
    """fsae-ev-awd in step-0.1: stable through the whole window, r within 5 % of r* from 1 s
    after the onset. The neutral-steer target asks ~1.5 g, which leaves the inner front wheel
    (70 % front roll stiffness) nearly unloaded: without the slip limiter it locks under its
    share of the braking (or flares under the base torque when the front makes no yaw
    moment); docs/controllers.md section 10 says so."""
    sol = Simulation("fsae-ev-awd", make_controller(name, **{"slip_limit.enabled": True}), "step-0.1").solve()
    assert sol.stable and sol.metrics()["window_complete"]
    assert _tracking_error(sol, ONSET_S + 1.0) < 0.05


def test_the_grip_bound_caps_the_reference(fsae):
    """abs(r_ref) <= mu g / vx: with mu = 1 (below what r* of the 0.1 rad step needs, 1.48)
    the car settles at the bound, not at r*; the default mu is the tyre's peak lateral
    friction, which leaves r* unbounded in the paper's tests."""
    mu = 1.0
    sol = Simulation(fsae, make_controller("yaw-rate-pi", friction_coefficient=mu), step(0.1, duration_s=3.5)).solve()
    tail = sol.t >= 3.0
    bound = mu * G / sol["vx_mps"][tail]
    assert sol.stable
    np.testing.assert_allclose(sol["yaw_rate_radps"][tail], bound, rtol=0.02)
    assert np.all(sol["yaw_rate_target_radps"][tail] > 1.3 * bound)
    s = make_controller("yaw-rate-pi").settings(fsae)
    assert s["yaw_reference.friction_coefficient"] == pytest.approx(tyre_peak_friction(fsae))
    assert s["yaw_reference.friction_coefficient"] * G / 15.0 > 1.05 * 15.0 * 0.1 / fsae.wheelbase_m


@pytest.mark.parametrize("name, setting, message", [
    ("yaw-rate-pi", "kp", r"yaw_rate_pi\.kp.*greater than or equal to 0"),
    ("yaw-rate-pi", "ki_per_s", r"yaw_rate_pi\.ki_per_s.*greater than or equal to 0"),
    ("yaw-rate-smc", "switching_gain_Nm", r"yaw_rate_smc\.switching_gain_Nm.*greater than 0"),
    ("yaw-rate-smc", "boundary_layer_radps", r"yaw_rate_smc\.boundary_layer_radps.*greater than 0"),
    ("yaw-rate-pi", "friction_coefficient", r"yaw_reference\.friction_coefficient.*greater than 0"),
    ("yaw-rate-smc", "friction_coefficient", r"yaw_reference\.friction_coefficient.*greater than 0"),
    ("yaw-rate-pi", "understeer_gradient_rad_per_mps2", r"understeer_gradient_rad_per_mps2.*greater than or equal"),
])
@pytest.mark.parametrize("value", [-1.0, 0.0])
def test_a_bad_setting_gives_one_error_naming_it_and_its_bound(fsae, name, setting, message, value):
    """A negative gain, mu <= 0, a zero boundary layer: refused before anything runs, with the
    setting's name and bound (0 is allowed for the PI gains and K_t, so only -1 is bad there)."""
    if value == 0.0 and "or equal" in message:
        make_controller(name, **{setting: value}).settings(fsae)  # 0 is allowed
        return
    with pytest.raises(ValueError, match=message):
        make_controller(name, **{setting: value}).settings(fsae)
