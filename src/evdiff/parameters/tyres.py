"""The tyre of a vehicle file: where the shipped ``.tir`` files are, how a tyre name is
turned into a path, and the file's scaling factors as the vehicle file changes them.

The tyre layer (:mod:`evdiff.tyre`) reads whatever file it is handed; which files evdiff
ships, and that a vehicle file may name them bare, is knowledge of the parameters.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from pathlib import Path

from pydantic import ValidationError
from pydantic_core import InitErrorDetails, PydanticCustomError, core_schema

from evdiff.errors import TirError
from evdiff.tyre.magic_formula import DIVISOR_FACTORS, SCALING_FACTORS

__all__ = ["ScalingFactors", "shipped_tyre_dir", "shipped_tyre_path", "resolve_tyre_path"]

_SHIPPED_DIR = Path(__file__).parent / "tyres"


def shipped_tyre_dir() -> Path:
    """The folder of the tyre property files shipped with evdiff."""
    return _SHIPPED_DIR


def shipped_tyre_path(name: str) -> Path:
    """Path of the shipped tyre file ``name`` (e.g. ``'FSAE_Defaults.tir'``; the
    ``.tir`` may be left off).

    Raises
    ------
    TirError
        If evdiff ships no file of that name (the message lists those it ships).
    """
    folder = shipped_tyre_dir()
    candidate = folder / name
    if candidate.is_file() and candidate.suffix.lower() == ".tir":
        return candidate
    if not name.lower().endswith(".tir") and (folder / f"{name}.tir").is_file():
        return folder / f"{name}.tir"
    shipped = ", ".join(sorted(p.name for p in folder.glob("*.tir")))
    raise TirError(f"{name}: no such shipped tyre file (evdiff ships: {shipped})")


def resolve_tyre_path(name_or_path: str | Path, relative_to: str | Path | None = None) -> Path:
    """Find a tyre property file given by path or by the bare name of a shipped file.

    Tried in order: the path as given (absolute, or relative to ``relative_to`` when that
    is given, e.g. the folder of the vehicle file that names the tyre, else relative to
    the working directory), then, for a bare file name, the tyres shipped with evdiff. A
    file of the user's therefore wins over a shipped one of the same name.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        ``'FSAE_Defaults.tir'``, ``'tyres/my.tir'``, an absolute path ...
    relative_to : str or pathlib.Path, optional
        Folder against which a relative path is resolved first.

    Raises
    ------
    TirError
        If no file is found (the message says where it looked).
    """
    given = Path(name_or_path)
    tried = [given] if given.is_absolute() or relative_to is None else [Path(relative_to) / given, given]
    for candidate in tried:
        if candidate.is_file():
            return candidate
    if len(given.parts) == 1:
        try:
            return shipped_tyre_path(given.name)
        except TirError:
            tried.append(shipped_tyre_dir() / given.name)
    looked = ", ".join(str(p) for p in tried)
    raise TirError(f"{name_or_path}: tyre property file not found (looked for {looked})")


class ScalingFactors(Mapping[str, float]):
    """MF 6.1 scaling factors by name (``{"LKY": 1.2}``): read-only and hashable, since a
    :class:`~evdiff.parameters.vehicle.Vehicle` holding them is a cache key.

    Names are those of :data:`~evdiff.tyre.magic_formula.SCALING_FACTORS`, given in any
    case and stored upper case. Values are finite and >= 0 (a factor is a gain on a fitted
    term; a negative one would flip the term), and > 0 for the factors the evaluator
    divides by (:data:`~evdiff.tyre.magic_formula.DIVISOR_FACTORS`). As a pydantic field it
    validates from any mapping, each problem named at its own key (so a vehicle file's
    error points at the factor's line), and dumps as a plain dict, so a vehicle
    round-trips through YAML.
    """

    __slots__ = ("_items",)

    def __init__(self, factors: Mapping[str, float] | None = None):
        items, problems = _check_factors(factors or {})
        if problems:
            raise ValueError("; ".join(f"{key}: {why} (got {given!r})" for key, why, given in problems))
        self._items = items

    @staticmethod
    def canonical_key(name) -> str:
        """The stored spelling of the factor ``name``; ValueError for a name the evaluator
        does not know, listing those it knows."""
        key = str(name).strip().upper()
        if key not in SCALING_FACTORS:
            raise ValueError(f"unknown MF 6.1 scaling factor '{name}' (the evaluator knows "
                             f"{', '.join(SCALING_FACTORS)})")
        return key

    def __getitem__(self, name: str) -> float:
        return self._items[str(name).upper()]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(tuple(self._items.items()))

    def __reduce__(self):
        return (type(self), (self._items,))

    def __repr__(self) -> str:
        return f"ScalingFactors({self._items!r})"

    @classmethod
    def _validated(cls, value: dict) -> ScalingFactors:
        items, problems = _check_factors(value)
        if problems:
            raise ValidationError.from_exception_data(cls.__name__, [
                InitErrorDetails(type=PydanticCustomError("scaling_factor", "{why}", {"why": why}),
                                 loc=(key,), input=given)
                for key, why, given in problems])
        return cls(items)

    @classmethod
    def __get_pydantic_core_schema__(cls, source, handler) -> core_schema.CoreSchema:
        # pydantic checks the mapping and that each value is a finite number (at its key);
        # the names and the bounds are checked here.
        as_dict = core_schema.dict_schema(keys_schema=core_schema.str_schema(),
                                          values_schema=core_schema.float_schema(allow_inf_nan=False))
        checked = core_schema.no_info_after_validator_function(cls._validated, as_dict)
        return core_schema.no_info_before_validator_function(
            lambda v: dict(v) if isinstance(v, cls) else v, checked,
            serialization=core_schema.plain_serializer_function_ser_schema(dict, return_schema=as_dict))


def _check_factors(factors: Mapping) -> tuple[dict[str, float], list[tuple[str, str, object]]]:
    """(factors by stored name, sorted; [(key as given, what is wrong, the input at fault)])."""
    items: dict[str, float] = {}
    spelled: dict[str, str] = {}
    problems = []
    for key, value in dict(factors).items():
        try:
            name = ScalingFactors.canonical_key(key)
        except ValueError as exc:
            problems.append((str(key), str(exc), key))
            continue
        try:
            if name in spelled:
                raise ValueError(f"{name} is given twice (as '{spelled[name]}' and '{key}')")
            items[name], spelled[name] = _factor_value(name, value), str(key)
        except ValueError as exc:
            problems.append((str(key), str(exc), value))
    return dict(sorted(items.items())), problems


def _factor_value(name: str, value) -> float:
    """``value`` as the float of factor ``name``; ValueError naming the bound it breaks."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number")
    if name in DIVISOR_FACTORS and not value > 0.0:
        raise ValueError(f"{name} must be > 0 (the Magic Formula divides by it)")
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0 (a scaling factor is a gain on a fitted term)")
    return value
