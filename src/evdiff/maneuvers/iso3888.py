"""ISO 3888-1 (double lane change) and ISO 3888-2 (obstacle avoidance): closed-loop lane
changes through a course of cones whose lane widths follow the vehicle's width.

The path-following driver tracks a reference path (the lane centres joined by cosine
blends through the transition sections, after a straight run-up); the car's body
footprint (a rectangle, length x width, rotated by the heading) is tested against every
cone (a point on a lane boundary line); ``passed`` is no cone hit, a stable run, and the
car through the whole course. ``find_max_speed`` searches the highest entry speed with no
cone hit. Definitions, choices and sources: docs/maneuvers/iso3888.md.

The course's x origin is the start of section 1, placed ``run_up_m`` ahead of the car's
start (the car starts at the origin heading +x); y = 0 is the centre of section 1.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np
from pydantic import Field

from evdiff.errors import ManeuverError
from evdiff.maneuvers.base import ManeuverOptions, ManeuverResult
from evdiff.scenarios import Scenario
from evdiff.simulation import Simulation

TYRE_WIDTH_M = 0.2  # the default body width is the larger track plus one tyre width
OVERHANG_M = 0.55  # the default footprint reaches this far beyond each axle
PATH_STEP_M = 0.5  # spacing of the reference path's points
RUN_OUT_M = 15.0  # straight path after the course's end
MIN_WIDTH_M, MAX_WIDTH_M = 0.5, 3.0
MAX_SPEED_MPS = 40.0


# --------------------------------------------------------------------------------------
# the course


@dataclasses.dataclass(frozen=True)
class Lane:
    """One section with cones: from ``x0_m`` to ``x1_m`` (course frame), between the
    boundary lines ``y_right_m`` and ``y_left_m``."""

    name: str
    x0_m: float
    x1_m: float
    y_right_m: float
    y_left_m: float

    @property
    def width_m(self) -> float:
        return self.y_left_m - self.y_right_m

    @property
    def centre_m(self) -> float:
        return 0.5 * (self.y_left_m + self.y_right_m)


def double_lane_change_lanes(width_m: float, offset_m: float = 3.5,
                             offset_reference: str = "right-lines") -> list[Lane]:
    """The ISO 3888-1 lanes for a vehicle ``width_m`` wide: section 1 (0-15 m, 1.1 w +
    0.25 wide, centred on y = 0), section 3 (45-70 m, 1.2 w + 0.25, shifted left by
    ``offset_m``), sections 5 and 6 (95-125 m, 1.3 w + 0.25, right line aligned with
    section 1's). ``offset_reference`` 'right-lines': the offset is between the right cone
    lines of sections 1 and 3; 'centre-line': section 3's right line is ``offset_m`` left of
    section 1's centre line."""
    w1, w3, w5 = 1.1 * width_m + 0.25, 1.2 * width_m + 0.25, 1.3 * width_m + 0.25
    r1 = -0.5 * w1
    r3 = r1 + offset_m if offset_reference == "right-lines" else offset_m
    return [Lane("1 entry", 0.0, 15.0, r1, r1 + w1),
            Lane("3 offset lane", 45.0, 70.0, r3, r3 + w3),
            Lane("5 exit", 95.0, 110.0, r1, r1 + w5),
            Lane("6 exit", 110.0, 125.0, r1, r1 + w5)]


def obstacle_avoidance_lanes(width_m: float, exit_lane_width_m: float | None = None) -> list[Lane]:
    """The ISO 3888-2 lanes for a vehicle ``width_m`` wide: section 1 (0-12 m, 1.1 w + 0.25,
    centred on y = 0), section 3 (25.5-36.5 m, w + 1, its right line 1 m left of section 1's
    left line), section 5 (49-61 m, right line aligned with section 1's; width
    ``exit_lane_width_m``, by default 1.3 w + 0.25 but at least 3 m)."""
    w1, w3 = 1.1 * width_m + 0.25, width_m + 1.0
    w5 = max(1.3 * width_m + 0.25, 3.0) if exit_lane_width_m is None else exit_lane_width_m
    r1 = -0.5 * w1
    r3 = r1 + w1 + 1.0
    return [Lane("1 entry", 0.0, 12.0, r1, r1 + w1),
            Lane("3 offset lane", 25.5, 36.5, r3, r3 + w3),
            Lane("5 exit", 49.0, 61.0, r1, r1 + w5)]


def cones(lanes: list[Lane], spacing_m: float) -> np.ndarray:
    """Cone positions (n, 2) in the course frame: on both boundary lines of every lane,
    at both ends and at equal intervals of at most ``spacing_m``; a cone two lanes share
    (the end of one, the start of the next on the same line) counts once."""
    pts = []
    for lane in lanes:
        n = max(int(math.ceil((lane.x1_m - lane.x0_m) / spacing_m - 1e-9)), 1)
        xs = np.linspace(lane.x0_m, lane.x1_m, n + 1)
        for y in (lane.y_right_m, lane.y_left_m):
            pts.extend((float(x), y) for x in xs)
    uniq = {}
    for x, y in pts:
        uniq.setdefault((round(x, 6), round(y, 6)), (x, y))
    return np.array(list(uniq.values()), float)


def centre_line(lanes: list[Lane], x_m) -> np.ndarray:
    """The reference path's y at course positions ``x_m``: a lane's centre within it, held
    before the first and after the last, and between two lanes the cosine blend
    y = y_a + (y_b - y_a) (1 - cos(pi u)) / 2, u from 0 to 1 over the transition."""
    x = np.asarray(x_m, float)
    y = np.full_like(x, lanes[0].centre_m)
    for a, b in zip(lanes[:-1], lanes[1:]):
        inside = (x >= a.x0_m) & (x <= a.x1_m)
        y[inside] = a.centre_m
        gap = (x > a.x1_m) & (x < b.x0_m)
        if b.x0_m > a.x1_m:
            u = (x[gap] - a.x1_m) / (b.x0_m - a.x1_m)
            y[gap] = a.centre_m + (b.centre_m - a.centre_m) * 0.5 * (1.0 - np.cos(math.pi * u))
    y[x >= lanes[-1].x0_m] = lanes[-1].centre_m
    return y


# --------------------------------------------------------------------------------------
# the footprint against the cones


def footprint_corners(x_m, y_m, heading_rad, length_m: float, width_m: float) -> np.ndarray:
    """Corners (..., 4, 2) of rectangles centred at (x, y), rotated by the heading."""
    c, s = np.cos(heading_rad)[..., None], np.sin(heading_rad)[..., None]
    u = np.array([0.5, 0.5, -0.5, -0.5]) * length_m
    v = np.array([0.5, -0.5, -0.5, 0.5]) * width_m
    cx = np.asarray(x_m, float)[..., None] + c * u - s * v
    cy = np.asarray(y_m, float)[..., None] + s * u + c * v
    return np.stack([cx, cy], axis=-1)


def first_hits(x_m, y_m, heading_rad, length_m: float, width_m: float, cone_xy) -> np.ndarray:
    """Per cone, the first sample whose footprint holds it (inside or on the edge), -1 for
    a cone no footprint touches. The footprints are rectangles ``length_m`` x ``width_m``
    centred at (x_m, y_m) and rotated by ``heading_rad`` (arrays of one length)."""
    x, y, psi = (np.atleast_1d(np.asarray(a, float)) for a in (x_m, y_m, heading_rad))
    cone_xy = np.asarray(cone_xy, float).reshape(-1, 2)
    first = np.full(len(cone_xy), -1, int)
    reach = 0.5 * math.hypot(length_m, width_m)
    c, s = np.cos(psi), np.sin(psi)
    for i, (qx, qy) in enumerate(cone_xy):
        near = np.flatnonzero((np.abs(x - qx) <= reach) & (np.abs(y - qy) <= reach))
        if not near.size:
            continue
        dx, dy = qx - x[near], qy - y[near]
        u = c[near] * dx + s[near] * dy
        v = -s[near] * dx + c[near] * dy
        inside = np.flatnonzero((np.abs(u) <= 0.5 * length_m) & (np.abs(v) <= 0.5 * width_m))
        if inside.size:
            first[i] = near[inside[0]]
    return first


def cones_hit(x_m, y_m, heading_rad, length_m: float, width_m: float, cone_xy) -> np.ndarray:
    """Which cones (bool per cone) any of the footprints touches (see :func:`first_hits`)."""
    return first_hits(x_m, y_m, heading_rad, length_m, width_m, cone_xy) >= 0


# --------------------------------------------------------------------------------------
# options


class _Options(ManeuverOptions):
    speed_mps: float = Field(default=16.67, gt=0.0, le=MAX_SPEED_MPS,
                             description="entry speed, m/s (60 km/h = 16.67 m/s; ISO passenger cars: 80 km/h = 22.2)")
    vehicle_width_m: float | None = Field(
        default=None, gt=0.0, description=f"body width w the lanes are sized from, m ({MIN_WIDTH_M}-{MAX_WIDTH_M}; "
        f"default: the larger track + one tyre width of {TYRE_WIDTH_M} m)")
    vehicle_length_m: float | None = Field(
        default=None, gt=0.0, le=8.0,
        description=f"body length of the footprint, m (default: wheelbase + 2 x {OVERHANG_M} m overhang)")
    cone_spacing_m: float = Field(default=2.0, ge=0.5, le=5.0,
                                  description="largest distance between neighbouring cones on a boundary line, m")
    run_up_m: float = Field(default=30.0, ge=10.0, le=200.0,
                            description="straight path before section 1, m (the car settles at the entry speed)")
    preview_time_s: float = Field(default=0.45, gt=0.0, le=5.0, description="the path-following driver's preview time, s (0.45: see the docs page)")
    reaction_time_s: float = Field(default=0.05, ge=0.0, le=1.0,
                                   description="the path-following driver's reaction lag time constant")
    max_steer_rate_radps: float = Field(default=2.0, gt=0.0, le=50.0,
                                        description="the driver's steering-rate limit (road-wheel angle)")
    find_max_speed: bool = Field(default=False, description="search the highest entry speed with no cone hit")
    search_min_speed_mps: float = Field(default=10.0, gt=0.0, le=MAX_SPEED_MPS,
                                        description="lowest entry speed of the search, m/s")
    search_max_speed_mps: float = Field(default=35.0, gt=0.0, le=MAX_SPEED_MPS,
                                        description="highest entry speed of the search, m/s")
    search_step_mps: float = Field(default=2.5, gt=0.0, le=20.0, description="coarse step of the search, m/s")
    speed_tolerance_mps: float = Field(default=0.25, gt=0.0, le=10.0,
                                       description="the bisection stops when the bracket is this narrow, m/s")


class DoubleLaneChangeOptions(_Options):
    """Options of ISO 3888-1 (SI units)."""

    lane_offset_m: float = Field(default=3.5, gt=0.0, le=10.0, description="lateral offset of section 3, m")
    offset_reference: Literal["right-lines", "centre-line"] = Field(
        default="right-lines", description="what the offset is measured between: the right cone lines of sections "
        "1 and 3, or section 1's centre line and section 3's right line")


class ObstacleAvoidanceOptions(_Options):
    """Options of ISO 3888-2 (SI units)."""

    exit_lane_width_m: float | None = Field(
        default=None, gt=0.0, le=10.0, description="width of section 5, m (default: 1.3 w + 0.25 but at least 3 m)")
    coast_decel_mps2: float = Field(
        default=0.0, ge=0.0, le=5.0, description="throttle release at the entry, modelled as the target speed falling "
        "at this rate from the moment the car enters section 1 (0: the entry speed is held)")


# --------------------------------------------------------------------------------------
# the runs


def _footprint_size(car, opts) -> tuple[float, float]:
    track = max(car.chassis.track_front_m, car.chassis.track_rear_m)
    w = round(track + TYRE_WIDTH_M, 9) if opts.vehicle_width_m is None else opts.vehicle_width_m
    if not (MIN_WIDTH_M <= w <= MAX_WIDTH_M):
        raise ManeuverError(f"vehicle_width_m = {w:g} m is not a plausible car width "
                            f"({MIN_WIDTH_M}-{MAX_WIDTH_M} m)")
    if w < track:
        raise ManeuverError(f"vehicle_width_m = {w:g} m is narrower than the car's track ({track:g} m): "
                            "the tyres are part of the body's footprint")
    length = round(car.wheelbase_m + 2 * OVERHANG_M, 9) if opts.vehicle_length_m is None else opts.vehicle_length_m
    if length < car.wheelbase_m:
        raise ManeuverError(f"vehicle_length_m = {length:g} m is shorter than the wheelbase ({car.wheelbase_m:g} m)")
    return w, length


def _check_search(opts) -> None:
    if opts.find_max_speed and opts.search_min_speed_mps >= opts.search_max_speed_mps:
        raise ManeuverError(f"search_min_speed_mps = {opts.search_min_speed_mps:g} must be below "
                            f"search_max_speed_mps = {opts.search_max_speed_mps:g}")


@dataclasses.dataclass
class _Run:
    sol: object
    controller: str
    speed_mps: float
    hits: np.ndarray
    passed: bool
    stable: bool
    completed: bool
    max_dev_m: float


class _Iso3888:
    """One of the two courses; the module's MANEUVERS holds both."""

    def __init__(self, name, description, options_cls, lanes_of, path_of_speed):
        self.NAME, self.DESCRIPTION, self.Options = name, description, options_cls
        self.KEY = "max_lateral_deviation_m"
        self._lanes_of = lanes_of
        self._speed_profile = path_of_speed

    def __repr__(self) -> str:
        return f"<manoeuvre {self.NAME}>"

    def lanes(self, width_m, opts) -> list[Lane]:
        """The course's lanes for a body ``width_m`` wide."""
        return self._lanes_of(width_m, opts)

    def _geometry(self, car, opts):
        w, length = _footprint_size(car, opts)
        lanes = self.lanes(w, opts)
        x0 = opts.run_up_m
        end = lanes[-1].x1_m
        xs = np.arange(-10.0 - x0, end + RUN_OUT_M + PATH_STEP_M / 2, PATH_STEP_M)
        path = np.column_stack([xs + x0, centre_line(lanes, xs)])
        cone_xy = cones(lanes, opts.cone_spacing_m) + [x0, 0.0]
        return w, length, lanes, path, cone_xy

    def _run(self, car, controller, opts, speed_mps) -> _Run:
        w, length, lanes, path, cone_xy = self._geometry(car, opts)
        x0, end = opts.run_up_m, opts.run_up_m + lanes[-1].x1_m
        profile, duration = self._speed_profile(opts, speed_mps, x0, end + length + 5.0)
        sc = Scenario(name=f"{self.NAME} at {speed_mps:.2f} m/s", kind="step", amplitude_rad=0.0, onset_s=0.0,
                      speed_mps=speed_mps, duration_s=duration, driver="path-following",
                      speed_profile=profile,
                      driver_settings={"path_x_m": tuple(path[:, 0]), "path_y_m": tuple(path[:, 1]),
                                       "preview_time_s": opts.preview_time_s,
                                       "reaction_time_s": opts.reaction_time_s,
                                       "max_steer_rate_radps": opts.max_steer_rate_radps})
        sim = Simulation(car, controller, sc)
        sol = sim.solve()
        x, y, psi = sol["x_m"], sol["y_m"], sol["heading_rad"]
        cx, cy = _footprint_centre(car, x, y, psi)
        hits = cones_hit(cx, cy, psi, length, w, cone_xy)
        # the rear-axle centre (the point the driver steers onto the path), over the course
        px, py = x - car.chassis.lr_m * np.cos(psi), y - car.chassis.lr_m * np.sin(psi)
        on = (px >= x0) & (px <= end)
        dev = np.abs(py[on] - np.interp(px[on], path[:, 0], path[:, 1]))
        completed = bool(len(x) and np.max(x - 0.5 * length * np.abs(np.cos(psi))) > end)
        stable = bool(sol.stable)
        passed = bool(stable and completed and not hits.any())
        return _Run(sol, sim.controller_name, float(speed_mps), hits, passed, stable, completed,
                    float(dev.max()) if dev.size else float("nan"))

    def _search(self, car, controller, opts) -> tuple[float | None, _Run | None, int]:
        """The highest passing entry speed: coarse steps up from the lower bound to the
        first failure, then bisection between the last pass and it."""
        runs = 0
        lo_run = self._run(car, controller, opts, opts.search_min_speed_mps)
        runs += 1
        if not lo_run.passed:
            return None, None, runs
        lo, hi = opts.search_min_speed_mps, None
        v = lo
        while v < opts.search_max_speed_mps:
            v = min(v + opts.search_step_mps, opts.search_max_speed_mps)
            r = self._run(car, controller, opts, v)
            runs += 1
            if r.passed:
                lo, lo_run = v, r
            else:
                hi = v
                break
        if hi is None:
            return lo, lo_run, runs
        while hi - lo > opts.speed_tolerance_mps:
            mid = 0.5 * (lo + hi)
            r = self._run(car, controller, opts, mid)
            runs += 1
            if r.passed:
                lo, lo_run = mid, r
            else:
                hi = mid
        return lo, lo_run, runs

    def run(self, vehicle, controller, options) -> ManeuverResult:
        opts = options if isinstance(options, self.Options) else self.Options(**dict(options))
        _check_search(opts)
        w, length = _footprint_size(vehicle, opts)
        main = self._run(vehicle, controller, opts, opts.speed_mps)
        values = {"passed": main.passed, "cone_hits": int(main.hits.sum()),
                  "max_lateral_deviation_m": main.max_dev_m, "entry_speed_mps": main.speed_mps,
                  "stable": main.stable, "cause": str(main.sol.cause), "completed": main.completed,
                  "vehicle_width_m": w, "vehicle_length_m": length,
                  "footprint_offset_m": round(0.5 * (vehicle.chassis.lf_m - vehicle.chassis.lr_m), 9)}
        solutions, labels = [main.sol], [f"entry {main.speed_mps:.2f} m/s"]
        if opts.find_max_speed:
            vmax, best, runs = self._search(vehicle, controller, opts)
            values["max_speed_mps"] = vmax
            values["max_speed_at_search_bound"] = bool(vmax is not None and vmax >= opts.search_max_speed_mps)
            values["search_runs"] = runs
            if best is not None:
                solutions.append(best.sol)
                labels.append(f"highest passing entry {best.speed_mps:.2f} m/s")
        return ManeuverResult(self.NAME, vehicle=vehicle.name, controller=main.controller, passed=main.passed,
                              values=values, options=opts.model_dump(), solutions=solutions, labels=labels)

    def figure(self, result: ManeuverResult):
        """The course (cones, lane boundaries, the path) and the car's footprint every
        0.25 s of the first run; hit cones and the footprints that hit them in red."""
        from matplotlib.figure import Figure

        opts = self.Options(**result.options)
        w, length = result.values["vehicle_width_m"], result.values["vehicle_length_m"]
        lanes = self.lanes(w, opts)
        x0 = opts.run_up_m
        cone_xy = cones(lanes, opts.cone_spacing_m) + [x0, 0.0]
        y_lo = min(lane.y_right_m for lane in lanes) - 1.5
        y_hi = max(lane.y_left_m for lane in lanes) + 1.5
        x_lo, x_hi = x0 - 10.0, x0 + lanes[-1].x1_m + 10.0
        width_in = 14.0  # equal aspect: the height follows the course's extents
        fig = Figure(figsize=(width_in, 1.6 + 0.8 * width_in * (y_hi - y_lo) / (x_hi - x_lo)), layout="constrained")
        ax = fig.add_subplot()
        xs = np.arange(-x0, lanes[-1].x1_m + RUN_OUT_M, PATH_STEP_M)
        ax.plot(xs + x0, centre_line(lanes, xs), color="0.5", lw=0.8, ls="--", label="reference path")
        for lane in lanes:
            for yb in (lane.y_right_m, lane.y_left_m):
                ax.plot([lane.x0_m + x0, lane.x1_m + x0], [yb, yb], color="0.7", lw=0.6)
        sol = result.solutions[0] if result.solutions else None
        hit = np.zeros(len(cone_xy), bool)
        if sol is not None:
            x, y, psi = sol["x_m"], sol["y_m"], sol["heading_rad"]
            cx, cy = _footprint_centre_from(x, y, psi, result)
            first = first_hits(cx, cy, psi, length, w, cone_xy)
            hit = first >= 0
            ax.plot(x, y, color="C0", lw=1.0, label="mass centre")
            t = sol.t
            every = np.searchsorted(t, np.arange(t[0], t[-1], 0.25))
            red = set(int(k) for k in first[hit])
            for k in sorted(set(int(k) for k in every) | red):
                if not (x0 - length <= x[k] <= x0 + lanes[-1].x1_m + length):
                    continue
                ring = footprint_corners(cx[k], cy[k], psi[k], length, w)
                ring = np.vstack([ring, ring[:1]])
                ax.plot(ring[:, 0], ring[:, 1], color="red" if k in red else "C0", lw=0.7, alpha=0.8)
        ax.plot(*cone_xy[~hit].T, "^", color="darkorange", ms=4, ls="none", label="cone")
        if hit.any():
            ax.plot(*cone_xy[hit].T, "^", color="red", ms=6, ls="none", label="cone hit")
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(y_lo, y_hi)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        v = result.values
        ax.set_title(f"{self.NAME}: {result.vehicle}, {result.controller}, entry {v['entry_speed_mps']:.2f} m/s: "
                     f"{v['cone_hits']} cone(s) hit, {'passed' if result.passed else 'failed'}")
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)
        return fig


