"""Cost of one evaluation of the vehicle model's right-hand side (outputs + derivatives), in
a compiled loop at states taken from the paper's 15 s sine with the side-slip PID (fsae-ev):
ns per evaluation, best of --repeats. The right-hand side is what the per-step physics costs;
this times it without the loop, the controller and the log around it.

    python benchmarks/rhs_cost.py [--repeats 7] [--evals 200000]

Run it under two trees (PYTHONPATH=<tree>/src) one after the other, alternating, to compare
revisions; ``perf stat -e instructions`` around it gives a count the shared machine's load
does not change.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from evdiff._jit import njit
from evdiff.models import vehicle as V
from evdiff.models.layout import AUX, N_STATE
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import sine
from evdiff.simulation import Simulation


def _bench(rhs):
    @njit
    def run(xs, us, vp, tp, rp, dx, aux, n):
        acc = 0.0
        k = xs.shape[0]
        for j in range(n):
            i = j % k
            rhs(xs[i], us[i], vp, tp, rp, dx, aux)
            acc += dx[0]
        return acc
    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--evals", type=int, default=200_000)
    args = ap.parse_args()
    vehicle = load_vehicle("fsae-ev")
    scenario = sine(0.1, frequency_Hz=1.0 / 6.0, speed_mps=15.0, onset_s=0.0, duration_s=15.0)
    sim = Simulation(vehicle, "side-slip-pid", scenario)
    sol = sim.solve()
    # every 10th logged instant's state and held input (what the run's kernels held)
    from evdiff.models.layout import INPUT, STATE
    xs = np.ascontiguousarray(sol.vectors(STATE)[::10])
    us = np.ascontiguousarray(sol.vectors(INPUT)[::10])
    assert xs.shape[1] == N_STATE
    rhs = V.rhs_for(vehicle)
    run = _bench(rhs)
    dx, aux = np.zeros(N_STATE), np.zeros(AUX.size)
    rp = V.UNIFORM_ROAD
    run(xs, us, sim.vp, sim.tp, rp, dx, aux, 10)
    best = np.inf
    for _ in range(args.repeats):
        t0 = time.thread_time()
        run(xs, us, sim.vp, sim.tp, rp, dx, aux, args.evals)
        best = min(best, time.thread_time() - t0)
    print(f"rhs: {1e9 * best / args.evals:.1f} ns per evaluation (best of {args.repeats} x {args.evals}, "
          f"{xs.shape[0]} states)")


if __name__ == "__main__":
    main()
