"""The cost of one parameter vector: every target's run, compared with what it must show.

- **Series** (measured ``y_s(t_i)`` of signal ``s`` with weight ``w_s``): the run's signal
  is interpolated linearly onto the measured time base, and each sample gives the
  residual ``w_s (yhat_s(t_i) - y_s(t_i)) / sqrt(N_s)``, so a series adds
  ``sum_s w_s^2 mean_i (yhat_s - y_s)^2``: a weight is one over the error scale of its signal
  (1/rad/s, 1/rad), and a series' cost does not grow with its sampling rate.
- **Metric** ``{value, tolerance}``: residual ``(m - value) / tolerance``; ``{value, factor}``:
  residual ``ln(m / value) / ln(factor)`` (a metric off by the factor either way costs 1, so a
  table whose numbers span decades is fitted by ratios).
- **Order** (``orders:``, a metric over several named targets, smallest first, each next at
  least ``ratio`` times the one before): a constraint, one per pair out of order.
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

With ``graded`` (optimizer option), a violated constraint costs ``penalty (1 + g)``, where
``g`` in [0, 1] says how far it is missed, so differential evolution has a direction while
no point is feasible yet: a run that must hold but lost stability, ``1 - t_loss / duration``
(losing later is nearer); a run that must lose stability but held, ``1 - peak |beta| /
side-slip limit`` (nearer the limit is nearer); an order out of place by ``m_a`` and ``m_b``
(needing ``m_b >= ratio m_a``), ``(ratio m_a - m_b) / (ratio m_a + m_b)``; a failed run or
a metric that is not a number, 1. A violation costs between ``penalty`` and ``2 penalty``,
so every infeasible point still costs more than any feasible one.

The cost is the sum of the squared residuals plus the penalties.
"""

from __future__ import annotations

import math

import numpy as np


def _clip01(x: float) -> float:
    return min(1.0, max(0.0, float(x))) if math.isfinite(x) else 1.0


def evaluate_target(target: dict, params: dict) -> dict:
    """One target's run at ``params``: its residuals (list, NaN-free), violated
    constraints (``violations``) and by how far (``shortfall``, the sum of each one's ``g``
    in [0, 1], see the module text), stability and the metrics it asks for (and those an
    order reads, ``target['record']``)."""
    from evdiff.metrics import compute_metrics
    from evdiff.sweeps.runner import build_simulation

    out = {"residuals": [], "violations": 0, "shortfall": 0.0, "stable": False, "cause": "error", "error": None, "metrics": {}}
    n_expected = sum(len(target["times"]) for _ in target["weights"]) if target["times"] else 0
    n_expected += sum(1 for v in target["metrics"].values() if not isinstance(v, bool))
    try:
        sim = build_simulation(target["context"], {"controller": target["controller"], "params": params})
        sol = sim.solve()
    except Exception as exc:  # noqa: BLE001 - a failed run is a violated constraint, not a crash
        out["error"] = f"{type(exc).__name__}: {str(exc).strip() or repr(exc)}"
        out["residuals"] = [0.0] * n_expected
        out["violations"], out["shortfall"] = 1, 1.0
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
    duration = sol.scenario.total_duration_s

    def lost_by() -> float:  # a run that had to hold: how early it lost (0 at the end, 1 at once)
        return _clip01(1.0 - (sol.t_loss_s or 0.0) / duration)

    def held_by() -> float:  # a run that had to lose: how far its side slip stayed from the limit
        beta = np.abs(np.asarray(sol["side_slip_rad"], float))
        return _clip01(1.0 - (float(beta.max()) if beta.size else 0.0) / sim.limits.side_slip_rad)

    asks_stable = "stable" in target["metrics"]
    if not sol.stable and not asks_stable:
        out["violations"] += 1
        out["shortfall"] += lost_by()
    for name in target.get("record", ()):
        got = metrics.get(name)
        out["metrics"][name] = got if isinstance(got, (int, float)) and math.isfinite(got) else None
    for name, want in target["metrics"].items():
        got = metrics.get(name)
        out["metrics"][name] = got if not isinstance(got, float) or math.isfinite(got) else None
        if isinstance(want, bool):
            if bool(got) != want:
                out["violations"] += 1
                out["shortfall"] += (held_by() if name == "stable" and not want
                                     else lost_by() if name == "stable" else 1.0)
        else:
            ok = isinstance(got, (int, float)) and math.isfinite(got)
            if len(want) == 3:  # (value, factor, 'log'): by the ratio
                value, factor, _ = want
                ok = ok and got > 0
                res.append(math.log(got / value) / math.log(factor) if ok else 0.0)
            else:
                value, tol = want
                res.append((got - value) / tol if ok else 0.0)
            out["violations"] += int(not ok)
            out["shortfall"] += float(not ok)
    # 7 significant digits: ample for the identifiability differences, and a third of the store's size
    out["sum_sq"] = float(np.sum(np.square(res)))  # the cost, from the unrounded residuals
    out["residuals"] = [float(f"{r:.7g}") for r in res]
    return out


def order_cost(values: list, ratio: float, penalty: float, graded: bool) -> float:
    """The penalty of one order over ``values`` (a metric of its targets, smallest first
    wanted, each next >= ``ratio`` times the one before; None: not a number): per pair out
    of order ``penalty``, times ``1 + g`` when ``graded``."""
    cost = 0.0
    for a, b in zip(values[:-1], values[1:]):
        if a is None or b is None:
            cost += penalty * (2.0 if graded else 1.0)
        elif not b >= ratio * a:
            den = abs(ratio * a) + abs(b)
            g = _clip01((ratio * a - b) / den) if den > 0 else 1.0
            cost += penalty * ((1.0 + g) if graded else 1.0)
    return cost


def evaluate(targets: list[dict], params: dict, penalty: float, orders=(), graded: bool = False) -> dict:
    """The cost of ``params`` over all ``targets`` and ``orders`` (each ``{"metric",
    "targets": [indices], "ratio"}``): the executor task of one evaluation."""
    parts = [evaluate_target(t, params) for t in targets]
    costs = [p.get("sum_sq", 0.0) + penalty * (p["violations"] + (p["shortfall"] if graded else 0.0))
             for p in parts]
    order_costs = [order_cost([parts[i]["metrics"].get(o["metric"]) for i in o["targets"]], o["ratio"],
                              penalty, graded) for o in orders]
    out = {"cost": float(sum(costs) + sum(order_costs)), "target_costs": costs, "targets": parts}
    if orders:
        out["order_costs"] = order_costs
    return out


def evaluate_many(targets: list[dict], points: list[dict], penalty: float, orders=(),
                  graded: bool = False) -> list[dict]:
    """Several evaluations in one task (a chunk)."""
    return [evaluate(targets, p, penalty, orders, graded) for p in points]
