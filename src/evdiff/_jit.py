"""One place that decides how physics kernels are compiled.

Every kernel in evdiff is plain scalar Python over float64 arrays, decorated with
:func:`njit`. With numba it is compiled (and cached on disk, so a second process does not
compile again); with ``NUMBA_DISABLE_JIT=1`` numba hands back the Python function itself,
so the very same source runs as Python for debugging and coverage.

Cache location. numba checks a cached kernel only against its *own* file's time stamp, so a
kernel that calls one in another file (the vehicle model calls the tyre) would keep stale
machine code after the callee changed. evdiff therefore keeps its cache in a folder named
after a fingerprint of its compiled sources (the kernel folders and `_tables.py`) and the numba version:
any change to them starts a fresh cache. The folder is ``$NUMBA_CACHE_DIR/evdiff-<fingerprint>`` if that
variable is set, else ``~/.cache/evdiff/numba/<fingerprint>``; folders of older sources
that no evdiff has started from for 30 days are removed.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba
import numba.core.options
from numba.core import config as _numba_config


# the folders whose sources are compiled (kernels, and the constants they read)
_KERNEL_FOLDERS = ("tyre", "models", "controllers", "scenarios", "simulation")
_KERNEL_FILES = (Path(__file__).parent / "_tables.py",)  # shared kernels outside those folders


def _fingerprint() -> str:
    h = hashlib.sha1(numba.__version__.encode())
    root = Path(__file__).parent
    files = [Path(__file__), *_KERNEL_FILES] + [p for d in _KERNEL_FOLDERS for p in (root / d).rglob("*.py")]
    for p in sorted(files):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return str(Path(user) / f"evdiff-{_fingerprint()}")
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return str(base / "evdiff" / "numba" / _fingerprint())


_STALE_S = 30 * 24 * 3600  # a cache folder no evdiff has started from for 30 days is removed


def _prune_stale(current: Path) -> None:
    """Mark ``current`` as used now and remove sibling evdiff cache folders unused for
    ``_STALE_S`` (left by older versions of the sources). Never fails the import."""
    import shutil
    import time

    try:
        current.mkdir(parents=True, exist_ok=True)
        os.utime(current)
        now = time.time()
        for sibling in current.parent.iterdir():
            # in a user's NUMBA_CACHE_DIR only evdiff's own folders; in evdiff's, all
            own = sibling.name.startswith("evdiff-") if current.name.startswith("evdiff-") else True
            if sibling != current and sibling.is_dir() and own and now - sibling.stat().st_mtime > _STALE_S:
                shutil.rmtree(sibling, ignore_errors=True)
    except OSError:
        pass


_numba_config.CACHE_DIR = _cache_dir()
_prune_stale(Path(_numba_config.CACHE_DIR))

# cache=True writes the compiled machine code to the folder above, which is what makes the
# second process start fast. fastmath stays off: the physics must give the same numbers as
# its Python execution. error_model="numpy" drops the per-division zero checks of Python
# semantics (the kernels guard their own divisions), which is worth ~15 % in the tyre kernel.
_OPTIONS = {"cache": True, "fastmath": False, "nogil": True, "error_model": "numpy"}

# Reference counting. numba's runtime (NRT) keeps an atomic reference count on every array
# a compiled function receives: an atomic increment on entry and a decrement on exit for
# each array argument, and more around inlined calls. Its pruning pass removes only pairs
# that meet in simple control flow, so in branchy scalar code like the tyre most survive
# (numba issues #2345, #2350; the maintainers' advice there is ``_nrt=False``). The kernels
# only read and write arrays their caller owns and never allocate, so they are compiled
# without NRT: on the 15 s closed-loop run this took the time from ~26 ms to ~15 ms (the
# atomics were ~40 % of it). The few functions that do allocate say ``allocates=True``; a
# kernel that allocates without it fails to compile, it cannot run wrong.
_HAS_NRT_OPTION = hasattr(numba.core.options.DefaultOptions, "_nrt")


def njit(func=None, *, allocates: bool = False, **kwargs):
    """Compile ``func`` with evdiff's numba options (usable with or without arguments).

    ``allocates=True`` keeps numba's runtime for a function that creates arrays; every other
    kernel is compiled without it (see the reference-counting note above).
    """
    options = {**_OPTIONS, **kwargs}
    if _HAS_NRT_OPTION and not allocates:
        options["_nrt"] = False
    if func is None:
        return lambda f: numba.njit(**options)(f)
    return numba.njit(**options)(func)
