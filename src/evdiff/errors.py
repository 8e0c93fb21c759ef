"""Errors evdiff raises for bad input. Each message names the file, the field or line,
and what is wrong, so the user can fix the input without reading a traceback; it quotes
at most :data:`QUOTE_CHARS` characters of the input at fault (:func:`quote`)."""

QUOTE_CHARS = 40
"""Most characters of an input an error message quotes: the offending token, never a line
of a file that may be anything (``evdiff tyre /etc/passwd``) or a whole section."""


def quote(value, limit: int = QUOTE_CHARS) -> str:
    """``repr`` of ``value`` cut to ``limit`` characters; a mapping or a list is described
    by its size, never printed (an alias-expanded one may hold 10^9 values)."""
    if isinstance(value, dict):
        return f"a mapping of {len(value)} keys"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)} values"
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class EvdiffInputError(ValueError):
    """Base class: something the user gave evdiff (a file, an option) is wrong."""


class TirError(EvdiffInputError):
    """A .tir tyre property file cannot be read: names the file and line."""


class VehicleFileError(EvdiffInputError):
    """A vehicle parameter file is invalid: names the file, the field and the problem."""


class ScenarioError(EvdiffInputError):
    """A scenario definition is invalid."""


class RoadError(EvdiffInputError):
    """A road description is invalid: names the field and the problem."""


class SweepSpecError(EvdiffInputError):
    """A sweep specification is invalid."""


class ManeuverError(EvdiffInputError):
    """A test manoeuvre cannot be run as asked (an unknown name, an option out of range)."""


class RunSizeError(EvdiffInputError):
    """A run that cannot be made as asked: too few samples, or a log too large to allocate."""


class InputWarning(UserWarning):
    """An input evdiff reads but that is probably not what was meant (a .tir key given
    twice, a .tir key it does not know): names the file and the line."""
