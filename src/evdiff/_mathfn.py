"""atan, sin and cos as short polynomials: the transcendentals of the physics kernels.

Why, and where it is used. Through libm each atan, sin and cos is an opaque call the
compiler can neither inline nor vectorise. The functions here are plain arithmetic with
no data-dependent branch, so a loop over many runs at once (a batch of a sweep, stepped in
lockstep) can be vectorised by LLVM, which libm's calls prevent. The same Python source is
compiled by numba and runs as Python under ``NUMBA_DISABLE_JIT=1``, and because every
operation is an IEEE double operation in a fixed order (no fastmath, no fused multiply-add)
both give the same bits. The single-run closed loop does *not* use them, and why (measured
2026-12-15 on the paper's 15 s sine with the side-slip PID, thread CPU time, best of 60 in
three alternating processes): with every atan, sin and cos of the tyre and the vehicle model
replaced by these, a run took 21.0-21.5 ms against libm's 15.3-15.7 ms. In a run each call
waits for the one before it (atan feeds sin feeds the force), so what counts is a call's
latency, not the throughput benchmarks/mathfn_cost.py's first loop measures (there these
sin and cos are 1.4-1.7x faster than libm's). Over the small arguments of the paper's runs
(|x| < 0.3) its latency loop gives libm's atan 1.4x and its sin and cos 1.9x faster than
these: glibc takes a short path there (no range reduction below ~0.86 rad, one polynomial
with fused multiply-adds), while these evaluate everything at any argument (sin and cos
both compute both polynomials, the quadrant picks), without fused multiply-adds (fastmath
stays off, so that Python and compiled code give the same bits). Compiling them inline
(numba ``inline="always"``) made the closed loop's first compile run past 16 min (4 min of
CPU at load ~12) before it was stopped. And no faster transcendental could reach 7 ms: with
cheap stand-ins (x / (1 + 0.28 x^2), a two-term sin and cos: wrong physics, a floor only) the
run took 9.7-10.1 ms.

How (the classical Cody-Waite / Cephes construction, written here from its description):

- ``atan(x)``: odd symmetry, then atan(x) = atan(c) + atan((x - c)/(1 + c x)) about the
  nearest of c = 0, 1/2, 1, 3/2, inf (the split of fdlibm's ``s_atan.c``, Sun, freely
  distributable), which leaves |t| <= 7/16 with one division; there atan(t) is fdlibm's
  degree-11 polynomial in t^2, evaluated as two interleaved halves in t^4 (no second
  division, and twice the instruction-level parallelism of one Horner chain); atan(c) is
  added as a double and its rounding error as a separate tail.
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

# atan(x) = atan(c) + atan((x - c)/(1 + c x)) about c = 0, 1/2, 1, 3/2, inf (fdlibm's split);
# atan(c) as a double and the rest of it (hi + lo)
_ATAN_HI = (0.0, 4.63647609000806093515e-01, 7.85398163397448278999e-01, 9.82793723247329054082e-01,
            1.57079632679489655800e00)
_ATAN_LO = (0.0, 2.26987774529616870924e-17, 3.06161699786838301793e-17, 1.39033110312309984516e-17,
            6.12323399573676603587e-17)
_H1, _H2, _H3, _H4 = _ATAN_HI[1:]
_L1, _L2, _L3, _L4 = _ATAN_LO[1:]
# atan(t) = t - t (z A_odd(z^2) + z^2 A_even(z^2)), z = t^2, |t| <= 7/16 (fdlibm's minimax)
_A0, _A1, _A2, _A3, _A4, _A5, _A6, _A7, _A8, _A9, _A10 = (
    3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01,
    -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02,
    6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02,
    -3.65315727442169155270e-02, 1.62858201153657823623e-02)


@njit
def atan(x):
    """Arc tangent of ``x`` (rad, in [-pi/2, pi/2]), within 1 ulp of libm's."""
    a = abs(x)
    # the interval of |x|, each bound 1/16 past the midpoint of two centres; one division
    i1, i2, i3, i4 = a >= 0.4375, a >= 0.6875, a >= 1.1875, a >= 2.4375
    num = -1.0 if i4 else (a - 1.5 if i3 else (a - 1.0 if i2 else (2.0 * a - 1.0 if i1 else a)))
    den = a if i4 else (1.0 + 1.5 * a if i3 else (a + 1.0 if i2 else (2.0 + a if i1 else 1.0)))
    hi = _H4 if i4 else (_H3 if i3 else (_H2 if i2 else (_H1 if i1 else 0.0)))
    lo = _L4 if i4 else (_L3 if i3 else (_L2 if i2 else (_L1 if i1 else 0.0)))
    t = num / den
    z = t * t
    w = z * z
    s1 = z * (_A0 + w * (_A2 + w * (_A4 + w * (_A6 + w * (_A8 + w * _A10)))))
    s2 = w * (_A1 + w * (_A3 + w * (_A5 + w * (_A7 + w * _A9))))
    y = hi - ((t * (s1 + s2) - lo) - t)
    return math.copysign(y, x)


# --- sin, cos ------------------------------------------------------------------------------

REDUCE_MAX_RAD = 1.0e5
"""Largest |x| the polynomial sin and cos reduce themselves; beyond it (and for inf, NaN)
they call libm (non-finite x give NaN, compiled and as Python alike). Chosen: n = round(x 2/pi) < 2^17 there, far inside the 2^20 for which the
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
    return (x if x == 0.0 else sx), cx  # sin(-0) = -0 (the polynomial's products lose the sign)


@njit
def sin(x):
    """Sine of ``x`` (rad), within 2 ulp of libm's."""
    if abs(x) <= REDUCE_MAX_RAD:  # False for inf and NaN
        return _sincos_small(x)[0]
    return math.sin(x) if math.isfinite(x) else x - x  # NaN for inf, as compiled (Python's math.sin raises)


@njit
def cos(x):
    """Cosine of ``x`` (rad), within 2 ulp of libm's."""
    if abs(x) <= REDUCE_MAX_RAD:
        return _sincos_small(x)[1]
    return math.cos(x) if math.isfinite(x) else x - x


@njit
def sincos(x):
    """``(sin x, cos x)`` with one argument reduction."""
    if abs(x) <= REDUCE_MAX_RAD:
        return _sincos_small(x)
    if not math.isfinite(x):
        return x - x, x - x
    return math.sin(x), math.cos(x)
