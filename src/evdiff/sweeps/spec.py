"""What a sweep runs: a :class:`SweepSpec`, loaded from YAML or built in Python, and its
expansion into runs.

A spec names a vehicle, the controllers, a base scenario and the parameters to vary::

    name: gain-tuning
    vehicle: fsae-ev                 # preset name or YAML path (relative to the spec file)
    controllers: [side-slip-pid]     # built-in names, or "package.module:Class"
    scenario: step-0.1               # built-in name, YAML path, or a mapping of Scenario fields
    fixed:                           # applied to every run
      vehicle.tyre.road_friction_scale: 0.8
    grid:                            # full cross product
      controller.side_slip.kp: [0.1, 0.3, 0.5]
      scenario.amplitude_rad: [0.08, 0.1, 0.12]
    monte_carlo:                     # `samples` draws per grid point, reproducible by seed
      samples: 50
      seed: 1
      parameters:
        vehicle.chassis.mass_kg: {dist: normal, mean: 318, std: 10}
        vehicle.tyre.road_friction_scale: {dist: uniform, low: 0.5, high: 1.0}
    simulation: {method: rk2}        # Simulation options: sample_time_s, max_step_s, method, limits
    chunk_size: 16                   # runs per task (default: automatic)

Parameter names carry a prefix: ``vehicle.`` + a dotted path of the vehicle file
(``vehicle.chassis.mass_kg``, ``vehicle.tyre.road_friction_scale``), ``controller.`` + a
controller setting (``controller.side_slip.kp``, ``controller.speed.kp_Nm_per_mps``; a
name without its section, ``controller.kp``, is completed when it is unique) or
``scenario.`` + a :class:`~evdiff.scenarios.Scenario` field (``scenario.speed_mps``).
Names are checked when the spec is loaded, and so is every value of ``fixed``, ``grid`` and
a ``choice`` before any run is made: a grid holds no value twice (15 and 15.0 are one
value), and the values of one parameter are all numbers (finite), all booleans or all
text, so a column keeps its type (an error names the column and the value's index). The
ranges are checked by each run, so a value the vehicle or scenario refuses makes that
run fail (its error is recorded) and not the sweep.

What a spec may do: read the vehicle, scenario and sensors files it names, and run the
built-in controllers. A controller given as ``"package.module:Class"`` imports that module,
which runs its code: it is refused unless the caller opts in (``allow_import=True``,
``evdiff sweep --allow-import``), and the object must be a controller class (one with
``reset`` and ``step``).

The number of runs is counted before any is made and refused above ``max_runs``
(:data:`MAX_RUNS` by default; ``--max-runs``); runs are generated one at a time
(:meth:`ResolvedSpec.iter_runs`), never as a whole list.

Every run gets a stable id, a hash of everything that determines it (vehicle data,
controller, scenario, parameter values, simulation options, Monte-Carlo sample index), so
a re-run of the same spec finds the runs already done. Monte-Carlo draws are made per
sample and per parameter from ``SeedSequence(seed, spawn_key=(sample, crc32(name)))``:
raising ``samples`` keeps the earlier samples (and their ids), and adding a parameter does
not change the draws of the others.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import zlib
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from evdiff._yamlfile import problem, read_spec, validation_message as _validation_message, where
from evdiff.errors import EvdiffInputError, SweepSpecError

PREFIXES = ("vehicle.", "controller.", "scenario.")

# Chosen: a million 15-s runs take ~4 CPU-hours here (~15 ms each) and a few hundred MB of
# results; a spec asking for more is likelier a typo (an extra zero, a samples: 1e12) than
# intent. Raise it with max_runs= / --max-runs.
MAX_RUNS = 1_000_000


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Distribution(_Model):
    """One Monte-Carlo parameter: ``normal`` (mean, std, optionally truncated to
    [low, high] by redrawing), ``uniform`` (low, high), ``loguniform`` (low, high > 0) or
    ``choice`` (values, equally likely)."""

    dist: Literal["normal", "uniform", "loguniform", "choice"]
    mean: float | None = None
    std: float | None = Field(default=None, gt=0)
    low: float | None = None
    high: float | None = None
    values: list[Any] | None = None

    @model_validator(mode="after")
    def _check(self):
        need = {"normal": ("mean", "std"), "uniform": ("low", "high"), "loguniform": ("low", "high"),
                "choice": ("values",)}[self.dist]
        allowed = set(need) | ({"low", "high"} if self.dist == "normal" else set())
        for name in ("mean", "std", "low", "high", "values"):
            given = getattr(self, name) is not None
            if name in need and not given:
                raise ValueError(f"a '{self.dist}' distribution needs '{name}'")
            if given and name not in allowed:
                raise ValueError(f"'{name}' does not belong to a '{self.dist}' distribution "
                                 f"(it takes {', '.join(sorted(allowed))})")
        for name in ("mean", "std", "low", "high"):
            v = getattr(self, name)
            if v is not None and not math.isfinite(v):
                raise ValueError(f"'{name}' must be finite, got {v}")
        if self.low is not None and self.high is not None and not self.low < self.high:
            raise ValueError(f"low ({self.low}) must be smaller than high ({self.high})")
        if self.dist == "loguniform" and self.low <= 0:
            raise ValueError(f"a loguniform distribution needs low > 0, got {self.low}")
        if self.dist == "choice" and not self.values:
            raise ValueError("a 'choice' distribution needs a non-empty list of values")
        if self.dist == "normal" and self.low is not None and self.high is not None:
            # redrawing must terminate: refuse bounds that hold almost no probability
            from scipy.stats import norm

            mass = norm.cdf(self.high, self.mean, self.std) - norm.cdf(self.low, self.mean, self.std)
            if mass < 1e-3:
                raise ValueError(f"the bounds [{self.low}, {self.high}] hold only {mass:.1e} of the "
                                 f"normal's probability; widen them or move the mean")
        return self

    def draw(self, rng: np.random.Generator):
        if self.dist == "uniform":
            return float(rng.uniform(self.low, self.high))
        if self.dist == "loguniform":
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        if self.dist == "choice":
            return self.values[int(rng.integers(len(self.values)))]
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        while True:
            v = float(rng.normal(self.mean, self.std))
            if lo <= v <= hi:
                return v


NORMAL_REACH_STD = 6.0
"""How far an untruncated normal is checked: mean +/- 6 std, which a draw passes about once in
1e9 (two-sided 2e-9). A field's bound inside that reach refuses the spec at load, with the
advice to truncate: otherwise the rare draw beyond it fails its run in the middle of a sweep."""


def _support_ends(d: "Distribution") -> list:
    """(name, value, note) of the ends a continuous distribution's draws reach: low and high
    of a uniform or loguniform, the bounds of a truncated normal, and mean -/+
    NORMAL_REACH_STD std on a side a normal leaves open (its note says so, for the error).
    Checked against the parameter's field before any run, so that no draw can fail its run."""
    if d.dist == "choice":
        return []
    if d.dist in ("uniform", "loguniform"):
        return [("low", d.low, ""), ("high", d.high, "")]

    def reach(sign: str, bound):
        if bound is not None:
            return ("low" if sign == "-" else "high"), bound, ""
        v = d.mean + (-1.0 if sign == "-" else 1.0) * NORMAL_REACH_STD * d.std
        return "mean", v, (f" (at {v:g}, mean {sign} {NORMAL_REACH_STD:g} std: an untruncated normal's draws reach "
                           f"it about once in 1e9; truncate it with 'low'/'high' inside the bound)")

    return [reach("-", d.low), reach("+", d.high)]


