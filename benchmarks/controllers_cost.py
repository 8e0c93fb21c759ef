"""What the compiled controllers beyond the paper, the sensors and the estimators cost per
15 s run, against the paper's side-slip PID on true states, measured in one run on this
machine; prints a table and writes ``benchmarks/CONTROLLERS.md``. Nothing here asserts.

    python benchmarks/controllers_cost.py             # best of 15 per case
    python benchmarks/controllers_cost.py --repeats 25

The run is the benchmark's 15 s sine steer 0.1 sin(pi t/3) rad at 15 m/s on fsae-ev,
controller and plant at 1 kHz, every sample logged. Each case is warmed once (compilation
excluded), then the cases are timed round robin ``--repeats`` times, so drift of the shared
machine hits every case alike; a case's time is its best. The target (issue "The
controllers the field uses"): every compiled controller, and the paper's controller on
automotive sensors with any estimator, within 3x the paper's run.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import platform
import time
from pathlib import Path

from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import sine
from evdiff.simulation import Simulation

HERE = Path(__file__).resolve().parent
SCENARIO = sine(0.1, speed_mps=15.0, onset_s=0.0, duration_s=15.0, frequency_Hz=1.0 / 6.0)
CASES = [("side-slip-pid", None, None), ("equal-torque", None, None), ("yaw-rate-pi", None, None),
         ("yaw-rate-smc", None, None), ("lqr", None, None),
         ("equal-torque", "ideal", None), ("equal-torque", "automotive", None)] + [
    ("equal-torque", "automotive", e) for e in ("kinematic", "linear-kf", "ekf", "blend")] + [
    ("side-slip-pid", "automotive", "ekf")]
# the sensing cases run with equal torque, which holds the car whatever it is told, so each
# times a whole 15 s run (the paper's PID on some estimators loses the car in this sine)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--out", type=Path, default=HERE / "CONTROLLERS.md")
    args = ap.parse_args()
    car = load_vehicle("fsae-ev")
    sims = [Simulation(car, c, SCENARIO, sensors=s, estimator=e) for c, s, e in CASES]
    ends = []
    for sim in sims:
        sol = sim.solve()  # compile, and the first run's allocations
        ends.append(f"{sol.t[-1]:.1f} s" + ("" if sol.stable else f", {sol.cause}"))
    best = [float("inf")] * len(sims)
    t_start = time.perf_counter()
    for _ in range(args.repeats):
        for i, sim in enumerate(sims):
            t = time.perf_counter()
            sim.solve()
            best[i] = min(best[i], time.perf_counter() - t)
    base = best[0]
    lines = ["# evdiff: the cost of the controllers, sensors and estimators", "",
             f"- date: {_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC; {platform.processor() or platform.machine()}, "
             f"Python {platform.python_version()}",
             f"- command: `python benchmarks/controllers_cost.py --repeats {args.repeats}` "
             f"({time.perf_counter() - t_start:.0f} s of timing)",
             "- the 15 s sine steer 0.1 sin(pi t/3) rad at 15 m/s on fsae-ev, 1 kHz, compiled loop; best of the "
             "repeats, timed round robin", "",
             "A run that loses the car ends early: its time covers what it simulated (column 'simulated').", "",
             "| controller | sensors | estimator | simulated | best (ms) | / the paper's run | target <= 3x |",
             "|---|---|---|---|---|---|---|"]
    for (c, s, e), b, end in zip(CASES, best, ends):
        lines.append(f"| {c} | {s or 'true states'} | {e or '-'} | {end} | {1e3 * b:.1f} | {b / base:.2f} | "
                     f"{'PASS' if b / base <= 3.0 else 'FAIL'} |")
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.write_text(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
