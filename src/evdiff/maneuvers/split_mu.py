"""Split-grip manoeuvres: straight-line braking and full drive with the left and right
wheels on different grip (split-mu), and a steady turn that runs onto a low-grip part of
the road (mu-step turn). Definitions, choices and why: docs/maneuvers/split-mu.md.

All three are closed loop: the path-following driver holds the lane (a straight line
along global y = 0, or the circle of the turn), so the controller's work shows as how
little the driver has to correct and how far the car still deviates.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from pydantic import Field

from evdiff.errors import ManeuverError
from evdiff.maneuvers.base import ManeuverOptions, ManeuverResult
from evdiff.models.vehicle import G, static_loads
from evdiff.roads import FRICTION_MAX
from evdiff.scenarios import Scenario
from evdiff.simulation import Simulation, StabilityLimits

_MU_TEXT = (f"road-friction factor (1.0 = the tyre file's own grip), > 0 and at most {FRICTION_MAX:g} "
            f"(the road module's bound)")
_RISE_S = 0.01  # the brake demand / target speed step takes 10 ms, as a pedal stamped on
_STRAIGHT_M = 2000.0  # the straight path's length: far beyond any stop or launch here


def _straight_driver() -> dict:
    return {"path_x_m": [0.0, _STRAIGHT_M], "path_y_m": [0.0, 0.0]}


def _split_road(mu_left: float, mu_right: float) -> dict:
    # left_friction where global Y > 0: a car heading +x from y = 0 has its left wheels there
    return {"kind": "split", "left_friction": mu_left, "right_friction": mu_right, "boundary_y_m": 0.0}


def _signed_peak(a: np.ndarray) -> float:
    """The sample of largest magnitude, with its sign (0.0 for an empty array)."""
    if a.size == 0:
        return 0.0
    return float(a[int(np.argmax(np.abs(a)))])


def _path_length(sol, i0: int, i1: int | None = None) -> float:
    """Distance the mass centre travelled from sample i0 to i1 (inclusive; default the end), m."""
    x, y = sol["x_m"][i0:None if i1 is None else i1 + 1], sol["y_m"][i0:None if i1 is None else i1 + 1]
    return float(np.sum(np.hypot(np.diff(x), np.diff(y))))


def _controller_name(sim: Simulation, controller) -> str:
    return controller if isinstance(controller, str) else sim.controller_name


def _deviations(sol, i0: int) -> dict:
    """Signed peaks from sample i0 on: yaw rate, heading (deg) and lateral offset from y = 0."""
    return {"max_yaw_rate_radps": _signed_peak(sol["yaw_rate_radps"][i0:]),
            "max_heading_deviation_deg": math.degrees(_signed_peak(sol["heading_rad"][i0:])),
            "max_lateral_deviation_m": _signed_peak(sol["y_m"][i0:])}


def _axes_figure(result, panels):
    """A figure of one column of panels: (signal, scale, y label) over time, every run."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 2.2 * len(panels)), constrained_layout=True)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for sol, label in zip(result.solutions, result.labels):
        for ax, (name, scale, _) in zip(axes, panels):
            ax.plot(sol.t, sol[name] * scale, label=label)
    for ax, (_, _, ylabel) in zip(axes, panels):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time t (s)")
    axes[0].legend(fontsize="small")
    axes[0].set_title(f"{result.maneuver}: {result.vehicle}, {result.controller}")
    return fig


# --------------------------------------------------------------------------- braking

