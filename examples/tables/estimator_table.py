"""The README's estimator table: RMS side-slip error (mrad) of each estimator, offline on
logged runs of fsae-ev with equal torque (the paper's 0.1 rad sine, and a 3.5 m lane change
at 60 km/h with the path-following driver), the logged true measurement fed through the
sensors and the estimator sample by sample (as tests/sensing/test_estimators.py does).

    .venv/bin/python examples/tables/estimator_table.py
"""

from __future__ import annotations

import numpy as np

from evdiff.models.layout import M_BETA
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios.scenario import Scenario
from evdiff.sensing.estimators.registry import estimator, names
from evdiff.sensing.offline import estimate_side_slip, true_measurements
from evdiff.simulation import Simulation

TS = 1e-3
LANE = Scenario(driver="path-following", kind="step", amplitude_rad=0, onset_s=0, speed_mps=16.7, duration_s=11,
                driver_settings={"path_x_m": [0, 40, 70, 100, 130, 200], "path_y_m": [0, 0, 3.5, 3.5, 0, 0]})


def rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def main() -> None:
    car = load_vehicle("fsae-ev")
    runs = {}
    for name, sc in (("sine", "sine-0.1"), ("lane change", LANE)):
        sol = Simulation(car, "equal-torque", sc).solve()
        runs[name] = true_measurements(sol)
        print(f"true RMS side slip, {name}: {1e3 * rms(runs[name][:, M_BETA]):.2f} mrad, "
              f"peak |ay| {np.max(np.abs(sol['ay_mps2'])):.1f} m/s^2")
    cols = [(r, s) for r in runs for s in ("ideal", "automotive")]
    print("| estimator | " + " | ".join(f"{r}, {s}" for r, s in cols) + " |")
    print("|---|" + "---|" * len(cols))
    for n in names():
        mod = estimator(n)
        ep = mod.pack(car, TS)
        cells = [f"{1e3 * rms(estimate_side_slip(runs[r], mod, ep, s, TS) - runs[r][:, M_BETA]):.2f}" for r, s in cols]
        print(f"| {n} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
