"""Vehicle parameter sets: typed, validated, loaded from YAML.

A vehicle file is plain data (see ``presets/fsae-ev.yaml``). It is validated into the
:class:`Vehicle` model below: unknown keys, missing values, wrong types and non-physical
values are refused with one :class:`~evdiff.errors.VehicleFileError` that names the file,
the field, its line and what is wrong. Every field carries its unit in its name.

Wheel numbering follows the paper: 1 front-left, 2 front-right, 3 rear-right, 4 rear-left.
"""

from __future__ import annotations

import functools
import math
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, Field, ValidationError, ValidationInfo, create_model, field_validator, model_validator

from evdiff._plausible import IMPLAUSIBLE_HINT, CheckedModel, allowed as _allowed, plausible
from evdiff._yamlfile import line_of, non_finite, quote, read_yaml, validation_message
from evdiff.controllers import registry
from evdiff.errors import EvdiffInputError, VehicleFileError
from evdiff.parameters.tyres import ScalingFactors

PRESET_DIR = Path(__file__).parent / "presets"


_plausible = plausible  # the one mechanism (evdiff._plausible), shared with the controllers and sensing


class _Section(CheckedModel):
    """A section of the vehicle file: no unknown keys, finite numbers only, and each field
    with a plausible range (``_plausible``) inside it unless the file allows otherwise."""


class Chassis(_Section):
    """Rigid body: mass, geometry and inertia (docs/model.md Table 1 plus chosen values)."""

    mass_kg: float = Field(gt=0, json_schema_extra=_plausible(50.0, 10000.0), description="total vehicle mass m")
    lf_m: float = Field(description="CG to front axle")
    lr_m: float = Field(description="CG to rear axle")
    track_front_m: float = Field(gt=0, json_schema_extra=_plausible(0.5, 3.0), description="front track df")
    track_rear_m: float = Field(gt=0, json_schema_extra=_plausible(0.5, 3.0), description="rear track dr")
    cg_height_m: float = Field(ge=0, json_schema_extra=_plausible(0.05, 2.5), description="CG height h above ground")
    roll_inertia_kgm2: float = Field(gt=0, json_schema_extra=_plausible(0.5, 1e5), description="roll moment of inertia Ix")
    yaw_inertia_kgm2: float = Field(gt=0, json_schema_extra=_plausible(5.0, 1e6), description="yaw moment of inertia Iz")
    unsprung_mass_front_kg: float = Field(ge=0, json_schema_extra=_plausible(0.0, 2000.0), description="front axle unsprung mass m_uf (both wheels)")
    unsprung_mass_rear_kg: float = Field(ge=0, json_schema_extra=_plausible(0.0, 2000.0), description="rear axle unsprung mass m_ur (both wheels)")
    unsprung_cg_height_front_m: float = Field(ge=0, json_schema_extra=_plausible(0.0, 1.5), description="height h_f of the front unsprung mass")
    unsprung_cg_height_rear_m: float = Field(ge=0, json_schema_extra=_plausible(0.0, 1.5), description="height h_r of the rear unsprung mass")
    roll_coupling: Literal["inertial", "none"] = Field(
        default="inertial",
        description="how roll enters the planar motion (docs/model.md section 3.8): 'inertial', the rolling sprung "
                    "mass's inertia couples roll to the lateral and yaw equations (E2c: the energy balances); 'none', "
                    "the paper's uncoupled equations (E2), in which the lateral forces' roll work comes from nowhere. "
                    "With 'inertial', roll_inertia_kgm2 is about the sprung mass centre and the roll axis adds m_s h_s^2. "
                    "Default 'inertial': a car described without the paper in mind gets the physics that conserves "
                    "energy; the paper's presets say 'none' to reproduce it")

    @model_validator(mode="after")
    def _geometry(self, info: ValidationInfo):
        if self.lf_m + self.lr_m <= 0:
            raise ValueError(f"lf_m + lr_m must be > 0 (wheelbase), got {self.lf_m + self.lr_m}")
        if self.lf_m <= 0 or self.lr_m <= 0:
            raise ValueError("the CG must lie between the axles: lf_m and lr_m must both be > 0")
        if self.unsprung_mass_front_kg + self.unsprung_mass_rear_kg >= self.mass_kg:
            raise ValueError("unsprung masses must be smaller than the total mass")
        if not _allowed(info) and not 0.5 <= self.lf_m + self.lr_m <= 6.0:  # FSAE ~1.55 m, a bus ~6 m
            raise ValueError(f"wheelbase lf_m + lr_m = {self.lf_m + self.lr_m:g} m is outside the plausible range "
                             f"[0.5, 6] m ({IMPLAUSIBLE_HINT})")
        return self

    @property
    def wheelbase_m(self) -> float:
        return self.lf_m + self.lr_m

    @property
    def sprung_mass_kg(self) -> float:
        return self.mass_kg - self.unsprung_mass_front_kg - self.unsprung_mass_rear_kg


