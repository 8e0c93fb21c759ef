"""Laws the vehicle model must satisfy whatever its internals, checked from its own logged
outputs and the vehicle's parameters (docs/model.md section 3.5, 3.11)."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.models import vehicle as V
from evdiff.scenarios import step
from evdiff.simulation import simulate

G = V.G


def overturning_moment(car, sol, k=-1):
    """The roll moment about the ground line that the whole car's wheel loads must balance at
    sample ``k`` (docs/model.md E10e): every mass's inertial force at its height, m ay h,
    plus the sprung weight moved sideways by roll, m_s g h_s sin(phi) (with the gravity roll
    moment on), plus the rate of change of the spinning wheels' angular momentum as the car
    yaws, r sum J w (gyroscopic)."""
    c, w = car.chassis, car.wheels
    ay, phi = sol["ay_mps2"][k], sol["roll_rad"][k]
    grav = c.sprung_mass_kg * G * V.sprung_height_above_roll_axis(car) * np.sin(phi)
    gyro = sol["yaw_rate_radps"][k] * (
        w.spin_inertia_front_kgm2 * (sol["wheel_speed_fl_radps"][k] + sol["wheel_speed_fr_radps"][k])
        + w.spin_inertia_rear_kgm2 * (sol["wheel_speed_rl_radps"][k] + sol["wheel_speed_rr_radps"][k]))
    return c.mass_kg * ay * c.cg_height_m + (grav if car.suspension.gravity_roll_moment else 0.0) + gyro


def transfer_moment(car, sol, k=-1):
    """sum over axles of (Fz_outer - Fz_inner) d / 2, in a left turn (the right wheels outer)."""
    c = car.chassis
    return ((sol["fz_fr_N"][k] - sol["fz_fl_N"][k]) * c.track_front_m / 2
            + (sol["fz_rr_N"][k] - sol["fz_rl_N"][k]) * c.track_rear_m / 2)


@pytest.mark.parametrize("roll_centres_m", [(0.0, 0.0), None, (0.10, 0.12)])
def test_lateral_load_transfer_balances_the_overturning_moment(fsae, roll_centres_m):
    """Moment balance of the whole car about the ground line in a steady turn: the loads'
    moment equals the overturning moment of all masses, whatever the roll-centre heights (the
    old form, roll lever h - e on the whole tyre force plus m_u ay h_u, counted the unsprung
    masses twice: +6 % to +12.5 %)."""
    car = fsae
    if roll_centres_m is not None:
        car = fsae.replace(**{"suspension.roll_centre_height_front_m": roll_centres_m[0],
                              "suspension.roll_centre_height_rear_m": roll_centres_m[1]})
    sol = simulate(car, "equal-torque", step(0.05, speed_mps=15.0, duration_s=5.0))
    assert sol.stable
    m_over = overturning_moment(car, sol)
    assert m_over > 500.0  # a real turn: ~1 g
    assert transfer_moment(car, sol) == pytest.approx(m_over, rel=0.01)


def _load_sum_error(car, sol):
    fz = sum(sol[f"fz_{w}_N"] for w in ("fl", "fr", "rr", "rl"))
    return np.max(np.abs(fz / (car.chassis.mass_kg * G) - 1.0))


def test_lifted_wheel_keeps_vertical_equilibrium(fsae, run):
    """Sum Fz = m g at every logged instant even while a wheel is off the ground (E10f): the
    transfer the lifting axle cannot carry goes to the other axle, instead of the lifted
    wheel's negative load being dropped (+122 N, +3.9 % of m g, in this run before)."""
    sol = run("side-slip-pid", "step-0.12")
    assert np.count_nonzero(sol["fz_fl_N"] == 0.0) > 100  # the inner front wheel does lift here
    assert _load_sum_error(fsae, sol) < 1e-9


@pytest.mark.parametrize("name", ["fsae-ev", "fsae-ev-fwd", "fsae-ev-awd", "fsae-ev-lsd"])
def test_loads_sum_to_the_weight_on_every_layout(name):
    """Vertical equilibrium (no heave in the model) on every drive layout in the paper's
    hardest step, whatever the drive does to the longitudinal transfer."""
    from evdiff.parameters.vehicle import load_vehicle

    car = load_vehicle(name)
    sol = simulate(car, "equal-torque", "step-0.12")
    assert _load_sum_error(car, sol) < 1e-9


@pytest.mark.parametrize("name", ["fsae-ev", "fsae-ev-fwd", "fsae-ev-awd", "fsae-ev-lsd"])
def test_trimmed_straight_run_is_a_fixed_point(name):
    """The initial state is straight running in equilibrium (docs/model.md section 3.11):
    the drive balances the rolling resistance of all four wheels and every wheel sits at the
    slip its tyre needs, so vx holds (before, only the driven wheels' resistance was
    trimmed and vx dipped 8 mm/s)."""
    from evdiff.parameters.vehicle import load_vehicle

    sol = simulate(load_vehicle(name), "equal-torque", step(0.0, speed_mps=15.0, duration_s=2.0))
    assert np.max(np.abs(sol["vx_mps"] - 15.0)) < 1e-4


def test_longitudinal_transfer_includes_the_wheels_spin_up(fsae):
    """Pitch balance about the ground while the car speeds up: the load moved to the rear
    axle times l equals m ax h plus the rate of change of the wheels' spin angular momentum,
    sum J dw/dt (docs/model.md E10a; +7 % of the transfer for fsae-ev, the body term alone
    would miss it)."""
    from evdiff.scenarios import Scenario

    sc = Scenario(kind="step", amplitude_rad=0.0, speed_mps=15.0, duration_s=3.0,
                  speed_profile={"times_s": [0.0, 1.0, 3.0], "speed_mps": [15.0, 15.0, 21.0]})
    sol = simulate(fsae, "equal-torque", sc)
    c, w = fsae.chassis, fsae.wheels
    k = np.searchsorted(sol.t, 2.5)
    wdot = {n: np.gradient(sol[f"wheel_speed_{n}_radps"], sol.t)[k] for n in ("fl", "fr", "rr", "rl")}
    spin = w.spin_inertia_front_kgm2 * (wdot["fl"] + wdot["fr"]) + w.spin_inertia_rear_kgm2 * (wdot["rl"] + wdot["rr"])
    rear = sol["fz_rr_N"][k] + sol["fz_rl_N"][k] - c.mass_kg * G * c.lf_m / c.wheelbase_m
    body = c.mass_kg * sol["ax_mps2"][k] * c.cg_height_m
    assert body > 200.0  # ~1.5 m/s^2
    assert rear * c.wheelbase_m == pytest.approx(body + spin, rel=0.01)