def _footprint_centre(car, x, y, psi):
    """The footprint's centre: the middle of the wheelbase (the body reaches the same
    overhang beyond each axle), (lf - lr) / 2 ahead of the mass centre."""
    a = 0.5 * (car.chassis.lf_m - car.chassis.lr_m)
    return x + a * np.cos(psi), y + a * np.sin(psi)


def _footprint_centre_from(x, y, psi, result):
    a = result.values.get("footprint_offset_m", 0.0)
    return x + a * np.cos(psi), y + a * np.sin(psi)


def _held(opts, speed_mps, x0, distance_m):
    """The entry speed held throughout: no profile, the time to cover the distance."""
    return None, 1.15 * distance_m / speed_mps + 0.5


def _coast(opts, speed_mps, x0, distance_m):
    """The throttle released as the car enters section 1: the target speed falls at
    ``coast_decel_mps2`` from then on, but not below half the entry speed (so that a slow
    entry still gets through the course), and the time to cover the distance."""
    a = opts.coast_decel_mps2
    if a < 1e-3:  # below 1 mm/s2 over a 61 m course: the entry speed held
        return _held(opts, speed_mps, x0, distance_m)
    t_entry = x0 / speed_mps
    course = distance_m - x0
    v_exit = math.sqrt(max(speed_mps ** 2 - 2.0 * a * course, (0.5 * speed_mps) ** 2))
    t_slow = (speed_mps - v_exit) / a
    rest = course - (speed_mps ** 2 - v_exit ** 2) / (2.0 * a)
    duration = 1.15 * (t_entry + t_slow + max(rest, 0.0) / v_exit) + 0.5
    profile = {"times_s": (0.0, t_entry, t_entry + t_slow), "speed_mps": (speed_mps, speed_mps, v_exit)}
    return profile, duration


double_lane_change = _Iso3888(
    "iso3888-1", "ISO 3888-1 double lane change: 125 m course of cones sized from the car's width, "
    "path-following driver at the entry speed; cone hits, highest passing speed",
    DoubleLaneChangeOptions,
    lambda w, o: double_lane_change_lanes(w, o.lane_offset_m, o.offset_reference), _held)

obstacle_avoidance = _Iso3888(
    "iso3888-2", "ISO 3888-2 obstacle avoidance: 61 m course of cones sized from the car's width, "
    "path-following driver entering at the entry speed; cone hits, highest passing speed",
    ObstacleAvoidanceOptions,
    lambda w, o: obstacle_avoidance_lanes(w, o.exit_lane_width_m), _coast)

MANEUVERS = (double_lane_change, obstacle_avoidance)