class Suspension(_Section):
    """Roll model (E4, E9, E10, E12): stiffness, damping, their split, roll centres,
    roll steer and camber."""

    roll_stiffness_Nm_per_rad: float = Field(gt=0, json_schema_extra=_plausible(100.0, 1e7), description="total roll stiffness k")
    roll_damping_Nms_per_rad: float = Field(ge=0, json_schema_extra=_plausible(0.0, 1e6), description="total roll damping c")
    roll_stiffness_front_fraction: float = Field(ge=0, le=1, description="k_f / k")
    roll_damping_front_fraction: float = Field(ge=0, le=1, description="c_f / c")
    roll_centre_height_front_m: float = Field(ge=0, json_schema_extra=_plausible(0.0, 1.5), description="e_f")
    roll_centre_height_rear_m: float = Field(ge=0, json_schema_extra=_plausible(0.0, 1.5), description="e_r")
    roll_steer_front_rad_per_rad: float = Field(json_schema_extra=_plausible(-0.5, 0.5), description="C_delta front (E9): steer per roll")
    roll_steer_rear_rad_per_rad: float = Field(json_schema_extra=_plausible(-0.5, 0.5), description="C_delta rear (E9)")
    camber_per_roll_front_rad_per_rad: float = Field(
        json_schema_extra=_plausible(-2.0, 2.0),
        description="ISO inclination of the front wheels per rad of body roll (1 = follows the body)")
    camber_per_roll_rear_rad_per_rad: float = Field(json_schema_extra=_plausible(-2.0, 2.0), description="same, rear wheels")
    gravity_roll_moment: bool = Field(description="include m_s g h_s sin(phi) in the roll balance")
    load_transfer_time_constant_s: float = Field(
        gt=0, json_schema_extra=_plausible(0.0, 1.0), description="lag of the accelerations ax, ay that enter the load transfer (E10)")


class Wheels(_Section):
    """Wheel spin (E7, E19)."""

    radius_m: float = Field(gt=0, json_schema_extra=_plausible(0.1, 1.0), description="effective rolling radius R used in E7, E19, E21")
    spin_inertia_front_kgm2: float = Field(gt=0, json_schema_extra=_plausible(0.01, 50.0), description="J of one front wheel")
    spin_inertia_rear_kgm2: float = Field(gt=0, json_schema_extra=_plausible(0.01, 50.0), description="J of one rear wheel plus its motor, reflected")
    rolling_resistance_arm_m: float = Field(ge=0, json_schema_extra=_plausible(0.0, 0.05), description="a in E19: rolling resistance torque Fz a")


class Steering(_Section):
    mode: Literal["single", "ackermann"] = Field(
        description="'single': both fronts at delta; 'ackermann': left/right from cot(delta) = (cot d1 + cot d2)/2")
    ratio: float = Field(
        default=5.0, ge=1.0, le=30.0,
        description="steering ratio: steering-wheel angle per road-wheel angle (-); only converts a "
                    "road-wheel angle to the steering-wheel angle a standard reports")


class Motor(_Section):
    """One traction motor; torques and limits at the wheel (an axle motor's at the axle:
    both wheels together, before its differential)."""

    peak_power_W: float = Field(gt=0, json_schema_extra=_plausible(100.0, 1e6), description="peak power")
    torque_cap_Nm: float = Field(gt=0, json_schema_extra=_plausible(1.0, 2e4), description="torque cap at the wheel (an axle motor: at the axle)")
    time_constant_s: float = Field(ge=0, json_schema_extra=_plausible(0.0, 1.0), description="first-order torque lag; 0 = torque applied (E20)")
    regenerative: bool = Field(description="the motor may brake (negative torque) electrically")


