"""``evdiff reproduce``: the paper's experiments (docs/metrics.md section 6) from end to end. It
only orchestrates: the tests and methods are :mod:`~evdiff.experiments.paper`, the runs
and their features :mod:`~evdiff.experiments.runs`, the verdicts
:mod:`~evdiff.experiments.claims`, then :mod:`~evdiff.experiments.sensitivity`,
:mod:`~evdiff.experiments.figures` and :mod:`~evdiff.experiments.report`. Nothing else in
evdiff imports this module but the command line.

``reproduce(out, vehicle)`` runs everything and writes, into ``out``:

- ``table2.csv`` / ``table2.md``: scenario, controller, e_beta, e_r, stable, t_loss;
- ``runs.csv``: every metric and feature of every run (what the claims are decided from);
- ``claims.json``: each claim of docs/metrics.md section 6 with its verdict and numbers;
- ``sensitivity.csv`` / ``sensitivity_runs.csv``: the claims at each point of the
  sensitivity grid, and the runs they come from (:mod:`evdiff.experiments.sensitivity`);
- ``figures/*.png``: the analogues of the paper's Figures 6-19;
- ``vehicle-used.yaml``: the vehicle exactly as run; ``REPORT.md``: all of it, explained.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from evdiff.experiments import claims as C
from evdiff.experiments import figures as F
from evdiff.experiments import report as R
from evdiff.experiments import sensitivity as S
from evdiff.experiments.paper import CONTROLLERS, SCENARIOS
from evdiff.experiments.runs import (
    Progress, estimated_runs, records, run_matrix, runs_frame, table2_frame, table2_markdown,
)


# ---------------------------------------------------------------------------- the study
@dataclass
class ReproduceResult:
    """What :func:`reproduce` produced (paths are inside ``out_dir``)."""

    out_dir: Path
    vehicle: object
    vehicle_path: Path | None
    runs: dict
    table2: object
    claims: list
    sensitivity: object | None
    figures: list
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


def count_steps(sensitivity: bool) -> int:
    """Units of work :func:`reproduce` reports through ``progress`` (for a progress bar)."""
    n = len(SCENARIOS) * len(CONTROLLERS) + len(SCENARIOS) + F.figure_count() + 1  # + the estimated runs
    if sensitivity:
        n += S.point_count() * len(SCENARIOS) * len(CONTROLLERS)
    return n


def reproduce(out="results", vehicle="fsae-ev", *, sensitivity: bool = True,
              progress: Progress | None = None) -> ReproduceResult:
    """Run the paper's four tests with the three methods on ``vehicle`` (a preset name,
    a YAML path or a Vehicle), evaluate the claims, run the sensitivity study (unless
    ``sensitivity`` is False), and write the table, the figures and REPORT.md into
    ``out``."""
    import yaml

    from evdiff.parameters.tyres import shipped_tyre_dir

    t_start = time.perf_counter()
    car, car_path = resolve_vehicle(vehicle)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = []

    runs = run_matrix(car, progress)
    recs = records(runs)
    table = table2_frame(runs)
    table.to_csv(out / "table2.csv", index=False)
    (out / "table2.md").write_text(table2_markdown(table))
    runs_frame(runs).to_csv(out / "runs.csv", index=False)
    claim_results = C.evaluate(recs)
    (out / "claims.json").write_text(json.dumps([c.as_dict() for c in claim_results], indent=2))
    dump = car.model_dump(exclude={"base_dir"})
    if car.tyre_path().parent.resolve() != shipped_tyre_dir().resolve():
        dump["tyre"]["file"] = str(car.tyre_path())  # so the dump loads from anywhere
    (out / "vehicle-used.yaml").write_text(
        f"# the vehicle evdiff reproduce ran (from {car_path or 'a Vehicle object'})\n"
        + yaml.safe_dump(dump, sort_keys=False))
    files += ["table2.csv", "table2.md", "runs.csv", "claims.json", "vehicle-used.yaml"]

    sens = None
    if sensitivity:
        sens = S.run_sensitivity(car, progress=progress, reuse=runs)
        sens.frame().to_csv(out / "sensitivity.csv", index=False)
        sens.runs_frame().to_csv(out / "sensitivity_runs.csv", index=False)
        files += ["sensitivity.csv", "sensitivity_runs.csv"]

    estimated = estimated_runs(car, progress)
    import pandas as pd

    pd.DataFrame(estimated).to_csv(out / "estimated_side_slip.csv", index=False)
    files.append("estimated_side_slip.csv")

    figs = F.make_figures(runs, out / "figures", progress=progress)
    files += [f"figures/{f.file}" for f in figs]
    wall = time.perf_counter() - t_start
    R.write_report(out / "REPORT.md", vehicle=car, vehicle_path=car_path, runs=runs, table=table,
                   claims=claim_results, sensitivity=sens, figures=figs, wall_time_s=wall, estimated=estimated)
    files.append("REPORT.md")
    if progress is not None:
        progress("REPORT.md")
    return ReproduceResult(out_dir=out, vehicle=car, vehicle_path=car_path, runs=runs, table2=table,
                           claims=claim_results, sensitivity=sens, figures=figs,
                           wall_time_s=time.perf_counter() - t_start, files=files)
