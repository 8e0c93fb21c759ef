"""The polynomial atan, sin and cos of the kernels (evdiff._mathfn): within 2 ulp of libm
over the whole double range, and the same bits compiled and as Python."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from evdiff import _mathfn as M

_FUNCS = {"atan": (M.atan, math.atan), "sin": (M.sin, math.sin), "cos": (M.cos, math.cos)}
_N = 2_000 if numba.config.DISABLE_JIT else 100_000


@numba.njit(cache=False)
def _apply(which, xs, out):
    for i in range(xs.size):
        if which == 0:
            out[i] = M.atan(xs[i])
        elif which == 1:
            out[i] = M.sin(xs[i])
        else:
            out[i] = M.cos(xs[i])


def _samples() -> np.ndarray:
    rng = np.random.default_rng(14)
    # every binade of the double range, both signs (subnormals to 1e308)
    wide = np.sign(rng.uniform(-1.0, 1.0, _N)) * np.exp2(rng.uniform(-1074.0, 1023.9, _N))
    near = rng.uniform(-1e5, 1e5, _N)  # where sin/cos reduce the argument themselves
    small = rng.uniform(-4.0, 4.0, _N)  # what the tyre and the vehicle model evaluate
    pio2 = np.arange(-(_N // 2), _N // 2) * (math.pi / 2)  # the doubles nearest k pi/2: worst cancellation
    edges = np.array([0.0, -0.0, 5e-324, -5e-324, 1e-300, 2.2250738585072014e-308, 1e-8, 0.4375, 0.6875, 1.1875,
                      2.4375, math.pi / 4, math.pi / 2, math.pi, 1e5, -1e5, 1e5 + 1, 1e15, 1.7976931348623157e308])
    return np.concatenate([wide, near, small, pio2, edges, -edges])


def _ulp_error(ours: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return np.abs(ours - ref) / np.array([math.ulp(r) for r in ref])


@pytest.mark.parametrize("name", list(_FUNCS))
def test_within_two_ulp_of_libm_over_the_whole_range(name):
    """A polynomial that is accurate only near 0, or whose argument reduction loses digits
    near multiples of pi/2 or for large x, would change the physics: bound the error in ulp."""
    ours_f, libm = _FUNCS[name]
    xs = _samples()
    ours = np.empty_like(xs)
    _apply(list(_FUNCS).index(name), xs, ours)
    ref = np.array([libm(x) for x in xs])
    err = _ulp_error(ours, ref)
    assert err.max() <= 2.0, f"{name}: {err.max()} ulp at x = {xs[err.argmax()]!r}"
    # odd functions keep the sign of zero; the compiled and the Python source agree bit for bit
    sample = xs[:: max(1, xs.size // 3000)]
    python = np.array([ours_f.py_func(x) if hasattr(ours_f, "py_func") else ours_f(x) for x in sample])
    assert np.array_equal(python.view(np.int64), ours[:: max(1, xs.size // 3000)].view(np.int64))


def test_special_values():
    """inf and NaN must not turn into numbers (a lost state must stay visible), zero keeps its sign."""
    assert M.atan(math.inf) == math.pi / 2 and M.atan(-math.inf) == -math.pi / 2
    assert all(math.isnan(f(x)) for f in (M.atan, M.sin, M.cos) for x in (math.nan,))
    assert all(math.isnan(f(x)) for f in (M.sin, M.cos) for x in (math.inf, -math.inf))
    assert math.copysign(1.0, M.atan(-0.0)) == -1.0 and math.copysign(1.0, M.sin(-0.0)) == -1.0
    assert M.cos(0.0) == 1.0 and M.sincos(0.5) == (M.sin(0.5), M.cos(0.5))