class BrakingOptions(ManeuverOptions):
    speed_mps: float = Field(default=20.0, gt=1.0, le=50.0,
                             description="speed at brake onset, m/s (> 1 m/s, the model's lower speed bound)")
    mu_left: float = Field(default=1.0, gt=0.0, le=FRICTION_MAX, description=f"left half (y > 0): {_MU_TEXT}")
    mu_right: float = Field(default=0.3, gt=0.0, le=FRICTION_MAX, description=f"right half (y <= 0): {_MU_TEXT}")
    brake_demand: float = Field(default=0.4, gt=0.0, le=1.0,
                                description="friction-brake demand after the onset, 0-1 (0.4: below the locking "
                                            "limit of the high-grip wheels, see the docs page)")
    brake_onset_s: float = Field(default=0.5, ge=0.1, le=5.0,
                                 description="time of brake onset after a straight, trimmed run-up, s")
    allow_wheel_lock: bool = Field(default=True,
                                   description="a wheel braked to rest is part of the test (no anti-lock system), "
                                               "not a loss; False: the default 'wheel lock' limit ends the run")
    max_duration_s: float = Field(default=30.0, gt=0.0, le=120.0,
                                  description="longest run, s; a car not stopped by then ends 'stable' "
                                              "and has no stopping distance")


def _limits(allow_wheel_lock: bool, **kw) -> StabilityLimits:
    # model.md: braking studies that let wheels lock raise the lock limit above 1 (a held
    # wheel has slip ratio -1)
    return StabilityLimits(slip_ratio_lock=1.01 if allow_wheel_lock else 0.8, **kw)


def braking_scenario(opts: BrakingOptions) -> Scenario:
    """The scenario of split-mu braking: straight run-up at speed_mps, then brake demand
    and a target speed of 0 from brake_onset_s on, the driver on the line y = 0."""
    t0, v = opts.brake_onset_s, opts.speed_mps
    return Scenario(
        name="split-mu braking", kind="step", amplitude_rad=0.0, onset_s=t0, speed_mps=v,
        duration_s=t0 + opts.max_duration_s,
        speed_profile={"times_s": [0.0, t0, t0 + _RISE_S], "speed_mps": [v, v, 0.0]},
        brake_profile={"times_s": [0.0, t0, t0 + _RISE_S], "demand": [0.0, 0.0, opts.brake_demand]},
        driver="path-following", driver_settings=_straight_driver(),
        road=_split_road(opts.mu_left, opts.mu_right))


def run_braking(vehicle, controller, opts: BrakingOptions) -> ManeuverResult:
    sim = Simulation(vehicle, controller, braking_scenario(opts), limits=_limits(opts.allow_wheel_lock))
    sol = sim.solve()
    i0 = int(np.searchsorted(sol.t, opts.brake_onset_s))
    stopped = sol.cause == "stopped"
    values = {
        "stopping_distance_m": _path_length(sol, i0) if stopped else None,
        **_deviations(sol, i0),
        "stable": bool(sol.stable),
        "end_cause": sol.cause,
    }
    return ManeuverResult("split-mu-braking", vehicle=vehicle.name, controller=_controller_name(sim, controller),
                          passed=None, values=values, options=opts.model_dump(), solutions=[sol],
                          labels=[f"mu L/R {opts.mu_left:g}/{opts.mu_right:g}"])


def figure_braking(result):
    return _axes_figure(result, [("vx_mps", 1.0, "speed vx (m/s)"),
                                 ("yaw_rate_radps", 1.0, "yaw rate r (rad/s)"),
                                 ("y_m", 1.0, "lateral position y (m)"),
                                 ("steer_rad", 1.0, "steer delta (rad)")])


BRAKING = SimpleNamespace(
    NAME="split-mu-braking",
    DESCRIPTION="straight-line braking with the left and right wheels on different grip, the driver holding the lane",
    KEY="stopping_distance_m", Options=BrakingOptions, run=run_braking, figure=figure_braking)


# ------------------------------------------------------------------------ acceleration

