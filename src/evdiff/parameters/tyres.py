"""The tyres a vehicle file names: where the shipped ``.tir`` files are and how a tyre
name is turned into a path.

The tyre layer (:mod:`evdiff.tyre`) reads whatever file it is handed; which files evdiff
ships, and that a vehicle file may name them bare, is knowledge of the parameters.
"""

from __future__ import annotations

from pathlib import Path

from evdiff.errors import TirError

__all__ = ["shipped_tyre_dir", "shipped_tyre_path", "resolve_tyre_path"]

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
