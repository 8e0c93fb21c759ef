"""The controller interface, the measurement a controller sees, and the base of the
built-in controllers.

Any object with these two methods is a controller (the Gymnasium-like contract)::

    reset(*, vehicle, sample_time_s, trim_torque_Nm) -> None
    step(measurement: Measurement) -> {"torque_rr_Nm": float, "torque_rl_Nm": float}

``step`` is called once per sample ``ts`` and returns the torque asked of each motor of
the car by name (``torque_<motor>_Nm``, the motors of the vehicle file's
``powertrain.motors``: rr and rl on the paper's car, fl, fr, rr, rl on a four-motor car,
rear on a car with one rear motor through a differential); the torques are held until the
next sample and limited by the motors. A user's Python controller runs through the
simulator's Python path; the built-ins also run inside the compiled loop, through the same
kernels, so a controller behaves the same whichever loop drives it.

A built-in controller (one module of this folder each) declares:

- ``PARAMS``: its parameter block, a :class:`~evdiff.layout.Layout` joined from the
  blocks it uses (:data:`COMMON`, the speed unit's, its own, ...). Row names are the
  settings' names (``side_slip.kp``), so packing is by name;
- ``STATE``: its memory, starting with :data:`COMMON_STATE`;
- ``SECTIONS``: the vehicle file's ``controllers`` sections it reads, own first, each a
  pydantic model (its settings section);
- ``kernel``: its compiled step ``kernel(cp, cs, vp, meas, cmd)``;

and is listed in :mod:`evdiff.controllers.registry`. Nothing shared changes.
"""

from __future__ import annotations

import typing

import numpy as np
from pydantic import ValidationError

from evdiff._plausible import CheckedModel
from evdiff._yamlfile import problem
from evdiff.errors import EvdiffInputError
from evdiff.layout import Layout, Row
from evdiff.models.layout import COMMAND, MEASUREMENT

COMMON = Layout("controller, common", [Row("sample_time_s", "s", "controller sampling time ts")])
P_TS = COMMON["sample_time_s"]

COMMON_STATE = Layout("controller state, common", [
    Row("first_sample", "flag", "1 until the first step (no previous error to differentiate)")])
K_FIRST = COMMON_STATE["first_sample"]


class Section(CheckedModel):
    """Base of a settings section of the vehicle file's ``controllers``: finite numbers,
    physical bounds, and plausible ranges (:func:`evdiff._plausible.plausible`) that the
    vehicle file's ``allow_implausible: true`` lifts, as for every other section."""


class Measurement:
    """Read-only named view on the measurement vector handed to ``step``.

    Attributes are the rows of :data:`evdiff.models.layout.MEASUREMENT` (SI units): t_s,
    vx_mps, vy_mps, side_slip_rad, yaw_rate_radps, steer_rad, vx_target_mps,
    wheel_speed_{fl,fr,rr,rl}_radps, ax_mps2, ay_mps2, roll_rad, roll_rate_radps.
    ``.array`` is the underlying float64 vector.
    """

    __slots__ = ("array",)
    names = MEASUREMENT.names

    def __init__(self, array: np.ndarray):
        self.array = array

    def as_dict(self) -> dict:
        return MEASUREMENT.unpack(self.array)

    def __getitem__(self, name: str) -> float:
        return float(self.array[MEASUREMENT[name]])

    def __repr__(self) -> str:
        return "Measurement(" + ", ".join(f"{k}={v:.4g}" for k, v in self.as_dict().items()) + ")"


def _make_property(index: int):
    return property(lambda self: float(self.array[index]))


for _row in MEASUREMENT:
    setattr(Measurement, _row.name, _make_property(MEASUREMENT[_row.name]))


def command_dict(cmd: np.ndarray, motors) -> dict[str, float]:
    """``{torque_<motor>_Nm: torque}`` of the ``motors`` in a packed command vector."""
    return {f"torque_{m}_Nm": float(cmd[COMMAND[f"torque_{m}_Nm"]]) for m in motors}