class MonteCarlo(_Model):
    samples: int = Field(gt=0, description="draws (per grid point, if there is a grid)")
    seed: int = Field(ge=0, description="makes the draws reproducible")
    parameters: dict[str, Distribution] = Field(min_length=1)


class SimulationOptions(_Model):
    """Options handed to :class:`~evdiff.simulation.Simulation` for every run."""

    sample_time_s: float | None = Field(default=None, gt=0)
    max_step_s: float | None = Field(default=None, gt=0)
    method: Literal["rk2", "rk4"] = "rk2"
    limits: dict[str, float] | None = Field(default=None, description="StabilityLimits fields")
    sensors: str | None = Field(default=None, description="the controllers' sensors: ideal, automotive or a file "
                                                          "(default: they see the true states)")
    estimator: str | None = Field(default=None, description="side-slip and speed estimator (kinematic, linear-kf, "
                                                            "ekf, blend; default: the true side slip and speed)")

    @field_validator("limits")
    @classmethod
    def _limits(cls, v):
        if v is not None:
            from dataclasses import fields

            from evdiff.simulation.simulation import StabilityLimits

            known = {f.name for f in fields(StabilityLimits)}
            bad = sorted(set(v) - known)
            if bad:
                raise ValueError(f"unknown stability limit(s) {', '.join(bad)} (known: {', '.join(sorted(known))})")
        return v


