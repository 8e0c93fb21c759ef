"""One check of an output folder, used by every command that writes one (``--out``): run
before anything is simulated, so a folder that cannot be used costs nothing already computed.
"""

from __future__ import annotations

import os
from pathlib import Path

from evdiff.errors import EvdiffInputError


class OutputFolderError(EvdiffInputError):
    """An output folder that cannot be used: it names the folder and what is wrong."""


def check_output_folder(out: Path | str, option: str = "--out") -> Path:
    """Refuse an output folder that cannot be used, before anything runs (it is created
    only when there is something to write): an existing file, a path below a file, a
    parent that is not writable. Returns the folder as a ``Path``."""
    out = Path(out)
    if out.exists():
        if not out.is_dir():
            raise OutputFolderError(f"{option} {out}: exists and is not a folder")
        if not os.access(out, os.W_OK | os.X_OK):
            raise OutputFolderError(f"{option} {out}: the folder is not writable")
        return out
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputFolderError(f"{option} {out}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputFolderError(f"{option} {out}: cannot create it in {parent} (not writable)")
    return out
