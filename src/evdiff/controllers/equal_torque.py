"""Equal torque (an open differential): every driven wheel gets the speed unit's torque.
It drives any layout; on a car with an axle motor its differential does the sharing."""

from __future__ import annotations

from evdiff._jit import njit
from evdiff.controllers import slip_limit, speed
from evdiff.controllers.base import COMMON, COMMON_STATE, K_FIRST, P_TS, BuiltinController
from evdiff.controllers.split import split
from evdiff.layout import Layout

PARAMS = Layout.join("equal-torque parameters", [
    ("", COMMON), (speed.SECTION, speed.PARAMS), (slip_limit.SECTION, slip_limit.PARAMS)])
P_SPEED, P_SLIP = PARAMS.offset(speed.SECTION), PARAMS.offset(slip_limit.SECTION)

STATE = Layout.join("equal-torque state", [("", COMMON_STATE), (speed.SECTION, speed.STATE)])
S_SPEED = STATE.offset(speed.SECTION)


@njit
def step(cp, cs, vp, meas, cmd):
    """T_base to every driven wheel (an axle motor: 2 T_base, which its differential shares)."""
    t_base = speed.base_torque(cp, P_SPEED, cs, S_SPEED, cs[K_FIRST] != 0.0, cp[P_TS], vp, meas)
    split(vp, meas, t_base, 0.0, 0.0, cmd)
    slip_limit.apply(cp, P_SLIP, vp, meas, cmd)
    cs[K_FIRST] = 0.0


class EqualTorque(BuiltinController):
    """Open differential: every driven wheel gets the speed unit's torque."""

    name = "equal-torque"
    PARAMS, STATE = PARAMS, STATE
    SECTIONS = {speed.SECTION: speed.SpeedUnit, slip_limit.SECTION: slip_limit.SlipLimit}
    kernel = staticmethod(step)

    def initial_state(self, trim_torque_Nm):
        return speed.initial_state(speed.SECTION, self.cp[P_SPEED + speed.KI], trim_torque_Nm)
