"""The runs of the study: each of the paper's tests with each method, and the numbers a run
gives beyond E34-E36 (the features the claims and the report read).

``run_matrix(vehicle)`` gives the 12 runs (:data:`~evdiff.experiments.paper.SCENARIOS` x
:data:`~evdiff.experiments.paper.CONTROLLERS`); ``runs_frame``, ``table2_frame`` and
``records`` turn them into what is written and judged. The physics comes from the model:
the tyre from the vehicle, the static loads and the motor limits from
:mod:`evdiff.models.vehicle`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from evdiff.experiments.paper import (
    CONTROLLERS, MOTOR_LIMIT_FRACTION, SCENARIOS, SETTLE_BAND_FRACTION, SETTLE_BAND_MIN_RAD, TABLE2_COLUMNS, TAIL_S,
)
from evdiff.models.vehicle import G, motor_torque_limits, static_loads

Progress = Callable[[str], None]
"""Called once per finished unit of work (a run, a figure) with a short message."""


@dataclass
class Run:
    """One simulation of the study: the solution and its flat row of numbers (metrics of
    E34-E36 plus the features below), every value finite."""

    scenario: str
    controller: str
    solution: object
    row: dict


def _tyre_and_loads(vehicle):
    return vehicle.magic_formula(), static_loads(vehicle)


def _axle_friction_use(tyre, sol, wheels, sel, pressure):
    """Load-weighted friction use of an axle's tyres over time:
    sum_i sqrt((Fx_i/mu_x,i)^2 + (Fy_i/mu_y,i)^2) / sum_i Fz_i, with mu_x, mu_y the
    Magic Formula peaks at each tyre's load and inclination. 1 = both tyres on their
    friction ellipse; a lifted wheel adds neither force nor load."""
    kw = {} if pressure is None else {"pressure": pressure}
    num = np.zeros(int(sel.sum()))
    den = np.zeros(int(sel.sum()))
    for w in wheels:
        fz = np.maximum(sol[f"fz_{w}_N"][sel], 0.0)
        mux, muy = tyre.peak_friction(np.maximum(fz, 1.0), gamma=sol[f"inclination_{w}_rad"][sel], **kw)
        num += np.hypot(sol[f"fx_{w}_N"][sel] / np.atleast_1d(mux), sol[f"fy_{w}_N"][sel] / np.atleast_1d(muy))
        den += fz
    return num / np.maximum(den, 1.0)


def run_features(sol, vehicle, tyre=None, static=None) -> dict:
    """Numbers beyond E34-E36 that the claims and the report need (all finite):

    ``*_tail``: means over the last :data:`TAIL_S` s of the metric window (of the run, if
    it was lost earlier); ``tail_max_abs_dbeta_dt``, ``tail_max_abs_dr_dt``: largest rates
    there; ``beta_settling_time_s``: time after the onset from which beta stays in the
    settling band (-1 for a lost run); ``min_inner_fz_ratio``: lowest load of the inner
    driven wheel over the window, per unit of its static load; ``*_end``: the inner driven
    wheel at the last logged instant (the loss, for a lost run), with the torque its load
    could carry, mu_x Fz R; ``peak_friction_use_*``: largest load-weighted friction use of
    the front/rear tyres (1 = on the friction ellipse); ``motor_limit_fraction``: share of the
    window with a motor at its torque/power limit.
    """
    if tyre is None or static is None:
        tyre, static = _tyre_and_loads(vehicle)
    t = sol.t
    t0, t1 = sol.scenario.window
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    if not sel.any():
        sel = np.zeros(len(t), dtype=bool)
        sel[-1] = True
    t_end = float(t[sel][-1])
    tail = sel & (t >= t_end - TAIL_S - 1e-9)
    beta = sol["side_slip_rad"]
    r = sol["yaw_rate_radps"]
    r_star = sol["yaw_rate_target_radps"]
    if len(t) > 2:
        dbeta, dr = np.gradient(beta, t), np.gradient(r, t)
    else:
        dbeta = dr = np.zeros(len(t))
    left = sol["steer_rad"] >= 0  # a left turn: rear-left (4) is the inner driven wheel
    fz_inner = np.where(left, sol["fz_rl_N"], sol["fz_rr_N"])
    kin_inner = sol["slip_ratio_inner"]
    tq_inner = np.where(left, sol["torque_rl_Nm"], sol["torque_rr_Nm"])
    fz_static_rear = float(static[2])

    beta_w = beta[sel]
    beta_final = float(np.mean(beta[tail]))
    band = max(SETTLE_BAND_FRACTION * float(np.max(np.abs(beta_w))), SETTLE_BAND_MIN_RAD)
    outside = np.nonzero(np.abs(beta_w - beta_final) > band)[0]
    settling = float(t[sel][outside[-1]] - t0) if len(outside) else 0.0
    if not sol.stable:
        settling = -1.0

    pressure = vehicle.tyre.pressure_Pa
    use_front = _axle_friction_use(tyre, sol, ("fl", "fr"), sel, pressure)
    use_rear = _axle_friction_use(tyre, sol, ("rl", "rr"), sel, pressure)
    fz_end = max(float(fz_inner[-1]), 0.0)
    kw = {} if pressure is None else {"pressure": pressure}
    mux_end = float(tyre.peak_friction(max(fz_end, 1.0), **kw)[0])

    at_limit = np.zeros(int(sel.sum()), dtype=bool)
    for m in vehicle.powertrain.motor_names:
        limit = motor_torque_limits(vehicle, m, sol[f"motor_speed_{m}_radps"][sel])
        at_limit |= np.abs(sol[f"torque_{m}_Nm"][sel]) >= MOTOR_LIMIT_FRACTION * limit
    ay = sol["ay_mps2"]

    feats = {
        "beta_tail": beta_final,
        "yaw_rate_tail": float(np.mean(r[tail])),
        "yaw_rate_target_tail": float(np.mean(r_star[tail])),
        "slip_ratio_inner_tail": float(np.mean(kin_inner[tail])),
        "ay_tail_g": float(np.mean(ay[tail])) / G,
        "peak_abs_ay_g": float(np.max(np.abs(ay[sel]))) / G,
        "tail_max_abs_dbeta_dt": float(np.max(np.abs(dbeta[tail]))),
        "tail_max_abs_dr_dt": float(np.max(np.abs(dr[tail]))),
        "beta_settling_time_s": settling,
        "min_inner_fz_ratio": float(np.min(fz_inner[sel])) / fz_static_rear,
        "inner_fz_end_N": float(fz_inner[-1]),
        "inner_fz_end_ratio": float(fz_inner[-1]) / fz_static_rear,
        "inner_slip_ratio_end": float(kin_inner[-1]),
        "inner_torque_end_Nm": float(tq_inner[-1]),
        "inner_traction_limit_end_Nm": mux_end * fz_end * vehicle.wheels.radius_m,
        "peak_friction_use_front": float(np.max(use_front)),
        "peak_friction_use_rear": float(np.max(use_rear)),
        "motor_limit_fraction": float(np.mean(at_limit)) if len(at_limit) else 0.0,
        "t_end_s": float(t[-1]),
    }
    return feats


def simulate_run(vehicle, scenario_key: str, controller: str, tyre=None, static=None) -> Run:
    """One run of the study: ``vehicle`` (a Vehicle), a built-in scenario, a built-in
    controller."""
    from evdiff.scenarios import load_scenario
    from evdiff.simulation import simulate

    sol = simulate(vehicle, controller, load_scenario(scenario_key))
    row = {"scenario": scenario_key, "controller": controller}
    for k, v in sol.metrics().items():
        row[k] = v
    row.update(run_features(sol, vehicle, tyre, static))
    for k, v in row.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise RuntimeError(f"{scenario_key}/{controller}: {k} is not finite ({v})")
    return Run(scenario_key, controller, sol, row)


def run_matrix(vehicle, progress: Progress | None = None, label: str = "") -> dict:
    """The 12 runs (:data:`SCENARIOS` x :data:`CONTROLLERS`) of ``vehicle``:
    ``{(scenario, controller): Run}``."""
    tyre, static = _tyre_and_loads(vehicle)
    runs = {}
    for sc in SCENARIOS:
        for c in CONTROLLERS:
            runs[(sc, c)] = simulate_run(vehicle, sc, c, tyre, static)
            if progress is not None:
                progress(f"{label}{sc} / {c}")
    return runs


ESTIMATED = ("side-slip-pid", "automotive", "ekf")
"""The paper's controller on what a car measures: automotive sensors, side slip from the EKF."""


