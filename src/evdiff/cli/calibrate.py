"""``evdiff calibrate SPEC.yaml --out DIR``: fit parameters to targets (resumable)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from evdiff.cli import app
from evdiff.cli._common import input_errors, print_json
from evdiff.cli.sweep import ExecutorOpt, JsonOpt, NoProgressOpt, SchedulerOpt, WorkersOpt, _check_executor


@app.command()
def calibrate(
    spec: Annotated[Path, typer.Argument(help="Calibration spec (YAML): vehicle, parameters with bounds, targets, "
                                              "optimizer. See examples/calibration/.", show_default=False)],
    out: Annotated[Path, typer.Option("--out", help="Output folder; re-running into it replays the stored "
                                                    "evaluations and continues.")],
    executor: ExecutorOpt = "processes",
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    max_evaluations: Annotated[Optional[int], typer.Option("--max-evaluations", min=1, help="Cost evaluations in "
                                                           "all (default: the spec's optimizer.max_evaluations).")]
        = None,
    no_progress: NoProgressOpt = False,
    as_json: JsonOpt = False,
) -> None:
    """Fit the spec's parameters to its targets; writes DIR/best.yaml, calibration.json,
    trace.csv, convergence.png and series_<i>.png."""
    from evdiff._outdir import check_output_folder
    from evdiff.calibration import calibrate as run, load_calibration
    from evdiff.calibration.optimise import check_budget

    with input_errors():
        _check_executor(executor, scheduler)
        cal = load_calibration(spec)
        check_budget(cal, max_evaluations)
        check_output_folder(out)
    try:
        res = run(cal, out, executor=executor, workers=workers, scheduler=scheduler,
                  max_evaluations=max_evaluations, progress=not no_progress)
    except KeyboardInterrupt:
        typer.echo(f"interrupted: the evaluations finished so far are stored in {out}; re-run the same command "
                   f"to continue", err=True)
        raise typer.Exit(code=130) from None
    except RuntimeError as exc:  # an executor failure (a worker died, the scheduler went away)
        typer.echo(f"error: {exc}; the evaluations finished so far are stored, re-run to continue", err=True)
        raise typer.Exit(code=1) from None
    if as_json:
        print_json({"parameters": res.parameters, "cost": res.cost, "evaluations": res.evaluations,
                    "simulated": res.simulated, "identifiability": res.identifiability, "out": str(out)})
        return
    typer.echo(f"cost {res.cost:.6g} after {res.evaluations} evaluations ({res.simulated} simulated now, "
               f"{res.replayed} replayed), {res.elapsed_s:.1f} s: {res.message}")
    for name, value in res.parameters.items():
        ident = res.identifiability["parameters"][name]
        verdict = "identified" if ident["identified"] else "NOT identified"
        typer.echo(f"  {name} = {value:.6g}  ({verdict}: profile curvature {ident['profile_curvature']:.3g}, "
                   f"{ident['relative_to_best']:.2g} of the best)")
    typer.echo(f"wrote {', '.join(p.name for p in res.files)} in {out}")
