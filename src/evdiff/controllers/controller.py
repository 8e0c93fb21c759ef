"""The controller interface and the three built-in electronic differentials.

Any object with these two methods is a controller (the Gymnasium-like contract)::

    reset(*, vehicle, sample_time_s, trim_torque_Nm) -> None
    step(measurement: Measurement) -> (torque_rl_Nm, torque_rr_Nm)

``step`` is called once per sample ``ts``; its torques are held until the next one and
limited by the motors. A user's Python controller runs through the simulator's Python
path; the built-ins below also run inside the compiled loop, through the same kernels.
"""

from __future__ import annotations

import functools

import numpy as np

from evdiff.controllers import kernels as K


class Measurement:
    """Read-only named view on the measurement vector handed to ``step``.

    Attributes (SI units): t_s, vx_mps, vy_mps, side_slip_rad, yaw_rate_radps,
    steer_rad, vx_target_mps, wheel_speed_{fl,fr,rr,rl}_radps, ax_mps2, ay_mps2,
    roll_rad, roll_rate_radps. ``.array`` is the underlying float64 vector.
    """

    __slots__ = ("array",)

    def __init__(self, array: np.ndarray):
        self.array = array

    def as_dict(self) -> dict:
        return {n: float(self.array[i]) for i, n in enumerate(K.MEAS_NAMES)}

    def __repr__(self) -> str:
        return "Measurement(" + ", ".join(f"{k}={v:.4g}" for k, v in self.as_dict().items()) + ")"


def _make_property(index: int):
    return property(lambda self: float(self.array[index]))


for _i, _n in enumerate(K.MEAS_NAMES):
    setattr(Measurement, _n, _make_property(_i))


class BuiltinController:
    """Common base of the built-in differentials: gains come from the vehicle file's
    ``controllers`` section unless given here (same names as in the file)."""

    kind: int = -1
    name: str = ""

    def __init__(self, **overrides):
        self.overrides = overrides
        self.cp: np.ndarray | None = None
        self._packed_for = None
        self.cs = np.zeros(K.N_CSTATE)
        self._out = np.zeros(2)

    # -- parameters ---------------------------------------------------------------
    def settings(self, vehicle) -> dict:
        """The controller settings in force for ``vehicle`` (file values + overrides)."""
        c = vehicle.controllers
        s = {
            "sample_time_s": c.sample_time_s,
            **{f"speed.{k}": v for k, v in c.speed.model_dump().items()},
            **{f"ackermann.{k}": v for k, v in c.ackermann.model_dump().items()},
            **{f"side_slip.{k}": v for k, v in c.side_slip.model_dump().items()},
            **{f"slip_limit.{k}": v for k, v in c.slip_limit.model_dump().items()},
        }
        for k, v in self.overrides.items():
            key = k if k in s else next((f"{sec}.{k}" for sec in self._sections() if f"{sec}.{k}" in s), None)
            if key is None:
                raise ValueError(f"{type(self).__name__}: unknown setting '{k}' (known: {', '.join(sorted(s))})")
            s[key] = v
        return s

    def _sections(self) -> tuple[str, ...]:
        return ("speed", "slip_limit")

    def packed(self, vehicle, sample_time_s: float | None = None) -> np.ndarray:
        """The float64 parameter vector of the compiled kernels."""
        s = self.settings(vehicle)
        ts = sample_time_s if sample_time_s is not None else s["sample_time_s"]
        speeds, gain, ff = self._schedule(vehicle)
        n = len(speeds)
        cp = np.zeros(K.N_CPARAM_FIXED + 3 * n)
        cp[K.C_TS] = ts
        cp[K.C_L] = vehicle.wheelbase_m
        cp[K.C_DR] = vehicle.chassis.track_rear_m
        cp[K.C_RW] = vehicle.wheels.radius_m
        cp[K.C_TCAP] = vehicle.powertrain.torque_cap_Nm
        cp[K.C_PMAX] = vehicle.powertrain.peak_power_W
        cp[K.C_REGEN] = 1.0 if vehicle.powertrain.regenerative else 0.0
        cp[K.C_SP_KP] = s["speed.kp_Nm_per_mps"]
        cp[K.C_SP_KI] = s["speed.ki_Nm_per_m"]
        cp[K.C_SP_KD] = s["speed.kd_Nms2_per_m"]
        cp[K.C_AK_KP] = s["ackermann.kp_Nms_per_rad"]
        cp[K.C_AK_KI] = s["ackermann.ki_Nm_per_rad"]
        src = s["ackermann.speed_source"]
        if src not in ("demanded", "measured"):
            raise ValueError(f"ackermann.speed_source must be 'demanded' or 'measured', got {src!r}")
        cp[K.C_AK_SRC] = 0.0 if src == "demanded" else 1.0
        cp[K.C_SS_KP] = s["side_slip.kp"]
        cp[K.C_SS_KI] = s["side_slip.ki_per_s"]
        cp[K.C_SS_KD] = s["side_slip.kd_s"]
        cp[K.C_SS_FF] = 1.0 if s["side_slip.feedforward"] else 0.0
        cp[K.C_SS_VH] = s["side_slip.handover_speed_mps"]
        cp[K.C_SS_VW] = s["side_slip.handover_width_mps"]
        cp[K.C_SS_DTMAX] = s["side_slip.max_torque_difference_Nm"]
        cp[K.C_SS_TF] = s["side_slip.derivative_filter_s"]
        cp[K.C_SL_ON] = 1.0 if s["slip_limit.enabled"] else 0.0
        cp[K.C_SL_KAPPA] = s["slip_limit.slip_ratio"]
        cp[K.C_SL_WIDTH] = s["slip_limit.fade_width"]
        cp[K.C_NSCHED] = n
        cp[K.C_SCHED:K.C_SCHED + n] = speeds
        cp[K.C_SCHED + n:K.C_SCHED + 2 * n] = gain
        cp[K.C_SCHED + 2 * n:] = ff
        return cp

    def _schedule(self, vehicle):
        # only the side-slip PID needs the linear model; others carry a dummy schedule
        return np.array([0.0, 1.0]), np.zeros(2), np.zeros(2)

    # -- the controller interface ---------------------------------------------------
    def reset(self, *, vehicle, sample_time_s: float | None = None, trim_torque_Nm: float = 0.0) -> None:
        key = (vehicle, sample_time_s)
        if self.cp is None or self._packed_for != key:  # the gain schedule costs ~10 ms: once
            self.cp = self.packed(vehicle, sample_time_s)
            self._packed_for = key
        K.controller_reset(self.kind, self.cp, self.cs, trim_torque_Nm)

    def step(self, measurement: Measurement) -> tuple[float, float]:
        if self.cp is None:
            raise RuntimeError(f"{type(self).__name__}.step() called before reset()")
        K.controller_step(self.kind, self.cp, self.cs, measurement.array, self._out)
        return float(self._out[0]), float(self._out[1])

    def __repr__(self) -> str:
        extra = ", ".join(f"{k}={v!r}" for k, v in self.overrides.items())
        return f"{type(self).__name__}({extra})"