class AccelerationOptions(ManeuverOptions):
    speed_mps: float = Field(default=3.0, gt=1.0, le=50.0,
                             description="start speed, m/s (> 1 m/s, the model's lower speed bound)")
    target_speed_mps: float = Field(default=40.0, gt=0.0, le=100.0,
                                    description="target speed asked from the drive onset on, m/s (high: full drive)")
    mu_left: float = Field(default=1.0, gt=0.0, le=FRICTION_MAX, description=f"left half (y > 0): {_MU_TEXT}")
    mu_right: float = Field(default=0.3, gt=0.0, le=FRICTION_MAX, description=f"right half (y <= 0): {_MU_TEXT}")
    drive_onset_s: float = Field(default=0.5, ge=0.1, le=5.0, description="time of the drive onset, s")
    duration_s: float = Field(default=3.0, gt=0.0, le=30.0,
                              description="time from the drive onset at which speed and distance are read, s")
    allow_wheel_spin: bool = Field(default=True,
                                   description="a wheel spinning up on the low grip is part of the test (what a "
                                               "controller without traction control does), not a loss; False: "
                                               "the default 'wheel flare' limit (slip ratio 0.8) ends the run")


def acceleration_scenario(opts: AccelerationOptions) -> Scenario:
    t0, v = opts.drive_onset_s, opts.speed_mps
    return Scenario(
        name="split-mu acceleration", kind="step", amplitude_rad=0.0, onset_s=t0, speed_mps=v,
        duration_s=t0 + opts.duration_s,
        speed_profile={"times_s": [0.0, t0, t0 + _RISE_S], "speed_mps": [v, v, opts.target_speed_mps]},
        driver="path-following", driver_settings=_straight_driver(),
        road=_split_road(opts.mu_left, opts.mu_right))


def run_acceleration(vehicle, controller, opts: AccelerationOptions) -> ManeuverResult:
    if opts.target_speed_mps <= opts.speed_mps:
        raise ManeuverError(f"split-mu-acceleration: target_speed_mps = {opts.target_speed_mps:g} m/s must be above "
                            f"speed_mps = {opts.speed_mps:g} m/s (the test is a full-drive launch)")
    # a launch asks far more than the car has: falling behind the target is no speed collapse
    limits = StabilityLimits(speed_fraction=0.0, slip_ratio_flare=math.inf if opts.allow_wheel_spin else 0.8)
    sim = Simulation(vehicle, controller, acceleration_scenario(opts), limits=limits)
    sol = sim.solve()
    i0 = int(np.searchsorted(sol.t, opts.drive_onset_s))
    done = bool(sol.stable)
    values = {
        "distance_m": _path_length(sol, i0) if done else None,
        "speed_reached_mps": float(sol["vx_mps"][-1]) if done else None,
        **_deviations(sol, i0),
        "max_slip_ratio": float(max(np.max(sol[f"slip_ratio_{w}"][i0:]) for w in ("fl", "fr", "rl", "rr"))),
        "stable": done,
        "end_cause": sol.cause,
    }
    return ManeuverResult("split-mu-acceleration", vehicle=vehicle.name, controller=_controller_name(sim, controller),
                          passed=None, values=values, options=opts.model_dump(), solutions=[sol],
                          labels=[f"mu L/R {opts.mu_left:g}/{opts.mu_right:g}"])


def figure_acceleration(result):
    return _axes_figure(result, [("vx_mps", 1.0, "speed vx (m/s)"),
                                 ("yaw_rate_radps", 1.0, "yaw rate r (rad/s)"),
                                 ("y_m", 1.0, "lateral position y (m)"),
                                 ("steer_rad", 1.0, "steer delta (rad)")])


ACCELERATION = SimpleNamespace(
    NAME="split-mu-acceleration",
    DESCRIPTION="full drive from low speed with the left and right wheels on different grip, the driver holding the lane",
    KEY="speed_reached_mps", Options=AccelerationOptions, run=run_acceleration, figure=figure_acceleration)


# -------------------------------------------------------------------------- mu-step turn

