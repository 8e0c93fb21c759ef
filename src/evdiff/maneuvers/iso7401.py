"""ISO 7401 lateral transient response, open loop (docs/maneuvers/iso7401.md).

Two manoeuvres:

- ``iso7401-step``: a fast ramp of the road-wheel steer to the angle that gives the
  reference steady lateral acceleration, then held; response times, peak response times,
  overshoots and steady gains of yaw rate and lateral acceleration;
- ``iso7401-frequency``: a logarithmic swept sine (one long run) at low lateral
  acceleration; frequency-response functions H = S_xy / S_xx (yaw rate, lateral
  acceleration, side slip, roll per road-wheel steer), their coherence, and the
  characteristic values (steady gain, yaw-rate resonance and peak ratio, phase lag at 1 Hz).

The steer is the front road-wheel angle; the steering-wheel angle the standard speaks of is
reported through the vehicle file's ``steering.ratio``.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from evdiff.errors import ManeuverError
from evdiff.maneuvers.base import ManeuverOptions, ManeuverResult
from evdiff.models.linear import LinearModel
from evdiff.models.vehicle import G, static_loads
from evdiff.scenarios import Scenario, step
from evdiff.simulation import Simulation

#: Highest test speed accepted (m/s): the range of the linear model's gain schedule.
MAX_SPEED_MPS = 45.0
#: Onset of the steer after trimmed straight running (s); the run starts trimmed, so a
#: short straight suffices.
ONSET_S = 0.5


def _controller_name(controller) -> str:
    return controller if isinstance(controller, str) else getattr(controller, "name", type(controller).__name__)


def reachable_ay_mps2(vehicle) -> float:
    """The friction limit of lateral acceleration, mu_y g with mu_y the lower peak lateral
    friction of the four tyres at their static loads (road friction as the file scales it):
    no steady turn can exceed it."""
    mf = vehicle.magic_formula()
    kw = {} if vehicle.tyre.pressure_Pa is None else {"pressure": vehicle.tyre.pressure_Pa}
    _, muy = mf.peak_friction(np.asarray(static_loads(vehicle), dtype=float), **kw)
    return float(np.min(muy)) * G


def _check_reach(vehicle, ay_mps2: float) -> None:
    limit = reachable_ay_mps2(vehicle)
    if ay_mps2 >= limit:
        raise ManeuverError(
            f"ay_mps2 = {ay_mps2:g} m/s^2 is beyond what {vehicle.name} can reach: it must be below the tyres' "
            f"friction limit mu_y g = {limit:.2f} m/s^2")


# ---------------------------------------------------------------------------- step metrics
def step_response_metrics(t, x, t0: float, steady_window_s: float = 1.0,
                          peak_threshold: float = 0.005) -> dict[str, float | None]:
    """Characteristic values of a step response ``x(t)`` with time origin ``t0``.

    Steady state x_ss = mean of ``x`` over the last ``steady_window_s`` of the record;
    response time = first instant after ``t0`` at which x reaches 90 % of x_ss (linear
    interpolation between samples), minus ``t0``; peak response time = instant of the
    largest value after ``t0`` (in the direction of x_ss), minus ``t0``; overshoot =
    (x_max - x_ss) / x_ss. A response to the right (x_ss < 0) is measured mirrored.
    A response whose overshoot is below ``peak_threshold`` has no peak (it creeps to its
    steady state, and the instant of its largest sample is noise): its peak response
    time is None. Returns keys ``steady_state``, ``response_time_s``,
    ``peak_response_time_s``, ``overshoot`` (None where x_ss is 0 or 90 % is never reached)."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    ss = float(np.mean(x[t >= t[-1] - steady_window_s]))
    out = {"steady_state": ss, "response_time_s": None, "peak_response_time_s": None, "overshoot": None}
    if ss == 0.0 or not np.isfinite(ss):
        return out
    sign = 1.0 if ss > 0 else -1.0
    after = t >= t0
    ta, xa = t[after], sign * x[after]
    target = 0.9 * abs(ss)
    hit = np.flatnonzero(xa >= target)
    if hit.size:
        k = int(hit[0])
        if k == 0:
            out["response_time_s"] = float(ta[0] - t0)
        else:  # interpolate between the last sample below and the first at or above
            f = (target - xa[k - 1]) / (xa[k] - xa[k - 1])
            out["response_time_s"] = float(ta[k - 1] + f * (ta[k] - ta[k - 1]) - t0)
    kp = int(np.argmax(xa))
    out["overshoot"] = float((xa[kp] - abs(ss)) / abs(ss))
    if out["overshoot"] >= peak_threshold:
        out["peak_response_time_s"] = float(ta[kp] - t0)
    return out


