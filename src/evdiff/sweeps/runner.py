"""One run of a sweep: from its inputs to one result row, and a chunk of runs.

This is what the worker processes execute, so it imports only what a run needs and keeps
per-process caches (the validated base vehicle of each sweep context).

Logging: the metrics (E34-E36: integrals of |beta| and |r* - r| over the window, the
energies over the whole run) need every controller sample, so runs log every sample
(``log_every=1``, which costs no extra right-hand side evaluations; see
``simulation.loop``) and go straight from the log array to
:func:`~evdiff.metrics.compute_metrics`, never through ``to_pandas``. The metrics are
therefore exactly those of the same run made by :func:`evdiff.simulation.simulate`.
"""

from __future__ import annotations

import os
import time

from evdiff.metrics import METRICS

# Parquet type of every column a successful run fills ('float', 'bool', 'string', 'int');
# a failed run has stable False, cause 'error', its error text and null metrics; the metric columns are
# those evdiff.metrics declares.
BASE_COLUMNS = {"run_id": "string", "run_index": "int", "controller": "string", "sample": "int"}
METRIC_COLUMNS = {m.name: m.kind for m in METRICS}
TAIL_COLUMNS = {"rk_steps": "int", "wall_time_s": "float", "error": "string"}

_VEHICLES: dict = {}


def _base_vehicle(context: dict):
    from evdiff.parameters.vehicle import validate_vehicle

    key = context["id"]
    v = _VEHICLES.get(key)
    if v is None:
        if len(_VEHICLES) > 32:
            _VEHICLES.clear()
        v = _VEHICLES[key] = validate_vehicle(dict(context["vehicle"]), origin="sweep vehicle")
    return v


def _make_controller(name: str, settings: dict):
    """The run's controller. A run's name was checked (and an import allowed) when its spec
    was resolved, so the resolver may import here."""
    from evdiff.controllers.registry import resolve

    return resolve(name, allow_import=True)(**settings)


def build_simulation(context: dict, run: dict):
    """The :class:`~evdiff.simulation.Simulation` of one run (raises if an input is refused)."""
    from evdiff.scenarios.scenario import scenario_from_dict
    from evdiff.simulation.simulation import Simulation, StabilityLimits

    veh, ctrl, scen = {}, {}, {}
    for key, value in run["params"].items():
        prefix, rest = key.split(".", 1)
        {"vehicle": veh, "controller": ctrl, "scenario": scen}[prefix][rest] = value
    vehicle = _base_vehicle(context)
    if veh:
        vehicle = vehicle.replace(**veh)
    controller = _make_controller(run["controller"], ctrl)
    scenario = scenario_from_dict({**context["scenario"], **scen}, origin="scenario")
    opts = context["simulation"]
    limits = StabilityLimits(**opts["limits"]) if opts.get("limits") else None
    return Simulation(vehicle, controller, scenario, sample_time_s=opts.get("sample_time_s"),
                      max_step_s=opts.get("max_step_s"), method=opts.get("method", "rk2"),
                      limits=limits, log_every=1, sensors=opts.get("sensors"), estimator=opts.get("estimator"))


def run_one(context: dict, run: dict) -> dict:
    """Run one sweep run; returns its row. An exception becomes the row's ``error``
    ("Type: message") and leaves the metrics empty: a failing run never stops a sweep."""
    t0 = time.perf_counter()
    try:
        sol = build_simulation(context, run).solve()
    except Exception as exc:  # noqa: BLE001 - recorded, by design
        return _error_row(run, exc, t0)
    return _row(run, sol, t0)


def _row(run: dict, sol, t0: float, before_s: float = 0.0) -> dict:
    """The row of a run solved into ``sol``: its inputs, metrics and Runge-Kutta steps
    (an error in the metrics becomes its error row); ``wall_time_s`` is the time since
    ``t0`` and ``before_s``."""
    from evdiff.metrics import compute_metrics

    row = {"run_id": run["run_id"], "run_index": run["run_index"], "controller": run["controller"],
           "sample": run["sample"], **run["params"]}
    try:
        row.update(compute_metrics(sol))
        row["rk_steps"] = int(sol.rk_steps)
        row["error"] = None
    except Exception as exc:  # noqa: BLE001 - recorded, by design
        row = _error_row(run, exc, t0)
    row["wall_time_s"] = before_s + time.perf_counter() - t0
    return row


def _error_row(run: dict, exc: BaseException, t0: float) -> dict:
    msg = str(exc).strip() or repr(exc)
    row = failed_row(run, f"{type(exc).__name__}: {msg}")
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def failed_row(run: dict, error: str) -> dict:
    """The row of a run that raised (or killed its worker): ``error`` is "Type: message";
    it did not stay stable (cause 'error') and its metrics stay empty (null)."""
    return {"run_id": run["run_id"], "run_index": run["run_index"], "controller": run["controller"],
            "sample": run["sample"], **run["params"], "error": error, "stable": False, "cause": "error",
            "window_complete": False, "rk_steps": 0, "wall_time_s": 0.0}


def run_chunk(context: dict, runs: list[dict], batch_size: int | None = None) -> list[dict]:
    """Run a chunk of runs (one executor task); their rows, in order.

    The runs are built one by one, then go through the compiled loop ``batch_size`` at a
    time per combination of plant, driver and controller
    (:func:`evdiff.simulation.batch.solve_batch`; default
    :data:`~evdiff.simulation.batch.DEFAULT_BATCH_SIZE`; a Python controller's run alone);
    ``batch_size`` 1 makes each run alone (:func:`run_one`). Either way a run's row is the
    same, its ``wall_time_s`` aside (in a batch: its build, its share of the batch's loop
    and its metrics): a run that fails to build gets its error row, one that loses
    stability its metrics."""
    from evdiff.simulation.batch import DEFAULT_BATCH_SIZE, solve_batch

    size = DEFAULT_BATCH_SIZE if batch_size is None else int(batch_size)
    if size <= 1:
        return [run_one(context, r) for r in runs]
    rows: list = [None] * len(runs)
    built = []
    for i, run in enumerate(runs):
        t0 = time.perf_counter()
        try:
            sim = build_simulation(context, run)
        except Exception as exc:  # noqa: BLE001 - recorded, by design
            rows[i] = _error_row(run, exc, t0)
            continue
        built.append((i, sim, time.perf_counter() - t0))
    try:
        sols = solve_batch([sim for _, sim, _ in built], batch_size=size)
    except Exception:  # noqa: BLE001 - a run raised (a Python controller's bad torque...): each alone,
        for i, _, _ in built:  # so the error lands in the row of the run that raised, as without batching
            rows[i] = run_one(context, runs[i])
        return rows
    for (i, _, build_s), sol in zip(built, sols):
        rows[i] = _row(runs[i], sol, time.perf_counter(), build_s + sol.wall_time_s)
    return rows


def warm_up() -> float:
    """Load (or compile) the compiled closed loop of every built-in controller with a
    few-millisecond run, so the first real run is at full speed. Returns the seconds."""
    from evdiff.controllers.registry import names
    from evdiff.scenarios.scenario import step
    from evdiff.simulation.simulation import Simulation

    t0 = time.perf_counter()
    scen = step(0.01, onset_s=0.0, duration_s=0.005)
    for name in names():
        Simulation("fsae-ev", name, scen).solve()
    return time.perf_counter() - t0


def worker_id() -> str:
    return f"{os.uname().nodename}:{os.getpid()}" if hasattr(os, "uname") else str(os.getpid())
