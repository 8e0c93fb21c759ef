"""``evdiff reproduce``: the paper's experiments (docs/metrics.md section 6, docs/paper.md) from
end to end, for one car or several side by side. It only orchestrates: the tests and methods
are :mod:`~evdiff.experiments.paper`, the runs and their features
:mod:`~evdiff.experiments.runs`, the verdicts :mod:`~evdiff.experiments.claims`, the paper's
own numbers :mod:`~evdiff.experiments.published`, the reachability bound
:mod:`~evdiff.experiments.bounds`, then :mod:`~evdiff.experiments.sensitivity`,
:mod:`~evdiff.experiments.figures` and :mod:`~evdiff.experiments.report`. Nothing else in
evdiff imports this module but the command line.

``reproduce(out, vehicles)`` runs everything for each vehicle (default
:data:`~evdiff.experiments.paper.PAPER_CARS`) and writes, into ``out``:

- ``REPORT.md``: the results of all cars beside the paper's, explained; then the grip window;
  then the parameters;
- ``table2.csv`` / ``table2.md``: vehicle, scenario, controller, e_beta, e_r with the paper's
  value and the ratio evdiff / paper beside each, stable, t_loss_s (empty for a stable run);
- ``paper_claims.json``: each claim decided on the paper's own Table 2 (null: it does not
  suffice);

and, into ``out/<car>/`` for each car (``<car>`` its name, made unique):

- ``runs.csv``: every metric and feature of every run (what the claims are decided from);
- ``claims.json``: each claim of docs/metrics.md section 6 with its verdict and numbers;
- ``sensitivity.csv`` / ``sensitivity_runs.csv``: the claims at each point of the
  sensitivity grid, and the runs they come from (:mod:`evdiff.experiments.sensitivity`);
- ``grip_window.csv``: the paper's qualitative results at each road grip scanned around the
  car's own (:mod:`evdiff.experiments.window`);
- ``estimated_side_slip.csv``: the paper's controller on estimated side slip;
- ``figures/*.png``: the analogues of the paper's Figures 6-19;
- ``vehicle-used.yaml``: the vehicle exactly as run.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

from evdiff.experiments import bounds as B
from evdiff.experiments import claims as C
from evdiff.experiments import figures as F
from evdiff.experiments import published as P
from evdiff.experiments import report as R
from evdiff.experiments import sensitivity as S
from evdiff.experiments import window as W
from evdiff.experiments.paper import CONTROLLERS, PAPER_CARS, SCENARIOS
from evdiff.experiments.runs import (
    ESTIMATED, Progress, estimated_runs, records, run_matrix, runs_frame, table2_frame,
)


# ---------------------------------------------------------------------------- the study
@dataclass
class CarResult:
    """What :func:`reproduce` produced for one car (``folder`` is relative to ``out_dir``)."""

    label: str
    folder: str
    vehicle: object
    vehicle_path: Path | None
    runs: dict
    table2: object
    claims: list
    sensitivity: object | None
    figures: list
    estimated: list
    step_bounds: dict
    window: object | None = None


@dataclass
class ReproduceResult:
    """What :func:`reproduce` produced (paths are inside ``out_dir``)."""

    out_dir: Path
    cars: list
    table2: object
    paper_claims: dict
    wall_time_s: float
    files: list = field(default_factory=list)


def resolve_vehicle(vehicle) -> tuple[object, Path | None]:
    """A Vehicle and the file it came from (None for an object built in Python)."""
    from evdiff.parameters.vehicle import PRESET_DIR, Vehicle, load_vehicle

    if isinstance(vehicle, Vehicle):
        return vehicle, None
    p = Path(vehicle)
    car = load_vehicle(vehicle)
    if not p.exists() and (PRESET_DIR / f"{p.name}.yaml").exists():
        p = PRESET_DIR / f"{p.name}.yaml"
    return car, p.resolve()


def vehicle_list(vehicles) -> list:
    """``vehicles`` as a list: one preset name, path or Vehicle, or a sequence of them; a
    string may list several, separated by commas."""
    if vehicles is None:
        return list(PAPER_CARS)
    if isinstance(vehicles, (str, Path)) or not hasattr(vehicles, "__iter__"):
        vehicles = [vehicles]
    out = []
    for v in vehicles:
        if isinstance(v, str):
            out += [x.strip() for x in v.split(",") if x.strip()]
        else:
            out.append(v)
    return out


def resolve_vehicles(vehicles) -> list[tuple[str, object, Path | None]]:
    """(label, Vehicle, file) for each of ``vehicles`` (see :func:`vehicle_list`), labels
    unique: the vehicle's name, with -2, -3 ... after a name already taken. Bad input fails
    here, before any run."""
    out, taken = [], set()
    for v in vehicle_list(vehicles):
        car, path = resolve_vehicle(v)
        base = re.sub(r"[^\w.-]+", "-", car.name).strip("-") or "vehicle"
        label, k = base, 2
        while label in taken:
            label, k = f"{base}-{k}", k + 1
        taken.add(label)
        out.append((label, car, path))
    return out


def count_steps(sensitivity: bool, n_vehicles: int = 1) -> int:
    """Units of work :func:`reproduce` reports through ``progress`` (for a progress bar)."""
    n = len(SCENARIOS) * len(CONTROLLERS) + len(SCENARIOS) + F.figure_count()  # + the estimated runs
    if sensitivity:
        n += (S.point_count() + W.point_count()) * len(SCENARIOS) * len(CONTROLLERS)
    return n * n_vehicles + 1


def study_cars(car, sensitivity: bool) -> list:
    """Every variant of ``car`` the study runs its matrix on: the car, and with
    ``sensitivity`` each point of the sensitivity grid and of the grip window (as
    :func:`~evdiff.experiments.sensitivity.run_sensitivity` and
    :func:`~evdiff.experiments.window.run_window` make them)."""
    cars = [car]
    if sensitivity:
        cars += [p.car(car) for p in S.grid(car)]
        cars += [W.grip_car(car, mu) for mu in W.grip_values(car)]
    return cars


def combos(cars, sensitivity: bool = True) -> list:
    """The (vehicle, controller, scenario, sensors, estimator) combinations
    (:class:`evdiff.simulation.Combo`) :func:`reproduce` runs for ``cars`` (what
    :func:`resolve_vehicles` gives): the matrix of every :func:`study_cars` variant, then
    the estimated runs (:data:`~evdiff.experiments.runs.ESTIMATED`). Many build the same
    closed loop; :func:`evdiff.simulation.precompile` compiles each loop once."""
    from evdiff.scenarios import load_scenario
    from evdiff.simulation import Combo

    scenarios = [load_scenario(sc) for sc in SCENARIOS]
    controller, sensors, estimator = ESTIMATED
    out = []
    for _, car, _ in cars:
        out += [Combo(v, c, sc) for v in study_cars(car, sensitivity) for sc in scenarios for c in CONTROLLERS]
        out += [Combo(car, controller, sc, sensors, estimator) for sc in scenarios]
    return out


def _vehicle_dump(car, car_path) -> str:
    import yaml

    from evdiff.parameters.tyres import shipped_tyre_dir

    dump = car.model_dump(exclude={"base_dir"})
    if car.tyre_path().parent.resolve() != shipped_tyre_dir().resolve():
        dump["tyre"]["file"] = str(car.tyre_path())  # so the dump loads from anywhere
    origin = R.vehicle_origin(car, car_path)
    return f"# the vehicle evdiff reproduce ran ({origin})\n" + yaml.safe_dump(dump, sort_keys=False)


def _run_car(label, car, car_path, out: Path, sensitivity: bool, progress) -> CarResult:
    import pandas as pd

    folder = out / label
    folder.mkdir(parents=True, exist_ok=True)
    tag = f"{label}: " if progress is not None else ""
    runs = run_matrix(car, progress, label=tag)
    runs_frame(runs).to_csv(folder / "runs.csv", index=False)
    claim_results = C.evaluate(records(runs))
    (folder / "claims.json").write_text(json.dumps([c.as_dict() for c in claim_results], indent=2))
    (folder / "vehicle-used.yaml").write_text(_vehicle_dump(car, car_path))
    sens = None
    if sensitivity:
        sens = S.run_sensitivity(car, progress=progress, reuse=runs)
        sens.frame().to_csv(folder / "sensitivity.csv", index=False)
        sens.runs_frame().to_csv(folder / "sensitivity_runs.csv", index=False)
    win = None
    if sensitivity:
        win = W.run_window(car, progress=progress, reuse=runs)
        win.frame().to_csv(folder / "grip_window.csv", index=False)
    estimated = estimated_runs(car, progress)
    pd.DataFrame(estimated).to_csv(folder / "estimated_side_slip.csv", index=False)
    figs = F.make_figures(runs, folder / "figures", progress=progress)
    m_max = B.max_yaw_moment_Nm(car)
    bounds = {sc: B.scenario_step_bound(car, runs[(sc, CONTROLLERS[0])].solution.scenario, m_max)
              for sc in SCENARIOS if sc.startswith("step")}
    return CarResult(label, label, car, car_path, runs, table2_frame(runs), claim_results, sens, figs, estimated,
                     bounds, win)


def reproduce(out="results", vehicles=None, *, sensitivity: bool = True,
              progress: Progress | None = None, workers: int | None = None) -> ReproduceResult:
    """Run the paper's four tests with the three methods on each of ``vehicles`` (preset
    names, YAML paths or Vehicles; one or a sequence; default :data:`PAPER_CARS`), evaluate
    the claims on each car and on the paper's own Table 2, run the sensitivity study (unless
    ``sensitivity`` is False), and write the tables, the figures and REPORT.md into ``out``.
    First the closed loops of all its runs (:func:`combos`) not yet in the cache are
    compiled, in ``workers`` processes at once (default: the cores;
    :func:`evdiff.simulation.precompile`)."""
    from evdiff._outdir import check_output_folder
    from evdiff.simulation import precompile

    import pandas as pd

    t_start = time.perf_counter()
    out = check_output_folder(out)
    cars = resolve_vehicles(vehicles)
    precompile(combos(cars, sensitivity), workers=workers)
    out.mkdir(parents=True, exist_ok=True)
    results = [_run_car(label, car, path, out, sensitivity, progress) for label, car, path in cars]

    table = pd.concat([P.with_paper(r.table2).assign(vehicle=r.label) for r in results], ignore_index=True)
    table = table[["vehicle"] + [c for c in table.columns if c != "vehicle"]]
    table.to_csv(out / "table2.csv", index=False)
    (out / "table2.md").write_text(R.table2_side_by_side(results))
    paper_claims = P.claims_on_paper()
    (out / "paper_claims.json").write_text(json.dumps(
        {cid: (None if c is None else c.as_dict()) for cid, c in paper_claims.items()}, indent=2))
    files = ["table2.csv", "table2.md", "paper_claims.json"]
    for r in results:
        files += [f"{r.folder}/{f}" for f in ("runs.csv", "claims.json", "vehicle-used.yaml",
                                              "estimated_side_slip.csv")]
        if r.sensitivity is not None:
            files += [f"{r.folder}/sensitivity.csv", f"{r.folder}/sensitivity_runs.csv", f"{r.folder}/grip_window.csv"]
        files += [f"{r.folder}/figures/{f.file}" for f in r.figures]
    wall = time.perf_counter() - t_start
    R.write_report(out / "REPORT.md", cars=results, paper_claims=paper_claims, wall_time_s=wall)
    files.append("REPORT.md")
    if progress is not None:
        progress("REPORT.md")
    return ReproduceResult(out_dir=out, cars=results, table2=table, paper_claims=paper_claims,
                           wall_time_s=time.perf_counter() - t_start, files=files)