class Motors(_Section):
    """Which motors the car has: one per wheel (fl, fr, rr, rl), or one per axle (front,
    rear) through that axle's differential. An axle has both of its wheel motors, its axle
    motor, or none."""

    fl: Motor | None = None
    fr: Motor | None = None
    rr: Motor | None = None
    rl: Motor | None = None
    front: Motor | None = None
    rear: Motor | None = None


class Differential(_Section):
    """The differential between an axle motor and its two wheels, modelled on the two
    wheel spins (docs/model.md section 3): ``open`` (equal torques), ``locked`` (a spool:
    one spin for both wheels), ``limited-slip`` (a clutch pack that holds a torque
    difference between the wheels of up to ``preload_Nm + locking_coefficient |T_motor|``;
    give the locking coefficient or the torque-bias ratio TBR = T_high / T_low without
    preload, c = (TBR - 1)/(TBR + 1))."""

    type: Literal["open", "locked", "limited-slip"]
    preload_Nm: float | None = Field(default=None, ge=0, le=1e4,
                                     description="wheel torque difference the clutch holds with no drive torque (limited-slip)")
    locking_coefficient: float | None = Field(default=None, ge=0, lt=1,
                                              description="torque difference it holds per N m of drive torque (limited-slip)")
    torque_bias_ratio: float | None = Field(default=None, ge=1, le=20,
                                            description="largest ratio of the two wheel torques (limited-slip)")

    @model_validator(mode="after")
    def _parameters(self):
        lsd = ("preload_Nm", "locking_coefficient", "torque_bias_ratio")
        if self.type != "limited-slip":
            given = [n for n in lsd if getattr(self, n) is not None]
            if given:
                raise ValueError(f"{', '.join(given)} belong to a limited-slip differential, not an {self.type} one")
            return self
        if (self.locking_coefficient is None) == (self.torque_bias_ratio is None):
            raise ValueError("a limited-slip differential needs one of locking_coefficient or torque_bias_ratio")
        return self

    @property
    def locking(self) -> float:
        """The locking coefficient c (0 for an open or locked differential)."""
        if self.torque_bias_ratio is not None:
            return (self.torque_bias_ratio - 1.0) / (self.torque_bias_ratio + 1.0)
        return self.locking_coefficient or 0.0


class Differentials(_Section):
    front: Differential | None = None
    rear: Differential | None = None


AXLES = {"front": ("fl", "fr"), "rear": ("rl", "rr")}
"""The wheels of each axle, (left, right)."""


class Powertrain(_Section):
    """The drive layout as data: the motors and the differentials of axle motors.

    A file may still give one motor's values at the top of the section (``peak_power_W``,
    ``torque_cap_Nm``, ``time_constant_s``, ``regenerative``): that is the paper's layout,
    one such motor per rear wheel."""

    motors: Motors
    differentials: Differentials = Field(default_factory=Differentials)

    @model_validator(mode="before")
    @classmethod
    def _paper_layout(cls, data):
        flat = ("peak_power_W", "torque_cap_Nm", "time_constant_s", "regenerative")
        if isinstance(data, dict) and "motors" not in data and any(k in data for k in flat):
            motor = {k: data[k] for k in flat if k in data}
            rest = {k: v for k, v in data.items() if k not in flat}
            return {**rest, "motors": {"rr": motor, "rl": motor}}
        return data

    @model_validator(mode="after")
    def _layout(self):
        present = self.motor_names
        if not present:
            raise ValueError("the car has no motor: give motors.rr and motors.rl, motors.rear, ... (a driven wheel)")
        for axle, (left, right) in AXLES.items():
            axle_motor = getattr(self.motors, axle) is not None
            wheel_motors = [w for w in (left, right) if getattr(self.motors, w) is not None]
            diff = getattr(self.differentials, axle)
            if axle_motor and wheel_motors:
                raise ValueError(f"the {axle} axle has a motor of its own and motors at {', '.join(wheel_motors)}: "
                                 "give one or the other")
            if len(wheel_motors) == 1:
                raise ValueError(f"the {axle} axle has a motor at {wheel_motors[0]} only: give both "
                                 f"motors.{left} and motors.{right}, or one motors.{axle} through a differential")
            if axle_motor and diff is None:
                raise ValueError(f"motors.{axle} drives the {axle} axle through a differential: give "
                                 f"differentials.{axle} (type open, locked or limited-slip)")
            if diff is not None and not axle_motor:
                raise ValueError(f"differentials.{axle} has no motor to drive it: give motors.{axle}, or remove "
                                 "the differential")
        return self

    @property
    def motor_names(self) -> tuple[str, ...]:
        """The motors the car has, in the order of :data:`evdiff.models.layout.MOTORS`."""
        return tuple(m for m in ("fl", "fr", "rr", "rl", "front", "rear") if getattr(self.motors, m) is not None)

    def driven_wheels(self) -> tuple[str, ...]:
        """The wheels a motor drives, in wheel order (fl, fr, rr, rl)."""
        driven = set()
        for name in self.motor_names:
            driven |= set(AXLES.get(name, (name,)))
        return tuple(w for w in ("fl", "fr", "rr", "rl") if w in driven)


