"""The road as data: each kind gives the right friction factor on either side of its
boundaries (a point on a boundary takes the side with the smaller coordinate), bad
descriptions are refused naming the field, descriptions round-trip, and the lookup gives
the same numbers as plain Python."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from pydantic import ValidationError

from evdiff.errors import EvdiffInputError, RoadError
from evdiff.roads import (
    FRICTION_MAX, MAX_PATCHES, ROAD, Patch, PatchesRoad, SplitRoad, StepRoad, UniformRoad, friction_at, load_road,
    road_from_dict,
)


def below(x):
    return float(np.nextafter(x, -math.inf))


def above(x):
    return float(np.nextafter(x, math.inf))


def patch(x0, x1, y0, y1, mu):
    return {"x_min_m": x0, "x_max_m": x1, "y_min_m": y0, "y_max_m": y1, "friction": mu}


# --- the lookup --------------------------------------------------------------------------


def test_uniform_is_the_same_everywhere():
    rng = np.random.default_rng(0)
    X, Y = rng.uniform(-1e4, 1e4, 500), rng.uniform(-1e4, 1e4, 500)
    np.testing.assert_array_equal(UniformRoad(friction=0.7).friction_at(X, Y), 0.7)
    assert UniformRoad().friction_at(3.0, -2.0) == 1.0  # the default: the tyre's own road
    assert friction_at(UniformRoad(friction=0.7).packed(), math.nan, math.nan) == 0.7  # X, Y not read


@pytest.mark.parametrize("boundary", [0.0, 1.5, -2.25])
def test_split_left_above_the_line_right_on_and_below_it(boundary):
    road = SplitRoad(left_friction=0.3, right_friction=0.9, boundary_y_m=boundary)
    for X in (-50.0, 0.0, 123.0):  # X plays no part
        assert road.friction_at(X, above(boundary)) == 0.3
        assert road.friction_at(X, boundary + 2.0) == 0.3
        assert road.friction_at(X, boundary) == 0.9  # on the line: the right half
        assert road.friction_at(X, below(boundary)) == 0.9
        assert road.friction_at(X, boundary - 2.0) == 0.9


def test_split_boundary_defaults_to_the_centre_line():
    road = road_from_dict({"kind": "split", "left_friction": 0.4, "right_friction": 1.0})
    assert road.boundary_y_m == 0.0
    np.testing.assert_array_equal(road.friction_at(0.0, [-0.1, 0.0, 0.1]), [1.0, 1.0, 0.4])


def test_step_before_up_to_x_after_beyond():
    road = StepRoad(x_m=40.0, before_friction=1.0, after_friction=0.2)
    for Y in (-3.0, 0.0, 3.0):  # Y plays no part
        assert road.friction_at(-10.0, Y) == 1.0
        assert road.friction_at(below(40.0), Y) == 1.0
        assert road.friction_at(40.0, Y) == 1.0  # on the step: the road before it
        assert road.friction_at(above(40.0), Y) == 0.2
        assert road.friction_at(1e4, Y) == 0.2


def test_patch_holds_its_upper_edges_not_its_lower_ones():
    road = PatchesRoad(friction=0.9, patches=[patch(0.0, 10.0, -1.0, 2.0, 0.3)])
    inside, outside = 0.3, 0.9
    cases = {
        (5.0, 0.5): inside,
        (10.0, 0.5): inside, (above(10.0), 0.5): outside,     # front edge x_max: in
        (0.0, 0.5): outside, (above(0.0), 0.5): inside,       # rear edge x_min: out
        (5.0, 2.0): inside, (5.0, above(2.0)): outside,       # left edge y_max: in
        (5.0, -1.0): outside, (5.0, above(-1.0)): inside,     # right edge y_min: out
        (10.0, 2.0): inside, (0.0, -1.0): outside, (10.0, -1.0): outside, (0.0, 2.0): outside,  # corners
        (-5.0, 0.5): outside, (15.0, 0.5): outside, (5.0, -4.0): outside, (5.0, 6.0): outside,
    }
    for (X, Y), expected in cases.items():
        assert road.friction_at(X, Y) == expected, (X, Y)


def test_patches_sharing_an_edge_give_every_point_one_friction():
    road = PatchesRoad(friction=1.0, patches=[
        patch(0.0, 10.0, 0.0, 4.0, 0.3),     # 0
        patch(10.0, 20.0, 0.0, 4.0, 0.5),    # 1: shares X = 10 with 0
        patch(0.0, 10.0, 4.0, 8.0, 0.7),     # 2: shares Y = 4 with 0, a corner with 1
    ])
    assert road.friction_at(10.0, 2.0) == 0.3          # the shared edge is 0's upper edge
    assert road.friction_at(above(10.0), 2.0) == 0.5
    assert road.friction_at(5.0, 4.0) == 0.3
    assert road.friction_at(5.0, above(4.0)) == 0.7
    assert road.friction_at(10.0, 4.0) == 0.3          # the corner of all three
    assert road.friction_at(above(10.0), above(4.0)) == 1.0


def _reference(road: PatchesRoad, X: float, Y: float) -> float:
    """The patch rule written out again, over the models rather than the packed vector."""
    for p in road.patches:
        if p.x_min_m < X <= p.x_max_m and p.y_min_m < Y <= p.y_max_m:
            return p.friction
    return road.friction


@pytest.mark.parametrize("order", ["given", "reversed", "shuffled"])
def test_many_patches_each_point_finds_its_own(order):
    """The most patches a road may have, each of its own friction, in a grid with gaps and
    in any order: the packed table (column after column, sorted for the lookup's early
    end) is read at the right place for every patch."""
    rects = [patch(12.0 * i, 12.0 * i + 10.0, 5.0 * j, 5.0 * j + 4.0, 0.05 + 0.04 * (8 * i + j))
             for i in range(8) for j in range(8)]
    assert len(rects) == MAX_PATCHES
    if order == "reversed":
        rects = rects[::-1]
    elif order == "shuffled":
        rects = [rects[i] for i in np.random.default_rng(5).permutation(len(rects))]
    road = PatchesRoad(friction=2.9, patches=rects)
    rng = np.random.default_rng(1)
    X, Y = rng.uniform(-5.0, 100.0, 20000), rng.uniform(-5.0, 45.0, 20000)
    got = road.friction_at(X, Y)
    np.testing.assert_array_equal(got, [_reference(road, x, y) for x, y in zip(X, Y)])
    assert len(np.unique(got)) == MAX_PATCHES + 1  # every patch and the gaps were hit


def test_no_patches_is_the_default_everywhere():
    road = road_from_dict({"kind": "patches", "friction": 0.6, "patches": []})
    np.testing.assert_array_equal(road.friction_at([0.0, 1e3], [0.0, -1e3]), 0.6)


def test_packed_follows_the_layout():
    road = PatchesRoad(friction=0.8, patches=[patch(5.0, 6.0, 7.0, 8.0, 0.5), patch(0.0, 1.0, 2.0, 3.0, 0.4)])
    rp = road.packed()
    assert rp.dtype == np.float64 and rp.size == ROAD.size + 2 * len(ROAD.table.columns)
    assert ROAD.unpack(rp)["friction"] == 0.8 and ROAD.unpack(rp)["patch_n"] == 2
    # packed in increasing x_min_m, which the lookup's early end needs; the model keeps its order
    np.testing.assert_array_equal(ROAD.table_of(rp), [[0, 1, 2, 3, 0.4], [5, 6, 7, 8, 0.5]])
    assert road.patches[0].x_min_m == 5.0
    split = ROAD.unpack(SplitRoad(left_friction=0.2, right_friction=0.6, boundary_y_m=1.0).packed())
    assert (split["left_friction"], split["right_friction"], split["boundary_y_m"]) == (0.2, 0.6, 1.0)
    assert split["friction"] == 0.0 and split["patch_n"] == 0  # rows of other kinds
    step = ROAD.unpack(StepRoad(x_m=3.0, before_friction=0.9, after_friction=0.1).packed())
    assert (step["step_x_m"], step["before_friction"], step["after_friction"]) == (3.0, 0.9, 0.1)


# --- validation ----------------------------------------------------------------------------


GOOD_PATCH = patch(0.0, 10.0, -1.0, 1.0, 0.5)


@pytest.mark.parametrize("data, field, what", [
    ({"kind": "uniform", "friction": 0.0}, "friction", "finite number > 0"),
    ({"kind": "uniform", "friction": -0.4}, "friction", "finite number > 0"),
    ({"kind": "uniform", "friction": math.nan}, "friction", "finite number > 0"),
    ({"kind": "uniform", "friction": math.inf}, "friction", "finite number > 0"),
    ({"kind": "uniform", "friction": above(FRICTION_MAX)}, "friction", "at most 3"),
    ({"kind": "uniform", "friction": 50}, "friction", "at most 3"),
    ({"kind": "uniform", "friction": True}, "friction", "a number is needed"),
    ({"kind": "uniform", "friction": "grippy"}, "friction", "valid number"),
    ({"kind": "split", "left_friction": 0.0, "right_friction": 1.0}, "left_friction", "> 0"),
    ({"kind": "split", "left_friction": 1.0, "right_friction": 4.0}, "right_friction", "at most 3"),
    ({"kind": "split", "left_friction": 1.0}, "right_friction", "missing value"),
    ({"kind": "split", "left_friction": 1.0, "right_friction": 1.0, "boundary_y_m": math.nan}, "boundary_y_m",
     "finite number of metres"),
    ({"kind": "step", "x_m": math.inf, "before_friction": 1.0, "after_friction": 0.5}, "x_m", "finite"),
    ({"kind": "step", "x_m": 1.0, "before_friction": 1.0, "after_friction": -math.inf}, "after_friction", "> 0"),
    ({"kind": "patches", "patches": [GOOD_PATCH, patch(5.0, 5.0, -1.0, 1.0, 0.5)]}, "patches.1",
     "x_min_m = 5 m must be below x_max_m = 5 m"),
    ({"kind": "patches", "patches": [patch(20.0, 10.0, -1.0, 1.0, 0.5)]}, "patches.0", "x_min_m = 20 m must be below"),
    ({"kind": "patches", "patches": [patch(0.0, 1.0, 2.0, -2.0, 0.5)]}, "patches.0", "y_min_m = 2 m must be below"),
    ({"kind": "patches", "patches": [patch(0.0, 1.0, -1.0, 1.0, math.nan)]}, "patches.0.friction", "> 0"),
    ({"kind": "patches", "patches": [patch(0.0, 1.0, -1.0, 1.0, 3.5)]}, "patches.0.friction", "at most 3"),
    ({"kind": "patches", "patches": [patch(-math.inf, 1.0, -1.0, 1.0, 1.0)]}, "patches.0.x_min_m", "finite"),
    ({"kind": "patches", "friction": 0.0, "patches": []}, "friction", "> 0"),
    ({"kind": "patches", "patches": [GOOD_PATCH, patch(20.0, 30.0, 0.0, 1.0, 1.0), patch(9.0, 12.0, 0.5, 3.0, 1.0)]},
     "patches", "patches 0 and 2 overlap"),
    ({"kind": "patches", "patches": [GOOD_PATCH, GOOD_PATCH]}, "patches", "patches 0 and 1 overlap"),
    ({"kind": "patches", "patches": [patch(10.0 * i, 10.0 * i + 1.0, 0.0, 1.0, 1.0) for i in range(MAX_PATCHES + 1)]},
     "patches", "65 patches, more than the 64 allowed"),
    ({"kind": "patches"}, "patches", "missing value"),
    ({"kind": "patches", "patches": [{**GOOD_PATCH, "z_m": 1.0}]}, "patches.0.z_m", "unknown key"),
    ({"kind": "ice", "friction": 0.1}, "kind", "unknown kind 'ice' (one of uniform, split, step, patches)"),
    ({"friction": 0.5}, "kind", "missing value (one of uniform, split, step, patches)"),
    ({"kind": "uniform", "friction": 0.5, "grip": 1.0}, "grip", "unknown key"),
    ({"kind": "step", "x_m": 1.0, "before_friction": 1.0, "after_friction": 0.5, "left_friction": 1.0},
     "left_friction", "unknown key"),
])
def test_bad_road_is_refused_naming_the_field(data, field, what):
    with pytest.raises(RoadError) as err:
        road_from_dict(data, origin="track.yaml")
    message = str(err.value)
    assert f"track.yaml: field '{field}': " in message
    assert what in message
    assert isinstance(err.value, EvdiffInputError)


def test_the_bounds_themselves_are_accepted():
    assert road_from_dict({"kind": "uniform", "friction": FRICTION_MAX}).friction == FRICTION_MAX
    assert road_from_dict({"kind": "uniform", "friction": 1e-3}).friction == 1e-3
    rects = [patch(10.0 * i, 10.0 * i + 1.0, 0.0, 1.0, 1.0) for i in range(MAX_PATCHES)]
    assert len(road_from_dict({"kind": "patches", "patches": rects}).patches) == MAX_PATCHES
    # patches touching at an edge or a corner do not overlap
    road_from_dict({"kind": "patches", "patches": [patch(0, 1, 0, 1, 1), patch(1, 2, 0, 1, 1), patch(1, 2, 1, 2, 1)]})


def test_every_problem_is_named_at_once():
    with pytest.raises(RoadError) as err:
        road_from_dict({"kind": "step", "x_m": math.nan, "before_friction": 0.0, "after_friction": 1.0})
    assert "field 'x_m'" in str(err.value) and "field 'before_friction'" in str(err.value)


def test_a_road_must_be_a_mapping():
    with pytest.raises(RoadError, match="a road must be a mapping with a 'kind'"):
        road_from_dict([{"kind": "uniform"}], origin="r")


def test_a_road_is_frozen():
    road = UniformRoad(friction=0.5)
    with pytest.raises(ValidationError):
        road.friction = 0.6
    assert hash(road) == hash(UniformRoad(friction=0.5))


# --- round trip and files -------------------------------------------------------------------


ROADS = [
    UniformRoad(),
    UniformRoad(friction=0.45),
    SplitRoad(left_friction=0.2, right_friction=1.0, boundary_y_m=-0.75),
    StepRoad(x_m=25.0, before_friction=1.0, after_friction=0.3),
    PatchesRoad(friction=0.9, patches=[Patch(**patch(0.0, 10.0, -1.0, 1.0, 0.3)),
                                       Patch(**patch(10.0, 12.5, -4.0, 0.5, 2.5))]),
]


@pytest.mark.parametrize("road", ROADS, ids=lambda r: r.kind)
def test_round_trip_through_a_dict_and_a_yaml_file(road, tmp_path):
    again = road_from_dict(road.model_dump())
    assert again == road and type(again) is type(road)
    np.testing.assert_array_equal(again.packed(), road.packed())
    path = tmp_path / "road.yaml"
    path.write_text(yaml.safe_dump(road.model_dump(mode="json")))
    assert load_road(path) == road


def test_a_file_error_names_the_file_and_the_line(tmp_path):
    path = tmp_path / "ice.yaml"
    path.write_text("kind: patches\nfriction: 1.0\npatches:\n"
                    "  - {x_min_m: 0, x_max_m: 10, y_min_m: -1, y_max_m: 1, friction: 0.3}\n"
                    "  - x_min_m: 20\n    x_max_m: 30\n    y_min_m: -1\n    y_max_m: 1\n    friction: 0\n")
    with pytest.raises(RoadError, match=rf"{path}, line 9: field 'patches.1.friction': .*> 0"):
        load_road(path)
    with pytest.raises(RoadError, match="no such road file"):
        load_road(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: [uniform\n")
    with pytest.raises(RoadError, match="not valid YAML"):
        load_road(bad)


# --- plain Python ------------------------------------------------------------------------------


_NOJIT = r"""
import json, sys
import numpy as np
from evdiff.roads import friction_at, road_from_dict
assert type(friction_at).__name__ == "function", "numba still compiles"
roads, points = json.loads(sys.stdin.read())
print(json.dumps([[friction_at(road_from_dict(r).packed(), x, y) for x, y in points] for r in roads]))
"""


def test_same_numbers_with_numba_disabled():
    """The lookup runs as plain Python under NUMBA_DISABLE_JIT=1, with the same result."""
    rng = np.random.default_rng(2)
    points = [(float(x), float(y)) for x, y in zip(rng.uniform(-5, 35, 300), rng.uniform(-5, 5, 300))]
    points += [(0.0, 0.0), (10.0, 1.0), (10.0, -1.0), (25.0, -0.75), (12.5, 0.5)]  # on edges
    roads = [r.model_dump(mode="json") for r in ROADS]
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", _NOJIT], input=json.dumps([roads, points]), env=env,
                         capture_output=True, text=True, timeout=300, check=True)
    python = json.loads(out.stdout.strip().splitlines()[-1])
    compiled = [[friction_at(r.packed(), x, y) for x, y in points] for r in ROADS]
    assert python == compiled
    assert len({v for row in compiled for v in row}) >= 6  # the points do reach different frictions
