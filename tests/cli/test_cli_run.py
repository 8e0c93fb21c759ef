"""``evdiff run``: JSON keys and values equal the Python API, --out writes the files, a
user's vehicle file and --set/--vehicle-set work, bad input exits 2 with a clear message."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.controllers import make_controller
from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle
from evdiff.scenarios import load_scenario, sine, step
from evdiff.simulation import simulate

runner = CliRunner()


def run(*args):
    return runner.invoke(app, ["run", *args])


def run_json(*args) -> dict:
    res = run(*args, "--json")
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def _same_metrics(out: dict, sol) -> None:
    m, f = sol.metrics(), sol.final()
    for key in ("e_beta", "e_r", "peak_abs_side_slip_rad", "peak_inner_slip_ratio"):
        assert out["metrics"][key] == pytest.approx(m[key], rel=1e-12, abs=1e-15), key
    assert out["metrics"]["t_loss_s"] == m["t_loss_s"] == sol.t_loss_s  # None when stable
    assert out["metrics"]["stable"] is m["stable"]
    for key in ("side_slip_rad", "yaw_rate_radps", "vx_mps", "vy_mps", "roll_rad", "yaw_rate_target_radps"):
        assert out["final"][key] == pytest.approx(f[key], rel=1e-12, abs=1e-15), key


def test_json_keys_and_values_equal_api():
    out = run_json("--vehicle", "fsae-ev", "--controller", "ackermann", "--scenario", "step", "--amplitude", "0.1")
    assert {"metrics", "final", "controller", "scenario"} <= set(out)
    assert {"e_beta", "e_r", "stable", "t_loss_s"} <= set(out["metrics"])
    assert {"side_slip_rad", "yaw_rate_radps", "vx_mps"} <= set(out["final"])
    assert out["controller"] == "ackermann"
    assert out["scenario"]["kind"] == "step" and out["scenario"]["amplitude_rad"] == 0.1
    assert isinstance(out["metrics"]["stable"], bool)
    _same_metrics(out, simulate("fsae-ev", "ackermann", step(0.1)))


def test_sine_with_frequency_speed_duration():
    out = run_json("--controller", "equal-torque", "--scenario", "sine", "--amplitude", "0.05",
                   "--frequency", "0.5", "--speed", "12", "--duration", "3")
    sc = out["scenario"]
    assert sc["kind"] == "sine" and sc["frequency_Hz"] == 0.5 and sc["speed_mps"] == 12.0
    assert sc["duration_s"] == 3.0 and out["metrics"]["window_end_s"] == pytest.approx(3.0)
    expected = sine(0.05, frequency_Hz=0.5, speed_mps=12.0).model_copy(update={"duration_s": 3.0, "window_s": 2.0})
    _same_metrics(out, simulate("fsae-ev", "equal-torque", expected))


def test_builtin_scenario_name_and_file(tmp_path):
    out = run_json("--controller", "side-slip-pid", "--scenario", "step-0.12")
    assert out["scenario"]["amplitude_rad"] == 0.12
    _same_metrics(out, simulate("fsae-ev", "side-slip-pid", "step-0.12"))
    path = tmp_path / "my-step.yaml"
    path.write_text(yaml.safe_dump({"name": "mine", "kind": "step", "amplitude_rad": 0.05, "window_s": 2.0}))
    out = run_json("--controller", "equal-torque", "--scenario", str(path))
    assert out["scenario"]["name"] == "mine"
    _same_metrics(out, simulate("fsae-ev", "equal-torque", load_scenario(path)))


def test_out_writes_files(tmp_path):
    res = run("--controller", "side-slip-pid", "--scenario", "step", "--amplitude", "0.1", "--duration", "2",
              "--out", str(tmp_path / "o"))
    assert res.exit_code == 0, res.output
    assert "e_beta" in res.stdout
    o = tmp_path / "o"
    df = pd.read_csv(o / "solution.csv")
    assert {"time_s", "side_slip_rad", "yaw_rate_radps", "slip_ratio_inner"} <= set(df.columns)
    meta = json.loads((o / "metrics.json").read_text())
    assert meta["metrics"]["e_beta"] == pytest.approx(float(meta["metrics"]["e_beta"]))
    assert (o / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    res = run("--duration", "1.5", "--out", str(tmp_path / "p"), "--format", "parquet")
    assert res.exit_code == 0, res.output
    assert len(pd.read_parquet(tmp_path / "p" / "solution.parquet")) > 100


def test_user_vehicle_file_and_sets(tmp_path):
    data = yaml.safe_load((PRESET_DIR / "fsae-ev.yaml").read_text())
    data["chassis"]["mass_kg"] = 300.0
    data["tyre"]["file"] = "FSAE_Defaults_PKX2_0.tir"  # shipped name, found from anywhere
    path = tmp_path / "my-car.yaml"
    path.write_text(yaml.safe_dump(data))
    out = run_json("--vehicle", str(path), "--scenario", "step-0.1", "--set", "side_slip.kp=0.5",
                   "--vehicle-set", "chassis.yaw_inertia_kgm2=240")
    car = load_vehicle(path).replace(**{"chassis.yaw_inertia_kgm2": 240.0})
    _same_metrics(out, simulate(car, make_controller("side-slip-pid", **{"side_slip.kp": 0.5}), "step-0.1"))
    default = simulate("fsae-ev", "side-slip-pid", "step-0.1").metrics()
    assert out["metrics"]["e_beta"] != default["e_beta"]


def test_vehicle_set_tyre_scaling_factor():
    """--vehicle-set reaches a factor the vehicle file does not hold yet (tyre.scaling)."""
    out = run_json("--scenario", "step-0.1", "--vehicle-set", "tyre.scaling.lky=0.8")
    car = load_vehicle("fsae-ev").replace(**{"tyre.scaling.LKY": 0.8})
    _same_metrics(out, simulate(car, "side-slip-pid", "step-0.1"))
    assert out["metrics"]["e_beta"] != simulate("fsae-ev", "side-slip-pid", "step-0.1").metrics()["e_beta"]
    res = run("--vehicle-set", "tyre.scaling.LKZ=0.8")
    assert res.exit_code == 2 and "unknown MF 6.1 scaling factor 'LKZ'" in res.stderr, res.output


@pytest.mark.parametrize("args, words", [
    (("--controller", "open-diff"), ["unknown controller", "open-diff"]),
    (("--scenario", "no-such-test"), ["no-such-test", "no such scenario"]),
    (("--scenario", "step"), ["--amplitude"]),
    (("--scenario", "sine", "--amplitude", "0.9"), ["amplitude"]),
    (("--set", "side_slip.kq=1"), ["unknown setting", "side_slip.kq"]),
    (("--set", "side_slip.kp=fast"), ["side_slip.kp", "number"]),
    (("--set", "nonsense"), ["KEY=VALUE"]),
    (("--vehicle-set", "chassis.mass_kg=-5"), ["chassis.mass_kg"]),
    (("--vehicle-set", "chassis.mass=5"), ["chassis.mass"]),
    (("--vehicle", "no-such-car"), ["no-such-car"]),
    (("--speed", "-3"), ["--speed"]),
    (("--format", "xlsx"), ["--format"]),
])
def test_bad_input_exits_2(args, words):
    res = run(*args)
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("error: ")
    for w in words:
        assert w in res.stderr, (w, res.stderr)
    assert "Traceback" not in res.output


def test_bad_vehicle_file(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("chassis: [1, 2\n")
    res = run("--vehicle", str(path))
    assert res.exit_code == 2
    assert res.stderr.startswith("error: ") and str(path) in res.stderr
