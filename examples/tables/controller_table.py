"""The README's controller table: e_beta (rad) / e_r (rad/s) of the paper's four tests for
every controller and mechanical baseline, one run each, printed as Markdown.

    .venv/bin/python examples/tables/controller_table.py [--vehicle fsae-ev]

The README's table is this script's output; rerun it after a change to the physics or a
controller and paste it over the old one.
"""

from __future__ import annotations

import argparse

from evdiff.parameters.baselines import resolve
from evdiff.parameters.vehicle import load_vehicle
from evdiff.simulation import Simulation
from evdiff.simulation.sensing import with_sensing

SCENARIOS = ("step-0.1", "step-0.12", "sine-0.1", "sine-0.13")
ROWS = (("open-differential", None), ("locked-differential", None), ("limited-slip-differential", None),
        ("equal-torque", None), ("ackermann", None), ("side-slip-pid", None), ("yaw-rate-pi", None),
        ("yaw-rate-smc", None), ("lqr", None), ("mpc", None),
        ("side-slip-pid", ("automotive", "ekf")), ("side-slip-pid", ("automotive", "kinematic")))


def cell(sol) -> str:
    if not sol.stable:
        return f"lost at {sol.t_loss_s:.2f} s ({sol.cause})"
    m = sol.metrics()
    return f"{m['e_beta']:.5f} / {m['e_r']:.4f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="fsae-ev")
    args = ap.parse_args()
    base = load_vehicle(args.vehicle)
    print("| controller | step 0.1 rad | step 0.12 rad | sine 0.1 rad | sine 0.13 rad |")
    print("|---|---|---|---|---|")
    for name, sensing in ROWS:
        car, controller = resolve(base, name)
        label = name if sensing is None else f"{name}, {sensing[0]} sensors + {sensing[1]}"
        cells = []
        for sc in SCENARIOS:
            ctrl = controller if sensing is None else with_sensing(controller, *sensing)
            cells.append(cell(Simulation(car, ctrl, sc).solve()))
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
