"""Helpers shared by the sub-commands: one way to print JSON and to turn evdiff's own
input errors into a one-line message and exit code 2 (no traceback for bad input)."""

from __future__ import annotations

import json
from contextlib import contextmanager

import typer

from evdiff._json import jsonable as _clean
from evdiff.errors import EvdiffInputError


def print_json(obj) -> None:
    """Print ``obj`` as JSON; non-finite floats become ``null`` (JSON has no NaN)."""
    typer.echo(json.dumps(_clean(obj), indent=2))


@contextmanager
def input_errors():
    """Report an :class:`EvdiffInputError` as ``error: ...`` on stderr, exit code 2."""
    try:
        yield
    except EvdiffInputError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(code=2) from None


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
            raise EvdiffInputError(f"{option}: '{part}' is not a number{hint}") from None
    if not vals:
        raise EvdiffInputError(f"{option}: no values given{hint}")
    return vals
