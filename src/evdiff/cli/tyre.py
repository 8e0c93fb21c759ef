"""``evdiff tyre``: evaluate a ``.tir`` tyre at one operating point, or plot its curves."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from evdiff.cli import app
from evdiff._outdir import check_output_folder
from evdiff.cli._common import check_range, input_errors, print_json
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
        typer.Option("--plot", help="Draw Fx(kappa) and Fy(alpha) at 0.5/1/1.5 FNOMIN into a .png, .pdf or .svg file."),
    ] = None,
) -> None:
    """Steady-state Magic Formula forces Fx, Fy (N) and aligning moment Mz (N m); with --json the keys carry their unit (fx_N, alpha_rad, ...)."""
    from evdiff.parameters.tyres import resolve_tyre_path
    from evdiff.tyre import MagicFormula

    with input_errors():
        # every number before the file is read: one error naming the option and its bound
        check_range(kappa, "--kappa", -1.0, 1.0, why="slip ratio; beyond +-1 no tyre file is fitted")
        check_range(alpha, "--alpha", -1.5, 1.5, why="slip angle, rad; |alpha| < pi/2")
        check_range(gamma, "--gamma", -0.5, 0.5, why="inclination, rad (~29 deg)")
        check_range(vx, "--vx", 0.0, 100.0, lo_open=True, why="forward speed, m/s; the steady-state slips need vx > 0")
        check_range(pressure, "--pressure", 0.0, 1e6, lo_open=True, why="Pa")
        check_range(lmux, "--lmux", 0.0, 10.0, lo_open=True, why="a friction scaling factor")
        check_range(lmuy, "--lmuy", 0.0, 10.0, lo_open=True, why="a friction scaling factor")
        check_range(fz, "--fz", 0.0, 1e5, why="vertical load, N; 0 is a lifted wheel")
        if plot is not None:
            check_output_folder(plot.parent if str(plot.parent) else Path("."), "--plot")
            if plot.is_dir():
                raise EvdiffInputError(f"--plot {plot}: is a folder; give a .png file name")
            from evdiff.solution.plotting import FIGURE_FORMATS

            if plot.suffix.lstrip(".").lower() not in FIGURE_FORMATS:
                raise EvdiffInputError(f"--plot {plot}: give a file ending in "
                                       f"{', '.join('.' + f for f in FIGURE_FORMATS)}")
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

        if fz is not None:
            check_range(fz, "--fz", 0.0, 10.0 * model.nominal_load, why="up to 10 FNOMIN of this tyre")
        load = model.nominal_load if fz is None else fz
        pres = model.inflation_pressure if pressure is None else pressure
        fx, fy, mz = model.steady_state(load, kappa, alpha, gamma, vx, pres)

    result = {
        "file": str(model.source),
        "fz_N": load,
        "kappa": kappa,  # a slip ratio, dimensionless
        "alpha_rad": alpha,
        "gamma_rad": gamma,
        "vx_mps": vx,
        "pressure_Pa": pres,
        "lmux": model.coefficient("LMUX"),  # scaling factors, dimensionless
        "lmuy": model.coefficient("LMUY"),
        "fx_N": fx,
        "fy_N": fy,
        "mz_Nm": mz,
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