def _crossing_time(t, x, level: float) -> float:
    """First instant at which ``x`` reaches ``level`` (same sign), interpolated."""
    s = 1.0 if level >= 0 else -1.0
    xs, lv = s * np.asarray(x), abs(level)
    k = int(np.flatnonzero(xs >= lv)[0])
    if k == 0:
        return float(t[0])
    f = (lv - xs[k - 1]) / (xs[k] - xs[k - 1])
    return float(t[k - 1] + f * (t[k] - t[k - 1]))


# ---------------------------------------------------------------------------- step
class StepOptions(ManeuverOptions):
    speed_mps: float = Field(default=22.22, gt=0, le=MAX_SPEED_MPS,
                             description="test speed, m/s (80 km/h = 22.22 m/s); at most the gain schedule's 45 m/s")
    ay_mps2: float = Field(default=4.0, gt=0, le=20.0,
                           description="reference steady lateral acceleration, m/s^2 (the standard's 4; 2 and 6 optional)")
    direction: Literal["left", "right"] = Field(default="left", description="steer to the left (positive) or right")
    ramp_s: float = Field(default=0.1, gt=0, le=0.5,
                          description="duration of the linear steer ramp, s ('as fast as practical'; its 10-90 % "
                                      "rise is 0.8 ramp_s)")
    hold_s: float = Field(default=4.0, gt=1.0, le=30.0, description="hold of the steer after the ramp, s")
    steady_window_s: float = Field(default=1.0, gt=0,
                                   description="the steady state is the mean over the last steady_window_s of the hold, s")
    ay_tolerance: float = Field(default=0.02, gt=0, le=0.2,
                                description="relative tolerance of the steady lateral acceleration on ay_mps2")
    peak_threshold: float = Field(default=0.005, ge=0, le=0.2,
                                  description="an overshoot below this has no peak: peak_response_time_s is null")
    max_corrections: int = Field(default=2, ge=0, le=5,
                                 description="nonlinear runs at most after the linear first guess (secant correction)")

    @model_validator(mode="after")
    def _window(self):
        if self.steady_window_s >= self.hold_s:
            raise ValueError(f"steady_window_s = {self.steady_window_s} s must be shorter than hold_s = {self.hold_s} s")
        return self


def _step_run(vehicle, controller, opts: StepOptions, delta: float):
    sc = step(delta, speed_mps=opts.speed_mps, onset_s=ONSET_S, ramp_s=opts.ramp_s,
              duration_s=ONSET_S + opts.ramp_s + opts.hold_s, name=f"ISO 7401 step {delta:.5f} rad")
    sol = Simulation(vehicle, controller, sc).solve()
    if not sol.stable:
        return sol, None
    ay_ss = float(np.mean(sol["ay_mps2"][sol.t >= sol.t[-1] - opts.steady_window_s]))
    return sol, ay_ss


