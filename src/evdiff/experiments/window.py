"""The grip window: over how much road grip a car keeps the paper's qualitative results.

Where a car keeps the paper's results, they may hang together only in a band of tyre-road
grip: with less, the methods that should hold may lose the car in the 0.12 rad step or the
0.13 rad sine; with more, Ackermann may no longer spin there. :func:`run_window` repeats the 12 runs at a handful of
values of ``tyre.road_friction_scale`` (the Magic Formula LMUX = LMUY scale) around the
car's own (:data:`GRIP_STEPS`, relative) and checks at each the four results of
:data:`CHECKS`; the *window* is the contiguous run of scanned values around the car's own
grip at which all of them hold.
"""

from __future__ import annotations

from dataclasses import dataclass

from evdiff.experiments import claims as C
from evdiff.experiments import published as P
from evdiff.experiments.paper import CONTROLLERS, SCENARIOS
from evdiff.experiments.runs import records, run_matrix

GRIP_STEPS = (-0.06, -0.03, -0.015, 0.0, 0.015, 0.03, 0.06)
"""Scanned road_friction_scale values, relative to the car's own: 1.5 % steps near it (a
window 'a few percent wide' is resolved to about 1.5 %), 3 and 6 % to see where it ends;
seven points, 72 runs beyond the car's own, a few seconds. (Chosen against `evdiff
reproduce`'s one minute from an empty cache on two cores: two more points at +-15 %, which
find fsae-ev-paper's stability edges between 6 and 15 % either way, cost ~2.5 s and took the
cold run from 50-52 s to 56-60 s.)"""

E_BETA_FACTOR = 2.0
"""e_beta counts as the paper's when within this factor of its Table 2 value either way."""

ORDER_TESTS = ("step-0.1", "sine-0.1")
LOSS_TESTS = ("step-0.12", "sine-0.13")
ET, ACK, PID = C.ET, C.ACK, C.PID

CHECKS = {
    "orders": "Table 2's orderings: PID < Ackermann < equal torque in e_beta and in e_r, in the 0.1 rad step "
              "and the 0.1 rad sine",
    "stability": "Ackermann loses stability in the 0.12 rad step and the 0.13 rad sine; every other run holds",
    "e_beta": f"e_beta within {E_BETA_FACTOR:g}x of Table 2 in each of its six runs",
    "pid_yaw": f"the side-slip PID's steady yaw rate within {C.NEUTRAL_TOL:.0%} of r* in the 0.1 rad step",
}
"""The paper's qualitative results the window asks for, by key."""


def checks(recs: dict, paper=None) -> dict[str, bool]:
    """Each of :data:`CHECKS` on the 12 runs ``recs`` (``{(scenario, controller): row}``)."""
    paper = P.paper_table2() if paper is None else paper
    orders = all(recs[(sc, PID)][m] < recs[(sc, ACK)][m] < recs[(sc, ET)][m]
                 for sc in ORDER_TESTS for m in ("e_beta", "e_r"))
    stability = all(bool(recs[(sc, c)]["stable"]) == (not (c == ACK and sc in LOSS_TESTS))
                    for sc in SCENARIOS for c in CONTROLLERS)
    e_beta = all(1.0 / E_BETA_FACTOR <= recs[(r.scenario, r.controller)]["e_beta"] / r.e_beta <= E_BETA_FACTOR
                 for r in paper.itertuples())
    pid = recs[("step-0.1", PID)]
    target = pid["yaw_rate_target_tail"]
    pid_yaw = bool(pid["stable"]) and abs(target) > 1e-9 and abs(pid["yaw_rate_tail"] / target - 1.0) <= C.NEUTRAL_TOL
    return {"orders": bool(orders), "stability": bool(stability), "e_beta": bool(e_beta), "pid_yaw": bool(pid_yaw)}


@dataclass
class WindowPoint:
    road_friction_scale: float
    own: bool
    checks: dict
    claims_held: int
    stable_runs: int

    @property
    def holds(self) -> bool:
        return all(self.checks.values())


@dataclass
class WindowResult:
    own_scale: float
    points: list  # WindowPoint, by increasing grip
    n_claims: int

    def _around_own(self, holds) -> tuple[int, int] | None:
        """(first, last) index of the contiguous run of points around the car's own at which
        ``holds(point)``; None if it does not hold at the car's own grip."""
        i = next(k for k, p in enumerate(self.points) if p.own)
        if not holds(self.points[i]):
            return None
        lo = hi = i
        while lo > 0 and holds(self.points[lo - 1]):
            lo -= 1
        while hi < len(self.points) - 1 and holds(self.points[hi + 1]):
            hi += 1
        return lo, hi

    @property
    def window(self) -> tuple[float, float] | None:
        """(lowest, highest) scanned grip of the contiguous run around the car's own at
        which every check holds; None if they do not all hold at the car's own grip."""
        run = self._around_own(lambda p: p.holds)
        return None if run is None else (self.points[run[0]].road_friction_scale,
                                         self.points[run[1]].road_friction_scale)

    def extent(self, key: str) -> tuple[int, int] | None:
        """The (first, last) index of the scanned points around the car's own grip over which
        the one check ``key`` holds; None if it does not hold at the car's own grip."""
        return self._around_own(lambda p: p.checks[key])

    def frame(self):
        """One row per scanned grip: road_friction_scale, own, each check, all, claims, stable runs."""
        import pandas as pd

        return pd.DataFrame([{"road_friction_scale": p.road_friction_scale, "own": p.own, **p.checks,
                              "all": p.holds, "claims_held": p.claims_held, "claims": self.n_claims,
                              "stable_runs": p.stable_runs} for p in self.points])


def grip_values(vehicle) -> list[float]:
    """The scanned road_friction_scale values of ``vehicle`` (rounded to 4 digits)."""
    mu0 = vehicle.tyre.road_friction_scale
    return [mu0 if s == 0.0 else round(mu0 * (1.0 + s), 4) for s in GRIP_STEPS]


def grip_car(vehicle, mu: float):
    """``vehicle`` on a road of grip ``mu`` (its road_friction_scale): one point of the scan."""
    return vehicle.replace(**{"tyre.road_friction_scale": mu})


def point_count() -> int:
    return len(GRIP_STEPS)


def run_window(vehicle, progress=None, reuse: dict | None = None) -> WindowResult:
    """The 12 runs at each of :func:`grip_values` and the checks there; ``reuse``: the runs
    of ``vehicle`` as it is (its own grip)."""
    paper = P.paper_table2()
    points = []
    for mu in grip_values(vehicle):
        own = mu == vehicle.tyre.road_friction_scale
        if own and reuse is not None:
            runs = reuse
            if progress is not None:
                for _ in range(len(SCENARIOS) * len(CONTROLLERS)):
                    progress(f"grip window {mu:g}: as run")
        else:
            runs = run_matrix(grip_car(vehicle, mu), progress,
                              label=f"grip window {mu:g}: ")
        recs = records(runs)
        claims = C.evaluate(recs)
        points.append(WindowPoint(mu, own, checks(recs, paper), sum(c.holds for c in claims),
                                  sum(bool(r["stable"]) for r in recs.values())))
    return WindowResult(vehicle.tyre.road_friction_scale, points, len(C.CLAIMS))
