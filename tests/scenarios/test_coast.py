"""Coasting (a scenario's ``coast_from_s``): from that time the driver's foot is off the
throttle, the speed unit asks no drive torque and torque vectoring keeps only its torque
difference. Checked against the car's own rolling resistance (the model has no drag), on
the motor commands of equal torque, Ackermann and the side-slip PID, at the end of a long
coast, and on bad input."""

import math

import numpy as np
import pytest

from evdiff.drivers import open_loop
from evdiff.errors import ScenarioError
from evdiff.scenarios import Scenario, scenario_from_dict, step
from evdiff.simulation import Simulation

G = 9.80665


def test_coasting_car_slows_at_the_rate_its_rolling_resistance_gives(fsae):
    """Straight, equal torque, released at 0.5 s. With no drive torque each wheel obeys
    J_i dw/dt = -Fx_i R - a N_i (E19) and the body m dv/dt = sum Fx (E2; no drag in the
    model); with the wheels rolling (dw/dt = dv/dt / R) and sum N = m g that is
    dv/dt = -a m g / (R (m + sum J / R^2)): 0.1235 m/s^2 for fsae-ev. The drive commands
    are exactly zero from the release on and the trim torque before it."""
    sol = Simulation(fsae, "equal-torque", step(0.0, speed_mps=15.0, onset_s=0.5, duration_s=3.0,
                                                coast_from_s=0.5)).solve()
    assert sol.stable
    w, c = fsae.wheels, fsae.chassis
    inertia = 2.0 * w.spin_inertia_front_kgm2 + 2.0 * w.spin_inertia_rear_kgm2
    law = -w.rolling_resistance_arm_m * c.mass_kg * G / (w.radius_m * (c.mass_kg + inertia / w.radius_m ** 2))
    t = sol.t
    settled = (t > 1.0) & (t < 3.0)   # after the motors' torque lag and the wheels' slip have settled
    slope = np.polyfit(t[settled], sol["vx_mps"][settled], 1)[0]
    assert slope == pytest.approx(law, rel=0.01)
    for m in fsae.powertrain.motor_names:
        cmd = sol[f"torque_cmd_{m}_Nm"]
        assert np.all(cmd[t >= 0.5] == 0.0)
        assert np.all(cmd[t < 0.5] > 0.0)   # held the speed against rolling resistance before


@pytest.mark.parametrize("controller", ["side-slip-pid", "ackermann"])
def test_torque_vectoring_keeps_only_its_difference_while_coasting(fsae, controller):
    """A 0.1 rad step at 15 m/s coasting from the step on: the side-slip PID's two rear
    motors sum to zero (no drive) while their difference yaws the car (it is not zero);
    Ackermann, whose wheel loops are its drive, gives nothing, as while the driver brakes."""
    sol = Simulation(fsae, controller, step(0.1, speed_mps=15.0, coast_from_s=1.0, duration_s=3.0)).solve()
    assert sol.stable
    on = sol.t >= 1.0
    rr, rl = sol["torque_cmd_rr_Nm"][on], sol["torque_cmd_rl_Nm"][on]
    if controller == "ackermann":
        assert np.all(rr == 0.0) and np.all(rl == 0.0)
    else:
        assert np.max(np.abs(rr + rl)) < 1e-9
        assert np.max(np.abs(rr - rl)) > 5.0    # N m: the PID's yaw moment
    assert sol["vx_mps"][-1] < 15.0 - 0.1235 * 2.0   # at least what rolling resistance takes


def test_a_long_coast_ends_stopped_not_in_a_speed_collapse(fsae):
    """From 3 m/s a coasting car falls below half its target speed (~12 s) and then below
    the model's 1 m/s (~16 s): the driver let it roll out, so the run ends 'stopped' and
    stable, never 'speed collapse'."""
    sol = Simulation(fsae, "equal-torque", step(0.0, speed_mps=3.0, onset_s=0.1, coast_from_s=0.1,
                                                duration_s=30.0)).solve()
    assert sol.stable and sol.cause == "stopped"
    assert sol.t[-1] < 29.0 and sol["vx_mps"][-1] < 1.0


@pytest.mark.parametrize("value, problem", [(float("nan"), "finite"), (-0.5, "greater than or equal to 0"),
                                            (1e5, "less than or equal to 3600")])
def test_bad_coast_from_s_is_one_error_naming_the_field(value, problem):
    """A coast time that is not a finite number in [0, 3600] s is one ScenarioError naming
    the file (origin) and the field, with the bound."""
    with pytest.raises(ScenarioError, match=rf"my\.yaml.*coast_from_s.*{problem}"):
        scenario_from_dict({"kind": "step", "amplitude_rad": 0.1, "coast_from_s": value}, origin="my.yaml")


def test_a_driver_that_cannot_coast_refuses_coast_from_s(monkeypatch):
    """A driver without the ability to release the throttle refuses a coasting scenario by
    name, rather than holding the speed silently."""
    monkeypatch.setattr(open_loop, "COASTS", False)
    with pytest.raises(ValueError, match="coast_from_s.*open-loop.*cannot release"):
        Scenario(kind="step", amplitude_rad=0.1, coast_from_s=1.0)
    assert math.isfinite(Scenario(kind="step", amplitude_rad=0.1).speed_mps)   # without it: accepted
