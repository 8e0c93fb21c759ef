"""The road as data: where on the ground the grip differs, as a validated description that
packs into the vector the compiled lookup reads (:mod:`evdiff.roads.kernels`).

Kinds (the ``kind`` key chooses one):

- ``uniform``: one ``friction`` factor everywhere (default 1.0, the tyre's own road);
- ``split``: ``left_friction`` where global Y > ``boundary_y_m`` (default 0), else
  ``right_friction``: split-mu, the left and right halves of the lane;
- ``step``: ``before_friction`` up to global X = ``x_m``, ``after_friction`` beyond it;
- ``patches``: rectangles in global X, Y with a ``friction`` each, and ``friction``
  elsewhere (at most :data:`MAX_PATCHES`, none overlapping).

A friction factor is relative to the grip the tyre's scaling describes: it multiplies LMUX*
and LMUY* at the contact. A point on a boundary takes the friction of the side with the
smaller coordinate (module docstring of :mod:`evdiff.roads.kernels`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import (
    AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, TypeAdapter, ValidationError,
    field_validator, model_validator,
)

from evdiff._yamlfile import line_of, problem, read_yaml
from evdiff.errors import RoadError
from evdiff.roads import kernels as K

FRICTION_MAX = 3.0
"""Largest friction factor accepted. The factor multiplies the tyre's own fitted grip,
and a tyre is fitted on a test rig whose surface already grips at least as well as any road
(the shipped FSAE file has mu_y ~ 3 at 1000 N): three times that is no road, so a larger
factor is a mistake, most likely a percentage (50 for 0.5)."""

MAX_PATCHES = 64
"""Most patches a road may have: the lookup tries them in turn, at every wheel in every
evaluation of the model (four times per right-hand side), so their number is the cost."""

_FRICTION_TEXT = (f"road-friction factor: the road's grip over the grip the tyre's scaling describes "
                  f"(1.0 = that road; it multiplies LMUX* and LMUY*). Finite, > 0 and at most {FRICTION_MAX:g}: "
                  f"it multiplies a grip fitted on a test rig, which grips at least as well as any road, so "
                  f"more than {FRICTION_MAX:g} times it is no road (a percentage, perhaps)")


def _not_bool(value):
    # YAML reads yes/no/on/off as booleans, which pydantic would take as 1.0 and 0.0
    if isinstance(value, bool):
        raise ValueError("a number is needed, not a yes/no value")
    return value


def _friction_factor(value: float) -> float:
    if not math.isfinite(value) or not value > 0.0:
        raise ValueError("a friction factor must be a finite number > 0")
    if value > FRICTION_MAX:
        raise ValueError(f"a friction factor must be at most {FRICTION_MAX:g}: it multiplies the tyre's own "
                         f"grip, fitted on a test rig, and {FRICTION_MAX:g} times that is beyond any road "
                         f"(a percentage? 0.5 is half the grip)")
    return value


def _position(value: float) -> float:
    if not math.isfinite(value):
        raise ValueError("a position must be a finite number of metres")
    return value


Friction = Annotated[float, BeforeValidator(_not_bool), AfterValidator(_friction_factor)]
Position = Annotated[float, BeforeValidator(_not_bool), AfterValidator(_position)]


class RoadBase(BaseModel):
    """What every kind of road has: it packs into :data:`~evdiff.roads.kernels.ROAD` and
    gives its friction factor at global points."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    def _values(self) -> dict[str, float]:
        raise NotImplementedError

    def _table(self) -> np.ndarray | None:
        return None

    def packed(self) -> np.ndarray:
        """The float64 vector the compiled lookup reads (:data:`~evdiff.roads.kernels.ROAD`);
        rows another kind uses are 0, patches come in increasing ``x_min_m``."""
        unused = {n: 0.0 for n in K.ROAD.names if n != K.ROAD.table.count}
        return K.ROAD.pack({**unused, "kind": K.KINDS.index(self.kind), **self._values()}, self._table())

    def friction_at(self, X, Y):
        """Friction factor at global X, Y (m): a float for scalars, else an array of the
        broadcast shape (the compiled lookup, point by point)."""
        x, y = np.broadcast_arrays(np.asarray(X, dtype=np.float64), np.asarray(Y, dtype=np.float64))
        out = np.empty(x.size)
        K.friction_map(self.packed(), np.ascontiguousarray(x).ravel(), np.ascontiguousarray(y).ravel(), out)
        return float(out[0]) if x.ndim == 0 else out.reshape(x.shape)


class UniformRoad(RoadBase):
    """One friction factor everywhere."""

    kind: Literal["uniform"] = "uniform"
    friction: Friction = Field(default=1.0, description=_FRICTION_TEXT)

    def _values(self):
        return {"friction": self.friction}


class SplitRoad(RoadBase):
    """Split-mu: the left and right halves of the lane, divided by a line of constant
    global Y."""

    kind: Literal["split"] = "split"
    left_friction: Friction = Field(description=f"where Y > boundary_y_m; {_FRICTION_TEXT}")
    right_friction: Friction = Field(description=f"where Y <= boundary_y_m; {_FRICTION_TEXT}")
    boundary_y_m: Position = Field(default=0.0, description="global Y of the line between the halves, m")

    def _values(self):
        return {"left_friction": self.left_friction, "right_friction": self.right_friction,
                "boundary_y_m": self.boundary_y_m}


