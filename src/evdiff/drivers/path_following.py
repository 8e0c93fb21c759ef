"""The path-following driver: a preview (pure-pursuit) steering law on a path given as
points in the ground frame, with a reaction lag, a steering-rate limit and a steer limit;
the target speed and the brake demand are the open-loop driver's (constant speed or a
speed profile, a brake profile). docs/drivers.md section 2 gives the law and its defaults.

Each sample (t, state x):

1. the car's reference point is the centre of its rear axle (where pure pursuit's
   geometry holds): P = (X, Y) - lr (cos psi, sin psi);
2. P is projected onto the path (searched from the last sample's segment on: the driver's
   memory ``driver_index``), at arc length s_p;
3. the aim point A is on the path at s_p + L, with L = max(vx T_p, L_min) the preview
   distance of preview time T_p;
4. the steer that puts the rear-axle centre on a circle through A is the pure-pursuit
   steer delta_pp = atan(2 l sin(alpha) / |PA|), alpha the angle from the heading to A;
5. delta_c = gain delta_pp within +-delta_max; the steer follows it through a first-order
   lag of the reaction time tau (a human's delay, approximated by a lag; tau = 0: none),
   then the rate limit.

The path is extended by 1 km straight beyond its last point, so the driver keeps going
straight after it. The car starts at the origin heading along +x (ISO 8855, y left).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from evdiff._jit import njit
from evdiff._tables import interp_clamped
from evdiff.drivers import open_loop
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import D_INDEX, D_STEER, D_TIME, STATE

NAME = "path-following"
COASTS = True  # its target speed, brakes and throttle are the open-loop driver's (open_loop.longitudinal)

S_X, S_Y, S_PSI, S_VX = STATE["x_m"], STATE["y_m"], STATE["heading_rad"], STATE["vx_mps"]

PARAMS = Layout("path-following driver", [
    Row("preview_time_s", "s", "preview time T_p"),
    Row("min_preview_m", "m", "shortest preview distance L_min"),
    Row("gain", "-", "multiplies the pure-pursuit steer"),
    Row("reaction_time_s", "s", "time constant of the reaction lag"),
    Row("max_steer_rate_radps", "rad/s", "steering-rate limit (road-wheel angle)"),
    Row("max_steer_rad", "rad", "steer limit (road-wheel angle)"),
    Row("wheelbase_m", "m", "l of the pure-pursuit law"),
    Row("rear_axle_m", "m", "CG to rear axle lr: where the reference point is"),
    Row("path_n", "-", "points of the path"),
    Row("path_at", "-", "where the path table starts"),
    Row("longitudinal_at", "-", "where the open-loop driver's vector (speed, brakes) starts"),
], table=(
    Table("path_n", (Row("s_m", "m", "arc length"), Row("path_x_m", "m", "x of the path point"),
                     Row("path_y_m", "m", "y of the path point")), "path_at"),
))
(P_TP, P_LMIN, P_GAIN, P_TAU, P_RATE, P_DMAX, P_L, P_LR, P_N, P_AT, P_LON) = (PARAMS[n] for n in (
    "preview_time_s", "min_preview_m", "gain", "reaction_time_s", "max_steer_rate_radps", "max_steer_rad",
    "wheelbase_m", "rear_axle_m", "path_n", "path_at", "longitudinal_at"))

EXTENSION_M = 1000.0
SEARCH_SEGMENTS = 64  # the projection looks this far ahead of the last sample's segment


class Settings(BaseModel):
    """The driver's settings (a scenario's ``driver_settings``), with their defaults' reasons
    in docs/drivers.md section 2."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    path_x_m: tuple[float, ...] = Field(description="x of the path points (ground frame, m)")
    path_y_m: tuple[float, ...] = Field(description="y of the path points (ground frame, m)")
    preview_time_s: float = Field(default=0.6, gt=0.0, le=5.0, description="preview time T_p")
    min_preview_m: float = Field(default=3.0, gt=0.0, le=100.0, description="shortest preview distance")
    gain: float = Field(default=1.0, gt=0.0, le=5.0, description="multiplies the pure-pursuit steer")
    reaction_time_s: float = Field(default=0.05, ge=0.0, le=1.0, description="reaction lag time constant")
    max_steer_rate_radps: float = Field(default=2.0, gt=0.0, le=50.0,
                                        description="steering-rate limit, road-wheel angle")
    max_steer_rad: float = Field(default=0.5, gt=0.0, lt=0.6, description="steer limit, road-wheel angle")

    @model_validator(mode="after")
    def _path(self):
        x, y = np.asarray(self.path_x_m, float), np.asarray(self.path_y_m, float)
        if len(x) != len(y) or len(x) < 2:
            raise ValueError("path_x_m and path_y_m need the same number of points, at least 2")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("the path's points must be finite numbers")
        if np.any(np.hypot(np.diff(x), np.diff(y)) <= 1e-6):
            raise ValueError("two consecutive path points coincide")
        if len(x) > 100_000:
            raise ValueError(f"the path has {len(x)} points; at most 100000")
        return self


