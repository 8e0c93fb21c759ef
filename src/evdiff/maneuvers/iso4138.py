"""ISO 4138 steady-state circular driving: steer, side slip and roll against the lateral
acceleration, the understeer gradient and the largest lateral acceleration held
(docs/maneuvers/iso4138.md).

Two methods, each a slow quasi-steady ramp in one run:

- ``constant-radius`` (the standard's method 1): the path-following driver holds a left
  circle of radius R (start at the origin heading +x, centre (0, R)) while the target
  speed rises slowly, so the lateral acceleration vx^2/R climbs to the limit;
- ``constant-speed``: at constant speed, an open-loop steer rising slowly (a ramp) to the
  limit.

The run is cut where the quasi-steady state ends (the car loses stability, leaves the
circle by more than ``max_path_error_m``, or the smoothed lateral acceleration passes its
peak), then binned in lateral acceleration (bins of ``ay_step_mps2`` <= 0.5 m/s^2).

The understeer gradient K_us = d(delta)/d(ay) - d(l/R)/d(ay) is the slope of a straight
line fitted to delta - l r / vx against ay for ay up to ``linear_ay_max_mps2``: l r / vx
is l/R with R = vx / r the radius the car actually runs on (the driver's preview and lag
put the car slightly off the path circle; the car's own radius takes that out).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from evdiff.errors import ManeuverError
from evdiff.maneuvers.base import ManeuverOptions, ManeuverResult
from evdiff.models.linear import LinearModel
from evdiff.models.vehicle import G
from evdiff.scenarios import Scenario
from evdiff.simulation import Simulation

NAME = "iso4138"
DESCRIPTION = "ISO 4138 steady-state circular driving: steer, side slip, roll vs ay; understeer gradient"
KEY = "understeer_gradient_deg_per_g"

#: FSAE skid-pad lane-centre radius: inner circle 15.25 m diameter, lane 3 m wide.
SKIDPAD_RADIUS_M = 15.25 / 2.0 + 1.5
#: Smallest circle: 4 wheelbases (Ackermann steer l/R <= 0.25 rad, half the driver's limit).
MIN_RADIUS_WHEELBASES = 4.0
#: The lowest speed of a constant-radius run (the model is valid above 1 m/s).
MIN_START_SPEED_MPS = 3.0
#: Where the ramps end when no ay_stop_mps2 is given: 3 g, beyond any tyre's limit here.
LIMIT_AY_MPS2 = 3.0 * G
#: Moving-average window of the lateral acceleration whose peak marks the limit (s).
SMOOTH_S = 1.0
SETTLE_S = 5.0
STEER_LIMIT_RAD = 0.5  # the open-loop steer ramp stops here (the model's validity: < 0.6 rad)
PATH_SPACING_M = 0.5
MAX_PATH_POINTS = 100_000
RAD_PER_MPS2_TO_DEG_PER_G = 180.0 / math.pi * G


class Options(ManeuverOptions):
    method: Literal["constant-radius", "constant-speed"] = Field(
        default="constant-radius", description="constant-radius (path-following, speed ramp) or constant-speed (steer ramp)")
    radius_m: float = Field(default=40.0, ge=5.0, le=1000.0,
                            description="constant-radius: circle radius, m (ISO prefers 100 m, allows 40 m)")
    skidpad: bool = Field(default=False, description=f"constant-radius on the FSAE skid-pad lane centre (R = {SKIDPAD_RADIUS_M} m)")
    speed_mps: float = Field(default=20.0, gt=0.0, le=60.0, description="constant-speed: the speed held, m/s")
    ay_rate_mps2_per_s: float = Field(default=0.15, gt=0.0, le=0.5,
                                      description="how fast the lateral acceleration rises (quasi-steady ramp), m/s^2 per s")
    max_ax_mps2: float = Field(default=0.1, gt=0.0, le=1.0,
                               description="constant-radius: largest longitudinal acceleration of the speed ramp, m/s^2")
    ay_stop_mps2: float | None = Field(default=None, gt=0.5, le=50.0,
                                       description="end the ramp at this lateral acceleration, m/s^2 (None: to the limit)")
    ay_step_mps2: float = Field(default=0.25, gt=0.0, le=0.5,
                                description="width of the lateral-acceleration bins of the curve, m/s^2 (ISO: <= 0.5)")
    linear_ay_max_mps2: float = Field(default=2.0, gt=0.5, le=5.0,
                                      description="upper end of the linear range the understeer gradient is fitted in, m/s^2")
    max_path_error_m: float | None = Field(default=None, gt=0.0, le=50.0,
                                           description="constant-radius: the car no longer holds the circle beyond this radial error, m (None: R/10)")

    @model_validator(mode="before")
    @classmethod
    def _skidpad(cls, data):
        """skidpad sets radius_m to the skid-pad's lane centre (so the options say the radius run)."""
        if isinstance(data, dict) and str(data.get("skidpad")).strip().lower() in ("true", "1", "yes", "on", "t", "y"):
            if data.get("method", "constant-radius") != "constant-radius":
                raise ValueError("skidpad is a constant-radius test (method constant-radius)")
            r = data.get("radius_m")
            if r is not None and abs(float(r) - SKIDPAD_RADIUS_M) > 1e-9:
                raise ValueError(f"skidpad sets radius_m = {SKIDPAD_RADIUS_M} m; give one of skidpad or radius_m")
            data = {**data, "radius_m": SKIDPAD_RADIUS_M}
        return data

    @model_validator(mode="after")
    def _skidpad_radius(self):
        if self.skidpad and abs(self.radius_m - SKIDPAD_RADIUS_M) > 1e-9:
            raise ValueError(f"skidpad sets radius_m = {SKIDPAD_RADIUS_M} m; give one of skidpad or radius_m")
        return self

    @property
    def radius(self) -> float:
        return self.radius_m


