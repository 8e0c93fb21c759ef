"""The paper's error metrics (E34-E36) and the other numbers a run is judged by.

e_beta = (1/t_w) integral over the window of |beta* - beta| dt, beta* = 0, and
e_r = (1/t_w) integral of |r* - r| dt with r* = vx delta / l (neutral steer), where the
window is the scenario's: the 5 s after a step's onset, the 6 s of a sine (the spans the
paper's figures show). A run that lost stability inside the window is averaged over the
part it lived (``window_complete`` False): the table then says it diverged, and when.
A window with fewer than two logged samples (a run shorter than its onset, one that lost
stability before the window began) has no mean and no peak: those metrics are None
("none" in tables), never 0.

Energies are mechanical, at the wheel, per motor: the integral of the motor torque times
its speed (an axle motor's: its wheels' mean) over the whole run, split into drawn
(T w > 0) and regenerated (T w < 0); motor and inverter losses are not modelled. Where
that work goes (tyre slip, brakes, rolling resistance, roll, the stored energy) is the
energy ledger of :mod:`evdiff.metrics.energy`, whose totals are the ``energy_*_J`` columns.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


_ENERGY_ORDER = ("rl", "rr", "fl", "fr", "front", "rear")  # the paper's motors first


ENERGY_COLUMNS = {
    "motor_work_J": "net work of all motors (drive + regeneration)",
    "motor_regen_work_J": "work of the motors while regenerating (<= 0)",
    "brake_work_J": "work of the friction brakes (<= 0)",
    "tyre_slip_work_J": "work of the tyre forces on the contact patches' slip velocities (<= 0 but camber thrust)",
    "roll_coupling_source_J": "roll work of the lateral tyre forces that the uncoupled roll model takes from nowhere",
    "residual_J": "what the ledger leaves over: all work minus the change of the stored energy",
}
"""The energy ledger's terms a results table carries, each as ``energy_<key>``."""


class Metric(NamedTuple):
    name: str
    kind: str  # 'float', 'bool' or 'string' (how a results table stores it)
    unit: str
    description: str


METRICS: tuple[Metric, ...] = (
    Metric("e_beta", "float", "rad", "mean |beta* - beta| over the window, beta* = 0 (E34)"),
    Metric("e_r", "float", "rad/s", "mean |r* - r| over the window, r* = vx delta / l (E35, E36)"),
    Metric("window_start_s", "float", "s", "start of the metric window"),
    Metric("window_end_s", "float", "s", "end of the metric window"),
    Metric("window_complete", "bool", "-", "the run lived to the end of the window"),
    Metric("stable", "bool", "-", "the run never lost stability"),
    Metric("cause", "string", "-", "how the run ended ('stable', 'spin', 'wheel lock', ...)"),
    Metric("t_loss_s", "float", "s", "when stability was lost; none for a stable run"),
    Metric("peak_abs_side_slip_rad", "float", "rad", "largest |beta| in the window"),
    Metric("peak_abs_yaw_rate_error_radps", "float", "rad/s", "largest |r* - r| in the window"),
    Metric("peak_inner_slip_ratio", "float", "-", "inner driven wheel's slip ratio of largest size in the window"),
    Metric("min_vx_mps", "float", "m/s", "lowest forward speed"),
    Metric("peak_abs_torque_difference_Nm", "float", "N m",
           "largest |sum over the axles of (right - left) drive torque| (the paper's car: |T_RR - T_RL|)"),
    *(Metric(f"energy_{what}_{m}_J", "float", "J", f"mechanical energy {what} by motor {m} (0 if the car has none)")
      for m in _ENERGY_ORDER for what in ("drawn", "regen")),
    *(Metric(f"{sig}_estimate_{kind}_error_{unit}", "float", unit.replace("mps", "m/s"),
             f"{kind} of (what the controller saw - true) {sig} over the run (0 if it saw the truth)")
      for sig, unit in (("side_slip", "rad"), ("vx", "mps")) for kind in ("rms", "peak")),
    *(Metric(f"energy_{key}", "float", "J", f"energy ledger over the run: {what} (docs/energy.md; none if the "
             "run's vehicle is not known by its name)") for key, what in ENERGY_COLUMNS.items()),
)
"""Every number :func:`compute_metrics` returns, in its order: the one declaration the
results tables (sweeps) take their columns from."""


