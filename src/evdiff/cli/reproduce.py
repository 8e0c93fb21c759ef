"""``evdiff reproduce``: the paper's four tests with all three methods, the table, the
figures, the sensitivity study and REPORT.md (:mod:`evdiff.experiments.reproduce`)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from evdiff.cli import app
from evdiff.cli._common import input_errors


def _summary(console, result) -> None:
    from rich.table import Table

    from evdiff.experiments.paper import CONTROLLER_LABELS

    cars = result.cars
    table = Table(title="Table 2 analogue beside the paper's (x = car / paper)")
    table.add_column("test", no_wrap=True)
    table.add_column("method")
    for m, unit in (("e_beta", "rad"), ("e_r", "rad/s")):
        table.add_column(f"{m} paper ({unit})", justify="right")
        for car in cars:
            table.add_column(f"{m} {car.label}", justify="right")
    for car in cars:
        table.add_column(f"stable {car.label}", justify="center")
    rows = result.table2
    for (sc, ctrl), group in rows.groupby(["scenario", "controller"], sort=False):
        cells = [sc, CONTROLLER_LABELS.get(ctrl, ctrl)]
        for m in ("e_beta", "e_r"):
            paper = group[f"{m}_paper"].iloc[0]
            cells.append("-" if paper != paper else f"{paper:.5f}")
            for _, row in group.iterrows():
                ratio = row[f"{m}_ratio"]
                cells.append(f"{row[m]:.5f}" + ("" if ratio != ratio else f" ({ratio:.2f}x)"))
        for _, row in group.iterrows():
            cells.append("yes" if row["stable"] else f"[red]no, {row['t_loss_s']:.3f} s[/red]")
        table.add_row(*cells)
    console.print(table)
    claims = Table(title="claims of docs/metrics.md section 6")
    claims.add_column("claim")
    claims.add_column("paper's Table 2")
    for car in cars:
        claims.add_column(car.label)
    for i, c in enumerate(cars[0].claims):
        paper = result.paper_claims.get(c.id)
        p_text = "-" if paper is None else ("supports" if paper.holds else "[red]does not support[/red]")
        claims.add_row(c.id, p_text, *("[green]reproduced[/green]" if car.claims[i].holds
                                       else "[red]not reproduced[/red]" for car in cars))
    console.print(claims)
    for car in cars:
        if car.sensitivity is None:
            continue
        sens = car.sensitivity
        grid = Table(title=f"{car.label} sensitivity: claims reproduced per point "
                           "(friction scale / front roll-stiffness share)")
        grid.add_column("point")
        grid.add_column("claims", justify="right")
        grid.add_column("stable runs", justify="right")
        for p in sens.points:
            held = sum(1 for c in sens.claims[p.label] if c.holds)
            stable = sum(1 for r in sens.runs[p.label].values() if r.row["stable"])
            grid.add_row(p.label + (" (as run)" if sens.own[p.label] else ""),
                         f"{held}/{len(sens.claims[p.label])}", f"{stable}/{len(sens.runs[p.label])}")
        console.print(grid)
    for car in cars:
        n_ok = sum(1 for c in car.claims if c.holds)
        console.print(f"{car.label}: {n_ok} of {len(car.claims)} claims reproduced.", highlight=False)
    console.print(f"Wrote {len(result.files)} files to {result.out_dir} (REPORT.md, table2.csv, one folder per car) "
                  f"in {result.wall_time_s:.1f} s.", highlight=False)


@app.command()
def reproduce(
    out: Path = typer.Option(Path("results"), "--out", help="folder to write the table, figures and REPORT.md into"),
    vehicle: Optional[list[str]] = typer.Option(
        None, "--vehicle", help="preset name or path to a vehicle YAML file; repeat it or give a comma list to "
        "run several cars side by side (default: the paper's cars, evdiff.experiments.paper.PAPER_CARS)"),
    no_sensitivity: bool = typer.Option(False, "--no-sensitivity", help="skip the sensitivity study"),
    workers: Optional[int] = typer.Option(
        None, "--workers", min=1, help="processes that compile the closed loops not yet cached, at once, before "
        "the runs (default: the cores)"),
) -> None:
    """Reproduce the paper: four tests x three methods on each car, Table 2 beside the
    paper's, Figures 6-19, the claims of its section 6 with verdicts (on each car and on
    the paper's own table), what each car can reach at all, a sensitivity study and REPORT.md."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from evdiff._outdir import check_output_folder
    from evdiff.experiments.reproduce import count_steps, reproduce as run_reproduce, resolve_vehicles
    from evdiff.simulation import PrecompileError

    console = Console()
    with input_errors():
        check_output_folder(out)  # bad input fails before any work
        cars = resolve_vehicles(vehicle)
        total = count_steps(not no_sensitivity, len(cars))
        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      console=Console(stderr=True), transient=False) as bar:
            task = bar.add_task("compiling / loading the simulator", total=total)

            def progress(message: str) -> None:
                bar.update(task, advance=1, description=message[:60])

            try:
                result = run_reproduce(out, vehicle, sensitivity=not no_sensitivity, progress=progress,
                                       workers=workers)
            except PrecompileError as exc:  # a worker compiling ahead of the runs failed: one line
                typer.echo(f"error: {exc}", err=True)
                raise typer.Exit(code=1) from None
            bar.update(task, description="done")
    _summary(console, result)