class TurnOptions(ManeuverOptions):
    radius_m: float = Field(default=40.0, ge=5.0, le=500.0, description="radius of the circle the driver follows, m")
    grip_fraction: float = Field(default=0.45, gt=0.0, lt=1.0,
                                 description="speed from ay = grip_fraction x the available lateral acceleration "
                                             "on the high grip (peak mu_y at the static loads x mu_high x g)")
    speed_mps: float | None = Field(default=None, gt=1.0, le=50.0,
                                    description="speed, m/s; given, it replaces the speed from grip_fraction")
    mu_high: float = Field(default=1.0, gt=0.0, le=FRICTION_MAX, description=f"grip before and after: {_MU_TEXT}")
    mu_low: float = Field(default=0.5, gt=0.0, le=FRICTION_MAX, description=f"grip of the patch: {_MU_TEXT}")
    patch_arc_deg: float = Field(default=60.0, ge=10.0, le=160.0,
                                 description="arc of the circle on the low grip, deg, centred on the circle's "
                                             "point furthest back (x = -radius_m, 270 deg along it): the car "
                                             "turns 270 - patch_arc_deg/2 deg on high grip first")
    recover_fraction: float = Field(default=0.2, gt=0.0, lt=1.0,
                                    description="side slip counts as recovered within this fraction of its "
                                                "pre-patch value")
    recover_floor_rad: float = Field(default=0.005, gt=0.0, le=0.1,
                                     description="smallest half-width of the recovery band, rad (a pre-patch "
                                                 "side slip near 0 would give a band no run can hold)")
    after_exit_s: float = Field(default=3.0, gt=0.5, le=30.0,
                                description="the run goes on this long after the car leaves the patch, s")


def available_ay_mps2(vehicle, mu: float = 1.0) -> float:
    """Lateral acceleration the tyres allow at the static loads: the load-weighted peak mu_y
    of the tyre file times the road factor ``mu`` times g (no load transfer: an upper
    estimate the turn's speed is a fraction of)."""
    fz = static_loads(vehicle)
    _, muy = vehicle.magic_formula().peak_friction(fz)
    return float(np.sum(np.asarray(muy) * fz) / np.sum(fz) * mu * G)


def turn_speed_mps(vehicle, opts: TurnOptions) -> float:
    if opts.speed_mps is not None:
        return opts.speed_mps
    return math.sqrt(opts.grip_fraction * available_ay_mps2(vehicle, opts.mu_high) * opts.radius_m)


def turn_geometry(vehicle, opts: TurnOptions) -> dict:
    """The circle (left turn from the start, centre (0, R), two laps), the x of the patch
    edge (the patch is the half plane x <= that) and the run's length."""
    R, v = opts.radius_m, turn_speed_mps(vehicle, opts)
    th_in = math.radians(270.0 - 0.5 * opts.patch_arc_deg)
    th_out = math.radians(270.0 + 0.5 * opts.patch_arc_deg)
    th = np.linspace(0.0, 4.0 * math.pi, 1441)
    return {"speed_mps": v, "path_x_m": list(R * np.sin(th)), "path_y_m": list(R * (1.0 - np.cos(th))),
            "x_step_m": R * math.sin(th_in), "arc_low_m": R * (th_out - th_in),
            # at the path speed, for the run's length only (the measured times come from the run)
            "duration_s": R * th_out / v + opts.after_exit_s}


def turn_scenario(vehicle, opts: TurnOptions) -> tuple[Scenario, dict]:
    g = turn_geometry(vehicle, opts)
    if g["speed_mps"] > 50.0:
        raise ManeuverError(f"mu-step-turn: the speed from grip_fraction = {opts.grip_fraction:g} on radius_m = "
                            f"{opts.radius_m:g} m is {g['speed_mps']:.1f} m/s, above the 50 m/s bound; "
                            f"choose a smaller radius_m or give speed_mps")
    sc = Scenario(
        name="mu-step turn", kind="step", amplitude_rad=0.0, onset_s=0.0, speed_mps=g["speed_mps"],
        duration_s=g["duration_s"], driver="path-following",
        driver_settings={"path_x_m": g["path_x_m"], "path_y_m": g["path_y_m"]},
        road={"kind": "step", "x_m": g["x_step_m"], "before_friction": opts.mu_low, "after_friction": opts.mu_high})
    return sc, g


