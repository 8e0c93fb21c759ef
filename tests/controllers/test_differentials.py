"""The three electronic differentials and the speed unit in closed loop (issue: the
paper's methods), on the shipped fsae-ev."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.controllers import Ackermann, EqualTorque, Measurement, SideSlipPID, make_controller
from evdiff.controllers import side_slip_pid
from evdiff.models.layout import MEASUREMENT
from evdiff.scenarios import step
from evdiff.simulation import Simulation


class _Fixed:
    """A user controller: fixed torques (used to probe the plant)."""

    name = "fixed"

    def __init__(self, t_l, t_r, start=0.5):
        self.t_l, self.t_r, self.start = t_l, t_r, start

    def reset(self, *, vehicle, sample_time_s, trim_torque_Nm):
        self.trim = trim_torque_Nm

    def step(self, m: Measurement):
        if m.t_s < self.start:
            return {"torque_rl_Nm": self.trim, "torque_rr_Nm": self.trim}
        return {"torque_rl_Nm": self.t_l, "torque_rr_Nm": self.t_r}


def test_more_torque_on_the_right_rear_yaws_left(fsae):
    sol = Simulation(fsae, _Fixed(0.0, 150.0), step(0.0, duration_s=2.0)).solve()
    assert sol.stable
    assert sol["yaw_rate_radps"][-1] > 0.05  # left
    assert sol["yaw_acceleration_radps2"][np.searchsorted(sol.t, 0.6)] > 0
    mirrored = Simulation(fsae, _Fixed(150.0, 0.0), step(0.0, duration_s=2.0)).solve()
    np.testing.assert_allclose(mirrored["yaw_rate_radps"], -sol["yaw_rate_radps"], atol=1e-10)


def test_equal_torque_never_differs_left_to_right(run):
    for sc in ("step-0.1", "sine-0.13"):
        sol = run("equal-torque", sc)
        assert np.array_equal(sol["torque_rl_Nm"], sol["torque_rr_Nm"])
        assert np.array_equal(sol["torque_cmd_rl_Nm"], sol["torque_cmd_rr_Nm"])
        assert np.max(np.abs(sol["slip_ratio_rl"] - sol["slip_ratio_rr"])) > 1e-3  # the wheels do differ


def test_side_slip_pid_holds_zero_side_slip_in_the_steady_0_1_step(run):
    sol = run("side-slip-pid", "step-0.1")
    assert sol.stable
    steady = sol.t >= 4.0  # the step comes at 1 s; the PID has settled 3 s later
    assert np.max(np.abs(sol["side_slip_rad"][steady])) < 1e-3
    # and it gets there by braking the inner (left) wheel relative to the outer one
    assert np.mean(sol["torque_rr_Nm"][steady] - sol["torque_rl_Nm"][steady]) > 20.0
    # without it, the same car holds a clearly non-zero side slip
    passive = run("equal-torque", "step-0.1")
    assert np.max(np.abs(passive["side_slip_rad"][steady])) > 3e-3


def test_speed_unit_holds_15_mps_in_the_steady_step(run):
    for c in ("equal-torque", "side-slip-pid"):
        sol = run(c, "step-0.1")
        steady = sol.t >= 4.0
        assert np.max(np.abs(sol["vx_mps"][steady] - 15.0)) < 0.2, c


def test_ackermann_loops_track_their_targets_in_a_gentle_turn(fsae):
    delta = 0.02
    for source in ("demanded", "measured"):
        sol = Simulation(fsae, Ackermann(speed_source=source), step(delta, duration_s=4.0)).solve()
        assert sol.stable
        steady = sol.t >= 3.0
        l, dr, r = fsae.wheelbase_m, fsae.chassis.track_rear_m, fsae.wheels.radius_m
        k = dr * np.tan(delta) / (2 * l)
        if source == "demanded":
            vr = 15.0
        else:
            vr = 0.5 * r * (sol["wheel_speed_rl_radps"] + sol["wheel_speed_rr_radps"])
        w_l = vr / r * (1 - k)
        w_r = vr / r * (1 + k)
        err_l = np.abs(sol["wheel_speed_rl_radps"] - w_l)[steady]
        err_r = np.abs(sol["wheel_speed_rr_radps"] - w_r)[steady]
        spread = 2 * k * 15.0 / r  # the left/right difference they must create (~0.5 rad/s)
        assert np.max(err_l) < 0.05 * spread and np.max(err_r) < 0.05 * spread, source
        # the target difference is really produced: the outer (right) wheel turns faster
        diff = (sol["wheel_speed_rr_radps"] - sol["wheel_speed_rl_radps"])[steady]
        assert np.mean(diff) == pytest.approx(spread, rel=0.05)


def test_side_slip_gain_sign_comes_from_the_model(fsae):
    table = side_slip_pid.PARAMS.table_of(SideSlipPID().packed(fsae))
    speeds, gains = table[:, 0], table[:, side_slip_pid.GAIN_COLUMN]
    assert np.all(gains[speeds >= 5.0] < 0)  # Z0 < 0 < Z2: more right torque lowers beta


def test_side_slip_pid_hands_over_to_open_differential_at_low_speed(fsae):
    c = SideSlipPID()
    c.reset(vehicle=fsae, sample_time_s=1e-3, trim_torque_Nm=5.0)
    def measurement(vx):
        w = vx / fsae.wheels.radius_m
        return Measurement(MEASUREMENT.pack({**dict.fromkeys(MEASUREMENT.names, 0.0), "vx_mps": vx,
                                             "vx_target_mps": vx, "wheel_speed_rr_radps": w,
                                             "wheel_speed_rl_radps": w, "side_slip_rad": 0.05}))

    cmd = c.step(measurement(3.0))
    assert cmd["torque_rl_Nm"] == cmd["torque_rr_Nm"]  # below handover_speed_mps = 5: open differential
    cmd = c.step(measurement(15.0))
    assert cmd["torque_rr_Nm"] > cmd["torque_rl_Nm"]  # beta > 0 at speed: more right-rear torque lowers it (docs/linear-model.md section 4)


def test_gains_come_from_the_vehicle_file_and_can_be_overridden(fsae):
    c = SideSlipPID(kp=0.7)
    s = c.settings(fsae)
    assert s["side_slip.kp"] == 0.7
    assert s["side_slip.ki_per_s"] == fsae.controllers.side_slip.ki_per_s
    with pytest.raises(ValueError, match="unknown setting"):
        SideSlipPID(nope=1).settings(fsae)
    with pytest.raises(ValueError, match="unknown controller"):
        make_controller("limited-slip")
    assert isinstance(make_controller("equal-torque"), EqualTorque)


def test_optional_motor_lag_is_first_order(fsae):
    tau = 0.05
    v = fsae.replace(**{f"powertrain.motors.{m}.time_constant_s": tau for m in ("rr", "rl")})
    sol = Simulation(v, _Fixed(100.0, 100.0, start=0.5), step(0.0, duration_s=1.0)).solve()
    t, tq = sol.t, sol["torque_rr_Nm"]
    trim = tq[0]
    i = np.searchsorted(t, 0.5 + tau)
    expected = trim + (100.0 - trim) * (1 - np.exp(-(t[i] - 0.5) / tau))
    assert tq[i] == pytest.approx(expected, rel=2e-3)
    assert sol["torque_cmd_rr_Nm"][i] == 100.0


def test_without_regeneration_the_motors_never_brake(fsae):
    v = fsae.replace(**{f"powertrain.motors.{m}.regenerative": False for m in ("rr", "rl")})
    sol = Simulation(v, _Fixed(-80.0, 50.0), step(0.0, duration_s=1.0)).solve()
    assert np.min(sol["torque_rl_Nm"]) >= 0.0
    assert np.min(sol["power_rl_W"]) >= 0.0


def test_optional_slip_limit_keeps_the_inner_wheel_turning(fsae):
    """At 10 m/s the scheduled side-slip gain is large and the paper's controller brakes
    the inner wheel until it locks; the optional limiter fades that torque instead."""
    sc = step(0.1, speed_mps=10.0, duration_s=4.0)
    plain = Simulation(fsae, SideSlipPID(), sc).solve()
    assert not plain.stable and plain.cause == "wheel lock"
    limited = Simulation(fsae, SideSlipPID(**{"slip_limit.enabled": True}), sc).solve()
    assert limited.stable
    lim = fsae.controllers.slip_limit
    kin = np.abs(limited["slip_ratio_rl"])
    assert np.max(kin) < lim.slip_ratio + lim.fade_width
    assert np.max(kin) > 0.5 * lim.slip_ratio  # it was needed: the slip reached the limit
    # off by default, and it never changes a run that stays below the limit
    a = Simulation(fsae, "equal-torque", "step-0.1").solve()
    b = Simulation(fsae, EqualTorque(**{"slip_limit.enabled": True}), "step-0.1").solve()
    np.testing.assert_array_equal(a.log, b.log)


def test_feedforward_alone_zeroes_the_linear_steady_side_slip(fsae):
    """dT* = -Z1 R delta / Z2 (E24) is the torque difference that makes the linear model's
    steady beta zero; on the nonlinear car in its linear range (0.005 rad, no rolling
    resistance) feed-forward alone removes >99 % of the passive side slip."""
    from evdiff.models.linear import LinearModel

    v = fsae.replace(**{"wheels.rolling_resistance_arm_m": 0.0, "steering.mode": "single"})
    sc = step(0.005, duration_s=6.0)
    passive = Simulation(v, EqualTorque(), sc).solve().final()
    ff = Simulation(v, SideSlipPID(kp=0.0, ki_per_s=0.0, kd_s=0.0, feedforward=True), sc).solve().final()
    assert abs(ff["side_slip_rad"]) < 0.01 * abs(passive["side_slip_rad"])
    d_t = ff["torque_rr_Nm"] - ff["torque_rl_Nm"]
    assert d_t == pytest.approx(LinearModel.from_vehicle(v, 15.0).dT_star_per_delta * 0.005, rel=1e-6)