def estimated_runs(vehicle, progress: Progress | None = None) -> list[dict]:
    """The paper's four tests with :data:`ESTIMATED`: one row each (test, stable, cause,
    e_beta, e_r and the side-slip estimate's RMS and peak error)."""
    from evdiff.scenarios import load_scenario
    from evdiff.simulation import Simulation

    controller, sensors, estimator = ESTIMATED
    rows = []
    for sc in SCENARIOS:
        sol = Simulation(vehicle, controller, load_scenario(sc), sensors=sensors, estimator=estimator).solve()
        m = sol.metrics()
        rows.append({"scenario": sc, "stable": sol.stable, "cause": sol.cause, "t_loss_s": m["t_loss_s"],
                     "e_beta": m["e_beta"], "e_r": m["e_r"],
                     "beta_estimate_rms_error_rad": m["side_slip_estimate_rms_error_rad"],
                     "beta_estimate_peak_error_rad": m["side_slip_estimate_peak_error_rad"]})
        if progress is not None:
            progress(f"{sc} / {controller} on {sensors} sensors + {estimator}")
    return rows


def runs_frame(runs: dict):
    """All rows of ``runs`` as a DataFrame (one row per run)."""
    import pandas as pd

    return pd.DataFrame([run.row for run in runs.values()])


def table2_frame(runs: dict):
    """The analogue of the paper's Table 2 for all four tests: the columns of
    :data:`TABLE2_COLUMNS`."""
    df = runs_frame(runs)[list(TABLE2_COLUMNS)].copy()
    df["stable"] = df["stable"].astype(bool)
    return df


def table2_markdown(df) -> str:
    """Markdown of :func:`table2_frame` (rad, rad/s; t_loss_s '-' for a stable run)."""
    lines = ["| scenario | controller | e_beta (rad) | e_r (rad/s) | stable | t_loss (s) |",
             "|---|---|---:|---:|:---:|---:|"]
    for row in df.itertuples(index=False):
        t_loss = "-" if row.stable else f"{row.t_loss_s:.3f}"
        lines.append(f"| {row.scenario} | {row.controller} | {row.e_beta:.5f} | {row.e_r:.5f} | "
                     f"{'yes' if row.stable else 'no'} | {t_loss} |")
    return "\n".join(lines) + "\n"


def records_from_frame(df) -> dict:
    """``{(scenario, controller): row dict}`` from a runs DataFrame (as written to
    ``runs.csv``), with ``stable`` as bool: what :mod:`evdiff.experiments.claims` reads."""
    out = {}
    for rec in df.to_dict(orient="records"):
        rec["stable"] = _as_bool(rec["stable"])
        out[(rec["scenario"], rec["controller"])] = rec
    return out


def _as_bool(value) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1", "yes")
    return bool(value)


def records(runs: dict) -> dict:
    """``{(scenario, controller): row}`` of a run matrix."""
    return {key: run.row for key, run in runs.items()}
