"""``evdiff maneuver NAME``: a standard test manoeuvre (docs/maneuvers/README.md) with one vehicle
and one controller; prints its characteristic values and pass/fail (a table, or JSON with
``--json``) and writes ``result.json`` and its figure with ``--out``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import List, Optional

import typer

from evdiff.cli import app
from evdiff.cli._common import _clean, input_errors, print_json
from evdiff.cli.run import _parse_assignments, build_controller
from evdiff._outdir import check_output_folder

# the command-line flags every manoeuvre may take, and the option each one sets (a
# manoeuvre that has no such option refuses the flag by name)
_FLAGS = {"speed": "speed_mps", "ay": "ay_mps2", "method": "method", "radius": "radius_m",
          "find_max_speed": "find_max_speed", "mu_left": "mu_left", "mu_right": "mu_right"}


@app.command("maneuver")
def maneuver_command(
    name: str = typer.Argument(..., help="the manoeuvre (evdiff maneuver list: all of them)"),
    vehicle: str = typer.Option("fsae-ev", "--vehicle", help="preset name or path to a vehicle YAML file"),
    controller: str = typer.Option(
        "equal-torque", "--controller",
        help="equal-torque, ackermann, side-slip-pid, yaw-rate-pi, ..., or a mechanical baseline: open-differential, "
             "locked-differential, limited-slip-differential (equal torque on the car with that differential), or a "
             "Python class package.module:Class (with --allow-import)"),
    speed: Optional[float] = typer.Option(None, "--speed", help="test or entry speed, m/s"),
    ay: Optional[float] = typer.Option(None, "--ay", help="reference lateral acceleration, m/s^2"),
    method: Optional[str] = typer.Option(None, "--method", help="iso4138: constant-radius or constant-speed"),
    radius: Optional[float] = typer.Option(None, "--radius", help="circle radius, m (iso4138 constant-radius)"),
    find_max_speed: Optional[bool] = typer.Option(None, "--find-max-speed/--no-find-max-speed",
                                                  help="iso3888: search the highest entry speed without a cone hit"),
    mu_left: Optional[float] = typer.Option(None, "--mu-left", help="split grip: left friction factor"),
    mu_right: Optional[float] = typer.Option(None, "--mu-right", help="split grip: right friction factor"),
    options: Optional[List[str]] = typer.Option(None, "--option", help="any option of the manoeuvre KEY=VALUE, repeatable"),
    settings: Optional[List[str]] = typer.Option(None, "--set", help="controller setting KEY=VALUE, repeatable"),
    vehicle_settings: Optional[List[str]] = typer.Option(
        None, "--vehicle-set", help="vehicle value KEY=VALUE by dotted path, repeatable"),
    controllers: Optional[str] = typer.Option(
        None, "--controllers", help="'all': comma-separated controllers and baselines (default open-differential,locked-differential,"
                             "limited-slip-differential,equal-torque,ackermann,side-slip-pid)"),
    sensing: Optional[str] = typer.Option(
        None, "--sensing", help="'all': comma-separated sensing cases, 'truth' (the default) or SENSORS+ESTIMATOR "
                                "(e.g. truth,automotive+ekf,automotive+kinematic)"),
    executor: str = typer.Option("processes", "--executor", help="'all': processes, dask or serial"),
    workers: Optional[int] = typer.Option(None, "--workers", help="'all': worker processes (default: the CPUs)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="'all': address of a Dask scheduler"),
    sensors: Optional[str] = typer.Option(None, "--sensors", help="the controller's sensors: ideal, automotive or a YAML file"),
    estimator: Optional[str] = typer.Option(None, "--estimator", help="side-slip and speed estimator: kinematic, linear-kf, ekf, blend"),
    out: Optional[Path] = typer.Option(None, "--out", help="folder for result.json and the figure ('all': the league table)"),
    allow_import: bool = typer.Option(
        False, "--allow-import", help="let --controller package.module:Class import its module (this runs its code)"),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON"),
    figure_format: str = typer.Option("png", "--figure-format", help="format of the figures with --out: png, pdf or svg"),
) -> None:
    """Run a standard test manoeuvre (ISO 7401, ISO 4138, ISO 3888, sine with dwell, split grip) and report its characteristic values; 'list' names them all."""
    from evdiff.maneuvers import registry
    from evdiff.parameters.baselines import resolve
    from evdiff.parameters.vehicle import load_vehicle

    with input_errors():
        from evdiff.solution.plotting import check_figure_format

        figure_format = check_figure_format(figure_format)
        if name == "list":
            for n in registry.names():
                typer.echo(f"{n:24s} {registry.maneuver(n).DESCRIPTION}")
            from evdiff.controllers.registry import names as controller_names
            from evdiff.parameters.baselines import ALIASES, names as baseline_names

            aliases = {v: k for k, v in ALIASES.items()}
            typer.echo("\ncontrollers (--controller, --controllers): " + ", ".join(controller_names()))
            typer.echo("mechanical baselines (equal torque through that differential on the driven axle): "
                       + ", ".join(f"{b} ({aliases[b]})" for b in baseline_names()))
            return
        if name == "all":
            _league(vehicle, controllers, executor, workers, scheduler, out, as_json,
                    any(v is not None for v in (speed, ay, method, radius, find_max_speed, mu_left, mu_right,
                                                sensors, estimator))
                    or bool(options or settings or vehicle_settings), sensing, allow_import, figure_format)
            return
        if controllers is not None or workers is not None or scheduler is not None or sensing is not None:
            raise registry.ManeuverError(
                "--controllers, --sensing, --workers and --scheduler belong to 'evdiff maneuver all'")
        registry.maneuver(name)  # an unknown name before anything is loaded
        given = dict(speed=speed, ay=ay, method=method, radius=radius, find_max_speed=find_max_speed,
                     mu_left=mu_left, mu_right=mu_right)
        values = {_FLAGS[k]: v for k, v in given.items() if v is not None}
        values.update(_parse_assignments(options, "--option"))
        opts = registry.options(name, **values)
        car = load_vehicle(vehicle)
        changes = _parse_assignments(vehicle_settings, "--vehicle-set")
        if changes:
            car = car.replace(**changes)
        car, controller = resolve(car, controller)  # a mechanical baseline: its car, equal torque
        # the one resolver (controllers.registry.resolve): a name, or module:Class with --allow-import
        ctrl, sample_time = build_controller(controller, _parse_assignments(settings, "--set"), car,
                                             allow_import=allow_import)
        if sample_time is not None:  # a manoeuvre's runs take the vehicle's: --set sample_time_s was ignored
            car = car.replace(**{"controllers.sample_time_s": sample_time})
        if sensors is not None or estimator is not None:
            from evdiff.simulation.sensing import with_sensing

            ctrl = with_sensing(ctrl, "ideal" if sensors is None else sensors, estimator)
        if out is not None:
            check_output_folder(out)
        result = registry.maneuver(name).run(car, ctrl, opts)
        data = _clean(result.to_json())
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            (out / "result.json").write_text(json.dumps(data, indent=2))
            fig = result.figure()
            fig.savefig(out / f"{name}.{figure_format}", dpi=120)
    if as_json:
        print_json(data)
        return
    typer.echo(f"{name}: {result.vehicle} / {result.controller}: "
               + ("passed" if result.passed else "failed" if result.passed is not None else "(no pass/fail)"))
    for key, value in data.items():
        if key in ("maneuver", "vehicle", "controller", "options", "passed"):
            continue
        if isinstance(value, list) and len(value) > 6:
            value = f"[{len(value)} values]"
        typer.echo(f"  {key}: {value}")
    if out is not None:
        typer.echo(f"wrote {out / 'result.json'}, {out / f'{name}.{figure_format}'}")


def _league(vehicle, controllers, executor, workers, scheduler, out, as_json, extra, sensing,
            allow_import: bool = False, figure_format: str = "png") -> None:
    from evdiff.controllers.registry import resolve as resolve_controller
    from evdiff.maneuvers import league, registry
    from evdiff.parameters.baselines import is_baseline

    if extra:
        raise registry.ManeuverError("'evdiff maneuver all' runs every manoeuvre with its default options: "
                                     "drop the manoeuvre and controller options (run one manoeuvre to set them)")
    if out is None:
        raise registry.ManeuverError("'evdiff maneuver all' needs --out DIR (the league table and figures go there)")
    names = [c.strip() for c in (controllers or ",".join(league.DEFAULT_CONTROLLERS)).split(",") if c.strip()]
    for c in names:  # every name before a worker starts; an import only with --allow-import
        if not is_baseline(c):
            try:
                resolve_controller(c, allow_import=allow_import)
            except ValueError as exc:
                raise registry.ManeuverError(f"--controllers {c}: {exc}") from None
    cases = [z.strip() for z in (sensing or "truth").split(",") if z.strip()]
    rows = league.run_league(vehicle, names, out, executor=executor, workers=workers, scheduler=scheduler,
                             sensing=cases, figure_format=figure_format)
    if as_json:
        print_json(rows)
    else:
        typer.echo((out / "league.md").read_text())
        typer.echo(f"wrote {out / 'league.csv'}, {out / 'league.md'}, {out / 'results.json'} and one figure per manoeuvre")
    if rows and all(r["error"] for r in rows):
        raise typer.Exit(code=1)
