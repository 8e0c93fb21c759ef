"""Cost of evdiff's polynomial atan/sin/cos (evdiff._mathfn) against libm's, in a plain
compiled loop over 1e6 arguments of the range the tyre sees (|x| < 4); ns per call, best of 7.
Two loops: "throughput", calls on independent arguments (the CPU overlaps successive calls),
and "latency", each call's argument depending on the previous result (as in the tyre, where
atan feeds sin feeds the force): the right-hand side is a chain of such calls, so the latency
is what it pays.

    python benchmarks/mathfn_cost.py [MAX_ABS_X]
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np

from evdiff import _mathfn as M


def _loop(f):
    @numba.njit(cache=False)
    def run(xs):
        acc = 0.0
        for i in range(xs.size):
            acc += f(xs[i])
        return acc
    return run


def _chain(f):
    @numba.njit(cache=False)
    def run(xs):
        acc = 0.0
        for i in range(xs.size):
            # the next argument waits for this result (1e-3 acc stays far below |xs|)
            acc = f(xs[i] + 1e-3 * acc)
        return acc
    return run


def main() -> None:
    import sys
    # the range of the arguments (default |x| < 4); the paper's runs keep most of the tyre's
    # arguments small (slip angles of a few degrees), where libm takes its shortest paths
    top = float(sys.argv[1]) if len(sys.argv) > 1 else 4.0
    xs = np.random.default_rng(0).uniform(-top, top, 1_000_000)
    pairs = {"atan": (M.atan, numba.njit(lambda x: math.atan(x))),
             "sin": (M.sin, numba.njit(lambda x: math.sin(x))),
             "cos": (M.cos, numba.njit(lambda x: math.cos(x)))}
    for mode, make in (("throughput", _loop), ("latency", _chain)):
        for name, (ours, libm) in pairs.items():
            row = []
            for f in (ours, libm):
                run = make(f)
                run(xs)
                best = min(_t(run, xs) for _ in range(7))
                row.append(best / xs.size * 1e9)
            print(f"{mode} {name}: evdiff {row[0]:.2f} ns, libm {row[1]:.2f} ns, libm / evdiff {row[1] / row[0]:.2f}")


def _t(run, xs):
    t0 = time.perf_counter()
    run(xs)
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
