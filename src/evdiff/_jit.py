"""One place that decides how physics kernels are compiled.

Every kernel in evdiff is plain scalar Python over float64 arrays, decorated with
:func:`njit`. With numba it is compiled (and cached on disk, so a second process does not
compile again); with ``NUMBA_DISABLE_JIT=1`` numba hands back the Python function itself,
so the very same source runs as Python for debugging and coverage.
"""

from __future__ import annotations

import numba

# cache=True writes the compiled machine code next to the source (or to NUMBA_CACHE_DIR),
# which is what makes the second process start fast. fastmath stays off: the physics must
# give the same numbers as its Python execution. error_model="numpy" drops the per-division
# zero checks of Python semantics (the kernels guard their own divisions), which is worth
# ~15 % in the tyre kernel.
_OPTIONS = {"cache": True, "fastmath": False, "nogil": True, "error_model": "numpy"}


def njit(func=None, **kwargs):
    """Compile ``func`` with evdiff's numba options (usable with or without arguments)."""
    options = {**_OPTIONS, **kwargs}
    if func is None:
        return lambda f: numba.njit(**options)(f)
    return numba.njit(**options)(func)
