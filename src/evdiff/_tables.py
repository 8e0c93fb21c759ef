"""Linear interpolation in a table packed into a kernel's parameter vector (compiled).

The table starts at ``base``: ``n`` increasing abscissae, then columns of ``n`` values each
(column ``col`` at ``base + col * n``). Used by the controller's speed schedule and the
scenario's steer table.
"""

from __future__ import annotations

from evdiff._jit import njit


@njit(inline="always")
def interp_clamped(a, base, n, x, col):
    """Column ``col`` of the table at ``x``, linearly interpolated, held at the ends."""
    if x <= a[base]:
        return a[base + col * n]
    if x >= a[base + n - 1]:
        return a[base + col * n + n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if a[base + mid] <= x:
            lo = mid
        else:
            hi = mid
    x0, x1 = a[base + lo], a[base + hi]
    f = (x - x0) / (x1 - x0)
    return a[base + col * n + lo] * (1.0 - f) + a[base + col * n + hi] * f
