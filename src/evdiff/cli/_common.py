"""Helpers shared by the sub-commands: one way to print JSON and to turn evdiff's own
input errors into a one-line message and exit code 2 (no traceback for bad input)."""

from __future__ import annotations

import json
import math
from contextlib import contextmanager

import typer

from evdiff._json import jsonable as _clean
from evdiff._yamlfile import quote
from evdiff.errors import EvdiffInputError


def print_json(obj) -> None:
    """Print ``obj`` as JSON; non-finite floats become ``null`` (JSON has no NaN)."""
    typer.echo(json.dumps(_clean(obj), indent=2))


@contextmanager
def input_errors():
    """Report an :class:`EvdiffInputError` as one ``error: ...`` line on stderr, exit code 2."""
    try:
        yield
    except EvdiffInputError as exc:
        text = "; ".join(part.strip() for part in str(exc).splitlines() if part.strip())
        typer.echo(f"error: {text}", err=True)
        raise typer.Exit(code=2) from None


def check_range(value: float | None, option: str, lo: float, hi: float, *, lo_open: bool = False,
                why: str = "") -> None:
    """Refuse an option value that is not a finite number in [lo, hi] (``(lo, hi]`` with
    ``lo_open``), naming the option and the bound; None (not given) passes."""
    if value is None:
        return
    low_ok = value > lo if lo_open else value >= lo
    if not (math.isfinite(value) and low_ok and value <= hi):
        bound = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
        raise EvdiffInputError(f"{option}: must be a finite number in {bound}{f' ({why})' if why else ''}, "
                               f"got {value:g}")


def parse_floats(text: str, option: str, example: str = "") -> list[float]:
    """Numbers of a comma-separated option value; bad input is an EvdiffInputError naming
    the option (``example``, e.g. ``"5,10,15"``, is shown in the message)."""
    hint = f" (give e.g. {option} {example})" if example else ""
    vals = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            vals.append(float(part))
        except ValueError:
            raise EvdiffInputError(f"{option}: {quote(part)} is not a number{hint}") from None
    if not vals:
        raise EvdiffInputError(f"{option}: no values given{hint}")
    return vals
