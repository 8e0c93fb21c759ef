"""evdiff calibrate on series evdiff made itself: it must find the parameters they were
made with, say which parameter they cannot tell, and resume without simulating again."""

from __future__ import annotations

import json

import pytest

from evdiff.calibration import calibrate, resolve_calibration
from evdiff.calibration.cost import evaluate
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios.scenario import scenario_from_dict
from evdiff.simulation.simulation import Simulation

# a short run the suite already compiles (equal torque, open-loop step), 2 s
SCENARIO = {"kind": "step", "amplitude_rad": 0.05, "speed_mps": 15.0, "onset_s": 0.5, "duration_s": 2.0}
TRUE = {"vehicle.tyre.scaling.LKY": 0.9, "vehicle.suspension.roll_stiffness_front_fraction": 0.75}
BOUNDS = {"vehicle.tyre.scaling.LKY": [0.7, 1.6], "vehicle.suspension.roll_stiffness_front_fraction": [0.4, 0.85],
          # the equal-torque run never reads the side-slip PID's gain: the series cannot tell it
          "controller.side_slip.ki_per_s": [0.2, 5.0]}


def _spec(tmp_path, budget=240):
    veh = load_vehicle("fsae-ev", **{k.removeprefix("vehicle."): v for k, v in TRUE.items()})
    sol = Simulation(veh, "equal-torque", scenario_from_dict(SCENARIO, origin="test")).solve()
    sol.to_pandas()[["time_s", "yaw_rate_radps", "side_slip_rad"]].iloc[::10].to_csv(tmp_path / "m.csv", index=False)
    return resolve_calibration({
        "vehicle": "fsae-ev", "parameters": BOUNDS, "base_dir": str(tmp_path),
        "targets": [{"run": {"controller": "equal-torque", "scenario": SCENARIO}, "series": "m.csv",
                     "weights": {"yaw_rate_radps": 1.0, "side_slip_rad": 10.0}}],
        "optimizer": {"max_evaluations": budget, "seed": 3, "popsize": 8}})


@pytest.fixture(scope="module")
def fit(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("calib")
    cal = _spec(tmp)
    return cal, tmp / "out", calibrate(cal, tmp / "out", executor="serial", progress=False)


def test_recovers_the_parameters_the_series_were_made_with(fit):
    """A fit of the series evdiff simulated with LKY 0.9 and a 0.75 front roll-stiffness
    share lands within 2 % of both, inside a box roughly twice as wide either way."""
    _, _, res = fit
    for name, true in TRUE.items():
        assert res.parameters[name] == pytest.approx(true, rel=0.02), name
    assert res.cost < 1e-4  # the residuals of a near-exact fit, against ~1e-2 at the box's corners


def test_identifiability_names_what_the_series_cannot_tell(fit):
    """The two parameters that shape the step are identified; the side-slip PID's gain,
    which the equal-torque run never reads, has zero curvature and is reported as such
    (in calibration.json and in best.yaml's comment)."""
    _, out, res = fit
    ident = res.identifiability["parameters"]
    assert ident["vehicle.tyre.scaling.LKY"]["identified"]
    assert ident["vehicle.suspension.roll_stiffness_front_fraction"]["identified"]
    assert not ident["controller.side_slip.ki_per_s"]["identified"]
    assert ident["controller.side_slip.ki_per_s"]["profile_curvature"] == 0.0
    saved = json.loads((out / "calibration.json").read_text())
    assert saved["parameters"] == pytest.approx(res.parameters)
    assert saved["evaluations"] == res.evaluations
    best = load_vehicle(out / "best.yaml")
    assert best.tyre.scaling["LKY"] == pytest.approx(res.parameters["vehicle.tyre.scaling.LKY"], rel=1e-5)
    line = next(ln for ln in (out / "best.yaml").read_text().splitlines() if "ki_per_s:" in ln)
    assert "fitted" in line and "NOT identified" in line


def test_a_second_run_replays_every_evaluation(fit):
    """Run again into the same folder, the same seed asks the same points: all of them come
    from the store (none simulated) and the result is the same."""
    cal, out, first = fit
    again = calibrate(cal, out, executor="serial", progress=False)
    assert again.simulated == 0
    assert again.evaluations == first.evaluations
    assert again.parameters == first.parameters


def test_a_stability_target_is_a_penalty(tmp_path):
    """One run, two opposite stability targets: exactly one of them pays the penalty, the
    one that disagrees with the run's own verdict."""
    def cal(stable):
        return resolve_calibration({"vehicle": "fsae-ev", "parameters": {"vehicle.tyre.road_friction_scale": [0.5, 1]},
                                    "targets": [{"run": {"controller": "equal-torque", "scenario": SCENARIO},
                                                 "metrics": {"stable": stable}}],
                                    "optimizer": {"penalty": 500.0}})
    params = {"vehicle.tyre.road_friction_scale": 1.0}
    yes, no = (evaluate([t.payload() for t in cal(s).targets], params, 500.0) for s in (True, False))
    run_stable = yes["targets"][0]["stable"]
    assert no["targets"][0]["stable"] == run_stable
    assert {yes["cost"], no["cost"]} == {0.0, 500.0}
    assert (yes["cost"] == 0.0) == run_stable


def test_the_best_is_the_optimisers_not_a_probes(tmp_path, fit):
    """The identifiability probes sit around the optimum and one can cost less than it (a
    run showed 162.1 on the progress bar for a 163.9 result): the store's best, which the
    bar shows and the result takes, and trace.csv's best_cost skip them."""
    from evdiff.calibration.store import EvaluationStore

    store = EvaluationStore(tmp_path, "spec")
    assert store.best() is None
    store.add([1.0], {"cost": 170.0})
    store.add([1.1], {"cost": 163.9})
    store.add([1.2], {"cost": 162.1, "probe": True})
    assert store.best()["cost"] == 163.9
    assert [r["cost"] for r in store.fit_records()] == [170.0, 163.9]
    store.close()
    assert EvaluationStore(tmp_path, "spec").best()["cost"] == 163.9  # also when replayed from the file
    _, out, res = fit
    import pandas as pd

    trace = pd.read_csv(out / "trace.csv")
    assert trace["best_cost"].iloc[-1] == res.cost