def run_step(vehicle, controller, opts: StepOptions) -> ManeuverResult:
    _check_reach(vehicle, opts.ay_mps2)
    sign = 1.0 if opts.direction == "left" else -1.0
    target = sign * opts.ay_mps2
    lm = LinearModel.from_vehicle(vehicle, opts.speed_mps)
    # linear first guess: ay = vx r = vx (r/delta) delta
    delta = target / (opts.speed_mps * lm.yaw_rate_per_delta)
    deltas, ays, sols = [], [], []
    sol, ay = None, None
    for i in range(opts.max_corrections + 1):
        if abs(delta) >= 0.6:
            raise ManeuverError(
                f"ay_mps2 = {opts.ay_mps2:g} m/s^2 asks for a road-wheel steer of {abs(delta):.3f} rad at "
                f"{opts.speed_mps:g} m/s, beyond the 0.6 rad any steer may have; choose a lower ay_mps2")
        sol, ay = _step_run(vehicle, controller, opts, delta)
        sols.append(sol)
        deltas.append(delta)
        if ay is None:  # the run was lost: that is the result
            break
        ays.append(ay)
        if abs(ay - target) <= opts.ay_tolerance * abs(target) or i == opts.max_corrections:
            break
        if len(ays) == 1 or ays[-1] == ays[-2]:
            delta = delta * target / ay  # secant through the origin
        else:  # secant through the last two runs
            delta = deltas[-1] + (target - ays[-1]) * (deltas[-1] - deltas[-2]) / (ays[-1] - ays[-2])
    common = dict(maneuver=NAME_STEP, vehicle=vehicle.name, controller=_controller_name(controller),
                  passed=None, options=opts.model_dump(), solutions=sols,
                  labels=[f"run {k + 1}: steer {d:.5f} rad" for k, d in enumerate(deltas)])
    values = {"steer_rad": float(delta), "steering_wheel_angle_deg": math.degrees(delta * vehicle.steering.ratio),
              "speed_mps": opts.speed_mps, "runs": len(sols), "steer_runs_rad": [float(d) for d in deltas],
              "lateral_acceleration_runs_mps2": [float(a) for a in ays]}
    if ay is None:
        values.update({"stable": False, "cause": sol.cause, "t_loss_s": sol.t_loss_s,
                       "yaw_rate": None, "lateral_acceleration": None, "yaw_rate_response_time_s": None})
        return ManeuverResult(values=values, **common)
    if abs(ay - target) > opts.ay_tolerance * abs(target):
        raise ManeuverError(
            f"ay_mps2 = {opts.ay_mps2:g} m/s^2: after {len(sols)} runs the steady lateral acceleration is "
            f"{abs(ay):.3f} m/s^2, not within ay_tolerance = {opts.ay_tolerance:g} of it; the car cannot hold "
            f"ay_mps2 at {opts.speed_mps:g} m/s (choose a lower ay_mps2 or allow more max_corrections)")
    t = sol.t
    t0 = _crossing_time(t, sol["steer_rad"], 0.5 * delta)
    blocks = {}
    for key, signal in (("yaw_rate", "yaw_rate_radps"), ("lateral_acceleration", "ay_mps2")):
        m = step_response_metrics(t, sol[signal], t0, opts.steady_window_s, opts.peak_threshold)
        blocks[key] = {"response_time_s": m["response_time_s"], "peak_response_time_s": m["peak_response_time_s"],
                       "overshoot": m["overshoot"], "steady_gain_per_rad": m["steady_state"] / delta}
    values.update({
        "yaw_rate": blocks["yaw_rate"], "lateral_acceleration": blocks["lateral_acceleration"],
        "lateral_acceleration_ss_mps2": float(ay), "t0_s": t0,
        "steer_rise_10_90_s": _crossing_time(t, sol["steer_rad"], 0.9 * delta) - _crossing_time(t, sol["steer_rad"], 0.1 * delta),
        "linear_yaw_rate_per_delta": lm.yaw_rate_per_delta,
        "stable": True,
    })
    for key in ("yaw_rate", "lateral_acceleration"):
        for k, v in blocks[key].items():
            values[f"{key}_{k}"] = v
    return ManeuverResult(values=values, **common)


