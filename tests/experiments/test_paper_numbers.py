"""The paper's own numbers (evdiff.experiments.published) and the yaw-moment floor on e_r
(evdiff.experiments.bounds): claims decided on synthetic tables, and the bound checked
against its own derivation and against evdiff's runs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from evdiff.experiments import bounds as B
from evdiff.experiments import published as P
from evdiff.experiments.paper import CONTROLLERS


def _table(e_beta: dict, e_r: dict, scenarios=("step-0.1", "sine-0.1")) -> pd.DataFrame:
    """A synthetic Table 2: e_beta / e_r per controller, the same in every test."""
    return pd.DataFrame([{"scenario": sc, "controller": c, "e_beta": e_beta[c], "e_r": e_r[c]}
                         for sc in scenarios for c in CONTROLLERS])


def test_several_times_decided_on_a_table_at_the_threshold():
    """A baseline/PID ratio of 2.1 counts as several times, 1.9 does not; ranking claims
    follow the smallest number; claims that read steady values or tests the table lacks
    are left undecided (None), not guessed."""
    e_r = {"equal-torque": 0.5, "ackermann": 0.4, "side-slip-pid": 0.1}
    above = P.claims_on_paper(P.paper_records(_table(
        {"equal-torque": 0.021, "ackermann": 0.021, "side-slip-pid": 0.01}, e_r)))
    below = P.claims_on_paper(P.paper_records(_table(
        {"equal-torque": 0.021, "ackermann": 0.019, "side-slip-pid": 0.01}, e_r)))
    assert above["table2-beta"].holds and not below["table2-beta"].holds
    assert above["table2-yaw"].holds and below["table2-yaw"].holds
    worst = P.claims_on_paper(P.paper_records(_table(
        {"equal-torque": 0.02, "ackermann": 0.005, "side-slip-pid": 0.01}, e_r)))
    assert not worst["step0.1-beta"].holds and above["step0.1-beta"].holds
    for cid in ("step0.1-neutral", "step0.1-settle", "step0.12-pid-closest", "sine0.13-ack-diverges"):
        assert above[cid] is None, cid
    # with the other two tests in the table, the ranking in the 0.12 step is decided too;
    # whether Ackermann diverges still is not (it reads peak side slip)
    full = P.claims_on_paper(P.paper_records(_table(
        {"equal-torque": 0.021, "ackermann": 0.021, "side-slip-pid": 0.01}, e_r,
        ("step-0.1", "step-0.12", "sine-0.1", "sine-0.13"))))
    assert full["step0.12-pid-closest"].holds and full["step0.12-ack-diverges"] is None


def test_the_published_table_does_not_support_several_times_in_the_sine():
    """The paper's own sine e_beta ratios (from the shipped file) are below 2, so its table
    does not support 'several times better in e_beta', although it supports the rankings."""
    df = P.paper_table2()
    sine = df[df.scenario == "sine-0.1"].set_index("controller")["e_beta"]
    ratios = sine.drop("side-slip-pid") / sine["side-slip-pid"]
    assert (ratios < 2).all()
    verdicts = P.claims_on_paper()
    assert verdicts["table2-beta"].holds is False
    assert verdicts["step0.1-beta"].holds and verdicts["sine0.1-beta"].holds


def test_with_paper_ratio_and_missing_rows():
    """The ratio is evdiff / paper; a test the paper does not list gets no paper value."""
    paper = _table({c: 0.01 for c in CONTROLLERS}, {c: 0.1 for c in CONTROLLERS}, ("step-0.1",))
    ours = _table({c: 0.02 for c in CONTROLLERS}, {c: 0.05 for c in CONTROLLERS}, ("step-0.1", "step-0.12"))
    out = P.with_paper(ours, paper).set_index(["scenario", "controller"])
    assert out.loc[("step-0.1", "ackermann"), "e_beta_ratio"] == pytest.approx(2.0)
    assert out.loc[("step-0.1", "ackermann"), "e_r_ratio"] == pytest.approx(0.5)
    assert out.loc[("step-0.12", "ackermann"), ["e_beta_paper", "e_r_ratio"]].isna().all()


def test_step_bound_is_the_integral_of_the_fastest_rise():
    """The closed form is the integral of abs(r* - r) for a yaw rate that rises at M_max/Iz
    from r0 and then holds r* (numerically integrated), for a window longer and shorter
    than the rise time; a smaller M_max raises the floor."""
    b = B.StepBound(delta_r_radps=1.0, yaw_inertia_kgm2=250.0, max_yaw_moment_Nm=5000.0, window_s=5.0)
    for w in (5.0, 0.03):
        bw = B.StepBound(1.0, 250.0, 5000.0, w)
        t = np.linspace(0.0, w, 200001)
        err = np.maximum(1.0 - 5000.0 / 250.0 * t, 0.0)
        assert bw.integral_rad == pytest.approx(np.trapezoid(err, t), rel=1e-6)
    assert b.e_r_radps == pytest.approx(b.integral_rad / 5.0)
    assert B.StepBound(1.0, 250.0, 2500.0, 5.0).integral_rad == pytest.approx(2 * b.integral_rad)


def test_max_yaw_moment_at_least_any_load_share(fsae):
    """M_max is the largest moment over the load shares: no share that sums to m g (static,
    all on the front, all on one side) gives more."""
    m_max = B.max_yaw_moment_Nm(fsae)
    rho = B.wheel_lever_arms_m(fsae)
    w = fsae.chassis.mass_kg * 9.80665
    for share in ([0.25] * 4, [0.5, 0.5, 0, 0], [0.5, 0, 0, 0.5], [0.3, 0.2, 0.2, 0.3]):
        fz = np.array(share) * w
        assert float(np.sum(rho * B.peak_tyre_force_N(fsae, fz))) <= m_max * (1 + 1e-9)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_bound_holds_for_evdiffs_runs(fsae, run, controller):
    """A floor evdiff's own runs broke would be wrong: in the 0.1 rad step no method yaws the
    car faster than M_max / Iz, and each run's integral of abs(r* - r) over the window is
    at least the floor from its own r* and yaw rate at the onset."""
    sol = run(controller, "step-0.1")
    m_max = B.max_yaw_moment_Nm(fsae)
    iz = fsae.chassis.yaw_inertia_kgm2
    t, r, r_star = sol.t, sol["yaw_rate_radps"], sol["yaw_rate_target_radps"]
    assert iz * np.max(np.abs(np.gradient(r, t))) <= m_max
    t0, t1 = sol.scenario.window
    sel = (t >= t0) & (t <= t1)
    bound = B.step_bound(fsae, float(np.min(r_star[sel][t[sel] <= t0 + 0.1])), t1 - t0,
                         float(r[sel][0]), m_max)
    assert bound.integral_rad > 0
    assert np.trapezoid(np.abs(r_star[sel] - r[sel]), t[sel]) >= bound.integral_rad
    assert sol.metrics()["e_r"] >= bound.e_r_radps
