"""The result of a simulation: named signals with units, the run's stability verdict,
and ways to look at it (``to_pandas``, ``save``, ``plot``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from evdiff.models.layout import AXLE_NAMES, LOG, MOTORS, NORMAL_ENDS, STATE

_AXLE_WHEELS = {"front": ("fl", "fr"), "rear": ("rl", "rr")}  # (left, right)
_WHEEL_NUMBER = {"fl": 1, "fr": 2, "rr": 3, "rl": 4}


def _signal_table():
    """name -> (column in the log, unit), from the log row's declaration. Derived signals
    are added in Solution."""
    return {r.name: (LOG[r.name], r.unit) for r in LOG if r.signal}


SIGNALS = _signal_table()
DERIVED_UNITS = {
    "side_slip_rad": "rad", "yaw_rate_target_radps": "rad/s", **{f"power_{m}_W": "W" for m in MOTORS},
    **{f"motor_speed_{m}_radps": "rad/s" for m in MOTORS},
    "inner_wheel": "-", "slip_ratio_inner": "-", "fx_inner_N": "N",
}


def _motor_signals(m: str) -> set[str]:
    return {f"torque_{m}_Nm", f"torque_cmd_{m}_Nm", f"torque_{m}_state_Nm", f"power_{m}_W", f"motor_speed_{m}_radps"}


def _axle_signals(a: str) -> set[str]:
    return {f"diff_{a}_transfer_Nm", f"diff_{a}_locked"}


@dataclass
class Solution:
    """Signals of one run, indexed by name: ``sol["side_slip_rad"]`` (numpy array).

    ``stable`` is False when the run lost stability; then ``cause`` says how and
    ``t_loss_s`` when, and the signals end there (a run the driver brought to rest ends
    ``"stopped"``, and is stable). ``motors`` are the car's motors (their torque and power
    signals are listed; the other slots' are not), ``driven`` its driven wheels. ``log``
    has one column per name of ``columns`` (rows of :data:`~evdiff.models.layout.LOG`);
    ``fixed`` are the signals the run held at one value (not logged). ``rk_steps`` counts
    the integrator's Runge-Kutta steps (of the run's ``meta['method']``, rk2 or rk4).
    """

    log: np.ndarray
    wheelbase_m: float
    columns: tuple = tuple(r.name for r in LOG)
    fixed: dict = field(default_factory=dict)
    cause: str = "stable"
    t_loss_s: float | None = None
    controller: str = ""
    scenario: object = None
    vehicle_name: str = ""
    rk_steps: int = 0
    wall_time_s: float = 0.0
    motors: tuple = ("rr", "rl")
    driven: tuple = ("rr", "rl")
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self._column = {n: i for i, n in enumerate(self.columns)}

    def __repr__(self) -> str:
        """Short: what ran, how it ended and how long; never the log itself."""
        scenario = getattr(self.scenario, "name", None)
        end = "stable" if self.stable else f"lost stability: {self.cause} at {self.t_loss_s:.3f} s"
        duration = float(self.t[-1] - self.t[0]) if len(self) else 0.0
        return (f"Solution({len(self)} x {len(self.columns)} log, vehicle={self.vehicle_name!r}, "
                f"controller={self.controller!r}, scenario={scenario!r}, {end}, duration {duration:.3f} s)")

    @property
    def stable(self) -> bool:
        return self.cause in NORMAL_ENDS

    @property
    def names(self) -> list[str]:
        hidden = set()
        for m in MOTORS:
            if m not in self.motors:
                hidden |= _motor_signals(m)
        for a in AXLE_NAMES:
            if a not in self.motors:
                hidden |= _axle_signals(a)
        known = [n for n in SIGNALS if n in self._column or n in self.fixed]
        return [n for n in (*known, *DERIVED_UNITS) if n not in hidden]

    def vectors(self, layout=STATE) -> np.ndarray:
        """The packed vectors of ``layout`` (STATE or INPUT) at every logged instant, shape
        (rows, layout.size): what the run's kernels held (a row it did not log is its fixed
        value, or 0)."""
        out = np.zeros((len(self), layout.size))
        for i, row in enumerate(layout):
            if row.name in self._column:
                out[:, i] = self.log[:, self._column[row.name]]
            elif row.name in self.fixed:
                out[:, i] = self.fixed[row.name]
        return out

    def unit(self, name: str) -> str:
        if name in SIGNALS:
            return SIGNALS[name][1]
        return DERIVED_UNITS[name]

    @property
    def inner_axle(self) -> str:
        """The driven axle whose inner wheel the '_inner' signals follow: the rear if it is
        driven (the paper's), else the front."""
        return "rear" if any(w in self.driven for w in ("rl", "rr")) else "front"

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self._column:
            return self.log[:, self._column[name]]
        if name in self.fixed:
            return np.full(len(self), float(self.fixed[name]))
        if name == "side_slip_rad":  # beta: heading to velocity of the mass centre
            return np.arctan2(self["vy_mps"], self["vx_mps"])
        if name == "yaw_rate_target_radps":  # neutral-steer r* = vx delta / l (E36)
            return self["vx_mps"] * self["steer_rad"] / self.wheelbase_m
        if name.startswith("motor_speed_") and name.endswith("_radps") and name[12:-6] in MOTORS:
            # a wheel motor turns with its wheel, an axle motor with its differential's carrier (the mean)
            wheels = _AXLE_WHEELS.get(name[12:-6], (name[12:-6],))
            return sum(self[f"wheel_speed_{w}_radps"] for w in wheels) / len(wheels)
        if name.startswith("power_") and name.endswith("_W") and name[6:-2] in MOTORS:
            # motor mechanical power, > 0 drawn, < 0 regenerated
            m = name[6:-2]
            return self[f"torque_{m}_Nm"] * self[f"motor_speed_{m}_radps"]
        left, right = _AXLE_WHEELS[self.inner_axle]
        left_turn = self["steer_rad"] >= 0  # the inner wheel of a left turn is the left one
        if name == "inner_wheel":
            return np.where(left_turn, _WHEEL_NUMBER[left], _WHEEL_NUMBER[right])
        if name == "slip_ratio_inner":
            return np.where(left_turn, self[f"slip_ratio_{left}"], self[f"slip_ratio_{right}"])
        if name == "fx_inner_N":
            return np.where(left_turn, self[f"fx_{left}_N"], self[f"fx_{right}_N"])
        raise KeyError(f"no signal '{name}' (signals: {', '.join(self.names)})")

    def __len__(self) -> int:
        return self.log.shape[0]

    @property
    def t(self) -> np.ndarray:
        return self["time_s"]

    def final(self) -> dict:
        """The last logged values of the main signals, keyed by signal name (the names
        ``sol[...]`` takes: ``side_slip_rad``, ``yaw_rate_radps``, ...)."""
        keys = ("time_s", "side_slip_rad", "yaw_rate_radps", "yaw_rate_target_radps", "vx_mps", "vy_mps",
                "roll_rad", *(f"torque_{m}_Nm" for m in self.motors), *(f"slip_ratio_{w}" for w in self.driven))
        return {k: float(self[k][-1]) for k in keys} if len(self) else {}

    def metrics(self) -> dict:
        from evdiff.metrics import compute_metrics

        return compute_metrics(self)

    def energy(self, vehicle=None, cumulative: bool = False):
        """The run's energy ledger (docs/energy.md): a dict of terms in J over the run
        (``motor_work_J``, ``motor_drive_work_J``, ``motor_regen_work_J``, ``tyre_slip_work_J``,
        ..., ``residual_J``); with ``cumulative`` a DataFrame of the same terms from the start
        to every logged instant (column ``time_s`` first). ``vehicle``: the Vehicle the run
        used (default: the one the solution carries, or its preset by name, checked against
        the logged loads)."""
        from evdiff.metrics.energy import energy_ledger, run_vehicle_params

        ledger = energy_ledger(self, run_vehicle_params(self, vehicle), self.motors, cumulative=cumulative)
        if not cumulative:
            return ledger
        import pandas as pd

        return pd.DataFrame(ledger)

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

    def plot(self, path: str | Path | None = None, signals=None, ax=None, others=(), labels=None):
        """Steer input, side slip, yaw rate against r*, each motor's torque, the inner
        driven wheel's slip and the driven wheels' speeds (or the named ``signals``), with
        the loss of stability marked; ``others``: more solutions to overlay; ``ax``: an
        Axes or one per panel to draw into; ``path``: save as .png, .pdf or .svg. Leaves
        matplotlib's backend alone. See :func:`evdiff.solution.plotting.plot_solutions`."""
        from evdiff.solution.plotting import plot_solutions

        return plot_solutions([self, *others], path=path, signals=signals, ax=ax, labels=labels)