class BuiltinController:
    """Base of the built-in controllers: settings from the vehicle file's ``controllers``
    sections unless given here (same names as in the file, with or without the section:
    ``SideSlipPID(kp=0.5)`` or ``SideSlipPID(**{"side_slip.kp": 0.5})``)."""

    name: str = ""
    PARAMS: Layout
    STATE: Layout
    SECTIONS: dict[str, type[Section]] = {}
    kernel = None  # the compiled step kernel(cp, cs, vp, meas, cmd), as a staticmethod

    def __init__(self, **overrides):
        self.overrides = overrides
        self.cp: np.ndarray | None = None
        self.vp: np.ndarray | None = None
        self._packed_for = None
        self.cs = self.STATE.zeros()
        self._cmd = COMMAND.zeros()

    # -- settings -----------------------------------------------------------------------
    def settings(self, vehicle) -> dict:
        """The settings in force for ``vehicle``: the vehicle file's sections, with the
        overrides validated into them. Every section of the file is listed (a sweep can set
        one controller's gain on all of them); this controller reads its own."""
        known = self._sections(vehicle)
        s = {"sample_time_s": vehicle.controllers.sample_time_s}
        for sec, values in known.items():
            s.update({f"{sec}.{k}": v for k, v in values.model_dump().items()})
        changed: dict[str, dict] = {}
        for k, v in self.overrides.items():
            key = k if k in s else next((f"{sec}.{k}" for sec in self.SECTIONS if f"{sec}.{k}" in s), None)
            if key is None:
                raise ValueError(f"{type(self).__name__}: unknown setting '{k}' (known: {', '.join(sorted(s))})")
            s[key] = v
            if key != "sample_time_s":
                sec, field = key.split(".", 1)
                changed.setdefault(sec, {})[field] = v
        for sec, fields in changed.items():
            try:  # the section's own rules apply to a value given here, as in the file (and its override)
                model = type(known[sec]).model_validate({**known[sec].model_dump(), **fields},
                                                        context={"allow_implausible": vehicle.allow_implausible})
            except ValidationError as err:
                e = err.errors()[0]
                where = ".".join(str(x) for x in e["loc"])
                raise ValueError(f"{type(self).__name__}: setting '{sec}.{where}': {problem(e)}") from None
            s.update({f"{sec}.{k}": v for k, v in model.model_dump().items()})
        return s

    def _sections(self, vehicle) -> dict[str, Section]:
        """The settings sections of the vehicle file, and this controller's own with their
        defaults if the file (read before the controller was registered) has none."""
        known = {name: value for name, value in vehicle.controllers if isinstance(value, Section)}
        for sec, model in self.SECTIONS.items():
            if sec not in known:
                try:
                    known[sec] = model()
                except ValidationError:
                    raise ValueError(f"{type(self).__name__} needs the section controllers.{sec} in the "
                                     f"vehicle file (it has values without a default)") from None
        return known

    def check_vehicle(self, vehicle) -> None:
        """Refuse (EvdiffInputError, saying why) a drive layout this controller cannot drive."""

    # -- packing ------------------------------------------------------------------------
    def packed(self, vehicle, sample_time_s: float | None = None) -> np.ndarray:
        """The float64 parameter vector of the compiled step (:attr:`PARAMS`); refuses a
        vehicle whose drive layout this controller cannot drive."""
        self.check_vehicle(vehicle)
        s = self.settings(vehicle)
        if sample_time_s is not None:
            s["sample_time_s"] = sample_time_s
        models = {sec: type(v) for sec, v in self._sections(vehicle).items()}
        table = self.table(vehicle)
        count = self.PARAMS.table.count if self.PARAMS.table is not None else None
        values = {row.name: _encode(row.name, s[row.name], models) for row in self.PARAMS if row.name != count}
        return self.PARAMS.pack(values, table)

    def table(self, vehicle) -> np.ndarray | None:
        """The rows of the parameter block's table (a schedule), if it has one."""
        return None

    def initial_state(self, trim_torque_Nm: float) -> dict[str, float]:
        """Values of :attr:`STATE` rows at the start other than 0 (integrators trimmed)."""
        return {}

    # -- the controller interface ---------------------------------------------------------
    def reset(self, *, vehicle, sample_time_s: float | None = None, trim_torque_Nm: float = 0.0) -> None:
        done = self._packed_for
        if self.cp is None or not (done[0] is vehicle or done[0] == vehicle) or done[1] != sample_time_s:
            self.cp = self.packed(vehicle, sample_time_s)  # the gain schedule costs ~10 ms: once
            self.vp = None  # packed when the Python step needs it (the compiled loop has its own)
            self._motors = vehicle.powertrain.motor_names
            self._vehicle = vehicle
            self._packed_for = (vehicle, sample_time_s)
        self.cs[:] = 0.0
        for name, value in self.initial_state(trim_torque_Nm).items():
            self.cs[self.STATE[name]] = value
        self.cs[K_FIRST] = 1.0

    def step(self, measurement: Measurement) -> dict[str, float]:
        if self.cp is None:
            raise RuntimeError(f"{type(self).__name__}.step() called before reset()")
        if self.vp is None:
            from evdiff.models.vehicle import pack_vehicle

            self.vp = pack_vehicle(self._vehicle, self._vehicle.magic_formula())
        self.kernel(self.cp, self.cs, self.vp, measurement.array, self._cmd)
        return command_dict(self._cmd, self._motors)

    def __repr__(self) -> str:
        extra = ", ".join(f"{k}={v!r}" for k, v in self.overrides.items())
        return f"{type(self).__name__}({extra})"


def _encode(name: str, value, sections: dict) -> float:
    """A setting as the float the kernels read: numbers as they are, a flag as 1/0, a
    choice among words (a ``Literal`` field) as its position in the list."""
    if isinstance(value, bool):
        return 1.0 if value else 0.0
    if isinstance(value, str):
        sec, field = name.split(".", 1)
        choices = typing.get_args(sections[sec].model_fields[field].annotation)
        if value not in choices:
            raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")
        return float(choices.index(value))
    return float(value)


class TorqueVectoring(BuiltinController):
    """Base of a controller that makes a yaw moment by a torque difference between the
    wheels of an axle: it refuses a car without a motor per wheel on at least one axle."""

    def check_vehicle(self, vehicle) -> None:
        pt = vehicle.powertrain
        if not any(getattr(pt.motors, left) is not None for left in ("fl", "rl")):
            raise EvdiffInputError(
                f"{self.name} makes a yaw moment by a torque difference between the wheels of an axle, which "
                f"needs a motor per wheel on at least one axle; {vehicle.name} has {', '.join(pt.motor_names)} "
                f"(an axle motor through a differential: use equal-torque, the differential is this car's own "
                f"controller)")
