"""LinearModel.to_control(): the linear model as a python-control StateSpace agrees with
the model's own steady state, eigenvalues and names (issue: the python-control export)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from evdiff.models.linear import LinearModel


@pytest.mark.parametrize("speed_mps", [8.0, 15.0, 30.0])
def test_dc_gain_is_the_steady_state(fsae, speed_mps):
    """The static gain of the exported system must be E17/E31 (and the roll gains), with the
    torque-difference column per N m (dT = R dFx), and ay = vx r in a steady turn."""
    lin = LinearModel.from_vehicle(fsae, speed_mps)
    g = control.dcgain(lin.to_control())
    R = lin.wheel_radius_m
    np.testing.assert_allclose(g[0], [lin.beta_per_delta, lin.beta_per_dFx / R], rtol=1e-9)
    np.testing.assert_allclose(g[1], [lin.yaw_rate_per_delta, lin.yaw_rate_per_dFx / R], rtol=1e-9)
    np.testing.assert_allclose(g[2], [lin.roll_per_delta, lin.roll_per_dFx / R], rtol=1e-9)
    np.testing.assert_allclose(g[3], [speed_mps * lin.yaw_rate_per_delta, speed_mps * lin.yaw_rate_per_dFx / R],
                               rtol=1e-8)


def test_poles_are_the_eigenvalues(fsae):
    """The StateSpace's poles are the model's eigenvalues (the same A)."""
    lin = LinearModel.from_vehicle(fsae, 15.0)
    poles = np.sort_complex(np.asarray(lin.to_control().poles(), dtype=complex))
    np.testing.assert_allclose(poles, np.sort_complex(lin.eigenvalues), rtol=1e-9)


def test_signal_names(fsae):
    """Named signals, so a user can connect the system by name (and not swap inputs)."""
    s = LinearModel.from_vehicle(fsae, 15.0).to_control()
    assert s.state_labels == ["side_slip_rad", "yaw_rate_radps", "roll_rad", "roll_rate_radps"]
    assert s.input_labels == ["steer_rad", "torque_difference_Nm"]
    assert s.output_labels == ["side_slip_rad", "yaw_rate_radps", "roll_rad", "lateral_acceleration_mps2"]