class EqualTorque(BuiltinController):
    """Open differential: both motors get the speed unit's torque."""

    kind = K.EQUAL_TORQUE
    name = "equal-torque"


class Ackermann(BuiltinController):
    """Each rear wheel tracks its slip-free Ackermann speed (E1) with a PI loop."""

    kind = K.ACKERMANN
    name = "ackermann"

    def _sections(self):
        return ("ackermann", "speed", "slip_limit")


class SideSlipPID(BuiltinController):
    """The paper's controller: PID on the side-slip error, gain scheduled on speed."""

    kind = K.SIDE_SLIP_PID
    name = "side-slip-pid"

    def _sections(self):
        return ("side_slip", "speed", "slip_limit")

    def _schedule(self, vehicle):
        return _gain_schedule(vehicle)


@functools.lru_cache(maxsize=64)
def _gain_schedule(vehicle):
    """The linear model's schedule (Z0 R/Z2 and dT* over speed) of a vehicle, computed once
    per vehicle (~2 ms; a sweep builds many controllers for few vehicles)."""
    from evdiff.models.linear import gain_schedule

    speeds, gain, ff = gain_schedule(vehicle)
    for a in (speeds, gain, ff):
        a.flags.writeable = False
    return speeds, gain, ff


BUILTIN = {c.name: c for c in (EqualTorque, Ackermann, SideSlipPID)}


def make_controller(name: str, **overrides) -> BuiltinController:
    """A built-in controller by name: 'equal-torque', 'ackermann', 'side-slip-pid'."""
    try:
        return BUILTIN[name](**overrides)
    except KeyError:
        raise ValueError(f"unknown controller '{name}' (built-in: {', '.join(BUILTIN)})") from None
