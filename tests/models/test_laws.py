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
    moment on)."""
    c = car.chassis
    ay, phi = sol["ay_mps2"][k], sol["roll_rad"][k]
    grav = c.sprung_mass_kg * G * V.sprung_height_above_roll_axis(car) * np.sin(phi)
    return c.mass_kg * ay * c.cg_height_m + (grav if car.suspension.gravity_roll_moment else 0.0)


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
