"""``evdiff sweep SPEC.yaml --out DIR``: run a sweep (resumable) and ``evdiff
stability-map``: steer amplitude x speed for each controller, drawn."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from evdiff.cli import app
from evdiff.cli._common import input_errors, parse_floats, print_json
from evdiff.errors import EvdiffInputError

ExecutorOpt = Annotated[str, typer.Option("--executor", help="processes (local worker processes), dask, or serial.")]
SchedulerOpt = Annotated[Optional[str], typer.Option(
    "--scheduler", help="Address of a running Dask scheduler, e.g. tcp://scheduler-host:8786 (with --executor dask); "
                        "without it a LocalCluster is started on 127.0.0.1.")]
WorkersOpt = Annotated[Optional[int], typer.Option(
    "--workers", min=1, help="Worker processes (default: the CPUs available; a LocalCluster's size for dask).")]
NoProgressOpt = Annotated[bool, typer.Option("--no-progress", help="Do not draw the progress bar.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")]


def _check_executor(executor: str, scheduler: Optional[str]) -> None:
    if executor not in ("processes", "dask", "serial"):
        raise EvdiffInputError(f"--executor: '{executor}' is not one of processes, dask, serial")
    if scheduler and executor != "dask":
        raise EvdiffInputError("--scheduler needs --executor dask")


def _summary_lines(s, df) -> list[str]:
    failed_total = int(df["error"].notna().sum()) if len(df) and "error" in df else 0
    lines = [
        f"runs: {s.total} in the spec, {s.computed} done now, {s.skipped} skipped (already in {s.out_dir}), "
        f"{s.failed} failed now ({failed_total} failed in all), {s.unstable} unstable now",
    ]
    if s.computed:
        lines.append(f"speed: {s.runs_per_s:.1f} runs/s on {s.executor}, {s.elapsed_s:.1f} s "
                     f"({s.chunks} chunks of up to {s.chunk_size} runs)")
    if s.quarantined:
        lines.append(f"warning: {len(s.quarantined)} unreadable part files set aside and their runs re-run: "
                     f"{', '.join(s.quarantined)}")
    if s.lost:
        lines.append(f"warning: {s.lost} runs in {len(s.chunk_errors)} chunks could not be run "
                     f"(re-run to retry): {s.chunk_errors[0]}")
    return lines


def _run_guarded(fn):
    try:
        return fn()
    except KeyboardInterrupt:
        typer.echo("interrupted: the chunks finished so far are saved; re-run the same command to resume", err=True)
        raise typer.Exit(code=130) from None
    except RuntimeError as exc:  # an executor failure (a worker died, the scheduler went away)
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(code=1) from None


@app.command()
def sweep(
    spec: Annotated[Path, typer.Argument(help="Sweep spec (YAML): vehicle, controllers, scenario, grid and/or "
                                              "monte_carlo. See examples/sweeps/.", show_default=False)],
    out: Annotated[Path, typer.Option("--out", help="Results directory (Parquet dataset); re-running into the "
                                                    "same directory skips the runs already there.")],
    executor: ExecutorOpt = "processes",
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    chunk_size: Annotated[Optional[int], typer.Option("--chunk-size", min=1, help="Runs per task (default: the "
                                                      "spec's, else automatic).")] = None,
    no_progress: NoProgressOpt = False,
    as_json: JsonOpt = False,
) -> None:
    """Run every run of a sweep spec, in chunks, appending one row per run to DIR."""
    from evdiff.sweeps import Sweep

    with input_errors():
        _check_executor(executor, scheduler)
        sw = Sweep.from_file(spec)
        if out.exists() and not out.is_dir():
            raise EvdiffInputError(f"--out: {out} exists and is not a directory")
    df = _run_guarded(lambda: sw.run(out, executor=executor, workers=workers, scheduler=scheduler,
                                     progress=not no_progress, chunk_size=chunk_size))
    s = sw.summary
    if as_json:
        print_json({**s.as_dict(), "results_dir": str(out)})
        return
    for line in _summary_lines(s, df):
        typer.echo(line)
    typer.echo(f"results: {out} (evdiff.sweeps.load_results or pandas.read_parquet)")


@app.command("stability-map")
def stability_map_cmd(
    vehicle: Annotated[str, typer.Option("--vehicle", help="Preset name or vehicle YAML file.")] = "fsae-ev",
    controllers: Annotated[str, typer.Option("--controllers", help="Comma-separated controllers.")] =
        "equal-torque,ackermann,side-slip-pid",
    scenario: Annotated[str, typer.Option("--scenario", help="step, or sine (the paper's 1/6 Hz sine).")] = "step",
    speeds: Annotated[str, typer.Option("--speeds", help="Comma-separated speeds, m/s.")] = "10,15,20,25",
    amplitudes: Annotated[str, typer.Option("--amplitudes", help="Comma-separated steer amplitudes, rad.")] =
        "0.04,0.06,0.08,0.1,0.12,0.14",
    duration: Annotated[Optional[float], typer.Option("--duration", help="Run length, s (default: onset + the "
                                                      "metric window: 6 s step, 7 s sine).")] = None,
    out: Annotated[Path, typer.Option("--out", help="Directory for the results, the PNG and the summary.")] =
        Path("stability-map"),
    executor: ExecutorOpt = "processes",
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    no_progress: NoProgressOpt = False,
    as_json: JsonOpt = False,
) -> None:
    """Where each controller stays stable over steer amplitude x speed, and its side-slip
    error e_beta: writes DIR/stability_map.png and DIR/stability_map.md."""
    from evdiff.sweeps.stability_map import stability_map

    with input_errors():
        _check_executor(executor, scheduler)
        if scenario not in ("step", "sine"):
            raise EvdiffInputError(f"--scenario: '{scenario}' is not one of step, sine")
        ctrl = [c.strip() for c in controllers.split(",") if c.strip()]
        if not ctrl:
            raise EvdiffInputError("--controllers: no controller given")
        spd = parse_floats(speeds, "--speeds")
        amp = parse_floats(amplitudes, "--amplitudes")
        if duration is not None and not duration > 0:
            raise EvdiffInputError(f"--duration: must be > 0 s, got {duration}")
        result = _run_guarded(lambda: stability_map(
            out, vehicle=vehicle, controllers=ctrl, scenario=scenario, speeds=spd, amplitudes=amp,
            duration_s=duration, executor=executor, workers=workers, scheduler=scheduler,
            progress=not no_progress))
    s = result.summary
    if as_json:
        print_json({**s.as_dict(), "png": str(result.png), "markdown": str(result.markdown)})
        return
    for line in _summary_lines(s, result.results):
        typer.echo(line)
    typer.echo(f"wrote {result.png} and {result.markdown}")
