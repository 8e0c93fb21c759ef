"""Make quickstart_series.csv: the 'measured' yaw rate and side slip of fsae-ev with the
equal-torque controller in a 0.05 rad step at 15 m/s (2 s, step at 0.5 s), simulated with
known parameters the quickstart calibration then recovers:

    tyre.scaling.LKY = 1.2, suspension.roll_stiffness_front_fraction = 0.6

Sampled at 100 Hz (every tenth controller sample), as a logger would. Run:
    python examples/calibration/make_series.py
"""

from pathlib import Path

from evdiff.scenarios.scenario import scenario_from_dict
from evdiff.simulation.simulation import Simulation
from evdiff.parameters.vehicle import load_vehicle

TRUE = {"tyre.scaling.LKY": 1.2, "suspension.roll_stiffness_front_fraction": 0.6}
SCENARIO = {"kind": "step", "amplitude_rad": 0.05, "speed_mps": 15.0, "onset_s": 0.5, "duration_s": 2.0}


def main(path=Path(__file__).with_name("quickstart_series.csv")):
    vehicle = load_vehicle("fsae-ev", **TRUE)
    sol = Simulation(vehicle, "equal-torque", scenario_from_dict(SCENARIO, origin="make_series")).solve()
    df = sol.to_pandas()[["time_s", "yaw_rate_radps", "side_slip_rad"]].iloc[::10]
    df.to_csv(path, index=False, float_format="%.8g")
    return path


if __name__ == "__main__":
    print(main())
