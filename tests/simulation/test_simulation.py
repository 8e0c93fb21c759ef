"""The simulation loop: compiled and Python paths agree, user controllers work, the
physics is the same with NUMBA_DISABLE_JIT=1, solutions save and plot."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from evdiff.controllers import SideSlipPID
from evdiff.scenarios import sine, step
from evdiff.simulation import Simulation, StabilityLimits, simulate


def test_python_loop_equals_compiled_loop(fsae):
    sc = step(0.1, duration_s=2.5)
    a = Simulation(fsae, SideSlipPID(), sc).solve()
    b = Simulation(fsae, SideSlipPID(), sc, compiled=False).solve()
    assert a.meta["compiled"] and not b.meta["compiled"]
    np.testing.assert_array_equal(a.log, b.log)


class PlainPythonOpenDiff:
    """What a user writes: an open differential with a P speed loop, plain Python."""

    def reset(self, *, vehicle, sample_time_s, trim_torque_Nm):
        self.trim = trim_torque_Nm
        self.calls = 0

    def step(self, m):
        self.calls += 1
        t = self.trim + 200.0 * (m.vx_target_mps - m.vx_mps)
        return {"torque_rl_Nm": t, "torque_rr_Nm": t}


def test_user_controller_runs_through_the_python_path(fsae):
    ctrl = PlainPythonOpenDiff()
    sol = Simulation(fsae, ctrl, step(0.05, duration_s=2.0)).solve()
    assert not sol.meta["compiled"] and sol.stable
    assert ctrl.calls == 2000  # once per 1-ms sample
    assert sol.t[-1] == pytest.approx(2.0)  # the state reached at the end is logged
    assert sol.controller == "PlainPythonOpenDiff"
    assert np.array_equal(sol["torque_rl_Nm"], sol["torque_rr_Nm"])
    assert sol["yaw_rate_radps"][-1] > 0.3


def test_non_finite_user_torque_is_refused_with_the_time(fsae):
    class Bad(PlainPythonOpenDiff):
        def step(self, m):
            return {"torque_rl_Nm": float("nan") if m.t_s > 0.1 else 0.0, "torque_rr_Nm": 0.0}

    with pytest.raises(ValueError, match=r"non-finite torque at t = 0.10.*torque_rl_Nm"):
        Simulation(fsae, Bad(), step(0.0, duration_s=1.0)).solve()


@pytest.mark.parametrize("returned, message", [
    ((1.0, 2.0), "returns the torque of each motor by name"),
    ({"torque_rl_Nm": 1.0}, "motors are torque_rr_Nm, torque_rl_Nm"),
    ({"torque_rl_Nm": 1.0, "torque_rr_Nm": 1.0, "torque_fl_Nm": 0.0}, "motors are"),
])
def test_torques_cross_by_name_only(fsae, returned, message):
    """No positional torques: a tuple, a missing or an extra motor is refused."""
    class Positional(PlainPythonOpenDiff):
        def step(self, m):
            return returned

    with pytest.raises(ValueError, match=message):
        Simulation(fsae, Positional(), step(0.0, duration_s=0.1)).solve()


def test_sample_time_and_log_rate(fsae):
    sol = Simulation(fsae, "equal-torque", step(0.05, duration_s=1.0), sample_time_s=2e-3, log_every=5).solve()
    assert np.allclose(np.diff(sol.t), 0.01)
    assert sol.meta["sample_time_s"] == 2e-3


_NOJIT = r"""
import json, sys
from evdiff.simulation import simulate
from evdiff.scenarios import step
sol = simulate("fsae-ev", sys.argv[1], step(0.1, onset_s=0.05, duration_s=0.25))
print(json.dumps(sol.log[-1].tolist()))
"""


@pytest.mark.parametrize("controller", ["side-slip-pid", "ackermann"])
def test_same_numbers_with_numba_disabled(controller):
    """The physics runs as plain Python under NUMBA_DISABLE_JIT=1, with the same result."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", _NOJIT, controller], env=env, capture_output=True,
                         text=True, timeout=600, check=True)
    row_python = np.array(json.loads(out.stdout.strip().splitlines()[-1]))
    row_compiled = simulate("fsae-ev", controller, step(0.1, onset_s=0.05, duration_s=0.25)).log[-1]
    np.testing.assert_allclose(row_python, row_compiled, rtol=1e-11, atol=1e-11)


def test_solution_signals_units_and_files(tmp_path, run):
    sol = run("side-slip-pid", "sine-0.1")
    assert sol.unit("yaw_rate_radps") == "rad/s" and sol.unit("side_slip_rad") == "rad"
    beta = sol["side_slip_rad"]
    np.testing.assert_allclose(beta, np.arctan2(sol["vy_mps"], sol["vx_mps"]))
    np.testing.assert_allclose(sol["yaw_rate_target_radps"], sol["vx_mps"] * sol["steer_rad"] / 1.55)
    df = sol.to_pandas()
    assert len(df) == len(sol) and "power_rr_W" in df and "fz_rl_N" in df
    csv = sol.save(tmp_path / "run.csv")
    pq = sol.save(tmp_path / "run.parquet")
    back_csv, back_pq = pd.read_csv(csv), pd.read_parquet(pq)
    np.testing.assert_allclose(back_csv["side_slip_rad"], beta, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(back_pq["yaw_rate_radps"].to_numpy(), sol["yaw_rate_radps"])
    png = tmp_path / "run.png"
    sol.plot(png)
    assert png.stat().st_size > 10_000
    with pytest.raises(ValueError, match="csv or .parquet"):
        sol.save(tmp_path / "run.xlsx")
    with pytest.raises(KeyError, match="no signal"):
        sol["nope"]


def test_metrics_windows_and_energy(run):
    sol = run("side-slip-pid", "step-0.1")
    m = sol.metrics()
    assert (m["window_start_s"], m["window_end_s"]) == (1.0, 6.0) and m["window_complete"]
    t, b = sol.t, np.abs(sol["side_slip_rad"])
    sel = (t >= 1.0) & (t <= 6.0)
    assert m["e_beta"] == pytest.approx(np.trapezoid(b[sel], t[sel]) / 5.0, rel=1e-3)
    assert m["peak_inner_slip_ratio"] < 0  # the inner (left) wheel brakes
    assert m["energy_regen_rl_J"] > 0 and m["energy_drawn_rr_J"] > m["energy_drawn_rl_J"]
    s = run("equal-torque", "sine-0.1").metrics()
    assert (s["window_start_s"], s["window_end_s"]) == (1.0, 7.0)


def test_stability_limits_are_user_settings(fsae):
    tight = StabilityLimits(side_slip_rad=0.005)
    sol = Simulation(fsae, "equal-torque", "step-0.1", limits=tight).solve()
    assert not sol.stable and sol.cause == "side slip beyond limit"
    assert abs(sol["side_slip_rad"][-1]) > 0.005
    assert sol.metrics()["window_complete"] is False


def test_sine_scenario_follows_the_paper(fsae):
    sc = sine(0.1)
    t = np.array([1.0, 2.5, 4.0, 5.5])
    np.testing.assert_allclose(sc.steer(t), [0.0, 0.1, 0.0, -0.1], atol=1e-12)
    assert sc.window == (1.0, 7.0)


def test_controller_sample_time_setting_is_honoured(fsae):
    sol = Simulation(fsae, SideSlipPID(sample_time_s=2e-3), step(0.05, duration_s=0.5)).solve()
    assert sol.meta["sample_time_s"] == 2e-3
    assert np.allclose(np.diff(sol.t), 2e-3)
