"""Kinematic side-slip estimator: vx from the wheel speeds (or the GNSS), vy by integrating
the body-frame kinematics, with a leak that bounds the drift (docs/sensing.md section 3.1)::

    dvy/dt = ay - r vx - vy / tau          beta = atan(vy / vx)

ay and r are the sensed lateral acceleration and yaw rate. Without the leak (tau = 0 here
means none) any accelerometer bias b_ay and gyro bias b_r make vy drift at
(b_ay - vx b_r) per second; with it the error settles at tau (b_ay - vx b_r). The leak
pulls towards zero: it never fights a side-slip controller (whose goal is beta = 0) and
needs no tyre data. This module also holds the speed block every estimator shares.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from evdiff._jit import njit
from evdiff._plausible import CheckedModel, plausible
from evdiff.layout import Layout, Row
from evdiff.models.layout import M_AY, M_BETA, M_DELTA, M_R, M_SOG, M_VX, M_VY, M_W1

NAME = "kinematic"


class Settings(CheckedModel):
    """The kinematic estimator's settings (finite, within their physical bounds). Plausible: a leak of up to 100 s (0: none), a minimum speed of 0.1 to 20 m/s (above 20 m/s the
    estimator would be off in the paper's 15 m/s tests)."""

    speed_source: Literal["wheels", "gnss"] = Field(
        default="wheels", description="where vx comes from: the wheels (undriven axle's mean, else the slowest "
        "wheel) or the GNSS speed over ground (10 Hz and late, but free of wheel slip; falls back to the "
        "wheels when the car has none)")
    leak_time_constant_s: float = Field(
        default=1.0, ge=0, json_schema_extra=plausible(0.0, 100.0), description="tau of the leak towards vy = 0 (0: none, pure integration). 1 s keeps "
        "93 % or more of the amplitude of side-slip swings faster than 0.4 Hz (a lane change, the sine "
        "steer) and bounds a bias's error at tau (b_ay - vx b_r)")
    min_speed_mps: float = Field(
        default=2.0, gt=0, json_schema_extra=plausible(0.1, 20.0), description="below this the side slip is undefined: the estimate is held at 0")


# --- the speed block (shared) ------------------------------------------------------------------------
SPEED_SOURCES = ("front", "rear", "slowest", "gnss")
SPEED = Layout("estimator speed source", [
    Row("sample_time_s", "s", "controller sample time ts"),
    Row("wheel_radius_m", "m", "rolling radius R"),
    Row("lf_m", "m", "CG to front axle (the front wheels' lateral velocity term)"),
    Row("speed_source", "choice", "0: mean of the (undriven) front wheels, 1: of the rear, 2: slowest wheel, 3: GNSS"),
    Row("min_speed_mps", "m/s", "below this beta is held at 0"),
])
SP_TS, SP_RW, SP_LF, SP_SRC, SP_VMIN = (SPEED[r.name] for r in SPEED)


def speed_values(vehicle, ts: float, source: str, min_speed: float) -> dict[str, float]:
    """The speed block's values: the undriven axle's wheels if the car has one (the front
    wheels of a rear-driven car), else the slowest wheel."""
    if not (math.isfinite(ts) and ts > 0):
        raise ValueError(f"estimator: the controller sample time ts must be > 0 s, got {ts!r}")
    driven = set(vehicle.powertrain.driven_wheels())
    if source == "gnss":
        mode = 3
    elif not driven & {"fl", "fr"}:
        mode = 0
    elif not driven & {"rl", "rr"}:
        mode = 1
    else:
        mode = 2
    return {"sample_time_s": ts, "wheel_radius_m": vehicle.wheels.radius_m, "lf_m": vehicle.chassis.lf_m,
            "speed_source": float(mode), "min_speed_mps": min_speed}


