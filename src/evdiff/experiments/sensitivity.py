"""How the paper's claims depend on what the paper does not give.

The grid crosses the road grip (``tyre.road_friction_scale``: the Magic Formula LMUX = LMUY
against the test-rig fit) with the front share of the roll stiffness
(``suspension.roll_stiffness_front_fraction``, the damping split set equal), and adds one
tyre-stiffness point: the cornering stiffness scaled by :data:`LKY_VARIATION` (the MF 6.1
scaling factor ``tyre.scaling.LKY``, relative to the vehicle's own) at the vehicle's own
grip and split, and one point
beyond the paper: dry-asphalt grip (:data:`SLIP_LIMIT_SCALE`) at the vehicle's own split
with evdiff's optional wheel-slip limiter (``controllers.slip_limit``) the other way round
from the vehicle's own setting. Every other point keeps the vehicle's own setting (off in
the paper's car, on in fsae-ev-paper), so that one column shows what the limiter does: set
it beside the grid point of the same grip and split (:func:`limiter_partner`). At every
point the 12 runs are repeated and every claim of :mod:`evdiff.experiments.claims`
evaluated.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from evdiff.experiments import claims as C
from evdiff.experiments.paper import CONTROLLERS, SCENARIOS
from evdiff.experiments.runs import records, run_matrix

FRICTION_SCALES = (0.4, 0.6, 0.8, 1.0)
"""Road grip over the rig fit's: 1.0 is the fit as is (mu_y ~3 at 1000 N); 0.5-0.6 is
nearer a racing slick on dry asphalt; at 0.4 the grip is below what the paper's tests ask
(a damp track)."""
ASPHALT_SCALE = (0.5, 0.6)
"""Range of road_friction_scale that stands for a racing slick on dry asphalt (the preset's
comment)."""
FRONT_FRACTIONS = (0.45, 0.55, 0.70)
"""Front share of the roll stiffness (and damping): rear-biased, near-even, the preset's."""
SLIP_LIMIT_SCALE = 0.6
"""Grip of the point that toggles the optional wheel-slip limiter: dry asphalt, where the
tests ask the rear tyres for most of their grip and the limiter has something to do."""
LKY_VARIATION = 0.7
"""Cornering-stiffness scale of the extra tyre point (a softer, warmer or worn tyre than the
rig fit)."""


@dataclass(frozen=True)
class GridPoint:
    """One point of the study: the changes to the vehicle; ``lky`` scales the vehicle's
    own cornering stiffness factor; ``slip_limit`` is whether the wheel-slip limiter is on
    there (the vehicle's own setting but at the one point that ``toggles_limit``)."""

    road_friction_scale: float
    front_fraction: float
    lky: float = 1.0
    slip_limit: bool = False
    toggles_limit: bool = False

    @property
    def label(self) -> str:
        text = f"{self.road_friction_scale:.1f}/{self.front_fraction:.2f}"
        if self.lky != 1.0:
            text += f" LKY{self.lky:g}"
        if self.toggles_limit:
            text += " slip limit " + ("on" if self.slip_limit else "off")
        return text

    def changes(self, vehicle) -> dict:
        """The dotted changes that make ``vehicle`` this point."""
        out = {"tyre.road_friction_scale": self.road_friction_scale,
               "suspension.roll_stiffness_front_fraction": self.front_fraction,
               "suspension.roll_damping_front_fraction": self.front_fraction,
               "controllers.slip_limit.enabled": self.slip_limit}
        if self.lky != 1.0:
            out["tyre.scaling.LKY"] = self.lky * vehicle.magic_formula().coefficient("LKY")
        return out

    def car(self, vehicle):
        """``vehicle`` made this point."""
        return vehicle.replace(**self.changes(vehicle))


