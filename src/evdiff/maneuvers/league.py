"""The league table: every manoeuvre for every controller on one vehicle, run in parallel
on the sweep executors (processes or Dask), into ``league.csv`` (one row per manoeuvre and
controller), ``league.md`` (manoeuvre x controller: pass/fail and the key value),
``results.json`` and one figure per manoeuvre with the controllers overlaid.

Each manoeuvre runs with its default options (docs/maneuvers/); a manoeuvre that fails
with an error is a row with its error, never the end of the table. A controller may be a
mechanical baseline (``open-differential``, ``locked-differential``,
``limited-slip-differential``: :mod:`evdiff.parameters.baselines`): its column runs
equal torque on the car with that differential on its driven axle.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import sys
from pathlib import Path

from evdiff._json import jsonable
from evdiff._outdir import check_output_folder
from evdiff.errors import ManeuverError
from evdiff.maneuvers.registry import maneuver, names, options
from evdiff.parameters import baselines

PAPER_CONTROLLERS = ("equal-torque", "ackermann", "side-slip-pid")
DEFAULT_CONTROLLERS = (*baselines.names(), *PAPER_CONTROLLERS)
"""The league's default columns: the three mechanical baselines and the paper's three
controllers (the other registered controllers are added by name: ``controllers=``)."""


def run_task(name: str, vehicle_data: dict, origin: str, controller: str, sensing: str = "truth"):
    """One manoeuvre with one controller (in a worker), seeing the car through ``sensing``
    (:func:`parse_sensing`): its :class:`ManeuverResult`."""
    from evdiff.parameters.vehicle import validate_vehicle
    from evdiff.simulation.sensing import with_sensing
    from evdiff.sweeps.runner import _make_controller

    car, built = baselines.resolve(validate_vehicle(dict(vehicle_data), origin=origin), controller)
    ctrl = _make_controller(built, {})
    spec = parse_sensing(sensing)
    if spec is not None:
        ctrl = with_sensing(ctrl, *spec)
    res = maneuver(name).run(car, ctrl, options(name))
    # the result carries the column's name: a baseline's (not equal torque's), and the sensing it ran with
    label = controller if spec is None else f"{controller} @ {sensing}"
    if res.controller != label:
        res = dataclasses.replace(res, controller=label)
    return res


def parse_sensing(text: str):
    """'truth' (the controller sees the true states: the paper's), 'SENSORS' (sensors,
    true side slip and speed) or 'SENSORS+ESTIMATOR' (e.g. 'automotive+ekf')."""
    text = text.strip()
    if text in ("", "truth"):
        return None
    sensors, _, est = text.partition("+")
    return (sensors, est or None)


def _cell(row: dict) -> str:
    if row["error"]:
        return "error"
    verdict = {True: "pass", False: "FAIL", None: ""}[row["passed"]]
    value = row["value"]
    text = f"{value:.4g}" if isinstance(value, float) and math.isfinite(value) else ("" if value is None else str(value))
    stable = "" if row["stable"] in (True, None) else " (lost)"
    return " ".join(p for p in (verdict, text) if p) + stable or "-"


def _overlay(name: str, results: list):
    """The manoeuvre's figure of several results (its ``figure_many`` if it has one), else
    steer and yaw rate of each controller's first run against time."""
    m = maneuver(name)
    if hasattr(m, "figure_many"):
        return m.figure_many(results)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5.5))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for res in results:
        if not res.solutions:
            continue
        sol = res.solutions[0]
        ax1.plot(sol.t, sol["steer_rad"], label=res.controller)
        ax2.plot(sol.t, sol["yaw_rate_radps"], label=res.controller)
    ax1.set_ylabel("steer delta (rad)")
    ax2.set_ylabel("yaw rate r (rad/s)")
    ax2.set_xlabel("time t (s)")
    ax1.legend(loc="best", fontsize=8)
    fig.suptitle(f"{name}: {results[0].vehicle if results else ''}")
    return fig


