"""Sensors and estimators in the closed loop: the controller sees what they give it,
the log keeps it beside the truth, and a run with them is as reproducible as one without."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.errors import EvdiffInputError
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import step
from evdiff.sensing.sensors import load_sensors
from evdiff.simulation import Simulation
from evdiff.simulation.sensing import with_sensing

SHORT = step(0.05, onset_s=0.3, duration_s=2.0)


def test_ideal_sensors_without_an_estimator_change_nothing():
    """Ideal sensors are the identity and no estimator keeps the true side slip: the run
    is the run without sensing, sample for sample, and what the controller saw is the truth."""
    a = Simulation("fsae-ev", "side-slip-pid", SHORT).solve()
    b = Simulation("fsae-ev", "side-slip-pid", SHORT, sensors="ideal").solve()
    for name in ("side_slip_rad", "yaw_rate_radps", "torque_rr_Nm", "torque_rl_Nm", "x_m"):
        np.testing.assert_array_equal(a[name], b[name])
    np.testing.assert_array_equal(b["measured_yaw_rate_radps"], b["yaw_rate_radps"])
    np.testing.assert_allclose(b["measured_side_slip_rad"], b["side_slip_rad"], rtol=0, atol=1e-15)
    assert "measured_yaw_rate_radps" not in a.columns
    assert b.metrics()["side_slip_estimate_peak_error_rad"] < 1e-15


def test_the_controller_sees_the_sensed_and_estimated_measurement():
    """With automotive sensors and the EKF, the controller's side slip differs from the true
    one (no sensor measures it) but follows it, and the metrics report the difference."""
    sol = Simulation("fsae-ev", "side-slip-pid", SHORT, sensors="automotive", estimator="ekf").solve()
    err = sol["measured_side_slip_rad"] - sol["side_slip_rad"]
    m = sol.metrics()
    assert m["side_slip_estimate_rms_error_rad"] == pytest.approx(np.sqrt(np.mean(err ** 2)))
    assert 0.0 < m["side_slip_estimate_rms_error_rad"] < np.sqrt(np.mean(sol["side_slip_rad"] ** 2)) + 0.01
    assert m["vx_estimate_rms_error_mps"] > 0.0
    assert sol.meta["sensors"] == "automotive" and sol.meta["estimator"] == "ekf"


@pytest.mark.parametrize("scenario", ["step-0.1", "sine-0.1"])
def test_the_side_slip_pid_on_automotive_sensors_and_the_ekf_stays_stable(scenario):
    """The paper's controller on what a car can measure (an automotive IMU and wheel-speed
    sensors, side slip from the EKF) still holds the car in the paper's 0.1 rad tests."""
    sol = Simulation("fsae-ev", "side-slip-pid", scenario, sensors="automotive", estimator="ekf").solve()
    assert sol.stable, sol.cause


def test_same_seed_same_run_another_seed_another():
    """Sensor noise comes from the sensors' own seeded generator: a run repeats bit for bit,
    another seed gives other noise."""
    auto = load_sensors("automotive")
    runs = [Simulation("fsae-ev", "side-slip-pid", SHORT, sensors=s, estimator="ekf").solve()
            for s in (auto, auto, auto.model_copy(update={"seed": auto.seed + 1}))]
    np.testing.assert_array_equal(runs[0].log, runs[1].log)
    assert not np.array_equal(runs[0]["measured_yaw_rate_radps"], runs[2]["measured_yaw_rate_radps"])


def test_a_python_controller_sees_the_same_measurement_as_the_log():
    """The Python path runs the same sensing step: what a user's controller is handed is
    what the log says the controller saw."""
    seen = []

    class Recorder:
        def reset(self, *, vehicle, sample_time_s, trim_torque_Nm):
            self.t0 = trim_torque_Nm

        def step(self, meas):
            seen.append(meas.yaw_rate_radps)
            return {"torque_rr_Nm": self.t0, "torque_rl_Nm": self.t0}

    sol = Simulation("fsae-ev", Recorder(), SHORT, sensors="automotive", estimator="kinematic").solve()
    np.testing.assert_array_equal(np.array(seen), sol["measured_yaw_rate_radps"][:len(seen)])
    assert np.any(np.array(seen) != sol["yaw_rate_radps"][:len(seen)])


def test_a_controller_carries_its_sensing_where_it_runs():
    """with_sensing: the sensors and the estimator go with the controller (a manoeuvre or a
    sweep that builds its own runs takes them along)."""
    ctrl = with_sensing("equal-torque", "automotive", "linear-kf")
    sol = Simulation(load_vehicle("fsae-ev"), ctrl, SHORT).solve()
    assert sol.meta["estimator"] == "linear-kf" and "measured_side_slip_rad" in sol.columns


def test_bad_sensing_gets_one_clear_error(tmp_path):
    with pytest.raises(EvdiffInputError, match="unknown estimator 'nope'|nope"):
        Simulation("fsae-ev", "side-slip-pid", SHORT, estimator="nope")
    with pytest.raises(EvdiffInputError, match="no preset or file 'nothing'"):
        Simulation("fsae-ev", "side-slip-pid", SHORT, sensors="nothing")
    bad = tmp_path / "bad.yaml"
    data = load_sensors("automotive").model_dump(mode="json")
    data["yaw_rate"]["noise_std"] = -1.0
    import yaml

    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(EvdiffInputError, match="yaw_rate"):
        Simulation("fsae-ev", "side-slip-pid", SHORT, sensors=str(bad))


def test_the_command_line_takes_sensors_and_an_estimator():
    import json

    from typer.testing import CliRunner

    from evdiff.cli import app

    res = CliRunner().invoke(app, ["run", "--controller", "side-slip-pid", "--scenario", "step", "--amplitude", "0.05",
                                   "--duration", "2", "--sensors", "automotive", "--estimator", "ekf", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["metrics"]["side_slip_estimate_rms_error_rad"] > 0.0
    res = CliRunner().invoke(app, ["run", "--estimator", "nope"])
    assert res.exit_code == 2 and "nope" in res.output


def test_the_inverters_report_the_applied_torque_through_their_sensor():
    """The measurement carries each motor's applied torque (its torque state, E20): the
    truth with ideal sensors; with the automotive inverters' 1 N m noise and 1 ms delay, the
    reported torque follows the true one within a few N m."""
    seen = {"ideal": [], "automotive": []}

    class Recorder:
        def __init__(self, key):
            self.key = key

        def reset(self, *, vehicle, sample_time_s, trim_torque_Nm):
            self.k = 0

        def step(self, meas):
            seen[self.key].append(meas.torque_rr_Nm)
            self.k += 1
            t = 50.0 + 20.0 * np.sin(0.01 * self.k)  # a torque that changes, so a delay shows
            return {"torque_rr_Nm": t, "torque_rl_Nm": t}

    sols = {k: Simulation("fsae-ev", Recorder(k), SHORT, sensors=k).solve() for k in seen}
    true = sols["ideal"]["torque_rr_Nm"][:len(seen["ideal"])]
    np.testing.assert_array_equal(np.array(seen["ideal"][1:]), true[:-1][:len(seen["ideal"]) - 1])
    err = np.array(seen["automotive"][2:]) - np.array(seen["ideal"][1:-1])
    assert 0.3 < np.std(err) < 3.0