def figure_step(result: ManeuverResult):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 7), constrained_layout=True)
    axes = fig.subplots(3, 1, sharex=True)
    sol = result.solutions[-1] if result.solutions else None
    if sol is not None:
        for ax, sig, label in ((axes[0], "steer_rad", "road-wheel steer (rad)"),
                               (axes[1], "yaw_rate_radps", "yaw rate (rad/s)"),
                               (axes[2], "ay_mps2", "lateral acceleration (m/s$^2$)")):
            ax.plot(sol.t, sol[sig])
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
        t0 = result.values.get("t0_s")
        if t0 is not None:
            for ax, key in ((axes[1], "yaw_rate"), (axes[2], "lateral_acceleration")):
                b = result.values[key]
                ax.axvline(t0, color="k", lw=0.8, ls=":")
                if b["response_time_s"] is not None:
                    ax.axvline(t0 + b["response_time_s"], color="C1", lw=0.8, ls="--", label="90 % (response time)")
                if b["peak_response_time_s"] is not None:
                    ax.axvline(t0 + b["peak_response_time_s"], color="C2", lw=0.8, ls="--", label="peak")
                ax.legend(loc="lower right", fontsize=8)
    axes[2].set_xlabel("time (s)")
    fig.suptitle(f"ISO 7401 step: {result.vehicle}, {result.controller}")
    return fig


class _Step:
    """The step-input manoeuvre (ISO 7401 clause 10, common reading)."""

    NAME = "iso7401-step"
    DESCRIPTION = "ISO 7401 step steer: yaw-rate and lateral-acceleration response times, overshoot, steady gains"
    KEY = "yaw_rate_response_time_s"
    Options = StepOptions
    run = staticmethod(run_step)
    figure = staticmethod(figure_step)


NAME_STEP = _Step.NAME


# ---------------------------------------------------------------------------- frequency response
class FrequencyOptions(ManeuverOptions):
    speed_mps: float = Field(default=22.22, gt=0, le=MAX_SPEED_MPS,
                             description="test speed, m/s (80 km/h = 22.22 m/s); at most the gain schedule's 45 m/s")
    ay_mps2: float = Field(default=2.0, gt=0, le=20.0,
                           description="lateral acceleration amplitude at the low-frequency end, m/s^2 (sets the steer "
                                       "amplitude through the linear model)")
    f_min_Hz: float = Field(default=0.1, ge=0.02, le=5.0, description="lowest reported frequency, Hz")
    f_max_Hz: float = Field(default=3.0, gt=0.05, le=10.0, description="highest reported frequency, Hz")
    sweep_s: float = Field(default=180.0, ge=20.0, le=1200.0, description="duration of the logarithmic sweep, s")
    segment_s: float = Field(default=40.0, ge=5.0, le=600.0,
                             description="Welch segment length, s (frequency resolution 1/segment_s)")
    points: int = Field(default=40, ge=5, le=200, description="log-spaced frequencies reported")
    margin_octaves: float = Field(default=0.5, ge=0.0, le=2.0,
                                  description="the sweep extends this far beyond f_min_Hz and f_max_Hz, octaves")

    @model_validator(mode="after")
    def _ranges(self):
        if self.f_min_Hz >= self.f_max_Hz:
            raise ValueError(f"f_min_Hz = {self.f_min_Hz} Hz must be below f_max_Hz = {self.f_max_Hz} Hz")
        if self.segment_s * self.f_min_Hz < 2.0:
            raise ValueError(f"segment_s = {self.segment_s} s must hold two periods of f_min_Hz "
                             f"(at least {2.0 / self.f_min_Hz:g} s)")
        if self.sweep_s < 2.0 * self.segment_s:
            raise ValueError(f"sweep_s = {self.sweep_s} s must be at least two segments (2 segment_s = {2 * self.segment_s:g} s)")
        return self


#: Log interval of the sweep run (samples of the 1 kHz loop): 100 Hz, far above 3 Hz.
_LOG_EVERY = 10


def log_sweep(t, f_start_Hz: float, f_end_Hz: float, duration_s: float) -> np.ndarray:
    """Phase (rad) of a logarithmic sweep from ``f_start_Hz`` to ``f_end_Hz`` over
    ``duration_s``: f(t) = f_start k^(t/T), k = f_end/f_start, equal time per octave."""
    k = f_end_Hz / f_start_Hz
    return 2.0 * np.pi * f_start_Hz * duration_s / np.log(k) * (k ** (np.asarray(t) / duration_s) - 1.0)