class SweepSpec(_Model):
    """A sweep: see the module docstring for the format."""

    name: str = "sweep"
    vehicle: str = "fsae-ev"
    controllers: list[str] = Field(default_factory=lambda: ["side-slip-pid"], min_length=1)
    scenario: str | dict[str, Any] = "step-0.1"
    fixed: dict[str, Any] = Field(default_factory=dict)
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    monte_carlo: MonteCarlo | None = None
    simulation: SimulationOptions = Field(default_factory=SimulationOptions)
    chunk_size: int | None = Field(default=None, gt=0)
    base_dir: str | None = Field(default=None, description="folder relative paths are taken from (set by the loader)")

    @field_validator("controllers", mode="before")
    @classmethod
    def _one_controller(cls, v):
        return [v] if isinstance(v, str) else v

    @field_validator("grid")
    @classmethod
    def _grid_values(cls, v):
        for key, values in v.items():
            if not values:
                raise ValueError(f"grid parameter '{key}' has no values")
        return v

    # -- derived ------------------------------------------------------------------------
    def parameter_names(self) -> list[str]:
        """Every varied or fixed parameter, in the order of the spec."""
        names = list(self.fixed)
        names += [k for k in self.grid if k not in names]
        if self.monte_carlo:
            names += [k for k in self.monte_carlo.parameters if k not in names]
        return names

    @property
    def n_runs(self) -> int:
        n = len(self.controllers) * (self.monte_carlo.samples if self.monte_carlo else 1)
        for values in self.grid.values():
            n *= len(values)
        return n


# -- loading ------------------------------------------------------------------------------
# the union members and wrapped types pydantic names in an error's location (the member it
# tried), which are no part of the field's path in a spec file
NOT_FIELDS = ("str", "dict[str,any]", "bool", "float", "MetricTarget")


def validation_message(err: ValidationError, origin: str, root=None) -> str:
    """One message of a spec file's pydantic ``err`` (sweep and calibration specs alike):
    :func:`evdiff._yamlfile.validation_message` without the union members' names."""
    return _validation_message(err, origin, root, not_fields=NOT_FIELDS)


def load_spec(path: str | Path, allow_import: bool = False, max_runs: int = MAX_RUNS) -> "ResolvedSpec":
    """Load and check a sweep spec file; errors (:class:`SweepSpecError`) name the file,
    the field and its line. ``allow_import``: let ``module:Class`` controllers import
    their module; ``max_runs``: the most runs the spec may make."""
    data, root = read_spec(path, SweepSpecError, "sweep spec")
    return resolve_spec(data, origin=str(path), root=root, allow_import=allow_import, max_runs=max_runs)


def resolve_spec(data, origin: str = "<sweep spec>", root=None, allow_import: bool = False,
                 max_runs: int = MAX_RUNS, check_values: bool = True) -> "ResolvedSpec":
    """Validate a mapping (or a :class:`SweepSpec`) into a :class:`ResolvedSpec`: the one
    path every spec takes, whose errors are :class:`SweepSpecError` naming the origin
    (file) and the field. ``check_values``: each value against its field's bounds before any
    run (off only for a caller that builds the runs at those values itself)."""
    if isinstance(data, SweepSpec):
        spec = data
    else:
        if not isinstance(data, dict):
            raise SweepSpecError(f"{origin}: a sweep spec must be a mapping, got {type(data).__name__}")
        try:
            spec = SweepSpec.model_validate(data)
        except ValidationError as err:
            raise SweepSpecError(validation_message(err, origin, root)) from None
    return ResolvedSpec(spec, origin=origin, root=root, allow_import=allow_import, max_runs=max_runs,
                        check_values=check_values)


