"""The mechanical baselines in the league and on the command line, checked with a small
manoeuvre of the tests' own (a short steady step steer at 15 m/s)."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
from pydantic import Field
from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.errors import EvdiffInputError
from evdiff.maneuvers import ManeuverResult, league, registry
from evdiff.maneuvers.base import ManeuverOptions


class _Options(ManeuverOptions):
    steer_rad: float = Field(default=0.1, gt=0.0, lt=0.6, description="steer")


def _run(vehicle, controller, opts):
    from evdiff.scenarios import step
    from evdiff.simulation import Simulation

    sol = Simulation(vehicle, controller, step(opts.steer_rad, speed_mps=15.0, onset_s=0.2, duration_s=1.5)).solve()
    r_end = float(np.mean(sol["yaw_rate_radps"][sol.t > 1.2]))
    return ManeuverResult("test-turn", vehicle.name, getattr(controller, "name", str(controller)), sol.stable,
                          {"yaw_rate_end_radps": r_end, "stable": sol.stable}, opts.model_dump(), [sol], ["run"])


def _figure(result):
    from matplotlib.figure import Figure

    return Figure()


TEST_TURN = types.SimpleNamespace(NAME="test-turn", DESCRIPTION="a short step steer (tests)",
                                  KEY="yaw_rate_end_radps", Options=_Options, run=_run, figure=_figure)


@pytest.fixture(autouse=True)
def _registered():
    registry.register(TEST_TURN)
    yield
    registry._REGISTRY.pop("test-turn", None)


def test_baselines_are_league_columns_run_on_their_own_cars(tmp_path):
    """Each baseline is a column under its full name (an alias too), run on the car with
    that differential: the open one turns as equal torque on the two-motor car does (the
    same sharing), the spool turns less (it resists the turn), the LSD in between."""
    rows = league.run_league("fsae-ev", ["open", "locked-differential", "lsd", "equal-torque"], tmp_path,
                             maneuvers=["test-turn"], executor="serial")
    r = {row["controller"]: row["value"] for row in rows}
    assert list(r) == [*league.DEFAULT_CONTROLLERS[:3], "equal-torque"]
    assert all(row["stable"] and not row["error"] for row in rows)
    assert r["open-differential"] == pytest.approx(r["equal-torque"], rel=1e-6)
    assert r["locked-differential"] < r["limited-slip-differential"] < r["open-differential"]
    data = json.loads((tmp_path / "results.json").read_text())
    assert {(d["controller"], d["vehicle"]) for d in data} == {
        ("open-differential", "fsae-ev+open-differential"), ("locked-differential", "fsae-ev+locked-differential"),
        ("limited-slip-differential", "fsae-ev+limited-slip-differential"), ("equal-torque", "fsae-ev")}
    assert "| test-turn | yaw_rate_end_radps | pass " in (tmp_path / "league.md").read_text()


def test_a_baseline_the_car_cannot_take_stops_the_league_before_it_runs(tmp_path):
    """fsae-ev-lsd has its differential already: one error, not a table of error rows."""
    with pytest.raises(EvdiffInputError, match="open-differential on fsae-ev-lsd"):
        league.run_league("fsae-ev-lsd", ["equal-torque", "open"], tmp_path / "o", maneuvers=["test-turn"],
                          executor="serial")
    assert not (tmp_path / "o").exists()


def test_the_command_line_names_and_runs_the_baselines():
    """`maneuver list` names the baselines; `maneuver NAME --controller` and `run
    --controller` run one on its car; an impossible one exits 2 with one line."""
    runner = CliRunner()
    res = runner.invoke(app, ["maneuver", "list"])
    assert res.exit_code == 0 and all(n in res.output for n in league.DEFAULT_CONTROLLERS[:3])
    res = runner.invoke(app, ["maneuver", "test-turn", "--controller", "spool", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["vehicle"] == "fsae-ev+locked-differential"
    res = runner.invoke(app, ["run", "--controller", "open-differential", "--scenario", "step", "--amplitude", "0.1",
                              "--duration", "1.5", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["vehicle"] == "fsae-ev+open-differential"
    res = runner.invoke(app, ["run", "--vehicle", "fsae-ev-lsd", "--controller", "lsd"])
    assert res.exit_code == 2 and "limited-slip-differential on fsae-ev-lsd" in res.output
    assert len(res.output.strip().splitlines()) == 1
