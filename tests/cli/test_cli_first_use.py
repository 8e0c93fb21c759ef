"""What a new user meets first: steering from a CSV file, a user's controller class through
the one resolver (with its opt-in), ``--version`` and help texts that read as sentences."""

from __future__ import annotations

import json

import pytest
import typer
from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.scenarios import step, table
from evdiff.simulation import simulate

runner = CliRunner()
STEER = "time_s,steer_rad\n0,0\n1,0\n1.2,0.05\n3,0.05\n"  # a 0.05 rad step, ramped over 0.2 s from 1 s


def test_steer_csv_is_the_step_it_tabulates(tmp_path):
    """A CSV that tabulates a ramped step steers exactly as step(ramp_s=0.2) does (the
    table interpolates linearly, as the ramp is linear), so the run's metrics are the
    step's; its metric window starts where the steer leaves 0 (1 s)."""
    path = tmp_path / "steer.csv"
    path.write_text(STEER)
    res = runner.invoke(app, ["run", "--controller", "equal-torque", "--steer-csv", str(path), "--duration", "3",
                              "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    ref = simulate("fsae-ev", "equal-torque", step(0.05, ramp_s=0.2, duration_s=3.0, window_s=2.0)).metrics()
    assert out["metrics"]["window_start_s"] == 1.0 and out["metrics"]["window_end_s"] == 3.0
    for key in ("e_beta", "e_r", "peak_abs_side_slip_rad"):
        assert out["metrics"][key] == pytest.approx(ref[key], rel=1e-9), key
    assert out["metrics"]["t_loss_s"] is None and out["final"]["time_s"] == pytest.approx(3.0)
    sc = table([0, 1, 1.2, 3], [0, 0, 0.05, 0.05])
    assert sc.steer(1.1) == pytest.approx(0.025) and sc.steer(5.0) == pytest.approx(0.05)


@pytest.mark.parametrize("text, words", [
    ("time_s,steer_rad\n0,0\n1,.nan\n", "line 3: column 'steer_rad': '.nan' is not a finite number"),
    ("time_s,steer_rad\n0,0\n1,abc\n", "line 3: column 'steer_rad'"),
    ("# my steer\ntime_s,steer_rad\n0,0\n2,0\n1,0.01\n", "line 5: column 'time_s'"),
    ("t,delta\n0,0\n1,0\n", "line 1: no column 'time_s', 'steer_rad'"),
    ("time_s,steer_rad\n0,0\n1,0.7\n", "line 3: column 'steer_rad': 0.7 rad is beyond"),
    ("time_s,steer_rad\n0,0\n", "a steer table needs at least two times"),
    ("", "empty"),
])
def test_bad_steer_csv_is_one_error_naming_file_and_line(tmp_path, text, words):
    """Each bad file ends in exit 2 and one line naming the file and what is wrong where,
    before anything is simulated."""
    path = tmp_path / "bad.csv"
    path.write_text(text)
    res = runner.invoke(app, ["run", "--steer-csv", str(path)])
    assert res.exit_code == 2, res.output
    assert str(path) in res.stderr and words in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_module_class_controller_through_the_resolver_needs_the_opt_in():
    """'package.module:Class' runs that module's code: refused without --allow-import (the
    message says how), accepted with it; the class is the built-in EqualTorque here, so the
    run equals the named controller's."""
    name = "evdiff.controllers.equal_torque:EqualTorque"
    args = ["run", "--controller", name, "--scenario", "step", "--amplitude", "0.05", "--duration", "2", "--json"]
    res = runner.invoke(app, args)
    assert res.exit_code == 2 and "--allow-import" in res.stderr, res.output
    res = runner.invoke(app, [*args, "--allow-import"])
    assert res.exit_code == 0, res.output
    ref = simulate("fsae-ev", "equal-torque", step(0.05, duration_s=2.0, window_s=1.0)).metrics()
    assert json.loads(res.stdout)["metrics"]["e_beta"] == pytest.approx(ref["e_beta"], rel=1e-12)
    res = runner.invoke(app, ["run", "--controller", "subprocess:getoutput", "--allow-import"])
    assert res.exit_code == 2 and "is not a controller" in res.stderr, res.output


def test_version_and_help_texts_have_no_line_breaks_inside_paragraphs():
    """--version prints the package's version; every command's help is paragraphs of one
    line each, so rich wraps them to the terminal instead of breaking mid-sentence."""
    from evdiff import __version__

    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.stdout.strip() == f"evdiff {__version__}"
    group = typer.main.get_command(app)
    for name, cmd in group.commands.items():
        for paragraph in (cmd.help or "").split("\n\n"):
            assert "\n" not in paragraph.strip(), (name, paragraph)
        for param in cmd.params:
            assert "\n" not in (getattr(param, "help", None) or ""), (name, param.name)
