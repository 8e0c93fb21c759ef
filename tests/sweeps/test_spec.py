"""Sweep specs: parameter names checked and completed, runs expanded reproducibly, and
every error naming the file, the field and its line."""

from __future__ import annotations

import pytest

from evdiff.errors import SweepSpecError
from evdiff.sweeps import Sweep, load_spec, resolve_spec


def test_grid_times_controllers_and_stable_ids(tiny_spec):
    spec = tiny_spec(grid={"scenario.amplitude_rad": [0.05, 0.1], "controller.kp": [0.3, 0.5, 0.7]})
    runs = resolve_spec(spec).runs()
    assert len(runs) == 2 * 3 * 2
    assert [r["run_index"] for r in runs] == list(range(12))
    # controller.kp is completed to its section
    assert set(runs[0]["params"]) == {"scenario.amplitude_rad", "controller.side_slip.kp"}
    assert [r["controller"] for r in runs[:2]] == ["equal-torque", "side-slip-pid"]  # controllers fastest
    ids = [r["run_id"] for r in runs]
    assert len(set(ids)) == len(ids)
    assert ids == [r["run_id"] for r in resolve_spec(spec).runs()]  # same spec, same ids


def test_ids_follow_the_inputs(tiny_spec):
    a = resolve_spec(tiny_spec()).runs()
    b = resolve_spec(tiny_spec(fixed={"vehicle.chassis.mass_kg": 300.0})).runs()
    c = resolve_spec(tiny_spec(scenario={**tiny_spec()["scenario"], "duration_s": 2.5})).runs()
    assert not {r["run_id"] for r in a} & {r["run_id"] for r in b}
    assert not {r["run_id"] for r in a} & {r["run_id"] for r in c}
    assert b[0]["params"]["vehicle.chassis.mass_kg"] == 300.0
    # 300 and 300.0 are the same run
    assert [r["run_id"] for r in resolve_spec(tiny_spec(fixed={"vehicle.chassis.mass_kg": 300})).runs()] == \
        [r["run_id"] for r in b]


def test_monte_carlo_reproducible_and_extendable(tiny_spec):
    mc = {"samples": 5, "seed": 3, "parameters": {
        "vehicle.chassis.mass_kg": {"dist": "normal", "mean": 318, "std": 10, "low": 300, "high": 340},
        "vehicle.tyre.road_friction_scale": {"dist": "uniform", "low": 0.5, "high": 1.0},
        "scenario.speed_mps": {"dist": "choice", "values": [10, 15]},
        "controller.side_slip.ki_per_s": {"dist": "loguniform", "low": 1, "high": 10}}}
    runs5 = resolve_spec(tiny_spec(grid={}, monte_carlo=mc)).runs()
    assert len(runs5) == 10
    again = resolve_spec(tiny_spec(grid={}, monte_carlo=mc)).runs()
    assert [r["params"] for r in again] == [r["params"] for r in runs5]
    more = resolve_spec(tiny_spec(grid={}, monte_carlo={**mc, "samples": 8})).runs()
    assert [r["run_id"] for r in more[:10]] == [r["run_id"] for r in runs5]  # earlier samples kept
    other = resolve_spec(tiny_spec(grid={}, monte_carlo={**mc, "seed": 4})).runs()
    assert other[0]["params"] != runs5[0]["params"]
    for r in more:
        p = r["params"]
        assert 300 <= p["vehicle.chassis.mass_kg"] <= 340
        assert 0.5 <= p["vehicle.tyre.road_friction_scale"] <= 1.0
        assert p["scenario.speed_mps"] in (10, 15)
        assert 1 <= p["controller.side_slip.ki_per_s"] <= 10
    assert runs5[0]["params"] == runs5[1]["params"] and runs5[0]["sample"] == runs5[1]["sample"] == 0