def recovery_time_s(t, beta, t_entry: float, t_exit: float | None, beta_pre: float,
                    fraction: float, floor_rad: float) -> float | None:
    """Time from the patch entry until side slip ``beta`` is back within the band
    beta_pre +- max(fraction |beta_pre|, floor_rad) for good: the last sample outside the
    band (after the entry) ends it. None if the car has not left the patch or the last
    sample is still outside."""
    if t_exit is None:
        return None
    band = max(fraction * abs(beta_pre), floor_rad)
    after = t > t_entry
    outside = after & (np.abs(beta - beta_pre) > band)
    if not outside.any():
        return 0.0
    k = int(np.nonzero(outside)[0][-1])
    if k == t.size - 1:
        return None
    return float(t[k + 1] - t_entry)


def run_turn(vehicle, controller, opts: TurnOptions) -> ManeuverResult:
    sc, g = turn_scenario(vehicle, opts)
    sim = Simulation(vehicle, controller, sc)
    sol = sim.solve()
    t, x, beta = sol.t, sol["x_m"], sol["side_slip_rad"]
    inside = x <= g["x_step_m"]
    t_entry = t_exit = None
    if inside.any():
        k_in = int(np.argmax(inside))
        t_entry = float(t[k_in])
        out_after = np.nonzero(~inside[k_in:])[0]
        if out_after.size:
            t_exit = float(t[k_in + out_after[0]])
    pre = (t > (t_entry - 0.5 if t_entry is not None else 0.0)) & (t <= (t_entry if t_entry is not None else 0.0))
    beta_pre = float(np.mean(beta[pre])) if pre.any() else 0.0
    # lateral deviation: distance from the circle, positive outside it
    dev = np.hypot(x, sol["y_m"] - opts.radius_m) - opts.radius_m
    values = {
        "stable": bool(sol.stable),
        "end_cause": sol.cause,
        "speed_mps": g["speed_mps"],
        "entry_time_s": t_entry,
        "exit_time_s": t_exit,
        "pre_patch_side_slip_rad": beta_pre,
        "peak_side_slip_rad": _signed_peak(beta[t >= t_entry]) if t_entry is not None else None,
        "time_to_recover_s": (recovery_time_s(t, beta, t_entry, t_exit, beta_pre, opts.recover_fraction,
                                              opts.recover_floor_rad) if t_entry is not None and sol.stable else None),
        "max_lateral_deviation_m": _signed_peak(dev[t >= 1.0]),
    }
    return ManeuverResult("mu-step-turn", vehicle=vehicle.name, controller=_controller_name(sim, controller),
                          passed=None, values=values, options=opts.model_dump(), solutions=[sol],
                          labels=[f"mu {opts.mu_high:g} -> {opts.mu_low:g}"])


def figure_turn(result):
    fig = _axes_figure(result, [("side_slip_rad", 1.0, "side slip beta (rad)"),
                                ("yaw_rate_radps", 1.0, "yaw rate r (rad/s)"),
                                ("ay_mps2", 1.0, "lateral acceleration ay (m/s^2)"),
                                ("steer_rad", 1.0, "steer delta (rad)")])
    for ax in fig.axes:
        for key in ("entry_time_s", "exit_time_s"):
            if result.values.get(key) is not None:
                ax.axvline(result.values[key], color="0.5", lw=0.8, ls="--")
    return fig


TURN = SimpleNamespace(
    NAME="mu-step-turn",
    DESCRIPTION="steady turn on a circle that runs onto a low-grip part of the road and off it again",
    KEY="peak_side_slip_rad", Options=TurnOptions, run=run_turn, figure=figure_turn)


MANEUVERS = (BRAKING, ACCELERATION, TURN)
