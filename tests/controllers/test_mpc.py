"""The linear MPC controller ('mpc'): the paper's goal (beta -> 0) met better than by an
open differential, its constraints, its QP against an independent solve, mirror symmetry
and its refusals. MPC runs step in Python (6000 samples per 6 s run), so the runs are few
and shared through module fixtures."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize
import scipy.signal

from evdiff.controllers import make_controller
from evdiff.errors import EvdiffInputError
from evdiff.models.linear import LinearModel
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import step
from evdiff.simulation import Simulation

TIGHT_NM = 40.0  # a |dT| bound far below what the controller asks in the 0.1 rad step (~270 N m)


@pytest.fixture(scope="module")
def car():
    return load_vehicle("fsae-ev")


@pytest.fixture(scope="module")
def step_run(car):
    sim = Simulation(car, "mpc", "step-0.1")
    return sim, sim.solve()


@pytest.fixture(scope="module")
def tight_run(car):
    sim = Simulation(car, make_controller("mpc", max_torque_difference_Nm=TIGHT_NM), "step-0.1")
    return sim, sim.solve()


def test_mpc_drives_side_slip_below_the_open_differential_and_stays_stable(car, step_run):
    """The issue's claim: in the paper's 0.1 rad step on fsae-ev the MPC's e_beta is smaller
    than equal torque's (the open differential), and the MPC stays stable in the 0.1 rad step
    and the 0.1 rad sine. It runs in the Python path (kernel = None)."""
    sim, sol = step_run
    assert sim.compiled is False and sol.stable, sol.cause
    passive = Simulation(car, "equal-torque", "step-0.1").solve()
    assert sol.metrics()["e_beta"] < passive.metrics()["e_beta"]
    # it does so by a torque difference (left turn: more torque on the right), not by luck
    steady = sol.t >= 4.0
    assert np.mean(sol["torque_cmd_rr_Nm"][steady] - sol["torque_cmd_rl_Nm"][steady]) > 20.0
    sine = Simulation(car, "mpc", "sine-0.1").solve()
    assert sine.stable, sine.cause
    assert np.max(np.abs(sine["side_slip_rad"])) < np.max(np.abs(passive["side_slip_rad"]))


def test_the_torque_difference_never_exceeds_the_bounds(tight_run):
    """The constraints hold: with a tight |dT| bound every MPC command lies within it and
    within the motor headroom it computed, and the motors' actual difference (the split
    clamps only further) never exceeds it. The bound is active, so the test can fail."""
    sim, sol = tight_run
    log = sim.controller.log
    dts = np.array([row["dT_Nm"] for row in log])
    assert np.all(np.abs(dts) <= TIGHT_NM)
    assert all(row["lo_Nm"] <= row["dT_Nm"] <= row["hi_Nm"] for row in log)
    assert np.max(np.abs(dts)) == pytest.approx(TIGHT_NM)  # the bound was active
    achieved = sol["torque_cmd_rr_Nm"] - sol["torque_cmd_rl_Nm"]
    assert np.max(np.abs(achieved)) <= TIGHT_NM + 1e-9
    assert sol.stable


def _independent_plan(car, s, row):
    """The same QP solved without the controller's matrices: the linear model discretised by
    scipy (zero-order hold), the horizon rolled out step by step into the residuals of the
    cost (each linear in the plan), and the bounded least-squares problem solved by BVLS."""
    lin = LinearModel.from_vehicle(car, row["band_mps"])
    a, b, _, _ = lin.state_space()
    bt = np.column_stack([b[:, 0], b[:, 1] / lin.wheel_radius_m])
    ad, bdt, *_ = scipy.signal.cont2discrete((a, bt, np.eye(4), np.zeros((4, 2))), s["mpc.period_s"], "zoh")
    n = s["mpc.horizon_steps"]

    def residuals(plan):
        x, prev, out = row["x0"].copy(), row["dT_prev_Nm"], []
        for u in plan:
            x = ad @ x + bdt[:, 0] * row["delta"] + bdt[:, 1] * u + row["w"]
            out += [x[0] / s["mpc.side_slip_scale_rad"],
                    np.sqrt(s["mpc.yaw_rate_weight"]) * (x[1] - row["r_ref"]) / s["mpc.yaw_rate_scale_radps"],
                    u / s["mpc.torque_difference_scale_Nm"], (u - prev) / s["mpc.torque_rate_scale_Nm"]]
            prev = u
        return np.array(out)

    r0 = residuals(np.zeros(n))
    jac = np.column_stack([residuals(np.eye(n)[j]) - r0 for j in range(n)])
    lo, hi = row["lo_Nm"], row["hi_Nm"]
    return scipy.optimize.lsq_linear(jac, -r0, bounds=(np.full(n, lo), np.full(n, hi)), method="bvls",
                                     tol=1e-12).x


@pytest.mark.parametrize("which", ["unconstrained", "bound active"])
def test_the_qp_solution_matches_an_independent_solve(car, step_run, tight_run, which):
    """OSQP's plan at a sample in the transient equals the independent solve of the same
    problem (to 0.5 N m, OSQP's tolerance of 1e-7 on a ~300 N m plan), once with no bound
    active and once with the tight bound active, where the plan sits on the bound."""
    sim, _ = step_run if which == "unconstrained" else tight_run
    s = sim.controller.settings(car)
    row = next(r for r in sim.controller.log if r["t_s"] >= 1.2)
    plan = _independent_plan(car, s, row)
    np.testing.assert_allclose(row["plan_Nm"], plan, atol=0.5)
    active = np.isclose(np.abs(plan), TIGHT_NM, atol=1e-6)
    assert active.any() == (which == "bound active")


def test_a_left_and_a_right_step_mirror_each_other(car):
    """Mirror symmetry: a right step steer gives the mirror image of the left one: side slip
    and yaw rate change sign, the left and right motor torques swap."""
    left = Simulation(car, "mpc", step(0.1, onset_s=0.2, duration_s=1.2)).solve()
    right = Simulation(car, "mpc", step(-0.1, onset_s=0.2, duration_s=1.2)).solve()
    assert np.max(np.abs(left["side_slip_rad"])) > 5e-3  # there is something to mirror
    np.testing.assert_allclose(right["side_slip_rad"], -left["side_slip_rad"], atol=1e-9)
    np.testing.assert_allclose(right["yaw_rate_radps"], -left["yaw_rate_radps"], atol=1e-8)
    np.testing.assert_allclose(right["torque_cmd_rl_Nm"], left["torque_cmd_rr_Nm"], atol=1e-6)
    np.testing.assert_allclose(right["torque_cmd_rr_Nm"], left["torque_cmd_rl_Nm"], atol=1e-6)


def test_a_car_without_torque_vectoring_is_refused():
    """fsae-ev-lsd has one axle motor through a limited-slip differential: no torque
    difference to optimise, so the MPC refuses it before anything runs, saying why."""
    with pytest.raises(EvdiffInputError, match="motor per wheel.*fsae-ev-lsd.*equal-torque"):
        Simulation("fsae-ev-lsd", "mpc", "step-0.1")


@pytest.mark.parametrize("overrides, names", [
    ({"horizon_steps": 0}, ("mpc.horizon_steps", "greater than or equal to 1")),
    ({"period_s": 0.0025}, ("mpc.period_s", "whole multiple", "0.001")),
    ({"period_s": 0.0}, ("mpc.period_s", "greater than 0")),
])
def test_bad_settings_give_one_clear_error(overrides, names):
    """A horizon below one step, or an MPC period that is not a whole multiple of the
    controller sample time (1 ms here; the MPC holds dT over whole samples), is refused when
    the simulation is set up, by one error naming the setting and the rule."""
    with pytest.raises(ValueError) as err:
        Simulation("fsae-ev", make_controller("mpc", **overrides), "step-0.1")
    for name in names:
        assert name in str(err.value)


def test_mpc_cannot_be_forced_into_the_compiled_loop():
    """It has no compiled kernel: asking for the compiled loop is refused clearly."""
    with pytest.raises(ValueError, match="compiled kernel"):
        Simulation("fsae-ev", "mpc", "step-0.1", compiled=True)