def test_grid_and_monte_carlo_cross(tiny_spec):
    mc = {"samples": 3, "seed": 1, "parameters": {"vehicle.chassis.mass_kg": {"dist": "normal", "mean": 318, "std": 5}}}
    sw = Sweep(tiny_spec(monte_carlo=mc))
    assert len(sw.runs) == sw.spec.n_runs == 2 * 3 * 2
    plan = sw.plan()
    assert len(plan) == 12 and {"scenario.amplitude_rad", "vehicle.chassis.mass_kg", "sample"} <= set(plan.columns)
    assert plan.groupby("scenario.amplitude_rad")["vehicle.chassis.mass_kg"].nunique().tolist() == [3, 3]


def _error(write_spec, content) -> str:
    path = write_spec(content)
    with pytest.raises(SweepSpecError) as exc:
        load_spec(path)
    msg = str(exc.value)
    assert str(path) in msg
    return msg


SPEC_HEAD = "vehicle: fsae-ev\ncontrollers: [side-slip-pid]\nscenario: step-0.1\n"


@pytest.mark.parametrize("body, field, line, words", [
    ("grid:\n  vehicle.chassis.mas_kg: [300, 320]\n", "grid.vehicle.chassis.mas_kg", 5, "not a vehicle parameter"),
    ("grid:\n  vehicle.chassis: [1]\n", "grid.vehicle.chassis", 5, "section"),
    ("grid:\n  vehicle.tyre.scaling.LKZ: [1.0]\n", "grid.vehicle.tyre.scaling.LKZ", 5,
     "unknown MF 6.1 scaling factor 'LKZ'"),
    ("fixed:\n  vehicle.tyre.scaling: {LKY: 1.2}\n", "fixed.vehicle.tyre.scaling", 5, "section"),
    ("monte_carlo:\n  samples: 2\n  seed: 1\n  parameters:\n    vehicle.tyre.scaling.lmx: {dist: uniform, low: 0.9, high: 1.1}\n",
     "monte_carlo.parameters.vehicle.tyre.scaling.lmx", 8, "unknown MF 6.1 scaling factor 'lmx'"),
    ("grid:\n  controller.kq: [0.3]\n", "grid.controller.kq", 5, "not a controller setting"),
    ("grid:\n  scenario.amplitude: [0.1]\n", "grid.scenario.amplitude", 5, "not a scenario field"),
    ("grid:\n  mass_kg: [300]\n", "grid.mass_kg", 5, "must start with"),
    ("grid:\n  scenario.amplitude_rad: []\n", "grid", 4, "no values"),
    ("monte_carlo:\n  samples: 3\n  seed: 1\n  parameters:\n    vehicle.chassis.mass_kg: {dist: normal, mean: 318}\n",
     "monte_carlo.parameters.vehicle.chassis.mass_kg", 8, "needs 'std'"),
    ("monte_carlo:\n  samples: 0\n  seed: 1\n  parameters: {vehicle.chassis.mass_kg: {dist: uniform, low: 1, high: 2}}\n",
     "monte_carlo.samples", 5, "greater than 0"),
    ("monte_carlo:\n  samples: 2\n  seed: 1\n  parameters:\n    vehicle.chassis.mass_kg: {dist: uniform, low: 3, high: 2}\n",
     "monte_carlo.parameters.vehicle.chassis.mass_kg", 8, "smaller than high"),
    # a continuous distribution's reach is checked against the field before any run: a uniform's
    # ends, a truncated normal's bounds, an untruncated normal's mean -/+ 6 std (a draw past it
    # would fail its run in the middle of the sweep)
    ("monte_carlo:\n  samples: 2\n  seed: 1\n  parameters:\n    vehicle.chassis.mass_kg: {dist: uniform, low: -5, high: 300}\n",
     "monte_carlo.parameters.vehicle.chassis.mass_kg.low", 8, "greater than 0"),
    ("monte_carlo:\n  samples: 2\n  seed: 1\n  parameters:\n    vehicle.chassis.mass_kg: {dist: normal, mean: 50, std: 10}\n",
     "monte_carlo.parameters.vehicle.chassis.mass_kg.mean", 8, "mean - 6 std"),
    ("monte_carlo:\n  samples: 2\n  seed: 1\n  parameters:\n    scenario.speed_mps: {dist: loguniform, low: 10, high: 1.0e+4}\n",
     "monte_carlo.parameters.scenario.speed_mps.high", 8, "less than or equal"),
    ("chunk_sise: 4\n", "chunk_sise", 4, "unknown key"),
    ("simulation: {method: rk3}\n", "simulation.method", 4, "rk2"),
    # grid values are checked before any run is made: no value twice, one kind per column, finite
    ("grid:\n  scenario.speed_mps: [15.0, 15, 20.0]\n", "grid.scenario.speed_mps.1", 5, "same as index 0"),
    ("grid:\n  scenario.speed_mps: [15.0, fast, 20.0]\n", "grid.scenario.speed_mps.1", 5, "is text ('fast')"),
    ("grid:\n  controller.side_slip.kp: [0.1, .nan]\n", "grid.controller.side_slip.kp.1", 5, "not a finite number"),
    ("fixed:\n  vehicle.chassis.mass_kg: .inf\n", "fixed.vehicle.chassis.mass_kg", 5, "not a finite number"),
    # the runs are counted before any is made, and refused above the limit
    ("grid:\n" + "".join(f"  {k}: [{', '.join(str(0.01 * (i + 1)) for i in range(1000))}]\n" for k in
     ("scenario.amplitude_rad", "scenario.speed_mps", "scenario.onset_s", "vehicle.chassis.mass_kg",
      "controller.side_slip.kp")), "grid", 4, "1e+15 runs"),
    ("monte_carlo:\n  samples: 1.0e+12\n  seed: 1\n  parameters:\n    vehicle.chassis.mass_kg: {dist: uniform, low: 300, high: 320}\n",
     "monte_carlo.samples", 5, "more than the limit of 1000000 runs"),
])
def test_errors_name_file_field_and_line(write_spec, body, field, line, words):
    msg = _error(write_spec, SPEC_HEAD + body)
    assert f"field '{field}'" in msg, msg
    assert f"line {line}" in msg, msg
    assert words in msg, msg