@njit(inline="always")
def wheel_vx(ep, pb, meas, vy, mode):
    """vx from the wheels. Front wheels: each rolls along its heading at
    (vx - y r) cos d + (vy + lf r) sin d = R w; the mean of the two cancels the y r terms."""
    rw = ep[pb + SP_RW]
    if mode == 0:
        d = meas[M_DELTA]
        w = 0.5 * (meas[M_W1] + meas[M_W1 + 1])
        return (rw * w - (vy + ep[pb + SP_LF] * meas[M_R]) * math.sin(d)) / math.cos(d)
    if mode == 1:
        return 0.5 * rw * (meas[M_W1 + 2] + meas[M_W1 + 3])
    return rw * min(min(meas[M_W1], meas[M_W1 + 1]), min(meas[M_W1 + 2], meas[M_W1 + 3]))


@njit(inline="always")
def speed(ep, pb, meas, vy):
    """The estimated vx (m/s) of the speed block at ``pb``; ``vy`` the last lateral
    velocity estimate. GNSS: vx = sqrt(sog^2 - vy^2), the wheels while it reads NaN."""
    mode = int(ep[pb + SP_SRC])
    if mode == 3:
        sog = meas[M_SOG]
        if sog == sog:
            return math.sqrt(max(sog * sog - vy * vy, 0.0))
        mode = 0
    return wheel_vx(ep, pb, meas, vy, mode)


# --- the kinematic channel ----------------------------------------------------------------------------
OWN = Layout("kinematic estimator", [
    Row("leak_time_constant_s", "s", "tau of the leak; 0: none"),
])
PARAMS = Layout.join("kinematic estimator parameters", [("speed", SPEED), ("kinematic", OWN)])
P_SPEED, P_OWN = PARAMS.offset("speed"), PARAMS.offset("kinematic")
TAU = OWN["leak_time_constant_s"]
STATE = Layout("kinematic estimator state", [
    Row("vx_mps", "m/s", "estimated vx"),
    Row("vy_mps", "m/s", "integrated vy"),
])
K_VX, K_VY = STATE["vx_mps"], STATE["vy_mps"]


def own_values(settings: Settings) -> dict[str, float]:
    return {"leak_time_constant_s": settings.leak_time_constant_s}


def pack(vehicle, ts: float, settings: Settings | None = None) -> np.ndarray:
    s = settings or Settings()
    values = {f"speed.{k}": v for k, v in speed_values(vehicle, ts, s.speed_source, s.min_speed_mps).items()}
    values.update({f"kinematic.{k}": v for k, v in own_values(s).items()})
    return PARAMS.pack(values)


def initial_state(ep: np.ndarray, vx0: float) -> np.ndarray:
    return STATE.pack({"vx_mps": vx0, "vy_mps": 0.0})


@njit(inline="always")
def channel(ep, ps, po, es, ks, meas, vx, vy_target):
    """One step of the kinematic channel (speed block at ``ps``, own rows at ``po``, state
    at ``ks``) with vx given: vy leaks towards ``vy_target``. Returns vy."""
    ts = ep[ps + SP_TS]
    vy = es[ks + K_VY] + ts * (meas[M_AY] - meas[M_R] * vx)
    tau = ep[po + TAU]
    if tau > 0.0:
        a = ts / tau
        vy = (vy + a * vy_target) / (1.0 + a)  # implicit: stable for any tau
    if vx < ep[ps + SP_VMIN]:
        vy = 0.0
    es[ks + K_VY] = vy
    es[ks + K_VX] = vx
    return vy


@njit
def estimate(ep, es, meas):
    """Kinematic estimate of beta, vy, vx, written over the measurement's rows."""
    vx = speed(ep, P_SPEED, meas, es[K_VY])
    vy = channel(ep, P_SPEED, P_OWN, es, 0, meas, vx, 0.0)
    meas[M_VX] = vx
    meas[M_VY] = vy
    meas[M_BETA] = math.atan(vy / vx) if vx >= ep[P_SPEED + SP_VMIN] else 0.0
