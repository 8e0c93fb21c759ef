"""``evdiff sweep SPEC.yaml --out DIR``: run a sweep (resumable) and ``evdiff
stability-map``: steer amplitude x speed for each controller, drawn."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from evdiff.cli import app
from evdiff._outdir import check_output_folder
from evdiff.cli._common import input_errors, parse_floats, print_json
from evdiff.errors import EvdiffInputError
from evdiff.sweeps.executors import DEFAULT_DASK_TIMEOUT_S
from evdiff.sweeps.spec import MAX_RUNS

ExecutorOpt = Annotated[str, typer.Option("--executor", help="processes (local worker processes), dask, or serial.")]
SchedulerOpt = Annotated[Optional[str], typer.Option(
    "--scheduler", help="Address of a running Dask scheduler, e.g. tcp://scheduler-host:8786 (with --executor dask); "
                        "without it a LocalCluster is started on 127.0.0.1.")]
WorkersOpt = Annotated[Optional[int], typer.Option(
    "--workers", min=1, help="Worker processes (default: the CPUs available; a LocalCluster's size for dask).")]
NoProgressOpt = Annotated[bool, typer.Option("--no-progress", help="Do not draw the progress bar.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")]
AllowImportOpt = Annotated[bool, typer.Option(
    "--allow-import", help="Let controllers given as package.module:Class import their module (this runs that "
                           "module's code).")]
MaxRunsOpt = Annotated[int, typer.Option(
    "--max-runs", min=1, help="Refuse a sweep of more runs than this (counted before any run is made).")]
TimeoutOpt = Annotated[float, typer.Option(
    "--timeout", min=0.1, help="Seconds to wait for the Dask scheduler at --scheduler.")]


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
    if s.worker_lost:
        lines.append(f"error: {s.worker_lost} runs killed the worker process running them (stored as failed, "
                     "error 'WorkerLost'); the other runs are saved")
    if s.lost:
        lines.append(f"warning: {s.lost} runs in {len(s.chunk_errors)} chunks could not be run "
                     f"(re-run to retry): {s.chunk_errors[0]}")
    return lines


def _exit_code(s, df) -> int:
    """1 when no run of the spec succeeded (every stored row failed, or none is stored),
    when a run killed its worker, or when runs were lost; else 0 (unstable runs and some
    refused runs are results)."""
    succeeded = int(df["error"].isna().sum()) if len(df) and "error" in df else 0
    return 1 if (succeeded == 0 or s.worker_lost or s.lost) else 0


def _finish(s, df, lines, as_json, extra) -> None:
    code = _exit_code(s, df)
    if as_json:
        print_json({**s.as_dict(), **extra})
    else:
        for line in lines:
            typer.echo(line)
    if code and not (len(df) and "error" in df and df["error"].isna().any()):
        typer.echo(f"error: no run succeeded ({s.total} in the spec): see the 'error' column of the results",
                   err=True)
    if code:
        raise typer.Exit(code=code)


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
    batch_size: Annotated[Optional[int], typer.Option("--batch-size", min=1, help="Runs of one (car, driver, "
                                                      "controller) combination a chunk runs back to back in one "
                                                      "compiled call (default 1: one by one, measured the "
                                                      "fastest on one core; docs/sweeps.md). Results are "
                                                      "the same either way.")] = None,
    no_progress: NoProgressOpt = False,
    as_json: JsonOpt = False,
    allow_import: AllowImportOpt = False,
    max_runs: MaxRunsOpt = MAX_RUNS,
    timeout: TimeoutOpt = DEFAULT_DASK_TIMEOUT_S,
) -> None:
    """Run every run of a sweep spec, in chunks, appending one row per run to DIR. Exits 1
    when no run succeeded or a run killed its worker process."""
    from evdiff.sweeps import Sweep

    with input_errors():
        _check_executor(executor, scheduler)
        check_output_folder(out)
        sw = Sweep.from_file(spec, allow_import=allow_import, max_runs=max_runs)
        df = _run_guarded(lambda: sw.run(out, executor=executor, workers=workers, scheduler=scheduler,
                                         progress=not no_progress, chunk_size=chunk_size, timeout_s=timeout,
                                         batch_size=batch_size))
    s = sw.summary
    lines = [*_summary_lines(s, df), f"results: {out} (evdiff.sweeps.load_results or pandas.read_parquet)"]
    _finish(s, df, lines, as_json, {"results_dir": str(out)})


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
    allow_import: AllowImportOpt = False,
    max_runs: MaxRunsOpt = MAX_RUNS,
    timeout: TimeoutOpt = DEFAULT_DASK_TIMEOUT_S,
    figure_format: Annotated[str, typer.Option("--figure-format", help="Format of the map: png, pdf or svg.")] = "png",
) -> None:
    """Where each controller stays stable over steer amplitude x speed, and its side-slip
    error e_beta: writes DIR/stability_map.png and DIR/stability_map.md (the runs: DIR/runs).
    Exits 1 when no run succeeded or a run killed its worker process."""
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
        from evdiff.solution.plotting import check_figure_format

        figure_format = check_figure_format(figure_format)
        check_output_folder(out)
        result = _run_guarded(lambda: stability_map(
            out, vehicle=vehicle, controllers=ctrl, scenario=scenario, speeds=spd, amplitudes=amp,
            duration_s=duration, executor=executor, workers=workers, scheduler=scheduler,
            progress=not no_progress, allow_import=allow_import, max_runs=max_runs, timeout_s=timeout,
            figure_format=figure_format))
    s = result.summary
    lines = [*_summary_lines(s, result.results), f"wrote {result.png} and {result.markdown}; runs: {out / 'runs'}"]
    _finish(s, result.results, lines, as_json, {"png": str(result.png), "markdown": str(result.markdown),
                                                "results_dir": str(out / "runs")})
