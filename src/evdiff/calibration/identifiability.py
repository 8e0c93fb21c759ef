"""Which parameters the targets pin down, from the cost's local curvature at the optimum.

In scaled parameters ``s_k = x_k / (high_k - low_k)`` (a unit is one bounds width), the
residual vector ``r(s)`` of :mod:`evdiff.calibration.cost` has the Jacobian ``J`` (central
differences, step ``step`` of each width; one-sided at a bound). The Gauss-Newton Hessian
of the cost ``sum r^2`` is ``H = 2 J^T J`` (the Fisher information of the residuals, up to
the noise variance). The *profile curvature* of parameter k,

    c_k = H_kk - H_k,o H_oo^+ H_o,k       (o: the other parameters)

is how sharply the cost rises when k moves and the others re-fit (1 / [H^-1]_kk when H is
invertible), so it counts a parameter two others can compensate as undetermined. A
parameter is *identified* when ``c_k > 0`` and ``c_k >= ratio * max_j c_j`` (default
ratio 1e-4: its local uncertainty at most 100 times that of the best-determined one).
``cost_rise_10pct = c_k 0.1^2 / 2`` is the cost added by moving it by a tenth of its bounds
(others re-fitted): the number to compare with the cost at the optimum.
"""

from __future__ import annotations

import numpy as np


def probe_points(x_opt, bounds, step: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(x_minus, x_plus) for each parameter, within the bounds."""
    pts = []
    for k, (lo, hi) in enumerate(bounds):
        h = step * (hi - lo)
        xm, xp = np.array(x_opt, float), np.array(x_opt, float)
        xm[k] = max(lo, x_opt[k] - h)
        xp[k] = min(hi, x_opt[k] + h)
        pts.append((xm, xp))
    return pts


def identifiability(names, bounds, pairs, residuals_of, ratio: float) -> dict:
    """``pairs`` from :func:`probe_points`; ``residuals_of(x)`` the residual vector there."""
    widths = np.array([hi - lo for lo, hi in bounds])
    cols = []
    for k, (xm, xp) in enumerate(pairs):
        ds = (xp[k] - xm[k]) / widths[k]
        cols.append((np.asarray(residuals_of(xp)) - np.asarray(residuals_of(xm))) / ds)
    J = np.column_stack(cols)
    H = 2.0 * J.T @ J
    n = len(names)
    curv = np.zeros(n)
    for k in range(n):
        o = [j for j in range(n) if j != k]
        c = H[k, k]
        if o:
            c -= H[k, o] @ np.linalg.pinv(H[np.ix_(o, o)]) @ H[o, k]
        curv[k] = max(float(c), 0.0)
    top = float(curv.max()) if n else 0.0
    out = {}
    for k, name in enumerate(names):
        rel = curv[k] / top if top > 0 else 0.0
        out[name] = {"identified": bool(curv[k] > 0 and rel >= ratio), "profile_curvature": float(curv[k]),
                     "relative_to_best": float(rel), "cost_rise_10pct": float(curv[k] * 0.01 / 2),
                     "sensitivity": float(np.linalg.norm(J[:, k]))}
    eig = np.linalg.eigvalsh(H) if n else np.array([])
    return {"parameters": out, "ratio": ratio, "hessian_eigenvalues": [float(e) for e in eig],
            "method": "Gauss-Newton Hessian 2 J^T J of the residuals in bounds-scaled parameters, "
                      "profile curvature (others re-fitted)"}
