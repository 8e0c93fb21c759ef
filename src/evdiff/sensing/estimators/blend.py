"""Blend of the kinematic channel and the linear Kalman filter, weighted by |ay|
(docs/sensing.md section 3.4)::

    w      = clip((|ay| - ay_lo) / (ay_hi - ay_lo), 0, 1)
    beta   = (1 - w) beta_model + w beta_kin

The model (the linear Kalman filter of :mod:`linear_kf`) is right where the tyres are
linear, at low |ay|, and wrong beyond; the kinematic channel needs no tyre data and is
right in fast, hard manoeuvres, but drifts. Its drift is removed by leaking it towards the
model's estimate (not towards zero): dvy_kin/dt = ay - r vx - (vy_kin - vx tan beta_model) / tau,
so when |ay| rises the kinematic channel starts from where the model was.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from evdiff._jit import njit
from evdiff._plausible import CheckedModel, plausible
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import M_AY, M_BETA, M_VX, M_VY
from evdiff.sensing.estimators import kinematic, linear_kf
from evdiff.sensing.estimators.kinematic import SP_VMIN, SPEED, speed, speed_values

NAME = "blend"


class Settings(CheckedModel):
    """The blend estimator's settings (finite, within their physical bounds). Plausible: |ay| thresholds up to 50 m/s^2 (5 g, past any tyre's grip), a leak of
    0.01 to 100 s, a minimum speed of 0.1 to 20 m/s."""

    ay_low_mps2: float = Field(default=4.0, ge=0, json_schema_extra=plausible(0.0, 50.0), description="below this |ay| the model alone: about 0.3 of "
                               "the car's ~14 m/s^2 grip, where its tyres are still close to linear")
    ay_high_mps2: float = Field(default=8.0, gt=0, json_schema_extra=plausible(0.1, 50.0), description="above this |ay| the kinematic channel alone: "
                                "about 0.6 of the grip, where the linear tyre overstates the force by >10 %")
    leak_time_constant_s: float = Field(default=0.5, gt=0, json_schema_extra=plausible(0.01, 100.0), description="tau of the kinematic channel's leak "
                                        "towards the model: short enough to bound drift between hard phases, "
                                        "long enough (> a lane change's ~0.5 s of peak |ay|) to carry them")
    min_speed_mps: float = Field(default=2.0, gt=0, json_schema_extra=plausible(0.1, 20.0), description="below this beta is held at 0")
    speed_source: Literal["wheels", "gnss"] = Field(default="wheels", description="as the kinematic estimator")
    model: linear_kf.Settings = Field(default_factory=linear_kf.Settings,
                                      description="the linear Kalman filter's settings")

    @model_validator(mode="after")
    def _order(self):
        if self.ay_high_mps2 <= self.ay_low_mps2:
            raise ValueError(f"ay_high_mps2 ({self.ay_high_mps2}) must be above ay_low_mps2 ({self.ay_low_mps2})")
        return self


OWN = Layout("blend", [Row("ay_low_mps2", "m/s^2", "model alone below"),
                       Row("ay_high_mps2", "m/s^2", "kinematic alone above")])
B_LO, B_HI = OWN["ay_low_mps2"], OWN["ay_high_mps2"]
LKF_OWN = Layout("linear kf", linear_kf.OWN.rows, Table("schedule_n", linear_kf.COLUMNS))
PARAMS = Layout.join("blend parameters", [("blend", OWN), ("speed", SPEED), ("kinematic", kinematic.OWN),
                                          ("linear_kf", LKF_OWN)])
P_OWN, P_SPEED, P_KIN, P_LKF = (PARAMS.offset(b) for b in ("blend", "speed", "kinematic", "linear_kf"))
STATE = Layout.join("blend state", [("kinematic", kinematic.STATE), ("linear_kf", linear_kf.STATE)])
K_KIN, K_LKF = STATE.offset("kinematic"), STATE.offset("linear_kf")


def pack(vehicle, ts: float, settings: Settings | None = None) -> np.ndarray:
    s = settings or Settings()
    values = {"blend.ay_low_mps2": s.ay_low_mps2, "blend.ay_high_mps2": s.ay_high_mps2,
              "kinematic.leak_time_constant_s": s.leak_time_constant_s}
    values.update({f"speed.{k}": v for k, v in speed_values(vehicle, ts, s.speed_source, s.min_speed_mps).items()})
    values.update({f"linear_kf.{k}": v for k, v in linear_kf.own_values(s.model).items()})
    values["linear_kf.schedule_at"] = PARAMS.size
    return PARAMS.pack(values, linear_kf.schedule(vehicle))


def initial_state(ep: np.ndarray, vx0: float) -> np.ndarray:
    values = {f"kinematic.{k}": v for k, v in {"vx_mps": vx0, "vy_mps": 0.0}.items()}
    values.update({f"linear_kf.{k}": v for k, v in linear_kf.initial_values(vx0).items()})
    return STATE.pack(values)


@njit
def estimate(ep, es, meas):
    """Blended estimate of beta, vy, vx, written over the measurement's rows."""
    vx_prev = es[K_KIN + kinematic.K_VX]
    vy_prev = vx_prev * math.tan(es[K_LKF + linear_kf.K_B])
    vx = speed(ep, P_SPEED, meas, vy_prev)
    es[K_LKF + linear_kf.K_VX] = vx
    b_model = linear_kf.filter_step(ep, P_SPEED, P_LKF, es, K_LKF, meas, vx)
    vy_kin = kinematic.channel(ep, P_SPEED, P_KIN, es, K_KIN, meas, vx, vx * math.tan(b_model))
    if vx < ep[P_SPEED + SP_VMIN]:
        meas[M_VX], meas[M_VY], meas[M_BETA] = vx, 0.0, 0.0
        return
    b_kin = math.atan(vy_kin / vx)
    lo, hi = ep[P_OWN + B_LO], ep[P_OWN + B_HI]
    w = min(max((abs(meas[M_AY]) - lo) / (hi - lo), 0.0), 1.0)
    b = (1.0 - w) * b_model + w * b_kin
    meas[M_VX] = vx
    meas[M_VY] = vx * math.tan(b)
    meas[M_BETA] = b
