"""Bad calibration specs: one clear error each, naming the field, before any run."""

from __future__ import annotations

import pytest
import yaml
from typer.testing import CliRunner

from evdiff.calibration import CalibrationSpecError, load_calibration

SCEN = {"kind": "step", "amplitude_rad": 0.05, "speed_mps": 15.0, "duration_s": 2.0}


def _write(tmp_path, parameters=None, target=None, series="time_s,yaw_rate_radps\n0,0\n1,0.1\n"):
    (tmp_path / "m.csv").write_text(series)
    spec = {"vehicle": "fsae-ev", "parameters": parameters or {"vehicle.tyre.scaling.LKY": [0.7, 1.6]},
            "targets": [target or {"run": {"controller": "equal-torque", "scenario": SCEN}, "series": "m.csv"}]}
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


CASES = {
    "unknown parameter": (dict(parameters={"vehicle.tyre.scaling.NOPE": [0, 1]}), "parameters.vehicle.tyre.scaling"),
    "inverted bounds": (dict(parameters={"vehicle.tyre.scaling.LKY": [1.6, 0.7]}), "inverted"),
    "empty bounds": (dict(parameters={"vehicle.tyre.scaling.LKY": [1.0, 1.0]}), "empty"),
    "series without time_s": (dict(series="t,yaw_rate_radps\n0,0\n1,0.1\n"), "no 'time_s'"),
    "series with an unknown signal": (dict(series="time_s,yaw_rate\n0,0\n1,0.1\n"), "unknown signal(s) yaw_rate"),
    "unknown controller": (dict(target={"run": {"controller": "nope", "scenario": SCEN}, "metrics": {"stable": True}}),
                           "unknown controller 'nope'"),
    "run refused at a bound": (dict(parameters={"vehicle.chassis.mass_kg": [-10.0, 300.0]}), "lower bounds"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_spec_is_one_clear_error(tmp_path, case):
    """Each class of bad spec raises CalibrationSpecError naming the spec file and what
    is wrong, while it is loaded (nothing has been simulated)."""
    kwargs, expect = CASES[case]
    path = _write(tmp_path, **kwargs)
    with pytest.raises(CalibrationSpecError) as err:
        load_calibration(path)
    msg = str(err.value)
    assert str(path) in msg and expect in msg, msg


def test_cli_prints_one_line_and_exits_2(tmp_path):
    """The command line turns a bad spec into one 'error:' line and exit code 2."""
    from evdiff.cli import app

    path = _write(tmp_path, parameters={"vehicle.tyre.scaling.LKY": [1.6, 0.7]})
    res = CliRunner().invoke(app, ["calibrate", str(path), "--out", str(tmp_path / "out"), "--executor", "serial"])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and "parameters.vehicle.tyre.scaling.LKY" in lines[0]
    assert not (tmp_path / "out").exists()