def test_errors_on_controller_vehicle_scenario(write_spec):
    msg = _error(write_spec, "controllers: [side-slip, equal-torque]\n")
    assert "field 'controllers.0'" in msg and "line 1" in msg and "side-slip-pid" in msg
    msg = _error(write_spec, "vehicle: no-such-car\n")
    assert "field 'vehicle'" in msg and "no-such-car" in msg
    msg = _error(write_spec, "scenario: {kind: ramp}\n")
    assert "scenario" in msg and "kind" in msg
    msg = _error(write_spec, "grid:\n  controller.sample_time_s: [0.001]\n")
    assert "vehicle.controllers.sample_time_s" in msg
    msg = _error(write_spec, "grid: {a: [1]\n")
    assert "not valid YAML" in msg and "line" in msg
    msg = _error(write_spec, "- just\n- a list\n")
    assert "mapping" in msg


def test_vehicle_and_scenario_paths_relative_to_the_spec(write_spec, tmp_path):
    from evdiff.parameters.vehicle import PRESET_DIR

    (tmp_path / "car.yaml").write_text((PRESET_DIR / "fsae-ev.yaml").read_text().replace("mass_kg: 318.0", "mass_kg: 300.0"))
    (tmp_path / "steer.yaml").write_text("kind: sine\namplitude_rad: 0.05\nduration_s: 2\n")
    r = load_spec(write_spec("vehicle: car.yaml\nscenario: steer.yaml\n"))
    assert r.vehicle.chassis.mass_kg == 300.0
    assert r.scenario.kind == "sine" and r.scenario.amplitude_rad == 0.05


