"""Scenarios: what the driver does. A scenario is data (YAML or Python): the steering
input, the target speed held by the speed unit (throttle fixed), the initial straight
running and the duration, and the window the paper's error metrics (E34-E36) use; and,
optionally, when the driver lifts off the throttle to coast (``coast_from_s``).

Steering kinds:

- ``step``: 0 before ``onset_s``, then ``amplitude_rad`` (reached linearly over
  ``ramp_s`` if given);
- ``sine``: ``amplitude_rad * sin(2 pi frequency_Hz (t - onset_s))`` from ``onset_s`` on;
  the paper's 0.1 sin(pi t/3) is frequency 1/6 Hz;
- ``table``: linear interpolation in (``times_s``, ``steer_rad``), for any other input.

The car runs straight at ``speed_mps`` until the onset; evdiff starts it trimmed at that
speed, so the paper's 10 s of straight running shrink to ``onset_s`` (1 s by default).

Limits (docs/vehicle-files.md section 7): every number finite, the target speed in
[:data:`MIN_SPEED_MPS`, :data:`MAX_SPEED_MPS`], times up to :data:`MAX_DURATION_S`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from evdiff._yamlfile import Finite, non_finite, read_yaml, validation_message, where
from evdiff.errors import ScenarioError
from evdiff.drivers import driver as driver_module
from evdiff.roads import Road, UniformRoad

BUILTIN_DIR = Path(__file__).parent / "builtin"

MIN_SPEED_MPS = 2.0
"""Lowest target speed: below 1 m/s the plant reports a speed collapse (the slip ratio's
denominator vanishes), and a run stops when the car has lost half its target speed, so
from 2 m/s a run can lose that half before it reaches the model's floor."""
MAX_SPEED_MPS = 100.0
"""Highest target speed (360 km/h): beyond any car the tyre files were fitted for."""
MAX_DURATION_S = 3600.0
"""Longest run, onset, ramp or window (an hour): any manoeuvre is shorter; the log size of
a run is checked again, against its sample time, before anything is allocated."""
MAX_FREQUENCY_HZ = 20.0
"""Highest steer frequency: far beyond a driver (~2 Hz); still 50 samples a period at 1 kHz."""


class _Profile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    times_s: tuple[Finite, ...] = Field(min_length=2, max_length=10_000, description="strictly increasing times")

    @model_validator(mode="after")
    def _times(self):
        if any(not np.isfinite(t) for t in self.times_s) or np.any(np.diff(self.times_s) <= 0):
            raise ValueError("times_s must be finite and strictly increasing")
        values = getattr(self, self._values)
        if len(values) != len(self.times_s):
            raise ValueError(f"{self._values} needs one value per time ({len(self.times_s)})")
        return self


class SpeedProfile(_Profile):
    """The target speed over time, linear between the points and held beyond them:
    accelerate, coast down, or brake to rest (0 m/s; the run then ends 'stopped')."""

    _values: ClassVar[str] = "speed_mps"
    speed_mps: tuple[Finite, ...] = Field(description="target speed at each time, m/s (0-100)")

    @model_validator(mode="after")
    def _speeds(self):
        if any(not (0.0 <= v <= 100.0) for v in self.speed_mps):
            raise ValueError("speed_mps must be between 0 and 100 m/s")
        return self


class BrakeProfile(_Profile):
    """The friction brake demand over time (0 off to 1 full), linear between the points."""

    _values: ClassVar[str] = "demand"
    demand: tuple[Finite, ...] = Field(description="brake demand at each time, 0-1")

    @model_validator(mode="after")
    def _demand(self):
        if any(not (0.0 <= v <= 1.0) for v in self.demand):
            raise ValueError("demand must be between 0 and 1")
        return self


