"""``evdiff tyre``: evaluate a ``.tir`` tyre at one operating point, or plot its curves."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from evdiff.cli import app
from evdiff.cli._common import input_errors, print_json
from evdiff.errors import EvdiffInputError


@app.command()
def tyre(
    file: Annotated[
        str,
        typer.Argument(
            help="A .tir file, or the name of a shipped tyre (e.g. FSAE_Defaults.tir).",
            show_default=False,
        ),
    ],
    fz: Annotated[
        Optional[float], typer.Option("--fz", help="Vertical load, N (default: FNOMIN).")
    ] = None,
    kappa: Annotated[float, typer.Option("--kappa", help="Longitudinal slip, -.")] = 0.0,
    alpha: Annotated[
        float, typer.Option("--alpha", help="Slip angle, rad (ISO: + gives Fy < 0).")
    ] = 0.0,
    gamma: Annotated[float, typer.Option("--gamma", help="Inclination angle, rad.")] = 0.0,
    vx: Annotated[float, typer.Option("--vx", help="Forward speed, m/s.")] = 15.0,
    pressure: Annotated[
        Optional[float],
        typer.Option("--pressure", help="Inflation pressure, Pa (default: INFLPRES)."),
    ] = None,
    lmux: Annotated[
        Optional[float], typer.Option("--lmux", help="Scaling of the peak Fx friction.")
    ] = None,
    lmuy: Annotated[
        Optional[float], typer.Option("--lmuy", help="Scaling of the peak Fy friction.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object.")] = False,
    plot: Annotated[
        Optional[Path],
        typer.Option("--plot", help="Draw Fx(kappa) and Fy(alpha) at 0.5/1/1.5 FNOMIN into a PNG."),
    ] = None,
) -> None:
    """Steady-state Magic Formula forces Fx, Fy (N) and aligning moment Mz (N m)."""
    from evdiff.parameters.tyres import resolve_tyre_path
    from evdiff.tyre import MagicFormula

    with input_errors():
        overrides = {}
        if lmux is not None:
            overrides["LMUX"] = lmux
        if lmuy is not None:
            overrides["LMUY"] = lmuy
        model = MagicFormula.from_tir(resolve_tyre_path(file), **overrides)

        if plot is not None:
            try:
                out = model.plot(plot)
            except OSError as exc:
                raise EvdiffInputError(f"{plot}: cannot write the plot ({exc.strerror})") from None
            if as_json:
                print_json({"file": str(model.source), "plot": str(out)})
            else:
                typer.echo(f"wrote {out}")
            return

        load = model.nominal_load if fz is None else fz
        pres = model.inflation_pressure if pressure is None else pressure
        fx, fy, mz = model.steady_state(load, kappa, alpha, gamma, vx, pres)

    result = {
        "file": str(model.source),
        "fz": load,
        "kappa": kappa,
        "alpha": alpha,
        "gamma": gamma,
        "vx": vx,
        "pressure": pres,
        "lmux": model.coefficient("LMUX"),
        "lmuy": model.coefficient("LMUY"),
        "fx": fx,
        "fy": fy,
        "mz": mz,
    }
    if as_json:
        print_json(result)
        return
    typer.echo(
        f"{model.source.name}: Fz = {load:g} N, kappa = {kappa:g}, alpha = {alpha:g} rad, "
        f"gamma = {gamma:g} rad, Vx = {vx:g} m/s, p = {pres:g} Pa"
    )
    for name, value, unit in (("Fx", fx, "N"), ("Fy", fy, "N"), ("Mz", mz, "N m")):
        typer.echo(f"  {name} = {value:12.3f} {unit}")
