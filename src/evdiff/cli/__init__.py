"""The ``evdiff`` command line. Each sub-command lives in its own module of this folder and
registers itself on :data:`app`; this module only assembles them."""

from __future__ import annotations

import importlib

import typer

app = typer.Typer(
    name="evdiff",
    help="Simulate and compare electronic differentials on an electric race car.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

# Modules that define sub-commands with @app.command(). A module that is not there yet
# (a partial checkout) is skipped rather than breaking every other command.
_COMMAND_MODULES = ("tyre", "linear", "run", "reproduce", "sweep", "maneuver", "calibrate")


def _register() -> None:
    for name in _COMMAND_MODULES:
        try:
            importlib.import_module(f"evdiff.cli.{name}")
        except ModuleNotFoundError as exc:  # pragma: no cover - only in partial trees
            if exc.name != f"evdiff.cli.{name}":
                raise


_register()


def main() -> None:
    """Entry point of the console script."""
    app()
