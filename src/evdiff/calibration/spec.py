"""What a calibration fits: a :class:`CalibrationSpec`, loaded from YAML or built in
Python, checked before any run (see docs/calibration.md for the format)::

    vehicle: fsae-ev
    parameters:                      # what to fit, with bounds (any sweep-able name)
      vehicle.tyre.scaling.LKY: [0.7, 1.6]
      controller.side_slip.ki_per_s: [0.2, 5.0]
    targets:
      - run: {controller: equal-torque, scenario: {kind: step, amplitude_rad: 0.05, speed_mps: 15}}
        series: measured.csv         # time_s plus signal names of a Solution
        weights: {yaw_rate_radps: 1.0, side_slip_rad: 10.0}
      - run: {controller: ackermann, scenario: step-0.12}
        metrics: {stable: false}
      - run: {controller: side-slip-pid, scenario: step-0.1}
        metrics: {e_beta: {value: 0.00392, tolerance: 0.002}}
    optimizer: {method: differential-evolution, max_evaluations: 3000, seed: 1}

Parameter names and the scenario syntax are those of a sweep spec
(:mod:`evdiff.sweeps.spec`); each target is checked by building its run (a one-run sweep)
at the lower and upper bounds, so a value the vehicle or scenario refuses is an error here,
not a failed run later.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from evdiff._yamlfile import read_spec, where
from evdiff.errors import EvdiffInputError, SweepSpecError
from evdiff.sweeps.spec import SimulationOptions, _stable_hash, validation_message


class CalibrationSpecError(EvdiffInputError):
    """A calibration spec is invalid: names the file, the field (and line) and the problem."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RunSpec(_Model):
    controller: str = Field(min_length=1, description="a built-in controller name or 'package.module:Class'")
    scenario: str | dict[str, Any] = Field(description="a sweep spec's scenario: name, YAML path or mapping")


class MetricTarget(_Model):
    """A metric's target value and either a ``tolerance`` (residual (m - value) / tolerance)
    or a ``factor`` (residual ln(m / value) / ln(factor): off by the factor costs 1)."""

    value: float = Field(allow_inf_nan=False)
    tolerance: float | None = Field(default=None, gt=0, allow_inf_nan=False,
                                    description="the residual is (metric - value) / tolerance")
    factor: float | None = Field(default=None, gt=1, allow_inf_nan=False,
                                 description="the residual is ln(metric / value) / ln(factor)")

    @model_validator(mode="after")
    def _one_scale(self):
        if (self.tolerance is None) == (self.factor is None):
            raise ValueError("give either a tolerance or a factor (> 1)")
        if self.factor is not None and not self.value > 0:
            raise ValueError(f"a factor compares ratios: the value must be > 0, got {self.value}")
        return self

    def resolved(self) -> tuple:
        """(value, tolerance) or (value, factor, 'log'): what the cost reads."""
        return (self.value, self.tolerance) if self.factor is None else (self.value, self.factor, "log")


class OrderTarget(_Model):
    """A ranking the runs must show: ``metric`` of the named targets, smallest first, each
    next at least ``ratio`` times the one before (a constraint, one per pair out of order)."""

    metric: str = Field(min_length=1)
    targets: list[str] = Field(min_length=2, description="target names, the smallest metric first")
    ratio: float = Field(default=1.0, ge=1.0, allow_inf_nan=False,
                         description="each next >= ratio x the one before (1: plain order)")


class Target(_Model):
    """One run and what it must show: a measured ``series`` (CSV or Parquet with
    ``time_s``), and/or ``metrics`` (a number or {value, tolerance}; true/false for a
    boolean metric such as ``stable``: a constraint)."""

    name: str | None = None
    run: RunSpec
    series: str | None = None
    weights: dict[str, float] | None = None
    metrics: dict[str, bool | float | MetricTarget] = Field(default_factory=dict)

    @field_validator("weights")
    @classmethod
    def _weights(cls, v):
        for k, w in (v or {}).items():
            if not (math.isfinite(w) and w > 0):
                raise ValueError(f"weight of '{k}' must be a finite number > 0, got {w} (leave a signal out to not fit it)")
        return v


