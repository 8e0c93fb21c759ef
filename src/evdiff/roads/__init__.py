"""The road: its friction factor over the ground (uniform, split-mu, a step, patches) as
validated data, packed into a vector the compiled lookup :func:`friction_at` reads."""

from evdiff.roads.kernels import KINDS, ROAD, friction_at
from evdiff.roads.road import (
    FRICTION_MAX, MAX_PATCHES, Patch, PatchesRoad, Road, RoadBase, SplitRoad, StepRoad, UniformRoad, load_road,
    road_from_dict,
)

__all__ = ["FRICTION_MAX", "KINDS", "MAX_PATCHES", "Patch", "PatchesRoad", "ROAD", "Road", "RoadBase",
           "SplitRoad", "StepRoad", "UniformRoad", "friction_at", "load_road", "road_from_dict"]
