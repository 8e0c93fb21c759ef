"""Physics of the nonlinear model (E2-E10, E19) in open and closed loop: checks that
would fail if a sign, a lever arm or a frame were wrong."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.controllers import EqualTorque
from evdiff.models import layout as L
from evdiff.models import vehicle as V
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import Scenario, step
from evdiff.simulation import Simulation


def _solve(vehicle, scenario, controller=None, **kw):
    return Simulation(vehicle, controller or EqualTorque(), scenario, **kw).solve()


def test_straight_running_stays_straight(fsae):
    sol = _solve(fsae, step(0.0, duration_s=3.0))
    assert sol.stable
    for name in ("vy_mps", "yaw_rate_radps", "roll_rad", "roll_rate_radps", "y_m"):
        assert np.max(np.abs(sol[name])) < 1e-9, name
    assert np.max(np.abs(sol["torque_rr_Nm"] - sol["torque_rl_Nm"])) == 0.0
    assert abs(sol["vx_mps"][-1] - 15.0) < 1e-3


def test_steering_left_turns_left_and_loads_the_right_wheels(fsae):
    sol = _solve(fsae, step(0.03, duration_s=3.0))
    i = -1
    assert sol["yaw_rate_radps"][i] > 0 and sol["ay_mps2"][i] > 0
    assert sol["roll_rad"][i] > 0  # right side down: rolls to the outside
    assert sol["fz_fr_N"][i] > sol["fz_fl_N"][i] and sol["fz_rr_N"][i] > sol["fz_rl_N"][i]
    # total load is the weight
    total = sum(sol[f"fz_{w}_N"][i] for w in ("fl", "fr", "rr", "rl"))
    assert total == pytest.approx(fsae.chassis.mass_kg * V.G, rel=1e-9)


def test_negative_steer_mirrors_positive(fsae):
    a = _solve(fsae, step(0.06, duration_s=3.0))
    b = _solve(fsae, step(-0.06, duration_s=3.0))
    for name in ("side_slip_rad", "yaw_rate_radps", "roll_rad", "vy_mps", "y_m"):
        np.testing.assert_allclose(b[name], -a[name], atol=1e-10, err_msg=name)
    np.testing.assert_allclose(b["vx_mps"], a["vx_mps"], atol=1e-10)
    np.testing.assert_allclose(b["wheel_speed_rl_radps"], a["wheel_speed_rr_radps"], atol=1e-9)
    np.testing.assert_allclose(b["fz_fl_N"], a["fz_fr_N"], atol=1e-7)


@pytest.mark.parametrize("method", ["rk2", "rk4"])
def test_halving_the_step_changes_side_slip_by_less_than_1e_4(fsae, method):
    sc = step(0.1, duration_s=4.0)
    coarse = _solve(fsae, sc, max_step_s=1e-3, method=method)
    fine = _solve(fsae, sc, max_step_s=5e-4, method=method)
    assert coarse.meta["compiled"] and fine.meta["compiled"]
    assert fine.rk_steps >= 2 * coarse.rk_steps - 10
    diff = np.max(np.abs(fine["side_slip_rad"] - coarse["side_slip_rad"]))
    assert diff < 1e-4
    assert np.max(np.abs(coarse["side_slip_rad"])) > 1e-3  # the trace is not trivially zero


def _free_rolling(vehicle, arm):
    """A coasting car, its front wheels free-rolling, held at 15 m/s: integrate the plant
    alone (Heun at 1 ms) with the speed fixed (no drive force, so the rears are free-rolling
    too)."""
    v = vehicle.replace(**{"wheels.rolling_resistance_arm_m": arm})
    tyre = v.magic_formula()
    vp, tp = V.pack_vehicle(v, tyre), tyre.params
    x = V.straight_running_state(v, 15.0)
    u, aux = np.zeros(L.N_INPUT), np.zeros(L.N_AUX)
    k1, k2 = np.zeros(L.N_STATE), np.zeros(L.N_STATE)
    rhs = V.rhs_for(v)
    V.apply_driver(u, vp, np.zeros(L.DRIVER.size))
    for _ in range(3000):
        x[L.S_VX] = 15.0  # constant speed
        rhs(x, u, vp, tp, V.UNIFORM_ROAD, k1, aux)
        rhs(x + 1e-3 * k1, u, vp, tp, V.UNIFORM_ROAD, k2, aux)
        x += 0.5e-3 * (k1 + k2)
    rhs(x, u, vp, tp, V.UNIFORM_ROAD, k1, aux)
    return v, tyre, aux


def test_free_rolling_wheel_has_no_slip(fsae):
    """The slip ratio uses the rolling radius R of E19 (wheels.radius_m): with the same R
    in E7 a free-rolling wheel carries no force and has zero slip."""
    _, _, aux = _free_rolling(fsae, arm=0.0)
    assert np.max(np.abs(aux[L.A_KAPPA:L.A_KAPPA + 4])) < 1e-4
    assert np.max(np.abs(aux[L.A_KAPPA:L.A_KAPPA + 4])) < 1e-9


def test_rolling_resistance_slip_is_what_E19_predicts(fsae):
    v, tyre, aux = _free_rolling(fsae, arm=0.003)
    for i in range(4):
        fz = aux[L.A_FZ + i]
        kx = float(tyre.slip_stiffness(fz))
        expected = -fz * 0.003 / (v.wheels.radius_m * kx)  # Fx R = -Fz a in steady state
        assert aux[L.A_KAPPA + i] == pytest.approx(expected, rel=2e-2)
        assert abs(aux[L.A_KAPPA + i]) > 1e-4  # the resistance is visible


def test_steady_turn_lateral_force_balances_centripetal(fsae):
    sol = _solve(fsae, step(0.05, duration_s=6.0))
    i = -1
    m = fsae.chassis.mass_kg
    centripetal = m * sol["vx_mps"][i] * sol["yaw_rate_radps"][i]
    summed = m * sol["ay_mps2"][i]  # ay is sum Fy / m (E3b)
    assert abs(sol["yaw_acceleration_radps2"][i]) < 1e-4
    assert summed == pytest.approx(centripetal, rel=1e-4)
    # and the summed lateral tyre force is rebuilt from the logged wheel forces
    fy_sum = 0.0
    for w in ("fl", "fr", "rr", "rl"):
        d = sol[f"steer_{w}_rad"][i]
        fy_sum += sol[f"fx_{w}_N"][i] * np.sin(d) + sol[f"fy_{w}_N"][i] * np.cos(d)
    assert fy_sum == pytest.approx(centripetal, rel=1e-4)


def test_motor_power_limit_holds(fsae):
    sol = _solve(fsae, Scenario(kind="step", amplitude_rad=0.0, speed_mps=20.0, duration_s=2.0),
                 controller=EqualTorque())
    # start at 20 m/s target 20: small torques; now force a big demand through the limit
    v = fsae
    tyre = v.magic_formula()
    vp = V.pack_vehicle(v, tyre)
    w = 100.0
    rr, motor = L.MOTORS.index("rr"), v.powertrain.motors.rr
    assert V.limit_torque(vp, rr, 1e4, w) == pytest.approx(motor.peak_power_W / w)
    assert V.limit_torque(vp, rr, -1e4, 1.0) == -motor.torque_cap_Nm
    assert sol.stable


def test_loss_of_stability_is_reported_not_raised():
    # the Ackermann differential spins the car on a low-grip road (0.3 x rig friction)
    from evdiff.controllers import Ackermann

    slippery = load_vehicle("fsae-ev", **{"tyre.road_friction_scale": 0.3})
    sol = _solve(slippery, step(0.12, speed_mps=20.0, duration_s=6.0), controller=Ackermann())
    assert not sol.stable
    assert sol.cause in ("side slip beyond limit", "spin", "speed collapse", "wheel lock", "wheel flare")
    assert 1.0 < sol.t_loss_s < 6.0
    assert np.all(np.isfinite(sol.log))
    m = sol.metrics()
    assert m["stable"] is False and m["t_loss_s"] == pytest.approx(sol.t_loss_s)
    assert all(np.isfinite(v) for v in m.values() if isinstance(v, float))


def test_integrator_refuses_below_its_valid_speed(fsae):
    """A Scenario refuses a target below MIN_SPEED_MPS; the plant still guards the floor
    for a car that gets there (the scenario built past its validation here)."""
    slow = Scenario(kind="step", amplitude_rad=0.0, duration_s=1.0).model_copy(update={"speed_mps": 0.8})
    sol = _solve(fsae, slow)
    assert not sol.stable and sol.cause == "speed collapse"
    assert np.all(np.isfinite(sol.log))


def test_substeps_grow_at_low_speed(fsae):
    fast = _solve(fsae, step(0.0, speed_mps=15.0, duration_s=0.5))
    slow = _solve(fsae, step(0.0, speed_mps=3.0, duration_s=0.5))
    assert fast.rk_steps == 500  # one step per 1-ms sample at 15 m/s
    assert slow.rk_steps > 2 * 500  # the stiff wheel modes force sub-steps
    assert slow.stable
