"""atan, sin and cos as short polynomials: the transcendentals of the physics kernels.

Why. A closed-loop sample of the paper's car evaluates ~17 atan, ~11 sin and ~6 cos per
right-hand side; through libm these were about half of a run's time (each an opaque call of
~5 ns that the compiler can neither inline nor schedule around). The functions here are
plain arithmetic the compiler inlines: the same Python source is compiled by numba and runs
as Python under ``NUMBA_DISABLE_JIT=1``, and because every operation is an IEEE double
operation in a fixed order (no fastmath, no fused multiply-add) both give the same bits.

How (the classical Cody-Waite / Cephes construction, written here from its description):

- ``atan(x)``: odd symmetry, then the argument is reduced to |t| <= tan(pi/8) ~ 0.414 by
  atan(x) = pi/2 + atan(-1/x) for x > tan(3 pi/8) and atan(x) = pi/4 + atan((x-1)/(x+1))
  for 0.66 < x <= tan(3 pi/8); on the reduced range atan(t) = t + t z P(z)/Q(z), z = t^2,
  with the degree 4/5 rational approximation of Cephes' ``atan.c`` (Moshier, public
  domain); pi/2 and pi/4 carry their rounding error as a separate tail.
- ``sin(x)``, ``cos(x)``: n = round(x 2/pi), r = x - n pi/2 with pi/2 split into three
  33-bit parts (so n * part is exact for |n| < 2^20) and a tail, which keeps r accurate to
  a few 1e-32 even where x is near a multiple of pi/2; then sin r and cos r on |r| <= pi/4
  by the degree 6 polynomials of Cephes' ``sin.c``, and the quadrant n mod 4 picks
  (+-sin r, +-cos r). Beyond |x| > REDUCE_MAX_RAD (1e5 rad; a car's heading reaches it
  after ~28 h of circling at 1 rad/s) the reduction would lose digits, so those (and inf,
  NaN) go to libm: a branch that is never taken in a run.

Accuracy, measured against libm over dense samples of the whole double range and the edge
cases (tests/test_mathfn.py): within 2 ulp, sign of zero kept, atan(+-inf) = +-pi/2,
sin/cos(+-inf) and NaN give NaN.

The selections are written as conditional expressions on values computed on every path
(``a if c else b``), which LLVM turns into select instructions: no data-dependent branch.
"""

from __future__ import annotations

import math

from evdiff._jit import njit

__all__ = ["atan", "sin", "cos", "sincos", "REDUCE_MAX_RAD"]

# --- atan ------------------------------------------------------------------------------

_T3P8 = 2.41421356237309504880  # tan(3 pi/8)
_PIO2_HI = 1.5707963267948966  # pi/2 rounded to double
_PIO4_HI = 0.7853981633974483  # pi/4 rounded to double
_PIO2_LO = 6.123233995736766e-17  # pi/2 - _PIO2_HI
_PIO4_LO = 3.061616997868383e-17  # pi/4 - _PIO4_HI

# Cephes atan.c: atan(t) = t + t z P(z)/Q(z), z = t^2, |t| <= 0.4142 (Q monic, degree 5)
_AP0, _AP1, _AP2, _AP3, _AP4 = (-8.750608600031904122785e-01, -1.615753718733365076637e01,
                                -7.500855792314704667340e01, -1.228866684490136173410e02,
                                -6.485021904942025371773e01)
_AQ1, _AQ2, _AQ3, _AQ4, _AQ5 = (2.485846490142306297962e01, 1.650270098316988542046e02,
                                4.328810604912902668951e02, 4.853903996359136964868e02,
                                1.945506571482613964425e02)


