"""Drive layouts as data: laws the differentials, the motors and the brakes obey whatever the
controller, checked from the runs' own logs."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.errors import VehicleFileError
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import Scenario, step
from evdiff.simulation import Simulation

# a turn taken while accelerating hard: the inner wheel unloads and the two rear wheels want
# different speeds and different torques, which is where differentials differ
POWER_TURN = Scenario(kind="step", amplitude_rad=0.08, onset_s=0.3, speed_mps=12.0, duration_s=3.0,
                      speed_profile={"times_s": [0.0, 1.0, 3.0], "speed_mps": [12.0, 12.0, 20.0]})


def _diff(kind, **extra):
    car = load_vehicle("fsae-ev-lsd")
    data = car.model_dump()
    data["powertrain"]["differentials"]["rear"] = {"type": kind, **extra}
    from evdiff.parameters.vehicle import validate_vehicle

    return validate_vehicle(data, origin=f"fsae-ev-lsd with an {kind} differential")


def test_open_differential_gives_equal_torques_at_any_wheel_speeds():
    sol = Simulation(_diff("open"), "equal-torque", POWER_TURN).solve()
    assert sol.stable
    left, right = sol["drive_torque_rl_Nm"], sol["drive_torque_rr_Nm"]
    np.testing.assert_array_equal(left, right)
    np.testing.assert_array_equal(left + right, sol["torque_rear_Nm"])
    # while the wheels turn at clearly different speeds (the outer one faster)
    turning = sol.t > 1.0
    assert np.min((sol["wheel_speed_rr_radps"] - sol["wheel_speed_rl_radps"])[turning]) > 0.2


def test_locked_differential_gives_equal_wheel_speeds():
    """One spin equation for both wheels: equal speeds exactly, every step, while the torques
    split unequally (the spool passes torque to the wheel that grips)."""
    sol = Simulation(_diff("locked"), "equal-torque", POWER_TURN).solve()
    assert sol.stable and sol.rk_steps <= 3100  # no stiff coupling: ~one step per sample
    np.testing.assert_array_equal(sol["wheel_speed_rl_radps"], sol["wheel_speed_rr_radps"])
    transfer = sol["diff_rear_transfer_Nm"]
    assert np.max(np.abs(transfer)) > 50.0
    np.testing.assert_allclose(sol["drive_torque_rl_Nm"] + sol["drive_torque_rr_Nm"], sol["torque_rear_Nm"],
                               atol=1e-9)


def test_limited_slip_torque_bias_stays_within_its_clutch():
    car = load_vehicle("fsae-ev-lsd")
    diff = car.powertrain.differentials.rear
    sol = Simulation(car, "equal-torque", POWER_TURN).solve()
    assert sol.stable
    t_motor = sol["torque_rear_Nm"]
    left, right = sol["drive_torque_rl_Nm"], sol["drive_torque_rr_Nm"]
    capacity = diff.preload_Nm + diff.locking * np.abs(t_motor)
    # the torque difference between the wheels never exceeds what the clutch can hold ...
    assert np.all(np.abs(left - right) <= capacity + 1e-9)
    np.testing.assert_allclose(left + right, t_motor, atol=1e-9)
    stuck = sol["diff_rear_locked"] > 0.5
    slipping = ~stuck
    assert stuck.any() and slipping.any()  # the run visits both modes
    # ... stuck, the wheels turn alike; slipping, the clutch carries all it can
    np.testing.assert_array_equal(sol["wheel_speed_rl_radps"][stuck], sol["wheel_speed_rr_radps"][stuck])
    np.testing.assert_allclose(np.abs(left - right)[slipping], capacity[slipping], rtol=1e-12)
    # and it only takes energy out: the torque goes to the slower wheel (T dw <= 0)
    dissipated = sol["diff_rear_transfer_Nm"] * (sol["wheel_speed_rl_radps"] - sol["wheel_speed_rr_radps"])
    assert np.max(dissipated) <= 0.0 and np.min(dissipated) < -10.0  # W


def test_without_preload_the_torque_bias_ratio_bounds_the_wheel_torques():
    tbr = 2.5
    sol = Simulation(_diff("limited-slip", preload_Nm=0.0, torque_bias_ratio=tbr), "equal-torque", POWER_TURN).solve()
    left, right = sol["drive_torque_rl_Nm"], sol["drive_torque_rr_Nm"]
    driving = (left > 1.0) & (right > 1.0)
    ratio = np.maximum(left, right)[driving] / np.minimum(left, right)[driving]
    assert np.max(ratio) <= tbr * (1 + 1e-12) and np.max(ratio) > 0.99 * tbr  # reached, never beyond


def test_a_tbr_of_one_is_an_open_differential():
    a = Simulation(_diff("open"), "equal-torque", POWER_TURN).solve()
    b = Simulation(_diff("limited-slip", preload_Nm=0.0, torque_bias_ratio=1.0), "equal-torque", POWER_TURN).solve()
    np.testing.assert_allclose(b["yaw_rate_radps"], a["yaw_rate_radps"], atol=1e-9)


class FixedTorque:
    """The same total drive torque on any car, shared equally by its motors."""

    def __init__(self, total, start=0.5):
        self.total, self.start = total, start

    def reset(self, *, vehicle, sample_time_s, trim_torque_Nm):
        self.motors = vehicle.powertrain.motor_names

    def step(self, m):
        t = self.total / len(self.motors) if m.t_s > self.start else 0.0
        return {f"torque_{k}_Nm": t for k in self.motors}


def _friction_use(car, sol, wheels, sel):
    tyre = car.magic_formula()
    num = den = 0.0
    for w in wheels:
        fz = np.maximum(sol[f"fz_{w}_N"][sel], 1.0)
        mux, muy = tyre.peak_friction(fz)
        num = num + np.hypot(sol[f"fx_{w}_N"][sel] / mux, sol[f"fy_{w}_N"][sel] / muy)
        den = den + fz
    return num / den


def test_front_drive_loads_the_front_axle_rear_drive_the_rear_at_the_same_torque():
    """In a turn at the same drive torque, the driven axle's tyres do two jobs: front drive
    takes the front axle nearer its friction limit than rear drive does, rear drive the rear
    (the limit understeer of front drive, the power oversteer of rear drive); pushed on,
    front drive loses its unloaded inner front wheel first while rear drive still holds.
    (Below the limit front drive turns in a little more, through Fx sin(delta) of the steered
    driven wheels: see the closing remark in docs/model.md section 3.)"""
    sc = step(0.05, onset_s=0.3, speed_mps=10.0, duration_s=2.5)
    rwd, fwd = load_vehicle("fsae-ev"), load_vehicle("fsae-ev-fwd")
    a = Simulation(rwd, FixedTorque(300.0), sc).solve()
    b = Simulation(fwd, FixedTorque(300.0), sc).solve()
    assert a.stable and b.stable
    sel = a.t > 1.2
    assert np.all(_friction_use(fwd, b, ("fl", "fr"), sel) > _friction_use(rwd, a, ("fl", "fr"), sel))
    assert np.all(_friction_use(rwd, a, ("rl", "rr"), sel) > _friction_use(fwd, b, ("rl", "rr"), sel))
    harder_a = Simulation(rwd, FixedTorque(450.0), sc).solve()
    harder_b = Simulation(fwd, FixedTorque(450.0), sc).solve()
    assert harder_a.stable and harder_b.cause == "wheel flare"


def test_four_motors_vector_on_both_axles():
    sol = Simulation(load_vehicle("fsae-ev-awd"), "side-slip-pid", "step-0.1").solve()
    assert sol.stable and abs(sol.final()["side_slip_rad"]) < 2e-3
    steady = sol.t > 4.0
    front = np.mean((sol["torque_fr_Nm"] - sol["torque_fl_Nm"])[steady])
    rear = np.mean((sol["torque_rr_Nm"] - sol["torque_rl_Nm"])[steady])
    car = load_vehicle("fsae-ev-awd")
    # each axle makes half of the yaw moment: the front's difference scaled by dr / df
    assert front > 10.0 and front == pytest.approx(rear * car.chassis.track_rear_m / car.chassis.track_front_m,
                                                   rel=1e-6)


def test_controllers_refuse_a_layout_they_cannot_drive():
    lsd = load_vehicle("fsae-ev-lsd")
    with pytest.raises(ValueError, match="side-slip-pid .* motor per wheel .* fsae-ev-lsd"):
        Simulation(lsd, "side-slip-pid", "step-0.1")
    with pytest.raises(ValueError, match="ackermann .* differential"):
        Simulation(lsd, "ackermann", "step-0.1")


@pytest.mark.parametrize("change, message", [
    ({"motors": {}}, "no motor"),
    ({"motors": {"rear": {"peak_power_W": 6e4, "torque_cap_Nm": 1e3, "time_constant_s": 0, "regenerative": True}}},
     "differentials.rear"),
    ({"motors": {"rl": {"peak_power_W": 3e4, "torque_cap_Nm": 500, "time_constant_s": 0, "regenerative": True}}},
     "motor at rl only"),
    ({"differentials": {"front": {"type": "open"}}}, "no motor to drive it"),
    ({"differentials": {"rear": {"type": "limited-slip", "preload_Nm": 10}}}, "locking_coefficient or torque_bias_ratio"),
    ({"differentials": {"rear": {"type": "open", "preload_Nm": 10}}}, "limited-slip differential, not an open"),
])
def test_a_bad_layout_gets_one_clear_error(change, message):
    from evdiff.parameters.vehicle import validate_vehicle

    data = load_vehicle("fsae-ev").model_dump()
    data["powertrain"].update(change)
    with pytest.raises(VehicleFileError, match=message):
        validate_vehicle(data, origin="car.yaml")


def test_brake_bias_outside_0_1_is_refused():
    with pytest.raises(VehicleFileError, match="brakes.front_bias"):
        load_vehicle("fsae-ev", **{"brakes.front_bias": 1.2})


def test_the_paper_layout_may_still_be_written_flat():
    """The old powertrain section (one motor's values at its top) is the paper's layout."""
    from evdiff.parameters.vehicle import validate_vehicle

    data = load_vehicle("fsae-ev").model_dump()
    data["powertrain"] = {"peak_power_W": 30000.0, "torque_cap_Nm": 500.0, "time_constant_s": 0.0,
                          "regenerative": True}
    assert validate_vehicle(data).powertrain == load_vehicle("fsae-ev").powertrain


def test_an_awd_solution_has_a_torque_per_motor_and_a_brake_torque_per_wheel(tmp_path):
    import pandas as pd

    sol = Simulation(load_vehicle("fsae-ev-awd"), "equal-torque", step(0.05, duration_s=1.0)).solve()
    df = pd.read_parquet(sol.save(tmp_path / "awd.parquet"))
    for w in ("fl", "fr", "rr", "rl"):
        assert f"torque_{w}_Nm" in df and f"brake_torque_{w}_Nm" in df and f"power_{w}_W" in df
    assert "torque_rear_Nm" not in df  # a slot this car has no motor for is not listed
    paper = Simulation(load_vehicle("fsae-ev"), "equal-torque", step(0.05, duration_s=0.2)).solve()
    assert "torque_fl_Nm" not in paper.names and "torque_rr_Nm" in paper.names


@pytest.mark.parametrize("name", ["fsae-ev", "fsae-ev-fwd", "fsae-ev-awd", "fsae-ev-lsd"])
@pytest.mark.parametrize("braking", [False, True])
def test_the_state_rows_a_layout_leaves_out_are_neither_read_nor_changed(name, braking):
    """The loop integrates only a plant's ``integrated`` rows: that loses nothing only if
    the right-hand side never reads another row (poisoned with NaN, the outputs and the
    derivatives stay finite) and never gives one a non-zero derivative, in a turn with
    the wheels slipping, the motors at different torques and, if the run brakes, the brakes on."""
    from evdiff.models import vehicle as V
    from evdiff.models.layout import AUX, DRIVER, INPUT, STATE

    car = load_vehicle(name)
    plant = V.plant_for(car, braking=braking)
    tyre = car.magic_formula()
    vp, tp = V.pack_vehicle(car, tyre), V.tyre_params(tyre)
    x = V.straight_running_state(car, 15.0)
    x[STATE["vy_mps"]], x[STATE["yaw_rate_radps"]], x[STATE["roll_rad"]] = -0.3, 0.5, 0.02
    for i, w in enumerate(("fl", "fr", "rr", "rl")):
        x[STATE[f"wheel_speed_{w}_radps"]] *= 1.0 + 0.02 * (i - 1.5)
    if braking:
        for w in ("fl", "fr", "rr", "rl"):
            x[STATE[f"brake_torque_{w}_state_Nm"]] = 40.0
    kept = {STATE[n] for n in plant.integrated}
    left_out = [i for i in range(STATE.size) if i not in kept]
    assert left_out, "every layout has motor slots it lacks"
    u, drv = INPUT.zeros(), DRIVER.zeros()
    drv[DRIVER["steer_rad"]], drv[DRIVER["brake_demand"]] = 0.08, 0.5 if braking else 0.0
    plant.apply_driver(u, vp, drv)
    for k, m in enumerate(car.powertrain.motor_names):
        u[INPUT[f"torque_cmd_{m}_Nm"]] = 80.0 + 30.0 * k

    def evaluate(fill):
        # the left-out rows poisoned (NaN) or set to a value a mode flag reads as "on" (1)
        xf = x.copy()
        xf[left_out] = fill
        aux, dx = AUX.zeros(), np.full(STATE.size, np.nan)
        plant.outputs(xf, u, vp, tp, V.UNIFORM_ROAD, aux)
        plant.derivatives(xf, u, vp, tp, aux, dx)
        return aux, dx

    aux, dx = evaluate(np.nan)
    assert np.all(np.isfinite(aux)) and np.all(np.isfinite(dx[sorted(kept)]))
    aux1, dx1 = evaluate(1.0)
    assert np.array_equal(aux, aux1) and np.array_equal(dx[sorted(kept)], dx1[sorted(kept)])
    changed = [STATE.names[i] for i in left_out if np.isfinite(dx[i]) and dx[i] != 0.0]
    assert not changed
