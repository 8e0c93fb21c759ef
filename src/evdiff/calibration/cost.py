"""The cost of one parameter vector: every target's run, compared with what it must show.

- **Series** (measured ``y_s(t_i)`` of signal ``s`` with weight ``w_s``): the run's signal
  is interpolated linearly onto the measured time base, and each sample gives the
  residual ``w_s (yhat_s(t_i) - y_s(t_i)) / sqrt(N_s)``, so a series adds
  ``sum_s w_s^2 mean_i (yhat_s - y_s)^2``: a weight is one over the error scale of its signal
  (1/rad/s, 1/rad), and a series' cost does not grow with its sampling rate.
- **Metric** ``{value, tolerance}``: residual ``(m - value) / tolerance``.
- **Constraint** (a boolean metric, ``stable: false``): a *penalty*, not a residual; the
  cost gains ``penalty`` for each violated one. A run that loses stability where its target
  does not ask for it (a series target, or a metric target without ``stable: false``),
  or that fails, is also a violated constraint; its missing samples or metrics count
  zero in the residuals.

Penalty, not scipy's ``NonlinearConstraint``: differential evolution evaluates a
constraint point by point outside its ``workers`` map, which would run every population
serially; a penalty keeps one cost per point, in parallel, and the stored evaluations
replay exactly. The penalty (default 1000) must exceed the cost any feasible point can
have; raise it if the residuals of a poor fit run to that order.

The cost is the sum of the squared residuals plus the penalties.
"""

from __future__ import annotations

import math

import numpy as np


def evaluate_target(target: dict, params: dict) -> dict:
    """One target's run at ``params``: its residuals (list, NaN-free), violated
    constraints, stability and the metrics it asks for."""
    from evdiff.metrics import compute_metrics
    from evdiff.sweeps.runner import build_simulation

    out = {"residuals": [], "violations": 0, "stable": False, "cause": "error", "error": None, "metrics": {}}
    n_expected = sum(len(target["times"]) for _ in target["weights"]) if target["times"] else 0
    n_expected += sum(1 for v in target["metrics"].values() if not isinstance(v, bool))
    try:
        sol = build_simulation(target["context"], {"controller": target["controller"], "params": params}).solve()
    except Exception as exc:  # noqa: BLE001 - a failed run is a violated constraint, not a crash
        out["error"] = f"{type(exc).__name__}: {str(exc).strip() or repr(exc)}"
        out["residuals"] = [0.0] * n_expected
        out["violations"] = 1
        return out
    out["stable"], out["cause"] = bool(sol.stable), sol.cause
    res = []
    if target["times"]:
        t_meas = np.asarray(target["times"])
        t_sim = sol.t
        for name, w in target["weights"].items():
            y = np.asarray(target["measured"][name])
            yhat = np.interp(t_meas, t_sim, sol[name]) if len(t_sim) else np.full_like(y, np.nan)
            yhat[t_meas > (t_sim[-1] if len(t_sim) else -1.0) + 1e-9] = np.nan  # the run ended before
            r = w * (yhat - y) / math.sqrt(len(y))
            res.extend(np.nan_to_num(r, nan=0.0).tolist())
    metrics = compute_metrics(sol)
    asks_stable = "stable" in target["metrics"]
    if not sol.stable and not asks_stable:
        out["violations"] += 1
    for name, want in target["metrics"].items():
        got = metrics.get(name)
        out["metrics"][name] = got if not isinstance(got, float) or math.isfinite(got) else None
        if isinstance(want, bool):
            out["violations"] += int(bool(got) != want)
        else:
            value, tol = want
            ok = isinstance(got, (int, float)) and math.isfinite(got)
            res.append((got - value) / tol if ok else 0.0)
            out["violations"] += int(not ok)
    # 7 significant digits: ample for the identifiability differences, and a third of the store's size
    out["sum_sq"] = float(np.sum(np.square(res)))  # the cost, from the unrounded residuals
    out["residuals"] = [float(f"{r:.7g}") for r in res]
    return out


def evaluate(targets: list[dict], params: dict, penalty: float) -> dict:
    """The cost of ``params`` over all ``targets`` (the executor task of one evaluation)."""
    parts = [evaluate_target(t, params) for t in targets]
    costs = [p.get("sum_sq", 0.0) + penalty * p["violations"] for p in parts]
    return {"cost": float(sum(costs)), "target_costs": costs, "targets": parts}


def evaluate_many(targets: list[dict], points: list[dict], penalty: float) -> list[dict]:
    """Several evaluations in one task (a chunk)."""
    return [evaluate(targets, p, penalty) for p in points]
