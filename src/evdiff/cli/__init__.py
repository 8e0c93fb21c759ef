"""The ``evdiff`` command line. Each sub-command lives in its own module of this folder and
registers itself on :data:`app`; this module only assembles them."""

from __future__ import annotations

import importlib
import inspect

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
_COMMAND_MODULES = ("tyre", "linear", "run", "reproduce", "sweep", "maneuver", "calibrate", "compile")


def _register() -> None:
    for name in _COMMAND_MODULES:
        try:
            importlib.import_module(f"evdiff.cli.{name}")
        except ModuleNotFoundError as exc:  # pragma: no cover - only in partial trees
            if exc.name != f"evdiff.cli.{name}":
                raise


def _version(value: bool) -> None:
    if value:
        from evdiff import __version__

        typer.echo(f"evdiff {__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print evdiff's version and exit."),
) -> None:
    """Simulate and compare electronic differentials on an electric race car."""


def _one_line_paragraphs(text: str | None) -> str | None:
    """A docstring's paragraphs each on one line (rich wraps them to the terminal; a
    source line break in the middle of a sentence would show as one)."""
    if not text:
        return text
    paragraphs = inspect.cleandoc(text).split("\n\n")
    return "\n\n".join(" ".join(line.strip() for line in p.splitlines()) for p in paragraphs)


def _unwrap_help() -> None:
    for info in app.registered_commands:
        info.help = _one_line_paragraphs(info.help or inspect.getdoc(info.callback))


_register()
_unwrap_help()


def _show_progress_lines() -> None:
    """The library says what takes long (``compiling the closed loop ...``) on the
    ``evdiff`` logger at INFO; the command line shows those lines on stderr."""
    import logging
    import sys

    log = logging.getLogger("evdiff")
    if not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("evdiff: %(message)s"))
        log.addHandler(handler)
    log.setLevel(logging.INFO)


def main() -> None:
    """Entry point of the console script: evdiff's own process takes one BLAS thread, as
    its sweep workers do (evdiff.sweeps.executors.one_blas_thread has why)."""
    from evdiff.sweeps.executors import one_blas_thread

    _show_progress_lines()
    one_blas_thread()
    app()