# ----------------------------------------------------------------------------- scenarios
def _speed_ramp(radius_m: float, v0: float, v_end: float, ay_rate: float, ax_max: float):
    """(times, speeds) of a target speed rising from v0 to v_end with dv/dt =
    min(ax_max, ay_rate R / (2 v)): the lateral acceleration v^2/R rises at most at
    ay_rate and the longitudinal acceleration is at most ax_max."""
    v_knee = ay_rate * radius_m / (2.0 * ax_max)  # below: ay-rate bound; above: ax bound
    times, speeds = [0.0], [v0]
    t, v = 0.0, v0
    if v < v_knee:  # v^2 = v0^2 + ay_rate R t
        v1 = min(v_knee, v_end)
        for vi in np.linspace(v, v1, 200)[1:]:
            times.append((vi**2 - v0**2) / (ay_rate * radius_m))
            speeds.append(float(vi))
        t, v = times[-1], v1
    if v < v_end:
        times.append(t + (v_end - v) / ax_max)
        speeds.append(v_end)
    return np.array(times), np.array(speeds)


def _constant_radius_scenario(car, o: Options):
    r_m = o.radius
    ay_end = (o.ay_stop_mps2 + 0.5) if o.ay_stop_mps2 is not None else LIMIT_AY_MPS2
    v0 = max(MIN_START_SPEED_MPS, math.sqrt(0.25 * r_m))
    v_end = max(math.sqrt(ay_end * r_m), v0 + 1.0)
    tr, vr = _speed_ramp(r_m, v0, v_end, o.ay_rate_mps2_per_s, o.max_ax_mps2)
    times = np.concatenate([[0.0], SETTLE_S + tr])
    speeds = np.concatenate([[v0], vr])
    duration = float(times[-1] + 2.0)
    length = float(np.trapezoid(speeds, times) + v_end * 2.0 + 100.0)
    spacing = max(PATH_SPACING_M, length / (MAX_PATH_POINTS - 1))
    th = np.arange(0.0, length, spacing) / r_m
    px, py = r_m * np.sin(th), r_m * (1.0 - np.cos(th))
    sc = Scenario(name=f"iso4138 constant radius {r_m:g} m", kind="step", amplitude_rad=0.0, speed_mps=v0,
                  duration_s=duration, speed_profile={"times_s": list(times), "speed_mps": list(speeds)},
                  driver="path-following", driver_settings={"path_x_m": list(px), "path_y_m": list(py)})
    return sc, SETTLE_S


def _constant_speed_scenario(car, o: Options):
    v = o.speed_mps
    lm = LinearModel.from_vehicle(car, v)
    steer_per_ay = 1.0 / (v * lm.yaw_rate_per_delta)  # rad per m/s^2 (linear steady state)
    if not (steer_per_ay > 0 and math.isfinite(steer_per_ay)):
        raise ManeuverError(f"iso4138: the linear model of {car.name} at speed_mps = {v} m/s has no steady "
                            "state (unstable: beyond its critical speed); choose a lower speed_mps")
    ay_end = (o.ay_stop_mps2 + 0.5) if o.ay_stop_mps2 is not None else LIMIT_AY_MPS2
    steer_end = min(STEER_LIMIT_RAD, steer_per_ay * ay_end)
    ramp_s = steer_end / (steer_per_ay * o.ay_rate_mps2_per_s)
    onset = 1.0
    sc = Scenario(name=f"iso4138 constant speed {v:g} m/s", kind="table", times_s=[0.0, onset, onset + ramp_s],
                  steer_rad=[0.0, 0.0, steer_end], speed_mps=v, duration_s=onset + ramp_s + 1.0)
    return sc, onset + 1.0  # the first second of the ramp is its transient