def test_tyre_scaling_factors_in_fixed_grid_and_monte_carlo(tiny_spec):
    """A factor the vehicle file does not hold yet is a parameter; its column is spelled
    upper case, and each run's vehicle gets it."""
    from evdiff.sweeps.runner import build_simulation

    mc = {"samples": 2, "seed": 5, "parameters": {"vehicle.tyre.scaling.lkx": {"dist": "uniform", "low": 0.8,
                                                                               "high": 1.2}}}
    spec = resolve_spec(tiny_spec(fixed={"vehicle.tyre.scaling.lmuy": 0.9},
                                  grid={"vehicle.tyre.scaling.Lky": [0.8, 1.2]}, monte_carlo=mc))
    cols = ["vehicle.tyre.scaling.LMUY", "vehicle.tyre.scaling.LKY", "vehicle.tyre.scaling.LKX"]
    assert list(spec.columns.values()) == cols
    runs = spec.runs()
    assert len(runs) == 2 * 2 * 2 and all(set(r["params"]) == set(cols) for r in runs)
    for run in runs[:4:3]:
        scaling = build_simulation(spec.context, run).vehicle.tyre.scaling
        assert dict(scaling) == {"LMUY": 0.9, "LKY": run["params"]["vehicle.tyre.scaling.LKY"],
                                 "LKX": run["params"]["vehicle.tyre.scaling.LKX"]}
    assert spec.column_types()["vehicle.tyre.scaling.LKY"] == "float"


def test_one_factor_in_two_spellings_is_refused(tiny_spec):
    with pytest.raises(SweepSpecError, match="names the same parameter"):
        resolve_spec(tiny_spec(fixed={"vehicle.tyre.scaling.lky": 0.9}, grid={"vehicle.tyre.scaling.LKY": [1.2]}))


def test_imported_controllers_need_the_opt_in_and_must_be_controllers(tiny_spec, write_spec):
    """A spec naming module:Class runs that module's code: refused without allow_import,
    and with it the object must still be a controller class (reset and step)."""
    msg = _error(write_spec, "vehicle: fsae-ev\ncontrollers: ['subprocess:getoutput']\n")
    assert "line 2" in msg and "field 'controllers.0'" in msg and "--allow-import" in msg, msg
    spec = tiny_spec(controllers=["sweep_test_controllers:KillsItsWorker"], grid={"controller.kill": [False]})
    with pytest.raises(SweepSpecError, match="allow_import=True"):
        resolve_spec(spec)
    assert resolve_spec(spec, allow_import=True).n_runs == 1
    for name, words in [("sweep_test_controllers:not_a_controller", "is not a controller"),
                        ("subprocess:getoutput", "is not a controller"),
                        ("no_such_module_xyz:Thing", "cannot import")]:
        with pytest.raises(SweepSpecError, match=words) as err:
            resolve_spec(tiny_spec(controllers=[name]), allow_import=True)
        assert "field 'controllers.0'" in str(err.value)


def test_the_run_limit_counts_before_generating_and_can_be_raised(tiny_spec):
    """4 runs pass the default limit, are refused under max_runs=3 (the message gives
    the count and the limit), and the runs come one at a time from iter_runs."""
    spec = tiny_spec()
    with pytest.raises(SweepSpecError, match="makes 4 runs .* limit of 3 runs"):
        resolve_spec(spec, max_runs=3)
    rs = resolve_spec(spec, max_runs=4)
    it = rs.iter_runs()
    assert next(it)["run_index"] == 0 and rs.n_runs == 4 == len(rs.runs())


def test_the_stability_summary_says_none_for_a_stable_run_without_a_metric_window():
    """A stable run whose metric window held no samples has e_beta None (NaN in the table):
    its cell reads 'none' and it is left out of the mean, never formatted as a number."""
    import pandas as pd

    from evdiff.sweeps.stability_map import AMP, SPEED, summary_markdown

    df = pd.DataFrame({"controller": ["equal-torque"] * 2, SPEED: [15.0, 20.0], AMP: [0.1, 0.1],
                       "stable": [True, True], "cause": ["stable", "stable"], "error": [None, None],
                       "e_beta": [0.005, None]})
    md = summary_markdown(df)
    assert "| 0.1 | 5.0 | none |" in md
    assert "mean e_beta on the 1 cells" in md