def linear_frequency_response(lm: LinearModel, f_Hz) -> np.ndarray:
    """Complex H(j 2 pi f) of the linear model's outputs (beta, r, phi, ay) per rad of steer
    (input 0 of :meth:`LinearModel.state_space`); shape (len(f), 4)."""
    a, b, c, d = lm.state_space()
    out = []
    for f in np.atleast_1d(f_Hz):
        s = 2j * np.pi * f
        out.append(c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b[:, 0]) + d[:, 0])
    return np.array(out)


def frequency_response(t, u, ys: dict, f_report, segment_s: float):
    """H = S_uy / S_uu and coherence of each output in ``ys`` against the input ``u``
    (Welch, Hann window, half-overlapping segments of ``segment_s``), interpolated
    (complex spectra and coherence, linearly) at ``f_report``. Returns
    ({name: complex H}, {name: coherence})."""
    from scipy import signal

    fs = 1.0 / float(np.median(np.diff(t)))
    nper = int(round(segment_s * fs))
    u = np.asarray(u) - np.mean(u)
    f, suu = signal.welch(u, fs=fs, window="hann", nperseg=nper)
    h, coh = {}, {}
    for name, y in ys.items():
        y = np.asarray(y) - np.mean(y)
        _, suy = signal.csd(u, y, fs=fs, window="hann", nperseg=nper)
        _, c = signal.coherence(u, y, fs=fs, window="hann", nperseg=nper)
        num = np.interp(f_report, f, suy.real) + 1j * np.interp(f_report, f, suy.imag)
        h[name] = num / np.interp(f_report, f, suu)
        coh[name] = np.interp(f_report, f, c)
    return h, coh


def _phase_deg(h) -> np.ndarray:
    return np.degrees(np.unwrap(np.angle(h)))


