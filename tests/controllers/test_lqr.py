"""The LQR side-slip controller (issue: an LQR designed from the linear model, scheduled
over speed, with integral action on beta) in closed loop on the shipped presets."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.controllers.lqr import LQR, _DESIGN, design
from evdiff.errors import EvdiffInputError
from evdiff.models.linear import LinearModel
from evdiff.scenarios import step
from evdiff.simulation import Simulation


@pytest.mark.parametrize("scenario", ["step-0.1", "sine-0.1"])
def test_lqr_has_less_side_slip_error_than_equal_torque_and_ackermann(run, scenario):
    """The issue's claim: on the paper's car in the paper's 0.1 rad tests the LQR holds the
    side slip closer to zero (the paper's e_beta, E34) than both baselines, and stays stable."""
    lqr = run("lqr", scenario)
    assert lqr.stable, lqr.cause
    e = lqr.metrics()["e_beta"]
    for baseline in ("equal-torque", "ackermann"):
        assert e < run(baseline, scenario).metrics()["e_beta"], baseline


def test_closed_loop_linear_model_is_stable_at_every_scheduled_speed(fsae):
    """The gains the kernel interpolates (the table, not a fresh design) make A - B K of the
    augmented linear model (beta, r, phi, p, integral of beta) stable at every speed of the
    schedule: an LQR is stabilising only if the design went right at each speed."""
    c = LQR()
    table = c.table(fsae)
    settings = c.settings(fsae)
    weights = {k: settings[f"lqr.{k}"] for k in _DESIGN}
    base = LinearModel.from_vehicle(fsae, 15.0)
    assert table.shape[0] > 50
    for row in table:
        _, a, b = design(base.with_speed(row[0]), **weights)
        k = row[1:6]
        eig = np.linalg.eigvals(a - b @ k[None, :])
        assert np.max(eig.real) < 0.0, (row[0], eig)


def test_a_mirrored_step_mirrors_the_torques(fsae):
    """Mirror symmetry of a symmetric car: steering -0.1 rad gives the right wheel the
    torque the left had in the +0.1 rad step, and the side slip changes sign."""
    left = Simulation(fsae, "lqr", step(0.1, duration_s=3.0)).solve()
    right = Simulation(fsae, "lqr", step(-0.1, duration_s=3.0)).solve()
    np.testing.assert_allclose(right["torque_cmd_rr_Nm"], left["torque_cmd_rl_Nm"], atol=1e-6, rtol=1e-6)
    np.testing.assert_allclose(right["torque_cmd_rl_Nm"], left["torque_cmd_rr_Nm"], atol=1e-6, rtol=1e-6)
    np.testing.assert_allclose(right["side_slip_rad"], -left["side_slip_rad"], atol=1e-9)
    assert np.max(np.abs(left["torque_cmd_rr_Nm"] - left["torque_cmd_rl_Nm"])) > 10.0  # it does vector


def test_refuses_a_car_without_a_motor_per_wheel():
    """fsae-ev-lsd has one rear motor through a limited-slip differential: no torque
    difference can be asked, so the LQR refuses it before anything runs, saying why."""
    with pytest.raises(EvdiffInputError, match="lqr makes a yaw moment.*fsae-ev-lsd.*equal-torque"):
        Simulation("fsae-ev-lsd", "lqr", "step-0.1")


def test_runs_stable_on_the_four_motor_car():
    """On fsae-ev-awd split() shares the yaw moment over both axles (front share 0.5); the
    same design runs the 0.1 rad step stable and vectors on both axles."""
    sol = Simulation("fsae-ev-awd", "lqr", "step-0.1").solve()
    assert sol.stable, sol.cause
    for left, right in (("fl", "fr"), ("rl", "rr")):
        assert np.max(np.abs(sol[f"torque_cmd_{right}_Nm"] - sol[f"torque_cmd_{left}_Nm"])) > 10.0


def test_hands_over_to_an_open_differential_below_the_handover_speed(fsae):
    """Below the hand-over speed (5 m/s) the linear model degenerates; the LQR must then
    give no torque difference at all, as an open differential."""
    sol = Simulation(fsae, "lqr", step(0.1, speed_mps=4.0, duration_s=2.0)).solve()
    assert sol.stable, sol.cause
    np.testing.assert_allclose(sol["torque_cmd_rr_Nm"], sol["torque_cmd_rl_Nm"], atol=1e-9)


@pytest.mark.parametrize("setting", ["side_slip_scale_rad", "torque_difference_scale_Nm"])
def test_a_negative_weight_is_one_clear_error(fsae, setting):
    """A Bryson scale (the weights' square root) must be > 0; a negative one is refused
    with one error that names the setting and the bound."""
    with pytest.raises(ValueError, match=rf"lqr\.{setting}.*greater than 0"):
        LQR(**{setting: -0.01}).packed(fsae)