class Brakes(_Section):
    """Friction brakes on the four wheels (not in the paper): the driver's brake demand
    (0-1) times ``max_torque_Nm``, shared front/rear by ``front_bias`` and equally between
    the wheels of an axle, through a first-order lag."""

    max_torque_Nm: float = Field(gt=0, le=1e5, description="brake torque of the four wheels together at full demand")
    front_bias: float = Field(ge=0, le=1, description="the front axle's share of the brake torque")
    time_constant_s: float = Field(ge=0, le=1, description="first-order lag of the brake torque; 0 = applied")


class Tyre(_Section):
    """The Magic Formula tyre: a .tir file, its scaling factors as changed here, and the
    road. The tyre model is the file with ``scaling`` replacing the file's
    [SCALING_COEFFICIENTS] entries, then ``road_friction_scale`` multiplying LMUX and LMUY:
    the road's grip over the tyre as scaled."""

    file: str = Field(min_length=1, description="MF 6.1 .tir file: a shipped name or a path (relative to the vehicle file)")
    scaling: ScalingFactors = Field(
        default_factory=ScalingFactors,
        description="MF 6.1 scaling factors (LKY, LMUY, ... any case) that replace the file's; each >= 0, and > 0 "
                    "for LFZO, LMUX, LMUY. Empty: the file's as fitted")
    road_friction_scale: float = Field(
        gt=0, allow_inf_nan=False, json_schema_extra=_plausible(0.05, 2.0),
        description="road grip / test-rig grip: multiplies LMUX and LMUY (the file's, or those of scaling)")
    pressure_Pa: float | None = Field(default=None, gt=0, allow_inf_nan=False, json_schema_extra=_plausible(2e4, 1e6),
                                      description="inflation pressure; None = the file's INFLPRES")


def _controllers_model():
    """The ``controllers`` section: the sample time and the settings section of every
    registered controller (built from the registry, so adding a controller adds its
    section here without touching this file). A section whose values all have defaults may
    be left out of a file."""
    version = registry.version()
    if _CONTROLLERS_MODEL.get("version") != version:
        fields = {"sample_time_s": (float, Field(gt=0, json_schema_extra=_plausible(1e-5, 0.1),
                                                  description="controller sampling time ts"))}
        for name, model in registry.sections().items():
            optional = all(not f.is_required() for f in model.model_fields.values())
            fields[name] = (model, Field(default_factory=model) if optional else ...)
        _CONTROLLERS_MODEL.update(version=version, model=create_model("Controllers", __base__=_Section, **fields))
    return _CONTROLLERS_MODEL["model"]


_CONTROLLERS_MODEL: dict = {}


