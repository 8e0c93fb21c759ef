"""``evdiff run``: one method through one scenario on one vehicle; prints the E34-E36
metrics and the final state (a table, or JSON with ``--json``) and writes the solution,
the metrics and a figure with ``--out``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import List, Optional

import typer

from evdiff.cli import app
from evdiff._outdir import check_output_folder
from evdiff._yamlfile import parse_scalar, problem, quote
from evdiff.cli._common import _clean, input_errors, print_json
from evdiff.errors import EvdiffInputError, ScenarioError


class RunOptionError(EvdiffInputError):
    """An option of ``evdiff run`` is wrong (a controller name, a --set, a number)."""


def _parse_value(text: str, option: str = "--set"):
    """A --set / --vehicle-set value by the rules of the input files (one number parser:
    0.5 and 1e6 -> float, true -> bool, measured -> str; .nan and .inf refused)."""
    return parse_scalar(text, f"{option} value {quote(text)}", RunOptionError)


def _parse_assignments(items: list[str] | None, option: str) -> dict:
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key or not value.strip():
            raise RunOptionError(f"{option} '{item}': give KEY=VALUE, e.g. {option} "
                                 + ("side_slip.kp=0.5" if option == "--set" else "chassis.mass_kg=300"))
        out[key] = _parse_value(value.strip(), option)
    return out


def _check_number(value: float | None, option: str, *, positive: bool = True) -> None:
    if value is None:
        return
    if not math.isfinite(value) or (positive and value <= 0):
        raise RunOptionError(f"{option}: must be a {'positive ' if positive else ''}finite number, got {value}")


def build_scenario(scenario: str, amplitude: float | None, frequency: float | None, speed: float | None,
                   duration: float | None, steer_csv: Path | None = None):
    """The scenario of the options: 'step'/'sine' with --amplitude, a built-in name or a
    YAML file with the given fields replaced, or the steer table of --steer-csv. --duration
    is the total simulated time; the metric window then runs from the onset to its end."""
    from evdiff.scenarios import load_scenario, sine, step
    from evdiff.scenarios import steer_csv as csv_scenario

    from evdiff.scenarios.scenario import MAX_DURATION_S, MAX_SPEED_MPS, MIN_SPEED_MPS

    for value, option in ((frequency, "--frequency"), (speed, "--speed"), (duration, "--duration")):
        _check_number(value, option)
    if speed is not None and not MIN_SPEED_MPS <= speed <= MAX_SPEED_MPS:
        raise RunOptionError(f"--speed {speed:g}: must lie in [{MIN_SPEED_MPS:g}, {MAX_SPEED_MPS:g}] m/s (below "
                             f"{MIN_SPEED_MPS:g} m/s the model is not valid)")
    if duration is not None and duration > MAX_DURATION_S:
        raise RunOptionError(f"--duration {duration:g}: must be at most {MAX_DURATION_S:g} s")
    _check_number(amplitude, "--amplitude", positive=False)
    if steer_csv is not None:
        if amplitude is not None or frequency is not None:
            raise RunOptionError("--amplitude and --frequency do not apply to --steer-csv (the file gives the steer)")
        base = csv_scenario(steer_csv, **({} if speed is None else {"speed_mps": speed}))
    elif scenario in ("step", "sine"):
        if amplitude is None:
            raise RunOptionError(
                f"--scenario {scenario} needs --amplitude (front-wheel steer, rad), e.g. --amplitude 0.1")
        kw = {} if speed is None else {"speed_mps": speed}
        try:
            if scenario == "step":
                if frequency is not None:
                    raise RunOptionError("--frequency applies to --scenario sine only")
                base = step(amplitude, **kw)
            else:
                base = sine(amplitude, **kw, **({} if frequency is None else {"frequency_Hz": frequency}))
        except ValueError as exc:
            if isinstance(exc, EvdiffInputError):
                raise
            raise ScenarioError(f"--scenario {scenario}: {_first_error(exc)}") from None
    else:
        base = load_scenario(scenario)
        changes = {}
        if amplitude is not None:
            changes["amplitude_rad"] = amplitude
        if frequency is not None:
            if base.kind != "sine":
                raise RunOptionError(f"--frequency applies to a sine scenario; '{scenario}' is a {base.kind}")
            changes["frequency_Hz"] = frequency
        if speed is not None:
            changes["speed_mps"] = speed
        if changes:
            base = _revalidate(base, changes, scenario)
    if duration is not None:
        if duration <= base.onset_s:
            raise RunOptionError(f"--duration {duration:g} s must be longer than the steer onset ({base.onset_s:g} s)")
        base = _revalidate(base, {"duration_s": duration, "window_s": duration - base.onset_s}, scenario)
    return base


def _first_error(exc: Exception) -> str:
    errors = getattr(exc, "errors", None)
    if callable(errors):
        try:
            return "; ".join(f"{'.'.join(str(x) for x in e['loc']) or 'value'}: {problem(e, show_input=False)}"
                             for e in errors())
        except Exception:  # pragma: no cover - any pydantic shape
            pass
    return str(exc)


def _revalidate(scenario, changes: dict, origin: str):
    from evdiff.scenarios import scenario_from_dict

    return scenario_from_dict({**scenario.model_dump(), **changes}, origin=origin)


def build_controller(name: str, settings: dict, vehicle, allow_import: bool = False):
    """The controller ``name`` gives (:func:`evdiff.controllers.registry.resolve`: a
    registered name, or ``package.module:Class`` with ``allow_import``) with the --set
    overrides; a built-in one is checked against ``vehicle`` now (so a bad setting is
    reported as input, before the run), a user's class is made with the settings as its
    keyword arguments."""
    from evdiff.controllers.base import BuiltinController
    from evdiff.controllers.registry import resolve

    settings = {k.removeprefix("controllers."): v for k, v in settings.items()}
    sample_time = settings.pop("sample_time_s", None)
    try:
        cls = resolve(name, allow_import=allow_import)
    except ValueError as exc:
        raise RunOptionError(f"--controller {name}: {exc}") from None
    if not issubclass(cls, BuiltinController):
        try:
            controller = cls(**settings)
        except Exception as exc:  # noqa: BLE001 - a user's class: any error of its constructor is input
            raise RunOptionError(f"--controller {name}: cannot make it with the --set values "
                                 f"({type(exc).__name__}: {exc})") from None
        return controller, _sample_time(sample_time, vehicle)
    try:
        controller = cls(**settings)
        resolved = controller.settings(vehicle)
        defaults = cls().settings(vehicle)
        for key, value in resolved.items():
            if value is not defaults[key]:
                _check_setting_type(key, value, defaults[key])
        controller.packed(vehicle)
    except EvdiffInputError:
        raise
    except (ValueError, TypeError) as exc:
        raise RunOptionError(str(exc)) from None
    return controller, _sample_time(sample_time, vehicle)


def _sample_time(sample_time, vehicle):
    """A --set sample_time_s, held to the vehicle file's rules for controllers.sample_time_s
    (> 0, its plausible range unless the vehicle allows implausible values)."""
    if sample_time is not None:
        if not isinstance(sample_time, (int, float)) or isinstance(sample_time, bool) or not sample_time > 0:
            raise RunOptionError(f"--set sample_time_s: must be a positive number of seconds, got {sample_time!r}")
        sample_time = float(sample_time)
        try:
            vehicle.replace(**{"controllers.sample_time_s": sample_time})
        except EvdiffInputError as exc:
            raise RunOptionError(f"--set sample_time_s={sample_time:g}: {exc}") from None
    return sample_time


def _check_setting_type(key: str, value, default) -> None:
    if isinstance(default, bool):
        ok, want = isinstance(value, bool), "true or false"
    elif isinstance(default, (int, float)):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        want = "a finite number"
    else:
        ok, want = isinstance(value, str), "text"
    if not ok:
        raise RunOptionError(f"--set {key}={value!r}: expected {want} (the vehicle file has {default!r})")


def run_result(sol, scenario) -> dict:
    """The JSON object of a run: metrics, final values, controller, scenario, vehicle."""
    return _clean({
        "metrics": sol.metrics(),
        "final": sol.final(),
        "controller": sol.controller,
        "scenario": scenario.model_dump(),
        "vehicle": sol.vehicle_name,
    })


def _print_table(result: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    m, f = result["metrics"], result["final"]

    def num(value, spec: str) -> str:  # a metric of an empty window is None
        return "none" if value is None else format(value, spec)

    sc = result["scenario"]
    title = f"{result['controller']} / {sc['name']} / {result['vehicle']}"
    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rows = [
        ("e_beta (rad)", num(m["e_beta"], ".5f")),
        ("e_r (rad/s)", num(m["e_r"], ".5f")),
        ("stable", "yes" if m["stable"] else f"no: {m['cause']}"),
        ("t_loss (s)", "-" if m["t_loss_s"] is None else f"{m['t_loss_s']:.3f}"),
        ("peak |beta| (rad)", num(m["peak_abs_side_slip_rad"], ".4f")),
        ("peak inner slip ratio", num(m["peak_inner_slip_ratio"], "+.4f")),
        ("peak |T_R - T_L| (N m)", f"{m['peak_abs_torque_difference_Nm']:.1f}"),
        ("final t (s)", f"{f['time_s']:.3f}"),
        ("final beta (rad)", f"{f['side_slip_rad']:+.5f}"),
        ("final yaw rate (rad/s)", f"{f['yaw_rate_radps']:+.4f}"),
        ("final r* (rad/s)", f"{f['yaw_rate_target_radps']:+.4f}"),
        ("final vx (m/s)", f"{f['vx_mps']:.3f}"),
    ]
    for k, v in rows:
        table.add_row(k, v)
    Console().print(table)


@app.command()
def run(
    vehicle: str = typer.Option("fsae-ev", "--vehicle", help="preset name or path to a vehicle YAML file"),
    controller: str = typer.Option("side-slip-pid", "--controller",
                                   help="equal-torque, ackermann, side-slip-pid, yaw-rate-pi, yaw-rate-smc, lqr, mpc, "
                                        "or a mechanical baseline: open-differential, locked-differential, "
                                        "limited-slip-differential (equal torque on the car with that differential), or a Python class "
                                        "package.module:Class (with --allow-import)"),
    scenario: Optional[str] = typer.Option(
        None, "--scenario", help="step or sine (with --amplitude), a built-in name (step-0.1, sine-0.13, ...) or a "
                                 "scenario YAML file (default step-0.1)"),
    amplitude: Optional[float] = typer.Option(None, "--amplitude", help="front-wheel steer amplitude, rad"),
    frequency: Optional[float] = typer.Option(None, "--frequency",
                                              help="sine frequency, Hz (default 1/6: sin(pi t/3))"),
    speed: Optional[float] = typer.Option(None, "--speed", help="speed held by the speed unit, m/s (default 15)"),
    duration: Optional[float] = typer.Option(
        None, "--duration", help="total simulated time, s; the metrics then cover the steer onset to the end "
                                 "(default: onset + 5 s for a step, + 6 s for a sine)"),
    steer_csv: Optional[Path] = typer.Option(
        None, "--steer-csv", help="steer from a CSV file with the columns time_s and steer_rad (linear between the rows, "
                                  "held after the last); replaces --scenario; the metrics start where the steer leaves 0"),
    out: Optional[Path] = typer.Option(None, "--out", help="folder for solution.csv|parquet, metrics.json, run.png|pdf|svg"),
    fmt: str = typer.Option("csv", "--format", help="format of the solution file with --out: csv or parquet"),
    figure_format: str = typer.Option("png", "--figure-format", help="format of the figure with --out: png, pdf or svg"),
    settings: Optional[List[str]] = typer.Option(
        None, "--set", help="controller setting KEY=VALUE, repeatable (e.g. side_slip.kp=0.5, sample_time_s=0.002)"),
    vehicle_settings: Optional[List[str]] = typer.Option(
        None, "--vehicle-set", help="vehicle value KEY=VALUE by dotted path, repeatable (e.g. chassis.mass_kg=300)"),
    sensors: Optional[str] = typer.Option(
        None, "--sensors", help="what the controller's sensors are: ideal, automotive or a sensors YAML file "
                                "(default: the controller sees the true states)"),
    estimator: Optional[str] = typer.Option(
        None, "--estimator", help="side-slip and speed estimator the controller runs on: kinematic, linear-kf, "
                                  "ekf or blend (default: the true side slip and speed)"),
    allow_import: bool = typer.Option(
        False, "--allow-import", help="let --controller package.module:Class import its module (this runs its code)"),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON"),
) -> None:
    """Simulate one electronic differential through one scenario and report the paper's error metrics (E34-E36), stability and the final state."""
    from evdiff.parameters.baselines import resolve
    from evdiff.parameters.vehicle import load_vehicle
    from evdiff.simulation import Simulation

    with input_errors():
        if fmt not in ("csv", "parquet"):
            raise RunOptionError(f"--format must be csv or parquet, got {quote(fmt)}")
        from evdiff.solution.plotting import FIGURE_FORMATS

        if figure_format not in FIGURE_FORMATS:
            raise RunOptionError(f"--figure-format must be {', '.join(FIGURE_FORMATS)}, got {quote(figure_format)}")
        if steer_csv is not None and scenario is not None:
            raise RunOptionError("give --scenario or --steer-csv, not both")
        scenario = "step-0.1" if scenario is None else scenario
        if out is not None:
            check_output_folder(out)  # before anything runs
        car = load_vehicle(vehicle)
        changes = _parse_assignments(vehicle_settings, "--vehicle-set")
        if changes:
            car = car.replace(**changes)
        car, controller = resolve(car, controller)  # a mechanical baseline: its car, and equal torque
        ctrl, sample_time = build_controller(controller, _parse_assignments(settings, "--set"), car,
                                             allow_import=allow_import)
        sc = build_scenario(scenario, amplitude, frequency, speed, duration, steer_csv)
        sol = Simulation(car, ctrl, sc, sample_time_s=sample_time, sensors=sensors, estimator=estimator).solve()
        result = run_result(sol, sc)
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            sol.save(out / f"solution.{fmt}")
            (out / "metrics.json").write_text(json.dumps(result, indent=2))
            sol.plot(out / f"run.{figure_format}")
    if as_json:
        print_json(result)
    else:
        _print_table(result)
        if out is not None:
            typer.echo(f"wrote {out / f'solution.{fmt}'}, {out / 'metrics.json'}, {out / f'run.{figure_format}'}")