class OptimizerOptions(_Model):
    method: Literal["differential-evolution"] = "differential-evolution"
    max_evaluations: int = Field(default=3000, gt=0, description="cost evaluations in all (DE's generations follow)")
    seed: int = Field(default=1, ge=0)
    popsize: int = Field(default=10, gt=0, description="population per parameter (scipy's popsize)")
    tol: float = Field(default=1e-3, ge=0, description="DE stops when the population's cost spread falls below it")
    polish: bool = Field(default=True, description="finish with L-BFGS-B from the best point (within the budget)")
    penalty: float = Field(default=1e3, gt=0, description="added to the cost per violated constraint (stability target, "
                                                          "a run that lost stability or failed, an order)")
    graded: bool = Field(default=False, description="a violated constraint costs penalty (1 + g), g in [0, 1] how far "
                                                    "it is missed (docs/calibration.md section 2): a direction for DE "
                                                    "while no point is feasible")


class IdentifiabilityOptions(_Model):
    step: float = Field(default=0.01, gt=0, lt=0.5, description="finite-difference step, fraction of each bounds width")
    ratio: float = Field(default=1e-4, gt=0, lt=1, description="identified if its profile curvature is at least this "
                                                               "fraction of the best-determined parameter's")


class CalibrationSpec(_Model):
    name: str = "calibration"
    vehicle: str = "fsae-ev"
    parameters: dict[str, list[float]] = Field(min_length=1)
    targets: list[Target] = Field(min_length=1)
    orders: list[OrderTarget] = Field(default_factory=list)
    optimizer: OptimizerOptions = Field(default_factory=OptimizerOptions)
    identifiability: IdentifiabilityOptions = Field(default_factory=IdentifiabilityOptions)
    simulation: SimulationOptions = Field(default_factory=SimulationOptions)
    base_dir: str | None = Field(default=None, description="folder relative paths are taken from (set by the loader)")


def _signal_names() -> set[str]:
    from evdiff.solution.solution import DERIVED_UNITS, SIGNALS

    return set(SIGNALS) | set(DERIVED_UNITS)


def _read_series(path: Path):
    import pandas as pd

    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    return pd.read_csv(path)


class ResolvedTarget:
    """A checked target: its one-run sweep (``resolved``), measured arrays, weights, metrics."""

    def __init__(self, index, target, resolved, columns, times=None, measured=None, weights=None):
        self.index, self.target, self.resolved, self.columns = index, target, resolved, columns
        self.times, self.measured, self.weights = times, measured or {}, weights or {}
        self.name = target.name or f"{index}: {target.run.controller}, " + (
            target.run.scenario if isinstance(target.run.scenario, str) else
            ", ".join(f"{k} {v}" for k, v in target.run.scenario.items()))
        self.metrics = {}  # name -> bool (constraint), (value, tolerance) or (value, factor, 'log')
        self.record: list[str] = []  # further metrics an order reads
        for k, v in target.metrics.items():
            if isinstance(v, bool):
                self.metrics[k] = v
            elif isinstance(v, MetricTarget):
                self.metrics[k] = v.resolved()
            else:  # a bare number: 5 % of it is the tolerance (chosen: a "close to" a user would accept)
                self.metrics[k] = (float(v), 0.05 * abs(v))

    def payload(self) -> dict:
        """What a worker needs to evaluate this target (plain data, picklable)."""
        out = {"context": self.resolved.context, "controller": self.target.run.controller,
               "times": None if self.times is None else self.times.tolist(),
               "measured": {k: v.tolist() for k, v in self.measured.items()},
               "weights": self.weights, "metrics": self.metrics}
        if self.record:
            out["record"] = list(self.record)
        return out