def run_league(vehicle, controllers=DEFAULT_CONTROLLERS, out_dir=None, *, maneuvers=None, executor="processes",
               workers: int | None = None, scheduler: str | None = None, progress: bool | None = None,
               sensing=("truth",), figure_format: str = "png"):
    """Every manoeuvre (or those named) for every controller (a registered name, a
    ``package.module:Class`` or a mechanical baseline) on ``vehicle`` (a name, a file or a
    Vehicle), for every ``sensing`` (:func:`parse_sensing`: 'truth',
    'automotive+ekf', ...). Returns the rows (dicts); with ``out_dir`` writes the table,
    the results and the figures there."""
    from evdiff.parameters.vehicle import Vehicle, load_vehicle
    from evdiff.sweeps.executors import make_executor

    car = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    chosen = list(maneuvers) if maneuvers else names()
    if not chosen:
        raise ManeuverError("no manoeuvre is registered")
    for n in chosen:
        maneuver(n)
    # a baseline's column carries its full name; one the car cannot take: one error before anything runs
    controllers = [baselines.canonical(c) if baselines.is_baseline(c) else c for c in controllers]
    for c in controllers:
        baselines.resolve(car, c)
    sensing = list(sensing) or ["truth"]
    for z in sensing:
        spec = parse_sensing(z)
        if spec is not None:
            from evdiff.simulation.sensing import SensingSpec, _check

            _check(SensingSpec(*spec))
    # a controller column per controller and sensing ('side-slip-pid' or 'side-slip-pid @ automotive+ekf')
    columns = [(c, z) for z in sensing for c in controllers]
    controllers = [c if z == "truth" else f"{c} @ {z}" for c, z in columns]
    if not controllers:
        raise ManeuverError("give at least one controller")
    from evdiff.solution.plotting import check_figure_format

    figure_format = check_figure_format(figure_format, "figure_format")
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        check_output_folder(out)
    data = car.model_dump(mode="json")
    tasks = {(n, label): (n, data, f"vehicle {car.name}", c, z)
             for n in chosen for label, (c, z) in zip(controllers, columns)}
    results, rows = {}, []
    if progress is None:
        progress = sys.stderr.isatty()
    from rich.progress import Progress

    with make_executor(executor, workers, scheduler) as ex, Progress(disable=not progress, transient=True) as bar:
        job = bar.add_task("manoeuvres", total=len(tasks))
        for key, res in ex.run_tasks(run_task, tasks):
            results[key] = res
            bar.advance(job)
    for n in chosen:
        key_name = maneuver(n).KEY
        for c in controllers:
            res = results[(n, c)]
            if isinstance(res, BaseException):
                rows.append({"maneuver": n, "controller": c, "passed": None, "stable": None, "key": key_name,
                             "value": None, "error": f"{type(res).__name__}: {res}"})
                continue
            rows.append({"maneuver": n, "controller": c, "passed": res.passed, "stable": res.values.get("stable"),
                         "key": key_name, "value": res.values.get(key_name), "error": ""})
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        _write(out, car.name, chosen, controllers, rows, results, figure_format)
    return rows


def _write(out: Path, vehicle: str, chosen, controllers, rows, results, figure_format: str = "png") -> None:
    with open(out / "league.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    by = {(r["maneuver"], r["controller"]): r for r in rows}
    lines = [f"# League table: {vehicle}", "",
             "Each manoeuvre with its default options (docs/maneuvers/); a cell is pass/FAIL where the "
             "standard has a verdict, then the key value; '(lost)' marks a run that lost stability.", "",
             "| manoeuvre | key value | " + " | ".join(controllers) + " |",
             "|---|---|" + "---|" * len(controllers)]
    for n in chosen:
        lines.append(f"| {n} | {maneuver(n).KEY} | " + " | ".join(_cell(by[(n, c)]) for c in controllers) + " |")
    errors = [r for r in rows if r["error"]]
    if errors:
        lines += ["", "Errors:", ""] + [f"- {r['maneuver']} / {r['controller']}: {r['error']}" for r in errors]
    (out / "league.md").write_text("\n".join(lines) + "\n")
    (out / "results.json").write_text(json.dumps(
        jsonable([res.to_json() for res in results.values() if not isinstance(res, BaseException)]), indent=2))
    for n in chosen:
        ok = [results[(n, c)] for c in controllers if not isinstance(results[(n, c)], BaseException)]
        if ok:
            _overlay(n, ok).savefig(out / f"{n}.{figure_format}", dpi=110)
