"""The manoeuvre registry, options, results, the league table and the command line,
checked with a small manoeuvre of the tests' own (a steady step steer)."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
from pydantic import Field

from evdiff.errors import EvdiffInputError, ManeuverError
from evdiff.maneuvers import ManeuverResult, league, registry
from evdiff.maneuvers.base import ManeuverOptions


class _Options(ManeuverOptions):
    speed_mps: float = Field(default=15.0, gt=0.0, le=60.0, description="speed")
    steer_rad: float = Field(default=0.02, gt=0.0, lt=0.6, description="steer")


def _run(vehicle, controller, opts):
    from evdiff.scenarios import step
    from evdiff.simulation import Simulation

    sol = Simulation(vehicle, controller, step(opts.steer_rad, speed_mps=opts.speed_mps, onset_s=0.2,
                                               duration_s=1.5)).solve()
    peak = float(np.max(np.abs(sol["yaw_rate_radps"])))
    return ManeuverResult("test-step", vehicle.name, getattr(controller, "name", str(controller)), sol.stable,
                          {"peak_yaw_rate_radps": peak, "stable": sol.stable}, opts.model_dump(), [sol], ["run"])


def _broken(vehicle, controller, opts):
    raise RuntimeError("this manoeuvre always fails")


def _figure(result):
    from matplotlib.figure import Figure

    return Figure()


TEST_STEP = types.SimpleNamespace(NAME="test-step", DESCRIPTION="a steady step (tests)", KEY="peak_yaw_rate_radps",
                                  Options=_Options, run=_run, figure=_figure)
BROKEN = types.SimpleNamespace(NAME="test-broken", DESCRIPTION="always fails (tests)", KEY="x",
                               Options=_Options, run=_broken, figure=_figure)


@pytest.fixture(autouse=True)
def _registered():
    registry.register(TEST_STEP)
    registry.register(BROKEN)
    yield
    registry._REGISTRY.pop("test-step", None)
    registry._REGISTRY.pop("test-broken", None)


def test_run_maneuver_validates_options_by_name():
    res = registry.run_maneuver("test-step", "fsae-ev", "equal-torque", speed_mps=12.0)
    assert res.passed and res.options["speed_mps"] == 12.0
    # the yaw rate of a steady small-steer turn is near the linear model's (a run, not a stub)
    from evdiff.models.linear import LinearModel
    from evdiff.parameters.vehicle import load_vehicle

    lm = LinearModel.from_vehicle(load_vehicle("fsae-ev"), 12.0)
    assert res.values["peak_yaw_rate_radps"] == pytest.approx(lm.yaw_rate_per_delta * 0.02, rel=0.2)
    with pytest.raises(ManeuverError, match="radius_m: not an option of this manoeuvre"):
        registry.run_maneuver("test-step", radius_m=40.0)
    with pytest.raises(ManeuverError, match="speed_mps: Input should be less than or equal to 60"):
        registry.run_maneuver("test-step", speed_mps=1e6)
    with pytest.raises(ManeuverError, match="unknown manoeuvre 'nope'.*test-step"):
        registry.maneuver("nope")


def test_a_manoeuvre_needs_its_parts():
    with pytest.raises(TypeError, match="needs KEY"):
        registry.register(types.SimpleNamespace(NAME="x", DESCRIPTION="", Options=_Options, run=_run, figure=_figure))


def test_the_league_table_keeps_every_row_and_the_errors(tmp_path):
    """Every manoeuvre x controller is a row; a manoeuvre that raises is a row with its error
    and the others are still there, in the CSV, the Markdown table and the figures."""
    rows = league.run_league("fsae-ev", ["equal-torque", "ackermann"], tmp_path,
                             maneuvers=["test-step", "test-broken"], executor="serial")
    assert [(r["maneuver"], r["controller"]) for r in rows] == [
        ("test-step", "equal-torque"), ("test-step", "ackermann"),
        ("test-broken", "equal-torque"), ("test-broken", "ackermann")]
    assert all(r["passed"] for r in rows[:2]) and all("always fails" in r["error"] for r in rows[2:])
    md = (tmp_path / "league.md").read_text()
    assert "| test-step | peak_yaw_rate_radps | pass 0." in md and "| test-broken | x | error | error |" in md
    assert (tmp_path / "league.csv").read_text().count("\n") == 5
    assert (tmp_path / "test-step.png").stat().st_size > 0 and not (tmp_path / "test-broken.png").exists()
    data = json.loads((tmp_path / "results.json").read_text())
    assert {d["controller"] for d in data} == {"equal-torque", "ackermann"}


def _who(vehicle, controller, opts):
    return ManeuverResult("test-who", vehicle.name, getattr(controller, "name", str(controller)), True,
                          {"x": 1.0}, opts.model_dump(), [], [])


def test_each_league_result_carries_its_columns_name_with_the_sensing():
    """results.json names each result after its column: a controller seen through sensors
    is 'name @ sensing' (they were all 'name', so a reader could not tell the two apart),
    a baseline keeps its own name (not equal torque's, which drives it)."""
    registry.register(types.SimpleNamespace(NAME="test-who", DESCRIPTION="", KEY="x", Options=_Options, run=_who,
                                            figure=_figure))
    try:
        from evdiff.parameters.vehicle import load_vehicle

        data = load_vehicle("fsae-ev").model_dump(mode="json")
        names = [league.run_task("test-who", data, "fsae-ev", c, z).controller
                 for c, z in (("side-slip-pid", "truth"), ("side-slip-pid", "automotive+ekf"),
                              ("open-differential", "truth"), ("open-differential", "automotive"))]
    finally:
        registry._REGISTRY.pop("test-who", None)
    assert names == ["side-slip-pid", "side-slip-pid @ automotive+ekf", "open-differential",
                     "open-differential @ automotive"]


def test_the_league_refuses_an_output_that_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(EvdiffInputError, match="exists and is not a folder"):  # the check every command shares
        league.run_league("fsae-ev", ["equal-torque"], f, maneuvers=["test-step"], executor="serial")


def test_the_command_line(tmp_path):
    from typer.testing import CliRunner

    from evdiff.cli import app

    runner = CliRunner()
    res = runner.invoke(app, ["maneuver", "list"])
    assert res.exit_code == 0 and "test-step" in res.output
    res = runner.invoke(app, ["maneuver", "test-step", "--speed", "12", "--json", "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["maneuver"] == "test-step" and data["options"]["speed_mps"] == 12.0 and data["passed"] is True
    assert json.loads((tmp_path / "o" / "result.json").read_text()) == data
    res = runner.invoke(app, ["maneuver", "test-step", "--speed", "12", "--out", str(tmp_path / "p"),
                              "--figure-format", "pdf"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "p" / "test-step.pdf").read_bytes()[:5] == b"%PDF-"
    res = runner.invoke(app, ["maneuver", "test-step", "--figure-format", "bmp"])
    assert res.exit_code == 2 and "--figure-format" in res.output
    res = runner.invoke(app, ["maneuver", "test-step", "--radius", "40"])
    assert res.exit_code == 2 and "radius_m: not an option of this manoeuvre" in res.output
    res = runner.invoke(app, ["maneuver", "nope"])
    assert res.exit_code == 2 and "unknown manoeuvre 'nope'" in res.output
    res = runner.invoke(app, ["maneuver", "all"])
    assert res.exit_code == 2 and "needs --out" in res.output
    f = tmp_path / "a-file"
    f.write_text("x")
    for bad in (f, f / "below"):
        res = runner.invoke(app, ["maneuver", "test-step", "--out", str(bad)])
        assert res.exit_code == 2 and "--out" in res.output
    # a manoeuvre refused at run time writes nothing
    res = runner.invoke(app, ["maneuver", "test-broken", "--out", str(tmp_path / "none")])
    assert res.exit_code != 0 and not (tmp_path / "none").exists()
