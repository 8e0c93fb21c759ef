"""The straight-running start (vehicle.straight_running_state, its slip Newton compiled) is a
fixed point of the model, with and without the inertial roll coupling (each its own compiled
plant)."""

import numpy as np
import pytest

from evdiff.models import layout as L
from evdiff.models import vehicle as V
from evdiff.parameters.vehicle import load_vehicle


@pytest.mark.parametrize("coupling", ["none", "inertial"])
def test_straight_running_is_a_fixed_point(coupling):
    """docs/model.md section 3.11: at the trimmed start every force and moment balances, so
    nothing changes: sum Fx = 0 (dvx/dt = 0), each wheel's drive, tyre and rolling-resistance
    torques cancel (dw/dt = 0) and nothing yaws or rolls. Fails if the compiled Newton misses
    the tyre's slip, or if plant_for hands an inertially coupled car a plant whose E2c terms
    do not vanish at zero roll (S = 0, no roll rate)."""
    car = load_vehicle("fsae-ev").replace(**{"chassis.roll_coupling": coupling})
    tyre = car.magic_formula()
    vp, tp = V.pack_vehicle(car, tyre), V.tyre_params(tyre)
    x = V.straight_running_state(car, 15.0)
    u, aux, dx = np.zeros(L.N_INPUT), np.zeros(L.N_AUX), np.zeros(L.N_STATE)
    V.apply_driver(u, vp, np.zeros(L.DRIVER.size))
    for m, torque in V.drive_trim(car).items():  # the motors apply what they are commanded (no lag)
        u[L.INPUT[f"torque_cmd_{m}_Nm"]] = torque
    V.rhs_for(car)(x, u, vp, tp, V.UNIFORM_ROAD, dx, aux)
    assert np.min(np.abs(aux[L.A_FX:L.A_FX + 4])) > 1.0  # rolling resistance: each tyre pushes or pulls
    assert abs(dx[L.S_VX]) < 1e-9
    assert np.max(np.abs(dx[L.S_W1:L.S_W1 + 4])) < 1e-6  # rad/s^2
    assert max(abs(dx[L.S_R]), abs(dx[L.S_P]), abs(dx[L.S_VY])) < 1e-9