# ----------------------------------------------------------------------------- analysis
def _moving_average(y: np.ndarray, n: int) -> np.ndarray:
    if n <= 1 or y.size < n:
        return y.copy()
    c = np.cumsum(np.concatenate([[0.0], y]))
    out = (c[n:] - c[:-n]) / n
    pad = n // 2
    return np.concatenate([np.full(pad, out[0]), out, np.full(y.size - out.size - pad, out[-1])])


def _quasi_steady_end(sol, t_start: float, o: Options) -> tuple[int, str, bool]:
    """(index, cause, lost): where the quasi-steady part ends (exclusive index), how the run
    ended and whether it ended by losing stability.

    The run ends at the first of: the loss of stability (the second before it is dropped: the
    loss's onset), the car leaving the circle (constant radius), ``ay_stop_mps2`` reached,
    the end of the ramp. The quasi-steady part also ends at the peak of the smoothed ay when
    ay falls beyond it (by more than 5 %): past its peak the car no longer holds more ay."""
    t = sol.t
    ends = [(t.size, "end of the ramp", False)]
    if not sol.stable:
        t_loss = sol.t_loss_s if sol.t_loss_s is not None else float(t[-1])
        ends.append((int(np.searchsorted(t, t_loss - 1.0)), f"lost stability: {sol.cause}", True))
    if o.method == "constant-radius":
        limit = o.max_path_error_m if o.max_path_error_m is not None else 0.1 * o.radius
        err = np.abs(np.hypot(sol["x_m"], sol["y_m"] - o.radius) - o.radius)
        off = np.flatnonzero((err > limit) & (t >= t_start))
        if off.size:
            ends.append((int(off[0]), f"left the circle (radial error beyond {limit:g} m)", False))
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    ay_s = _moving_average(sol["ay_mps2"], max(1, int(round(SMOOTH_S / dt))))
    if o.ay_stop_mps2 is not None:
        over = np.flatnonzero((ay_s >= o.ay_stop_mps2) & (t >= t_start))
        if over.size:
            ends.append((int(over[0]), f"ay_stop_mps2 = {o.ay_stop_mps2:g} m/s^2 reached", False))
    end, cause, lost = min(ends, key=lambda e: e[0])
    i0 = int(np.searchsorted(t, t_start))
    if end > i0 + 1:
        peak = i0 + int(np.argmax(ay_s[i0:end]))
        if peak < end - 1 and ay_s[peak] - np.min(ay_s[peak:end]) > 0.05 * max(ay_s[peak], 1.0):
            end = peak + 1
    return max(end, i0), cause, lost


def _bins(ay, signals: dict, step: float):
    """Means of ay and of each signal over bins of width ``step`` (empty bins skipped)."""
    k = np.floor(ay / step).astype(np.int64)
    out = {"ay_mps2": []} | {name: [] for name in signals}
    for b in np.unique(k):
        m = k == b
        if np.count_nonzero(m) < 5:
            continue
        out["ay_mps2"].append(float(np.mean(ay[m])))
        for name, y in signals.items():
            out[name].append(float(np.mean(y[m])))
    return out


def understeer_fit(ay, steer, yaw_rate, vx, wheelbase_m, ay_lo: float, ay_hi: float):
    """K_us (rad per m/s^2): slope of delta - l r / vx against ay for ay_lo <= ay <= ay_hi,
    least squares; None if fewer than 0.5 m/s^2 of ay or 50 samples lie there."""
    m = (ay >= ay_lo) & (ay <= ay_hi)
    if np.count_nonzero(m) < 50 or np.ptp(ay[m]) < 0.5:
        return None
    y = steer[m] - wheelbase_m * yaw_rate[m] / vx[m]
    return float(np.polyfit(ay[m], y, 1)[0])


def _linear_curve(car, o: Options, ay: np.ndarray) -> dict:
    """The linear model's steady steer, side slip and roll at the curve's ay (same speed or radius)."""
    if ay.size == 0:
        return {"steer_rad": [], "side_slip_rad": [], "roll_rad": []}
    base = LinearModel.from_vehicle(car, o.speed_mps if o.method == "constant-speed" else 10.0)
    steer, beta, roll = [], [], []
    for a in ay:
        v = o.speed_mps if o.method == "constant-speed" else math.sqrt(max(abs(a), 1e-3) * o.radius)
        lm = base.with_speed(v)
        d = float(a) / (v * lm.yaw_rate_per_delta)  # ay = vx r: delta = ay / (vx r/delta)
        steer.append(d)
        beta.append(lm.beta_per_delta * d)
        roll.append(lm.roll_per_delta * d)
    return {"steer_rad": steer, "side_slip_rad": beta, "roll_rad": roll}


