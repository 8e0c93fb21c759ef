"""The optional wheel-slip limiter (traction control and ABS on each rear motor; not in
the paper), which any built-in method applies after its own step."""

from __future__ import annotations

from pydantic import Field

from evdiff._jit import njit
from evdiff.controllers.base import Section
from evdiff.layout import Layout, Row
from evdiff.models.layout import C_RL, C_RR, M_R, M_VX, M_W3, M_W4, V_DR, V_RW


class SlipLimit(Section):
    """Optional wheel-slip limiter on both rear motors, for every method (not in the paper).

    Each sample, the slip ratio of a driven wheel is measured from its speed and its
    wheel-centre speed vx -/+ (dr/2) r; when a torque pushes the slip beyond
    ``slip_ratio`` (driving) or below ``-slip_ratio`` (braking), the torque fades
    linearly to zero over the next ``fade_width`` of slip."""

    enabled: bool = Field(default=False, description="off: the paper's controllers have no slip limit")
    slip_ratio: float = Field(default=0.1, gt=0, lt=1, description="|slip| where the fade starts")
    fade_width: float = Field(default=0.05, gt=0, lt=1, description="slip over which the torque fades to 0")


SECTION = "slip_limit"

PARAMS = Layout("wheel-slip limiter", [
    Row("enabled", "flag", "1: the limiter acts"),
    Row("slip_ratio", "-", "|slip| where the fade starts"),
    Row("fade_width", "-", "slip over which the torque fades to zero"),
])
ON, KAPPA, WIDTH = PARAMS["enabled"], PARAMS["slip_ratio"], PARAMS["fade_width"]


@njit(inline="always")
def _fade(cp, p0, rw, torque, omega, v_wheel):
    """Factor in [0, 1] on a wheel's torque from its measured slip."""
    kappa = (rw * omega - v_wheel) / max(abs(v_wheel), 1.0)
    push = kappa if torque > 0.0 else -kappa  # slip in the direction the torque drives it
    return min(max(1.0 - (push - cp[p0 + KAPPA]) / cp[p0 + WIDTH], 0.0), 1.0)


@njit(inline="always")
def apply(cp, p0, vp, meas, cmd):
    """If on, fade each rear torque that drives its wheel's slip beyond the limit.
    Wheel-centre speeds of the rear wheels: vx -/+ (dr/2) r (left, right)."""
    if cp[p0 + ON] == 0.0:
        return
    half = 0.5 * vp[V_DR] * meas[M_R]
    rw = vp[V_RW]
    cmd[C_RL] *= _fade(cp, p0, rw, cmd[C_RL], meas[M_W4], meas[M_VX] - half)
    cmd[C_RR] *= _fade(cp, p0, rw, cmd[C_RR], meas[M_W3], meas[M_VX] + half)
