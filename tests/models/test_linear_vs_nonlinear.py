"""Cross-check: the nonlinear model's steady state against the linearised model (E17,
E31) after a small steer step, where the tyres are still nearly linear.

What makes them comparable: the speed unit holds vx (the linear model's constant vx); the
step is small (|alpha| < 0.3 deg, the linear range of the tyre); the linear cornering and
camber stiffnesses are the tyre's at the static loads; the linear force system carries the
yaw moment of rolling resistance under load transfer (E15a) and the lateral component of
the fronts' rolling-resistance drag through the steer (E15b). What still differs is second
order in the steer: the tyre's curvature and the load sensitivity of its cornering
stiffness under the lateral load transfer, which grow with ay^2 (docs/linear-model.md
section 2).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from evdiff.models.linear import LinearModel
from evdiff.scenarios import step
from evdiff.simulation import simulate

DELTA = 0.005


def _gains(vehicle):
    sol = simulate(vehicle, "equal-torque", step(DELTA, speed_mps=15.0, duration_s=8.0))
    f = sol.final()
    assert abs(f["vx_mps"] - 15.0) < 1e-3
    return f["side_slip_rad"] / DELTA, f["yaw_rate_radps"] / DELTA


def test_full_model_within_3_percent_of_linear(fsae):
    lin = LinearModel.from_vehicle(fsae, 15.0)
    beta, r = _gains(fsae)
    assert beta == pytest.approx(lin.beta_per_delta, rel=0.03)
    assert r == pytest.approx(lin.yaw_rate_per_delta, rel=0.03)


def test_without_rolling_resistance_within_half_a_percent(fsae):
    v = fsae.replace(**{"wheels.rolling_resistance_arm_m": 0.0, "steering.mode": "single"})
    lin = LinearModel.from_vehicle(v, 15.0)
    beta, r = _gains(v)
    assert beta == pytest.approx(lin.beta_per_delta, rel=0.005)
    assert r == pytest.approx(lin.yaw_rate_per_delta, rel=0.005)


def test_camber_thrust_shows_in_both_models(fsae):
    """Turning camber-per-roll up changes the nonlinear and linear side slip the same way."""
    v2 = fsae.replace(**{"wheels.rolling_resistance_arm_m": 0.0, "steering.mode": "single",
                         "suspension.camber_per_roll_rear_rad_per_rad": 1.5})
    v1 = fsae.replace(**{"wheels.rolling_resistance_arm_m": 0.0, "steering.mode": "single"})
    d_lin = LinearModel.from_vehicle(v2, 15.0).beta_per_delta - LinearModel.from_vehicle(v1, 15.0).beta_per_delta
    d_nl = _gains(v2)[0] - _gains(v1)[0]
    assert abs(d_lin) > 1e-3
    assert d_nl == pytest.approx(d_lin, rel=0.05)


def test_steady_load_transfer_agrees_with_the_linear_model(fsae):
    """Both models split the lateral load transfer between the axles from the same free body
    (docs/model.md E10b-E10c): at a small steer their steady transfer per axle agrees (the
    run without rolling resistance, where the gains agree to 0.5 %)."""
    v = fsae.replace(**{"wheels.rolling_resistance_arm_m": 0.0, "steering.mode": "single"})
    lin = LinearModel.from_vehicle(v, 15.0)
    f = simulate(v, "equal-torque", step(DELTA, speed_mps=15.0, duration_s=8.0))
    d_front = (f["fz_fr_N"][-1] - f["fz_fl_N"][-1]) / 2 / DELTA
    d_rear = (f["fz_rr_N"][-1] - f["fz_rl_N"][-1]) / 2 / DELTA
    lin_front, lin_rear = lin.load_transfer_per_delta
    assert d_front == pytest.approx(lin_front, rel=0.01)
    assert d_rear == pytest.approx(lin_rear, rel=0.01)


@functools.cache
def _full_gains(speed_mps, delta):
    """(side slip, yaw rate) per rad of steer of the full fsae-ev after a ``delta`` step."""
    from evdiff.parameters.vehicle import load_vehicle

    f = simulate(load_vehicle("fsae-ev"), "equal-torque", step(delta, speed_mps=speed_mps, duration_s=8.0)).final()
    assert abs(f["vx_mps"] - speed_mps) < 1e-3
    return f["side_slip_rad"] / delta, f["yaw_rate_radps"] / delta


@pytest.mark.parametrize("speed_mps, delta", [(15.0, 0.005), (25.0, 0.002)])
def test_full_model_agrees_with_linear_to_a_tenth_of_a_percent(fsae, speed_mps, delta):
    """The full nonlinear car (rolling resistance, Ackermann steer) against the linear model
    with the rolling-resistance yaw moment under load transfer (E15a) and the steered
    fronts' drag (E15b). Without E15a the linear yaw-rate gain was 0.46 % (15 m/s) and 1.6 %
    (25 m/s) above the nonlinear one; E15b was a further 0.035 % at every speed
    (a N_f / (R Calpha_f)). What remains grows with the steer squared (found -0.405, -0.101,
    -0.025 % at 25 m/s and 5, 2.5, 1.25 mrad): the tyre's curvature and its load sensitivity
    under the transfer. So the test steers to the same small lateral acceleration, ~0.8 m/s^2,
    at both speeds (found -0.020 % at 15 m/s, -0.065 % at 25 m/s), and then removes that
    second-order part with the run at twice the steer (Richardson): the slope at zero steer,
    which the linear model must match to 0.01 % in side slip and yaw rate (found < 0.001 %)."""
    lin = LinearModel.from_vehicle(fsae, speed_mps)
    beta, r = _full_gains(speed_mps, delta)
    assert r == pytest.approx(lin.yaw_rate_per_delta, rel=1e-3)
    beta2, r2 = _full_gains(speed_mps, 2.0 * delta)
    assert abs(r2 / lin.yaw_rate_per_delta - 1) > 2.0 * abs(r / lin.yaw_rate_per_delta - 1)  # it is second order
    assert (4.0 * r - r2) / 3.0 == pytest.approx(lin.yaw_rate_per_delta, rel=1e-4)
    assert (4.0 * beta - beta2) / 3.0 == pytest.approx(lin.beta_per_delta, rel=1e-4)


def test_linear_and_nonlinear_agree_with_the_inertial_coupling(fsae):
    """With the rolling sprung mass coupled to the lateral and yaw equations (docs/model.md
    E2c) the linear model's mass matrix (docs/linear-model.md section 5) follows the
    nonlinear one: right after a 0.005 rad step the roll acceleration agrees to 1 % (found
    0.14 %; the uncoupled linear model is 14 % off, the roll then being driven by the tyre
    forces alone), and the side slip over the next 0.3 s to 3 % of its peak (found 1.8 %,
    uncoupled 7 %). The steady state is the same with and without the coupling."""
    from scipy.signal import cont2discrete

    v = fsae.replace(**{"wheels.rolling_resistance_arm_m": 0.0, "steering.mode": "single",
                        "chassis.roll_coupling": "inertial"})
    sol = simulate(v, "equal-torque", step(DELTA, speed_mps=15.0, duration_s=1.4))
    k0 = int(sol["steer_rad"].argmax())  # the first sample of the step
    n = 300
    beta = (sol["vy_mps"] / sol["vx_mps"])[k0:k0 + n + 1]
    errors = {}
    for coupled in (True, False):
        lin = LinearModel.from_vehicle(v, 15.0, inertial_coupling=coupled)
        a, b, c, d = lin.state_space()
        assert -(np.linalg.solve(a, b[:, 0]))[0] == pytest.approx(lin.beta_per_delta, rel=1e-9)
        ad, bd, *_ = cont2discrete((a, b, c, d), sol.meta["sample_time_s"], method="zoh")
        x, path = np.zeros(4), [0.0]
        for _ in range(n):
            x = ad @ x + bd[:, 0] * DELTA
            path.append(x[0])
        errors[coupled] = (b[3, 0] * DELTA / sol["roll_acceleration_radps2"][k0] - 1.0,
                           np.max(np.abs(np.array(path) - beta)) / np.max(np.abs(beta)))
    assert abs(errors[True][0]) < 0.01 and abs(errors[False][0]) > 0.1
    assert errors[True][1] < 0.03 < errors[False][1]
