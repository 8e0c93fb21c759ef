"""Electronic differentials: the controller interface and the built-in methods (one module
each, listed in :mod:`evdiff.controllers.registry`)."""

from evdiff.controllers.ackermann import Ackermann
from evdiff.controllers.base import BuiltinController, Measurement
from evdiff.controllers.equal_torque import EqualTorque
from evdiff.controllers.registry import make_controller, names, register
from evdiff.controllers.side_slip_pid import SideSlipPID

__all__ = ["Ackermann", "BuiltinController", "EqualTorque", "Measurement", "SideSlipPID",
           "make_controller", "names", "register"]
