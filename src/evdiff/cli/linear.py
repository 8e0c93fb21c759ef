"""``evdiff linear``: the linear roll model's steady-state gains, Z coefficients and
eigenvalues (docs/linear-model.md E17, E18, E24, E31, E32) for one speed or a list."""

from __future__ import annotations

import math
from typing import Optional

import typer

from evdiff.cli import app
from evdiff.cli._common import check_range, input_errors, parse_floats, print_json
from evdiff.errors import EvdiffInputError


MAX_SPEEDS = 1000
"""Most speeds one ``--speeds`` takes: 0.1 m/s steps over the whole 0-100 m/s range, and
about a second of linear models; 2e5 speeds (a runaway list) took minutes and printed a
table no terminal holds."""


def _check_speed(v: float, option: str) -> None:
    from evdiff.scenarios.scenario import MAX_SPEED_MPS

    check_range(v, option, 0.0, MAX_SPEED_MPS, lo_open=True, why="speed, m/s")


def _result(lin) -> dict:
    """The JSON object of one speed."""
    return {
        "speed_mps": lin.speed_mps,
        "beta_per_delta": lin.beta_per_delta,
        "yaw_rate_per_delta": lin.yaw_rate_per_delta,
        "roll_per_delta": lin.roll_per_delta,
        "beta_per_dFx": lin.beta_per_dFx,
        "yaw_rate_per_dFx": lin.yaw_rate_per_dFx,
        "dT_star_per_delta": lin.dT_star_per_delta,
        "side_slip_gain": lin.side_slip_gain,
        "neutral_yaw_rate_per_delta": lin.neutral_yaw_rate_per_delta,
        "understeer_gradient": lin.understeer_gradient,
        "Z": list(lin.Z),
        "eigenvalues": [[float(e.real), float(e.imag)] for e in lin.eigenvalues],
        "cornering_stiffness_front_N_per_rad": lin.cornering_stiffness_front,
        "cornering_stiffness_rear_N_per_rad": lin.cornering_stiffness_rear,
        "camber_thrust_front_N_per_rad": lin.camber_thrust_front,
        "camber_thrust_rear_N_per_rad": lin.camber_thrust_rear,
        "roll_steer_front_rad_per_rad": lin.roll_steer_front,
        "roll_steer_rear_rad_per_rad": lin.roll_steer_rear,
        "longitudinal_force_front_N": lin.longitudinal_force_front_N,
        "longitudinal_force_rear_N": lin.longitudinal_force_rear_N,
        "coefficients": dict(lin.coefficients),
    }


# (key, heading with unit, scale, format) of the readable table
_ROWS = (
    ("yaw_rate_per_delta", "r/delta (1/s)", 1.0, "{:.4g}"),
    ("neutral_yaw_rate_per_delta", "vx/l (1/s)", 1.0, "{:.4g}"),
    ("beta_per_delta", "beta/delta (rad/rad)", 1.0, "{:+.4g}"),
    ("roll_per_delta", "phi/delta (rad/rad)", 1.0, "{:+.4g}"),
    ("beta_per_dFx", "beta/dFx (rad/N)", 1.0, "{:+.4g}"),
    ("yaw_rate_per_dFx", "r/dFx (1/(s N))", 1.0, "{:+.4g}"),
    ("dT_star_per_delta", "dT*/delta (N m/rad)", 1.0, "{:+,.0f}"),
    ("dT_star_per_delta", "dT*/delta (N m/deg)", math.pi / 180, "{:+.4g}"),
    ("side_slip_gain", "Z0 R/Z2 (N m/rad)", 1.0, "{:+.4g}"),
    ("understeer_gradient", "K_us (deg/g)", 9.81 * 180 / math.pi, "{:+.3g}"),
    ("max_real_eigenvalue", "max Re(eig) (1/s)", 1.0, "{:+.4g}"),
)


def _print_table(vehicle, models) -> None:
    from rich.console import Console
    from rich.table import Table

    first = models[0]
    table = Table(title=f"linear roll model: {vehicle.name}")
    table.add_column("quantity")
    for lin in models:
        table.add_column(f"{lin.speed_mps:g} m/s", justify="right")
    rows = [lin.summary() for lin in models]
    for key, heading, scale, fmt in _ROWS:
        table.add_row(heading, *(fmt.format(row[key] * scale) for row in rows))
    for i in range(7):
        table.add_row(f"Z{i}", *(f"{row[f'Z{i}']:+.4e}" for row in rows))
    console = Console(width=max(100, 24 + 14 * len(models)))
    console.print(table)
    console.print(
        f"per tyre: C_alpha front {first.cornering_stiffness_front:.0f} N/rad, "
        f"rear {first.cornering_stiffness_rear:.0f} N/rad; C_phi front {first.camber_thrust_front:.0f} N/rad, "
        f"rear {first.camber_thrust_rear:.0f} N/rad; roll steer {first.roll_steer_front:g} / "
        f"{first.roll_steer_rear:g}; straight-running Fx front {first.longitudinal_force_front_N:+.1f} N, "
        f"rear {first.longitudinal_force_rear_N:+.1f} N; R = {first.wheel_radius_m:g} m", highlight=False, soft_wrap=True)


@app.command()
def linear(
    vehicle: str = typer.Option("fsae-ev", "--vehicle", help="preset name or path to a vehicle YAML file"),
    speed: float = typer.Option(15.0, "--speed", help="forward speed, m/s"),
    speeds: Optional[str] = typer.Option(None, "--speeds", help="comma-separated speeds (m/s), e.g. 5,10,15,20"),
    as_json: bool = typer.Option(False, "--json", help="print JSON (an object; a list of objects with --speeds)"),
) -> None:
    """Steady-state gains of the linear roll model: beta/delta, r/delta, phi/delta, the
    zero-side-slip torque difference dT* (E24), the Z coefficients and the eigenvalues."""
    from evdiff.models.linear import LinearModel
    from evdiff.parameters.vehicle import load_vehicle

    with input_errors():
        if speeds is not None:
            values = parse_floats(speeds, "--speeds", "5,10,15")
            if len(values) > MAX_SPEEDS:
                raise EvdiffInputError(f"--speeds: {len(values)} speeds, more than {MAX_SPEEDS} (0.1 m/s steps over "
                                       f"0-100 m/s); give fewer")
            for v in values:
                _check_speed(v, "--speeds")
        else:
            _check_speed(speed, "--speed")
            values = [speed]
        car = load_vehicle(vehicle)
        base = LinearModel.from_vehicle(car, values[0])
        models = [base.with_speed(v) for v in values]
        if as_json:
            results = [_result(lin) for lin in models]
            print_json(results if speeds is not None else results[0])
        else:
            _print_table(car, models)