class Vehicle(_Section):
    """A complete vehicle: chassis, suspension, wheels, steering, powertrain, tyre, and the
    default controller settings for it."""

    name: str
    source: str = Field(description="where the values come from")
    chassis: Chassis
    suspension: Suspension
    wheels: Wheels
    steering: Steering
    powertrain: Powertrain
    brakes: Brakes | None = Field(default=None, description="friction brakes; none: the brake demand has no effect")
    tyre: Tyre
    controllers: Any = Field(description="controller settings: sample_time_s and one section per controller")
    base_dir: str | None = Field(default=None, description="folder relative tyre paths are taken from (set by the loader)")
    allow_implausible: bool = Field(
        default=False, description="accept values outside the plausible ranges (the physical bounds still hold)")

    @field_validator("controllers", mode="before")
    @classmethod
    def _controllers(cls, value, info: ValidationInfo):
        model = _controllers_model()
        return value if isinstance(value, model) else model.model_validate(value, context=info.context)

    @property
    def wheelbase_m(self) -> float:
        return self.chassis.wheelbase_m

    def tyre_path(self) -> Path:
        """The .tir file this vehicle uses, resolved (shipped name or path)."""
        from evdiff.parameters.tyres import resolve_tyre_path

        return resolve_tyre_path(self.tyre.file, relative_to=self.base_dir)

    def magic_formula(self, road_friction_scale: float | None = None):
        """The tyre model: the .tir file with ``tyre.scaling`` replacing its scaling
        factors, and LMUX, LMUY then multiplied by the road grip, the vehicle's
        ``tyre.road_friction_scale`` or the ``road_friction_scale`` given (1.0: the tyre
        as scaled, on the test rig's surface)."""
        road = self.tyre.road_friction_scale if road_friction_scale is None else road_friction_scale
        if isinstance(road, bool) or not isinstance(road, (int, float)) or not (math.isfinite(road) and road > 0):
            raise EvdiffInputError(f"road_friction_scale must be a finite number > 0, got {road!r}")
        path = self.tyre_path()
        return _tyre(str(path), path.stat().st_mtime_ns, self.tyre.scaling, float(road))

    def __reduce__(self):
        # the controllers section's model is built at run time from the controller registry,
        # so pickle finds no importable class for it: a Vehicle travels (to a worker process,
        # inside a Solution's meta) as its data and is validated again on arrival, as replace()
        return (_vehicle_from_data, (self.model_dump(), self.name))

    def replace(self, **changes) -> "Vehicle":
        """A copy with dotted-path changes, validated: ``v.replace(**{"chassis.mass_kg": 300})``."""
        data = self.model_dump()
        for dotted, value in changes.items():
            _set_dotted(data, dotted, value)
        return validate_vehicle(data, origin=f"{self.name} (modified)")


@functools.lru_cache(maxsize=64)
def _tyre(path: str, mtime_ns: int, scaling: ScalingFactors, road: float):
    """Read a .tir once per (file version, scaling, road): vehicles of a sweep share it."""
    from evdiff.tyre import MagicFormula

    tyre = MagicFormula.from_tir(path, **scaling)
    return tyre.with_scaling(LMUX=road * tyre.coefficient("LMUX"), LMUY=road * tyre.coefficient("LMUY"))


def parameter_path(dotted: str, *, leaf: bool = True) -> str:
    """The stored spelling of the dotted vehicle path ``dotted``, checked against the
    schema: ``'tyre.scaling.lky'`` -> ``'tyre.scaling.LKY'``.

    A field typed as a free mapping (``tyre.scaling``) takes a key that the data may not
    hold yet, checked by the mapping's ``canonical_key`` when it has one; every other
    part must be a field. With ``leaf`` a section is refused too.

    Raises
    ------
    VehicleFileError
        Naming the path and what is wrong with it.
    """
    node, done = Vehicle, []
    for part in dotted.split("."):
        part, node = _step(node, part, dotted, ".".join(done) or "the vehicle file")
        done.append(part)
    if leaf and (_is_section(node) or _is_mapping(node)):
        held = ", ".join(node.model_fields) if _is_section(node) else f"one per key, {dotted}.KEY"
        raise VehicleFileError(f"'{dotted}' is a section of the vehicle file, not a parameter (its parameters: {held})")
    return ".".join(done)


