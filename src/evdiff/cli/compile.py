"""``evdiff compile``: compile the closed loops ahead of the first run, into the disk cache
(:func:`evdiff.simulation.precompile`), as an install step."""

from __future__ import annotations

from typing import Optional

import typer

from evdiff.cli import app
from evdiff.cli._common import input_errors

FIRST_STEPS = (("fsae-ev", "side-slip-pid", "step-0.1"),)
"""What the README's first commands run beyond ``evdiff reproduce`` (``Simulation(car,
"side-slip-pid", step(0.1))``, ``evdiff run --controller side-slip-pid --scenario step``):
the open-loop driver on the preset, the same loop as one of reproduce's, listed so that it
stays compiled if reproduce's runs change."""


def _names(values: list[str] | None) -> list[str]:
    return [x.strip() for v in values or [] for x in v.split(",") if x.strip()]


def _compiled_controllers() -> list[str]:
    """Every registered controller that runs in the compiled loop (a kernel of its own)."""
    from evdiff.controllers.registry import make_controller, names

    return [n for n in names() if make_controller(n).kernel is not None]


def _check_controllers(names: list[str]) -> None:
    from evdiff.controllers.registry import controller_class
    from evdiff.errors import EvdiffInputError

    compiled = _compiled_controllers()
    for n in names:
        try:
            controller_class(n)
        except EvdiffInputError as exc:  # an unknown name: one error naming the option and the built-ins
            raise EvdiffInputError(f"--controllers: {exc}") from None
        if n not in compiled:
            raise EvdiffInputError(f"--controllers: '{n}' runs in Python, not in the compiled loop: there is nothing "
                                   f"to compile (compiled: {', '.join(compiled)})")


def default_combos() -> list:
    """What ``evdiff compile`` compiles by default: every run of ``evdiff reproduce`` (the
    paper's cars, with the sensitivity study) and :data:`FIRST_STEPS`."""
    from evdiff.experiments.reproduce import combos, resolve_vehicles
    from evdiff.simulation import Combo

    return combos(resolve_vehicles(None), sensitivity=True) + [Combo(*c) for c in FIRST_STEPS]


@app.command("compile")
def compile_(
    vehicle: Optional[list[str]] = typer.Option(
        None, "--vehicle", help="also compile for this preset or vehicle YAML file (repeat it or give a comma list), "
        "with --controllers or else the paper's three, on the open-loop step"),
    controllers: Optional[list[str]] = typer.Option(
        None, "--controllers", help="also compile these built-in controllers (comma list), on --vehicle or else "
        "fsae-ev, on the open-loop step"),
    all_: bool = typer.Option(False, "--all", help="also compile every preset with every built-in compiled "
                              "controller on the open-loop step"),
    workers: Optional[int] = typer.Option(None, "--workers", min=1,
                                          help="processes compiling at once (default: the cores)"),
) -> None:
    """Compile the closed loops ahead of the first run (an install step: a fresh clone's
    first run then loads them from the cache instead of compiling). By default what
    `evdiff reproduce` runs, and the README's first commands (fsae-ev, side-slip PID, step);
    --vehicle, --controllers and --all add others. Each loop is compiled once, in parallel
    over the cores; a loop already in the cache is not compiled again."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from evdiff.experiments.paper import CONTROLLERS
    from evdiff.parameters.vehicle import preset_names
    from evdiff.simulation import Combo, PrecompileError, precompile

    with input_errors():
        extra_cars, extra_ctrls = _names(vehicle), _names(controllers)
        _check_controllers(extra_ctrls)
        todo = default_combos()
        if extra_cars or extra_ctrls:
            todo += [Combo(v, c, "step-0.1") for v in extra_cars or ["fsae-ev"] for c in extra_ctrls or CONTROLLERS]
        skipped = []
        if all_:
            from evdiff.errors import EvdiffInputError
            from evdiff.simulation.precompile import simulation

            for combo in (Combo(v, c, "step-0.1") for v in preset_names() for c in _compiled_controllers()):
                try:
                    simulation(combo)  # a controller refuses a layout it cannot drive (ackermann on one axle motor)
                except EvdiffInputError:
                    skipped.append(combo.describe())
                    continue
                todo.append(combo)
        err = Console(stderr=True)
        try:
            with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                          console=err, transient=True) as bar:
                task = bar.add_task("checking the cache", total=len(todo))

                def progress(message: str) -> None:
                    bar.update(task, advance=1, description=message[:70])

                result = precompile(todo, workers=workers, progress=progress)
        except PrecompileError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=1) from None
    if skipped:
        typer.echo(f"--all: skipped {len(skipped)} a controller cannot drive ({', '.join(skipped)})", err=True)
    typer.echo(f"{result.loops} closed loops ready ({len(set(result.compiled))} compiled now, the others cached) "
               f"in {result.wall_time_s:.1f} s; cache: {result.cache_dir}")
