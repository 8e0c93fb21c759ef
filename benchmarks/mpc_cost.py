"""What the linear MPC controller ('mpc') costs, measured in one run on this machine; prints
a table and writes ``benchmarks/MPC.md``. Nothing here asserts.

    python benchmarks/mpc_cost.py            # 3 repeats of the 15 s run
    python benchmarks/mpc_cost.py --repeats 5

What is measured, on fsae-ev in the 15 s sine steer 0.1 sin(pi t/3) rad at 15 m/s (the
benchmark run of run_benchmarks.py), plant and speed unit at 1 kHz, MPC at its default
period (20 ms) and horizon (15):

1. the wall time of each call of the controller's ``step`` (perf_counter around it), split
   into the MPC samples (speed unit + forming q and the bounds + the warm-started OSQP
   solve + split) and the samples in between (speed unit + split only): median, p95, max;
2. the wall time of the whole 15 s run (``Simulation(...).solve()``, warm: the QP of each
   speed band built on the first run), median over the repeats, against equal torque in
   the compiled loop and in the Python path (what the Python path itself costs);
3. OSQP's iterations per solve (median, max) and how many speed bands were built.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from evdiff.controllers import make_controller
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import sine
from evdiff.simulation import Simulation

HERE = Path(__file__).resolve().parent


class _Timed:
    """The MPC controller with a stopwatch around every step."""

    def __init__(self, inner):
        self.inner, self.name, self.times = inner, inner.name, []

    def reset(self, **kw):
        self.inner.reset(**kw)
        self.times = []

    def step(self, m):
        t0 = time.perf_counter()
        out = self.inner.step(m)
        self.times.append(time.perf_counter() - t0)
        return out


def _median_run(vehicle, controller, scenario, repeats, **kw):
    walls = []
    for _ in range(repeats):
        sim = Simulation(vehicle, controller, scenario, **kw)
        t0 = time.perf_counter()
        sol = sim.solve()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), sol


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    car = load_vehicle("fsae-ev")
    scen = sine(0.1, frequency_Hz=1.0 / 6.0, speed_mps=15.0, onset_s=0.0, duration_s=15.0, name="0.1 sin(pi t/3), 15 s")
    mpc = make_controller("mpc")
    Simulation(car, mpc, scen).solve()  # warm: numba helpers loaded, the QP of each band built
    timed = _Timed(mpc)
    sol = Simulation(car, timed, scen).solve()
    per = mpc._mpc_settings(car, car.controllers.sample_time_s)["samples_per_period"]
    t = np.array(timed.times) * 1e6
    at_mpc, between = t[::per], np.delete(t, np.s_[::per])
    statuses = [row["status"] for row in mpc.log]
    iters = np.array([row["iterations"] for row in mpc.log])
    mpc_wall, _ = _median_run(car, mpc, scen, args.repeats)
    eq_c, _ = _median_run(car, "equal-torque", scen, args.repeats)
    eq_py, _ = _median_run(car, make_controller("equal-torque"), scen, args.repeats, compiled=False)
    stats = {
        "MPC sample (us)": at_mpc, "sample in between (us)": between, "every sample (us)": t}
    lines = [
        "# What the linear MPC costs", "",
        f"One run of `benchmarks/mpc_cost.py` on {_dt.date.today().isoformat()}, {platform.machine()}, "
        f"Python {platform.python_version()}: fsae-ev, the 15 s sine steer "
        f"0.1 sin(pi t/3) rad at 15 m/s, plant and speed unit at 1 kHz, MPC every {per} samples "
        f"({mpc.s['period_s'] * 1e3:g} ms), horizon {mpc.s['horizon_steps']}; stable: {sol.stable}.", "",
        "| per call of step | samples | median | p95 | max |", "|---|---|---|---|---|"]
    for name, v in stats.items():
        lines.append(f"| {name} | {v.size} | {np.median(v):.1f} | {np.percentile(v, 95):.1f} | {v.max():.1f} |")
    lines += [
        "", "| 15 s run (median of %d) | wall time (s) | real-time factor |" % args.repeats, "|---|---|---|",
        f"| mpc (Python path) | {mpc_wall:.3f} | {15.0 / mpc_wall:.0f}x |",
        f"| equal-torque, Python path | {eq_py:.3f} | {15.0 / eq_py:.0f}x |",
        f"| equal-torque, compiled loop | {eq_c:.4f} | {15.0 / eq_c:.0f}x |", "",
        f"OSQP per solve: {np.median(iters):.0f} iterations median, {iters.max()} max; statuses: "
        f"{', '.join(f'{s} x{statuses.count(s)}' for s in sorted(set(statuses)))}; speed bands built: "
        f"{len(mpc._bands)} ({', '.join(f'{v:g}' for v in sorted(mpc._bands))} m/s).", ""]
    text = "\n".join(lines)
    print(text)
    (HERE / "MPC.md").write_text(text)


if __name__ == "__main__":
    main()
