"""Sensors and an estimator run offline, sample by sample, on a logged run (docs/sensing.md):
what a controller would have seen, without running the loop again. For studying an
estimator on recorded or simulated data."""

from __future__ import annotations

import numpy as np

from evdiff.models.layout import M_AX, M_AY, M_BETA, M_DELTA, M_R, M_SOG, M_T, M_VX, M_VY, M_W1, N_MEAS
from evdiff.sensing import sensors as S


def true_measurements(sol) -> np.ndarray:
    """The true measurement vector of every logged sample of ``sol`` (anything indexable by
    signal name with a ``t``: a Solution), one row per sample."""
    m = np.zeros((len(sol.t), N_MEAS))
    m[:, M_T], m[:, M_VX], m[:, M_VY] = sol.t, sol["vx_mps"], sol["vy_mps"]
    m[:, M_BETA], m[:, M_R], m[:, M_DELTA] = sol["side_slip_rad"], sol["yaw_rate_radps"], sol["steer_rad"]
    for i, w in enumerate(("fl", "fr", "rr", "rl")):
        m[:, M_W1 + i] = sol[f"wheel_speed_{w}_radps"]
    m[:, M_AX], m[:, M_AY] = sol["ax_mps2"], sol["ay_mps2"]
    m[:, M_SOG] = np.hypot(sol["vx_mps"], sol["vy_mps"])
    return m


def estimate_side_slip(rows: np.ndarray, module, ep: np.ndarray, sensors="ideal", ts: float = 1e-3) -> np.ndarray:
    """The side slip (rad) the estimator ``module`` (an entry of the estimator registry, with
    its packed parameters ``ep``) gives at each row of ``rows`` (true measurements sampled
    every ``ts`` s) seen through ``sensors`` (a preset name, file or mapping)."""
    sp = S.pack(S.load_sensors(sensors), ts)
    ss = S.initial_state(sp)
    es = module.initial_state(ep, rows[0, M_VX])
    beta = np.empty(len(rows))
    for k in range(len(rows)):
        m = rows[k].copy()
        S.sense(sp, ss, m)
        module.estimate(ep, es, m)
        beta[k] = m[M_BETA]
    return beta
