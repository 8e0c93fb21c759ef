"""Order targets, graded penalties and ratio (factor) metric targets of evdiff calibrate:
each cost is checked against the metrics of the very runs it was computed from."""

from __future__ import annotations

import pytest

from evdiff.calibration import resolve_calibration
from evdiff.calibration.cost import evaluate, order_cost
from evdiff.calibration.spec import CalibrationSpecError

# the short equal-torque open-loop step the suite already compiles, at two amplitudes
SMALL = {"kind": "step", "amplitude_rad": 0.03, "speed_mps": 15.0, "onset_s": 0.5, "duration_s": 2.0}
LARGE = {**SMALL, "amplitude_rad": 0.06}
PARAMS = {"vehicle.tyre.road_friction_scale": 1.0}


def _cal(order, graded=True, metrics=None):
    return resolve_calibration({
        "vehicle": "fsae-ev", "parameters": {"vehicle.tyre.road_friction_scale": [0.5, 1.0]},
        "targets": [{"name": "small", "run": {"controller": "equal-torque", "scenario": SMALL},
                     "metrics": metrics or {"stable": True}},
                    {"name": "large", "run": {"controller": "equal-torque", "scenario": LARGE},
                     "metrics": {"stable": True}}],
        "orders": [{"metric": "e_beta", "targets": order}],
        "optimizer": {"penalty": 100.0, "graded": graded}})


def _run(cal):
    return evaluate([t.payload() for t in cal.targets], PARAMS, 100.0, cal.orders, cal.graded)


def test_an_order_costs_only_when_the_runs_break_it():
    """A larger steer gives a larger side slip: the order small < large holds and costs
    nothing; the reverse pays the penalty times 1 + g, g from the two runs' own e_beta."""
    right, wrong = _run(_cal(["small", "large"])), _run(_cal(["large", "small"]))
    b_small, b_large = (right["targets"][i]["metrics"]["e_beta"] for i in (0, 1))
    assert 0 < b_small < b_large
    assert right["cost"] == 0.0 and right["order_costs"] == [0.0]
    g = (b_large - b_small) / (b_large + b_small)
    assert wrong["order_costs"][0] == pytest.approx(100.0 * (1.0 + g), rel=1e-9)
    flat = _run(_cal(["large", "small"], graded=False))
    assert flat["order_costs"] == [100.0]


def test_order_ratio_and_missing_values():
    """'Several times' is a ratio order: 1 < 1.5 holds as an order but not with ratio 2;
    a run without the number (None) pays the most a graded violation can."""
    assert order_cost([1.0, 1.5], 1.0, 10.0, True) == 0.0
    assert order_cost([1.0, 1.5], 2.0, 10.0, True) == pytest.approx(10.0 * (1 + 0.5 / 3.5))
    assert order_cost([1.0, None], 1.0, 10.0, True) == 20.0


def test_graded_stability_penalty_grows_with_the_margin():
    """A stable run asked to lose stability pays penalty (1 + g), g = 1 - peak |beta| over
    the side-slip limit (0.35 rad), read from the run itself."""
    cal = _cal(["small", "large"], metrics={"stable": False})
    res = _run(cal)
    part = res["targets"][0]
    assert part["stable"] and part["violations"] == 1
    from evdiff.parameters.vehicle import load_vehicle
    from evdiff.scenarios.scenario import scenario_from_dict
    from evdiff.simulation.simulation import Simulation

    sol = Simulation(load_vehicle("fsae-ev"), "equal-torque", scenario_from_dict(SMALL, origin="test")).solve()
    g = 1.0 - max(abs(sol["side_slip_rad"])) / 0.35
    assert 0 < g < 1
    assert res["target_costs"][0] == pytest.approx(100.0 * (1 + g), rel=1e-9)


def test_a_factor_target_is_fitted_by_its_ratio():
    """{value, factor}: a metric at half the value costs exactly 1 (ln 0.5 / ln 2 = -1)."""
    base = _run(_cal(["small", "large"]))
    e = base["targets"][0]["metrics"]["e_beta"]
    res = _run(_cal(["small", "large"], metrics={"e_beta": {"value": 2 * e, "factor": 2.0}}))
    assert res["targets"][0]["residuals"][0] == pytest.approx(-1.0, rel=1e-6)
    assert res["cost"] == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("order, metrics, needle", [
    (["small", "nobody"], None, "no target named 'nobody'"),
    (["small", "small"], None, "appears twice"),
    (["small", "large"], {"e_beta": {"value": 0.01, "tolerance": 0.1, "factor": 2}}, "either a tolerance or a factor"),
    (["small", "large"], {"e_beta": {"value": -0.01, "factor": 2}}, "must be > 0"),
])
def test_bad_order_or_factor_is_one_clear_error(order, metrics, needle):
    """A wrong order or factor target is refused before any run, naming the field."""
    with pytest.raises(CalibrationSpecError, match=needle):
        _cal(order, metrics=metrics)
