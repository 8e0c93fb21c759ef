"""Errors evdiff raises for bad input. Each message names the file, the field or line,
and what is wrong, so the user can fix the input without reading a traceback."""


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
