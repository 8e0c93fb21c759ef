"""The mechanical baselines by name (evdiff.parameters.baselines): the derived car keeps the
original's drive power and torque, its differential obeys its law in a turn, the three
rank as the physics of a differential says in the paper's 0.1 rad step, and a name or a
car they cannot take is one clear error."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.errors import EvdiffInputError
from evdiff.parameters import baselines
from evdiff.parameters.vehicle import load_vehicle
from evdiff.simulation import Simulation


@pytest.fixture(scope="module")
def runs():
    """The paper's 0.1 rad step (step-0.1: 15 m/s, 5 s after the onset) with each baseline
    and with equal torque on the paper's two-motor car."""
    car = load_vehicle("fsae-ev")
    out = {}
    for name in (*baselines.names(), "equal-torque"):
        out[name] = Simulation(*baselines.resolve(car, name), "step-0.1").solve()
    return out


@pytest.mark.parametrize("preset", ["fsae-ev", "fsae-ev-awd"])
def test_a_baseline_keeps_the_axles_power_and_torque_and_the_rest_of_the_car(preset):
    """One axle motor in place of two wheel motors: its power and torque cap are the two
    motors' sums (the axle can give what it gave, only not split at will), and every value
    outside the powertrain is the original car's."""
    car = load_vehicle(preset)
    for name in baselines.names():
        new = baselines.baseline_vehicle(car, name)
        assert new.name == f"{preset}+{name}"
        for axle, (left, right) in {"front": ("fl", "fr"), "rear": ("rl", "rr")}.items():
            ml, mr = getattr(car.powertrain.motors, left), getattr(car.powertrain.motors, right)
            if ml is None:
                continue
            motor = getattr(new.powertrain.motors, axle)
            assert motor.peak_power_W == ml.peak_power_W + mr.peak_power_W
            assert motor.torque_cap_Nm == ml.torque_cap_Nm + mr.torque_cap_Nm
            assert getattr(new.powertrain.differentials, axle).type == baselines._DIFFERENTIALS[name]["type"]
        assert set(new.powertrain.driven_wheels()) == set(car.powertrain.driven_wheels())
        before, after = car.model_dump(), new.model_dump()
        for d in (before, after):
            for key in ("name", "source", "powertrain"):
                d.pop(key)
        assert before == after


def test_the_open_differential_shares_torque_equally_and_the_locked_one_speed(runs):
    """In the turn of the step an open differential gives both rear wheels the same torque
    while they turn at different speeds; a spool gives them one speed while their torques
    differ (it passes torque to the slower inner wheel: a yaw moment against the turn)."""
    turning = runs["open-differential"].t > 1.5
    open_, locked = runs["open-differential"], runs["locked-differential"]
    np.testing.assert_array_equal(open_["drive_torque_rl_Nm"], open_["drive_torque_rr_Nm"])
    assert np.min(np.abs(open_["wheel_speed_rr_radps"] - open_["wheel_speed_rl_radps"])[turning]) > 0.5
    np.testing.assert_array_equal(locked["wheel_speed_rl_radps"], locked["wheel_speed_rr_radps"])
    assert np.min(np.abs(locked["drive_torque_rl_Nm"] - locked["drive_torque_rr_Nm"])[turning]) > 50.0


def test_the_baselines_rank_as_their_locking_in_the_paper_step(runs):
    """Equal torque on two motors is an open differential: the same e_beta (the motor limits
    do not bind at 15 m/s). Locking the axle resists the turn: the spool's e_beta is 2.5-3.5
    times the open one's (the README's statement), and the limited-slip one, which locks
    only up to its clutch's torque, lies strictly in between."""
    e = {n: sol.metrics()["e_beta"] for n, sol in runs.items()}
    assert all(sol.stable for sol in runs.values())
    assert e["open-differential"] == pytest.approx(e["equal-torque"], rel=1e-6)
    assert 2.5 < e["locked-differential"] / e["open-differential"] < 3.5
    assert e["open-differential"] < e["limited-slip-differential"] < e["locked-differential"]


def test_names_aliases_and_resolve():
    """The aliases name the same cars; a controller that is not a baseline passes through
    resolve untouched (the controller registry judges it)."""
    car = load_vehicle("fsae-ev")
    for alias, full in baselines.ALIASES.items():
        assert baselines.is_baseline(alias) and baselines.canonical(alias) == full
        assert baselines.baseline_vehicle(car, alias) == baselines.baseline_vehicle(car, full)
    assert baselines.resolve(car, "open")[1] == "equal-torque"
    assert baselines.resolve(car, "side-slip-pid") == (car, "side-slip-pid")
    assert not baselines.is_baseline("equal-torque")


def test_a_bad_name_or_a_car_with_a_differential_is_one_clear_error():
    """An unknown baseline lists the names; a car whose driven axle already has a
    differential (fsae-ev-lsd) names it, instead of building a second one."""
    with pytest.raises(EvdiffInputError, match="'opn' is not a mechanical baseline.*open-differential"):
        baselines.baseline_vehicle(load_vehicle("fsae-ev"), "opn")
    with pytest.raises(EvdiffInputError, match="locked-differential on fsae-ev-lsd.*limited-slip differential on "
                                                "the rear axle"):
        baselines.resolve(load_vehicle("fsae-ev-lsd"), "spool")


def test_vehicles_and_results_holding_them_cross_process_boundaries():
    """The league and the sweeps hand results back from worker processes by pickle; a
    Solution's meta holds its Vehicle, whose controllers section is a model built at run
    time. A preset, a changed copy and a mechanical baseline must pickle and come back
    equal (before this, every league cell on the process pool was a PicklingError)."""
    import pickle

    from evdiff.parameters.baselines import baseline_vehicle
    from evdiff.parameters.vehicle import load_vehicle

    car = load_vehicle("fsae-ev")
    for v in (car, car.replace(**{"chassis.mass_kg": 300.0}), baseline_vehicle(car, "locked-differential")):
        back = pickle.loads(pickle.dumps(v))
        assert back == v and back.name == v.name