class ResolvedCalibration:
    """A checked calibration spec: parameter names completed, bounds, targets resolved."""

    def __init__(self, spec: CalibrationSpec, origin: str = "<calibration spec>", root=None):
        from evdiff.metrics import METRICS
        from evdiff.sweeps.runner import build_simulation
        from evdiff.sweeps.spec import resolve_spec

        self.spec, self.origin, self.root = spec, origin, root
        base = Path(spec.base_dir) if spec.base_dir else Path.cwd()

        def fail(loc, msg):
            raise CalibrationSpecError(f"{where(origin, root, loc)}: field '{'.'.join(map(str, loc))}': {msg}")

        # bounds
        self.bounds: list[tuple[float, float]] = []
        for key, b in spec.parameters.items():
            loc = ("parameters", key)
            if len(b) != 2 or not all(math.isfinite(x) for x in b):
                fail(loc, f"bounds must be two finite numbers [low, high], got {b}")
            if not b[0] < b[1]:
                fail(loc, f"empty or inverted bounds [{b[0]}, {b[1]}]: low must be smaller than high")
            self.bounds.append((float(b[0]), float(b[1])))

        # each target's run, as a one-run sweep (controller and scenario checked there)
        runs = []
        for i, t in enumerate(spec.targets):
            try:
                runs.append(resolve_spec({"vehicle": spec.vehicle, "controllers": [t.run.controller],
                                          "scenario": t.run.scenario, "base_dir": str(base),
                                          "simulation": spec.simulation.model_dump()}, origin=origin))
            except SweepSpecError as exc:
                msg = str(exc).removeprefix(f"{origin}: ")
                field, _, rest = msg.removeprefix("field '").partition("': ")
                if not rest:
                    fail(("targets", i, "run"), msg)
                if field == "vehicle":
                    fail(("vehicle",), rest)
                sub = ("controller",) if field.startswith("controllers") else tuple(field.split("."))
                fail(("targets", i, "run", *sub), rest)

        # names: checked as a sweep checks them, against every target's controller
        controllers = list(dict.fromkeys(t.run.controller for t in spec.targets))
        lows = {k: b[0] for k, b in spec.parameters.items()}
        try:
            names_check = resolve_spec({"vehicle": spec.vehicle, "controllers": controllers,
                                        "scenario": "step-0.1", "fixed": lows, "base_dir": str(base),
                                        "simulation": spec.simulation.model_dump()}, origin=origin,
                                       check_values=False)  # the bounds: below, with the run built at each end
        except SweepSpecError as exc:
            msg = str(exc)
            for key in spec.parameters:
                marker = f"field 'fixed.{key}': "
                if marker in msg:
                    fail(("parameters", key), msg.split(marker, 1)[1])
            raise CalibrationSpecError(msg) from None
        self.names = [names_check.columns[k] for k in spec.parameters]
        self.vehicle = names_check.vehicle

        metric_kinds = {m.name: m.kind for m in METRICS}
        signals = _signal_names()
        self.targets: list[ResolvedTarget] = []
        for i, t in enumerate(spec.targets):
            loc = ("targets", i)
            if t.series is None and not t.metrics:
                fail(loc, "a target needs a 'series' file and/or 'metrics'")
            for k, v in t.metrics.items():
                if k not in metric_kinds:
                    fail((*loc, "metrics", k), f"unknown metric '{k}' (metrics: {', '.join(sorted(metric_kinds))})")
                kind = metric_kinds[k]
                if kind == "bool" and not isinstance(v, bool):
                    fail((*loc, "metrics", k), f"'{k}' is true or false, got {v!r}")
                if kind == "float" and isinstance(v, bool):
                    fail((*loc, "metrics", k), f"'{k}' is a number: give a value or {{value, tolerance}}")
                if kind == "float" and not isinstance(v, MetricTarget) and (v == 0 or not math.isfinite(v)):
                    fail((*loc, "metrics", k), f"give {{value: {v}, tolerance: ...}} (a bare number's tolerance is "
                                               f"5 % of it)")
                if kind == "string":
                    fail((*loc, "metrics", k), f"'{k}' is text and cannot be fitted")
            rs = runs[i]
            # the run must build at both ends of the box (values are checked by the model)
            for end in (0, 1):
                params = {n: b[end] for n, b in zip(self.names, self.bounds)}
                try:
                    build_simulation(rs.context, {"controller": t.run.controller, "params": params})
                except Exception as exc:  # noqa: BLE001 - any refusal is the spec's fault
                    fail((*loc, "run"), f"the run cannot be built with the parameters at their "
                                        f"{'lower' if end == 0 else 'upper'} bounds: {exc}")
            times = measured = weights = None
            if t.series is not None:
                p = Path(t.series)
                p = p if p.is_absolute() else base / p
                sloc = (*loc, "series")
                if not p.is_file():
                    fail(sloc, f"{p}: no such series file")
                try:
                    df = _read_series(p)
                except Exception as exc:  # noqa: BLE001
                    fail(sloc, f"{p}: cannot be read as {'Parquet' if p.suffix == '.parquet' else 'CSV'}: {exc}")
                if "time_s" not in df.columns:
                    fail(sloc, f"{p}: has no 'time_s' column (columns: {', '.join(map(str, df.columns))})")
                bad = [c for c in df.columns if c != "time_s" and c not in signals]
                if bad:
                    fail(sloc, f"{p}: unknown signal(s) {', '.join(map(str, bad))} (a Solution's signal names, "
                               f"e.g. yaw_rate_radps, side_slip_rad, vx_mps)")
                if len(df.columns) < 2:
                    fail(sloc, f"{p}: no signal column beside time_s")
                try:
                    arr = df.astype(float)
                except (TypeError, ValueError) as exc:
                    fail(sloc, f"{p}: a value is not a number ({exc})")
                times = arr["time_s"].to_numpy()
                if not np.all(np.isfinite(arr.to_numpy())):
                    fail(sloc, f"{p}: empty or non-finite values")
                if len(times) < 2 or not np.all(np.diff(times) > 0):
                    fail(sloc, f"{p}: time_s must increase strictly (at least 2 rows)")
                dur = rs.scenario.total_duration_s
                if times[0] < 0 or times[-1] > dur + 1e-9:
                    fail(sloc, f"{p}: time_s spans [{times[0]}, {times[-1]}] s, outside the run's [0, {dur}] s")
                cols = [c for c in df.columns if c != "time_s"]
                if t.weights is None:
                    weights = {c: 1.0 for c in cols}
                else:
                    missing = [k for k in t.weights if k not in cols]
                    if missing:
                        fail((*loc, "weights"), f"{', '.join(missing)} not in the series {p.name} "
                                                f"(its signals: {', '.join(cols)})")
                    weights = dict(t.weights)
                measured = {c: arr[c].to_numpy() for c in weights}
            elif t.weights is not None:
                fail((*loc, "weights"), "weights belong to a series target")
            self.targets.append(ResolvedTarget(i, t, rs, self.names, times, measured, weights))

        # orders: a float metric over targets named in this spec
        index = {t.name: i for i, t in enumerate(spec.targets) if t.name}
        self.orders: list[dict] = []
        for j, o in enumerate(spec.orders):
            loc = ("orders", j)
            if metric_kinds.get(o.metric) != "float":
                fail((*loc, "metric"), f"'{o.metric}' is not a numeric metric (metrics: "
                                       f"{', '.join(sorted(k for k, v in metric_kinds.items() if v == 'float'))})")
            for name in o.targets:
                if name not in index:
                    fail((*loc, "targets"), f"no target named '{name}' (give the targets a 'name'; named: "
                                            f"{', '.join(index) or 'none'})")
            if len(set(o.targets)) != len(o.targets):
                fail((*loc, "targets"), "a target appears twice")
            idx = [index[n] for n in o.targets]
            for i in idx:
                if o.metric not in self.targets[i].metrics and o.metric not in self.targets[i].record:
                    self.targets[i].record.append(o.metric)
            self.orders.append({"metric": o.metric, "targets": idx, "ratio": o.ratio})
        self.graded = spec.optimizer.graded
        # the run contexts by their sweep ids (which leave out the machine's paths), the data in full
        self.id = _stable_hash({"parameters": self.names, "bounds": self.bounds,
                                "targets": [{**tg.payload(), "context": tg.resolved.context_id}
                                            for tg in self.targets],
                                "penalty": spec.optimizer.penalty,
                                # only when used, so the ids of specs without them stay as they were
                                **({"orders": self.orders} if self.orders else {}),
                                **({"graded": True} if self.graded else {})})


def load_calibration(path: str | Path) -> ResolvedCalibration:
    """Load and check a calibration spec file; errors (:class:`CalibrationSpecError`)
    name the file, the field and its line."""
    data, root = read_spec(path, CalibrationSpecError, "calibration spec")
    return resolve_calibration(data, origin=str(path), root=root)


def resolve_calibration(data, origin: str = "<calibration spec>", root=None) -> ResolvedCalibration:
    """Validate a mapping (or a :class:`CalibrationSpec`) into a :class:`ResolvedCalibration`."""
    if isinstance(data, CalibrationSpec):
        return ResolvedCalibration(data, origin, root)
    if not isinstance(data, dict):
        raise CalibrationSpecError(f"{origin}: a calibration spec must be a mapping, got {type(data).__name__}")
    try:
        spec = CalibrationSpec.model_validate(data)
    except ValidationError as err:
        raise CalibrationSpecError(validation_message(err, origin, root)) from None
    return ResolvedCalibration(spec, origin, root)