def check_settings(scenario) -> dict:
    """The scenario's driver settings, validated (a ValueError names the setting)."""
    try:
        return Settings(**scenario.driver_settings).model_dump()
    except ValidationError as exc:
        err = exc.errors()[0]
        field = ".".join(str(p) for p in err["loc"]) or "path"
        raise ValueError(f"driver_settings.{field}: {err['msg']}") from None


def path_table(x, y) -> np.ndarray:
    """Columns (s, x, y) of the path, extended straight beyond its last point."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    d = np.array([x[-1] - x[-2], y[-1] - y[-2]])
    d /= np.hypot(*d)
    x = np.append(x, x[-1] + EXTENSION_M * d[0])
    y = np.append(y, y[-1] + EXTENSION_M * d[1])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    return np.column_stack([s, x, y])


def pack(scenario, vehicle=None) -> np.ndarray:
    """The driver's vector: its settings, the path table, then the open-loop driver's
    vector (for the target speed and the brakes)."""
    if vehicle is None:
        raise ValueError("the path-following driver needs the vehicle (its wheelbase)")
    st = Settings(**scenario.driver_settings)
    head = PARAMS.pack({"preview_time_s": st.preview_time_s, "min_preview_m": st.min_preview_m, "gain": st.gain,
                        "reaction_time_s": st.reaction_time_s, "max_steer_rate_radps": st.max_steer_rate_radps,
                        "max_steer_rad": st.max_steer_rad, "wheelbase_m": vehicle.wheelbase_m,
                        "rear_axle_m": vehicle.chassis.lr_m, "longitudinal_at": 0.0},
                       {"path_n": path_table(st.path_x_m, st.path_y_m)})
    head[P_LON] = head.size
    return np.concatenate([head, open_loop.pack(scenario)])


@njit(inline="always")
def _point(sp, base, n, k):
    return sp[base + n + k], sp[base + 2 * n + k]


@njit
def project(sp, px, py, k0):
    """(segment, arc length) of the point of the path nearest (px, py), searched over the
    segments from ``k0`` on (a path does not double back within that many segments)."""
    base, n = int(sp[P_AT]), int(sp[P_N])
    best, best_k, best_s = math.inf, k0, sp[base + k0]
    k1 = min(k0 + SEARCH_SEGMENTS, n - 1)
    for k in range(max(k0, 0), k1):
        ax, ay = _point(sp, base, n, k)
        bx, by = _point(sp, base, n, k + 1)
        dx, dy = bx - ax, by - ay
        seg2 = dx * dx + dy * dy
        f = ((px - ax) * dx + (py - ay) * dy) / seg2
        f = min(max(f, 0.0), 1.0)
        qx, qy = ax + f * dx - px, ay + f * dy - py
        d2 = qx * qx + qy * qy
        if d2 < best:
            best, best_k = d2, k
            best_s = sp[base + k] + f * math.sqrt(seg2)
    return best_k, best_s


@njit
def at_arc_length(sp, s):
    """The path's point (x, y) at arc length ``s`` (held at the ends)."""
    base, n = int(sp[P_AT]), int(sp[P_N])
    return interp_clamped(sp, base, n, s, 1), interp_clamped(sp, base, n, s, 2)


@njit
def steer_demand(sp, x, drv):
    """delta_c of the module docstring at state ``x`` (and the driver's path memory)."""
    psi, vx = x[S_PSI], x[S_VX]
    c, s = math.cos(psi), math.sin(psi)
    px, py = x[S_X] - sp[P_LR] * c, x[S_Y] - sp[P_LR] * s
    k, s_p = project(sp, px, py, int(drv[D_INDEX]))
    drv[D_INDEX] = k
    preview = max(vx * sp[P_TP], sp[P_LMIN])
    ax, ay = at_arc_length(sp, s_p + preview)
    ex, ey = ax - px, ay - py
    dist = math.sqrt(ex * ex + ey * ey)
    if dist < 1e-9:
        return 0.0
    sin_alpha = (c * ey - s * ex) / dist  # the aim point's bearing from the heading
    d = sp[P_GAIN] * math.atan(2.0 * sp[P_L] * sin_alpha / dist)
    return min(max(d, -sp[P_DMAX]), sp[P_DMAX])


@njit
def drive(sp, x, t, drv):
    """Steer by the preview law (lagged, rate-limited), target speed and brakes as the
    open-loop driver's."""
    target = steer_demand(sp, x, drv)
    t_prev = drv[D_TIME]
    if t_prev < 0.0:  # the first sample: no memory of a previous steer
        steer = target if sp[P_TAU] == 0.0 else 0.0
        dt = 0.0
    else:
        dt = t - t_prev
        steer = drv[D_STEER]
        if sp[P_TAU] > 0.0:
            steer += (target - steer) * min(dt / sp[P_TAU], 1.0)
        else:
            steer = target
        step = sp[P_RATE] * dt
        steer = min(max(steer, drv[D_STEER] - step), drv[D_STEER] + step)
    drv[D_STEER] = steer
    drv[D_TIME] = t
    open_loop.longitudinal(sp, int(sp[P_LON]), t, drv)


def straight_path(length_m: float = 500.0, y_m: float = 0.0):
    """Settings' path of a straight lane along x at lateral position ``y_m``."""
    return {"path_x_m": (0.0, float(length_m)), "path_y_m": (float(y_m), float(y_m))}
