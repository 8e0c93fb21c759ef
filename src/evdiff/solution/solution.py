"""The result of a simulation: named signals with units, the run's stability verdict,
and ways to look at it (``to_pandas``, ``save``, ``plot``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from evdiff.models.layout import LOG


def _signal_table():
    """name -> (column in the log, unit), from the log row's declaration. Derived signals
    are added in Solution."""
    return {r.name: (LOG[r.name], r.unit) for r in LOG if r.signal}


SIGNALS = _signal_table()
DERIVED_UNITS = {
    "side_slip_rad": "rad", "yaw_rate_target_radps": "rad/s", "power_rr_W": "W", "power_rl_W": "W",
    "inner_wheel": "-", "slip_ratio_inner": "-", "fx_inner_N": "N",
}


@dataclass
class Solution:
    """Signals of one run, indexed by name: ``sol["side_slip_rad"]`` (numpy array).

    ``stable`` is False when the run lost stability; then ``cause`` says how and
    ``t_loss_s`` when, and the signals end there.
    """

    log: np.ndarray
    wheelbase_m: float
    cause: str = "stable"
    t_loss_s: float | None = None
    controller: str = ""
    scenario: object = None
    vehicle_name: str = ""
    rk4_steps: int = 0
    wall_time_s: float = 0.0
    meta: dict = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        return self.cause == "stable"

    @property
    def names(self) -> list[str]:
        return list(SIGNALS) + list(DERIVED_UNITS)

    def unit(self, name: str) -> str:
        if name in SIGNALS:
            return SIGNALS[name][1]
        return DERIVED_UNITS[name]

    def __getitem__(self, name: str) -> np.ndarray:
        if name in SIGNALS:
            return self.log[:, SIGNALS[name][0]]
        if name == "side_slip_rad":  # beta: heading to velocity of the mass centre
            return np.arctan2(self["vy_mps"], self["vx_mps"])
        if name == "yaw_rate_target_radps":  # neutral-steer r* = vx delta / l (E36)
            return self["vx_mps"] * self["steer_rad"] / self.wheelbase_m
        if name == "power_rr_W":  # motor mechanical power, > 0 drawn, < 0 regenerated
            return self["torque_rr_Nm"] * self["wheel_speed_rr_radps"]
        if name == "power_rl_W":
            return self["torque_rl_Nm"] * self["wheel_speed_rl_radps"]
        if name == "inner_wheel":  # inner driven wheel: rear-left in a left turn (delta >= 0)
            return np.where(self["steer_rad"] >= 0, 4, 3)
        if name == "slip_ratio_inner":
            return np.where(self["steer_rad"] >= 0, self["slip_ratio_rl"], self["slip_ratio_rr"])
        if name == "fx_inner_N":
            return np.where(self["steer_rad"] >= 0, self["fx_rl_N"], self["fx_rr_N"])
        raise KeyError(f"no signal '{name}' (signals: {', '.join(self.names)})")

    def __len__(self) -> int:
        return self.log.shape[0]

    @property
    def t(self) -> np.ndarray:
        return self["time_s"]

    def final(self) -> dict:
        """The last logged values of the main signals."""
        keys = ("time_s", "side_slip_rad", "yaw_rate_radps", "yaw_rate_target_radps", "vx_mps", "vy_mps",
                "roll_rad", "torque_rl_Nm", "torque_rr_Nm", "slip_ratio_rl", "slip_ratio_rr")
        short = {"side_slip_rad": "beta", "yaw_rate_radps": "yaw_rate", "yaw_rate_target_radps": "yaw_rate_target",
                 "vx_mps": "vx", "vy_mps": "vy", "roll_rad": "roll", "time_s": "t"}
        return {short.get(k, k): float(self[k][-1]) for k in keys} if len(self) else {}

    def metrics(self) -> dict:
        from evdiff.metrics import compute_metrics

        return compute_metrics(self)

    def to_pandas(self):
        """All signals as a DataFrame, one column per signal (units in the names)."""
        import pandas as pd

        cols = {n: self[n] for n in self.names}
        return pd.DataFrame(cols)

    def save(self, path: str | Path) -> Path:
        """Write the signals as CSV or Parquet (by the file's suffix)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        df = self.to_pandas()
        if path.suffix == ".parquet":
            df.to_parquet(path, index=False)
        elif path.suffix == ".csv":
            df.to_csv(path, index=False)
        else:
            raise ValueError(f"{path}: choose a .csv or .parquet file")
        return path

    def plot(self, path: str | Path | None = None, signals=None):
        """Side slip, yaw rate against r*, inner-wheel slip and force, wheel speeds."""
        from evdiff.solution.plotting import plot_solution

        return plot_solution(self, path=path, signals=signals)
