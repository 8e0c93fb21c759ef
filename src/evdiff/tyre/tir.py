"""Reader for ``.tir`` tyre property files (TYDEX/ADAMS format, docs/tyre.md section 9).

What the reader accepts
-----------------------
* ``[SECTION]`` headers; ``KEY = value`` lines; keys are case-insensitive and stored upper
  case (``LFZ0``, an old spelling, is stored as ``LFZO``).
* ``$`` and ``!`` start a comment, on a line of its own or after a value (not inside a
  single-quoted string).
* Values: numbers (a Fortran ``D`` exponent is accepted), single-quoted strings, and bare
  words for the keys that are strings by nature (``[MDI_HEADER]``, ``[UNITS]``,
  ``TYRESIDE``, ``PROPERTY_FILE_FORMAT``, ...). A blank value (``ROAD_INCREMENT =``) means
  "not given": the key is treated as missing and takes its default.
* ``{...}`` table headers; the numeric rows that follow are kept in
  :attr:`TirFile.tables` (by section) and are not otherwise used.
* A key given twice keeps the last value, with an :class:`~evdiff.errors.InputWarning`
  naming both lines (``MASS`` of ``[UNITS]`` is a unit, kept apart in
  :attr:`TirFile.units`, so it does not clash with ``MASS`` of ``[INERTIA]``).

A key the reader does not know (neither a coefficient of
:data:`~evdiff.tyre.coefficients.NAMES` nor one of
:data:`~evdiff.tyre.coefficients.OTHER_KEYS`, e.g. the typo ``PCX1_typo``) is kept but
warned about (:class:`~evdiff.errors.InputWarning`, with its line). A coefficient of
:data:`~evdiff.tyre.coefficients.NEEDED` that the file leaves out is refused when an
evaluator is built (:meth:`TirFile.coefficients`), and so is a non-dimensional coefficient
beyond :data:`~evdiff.tyre.coefficients.MAX_ABS_COEFFICIENT` (``PDY1 = 1e300``).

Anything else (a binary file, a line without ``=`` outside a table, an unterminated quote, a coefficient
that is not a number, ...) raises :class:`~evdiff.errors.TirError` naming the file, the
line and what is wrong; it quotes at most the offending token, cut to 40 characters
(never a whole line of a file that may not be a tyre file at all).

Units
-----
The ``[UNITS]`` section is honoured for the *dimensional* data, which are converted to SI
(m, N, kg, s, rad, Pa): lengths (``UNLOADED_RADIUS``, ``WIDTH``, ``RIM_RADIUS``,
``RIM_WIDTH``, ``BOTTOM_OFFST``), forces (``FNOMIN``, ``FZMIN``, ``FZMAX``), pressures =
force/length^2 (``INFLPRES``, ``NOMPRES``, ``PRESMIN``, ``PRESMAX``), speeds =
length/time (``LONGVL``, ``VXLOW``), stiffnesses = force/length (``VERTICAL_STIFFNESS``,
``LONGITUDINAL_STIFFNESS``, ``LATERAL_STIFFNESS``, ``BOTTOM_STIFF``), damping =
force.time/length (``VERTICAL_DAMPING``), masses and inertias (``MASS``, ``IXX``, ...,
``BELT_*``), ``GRAVITY`` and the input ranges in angle units (``ALPMIN/MAX``,
``CAMMIN/MAX``). An optional ``PRESSURE`` entry of ``[UNITS]`` ('pascal', 'kPa', 'bar',
'psi' ...) overrides force/length^2 for the pressures.

The Magic Formula coefficients themselves (``P*``, ``Q*``, ``R*``, ``S*``, ``L*``,
``BREFF``, ``Q_RE0`` ...) are **not** converted: MF-Tyre defines them as non-dimensional
(loads normalised by ``FNOMIN``, lengths by ``UNLOADED_RADIUS``, angles in radians), so a
file's unit block does not change them. A unit the reader does not know raises
:class:`~evdiff.errors.TirError`.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from evdiff.errors import InputWarning, TirError, quote
from evdiff.tyre.coefficients import (
    DEFAULTS, MAX_ABS_COEFFICIENT, MAX_ABS_PEAK_FRICTION, NAMES, NEEDED, OTHER_KEYS,
)

__all__ = ["TirFile", "read_tir", "SUPPORTED_FITTYP"]

#: FITTYP values whose force and moment equations are implemented (MF 6.1 and 6.2 share
#: them, docs/tyre.md section 8).
SUPPORTED_FITTYP = (61, 62)

# Old spellings of current key names.
_ALIASES = {"LFZ0": "LFZO"}

# Keys whose value is a string by nature; they may be written without quotes.
_STRING_KEYS = frozenset(
    {
        "FILE_TYPE",
        "FILE_FORMAT",
        "TYRESIDE",
        "PROPERTY_FILE_FORMAT",
        "FUNCTION_NAME",
        "TYRE_NAME",
        "TIRE_NAME",
        "COMMENT",
    }
)
# In these sections every value may be a bare word.
_STRING_SECTIONS = frozenset({"MDI_HEADER", "UNITS"})

# Keys that must be numbers: what the evaluator reads, plus FITTYP.
_NUMERIC_KEYS = frozenset(NAMES) | {"FITTYP"}

_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_SECTION_RE = re.compile(r"^\[\s*([A-Za-z0-9_ ]+?)\s*\]$")

# --- units --------------------------------------------------------------------------

_LENGTH = {
    "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0, "m": 1.0,
    "millimeter": 1e-3, "millimeters": 1e-3, "millimetre": 1e-3, "millimetres": 1e-3,
    "mm": 1e-3,
    "centimeter": 1e-2, "centimeters": 1e-2, "centimetre": 1e-2, "centimetres": 1e-2,
    "cm": 1e-2,
    "kilometer": 1e3, "kilometers": 1e3, "km": 1e3,
    "inch": 0.0254, "inches": 0.0254, "in": 0.0254,
    "foot": 0.3048, "feet": 0.3048, "ft": 0.3048,
}  # fmt: skip
_FORCE = {
    "newton": 1.0, "newtons": 1.0, "n": 1.0,
    "kilonewton": 1e3, "kilonewtons": 1e3, "kn": 1e3,
    "pound_force": 4.4482216152605, "lbf": 4.4482216152605,
    "kilogram_force": 9.80665, "kgf": 9.80665,
}  # fmt: skip
_ANGLE = {
    "radian": 1.0, "radians": 1.0, "rad": 1.0,
    "degree": math.pi / 180.0, "degrees": math.pi / 180.0, "deg": math.pi / 180.0,
}  # fmt: skip
_MASS = {
    "kg": 1.0, "kilogram": 1.0, "kilograms": 1.0,
    "gram": 1e-3, "grams": 1e-3, "g": 1e-3,
    "tonne": 1e3, "tonnes": 1e3,
    "pound_mass": 0.45359237, "lbm": 0.45359237,
    "slug": 14.59390294,
}  # fmt: skip
_TIME = {
    "second": 1.0, "seconds": 1.0, "sec": 1.0, "s": 1.0,
    "millisecond": 1e-3, "milliseconds": 1e-3, "ms": 1e-3,
    "minute": 60.0, "minutes": 60.0, "min": 60.0,
    "hour": 3600.0, "hours": 3600.0, "h": 3600.0,
}  # fmt: skip
_PRESSURE = {
    "pascal": 1.0, "pa": 1.0, "kilopascal": 1e3, "kpa": 1e3, "megapascal": 1e6, "mpa": 1e6,
    "bar": 1e5, "psi": 6894.757293168361,
}  # fmt: skip
_UNIT_TABLES = {
    "LENGTH": _LENGTH,
    "FORCE": _FORCE,
    "ANGLE": _ANGLE,
    "MASS": _MASS,
    "TIME": _TIME,
    "PRESSURE": _PRESSURE,
}
_PRESSURE_KEYS = ("INFLPRES", "NOMPRES", "PRESMIN", "PRESMAX")

# Dimension of each converted key as exponents of (length, force, angle, mass, time).
_DIMENSIONS: dict[str, tuple[int, int, int, int, int]] = {}
for _k in ("UNLOADED_RADIUS", "WIDTH", "RIM_RADIUS", "RIM_WIDTH", "BOTTOM_OFFST"):
    _DIMENSIONS[_k] = (1, 0, 0, 0, 0)
for _k in ("FNOMIN", "FZMIN", "FZMAX"):
    _DIMENSIONS[_k] = (0, 1, 0, 0, 0)
for _k in ("INFLPRES", "NOMPRES", "PRESMIN", "PRESMAX"):
    _DIMENSIONS[_k] = (-2, 1, 0, 0, 0)
for _k in ("LONGVL", "VXLOW"):
    _DIMENSIONS[_k] = (1, 0, 0, 0, -1)
for _k in ("VERTICAL_STIFFNESS", "LONGITUDINAL_STIFFNESS", "LATERAL_STIFFNESS", "BOTTOM_STIFF"):
    _DIMENSIONS[_k] = (-1, 1, 0, 0, 0)
_DIMENSIONS["VERTICAL_DAMPING"] = (-1, 1, 0, 0, 1)
for _k in ("MASS", "BELT_MASS"):
    _DIMENSIONS[_k] = (0, 0, 0, 1, 0)
for _k in ("IXX", "IYY", "BELT_IXX", "BELT_IYY"):
    _DIMENSIONS[_k] = (2, 0, 0, 1, 0)
_DIMENSIONS["GRAVITY"] = (1, 0, 0, 0, -2)
for _k in ("ALPMIN", "ALPMAX", "CAMMIN", "CAMMAX"):
    _DIMENSIONS[_k] = (0, 0, 1, 0, 0)
del _k


# Plausible ranges of the dimensional data the evaluator reads, after conversion to SI:
# wide enough for a kart to a truck tyre, narrow enough to catch a unit slip (mm as m).
_PLAUSIBLE_SI = {
    "FNOMIN": (10.0, 1e5, "N"),  # a kart tyre (~500 N) to a truck tyre (~40 kN)
    "UNLOADED_RADIUS": (0.05, 2.0, "m"),
    "NOMPRES": (1e4, 1e7, "Pa"),  # 0.1 to 100 bar
    "INFLPRES": (1e4, 1e7, "Pa"),
    "LONGVL": (0.1, 200.0, "m/s"),
    "VXLOW": (0.0, 100.0, "m/s"),
}


@dataclass(frozen=True)
class TirFile:
    """The content of one ``.tir`` file, converted to SI.

    Attributes
    ----------
    path : pathlib.Path
        The file that was read.
    values : dict
        Every ``KEY = value`` outside ``[UNITS]``: upper-case key to float (numbers) or
        str (strings, without their quotes). Blank values are absent.
    units : dict
        The ``[UNITS]`` entries (upper-case key to the unit name as written).
    sections : dict
        Upper-case key to the section it was found in.
    lines : dict
        Upper-case key to its 1-based line number (for error messages downstream).
    tables : dict
        Section name to the list of numeric rows of its ``{...}`` table(s).
    """

    path: Path
    values: dict[str, float | str]
    units: dict[str, str] = field(default_factory=dict)
    sections: dict[str, str] = field(default_factory=dict)
    lines: dict[str, int] = field(default_factory=dict)
    tables: dict[str, list[tuple[float, ...]]] = field(default_factory=dict)

    def __contains__(self, key: str) -> bool:
        return key.upper() in self.values

    def __getitem__(self, key: str) -> float | str:
        return self.values[key.upper()]

    def get(self, key: str, default=None):
        """Value of ``key`` (case-insensitive), or ``default`` when the file omits it."""
        return self.values.get(key.upper(), default)

    @property
    def fittyp(self) -> int:
        """The FITTYP of the file (61 or 62: anything else is refused when reading)."""
        return int(self.values["FITTYP"])

    @property
    def tyre_side(self) -> str:
        """``'left'`` or ``'right'``: the side the tyre was measured on (TYRESIDE)."""
        return str(self.values.get("TYRESIDE", "LEFT")).strip().lower()

    def coefficients(self) -> dict[str, float]:
        """Every name of :data:`~evdiff.tyre.coefficients.NAMES`, from the file or default.

        Raises
        ------
        TirError
            If the file leaves out a coefficient of
            :data:`~evdiff.tyre.coefficients.NEEDED` (its force would be zero).
        """
        missing = [name for name in NEEDED if name not in self.values]
        if missing:
            raise TirError(f"{self.path}: {', '.join(missing)} missing: without "
                           f"{'it' if len(missing) == 1 else 'them'} the Magic Formula gives no force "
                           "(they have no usable default; give each in its *_COEFFICIENTS section)")
        out: dict[str, float] = {}
        for name in NAMES:
            if name in self.values:
                out[name] = float(self.values[name])
            else:
                out[name] = DEFAULTS[name]
        return out


# --- parsing ------------------------------------------------------------------------


def _where(path: Path, lineno: int) -> str:
    return f"{path}, line {lineno}"


def _strip_comment(text: str, path: Path, lineno: int) -> str:
    """Drop a ``$`` or ``!`` comment that is not inside a single-quoted string."""
    in_quote = False
    for i, ch in enumerate(text):
        if ch == "'":
            in_quote = not in_quote
        elif ch in "$!" and not in_quote:
            return text[:i]
    if in_quote:
        raise TirError(f"{_where(path, lineno)}: unterminated quoted string")
    return text


def _parse_number(text: str) -> float | None:
    # Fortran-style exponents (1.0D-3) turn up in files written by old tools.
    candidate = text.replace("D", "E").replace("d", "e")
    try:
        value = float(candidate)
    except ValueError:
        return None
    return value


def _is_numeric_row(text: str) -> tuple[float, ...] | None:
    tokens = text.replace(",", " ").split()
    if not tokens:
        return None
    row = []
    for tok in tokens:
        value = _parse_number(tok)
        if value is None:
            return None
        row.append(value)
    return tuple(row)


def _parse_value(key: str, raw: str, section: str, path: Path, lineno: int):
    """Turn the text right of ``=`` into a float, a str, or None (blank)."""
    raw = raw.strip()
    if raw == "":
        return None
    if raw.startswith("'"):
        end = raw.find("'", 1)
        if end < 0:  # pragma: no cover - caught by _strip_comment already
            raise TirError(f"{_where(path, lineno)}: {key}: unterminated quoted string")
        rest = raw[end + 1 :].strip()
        if rest:
            raise TirError(
                f"{_where(path, lineno)}: {key}: unexpected text {quote(rest)} after the quoted string"
            )
        text = raw[1:end]
        if key in _NUMERIC_KEYS:
            raise TirError(
                f"{_where(path, lineno)}: {key}: expected a number, got the string {quote(raw)}"
            )
        return text
    if "'" in raw:
        raise TirError(f"{_where(path, lineno)}: {key}: misplaced quote in {quote(raw)}")
    number = _parse_number(raw)
    if number is not None:
        if not math.isfinite(number):
            raise TirError(f"{_where(path, lineno)}: {key}: {quote(raw)} is not a finite number")
        return number
    if key in _NUMERIC_KEYS or not (key in _STRING_KEYS or section in _STRING_SECTIONS):
        raise TirError(f"{_where(path, lineno)}: {key}: {quote(raw)} is not a number")
    return raw


def _unit_factor(units: dict[str, str], kind: str, path: Path, lines: dict[str, int]) -> float:
    name = units.get(kind)
    if name is None:
        return 1.0
    table = _UNIT_TABLES[kind]
    key = name.strip().lower().replace(" ", "_")
    if key not in table:
        known = ", ".join(sorted({k for k in table if len(k) > 2}))
        raise TirError(
            f"{_where(path, lines.get('UNITS.' + kind, 0))}: unknown {kind} unit {quote(name)} "
            f"(known: {known})"
        )
    return table[key]


def _convert_units(
    values: dict[str, float | str], units: dict[str, str], path: Path, lines: dict[str, int]
) -> None:
    kinds = ("LENGTH", "FORCE", "ANGLE", "MASS", "TIME")
    factors = [_unit_factor(units, kind, path, lines) for kind in kinds]
    # An explicit PRESSURE unit (rare) wins over force/length^2 for the pressures.
    pressure = _unit_factor(units, "PRESSURE", path, lines) if "PRESSURE" in units else None
    for key, dims in _DIMENSIONS.items():
        value = values.get(key)
        if not isinstance(value, float):
            continue
        if pressure is not None and key in _PRESSURE_KEYS:
            scale = pressure
        else:
            scale = 1.0
            for factor, exponent in zip(factors, dims):
                scale *= factor**exponent
        if scale != 1.0:
            values[key] = value * scale


def _check(path: Path, values: dict[str, float | str], lines: dict[str, int]) -> None:
    """Refuse files the evaluator cannot use; fill NOMPRES/INFLPRES from each other."""
    fittyp = values.get("FITTYP")
    if fittyp is None:
        raise TirError(
            f"{path}: FITTYP is missing, so the Magic Formula version is unknown "
            f"(only MF 6.1/6.2, FITTYP = 61 or 62, are supported)"
        )
    if fittyp not in SUPPORTED_FITTYP:
        version = "MF 5.2" if fittyp in (6, 21) else "not MF 6.1/6.2"
        raise TirError(
            f"{_where(path, lines['FITTYP'])}: FITTYP = {fittyp:g} ({version}): "
            f"only MF 6.1/6.2 (FITTYP = 61 or 62) are supported"
        )
    for name in ("FNOMIN", "UNLOADED_RADIUS"):
        if name not in values:
            raise TirError(f"{path}: {name} is missing (it has no default)")
    if "NOMPRES" not in values and "INFLPRES" not in values:
        raise TirError(f"{path}: NOMPRES is missing (and no INFLPRES to take it from)")
    values.setdefault("NOMPRES", values.get("INFLPRES"))
    values.setdefault("INFLPRES", values.get("NOMPRES"))
    for name in ("FNOMIN", "UNLOADED_RADIUS", "NOMPRES", "INFLPRES", "LONGVL"):
        value = values.get(name)
        if value is not None and value <= 0.0:
            at = _where(path, lines[name]) if name in lines else str(path)
            raise TirError(f"{at}: {name} = {value:g} must be > 0")
    for name in ("LFZO", "LMUX", "LMUY"):
        value = values.get(name)
        if value is not None and value <= 0.0:
            raise TirError(f"{_where(path, lines[name])}: {name} = {value:g} must be > 0")
    for name in ("VXLOW", "LMUV"):
        value = values.get(name)
        if value is not None and value < 0.0:
            raise TirError(f"{_where(path, lines[name])}: {name} = {value:g} must be >= 0")
    for name, (lo, hi, unit) in _PLAUSIBLE_SI.items():
        value = values.get(name)
        if isinstance(value, float) and not lo <= value <= hi:
            at = _where(path, lines[name]) if name in lines else str(path)
            raise TirError(f"{at}: {name} = {value:g} {unit} (in SI) is outside the plausible range "
                           f"[{lo:g}, {hi:g}] {unit}")
    for name in NAMES:
        value = values.get(name)
        if name[0] in "PQRS" and isinstance(value, float):
            bound = MAX_ABS_PEAK_FRICTION if name in ("PDX1", "PDY1") else MAX_ABS_COEFFICIENT
            if abs(value) > bound:
                raise TirError(f"{_where(path, lines[name])}: {name} = {value:g} is outside the plausible range "
                               f"[-{bound:g}, {bound:g}] of a non-dimensional Magic Formula coefficient")
    side = values.get("TYRESIDE")
    if side is not None and str(side).strip().upper() not in ("LEFT", "RIGHT"):
        raise TirError(
            f"{_where(path, lines['TYRESIDE'])}: TYRESIDE = {quote(side)}: expected 'LEFT' or 'RIGHT'"
        )


def read_tir(path: str | Path) -> TirFile:
    """Read a ``.tir`` tyre property file.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    TirFile
        Its values, converted to SI (see the module docstring for which keys are).

    Raises
    ------
    TirError
        If the file cannot be read, a line is malformed (the message names the file, the
        line number and the problem), FITTYP is not 61/62, FNOMIN or UNLOADED_RADIUS is
        missing, a unit is unknown, or a value is non-physical (FNOMIN, UNLOADED_RADIUS,
        NOMPRES, INFLPRES, LONGVL <= 0 ...).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise TirError(f"{path}: tyre property file not found") from None
    except IsADirectoryError:
        raise TirError(f"{path}: is a directory, not a tyre property file") from None
    except OSError as exc:
        raise TirError(f"{path}: cannot read the tyre property file ({exc.strerror})") from None
    if b"\0" in raw:
        raise TirError(f"{path}: a binary file, not a tyre property file (it holds NUL bytes)")
    text = raw.decode("utf-8", errors="replace")  # a Latin-1 comment is no reason to refuse

    values: dict[str, float | str] = {}
    units: dict[str, str] = {}
    sections: dict[str, str] = {}
    lines: dict[str, int] = {}
    tables: dict[str, list[tuple[float, ...]]] = {}
    section = ""
    in_table = False
    unknown: list[str] = []

    for lineno, raw_line in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw_line, path, lineno).strip()
        if not line:
            continue
        match = _SECTION_RE.match(line)
        if match:
            section = match.group(1).strip().upper().replace(" ", "_")
            in_table = False
            continue
        if line.startswith("["):
            raise TirError(f"{_where(path, lineno)}: malformed section header {quote(line.split()[0])}")
        if line.startswith("{"):
            if not line.endswith("}"):
                raise TirError(f"{_where(path, lineno)}: table header {quote(line.split()[0])} has no closing '}}'")
            in_table = True
            tables.setdefault(section, [])
            continue
        if "=" not in line:
            row = _is_numeric_row(line) if in_table else None
            if row is not None:
                tables[section].append(row)
                continue
            what = "a numeric table row or KEY = value" if in_table else "KEY = value"
            raise TirError(f"{_where(path, lineno)}: expected {what}, got a line with no '=' (is this a .tir file?)")
        in_table = False
        key_text, _, raw_value = line.partition("=")
        key = key_text.strip()
        if not _KEY_RE.match(key):
            raise TirError(f"{_where(path, lineno)}: {quote(key)} is not a valid key name")
        key = key.upper()
        key = _ALIASES.get(key, key)
        value = _parse_value(key, raw_value, section, path, lineno)
        if value is None:
            continue  # blank value: the key counts as missing and takes its default
        if section == "UNITS":
            units[key] = str(value) if not isinstance(value, str) else value
            lines["UNITS." + key] = lineno
            continue
        if key in values:
            warnings.warn(f"{path}, lines {lines[key]} and {lineno}: {key} given twice; the last value "
                          f"({quote(value)}) is used", InputWarning, stacklevel=2)
        elif key not in NAMES and key not in OTHER_KEYS and section not in _STRING_SECTIONS:
            unknown.append(f"{key} (line {lineno})")
        values[key] = value
        sections[key] = section
        lines[key] = lineno

    if unknown:
        shown = ", ".join(unknown[:10]) + (f" and {len(unknown) - 10} more" if len(unknown) > 10 else "")
        warnings.warn(f"{path}: keys the reader does not know, kept but not used: {shown} (a typo leaves the "
                      "coefficient meant at its default)", InputWarning, stacklevel=2)
    _convert_units(values, units, path, lines)
    _check(path, values, lines)
    return TirFile(
        path=path, values=values, units=units, sections=sections, lines=lines, tables=tables
    )