def _trapezoid_weights(x):
    """w with sum_k y_k w_k the trapezoidal rule of y over the samples x: w_k = 0.5 (x_k+1 -
    x_k-1), halved at the ends (0 for fewer than two samples). Made once per run, each
    integral is one dot product."""
    dx = np.diff(x)
    return 0.5 * (np.concatenate((dx, [0.0])) + np.concatenate(([0.0], dx)))


def compute_metrics(sol, window: tuple[float, float] | None = None) -> dict:
    """Metrics of a :class:`~evdiff.solution.Solution` (the keys of :data:`METRICS`, in
    order); all values finite floats, bools or text, and None for the window's metrics
    when the window holds fewer than two samples, for ``t_loss_s`` of a stable run and for the energy columns when the run's
    vehicle is not known (:func:`_energy_columns`)."""
    t = sol.t
    if window is None:
        window = sol.scenario.window if sol.scenario is not None else (float(t[0]), float(t[-1]))
    t0, t1 = window
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    tw = t[sel]
    span = float(tw[-1] - tw[0]) if len(tw) > 1 else 0.0
    lived = span > 0  # a window of at least two samples: else its means and peaks are None
    abs_beta = np.abs(sol["side_slip_rad"][sel])
    abs_r_err = np.abs((sol["yaw_rate_target_radps"] - sol["yaw_rate_radps"])[sel])
    w_window = _trapezoid_weights(tw)
    e_beta = float(abs_beta @ w_window) / span if lived else None  # E34 (beta* = 0)
    e_r = float(abs_r_err @ w_window) / span if lived else None  # E35, E36
    kin = sol["slip_ratio_inner"][sel]
    i_peak = int(np.argmax(np.abs(kin))) if lived else 0
    out = {
        "e_beta": e_beta,
        "e_r": e_r,
        "window_start_s": float(t0),
        "window_end_s": float(t1),
        "window_complete": bool(len(tw) > 0 and tw[-1] >= t1 - 1.5 * _dt(t)),
        "stable": bool(sol.stable),
        "cause": sol.cause,
        "t_loss_s": float(sol.t_loss_s) if sol.t_loss_s is not None else None,
        "peak_abs_side_slip_rad": float(np.max(abs_beta)) if lived else None,
        "peak_abs_yaw_rate_error_radps": float(np.max(abs_r_err)) if lived else None,
        "peak_inner_slip_ratio": float(kin[i_peak]) if lived else None,
        "min_vx_mps": float(np.min(sol["vx_mps"])),
        "peak_abs_torque_difference_Nm": float(np.max(np.abs(
            (sol["drive_torque_fr_Nm"] - sol["drive_torque_fl_Nm"]) + (sol["drive_torque_rr_Nm"] - sol["drive_torque_rl_Nm"])))),
    }
    w_run = _trapezoid_weights(t)
    for m in _ENERGY_ORDER:
        if m not in sol.motors:  # a slot the car has not
            out[f"energy_drawn_{m}_J"] = out[f"energy_regen_{m}_J"] = 0.0
            continue
        p = sol[f"power_{m}_W"]
        out[f"energy_drawn_{m}_J"] = float(np.maximum(p, 0.0) @ w_run)
        out[f"energy_regen_{m}_J"] = float(np.maximum(-p, 0.0) @ w_run)
    for sig, name, unit in (("side_slip", "side_slip_rad", "rad"), ("vx", "vx_mps", "mps")):
        seen = f"measured_{name}"
        err = (sol[seen] - sol[name]) if seen in sol.columns and len(t) else np.zeros(1)
        out[f"{sig}_estimate_rms_error_{unit}"] = float(np.sqrt(np.mean(err * err)))
        out[f"{sig}_estimate_peak_error_{unit}"] = float(np.max(np.abs(err)))
    out.update(_energy_columns(sol))
    return out


def _energy_columns(sol) -> dict:
    """The ledger's totals of :data:`ENERGY_COLUMNS`; None each when the run's vehicle cannot
    be known (a modified vehicle the solution does not carry): no number rather than a
    wrong one."""
    from evdiff.errors import EvdiffInputError

    try:
        ledger = sol.energy()
    except EvdiffInputError:
        return {f"energy_{k}": None for k in ENERGY_COLUMNS}
    return {f"energy_{k}": ledger[k] for k in ENERGY_COLUMNS}


def _dt(t):
    return float(t[1] - t[0]) if len(t) > 1 else 0.0
