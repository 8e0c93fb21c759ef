"""The road as the vehicle model reads it: one packed float64 vector (:data:`ROAD`) and the
compiled lookup :func:`friction_at` of the road-friction factor at a point of the ground.

The factor multiplies the tyre's LMUX* and LMUY* at that contact (``mu`` of
:func:`evdiff.tyre.mf61.mf_fx_fy`); 1.0 is the road the tyre's scaling describes.
Positions are global X, Y (m; ISO 8855: X, Y of the ground frame the heading psi is
measured in, Y to the left of a car heading along +X).

A point exactly on a boundary takes the friction of the side with the smaller coordinate:
the right half on the split line (Y <= boundary), the road before the step at X = x_m,
a patch on its upper edges (x_max, y_max) and not on its lower ones. So every kind follows
one rule, and patches that share an edge leave no point in two patches or in none.
"""

from __future__ import annotations

from evdiff._jit import njit
from evdiff.layout import Layout, Row, Table

KINDS = ("uniform", "split", "step", "patches")
UNIFORM, SPLIT, STEP, PATCHES = range(len(KINDS))

ROAD = Layout("road", [
    Row("kind", "choice", "0 uniform, 1 split, 2 step, 3 patches"),
    Row("friction", "-", "uniform: the factor everywhere; patches: the factor outside every patch (0 otherwise)"),
    Row("left_friction", "-", "split: the factor where Y > boundary_y_m, the left half (0 otherwise)"),
    Row("right_friction", "-", "split: the factor where Y <= boundary_y_m (0 otherwise)"),
    Row("boundary_y_m", "m", "split: global Y of the line between the halves (0 otherwise)"),
    Row("step_x_m", "m", "step: global X where the friction changes (0 otherwise)"),
    Row("before_friction", "-", "step: the factor where X <= step_x_m (0 otherwise)"),
    Row("after_friction", "-", "step: the factor where X > step_x_m (0 otherwise)"),
    Row("patch_n", "-", "patches: number of rectangles (0 otherwise)"),
], table=Table("patch_n", (
    Row("x_min_m", "m", "global X of the patch's rear edge (not in the patch); the patches in increasing x_min_m"),
    Row("x_max_m", "m", "global X of its front edge (in the patch)"),
    Row("y_min_m", "m", "global Y of its right edge (not in the patch)"),
    Row("y_max_m", "m", "global Y of its left edge (in the patch)"),
    Row("friction", "-", "the factor on the patch"),
)))
R_KIND, R_FRICTION, R_LEFT, R_RIGHT, R_BOUNDARY_Y, R_STEP_X, R_BEFORE, R_AFTER, R_PATCH_N = (
    ROAD[r.name] for r in ROAD)
R_PATCHES = ROAD.size  # the patch table follows the fixed rows, column after column
_COLUMNS = [c.name for c in ROAD.table.columns]
C_X_MIN, C_X_MAX, C_Y_MIN, C_Y_MAX, C_FRICTION = (
    _COLUMNS.index(n) for n in ("x_min_m", "x_max_m", "y_min_m", "y_max_m", "friction"))


@njit(inline="always")
def friction_at(rp, X, Y):
    """Road-friction factor at the global point (X, Y) (m) of the road ``rp`` (:data:`ROAD`).

    Inlined into its caller: the vehicle model asks once per wheel and per right-hand side,
    and a uniform road then costs one load and a compare.
    """
    kind = int(rp[R_KIND])
    if kind == UNIFORM:
        return rp[R_FRICTION]
    if kind == SPLIT:
        return rp[R_LEFT] if Y > rp[R_BOUNDARY_Y] else rp[R_RIGHT]
    if kind == STEP:
        return rp[R_AFTER] if X > rp[R_STEP_X] else rp[R_BEFORE]
    # PATCHES: they do not overlap (validated), so the first that holds the point is the one;
    # packed in increasing x_min, so the search ends at the first patch that starts at or
    # beyond X (a car on a road with patches ahead looks at those behind it only)
    n = int(rp[R_PATCH_N])
    for i in range(n):
        if not X > rp[R_PATCHES + C_X_MIN * n + i]:
            break
        if (X <= rp[R_PATCHES + C_X_MAX * n + i]
                and rp[R_PATCHES + C_Y_MIN * n + i] < Y <= rp[R_PATCHES + C_Y_MAX * n + i]):
            return rp[R_PATCHES + C_FRICTION * n + i]
    return rp[R_FRICTION]


@njit
def friction_map(rp, X, Y, out):
    """``out[i] = friction_at(rp, X[i], Y[i])`` over flat arrays (maps and plots)."""
    for i in range(X.size):
        out[i] = friction_at(rp, X[i], Y[i])
