"""Sine with dwell (the FMVSS 126 / UN R13-H electronic-stability test), open loop.

1. Slowly increasing steer (SIS) at the test speed: the steering-wheel angle rises at
   13.5 deg/s; ``A`` is the steering-wheel angle at 0.3 g from a straight line fitted to
   (lateral acceleration, steering-wheel angle) between 0.1 g and 0.375 g, one run to each
   side, ``|A|`` averaged and rounded to 0.1 deg.
2. Sine with dwell: a 0.7 Hz sine of steering-wheel angle whose second peak is held for
   0.5 s, amplitudes 1.5 A, 2 A, ... 6.5 A, first half-cycle to the left
   (counter-clockwise) and to the right (clockwise).
   The driver releases the throttle at the start of the steer and the car coasts from
   the test speed (``coast``, the standard; the SIS holds the speed).
3. Per run: the yaw rate (6 Hz zero-phase Butterworth) at COS + 1.00 s and COS + 1.75 s
   over its first peak after the steering reversal (limits 35 % and 20 %), and the lateral
   displacement at BOS + 1.07 s (at least 1.83 m at amplitudes >= 5 A).

Steering-wheel angle = road-wheel angle x steering ratio (``steering_ratio``; the vehicle
file's ``steering.ratio`` where it has one, else 5). Definitions, choices and their
reasons: docs/maneuvers/sine-with-dwell.md.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from evdiff.errors import ManeuverError
from evdiff.maneuvers.base import ManeuverOptions, ManeuverResult
from evdiff.scenarios import Scenario
from evdiff.simulation import Simulation

NAME = "sine-with-dwell"
DESCRIPTION = "FMVSS 126 / UN R13-H sine with dwell: yaw-rate ratios at COS+1 s, +1.75 s, lateral displacement"
KEY = "max_yaw_ratio_1s"

G_MPS2 = 9.80665
FREQUENCY_HZ = 0.7                 # the standard's sine
PERIOD_S = 1.0 / FREQUENCY_HZ
DWELL_S = 0.5                      # hold of the second peak
YAW_LIMIT_1S = 0.35                # psi_dot(COS + 1.00 s) / psi_dot_peak, at most
YAW_LIMIT_1_75S = 0.20             # psi_dot(COS + 1.75 s) / psi_dot_peak, at most
T_YAW_1S = 1.00
T_YAW_1_75S = 1.75
T_DISPLACEMENT_S = 1.07            # after BOS
MAX_ROAD_WHEEL_RAD = 0.6           # what the model's steering accepts (|delta| < 0.6 rad)
DEFAULT_RATIO = 5.0                # FSAE steering ratios are about 4-6:1
STANDARD_SERIES_A = tuple(1.5 + 0.5 * k for k in range(11))   # 1.5 A ... 6.5 A


class Options(ManeuverOptions):
    speed_mps: float = Field(default=80.0 / 3.6, gt=0, le=60,
                             description="test speed, m/s (the standard: 80 km/h = 22.22 m/s): held in the slowly "
                                         "increasing steer; the sine-with-dwell runs start at it")
    coast: bool = Field(default=True,
                        description="the sine-with-dwell runs coast from the steer start, throttle released (the "
                                    "standard); false: the speed unit holds speed_mps through them")
    ay_mps2: float = Field(default=0.3 * G_MPS2, gt=0, le=30,
                           description="lateral acceleration that defines A, m/s^2 (0.3 g)")
    steering_ratio: float | None = Field(
        default=None, gt=0, le=50,
        description="steering-wheel angle per road-wheel angle; default the vehicle file's steering.ratio, else 5")
    sis_rate_degps: float = Field(default=13.5, gt=0, le=500,
                                  description="slowly increasing steer: steering-wheel rate, deg/s")
    sis_end_ay_mps2: float = Field(default=0.5 * G_MPS2, gt=0, le=30,
                                   description="slowly increasing steer: ends at this lateral acceleration, m/s^2")
    regression_min_ay_mps2: float = Field(default=0.1 * G_MPS2, ge=0, le=30,
                                          description="lower end of the fit range for A, m/s^2 (0.1 g)")
    regression_max_ay_mps2: float = Field(default=0.375 * G_MPS2, gt=0, le=30,
                                          description="upper end of the fit range for A, m/s^2 (0.375 g)")
    amplitudes: tuple[float, ...] | None = Field(
        default=None, min_length=1, max_length=40,
        description="run amplitudes as multiples of A; default the standard's series 1.5, 2.0, ... 6.5")
    final_amplitude_rule: Literal["6.5A", "standard"] = Field(
        default="6.5A",
        description="'6.5A': the series ends at 6.5 A; 'standard': at the greater of 6.5 A and 270 deg "
                    "(300 deg if 6.5 A exceeds 300 deg), as for passenger cars")
    directions: Literal["both", "left", "right"] = Field(
        default="both", description="first half-cycle left (counter-clockwise), right (clockwise), or both series")
    onset_s: float = Field(default=1.0, ge=0.5, le=10, description="straight running before the steering starts, s")
    filter_order: int = Field(default=6, ge=1, le=12,
                              description="Butterworth order of one pass (run forward and backward: twice the poles)")
    bos_threshold_deg: float = Field(default=5.0, gt=0, le=45,
                                     description="BOS: the steering-wheel angle first reaches this in the first direction, deg")
    displacement_method: Literal["position", "acceleration"] = Field(
        default="position",
        description="lateral displacement from the ground-frame position, or by integrating a_y twice (as on a test track)")
    min_lateral_displacement_m: float = Field(
        default=1.83, ge=0, le=10, description="least lateral displacement at BOS + 1.07 s, m (1.83 m up to 3500 kg)")
    displacement_from_A: float = Field(default=5.0, ge=0, le=20,
                                       description="the displacement limit applies to runs of at least this many A")

    @model_validator(mode="after")
    def _ranges(self):
        if self.regression_min_ay_mps2 >= self.regression_max_ay_mps2:
            raise ValueError("regression_min_ay_mps2 must be below regression_max_ay_mps2")
        if self.regression_max_ay_mps2 > self.sis_end_ay_mps2:
            raise ValueError("regression_max_ay_mps2 must not exceed sis_end_ay_mps2")
        if self.amplitudes is not None and any(not (0 < a <= 100) for a in self.amplitudes):
            raise ValueError("amplitudes (multiples of A) must be > 0 and <= 100")
        return self


# ---------------------------------------------------------------------------------------
# signal processing (plain numpy/scipy: tested on synthetic signals)

def zero_phase_lowpass(signal: np.ndarray, dt_s: float, cutoff_Hz: float, order: int = 6) -> np.ndarray:
    """Butterworth low-pass of ``order`` run forward and backward (zero phase, 2 x order poles)."""
    from scipy.signal import butter, sosfiltfilt

    x = np.asarray(signal, dtype=float)
    nyquist = 0.5 / dt_s
    if cutoff_Hz >= nyquist:
        return x.copy()
    sos = butter(order, cutoff_Hz / nyquist, output="sos")
    return sosfiltfilt(sos, x, padlen=min(3 * (2 * sos.shape[0] + 1), x.size - 1))


def crossing_time(t: np.ndarray, x: np.ndarray, level: float, after_s: float, rising: bool) -> float | None:
    """First time after ``after_s`` that ``x`` crosses ``level`` (upwards if ``rising``),
    linearly interpolated; None if it does not."""
    s = (x - level) if rising else (level - x)
    idx = np.nonzero((t[1:] > after_s) & (s[:-1] < 0) & (s[1:] >= 0))[0]
    if idx.size == 0:
        return None
    i = idx[0]
    frac = -s[i] / (s[i + 1] - s[i])
    return float(t[i] + frac * (t[i + 1] - t[i]))


def first_peak(t: np.ndarray, x: np.ndarray, after_s: float) -> tuple[float, float] | None:
    """(time, value) of the first positive local maximum of ``x`` after ``after_s`` (the
    last sample if ``x`` still rises at the end); None if ``x`` is never positive there."""
    m = t > after_s
    tt, xx = t[m], x[m]
    if xx.size < 2 or not np.any(xx > 0):
        return None
    for i in range(1, xx.size - 1):
        if xx[i] > 0 and xx[i] >= xx[i - 1] and xx[i] > xx[i + 1]:
            return float(tt[i]), float(xx[i])
    i = int(np.argmax(xx))
    return float(tt[i]), float(xx[i])


def yaw_ratios(t: np.ndarray, yaw_rate: np.ndarray, reversal_s: float, cos_s: float,
               direction: float) -> dict:
    """Yaw rate at COS + 1.00 s and COS + 1.75 s over the first yaw-rate peak after the
    steering reversal at ``reversal_s`` (both taken positive in the reversal's direction,
    i.e. opposite to ``direction``, +1 for a first half-cycle to the left). A time beyond
    the signal gives None."""
    r = -direction * np.asarray(yaw_rate, dtype=float)
    peak = first_peak(t, r, reversal_s)
    out = {"peak_time_s": None, "peak_yaw_rate_radps": None, "yaw_ratio_1s": None, "yaw_ratio_1_75s": None}
    if peak is None:
        return out
    out["peak_time_s"], out["peak_yaw_rate_radps"] = peak[0], -direction * peak[1]
    for key, dt in (("yaw_ratio_1s", T_YAW_1S), ("yaw_ratio_1_75s", T_YAW_1_75S)):
        te = cos_s + dt
        if te <= t[-1]:
            out[key] = float(np.interp(te, t, r) / peak[1])
    return out


def displacement_by_integration(t: np.ndarray, ay_mps2: np.ndarray, bos_s: float, at_s: float) -> float:
    """Lateral displacement at ``at_s`` by integrating ``ay_mps2`` twice from ``bos_s``
    (velocity and displacement zero there; trapezoids on the samples, the BOS instant
    interpolated)."""
    m = (t > bos_s) & (t < at_s)
    tt = np.concatenate(([bos_s], t[m], [at_s]))
    aa = np.interp(tt, t, ay_mps2)
    v = np.concatenate(([0.0], np.cumsum(0.5 * (aa[1:] + aa[:-1]) * np.diff(tt))))
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(tt)))


# ---------------------------------------------------------------------------------------
# steering

def steering_wheel_profile_deg(t_s, amplitude_deg: float, direction: float = 1.0):
    """The sine-with-dwell steering-wheel angle (deg) at ``t_s`` after the steering starts:
    sine at 0.7 Hz to the end of the first 3/4 period, the second peak held 0.5 s, the
    last quarter period back to zero, zero before and after. ``direction`` +1: the first
    half-cycle to the left (counter-clockwise, positive in ISO 8855)."""
    t = np.asarray(t_s, dtype=float)
    w = 2.0 * math.pi * FREQUENCY_HZ
    t1, t2, t3 = 0.75 * PERIOD_S, 0.75 * PERIOD_S + DWELL_S, PERIOD_S + DWELL_S
    out = np.where((t >= 0) & (t < t1), np.sin(w * t), 0.0)
    out = np.where((t >= t1) & (t < t2), -1.0, out)
    out = np.where((t >= t2) & (t <= t3), np.sin(w * (t - DWELL_S)), out)
    return direction * amplitude_deg * out


def steering_ratio(vehicle, options: Options) -> tuple[float, str]:
    """The ratio used and where it comes from."""
    if options.steering_ratio is not None:
        return float(options.steering_ratio), "option"
    ratio = getattr(vehicle.steering, "ratio", None)
    if ratio:
        return float(ratio), "vehicle file"
    return DEFAULT_RATIO, "default"


def _check_steer(amplitude_deg: float, ratio: float, what: str) -> None:
    rw = math.radians(amplitude_deg) / ratio
    if rw >= MAX_ROAD_WHEEL_RAD:
        raise ManeuverError(
            f"{NAME}: {what} of {amplitude_deg:.1f} deg steering-wheel angle is {rw:.3f} rad at the road wheels "
            f"(steering_ratio {ratio:g}); the road-wheel steer must stay below {MAX_ROAD_WHEEL_RAD} rad, "
            f"i.e. at most {math.degrees(MAX_ROAD_WHEEL_RAD) * ratio:.1f} deg steering-wheel angle")


def swd_scenario(amplitude_deg: float, direction: float, ratio: float, options: Options) -> Scenario:
    """The table scenario of one run (road-wheel angles): coasting from the steer start
    (``options.coast``) or holding the speed."""
    t0 = options.onset_s
    t1, t2, t3 = 0.75 * PERIOD_S, 0.75 * PERIOD_S + DWELL_S, PERIOD_S + DWELL_S
    # sample the sine densely; exact break points at the dwell and at the end
    rel = np.unique(np.concatenate((np.linspace(0.0, t1, 151), [t2], np.linspace(t2, t3, 51))))
    sw = steering_wheel_profile_deg(rel, amplitude_deg, direction)
    sw[rel == t1] = -direction * amplitude_deg
    sw[-1] = 0.0
    # the dwell: hold -A from t1 to t2 (the table interpolates linearly between points)
    times = np.concatenate(([0.0], t0 + rel))
    steer = np.radians(np.concatenate(([0.0], sw))) / ratio
    end = t0 + t3 + T_YAW_1_75S + 0.75
    times = np.append(times, end)
    steer = np.append(steer, 0.0)
    return Scenario(name=f"swd {amplitude_deg:.1f} deg {'left' if direction > 0 else 'right'}",
                    kind="table", times_s=times.tolist(), steer_rad=steer.tolist(),
                    speed_mps=options.speed_mps, onset_s=t0, duration_s=float(end),
                    coast_from_s=t0 if options.coast else None)


def sis_scenario(direction: float, ratio: float, options: Options, sw_end_deg: float) -> Scenario:
    t0 = options.onset_s
    ramp = sw_end_deg / options.sis_rate_degps
    return Scenario(name=f"sis {'left' if direction > 0 else 'right'}", kind="table",
                    times_s=[0.0, t0, t0 + ramp], steer_rad=[0.0, 0.0, direction * math.radians(sw_end_deg) / ratio],
                    speed_mps=options.speed_mps, onset_s=t0, duration_s=t0 + ramp)


# ---------------------------------------------------------------------------------------

def _controller_name(controller) -> str:
    return controller if isinstance(controller, str) else getattr(controller, "name", type(controller).__name__)


def _find_A(vehicle, controller, options: Options, ratio: float):
    """Slowly increasing steer, one run to each side: (A_deg, per-side values, solutions)."""
    # steering-wheel angle to reach: generous (3x the linear model's guess, within the bound)
    from evdiff.models.linear import LinearModel

    lm = LinearModel.from_vehicle(vehicle, options.speed_mps)
    ay_per_delta = lm.yaw_rate_per_delta * options.speed_mps
    guess_deg = math.degrees(options.sis_end_ay_mps2 / ay_per_delta) * ratio if ay_per_delta > 0 else 90.0
    sw_end = min(3.0 * guess_deg, 0.999 * math.degrees(MAX_ROAD_WHEEL_RAD) * ratio)
    sides, sols = [], []
    for direction in (1.0, -1.0):
        sol = Simulation(vehicle, controller, sis_scenario(direction, ratio, options, sw_end)).solve()
        sols.append(sol)
        t = sol.t
        dt = float(t[1] - t[0])
        sw = zero_phase_lowpass(np.degrees(sol["steer_rad"]) * ratio, dt, 10.0, options.filter_order)
        ay = zero_phase_lowpass(sol["ay_mps2"], dt, 6.0, options.filter_order)
        ays, sws = direction * ay, direction * sw
        reached = np.nonzero(ays >= options.sis_end_ay_mps2)[0]
        stop = reached[0] if reached.size else t.size
        m = (np.arange(t.size) < stop) & (ays >= options.regression_min_ay_mps2) & (ays <= options.regression_max_ay_mps2)
        if np.count_nonzero(m) < 10 or ays[:stop].max(initial=0.0) < options.regression_max_ay_mps2:
            cause = sol.cause if not sol.stable else "did not reach the fit range"
            sides.append({"direction": "left" if direction > 0 else "right", "A_deg": None, "cause": cause})
            continue
        slope, intercept = np.polyfit(ays[m], sws[m], 1)
        a_deg = round(float(slope * options.ay_mps2 + intercept), 1)
        sides.append({"direction": "left" if direction > 0 else "right", "A_deg": a_deg,
                      "gradient_deg_per_mps2": float(slope)})
    found = [abs(s["A_deg"]) for s in sides if s["A_deg"] is not None]
    a = round(float(np.mean(found)), 1) if len(found) == len(sides) else None
    return a, sides, sols


def amplitude_series_deg(a_deg: float, options: Options) -> list[tuple[float, float]]:
    """(multiple of A, steering-wheel amplitude deg) of each run."""
    if options.amplitudes is not None:
        return [(float(k), float(k) * a_deg) for k in options.amplitudes]
    runs = [(k, k * a_deg) for k in STANDARD_SERIES_A]
    final = 6.5 * a_deg
    if options.final_amplitude_rule == "standard":
        final = max(final, 270.0)
        k = 7.0
        while k * a_deg < final:
            runs.append((k, k * a_deg))
            k += 0.5
    if final > 300.0:
        final = 300.0
    runs = [(k, amp) for k, amp in runs if amp < final - 1e-9]
    runs.append((final / a_deg, final))
    return runs


def _evaluate(sol, amplitude_deg: float, multiple: float, direction: float, ratio: float,
              options: Options) -> dict:
    t = sol.t
    dt = float(t[1] - t[0])
    t0 = options.onset_s
    zero = (t >= t0 - 1.0) & (t < t0)   # zeroing range: the second before the steering starts
    sw_raw = np.degrees(sol["steer_rad"]) * ratio
    sw = zero_phase_lowpass(sw_raw - sw_raw[zero].mean(), dt, 10.0, options.filter_order)
    r_raw = sol["yaw_rate_radps"]
    r = zero_phase_lowpass(r_raw - r_raw[zero].mean(), dt, 6.0, options.filter_order)
    run = {"amplitude_deg": round(amplitude_deg, 2), "amplitude_A": round(multiple, 3),
           "direction": "left" if direction > 0 else "right",
           "stable": bool(sol.stable), "cause": sol.cause,
           "yaw_ratio_1s": None, "yaw_ratio_1_75s": None, "lateral_displacement_m": None,
           "t_bos_s": None, "t_cos_s": None, "peak_yaw_rate_radps": None}
    bos = crossing_time(t, direction * sw, options.bos_threshold_deg, t0 - 1e-9, rising=True)
    cos = crossing_time(t, -direction * sw, 0.0, t0 + 0.75 * PERIOD_S + DWELL_S, rising=False)
    run["t_bos_s"], run["t_cos_s"] = bos, cos
    if cos is not None:
        yr = yaw_ratios(t, r, t0 + 0.5 * PERIOD_S, cos, direction)
        run["yaw_ratio_1s"], run["yaw_ratio_1_75s"] = yr["yaw_ratio_1s"], yr["yaw_ratio_1_75s"]
        run["peak_yaw_rate_radps"] = yr["peak_yaw_rate_radps"]
    if bos is not None and bos + T_DISPLACEMENT_S <= t[-1]:
        at = bos + T_DISPLACEMENT_S
        if options.displacement_method == "position":
            y = sol["y_m"]
            d = float(np.interp(at, t, y) - np.interp(bos, t, y))
        else:
            ay = zero_phase_lowpass(sol["ay_mps2"], dt, 6.0, options.filter_order)
            d = displacement_by_integration(t, ay, bos, at)
        run["lateral_displacement_m"] = direction * d
    checks = [run["stable"],
              run["yaw_ratio_1s"] is not None and run["yaw_ratio_1s"] <= YAW_LIMIT_1S,
              run["yaw_ratio_1_75s"] is not None and run["yaw_ratio_1_75s"] <= YAW_LIMIT_1_75S]
    run["displacement_required"] = bool(multiple >= options.displacement_from_A - 1e-9)
    if run["displacement_required"]:
        checks.append(run["lateral_displacement_m"] is not None
                      and run["lateral_displacement_m"] >= options.min_lateral_displacement_m)
    run["passed"] = bool(all(checks))
    if not run["stable"]:
        run["failure"] = f"lost stability ({sol.cause})"
    elif not run["passed"]:
        why = []
        if not checks[1]:
            why.append(f"yaw ratio at COS+1.00 s above {YAW_LIMIT_1S:.0%}")
        if not checks[2]:
            why.append(f"yaw ratio at COS+1.75 s above {YAW_LIMIT_1_75S:.0%}")
        if len(checks) > 3 and not checks[3]:
            why.append(f"lateral displacement below {options.min_lateral_displacement_m} m")
        run["failure"] = "; ".join(why)
    return run


def run(vehicle, controller, options: Options) -> ManeuverResult:
    ratio, ratio_source = steering_ratio(vehicle, options)
    directions = {"both": (1.0, -1.0), "left": (1.0,), "right": (-1.0,)}[options.directions]
    # A comes from the slowly increasing steer; the series it gives is checked against the
    # road-wheel bound before any sine-with-dwell run
    a_deg, sis, sis_sols = _find_A(vehicle, controller, options, ratio)
    values = {"A_deg": a_deg, "steering_ratio": ratio, "steering_ratio_source": ratio_source,
              "sis": sis, "runs": [], "passed": False,
              "max_yaw_ratio_1s": None, "max_yaw_ratio_1_75s": None, "min_lateral_displacement_m": None}
    common = dict(maneuver=NAME, vehicle=vehicle.name, controller=_controller_name(controller),
                  options=options.model_dump())
    if a_deg is None:
        values["failure"] = "slowly increasing steer: A not found (" + \
            ", ".join(f"{s['direction']}: {s['cause']}" for s in sis if s["A_deg"] is None) + ")"
        return ManeuverResult(passed=False, values=values, solutions=sis_sols,
                              labels=[f"sis {s['direction']}" for s in sis], **common)
    series = amplitude_series_deg(a_deg, options)
    for multiple, amp in series:
        _check_steer(amp, ratio, f"the run at {multiple:g} A")
    runs, sols, labels = [], [], []
    for direction in directions:
        for multiple, amp in series:
            sol = Simulation(vehicle, controller, swd_scenario(amp, direction, ratio, options)).solve()
            runs.append(_evaluate(sol, amp, multiple, direction, ratio, options))
            sols.append(sol)
            labels.append(f"{amp:.1f} deg {'left' if direction > 0 else 'right'}")
    finite = lambda key: [r[key] for r in runs if r[key] is not None]  # noqa: E731
    r1, r175 = finite("yaw_ratio_1s"), finite("yaw_ratio_1_75s")
    disp = [r["lateral_displacement_m"] for r in runs if r["displacement_required"] and r["lateral_displacement_m"] is not None]
    passed = all(r["passed"] for r in runs)
    values.update(runs=runs, passed=passed,
                  max_yaw_ratio_1s=max(r1) if r1 else None,
                  max_yaw_ratio_1_75s=max(r175) if r175 else None,
                  min_lateral_displacement_m=min(disp) if disp else None)
    return ManeuverResult(passed=passed, values=values, solutions=sols, labels=labels, **common)


def figure(result: ManeuverResult):
    """Steering-wheel angle and yaw rate of each run against the time from COS, with COS
    and the evaluation instants (COS + 1.00 s, COS + 1.75 s) marked."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5))
    ax_s, ax_r = fig.subplots(2, 1, sharex=True)
    ratio = result.values.get("steering_ratio", DEFAULT_RATIO)
    runs = result.values.get("runs", [])
    nominal_cos = result.options.get("onset_s", 1.0) + PERIOD_S + DWELL_S
    for sol, label, run_ in zip(result.solutions, result.labels, runs):
        cos = run_.get("t_cos_s") or nominal_cos   # a lost run may end before its COS
        t = sol.t - cos
        if not run_.get("stable", True):
            label += f" (lost: {run_.get('cause')})"
        (line,) = ax_s.plot(t, np.degrees(sol["steer_rad"]) * ratio, lw=0.9, label=label)
        ax_r.plot(t, np.degrees(sol["yaw_rate_radps"]), lw=0.9, color=line.get_color())
    for ax in (ax_s, ax_r):
        for tm, style in ((0.0, "-"), (T_YAW_1S, "--"), (T_YAW_1_75S, ":")):
            ax.axvline(tm, color="k", lw=0.8, ls=style)
        ax.grid(True, lw=0.3)
    ax_s.set_ylabel("steering-wheel angle (deg)")
    ax_r.set_ylabel("yaw rate (deg/s)")
    ax_r.set_xlabel("time from COS (s); lines at COS, COS + 1.00 s, COS + 1.75 s")
    if runs:
        ax_s.legend(fontsize=6, ncol=4, loc="upper left")
    ok = {True: "passed", False: "failed", None: ""}[result.passed]
    fig.suptitle(f"Sine with dwell - {result.vehicle}, {result.controller}: A = {result.values.get('A_deg')} deg, {ok}")
    return fig
