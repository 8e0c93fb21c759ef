"""``evdiff linear``: JSON equals the Python API, the speed table prints, bad input exits 2."""

from __future__ import annotations

import json

import pytest
import yaml
from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.models.linear import LinearModel
from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle

runner = CliRunner()

JSON_KEYS = {
    "speed_mps", "beta_per_delta", "yaw_rate_per_delta", "roll_per_delta", "dT_star_per_delta",
    "understeer_gradient", "Z", "eigenvalues", "side_slip_gain", "neutral_yaw_rate_per_delta",
    "cornering_stiffness_front_N_per_rad", "cornering_stiffness_rear_N_per_rad",
    "longitudinal_force_front_N", "longitudinal_force_rear_N",
}


def run(*args):
    return runner.invoke(app, ["linear", *args])


def test_json_equals_api():
    res = run("--vehicle", "fsae-ev", "--speed", "15", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert JSON_KEYS <= set(out)
    lin = LinearModel.from_vehicle(load_vehicle("fsae-ev"), 15.0)
    for key in ("speed_mps", "beta_per_delta", "yaw_rate_per_delta", "roll_per_delta", "dT_star_per_delta",
                "understeer_gradient", "side_slip_gain", "neutral_yaw_rate_per_delta"):
        assert out[key] == pytest.approx(getattr(lin, key), rel=1e-12), key
    assert out["Z"] == pytest.approx(list(lin.Z), rel=1e-12)
    assert len(out["eigenvalues"]) == 4 and all(len(e) == 2 for e in out["eigenvalues"])
    got = [complex(re, im) for re, im in out["eigenvalues"]]
    assert got == pytest.approx(list(lin.eigenvalues), rel=1e-12)
    assert out["cornering_stiffness_front_N_per_rad"] == pytest.approx(lin.cornering_stiffness_front)
    assert out["cornering_stiffness_rear_N_per_rad"] == pytest.approx(lin.cornering_stiffness_rear)
    assert out["longitudinal_force_front_N"] == pytest.approx(lin.longitudinal_force_front_N)
    assert out["longitudinal_force_rear_N"] == pytest.approx(lin.longitudinal_force_rear_N)


def test_json_speeds_is_a_list():
    res = run("--speeds", "5,10", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert [o["speed_mps"] for o in out] == [5.0, 10.0]


def test_speeds_table():
    res = run("--vehicle", "fsae-ev", "--speeds", "5,10,15,20")
    assert res.exit_code == 0, res.output
    for text in ("5 m/s", "10 m/s", "15 m/s", "20 m/s", "r/delta (1/s)", "beta/delta (rad/rad)",
                 "dT*/delta (N m/rad)", "K_us (deg/g)", "Z6"):
        assert text in res.stdout, text


def test_single_speed_table():
    res = run("--speed", "15")
    assert res.exit_code == 0, res.output
    assert "15 m/s" in res.stdout and "dT*/delta (N m/deg)" in res.stdout


def test_bad_vehicle_path(tmp_path):
    missing = tmp_path / "no-such-car.yaml"
    res = run("--vehicle", str(missing), "--json")
    assert res.exit_code == 2
    assert res.stderr.startswith("error: ")
    assert str(missing) in res.stderr
    assert "Traceback" not in res.output


def test_negative_mass(tmp_path):
    data = yaml.safe_load((PRESET_DIR / "fsae-ev.yaml").read_text())
    data["chassis"]["mass_kg"] = -318.0
    path = tmp_path / "bad-mass.yaml"
    path.write_text(yaml.safe_dump(data))
    res = run("--vehicle", str(path))
    assert res.exit_code == 2
    assert "error: " in res.stderr and "chassis.mass_kg" in res.stderr


@pytest.mark.parametrize("args", [("--speed", "0"), ("--speed", "-3"), ("--speeds", "5,0,10"), ("--speeds", "5,fast")])
def test_bad_speed(args):
    res = run(*args)
    assert res.exit_code == 2
    assert res.stderr.startswith("error: ") and "speed" in res.stderr