def _kind(v) -> str:
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, (int, float, np.number)):
        return "number"
    if isinstance(v, str):
        return "text"
    return type(v).__name__


# -- resolution -----------------------------------------------------------------------------
def _norm(obj):
    """Numbers compare by value in ids: 15 and 15.0 name the same run."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, (int, float, np.number)):
        return float(obj)
    if isinstance(obj, dict):
        return {str(k): _norm(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_norm(v) for v in obj]
    return obj


def _stable_hash(obj) -> str:
    text = json.dumps(_norm(obj), sort_keys=True, separators=(",", ":"), default=repr)
    return hashlib.blake2b(text.encode(), digest_size=8).hexdigest()


def _plain(v):
    """Numpy scalars to Python values (for hashing, pickling and Parquet)."""
    if isinstance(v, np.generic):
        return v.item()
    return v


class ResolvedSpec:
    """A checked spec: the vehicle loaded, parameter names completed, and the runs it
    makes (:meth:`runs`). ``context`` is what every run shares (sent once per chunk)."""

    def __init__(self, spec: SweepSpec, origin: str = "<sweep spec>", root=None, allow_import: bool = False,
                 max_runs: int = MAX_RUNS, check_values: bool = True):
        from evdiff.controllers.registry import resolve as resolve_controller
        from evdiff.parameters.vehicle import load_vehicle
        from evdiff.scenarios.scenario import Scenario, load_scenario

        self.spec, self.origin, self.root = spec, origin, root
        base = Path(spec.base_dir) if spec.base_dir else Path.cwd()

        def fail(loc, msg):
            raise SweepSpecError(f"{where(origin, root, loc)}: field '{'.'.join(map(str, loc))}': {msg}")

        # vehicle: a preset name or a path relative to the spec file
        vname = spec.vehicle
        cand = base / vname
        try:
            self.vehicle = load_vehicle(cand if (cand.suffix and cand.exists()) else vname)
        except EvdiffInputError as exc:
            fail(("vehicle",), str(exc))

        # controllers: built-in names or importable "module:Class" (with the caller's opt-in)
        for i, c in enumerate(spec.controllers):
            try:
                resolve_controller(c, allow_import=allow_import)  # the one resolver (controllers.registry)
            except ValueError as exc:
                fail(("controllers", i), str(exc))
        if len(set(spec.controllers)) != len(spec.controllers):
            fail(("controllers",), "a controller is listed twice")

        # base scenario
        if isinstance(spec.scenario, dict):
            try:
                scen = Scenario.model_validate(spec.scenario)
            except ValidationError as err:
                e = err.errors()[0]
                loc = ("scenario", *e["loc"])
                fail(loc, problem(e, show_input=False))
        else:
            cand = base / spec.scenario
            try:
                scen = load_scenario(cand if (cand.suffix and cand.exists()) else spec.scenario)
            except EvdiffInputError as exc:
                fail(("scenario",), str(exc))
        self.scenario = scen
        self._scenario_fields = set(Scenario.model_fields) - {"name"}

        # parameter names: check and complete
        settings = self._controller_settings()
        self.columns: dict[str, str] = {}  # name as written -> canonical column name
        sections = [("fixed", spec.fixed), ("grid", spec.grid),
                    ("monte_carlo", spec.monte_carlo.parameters if spec.monte_carlo else {})]
        for section, params in sections:
            for key in params:
                loc = (section, "parameters", key) if section == "monte_carlo" else (section, key)
                canon = self._canonical(key, settings, fail, loc)
                twin = next((k for k, c in self.columns.items() if c == canon and k != key), None)
                if twin is not None:
                    fail(loc, f"'{key}' names the same parameter as '{twin}' ({canon})")
                if key in self.columns and section != "fixed" and key in spec.fixed:
                    fail(loc, f"'{key}' is both fixed and varied")
                if section == "monte_carlo" and key in spec.grid:
                    fail(loc, f"'{key}' is both on the grid and drawn by the Monte-Carlo")
                self.columns[key] = canon
        self._check_values(fail)
        self.n_runs = spec.n_runs
        if self.n_runs > max_runs:
            sizes = [f"{len(spec.controllers)} controllers"] + [f"{len(v)} {k}" for k, v in spec.grid.items()]
            if spec.monte_carlo:
                sizes.append(f"{spec.monte_carlo.samples} samples")
            fail(("grid",) if spec.grid else ("monte_carlo", "samples"),
                 f"the spec makes {self.n_runs:.3g} runs ({' x '.join(sizes)}), more than the limit of "
                 f"{max_runs} runs; raise it with --max-runs (max_runs= in Python) if you mean it")
        if check_values:
            self._check_each_value(fail)
        self._check_simulation(fail)
        self.context = {
            "vehicle": self.vehicle.model_dump(mode="json"),
            "scenario": self.scenario.model_dump(mode="json"),
            "simulation": spec.simulation.model_dump(mode="json"),
        }
        hashed = {**self.context, "vehicle": {k: v for k, v in self.context["vehicle"].items() if k != "base_dir"},
                  # runs without sensing keep the ids they had before sensing existed (resume still skips them)
                  "simulation": {k: v for k, v in self.context["simulation"].items()
                                 if not (k in ("sensors", "estimator") and v is None)}}
        self.context_id = _stable_hash(hashed)
        self.context["id"] = self.context_id

    def _check_values(self, fail) -> None:
        """Every value of fixed, grid and a choice distribution, before any run is made:
        no grid value twice, and one kind (finite numbers, booleans or text) per column."""
        spec = self.spec
        by_column: dict[str, list] = {}  # column -> [(loc, value)]
        for k, v in spec.fixed.items():
            by_column.setdefault(self.columns[k], []).append((("fixed", k), v))
        for k, vs in spec.grid.items():
            seen = {}
            for i, v in enumerate(vs):
                key = json.dumps(_norm(v), sort_keys=True, default=repr)
                if key in seen:
                    fail(("grid", k, i), f"value {v!r} (index {i}) is the same as index {seen[key]}: "
                                         f"a grid lists each value once")
                seen[key] = i
                by_column.setdefault(self.columns[k], []).append((("grid", k, i), v))
        if spec.monte_carlo:
            for k, d in spec.monte_carlo.parameters.items():
                if d.dist == "choice":
                    for i, v in enumerate(d.values):
                        by_column.setdefault(self.columns[k], []).append((("monte_carlo", "parameters", k, "values", i), v))
                else:
                    by_column.setdefault(self.columns[k], []).append((("monte_carlo", "parameters", k), 0.0))
        for col, items in by_column.items():
            for loc, v in items:
                if _kind(v) == "number" and not math.isfinite(float(v)):
                    fail(loc, f"value {v!r} of '{col}' is not a finite number")
            items = [(loc, v) for loc, v in items if v is not None]  # null (a default) goes with any kind
            if not items:
                continue
            first_loc, first = items[0]
            for loc, v in items[1:]:
                if _kind(v) != _kind(first):
                    where = f"index {loc[-1]}" if isinstance(loc[-1], int) else "a value"
                    fail(loc, f"{where} of '{col}' is {_kind(v)} ({v!r}) while its other values are "
                              f"{_kind(first)}s ({first!r} at {'.'.join(map(str, first_loc))})")

    def _each_value(self):
        """(column, loc, value, note) of every fixed and grid value, every choice of a draw and
        each end a continuous draw reaches (:func:`_support_ends`; ``note`` says where such a
        value comes from, for the error; "" otherwise)."""
        spec = self.spec
        for k, v in spec.fixed.items():
            yield self.columns[k], ("fixed", k), v, ""
        for k, vs in spec.grid.items():
            for i, v in enumerate(vs):
                yield self.columns[k], ("grid", k, i), v, ""
        for k, d in (spec.monte_carlo.parameters.items() if spec.monte_carlo else ()):
            for i, v in enumerate(d.values if d.dist == "choice" else ()):
                yield self.columns[k], ("monte_carlo", "parameters", k, "values", i), v, ""
            for name, v, note in _support_ends(d):
                yield self.columns[k], ("monte_carlo", "parameters", k, name), v, note

    def _check_each_value(self, fail) -> None:
        """Each value against its own field's bounds and plausible range, on the base with the
        fixed values, before any run is made (a speed of 1e6 m/s on the grid failed each of
        its runs, after compiling). Only an error of that field itself refuses the spec: one
        of a combination (an onset past a duration another grid value lengthens) is the
        runs' to report."""
        from evdiff.controllers.registry import make_controller, names
        from evdiff.scenarios.scenario import Scenario

        fixed = {self.columns[k]: v for k, v in self.spec.fixed.items()}
        vehicle_fixed = {c.split(".", 1)[1]: v for c, v in fixed.items() if c.startswith("vehicle.")}
        try:
            vehicle = self.vehicle.replace(**vehicle_fixed) if vehicle_fixed else self.vehicle
        except EvdiffInputError as exc:
            key = next((k for k in self.spec.fixed if f"field '{self.columns[k].split('.', 1)[1]}'" in str(exc)), None)
            fail(("fixed", key) if key else ("fixed",), str(exc))
        scen = {**self.scenario.model_dump(), **{c.split(".", 1)[1]: v for c, v in fixed.items()
                                                 if c.startswith("scenario.")}}
        builtin = [c for c in self.spec.controllers if c in names()]
        for col, loc, v, note in self._each_value():  # note: where a value a draw reaches comes from
            prefix, key = col.split(".", 1)
            if prefix == "scenario":
                try:
                    Scenario.model_validate({**scen, key: v})
                except ValidationError as err:
                    own = [e for e in err.errors() if e["loc"] and str(e["loc"][0]) == key]
                    if own:
                        fail(loc, f"{v!r}: {problem(own[0], show_input=False)}{note}")
            elif prefix == "vehicle":
                try:
                    vehicle.replace(**{key: v})
                except EvdiffInputError as exc:
                    if f"field '{key}'" in str(exc):
                        fail(loc, str(exc) + note)
            else:
                for c in builtin:  # (a user's class takes its settings as it likes)
                    try:
                        make_controller(c, **{key: v}).settings(vehicle)
                    except ValueError as exc:
                        if f": setting '{key}':" in str(exc):  # not "unknown setting": another's section
                            fail(loc, str(exc) + note)

    def _check_simulation(self, fail) -> None:
        """The simulation options every run takes, once before any run (a bad sensors file, an
        unknown estimator or a 10 s sample time failed each run): the sensors as the runs load
        them, the estimator by name, the sample time by the vehicle file's rule for it."""
        from evdiff.sensing.estimators.registry import estimator
        from evdiff.sensing.sensors import load_sensors

        sim = self.spec.simulation
        checks = [(("simulation", "sensors"), sim.sensors, load_sensors),
                  (("simulation", "estimator"), sim.estimator, estimator),
                  (("simulation", "sample_time_s"), sim.sample_time_s,
                   lambda ts: self.vehicle.replace(**{"controllers.sample_time_s": ts}))]
        for loc, value, check in checks:
            if value is not None:
                try:
                    check(value)
                except EvdiffInputError as exc:
                    fail(loc, str(exc))

    def _controller_settings(self) -> set[str]:
        from evdiff.controllers.registry import make_controller, names

        settings = set()
        for name in (c for c in self.spec.controllers if c in names()):
            settings |= set(make_controller(name).settings(self.vehicle))
        return settings - {"sample_time_s"}

    def _own_sections(self) -> set[str]:
        from evdiff.controllers.registry import controller_class, names

        return {sec for c in self.spec.controllers if c in names() for sec in controller_class(c).SECTIONS}

    def _canonical(self, key: str, settings: set[str], fail, loc) -> str:
        if not key.startswith(PREFIXES):
            fail(loc, f"parameter '{key}' must start with one of {', '.join(PREFIXES)} "
                      f"(e.g. vehicle.chassis.mass_kg, controller.side_slip.kp, scenario.amplitude_rad)")
        prefix, rest = key.split(".", 1)
        if prefix == "vehicle":
            from evdiff.parameters.vehicle import parameter_path

            try:  # the vehicle schema decides, so a free mapping's new key (tyre.scaling.LKY) is one
                return f"vehicle.{parameter_path(rest)}"
            except EvdiffInputError as exc:
                fail(loc, str(exc))
        if prefix == "scenario":
            if rest not in self._scenario_fields:
                fail(loc, f"'{rest}' is not a scenario field (fields: {', '.join(sorted(self._scenario_fields))})")
            return key
        # controller settings
        if rest == "sample_time_s":
            fail(loc, "the controller's sample time is a vehicle parameter: use vehicle.controllers.sample_time_s")
        if all(":" in c for c in self.spec.controllers):
            return key  # settings of a user's controller class: passed on as written
        if rest in settings:
            return key
        # a short name completes within the sections the spec's controllers read first (another
        # controller's section may have a setting of the same name: yaw_rate_pi.kp, side_slip.kp)
        own = self._own_sections()
        matches = sorted(s for s in settings if s.split(".", 1)[-1] == rest and s.split(".", 1)[0] in own)
        if not matches:
            matches = sorted(s for s in settings if s.split(".", 1)[-1] == rest)
        if len(matches) == 1:
            return f"controller.{matches[0]}"
        if len(matches) > 1:
            fail(loc, f"'{rest}' is ambiguous: give one of {', '.join('controller.' + m for m in matches)}")
        fail(loc, f"'{rest}' is not a controller setting (settings: {', '.join(sorted(settings))})")

    # -- runs -------------------------------------------------------------------------------
    def runs(self) -> list[dict]:
        """All runs of the spec as a list (see :meth:`iter_runs`)."""
        return list(self.iter_runs())

    def iter_runs(self):
        """The runs of the spec, one at a time, in order: grid points (cross product,
        first key slowest), then Monte-Carlo samples, then controllers (fastest). Each
        is a dict ``{run_id, run_index, controller, sample, params: {column: value}}``."""
        spec = self.spec
        fixed = {self.columns[k]: _plain(v) for k, v in spec.fixed.items()}
        gkeys = list(spec.grid)
        mc = spec.monte_carlo
        index = 0
        for point in itertools.product(*(spec.grid[k] for k in gkeys)):
            gparams = {self.columns[k]: _plain(v) for k, v in zip(gkeys, point)}
            samples = range(mc.samples) if mc else [None]
            for s in samples:
                params = dict(fixed)
                params.update(gparams)
                if mc:
                    for name, d in mc.parameters.items():
                        ss = np.random.SeedSequence(mc.seed, spawn_key=(s, zlib.crc32(name.encode())))
                        params[self.columns[name]] = _plain(d.draw(np.random.default_rng(ss)))
                for c in spec.controllers:
                    rid = _stable_hash({"context": self.context_id, "controller": c,
                                        "sample": s, "params": params})
                    yield {"run_id": rid, "run_index": index, "controller": c,
                           "sample": -1 if s is None else s, "params": dict(params)}
                    index += 1

    def column_types(self) -> dict[str, str]:
        """Parquet type of each parameter column: 'float', 'bool' or 'string'."""
        values: dict[str, list] = {}
        for k, v in self.spec.fixed.items():
            values.setdefault(self.columns[k], []).append(v)
        for k, vs in self.spec.grid.items():
            values.setdefault(self.columns[k], []).extend(vs)
        if self.spec.monte_carlo:
            for k, d in self.spec.monte_carlo.parameters.items():
                values.setdefault(self.columns[k], []).extend(d.values if d.dist == "choice" else [0.0])
        out = {}
        for col, vs in values.items():
            if all(isinstance(v, bool) for v in vs):
                out[col] = "bool"
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vs):
                out[col] = "float"
            else:
                out[col] = "string"
        return out
