"""``evdiff reproduce``: the paper's four tests with all three methods, the table, the
figures, the sensitivity study and REPORT.md (:mod:`evdiff.experiments.reproduce`)."""

from __future__ import annotations

from pathlib import Path

import typer

from evdiff.cli import app
from evdiff.cli._common import input_errors


def _summary(console, result) -> None:
    from rich.table import Table

    from evdiff.experiments.paper import CONTROLLER_LABELS

    table = Table(title=f"Table 2 analogue: {result.vehicle.name}")
    for col, just in (("test", "left"), ("method", "left"), ("e_beta (rad)", "right"), ("e_r (rad/s)", "right"),
                      ("stable", "center"), ("t_loss (s)", "right")):
        table.add_column(col, justify=just)
    for row in result.table2.itertuples(index=False):
        table.add_row(row.scenario, CONTROLLER_LABELS.get(row.controller, row.controller), f"{row.e_beta:.5f}",
                      f"{row.e_r:.5f}", "yes" if row.stable else "[red]no[/red]",
                      "-" if row.stable else f"{row.t_loss:.3f}")
    console.print(table)
    claims = Table(title="claims of docs/metrics.md section 6")
    claims.add_column("claim")
    claims.add_column("verdict")
    claims.add_column("deciding numbers", overflow="fold")
    for c in result.claims:
        verdict = "[green]reproduced[/green]" if c.holds else "[red]not reproduced[/red]"
        claims.add_row(c.id, verdict, c.numbers_text())
    console.print(claims)
    if result.sensitivity is not None:
        sens = result.sensitivity
        grid = Table(title="sensitivity: claims reproduced per point (friction scale / front roll-stiffness share)")
        grid.add_column("point")
        grid.add_column("claims", justify="right")
        grid.add_column("stable runs", justify="right")
        for p in sens.points:
            held = sum(1 for c in sens.claims[p.label] if c.holds)
            stable = sum(1 for r in sens.runs[p.label].values() if r.row["stable"])
            grid.add_row(p.label + (" (as run)" if sens.own[p.label] else ""),
                         f"{held}/{len(sens.claims[p.label])}", f"{stable}/{len(sens.runs[p.label])}")
        console.print(grid)
    n_ok = sum(1 for c in result.claims if c.holds)
    console.print(f"{n_ok} of {len(result.claims)} claims reproduced. Wrote {len(result.files)} files to "
                  f"{result.out_dir} (REPORT.md, table2.csv, figures/) in {result.wall_time_s:.1f} s.",
                  highlight=False)


@app.command()
def reproduce(
    out: Path = typer.Option(Path("results"), "--out", help="folder to write the table, figures and REPORT.md into"),
    vehicle: str = typer.Option("fsae-ev", "--vehicle", help="preset name or path to a vehicle YAML file"),
    no_sensitivity: bool = typer.Option(False, "--no-sensitivity", help="skip the sensitivity study"),
) -> None:
    """Reproduce the paper: four tests x three methods, Table 2, Figures 6-19, the
    claims of its section 6 with verdicts, a sensitivity study and REPORT.md."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from evdiff.experiments.reproduce import count_steps, reproduce as run_reproduce, resolve_vehicle

    console = Console()
    with input_errors():
        resolve_vehicle(vehicle)  # bad input fails before any work
        total = count_steps(not no_sensitivity)
        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      console=Console(stderr=True), transient=False) as bar:
            task = bar.add_task("compiling / loading the simulator", total=total)

            def progress(message: str) -> None:
                bar.update(task, advance=1, description=message[:60])

            result = run_reproduce(out, vehicle, sensitivity=not no_sensitivity, progress=progress)
            bar.update(task, description="done")
    _summary(console, result)
