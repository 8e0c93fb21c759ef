"""The torque-vectoring tail (hand-over speed and width, |dT| limit, front share) is one
declaration (controllers/yaw_moment.py) that every torque-vectoring kernel reads from its
own block: each kernel must bound its torque difference by its own section's limit and
hand over by its own section's speed. One kernel step each, no simulation."""

from __future__ import annotations

import pytest

from evdiff.controllers import Measurement, make_controller
from evdiff.models.layout import MEASUREMENT

LIMIT_NM = 20.0  # far below what a 0.05 rad side slip at 15 m/s asks of each controller


def _difference(controller, vehicle, vx: float) -> float:
    """T_rr - T_rl of the first step at speed ``vx`` with a side slip and a steer on."""
    w = vx / vehicle.wheels.radius_m
    controller.reset(vehicle=vehicle, sample_time_s=1e-3, trim_torque_Nm=5.0)
    meas = MEASUREMENT.pack({**dict.fromkeys(MEASUREMENT.names, 0.0), "vx_mps": vx, "vx_target_mps": vx,
                             "wheel_speed_rr_radps": w, "wheel_speed_rl_radps": w,
                             "wheel_speed_fr_radps": w, "wheel_speed_fl_radps": w,
                             "side_slip_rad": 0.05, "steer_rad": 0.05})
    cmd = controller.step(Measurement(meas))
    return cmd["torque_rr_Nm"] - cmd["torque_rl_Nm"]


@pytest.mark.parametrize("name, section", [
    ("side-slip-pid", "side_slip"), ("lqr", "lqr"), ("yaw-rate-smc", "yaw_reference")])
def test_each_kernel_reads_its_own_tail(fsae, name, section):
    """At 15 m/s the difference is the section's |dT| limit exactly (rear-wheel drive:
    T_R - T_L = dT); below its hand-over speed, or with the hand-over raised above 15 m/s,
    it is 0 (an open differential)."""
    limited = make_controller(name, **{f"{section}.max_torque_difference_Nm": LIMIT_NM})
    assert abs(_difference(limited, fsae, 15.0)) == pytest.approx(LIMIT_NM, rel=1e-9)
    assert _difference(limited, fsae, 3.0) == 0.0  # default hand-over: 5 m/s
    off = make_controller(name, **{f"{section}.max_torque_difference_Nm": LIMIT_NM,
                                   f"{section}.handover_speed_mps": 16.0})
    assert _difference(off, fsae, 15.0) == 0.0
