"""Electronic differentials: the controller interface and the built-in methods."""

from evdiff.controllers.controller import (
    BUILTIN, Ackermann, BuiltinController, EqualTorque, Measurement, SideSlipPID, make_controller,
)

__all__ = ["BUILTIN", "Ackermann", "BuiltinController", "EqualTorque", "Measurement", "SideSlipPID", "make_controller"]