def grid(vehicle=None) -> list[GridPoint]:
    """The points of the study. The LKY point sits at ``vehicle``'s own grip and stiffness
    split (the preset's 1.0 / 0.70 when no vehicle is given); every point keeps its
    wheel-slip limiter setting (off when no vehicle is given, as in the paper) but the
    last, which turns it the other way."""
    grip_split = [(mu, ff) for mu in FRICTION_SCALES for ff in FRONT_FRACTIONS]
    if vehicle is not None:
        mu0 = vehicle.tyre.road_friction_scale
        ff0 = vehicle.suspension.roll_stiffness_front_fraction
        limit = bool(vehicle.controllers.slip_limit.enabled)
    else:
        mu0, ff0, limit = FRICTION_SCALES[-1], FRONT_FRACTIONS[-1], False
    points = [GridPoint(mu, ff, slip_limit=limit) for mu, ff in grip_split]
    points.append(GridPoint(mu0, ff0, LKY_VARIATION, slip_limit=limit))
    points.append(GridPoint(SLIP_LIMIT_SCALE, ff0, slip_limit=not limit, toggles_limit=True))
    return points


def limiter_partner(points: list[GridPoint]) -> GridPoint | None:
    """The point that differs from the limiter-toggling one only in the limiter (same grip,
    split and tyre), None when the grid has none (a vehicle whose own split is not one of
    :data:`FRONT_FRACTIONS`)."""
    toggle = next(p for p in points if p.toggles_limit)
    return next((p for p in points if not p.toggles_limit and p.lky == toggle.lky
                 and p.road_friction_scale == toggle.road_friction_scale
                 and p.front_fraction == toggle.front_fraction), None)


def point_count() -> int:
    return len(FRICTION_SCALES) * len(FRONT_FRACTIONS) + 2


def is_own_point(point: GridPoint, vehicle) -> bool:
    """True when ``point`` is ``vehicle`` as it is (the 'as run' column)."""
    s = vehicle.suspension
    return (point.lky == 1.0 and point.slip_limit == vehicle.controllers.slip_limit.enabled
            and point.road_friction_scale == vehicle.tyre.road_friction_scale
            and point.front_fraction == s.roll_stiffness_front_fraction
            and point.front_fraction == s.roll_damping_front_fraction)


@dataclass
class SensitivityResult:
    points: list
    runs: dict  # label -> {(scenario, controller): Run}
    claims: dict  # label -> list[ClaimResult]
    own: dict = field(default_factory=dict)  # label -> True if it is the vehicle as run

    def frame(self):
        """Long table: point, road_friction_scale, front_fraction, lky, claim, holds."""
        import pandas as pd

        rows = []
        for p in self.points:
            for c in self.claims[p.label]:
                rows.append({"point": p.label, "road_friction_scale": p.road_friction_scale,
                             "front_fraction": p.front_fraction, "lky": p.lky, "slip_limit": p.slip_limit,
                             "claim": c.id, "holds": c.holds})
        return pd.DataFrame(rows)

    def runs_frame(self):
        """Every run of every point (the columns of runs.csv plus the point's)."""
        import pandas as pd

        rows = []
        for p in self.points:
            for run in self.runs[p.label].values():
                rows.append({"point": p.label, "road_friction_scale": p.road_friction_scale,
                             "front_fraction": p.front_fraction, "lky": p.lky, "slip_limit": p.slip_limit,
                             **run.row})
        return pd.DataFrame(rows)


def run_sensitivity(vehicle, progress=None, reuse: dict | None = None) -> SensitivityResult:
    """Run the 12 runs at every :func:`grid` point of ``vehicle`` and evaluate the claims.
    ``reuse``: the runs of ``vehicle`` as it is, used for the point equal to it."""
    points = grid(vehicle)
    runs, results, own = {}, {}, {}
    for p in points:
        own[p.label] = is_own_point(p, vehicle)
        if own[p.label] and reuse is not None:
            runs[p.label] = reuse
            if progress is not None:
                for _ in range(len(SCENARIOS) * len(CONTROLLERS)):
                    progress(f"sensitivity {p.label}: as run")
        else:
            runs[p.label] = run_matrix(p.car(vehicle), progress, label=f"sensitivity {p.label}: ")
        results[p.label] = C.evaluate(records(runs[p.label]))
    return SensitivityResult(points, runs, results, own)