class Scenario(BaseModel):
    """One test: steering, speed (and braking), duration, the metric window, and the driver
    that carries it out."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    name: str = "custom"
    kind: Literal["step", "sine", "table"]
    amplitude_rad: float = 0.0
    frequency_Hz: float = Field(default=1.0 / 6.0, gt=0, le=MAX_FREQUENCY_HZ)
    onset_s: float = Field(default=1.0, ge=0, le=MAX_DURATION_S)
    ramp_s: float = Field(default=0.0, ge=0, le=MAX_DURATION_S)
    speed_mps: float = Field(default=15.0, ge=MIN_SPEED_MPS, le=MAX_SPEED_MPS,
                             description="target speed, m/s (the model is valid from MIN_SPEED_MPS)")
    duration_s: float | None = Field(default=None, gt=0, le=MAX_DURATION_S, description="default: onset + window")
    window_s: float | None = Field(default=None, gt=0, le=MAX_DURATION_S,
                                   description="metric window after the onset; default 5 s for a step, 6 s for a sine")
    times_s: list[Finite] | None = Field(default=None, max_length=100_000)
    steer_rad: list[Finite] | None = Field(default=None, max_length=100_000)
    speed_profile: SpeedProfile | None = Field(default=None, description="target speed over time (default: speed_mps)")
    brake_profile: BrakeProfile | None = Field(default=None, description="friction brake demand over time (default: none)")
    coast_from_s: float | None = Field(
        default=None, ge=0, le=MAX_DURATION_S,
        description="from this time the driver's foot is off the throttle: the speed unit asks no drive torque "
                    "(torque vectoring's torque difference stays) and losing speed is not a speed collapse; "
                    "None: the speed is held throughout")
    driver: str = Field(default="open-loop", description="who carries the scenario out (evdiff.drivers)")
    driver_settings: dict[str, Any] = Field(
        default_factory=dict, description="the driver's own settings (a path-following driver's path, preview time, ...)")
    road: Road = Field(default_factory=UniformRoad,
                       description="the road's friction over the ground (default: the tyre as scaled, everywhere)")

    @model_validator(mode="after")
    def _check(self):
        if self.kind == "table":
            if not self.times_s or not self.steer_rad or len(self.times_s) != len(self.steer_rad):
                raise ValueError("a 'table' scenario needs times_s and steer_rad of equal, non-zero length")
            if len(self.times_s) < 2 or np.any(np.diff(self.times_s) <= 0):
                raise ValueError("times_s must have at least two strictly increasing values")
            if self.times_s[-1] > MAX_DURATION_S or self.times_s[0] < 0:
                raise ValueError(f"times_s must lie in [0, {MAX_DURATION_S:g}] s")
            if any(abs(d) >= 0.6 for d in self.steer_rad):
                raise ValueError("steer_rad beyond any road-wheel steer angle (|delta| < 0.6 rad)")
        elif self.times_s is not None or self.steer_rad is not None:
            raise ValueError("times_s/steer_rad belong to a 'table' scenario only")
        module = driver_module(self.driver)  # a driver that exists
        if self.coast_from_s is not None and not getattr(module, "COASTS", False):
            raise ValueError(f"coast_from_s: driver '{self.driver}' cannot release the throttle; "
                             "remove coast_from_s or use a driver that coasts (open-loop, path-following)")
        check = getattr(module, "check_settings", None)
        if check is not None:
            object.__setattr__(self, "driver_settings", check(self))
        elif self.driver_settings:
            raise ValueError(f"driver '{self.driver}' takes no driver_settings")
        if abs(self.amplitude_rad) >= 0.6:
            raise ValueError(f"amplitude_rad = {self.amplitude_rad} rad is beyond any road-wheel steer angle (|delta| < 0.6 rad)")
        return self

    @property
    def metric_window_s(self) -> float:
        if self.window_s is not None:
            return self.window_s
        if self.kind == "sine":
            return 6.0
        if self.kind == "table":
            return self.times_s[-1] - self.onset_s
        return 5.0

    @property
    def window(self) -> tuple[float, float]:
        """(start, end) of the metric window in s."""
        return self.onset_s, self.onset_s + self.metric_window_s

    @property
    def total_duration_s(self) -> float:
        return self.duration_s if self.duration_s is not None else self.window[1]

    def packed(self, vehicle=None) -> np.ndarray:
        """The float64 vector the compiled driver reads (its module's ``PARAMS``); a
        closed-loop driver may read the ``vehicle``'s data (its wheelbase)."""
        return driver_module(self.driver).pack(self, vehicle)

    @property
    def may_brake(self) -> bool:
        """Whether the driver may ask for the friction brakes in this scenario (the
        open-loop driver: only with a brake profile; another driver decides by the car)."""
        return self.brake_profile is not None or self.driver != "open-loop"

    @property
    def drive(self):
        """The compiled driver kernel ``drive(dp, x, t, drv)``."""
        return driver_module(self.driver).drive

    def steer(self, t):
        """Steer angle (rad) at time(s) ``t``."""
        steer_angle = driver_module(self.driver).steer_angle
        sp = self.packed()
        if np.ndim(t) == 0:
            return steer_angle(sp, float(t))
        return np.array([steer_angle(sp, float(ti)) for ti in np.ravel(t)]).reshape(np.shape(t))


def step(amplitude_rad: float, speed_mps: float = 15.0, onset_s: float = 1.0, ramp_s: float = 0.0, **kw) -> Scenario:
    """A step steer."""
    return Scenario(name=kw.pop("name", f"step {amplitude_rad:g} rad"), kind="step",
                    amplitude_rad=amplitude_rad, speed_mps=speed_mps, onset_s=onset_s, ramp_s=ramp_s, **kw)


def sine(amplitude_rad: float, frequency_Hz: float = 1.0 / 6.0, speed_mps: float = 15.0, onset_s: float = 1.0, **kw) -> Scenario:
    """A sine steer."""
    return Scenario(name=kw.pop("name", f"sine {amplitude_rad:g} rad"), kind="sine", amplitude_rad=amplitude_rad,
                    frequency_Hz=frequency_Hz, speed_mps=speed_mps, onset_s=onset_s, **kw)


def table(times_s, steer_rad, speed_mps: float = 15.0, onset_s: float | None = None, **kw) -> Scenario:
    """A steer table: linear interpolation in (``times_s``, ``steer_rad``), held beyond its
    ends. ``onset_s`` (the start of the metric window) defaults to the first time the steer
    leaves zero, as a step's window starts at its onset (the table's first time if it never
    does); the run lasts to the table's last time unless ``duration_s`` is given."""
    origin = kw.pop("origin", "table()")
    times = [float(t) for t in times_s]
    steer = [float(d) for d in steer_rad]
    if onset_s is None:
        moved = [t for t, d in zip(times, steer) if d != 0.0]
        # the interpolation leaves 0 at the point before the first non-zero one
        i = times.index(moved[0]) if moved else 0
        onset_s = times[max(i - 1, 0)] if moved else (times[0] if times else 0.0)
    return scenario_from_dict({"name": kw.pop("name", "steer table"), "kind": "table", "times_s": times,
                               "steer_rad": steer, "speed_mps": speed_mps, "onset_s": onset_s, **kw},
                              origin=origin)


STEER_CSV_COLUMNS = ("time_s", "steer_rad")
"""The columns a steer CSV file must have (others are ignored)."""


def read_steer_csv(path: str | Path) -> tuple[list[float], list[float]]:
    """(times_s, steer_rad) of a CSV file with a header naming the columns ``time_s`` and
    ``steer_rad`` (others ignored; lines starting with '#' are comments). Every value must
    be a finite number, the times strictly increasing, at most 100 000 rows; a bad file is
    one :class:`~evdiff.errors.ScenarioError` naming the file, its line and column."""
    import csv

    from evdiff._yamlfile import read_text
    from evdiff.errors import quote

    text = read_text(path, ScenarioError, "steer CSV file")
    rows = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
            if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise ScenarioError(f"{path}: empty; give a header 'time_s,steer_rad' and one row per time")
    head_line, head = rows[0][0], [c.strip() for c in next(csv.reader([rows[0][1]]))]
    missing = [c for c in STEER_CSV_COLUMNS if c not in head]
    if missing:
        raise ScenarioError(f"{path}, line {head_line}: no column {', '.join(map(repr, missing))} in the header "
                            f"(give the columns {', '.join(STEER_CSV_COLUMNS)}; first columns found: "
                            f"{quote(','.join(head[:4]))})")
    twice = [c for c in STEER_CSV_COLUMNS if head.count(c) > 1]
    if twice:
        raise ScenarioError(f"{path}, line {head_line}: column {', '.join(map(repr, twice))} appears more than once "
                            f"in the header; give each of {', '.join(STEER_CSV_COLUMNS)} once")
    cols = [head.index(c) for c in STEER_CSV_COLUMNS]
    limit = 100_000
    if len(rows) - 1 > limit:
        raise ScenarioError(f"{path}: {len(rows) - 1} rows, more than a steer table takes ({limit})")
    times, steer = [], []
    for n, line in rows[1:]:
        cells = next(csv.reader([line]))
        values = []
        for c, name in zip(cols, STEER_CSV_COLUMNS):
            cell = cells[c].strip() if c < len(cells) else ""
            try:
                v = float(cell)
            except ValueError:
                v = float("nan")
            if not np.isfinite(v):
                raise ScenarioError(f"{path}, line {n}: column '{name}': {quote(cell)} is not a finite number")
            values.append(v)
        t, d = values
        if times and t <= times[-1]:
            raise ScenarioError(f"{path}, line {n}: column 'time_s': {t:g} s after {times[-1]:g} s; the times must "
                                "be strictly increasing")
        if not 0.0 <= t <= MAX_DURATION_S:
            raise ScenarioError(f"{path}, line {n}: column 'time_s': {t:g} s is outside [0, {MAX_DURATION_S:g}] s")
        if abs(d) >= 0.6:
            raise ScenarioError(f"{path}, line {n}: column 'steer_rad': {d:g} rad is beyond any road-wheel steer "
                                "angle (|delta| < 0.6 rad)")
        times.append(t)
        steer.append(d)
    if len(times) < 2:
        raise ScenarioError(f"{path}: {len(times)} data row(s); a steer table needs at least two times")
    return times, steer


def steer_csv(path: str | Path, speed_mps: float = 15.0, **kw) -> Scenario:
    """The :func:`table` scenario of a steer CSV file (:func:`read_steer_csv`)."""
    times, steer = read_steer_csv(path)
    return table(times, steer, speed_mps=speed_mps, name=kw.pop("name", Path(path).name), origin=str(path), **kw)


def builtin_names() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.yaml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A built-in scenario by name (``step-0.1``) or a user's YAML file."""
    p = Path(name_or_path)
    if not p.exists() and (BUILTIN_DIR / f"{p.name}.yaml").exists():
        p = BUILTIN_DIR / f"{p.name}.yaml"
    if not p.exists():
        raise ScenarioError(f"{name_or_path}: no such scenario file, and not a built-in ({', '.join(builtin_names())})")
    data, root = read_yaml(p, ScenarioError)
    return scenario_from_dict(data, origin=str(p), root=root)


def scenario_from_dict(data, origin: str = "<scenario>", root=None) -> Scenario:
    """Validate a mapping into a :class:`Scenario`; errors name ``origin``, the field and
    (with the YAML ``root`` node) its line."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{origin}: a scenario must be a mapping")

    bad = non_finite(data)
    if bad is not None:
        raise ScenarioError(f"{where(origin, root, bad)}: field '{'.'.join(map(str, bad))}': must be a finite number "
                            "(not NaN or infinite)")
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(validation_message(err, origin, root, show_input=False)) from None


def paper_scenarios(speed_mps: float = 15.0) -> list[Scenario]:
    """The paper's four tests at 15 m/s: steps of 0.1 and 0.12 rad, sines 0.1 and 0.13
    sin(pi t / 3)."""
    return [Scenario.model_validate({**load_scenario(n).model_dump(), "speed_mps": speed_mps})
            for n in ("step-0.1", "step-0.12", "sine-0.1", "sine-0.13")]


