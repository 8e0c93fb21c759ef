"""Save the logs of the paper's 12 runs (and the benchmark's 15 s sine) to an .npz file, or
compare two such files bit for bit: the check that a speed change left the numbers alone.

    PYTHONPATH=<tree>/src python benchmarks/paper_logs.py save base.npz
    PYTHONPATH=<tree>/src python benchmarks/paper_logs.py save work.npz
    python benchmarks/paper_logs.py compare base.npz work.npz
"""

from __future__ import annotations

import sys

import numpy as np


def save(path: str) -> None:
    import evdiff
    from evdiff.parameters.vehicle import load_vehicle
    from evdiff.scenarios import load_scenario, sine
    from evdiff.simulation import Simulation

    vehicle = load_vehicle("fsae-ev")
    scenarios = {name: load_scenario(name) for name in ("step-0.1", "step-0.12", "sine-0.1", "sine-0.13")}
    scenarios["bench-sine-15s"] = sine(0.1, frequency_Hz=1.0 / 6.0, speed_mps=15.0, onset_s=0.0, duration_s=15.0)
    out = {}
    for s, scenario in scenarios.items():
        for c in ("equal-torque", "ackermann", "side-slip-pid"):
            sol = Simulation(vehicle, c, scenario).solve()
            key = f"{s}|{c}"
            out[key] = np.asarray(sol.log)
            out[key + "|columns"] = np.array(sol.columns)
            out[key + "|rk_steps"] = np.array(sol.rk_steps)
    np.savez(path, **out)
    print(f"saved {len(scenarios) * 3} runs from {evdiff.__file__} to {path}")


def compare(a: str, b: str) -> int:
    fa, fb = np.load(a), np.load(b)
    bad = 0
    for key in sorted(k for k in fa.files if k.count("|") == 1):
        same_cols = np.array_equal(fa[key + "|columns"], fb[key + "|columns"])
        same = same_cols and np.array_equal(fa[key], fb[key])
        steps = (int(fa[key + "|rk_steps"]), int(fb[key + "|rk_steps"]))
        if not same:
            bad += 1
            diff = np.nanmax(np.abs(fa[key] - fb[key])) if same_cols and fa[key].shape == fb[key].shape else "shape"
            print(f"DIFFERENT {key}: max |diff| {diff}, rk steps {steps}")
        else:
            print(f"identical {key}: {fa[key].shape}, rk steps {steps[0]}")
    print("all identical" if not bad else f"{bad} runs differ")
    return 1 if bad else 0


if __name__ == "__main__":
    if sys.argv[1] == "save":
        save(sys.argv[2])
    else:
        sys.exit(compare(sys.argv[2], sys.argv[3]))