# ----------------------------------------------------------------------------- run
def _check(car, o: Options) -> None:
    if o.method == "constant-radius":
        r_min = MIN_RADIUS_WHEELBASES * car.wheelbase_m
        if o.radius < r_min:
            raise ManeuverError(f"iso4138: radius_m = {o.radius:g} m is below {MIN_RADIUS_WHEELBASES:g} wheelbases "
                                f"of {car.name} ({r_min:.2f} m): the Ackermann steer l/R would exceed 0.25 rad")


def run(vehicle, controller, options: Options) -> ManeuverResult:
    o = options
    car = vehicle
    _check(car, o)
    if o.method == "constant-radius":
        sc, t_start = _constant_radius_scenario(car, o)
    else:
        sc, t_start = _constant_speed_scenario(car, o)
    sol = Simulation(car, controller, sc).solve()
    end, cause, lost = _quasi_steady_end(sol, t_start, o)
    t = sol.t
    i0 = int(np.searchsorted(t, t_start))
    sl = slice(i0, end)
    ay = sol["ay_mps2"][sl]
    signals = {"steer_rad": sol["steer_rad"][sl], "side_slip_rad": sol["side_slip_rad"][sl], "roll_rad": sol["roll_rad"][sl]}
    curve = _bins(ay, signals, o.ay_step_mps2)
    ratio = getattr(car.steering, "ratio", None)
    if ratio is not None:
        curve["steering_wheel_angle_rad"] = [float(ratio) * d for d in curve["steer_rad"]]
    l = car.wheelbase_m
    k_us = understeer_fit(ay, signals["steer_rad"], sol["yaw_rate_radps"][sl], sol["vx_mps"][sl], l,
                          0.0, o.linear_ay_max_mps2)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    ay_s = _moving_average(ay, max(1, int(round(SMOOTH_S / dt)))) if ay.size else ay
    ay_max = float(np.max(ay_s)) if ay.size else None
    lin_v = o.speed_mps if o.method == "constant-speed" else math.sqrt(max(o.linear_ay_max_mps2 / 2.0, 0.1) * o.radius)
    lm = LinearModel.from_vehicle(car, lin_v)
    linear = _linear_curve(car, o, np.asarray(curve["ay_mps2"]))
    values = {
        "understeer_gradient_deg_per_g": None if k_us is None else k_us * RAD_PER_MPS2_TO_DEG_PER_G,
        "ay_max_mps2": ay_max,
        "curve": curve,
        "method": o.method,
        "radius_m": o.radius if o.method == "constant-radius" else None,
        "speed_mps": o.speed_mps if o.method == "constant-speed" else None,
        "stable": not lost,
        "end_cause": cause,
        "linear_model": {"understeer_gradient_deg_per_g": lm.understeer_gradient * RAD_PER_MPS2_TO_DEG_PER_G,
                         "speed_mps": lin_v, **linear},
    }
    name = controller if isinstance(controller, str) else getattr(controller, "name", type(controller).__name__)
    return ManeuverResult(NAME, vehicle=car.name, controller=str(name), passed=None, values=values,
                          options=o.model_dump(), solutions=[sol], labels=[sc.name])


def figure(result: ManeuverResult):
    from matplotlib.figure import Figure

    v = result.values
    c, lin = v["curve"], v["linear_model"]
    fig = Figure(figsize=(11, 3.8), layout="constrained")
    axes = fig.subplots(1, 3)
    deg = 180.0 / math.pi
    where = f"R = {v['radius_m']:g} m" if v["method"] == "constant-radius" else f"v = {v['speed_mps']:g} m/s"
    for ax, key, label in zip(axes, ("steer_rad", "side_slip_rad", "roll_rad"),
                              ("road-wheel steer (deg)", "side slip (deg)", "roll (deg)")):
        ax.plot(c["ay_mps2"], np.asarray(c[key]) * deg, "o-", ms=3, label="simulation")
        ax.plot(c["ay_mps2"], np.asarray(lin[key]) * deg, "--", label=f"linear model ({where})")
        ax.set_xlabel("lateral acceleration ay (m/s²)")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    k = v["understeer_gradient_deg_per_g"]
    ks = "n/a" if k is None else f"{k:.3f}"
    fig.suptitle(f"ISO 4138 {v['method']} ({where}), {result.vehicle}, {result.controller}: "
                 f"K_us = {ks} deg/g, ay_max = {v['ay_max_mps2'] or float('nan'):.2f} m/s², end: {v['end_cause']}",
                 fontsize=9)
    return fig