@njit(inline="always")
def atan(x):
    """Arc tangent of ``x`` (rad, in [-pi/2, pi/2]), within 2 ulp of libm's."""
    a = abs(x)
    big = a > _T3P8
    mid = a > 0.66
    # the three reductions, computed on every path and selected (NaN falls through as NaN)
    t = -1.0 / a if big else ((a - 1.0) / (a + 1.0) if mid else a)
    base = _PIO2_HI if big else (_PIO4_HI if mid else 0.0)
    tail = _PIO2_LO if big else (_PIO4_LO if mid else 0.0)
    z = t * t
    p = (((_AP0 * z + _AP1) * z + _AP2) * z + _AP3) * z + _AP4
    q = ((((z + _AQ1) * z + _AQ2) * z + _AQ3) * z + _AQ4) * z + _AQ5
    y = base + ((t * (z * p / q) + tail) + t)
    return math.copysign(y, x)


# --- sin, cos ------------------------------------------------------------------------------

REDUCE_MAX_RAD = 1.0e5
"""Largest |x| the polynomial sin and cos reduce themselves; beyond it (and for inf, NaN)
they call libm. Chosen: n = round(x 2/pi) < 2^17 there, far inside the 2^20 for which the
33-bit parts of pi/2 times n are exact."""

_TWO_OVER_PI = 0.6366197723675814  # 2/pi rounded
# pi/2 = _P1 + _P2 + _P3 + _P3T: three 33-bit parts and a tail (fdlibm's split)
_P1 = 1.57079632673412561417e00
_P2 = 6.07710050630396597660e-11
_P3 = 2.02226624871116645580e-21
_P3T = 8.47842766036889956997e-32

# Cephes sin.c, on |r| <= pi/4: sin r = r + r z S(z), cos r = 1 - z/2 + z^2 C(z), z = r^2
_S0, _S1, _S2, _S3, _S4, _S5 = (1.58962301576546568060e-10, -2.50507477628578072866e-08,
                                2.75573136213857245213e-06, -1.98412698295895385996e-04,
                                8.33333333332211858878e-03, -1.66666666666666307295e-01)
_C0, _C1, _C2, _C3, _C4, _C5 = (-1.13585365213876817300e-11, 2.08757008419747316778e-09,
                                -2.75573141792967388112e-07, 2.48015872888517045348e-05,
                                -1.38888888888730564116e-03, 4.16666666666665929218e-02)


@njit(inline="always")
def _reduce(x):
    """(r, q): x = n pi/2 + r with |r| <= pi/4 (a hair more at rounding) and q = n mod 4."""
    n = math.floor(x * _TWO_OVER_PI + 0.5)
    # each n * part is exact; the subtractions are ordered so that the large ones cancel first
    r = ((x - n * _P1) - n * _P2) - n * _P3
    r = r - n * _P3T
    return r, int(n) & 3


@njit(inline="always")
def _sin_poly(r):
    z = r * r
    return r + r * z * (((((_S0 * z + _S1) * z + _S2) * z + _S3) * z + _S4) * z + _S5)


@njit(inline="always")
def _cos_poly(r):
    z = r * r
    return (1.0 - 0.5 * z) + z * z * (((((_C0 * z + _C1) * z + _C2) * z + _C3) * z + _C4) * z + _C5)


@njit(inline="always")
def _sincos_small(x):
    r, q = _reduce(x)
    s = _sin_poly(r)
    c = _cos_poly(r)
    # quadrant q: sin x = (s, c, -s, -c)[q], cos x = (c, -s, -c, s)[q]
    swap = (q & 1) == 1
    sx = c if swap else s
    cx = s if swap else c
    sx = -sx if (q & 2) == 2 else sx
    cx = -cx if ((q + 1) & 2) == 2 else cx
    return sx, cx


@njit(inline="always")
def sin(x):
    """Sine of ``x`` (rad), within 2 ulp of libm's."""
    if abs(x) <= REDUCE_MAX_RAD:  # False for inf and NaN
        return _sincos_small(x)[0]
    return math.sin(x)


@njit(inline="always")
def cos(x):
    """Cosine of ``x`` (rad), within 2 ulp of libm's."""
    if abs(x) <= REDUCE_MAX_RAD:
        return _sincos_small(x)[1]
    return math.cos(x)


@njit(inline="always")
def sincos(x):
    """``(sin x, cos x)`` with one argument reduction."""
    if abs(x) <= REDUCE_MAX_RAD:
        return _sincos_small(x)
    return math.sin(x), math.cos(x)