def run_frequency(vehicle, controller, opts: FrequencyOptions) -> ManeuverResult:
    _check_reach(vehicle, opts.ay_mps2)
    lm = LinearModel.from_vehicle(vehicle, opts.speed_mps)
    amp = opts.ay_mps2 / (opts.speed_mps * lm.yaw_rate_per_delta)
    if abs(amp) >= 0.6:
        raise ManeuverError(f"ay_mps2 = {opts.ay_mps2:g} m/s^2 asks for a steer of {abs(amp):.3f} rad, beyond 0.6 rad")
    f0 = opts.f_min_Hz / 2.0 ** opts.margin_octaves
    f1 = opts.f_max_Hz * 2.0 ** opts.margin_octaves
    dt = min(0.01, 1.0 / (20.0 * f1))
    ts = np.arange(0.0, opts.sweep_s + dt / 2, dt)
    steer = amp * np.sin(log_sweep(ts, f0, f1, opts.sweep_s))
    sc = Scenario(name="ISO 7401 log sweep", kind="table", times_s=list(ONSET_S + ts), steer_rad=list(steer),
                  onset_s=ONSET_S, speed_mps=opts.speed_mps, duration_s=ONSET_S + opts.sweep_s)
    sol = Simulation(vehicle, controller, sc, log_every=_LOG_EVERY).solve()
    common = dict(maneuver=NAME_FREQUENCY, vehicle=vehicle.name, controller=_controller_name(controller),
                  passed=None, options=opts.model_dump(), solutions=[sol], labels=["log sweep"])
    base = {"steer_amplitude_rad": float(amp),
            "steering_wheel_amplitude_deg": math.degrees(amp * vehicle.steering.ratio),
            "speed_mps": opts.speed_mps}
    if not sol.stable:
        return ManeuverResult(values={**base, "stable": False, "cause": sol.cause, "t_loss_s": sol.t_loss_s,
                                      "phase_lag_1Hz_deg": None}, **common)
    m = sol.t >= ONSET_S
    f_rep = np.geomspace(opts.f_min_Hz, opts.f_max_Hz, opts.points)
    f_eval = np.append(f_rep, 1.0)  # the 1 Hz phase, whether or not 1 Hz is a reported point
    ys = {"yaw_rate": sol["yaw_rate_radps"][m], "ay": sol["ay_mps2"][m],
          "beta": sol["side_slip_rad"][m], "roll": sol["roll_rad"][m]}
    h, coh = frequency_response(sol.t[m], sol["steer_rad"][m], ys, f_eval, opts.segment_s)
    gain_r = np.abs(h["yaw_rate"][:-1])
    phase_r = _phase_deg(h["yaw_rate"])
    phase_ay = _phase_deg(h["ay"])
    steady = float(gain_r[0])
    k = int(np.argmax(gain_r))
    has_peak = 0 < k < len(gain_r) - 1
    lag_r = -float(phase_r[-1])
    h_lin = linear_frequency_response(lm, f_rep)[:, 1]
    values = {
        **base,
        "frequency_Hz": f_rep.tolist(),
        "yaw_rate_gain_per_s": gain_r.tolist(),
        "yaw_rate_phase_deg": phase_r[:-1].tolist(),
        "coherence": coh["yaw_rate"][:-1].tolist(),
        "lateral_acceleration_gain_mps2_per_rad": np.abs(h["ay"][:-1]).tolist(),
        "lateral_acceleration_phase_deg": phase_ay[:-1].tolist(),
        "lateral_acceleration_coherence": coh["ay"][:-1].tolist(),
        "side_slip_gain": np.abs(h["beta"][:-1]).tolist(),
        "roll_gain": np.abs(h["roll"][:-1]).tolist(),
        "steady_gain_per_s": steady,
        "lateral_acceleration_steady_gain_mps2_per_rad": float(np.abs(h["ay"][0])),
        "resonance_Hz": float(f_rep[k]) if has_peak else None,
        "resonance_peak_ratio": float(gain_r[k] / steady),
        "phase_lag_1Hz_deg": lag_r,
        "lateral_acceleration_phase_lag_1Hz_deg": -float(phase_ay[-1]),
        "linear_yaw_rate_gain_per_s": np.abs(h_lin).tolist(),
        "linear_yaw_rate_phase_deg": _phase_deg(h_lin).tolist(),
        "stable": True,
    }
    return ManeuverResult(values=values, **common)


def figure_frequency(result: ManeuverResult):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6), constrained_layout=True)
    ax_g, ax_p = fig.subplots(2, 1, sharex=True)
    v = result.values
    if v.get("stable"):
        f = np.asarray(v["frequency_Hz"])
        ax_g.semilogx(f, v["yaw_rate_gain_per_s"], "o-", ms=3, label="simulation (sweep, H = S_xy/S_xx)")
        ax_g.semilogx(f, v["linear_yaw_rate_gain_per_s"], "k--", label="linear model (state_space)")
        ax_p.semilogx(f, v["yaw_rate_phase_deg"], "o-", ms=3)
        ax_p.semilogx(f, v["linear_yaw_rate_phase_deg"], "k--")
        ax_g.legend(fontsize=8)
    ax_g.set_ylabel("yaw rate / steer (1/s)")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    for ax in (ax_g, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"ISO 7401 frequency response: {result.vehicle}, {result.controller}")
    return fig


class _Frequency:
    """The frequency-response manoeuvre (ISO 7401 random/continuous-sine inputs, by a swept sine)."""

    NAME = "iso7401-frequency"
    DESCRIPTION = "ISO 7401 frequency response (log sweep): yaw-rate, ay, side-slip and roll gains, resonance, 1 Hz phase lag"
    KEY = "phase_lag_1Hz_deg"
    Options = FrequencyOptions
    run = staticmethod(run_frequency)
    figure = staticmethod(figure_frequency)


NAME_FREQUENCY = _Frequency.NAME

MANEUVERS = (_Step, _Frequency)