def _step(node, part: str, dotted: str, where: str):
    """(part as stored, the type below it) of one step of :func:`parameter_path` from the
    type ``node`` (a section, a free mapping or a value), found at ``where``."""
    if _is_section(node):
        if part not in node.model_fields:
            raise VehicleFileError(f"unknown vehicle parameter '{dotted}' (not a vehicle parameter: {where} holds "
                                   f"{', '.join(node.model_fields)})")
        return part, _DYNAMIC.get((node, part), lambda: _field_type(node.model_fields[part].annotation))()
    if _is_mapping(node):
        try:
            key = node.canonical_key(part) if hasattr(node, "canonical_key") else part
        except ValueError as exc:
            raise VehicleFileError(f"unknown vehicle parameter '{dotted}': {exc}") from None
        args = typing.get_args(node)
        return key, (args[1] if len(args) == 2 else None)
    raise VehicleFileError(f"unknown vehicle parameter '{dotted}' (not a vehicle parameter: {where} is a value, "
                           "not a section)")


# fields whose type is built at validation time (from a registry), by (section, field)
_DYNAMIC = {(Vehicle, "controllers"): _controllers_model}


def _field_type(annotation):
    """The type of a field, without the ``None`` of an optional one."""
    if typing.get_origin(annotation) not in (typing.Union, types.UnionType):
        return annotation
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    return args[0] if len(args) == 1 else annotation


def _is_section(tp) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _is_mapping(tp) -> bool:
    origin = typing.get_origin(tp) or tp
    return isinstance(origin, type) and issubclass(origin, Mapping)


def _set_dotted(data: dict, dotted: str, value) -> None:
    """Set ``dotted`` in a model dump: a known path, or a new key under a free mapping."""
    *head, last = parameter_path(dotted, leaf=False).split(".")
    node = data
    for key in head:
        node = node[key]
    node[last] = value


def _vehicle_from_data(data: dict, name: str) -> Vehicle:
    """A pickled :class:`Vehicle` unpickled (see ``Vehicle.__reduce__``)."""
    return validate_vehicle(data, origin=f"vehicle {name}")


def validate_vehicle(data: dict, origin: str = "<vehicle>", root: yaml.Node | None = None) -> Vehicle:
    """Validate a mapping into a :class:`Vehicle`; errors name ``origin`` and the field."""
    if not isinstance(data, dict):
        raise VehicleFileError(f"{origin}: a vehicle file must be a mapping of sections, got {type(data).__name__}")
    bad = non_finite(data)
    if bad is not None:
        line = line_of(root, bad)
        where = f"{origin}, line {line}" if line else origin
        raise VehicleFileError(f"{where}: field '{'.'.join(map(str, bad))}': must be a finite number "
                               "(not NaN or infinite)")
    allow = data.get("allow_implausible", False)
    if not isinstance(allow, bool):
        raise VehicleFileError(f"{origin}, line {line_of(root, ('allow_implausible',))}: field 'allow_implausible': "
                               f"must be true or false (got {quote(allow)})")
    try:
        return Vehicle.model_validate(data, context={"allow_implausible": allow})
    except ValidationError as err:
        raise VehicleFileError(validation_message(err, origin, root)) from None


def preset_names() -> list[str]:
    """Names of the shipped vehicle presets."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def load_vehicle(name_or_path: str | Path = "fsae-ev", **changes) -> Vehicle:
    """Load a shipped preset by name (``"fsae-ev"``) or a user's YAML file by path.

    ``changes`` are dotted-path overrides, e.g. ``load_vehicle("fsae-ev",
    **{"tyre.road_friction_scale": 0.5})``.
    """
    p = Path(name_or_path)
    if not p.suffix and (PRESET_DIR / f"{p.name}.yaml").exists() and not p.exists():
        p = PRESET_DIR / f"{p.name}.yaml"
    if not p.exists():
        raise VehicleFileError(
            f"{name_or_path}: no such vehicle file, and not a preset (presets: {', '.join(preset_names())})")
    data, root = read_yaml(p, VehicleFileError)
    if isinstance(data, dict) and "base_dir" not in data:
        data["base_dir"] = str(p.parent.resolve())
    vehicle = validate_vehicle(data, origin=str(p), root=root)
    return vehicle.replace(**changes) if changes else vehicle