class StepRoad(RoadBase):
    """A change of friction across the road at global X = x_m (onto ice, off a wet patch)."""

    kind: Literal["step"] = "step"
    x_m: Position = Field(description="global X where the friction changes, m")
    before_friction: Friction = Field(description=f"where X <= x_m; {_FRICTION_TEXT}")
    after_friction: Friction = Field(description=f"where X > x_m; {_FRICTION_TEXT}")

    def _values(self):
        return {"step_x_m": self.x_m, "before_friction": self.before_friction,
                "after_friction": self.after_friction}


class Patch(BaseModel):
    """A rectangle of the ground, sides along global X and Y, with its own friction. It
    holds the points with x_min_m < X <= x_max_m and y_min_m < Y <= y_max_m."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    x_min_m: Position = Field(description="global X of the rear edge, m (the edge is not in the patch)")
    x_max_m: Position = Field(description="global X of the front edge, m (in the patch)")
    y_min_m: Position = Field(description="global Y of the right edge, m (not in the patch)")
    y_max_m: Position = Field(description="global Y of the left edge, m (in the patch)")
    friction: Friction = Field(description=_FRICTION_TEXT)

    @model_validator(mode="after")
    def _extent(self):
        for axis in ("x", "y"):
            lo, hi = getattr(self, f"{axis}_min_m"), getattr(self, f"{axis}_max_m")
            if not lo < hi:
                raise ValueError(f"{axis}_min_m = {lo:g} m must be below {axis}_max_m = {hi:g} m "
                                 f"(a patch needs an area)")
        return self


def _overlap(a: Patch, b: Patch) -> bool:
    # open intervals: patches that only share an edge or a corner do not overlap
    return a.x_min_m < b.x_max_m and b.x_min_m < a.x_max_m and a.y_min_m < b.y_max_m and b.y_min_m < a.y_max_m


class PatchesRoad(RoadBase):
    """Rectangles of other friction (ice, a puddle, a painted line) on a road of one
    friction."""

    kind: Literal["patches"] = "patches"
    friction: Friction = Field(default=1.0, description=f"outside every patch; {_FRICTION_TEXT}")
    patches: tuple[Patch, ...] = Field(
        description=f"the rectangles; at most {MAX_PATCHES}, none overlapping another (sharing an edge is fine)")

    @field_validator("patches", mode="before")
    @classmethod
    def _count(cls, value):
        # before the items are validated: a list of thousands is refused for its length alone
        if isinstance(value, (list, tuple)) and len(value) > MAX_PATCHES:
            raise ValueError(f"{len(value)} patches, more than the {MAX_PATCHES} allowed (the lookup tries "
                             f"every patch at every wheel, four times per evaluation of the model)")
        return value

    @field_validator("patches")
    @classmethod
    def _disjoint(cls, value):
        pairs = [(i, j) for i in range(len(value)) for j in range(i + 1, len(value)) if _overlap(value[i], value[j])]
        if pairs:
            shown = ", ".join(f"patches {i} and {j}" for i, j in pairs[:5])
            more = f" and {len(pairs) - 5} more pairs" if len(pairs) > 5 else ""
            raise ValueError(f"{shown}{more} overlap: a point would have two frictions (patches may share an "
                             f"edge, not an area)")
        return value

    def _values(self):
        return {"friction": self.friction}

    def _table(self):
        # in increasing x_min_m, the order the lookup's early end relies on (the description
        # keeps the order it was given in)
        cols = [c.name for c in K.ROAD.table.columns]
        rows = sorted(self.patches, key=lambda p: p.x_min_m)
        return np.array([[getattr(p, c) for c in cols] for p in rows], dtype=np.float64).reshape(-1, len(cols))


Road = Annotated[Union[UniformRoad, SplitRoad, StepRoad, PatchesRoad], Field(discriminator="kind")]
"""Any road, chosen by its ``kind`` (for a pydantic field: ``road: Road = UniformRoad()``)."""

_ROAD = TypeAdapter(Road)


def road_from_dict(data, origin: str = "<road>", root=None) -> RoadBase:
    """The road described by the mapping ``data`` (a ``kind`` and its fields).

    ``origin`` names where it came from in the messages (a file, a section); ``root`` is
    the YAML node of ``data``, if it came from a file, so that messages give the line.

    Raises
    ------
    RoadError
        Naming each field that is wrong and what is wrong with it.
    """
    if not isinstance(data, Mapping):
        raise RoadError(f"{origin}: a road must be a mapping with a 'kind' "
                        f"({', '.join(K.KINDS)}), not {type(data).__name__}")
    try:
        return _ROAD.validate_python(dict(data))
    except ValidationError as err:
        kind = data.get("kind")
        msgs = []
        for e in err.errors():
            loc = tuple(e["loc"])
            if loc and loc[0] == kind:  # pydantic puts the chosen kind first
                loc = loc[1:]
            if e["type"] in ("union_tag_not_found", "union_tag_invalid"):
                loc = ("kind",)
                what = (f"unknown kind {kind!r}" if e["type"] == "union_tag_invalid" else "missing value")
                what += f" (one of {', '.join(K.KINDS)})"
            else:
                what = problem(e, show_input=not isinstance(e.get("input"), (Mapping, list, tuple)))
            line = line_of(root, loc) if root is not None else None
            at = f", line {line}" if line is not None else ""
            field = ".".join(str(x) for x in loc) or "(top level)"
            msgs.append(f"{origin}{at}: field '{field}': {what}")
        raise RoadError("; ".join(msgs)) from None


def load_road(path: str | Path) -> RoadBase:
    """The road of a YAML file (a mapping with a ``kind`` and its fields); errors name the
    file and the line."""
    p = Path(path)
    if not p.is_file():
        raise RoadError(f"{path}: no such road file")
    data, root = read_yaml(p, RoadError)
    return road_from_dict(data, origin=str(p), root=root)
