"""The side-slip estimators, run offline on logged runs of the paper's car (equal torque):
the sine steer sine-0.1 (up to 1.3 g: beyond the linear tyre) and a path-following lane
change (below 0.3 g: the linear range). The true measurement is rebuilt per sample from the
solution, passed through the sensors and the estimator, and beta compared with the truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evdiff.models.layout import (
    M_AY, M_BETA, M_DELTA, M_R, M_SOG, M_T, M_VX, M_VY, M_W1, N_MEAS)
from evdiff.sensing import sensors as S
from evdiff.sensing.estimators import kinematic
from evdiff.sensing.estimators.registry import estimator, names
from evdiff.sensing.offline import estimate_side_slip, true_measurements

TS = 1e-3


@pytest.fixture(scope="module")
def car():
    from evdiff.parameters.vehicle import load_vehicle

    return load_vehicle("fsae-ev")


@pytest.fixture(scope="module")
def runs():
    from evdiff.scenarios.scenario import Scenario
    from evdiff.simulation import Simulation

    lane = Scenario(driver="path-following", kind="step", amplitude_rad=0, onset_s=0, speed_mps=16.7,
                    duration_s=11, driver_settings={"path_x_m": [0, 40, 70, 100, 130, 200],
                                                    "path_y_m": [0, 0, 3.5, 3.5, 0, 0]})
    out = {}
    for name, sc in (("sine", "sine-0.1"), ("lane", lane)):
        sol = Simulation("fsae-ev", "equal-torque", sc).solve()
        assert sol.stable
        out[name] = true_measurements(sol)
    return out


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


# Bounds on RMS(beta error) / RMS(true beta), from what each estimator can know:
# - lane change (linear range): with ideal sensors every estimator within half the true beta's
#   RMS (the model-based ones are exact but for the Euler step and the unknown roll; the
#   kinematic one loses only what its leak takes from slow content); with automotive sensors
#   the model-based ones within the true RMS: ay's 0.1 m/s^2 bias alone is m/C_beta*0.1 ~ 40 % of it.
# - sine-0.1 (up to 1.3 g): only the EKF carries the tyre's saturation; it stays within 0.6.
BOUNDS = {("lane", "ideal"): {n: 0.5 for n in ("kinematic", "linear-kf", "ekf", "blend")},
          ("lane", "automotive"): {"linear-kf": 1.0, "ekf": 1.0, "blend": 1.0},
          ("sine", "ideal"): {"ekf": 0.6},
          ("sine", "automotive"): {"ekf": 0.6}}


@pytest.mark.parametrize("case", list(BOUNDS), ids=lambda c: "-".join(c))
def test_rms_beta_error_within_its_bound(runs, car, case):
    """Each estimator's RMS beta error is below its bound (see BOUNDS for the reasons)."""
    run, sensors = case
    rows = runs[run]
    true = _rms(rows[:, M_BETA])
    for name, bound in BOUNDS[case].items():
        mod = estimator(name)
        err = _rms(estimate_side_slip(rows, mod, mod.pack(car, TS), sensors) - rows[:, M_BETA])
        assert err < bound * true, (name, err, true)


def test_the_ekf_beats_the_linear_filter_beyond_the_linear_range(runs, car):
    """At 1.3 g the linear tyre overstates the forces: the Magic Formula EKF must be better
    than the linear Kalman filter by a clear margin (half)."""
    rows = runs["sine"]
    err = {n: _rms(estimate_side_slip(rows, estimator(n), estimator(n).pack(car, TS)) - rows[:, M_BETA])
           for n in ("ekf", "linear-kf")}
    assert err["ekf"] < 0.5 * err["linear-kf"], err


def test_kinematic_drift_grows_without_the_leak_and_is_bounded_with_it(runs, car):
    """With automotive biases vy drifts at b = b_ay - vx b_r: without the leak the error in
    the last second is several times that of the first and beyond half of b t / vx; with the
    1 s leak it stays below 1.5 tau b / vx, the leak's steady bound."""
    rows = runs["lane"]
    auto = S.load_sensors("automotive")
    vx = float(np.mean(rows[:, M_VX]))
    b = abs(auto.ay.bias - vx * auto.yaw_rate.bias)
    t_end = rows[-1, M_T]
    free = estimate_side_slip(rows, kinematic, kinematic.pack(car, TS, kinematic.Settings(leak_time_constant_s=0)),
                     "automotive") - rows[:, M_BETA]
    assert np.max(np.abs(free[-1000:])) > 3 * np.max(np.abs(free[:1000]))
    assert np.max(np.abs(free[-1000:])) > 0.5 * b * t_end / vx
    tau = 1.0
    leak = estimate_side_slip(rows, kinematic, kinematic.pack(car, TS, kinematic.Settings(leak_time_constant_s=tau)),
                     "automotive") - rows[:, M_BETA]
    assert np.max(np.abs(leak)) < 1.5 * tau * b / vx


def test_without_bias_the_kinematic_integration_is_exact(runs, car):
    """With ideal sensors and no leak the integration of ay - r vx reproduces beta (ay is
    the body-frame acceleration, so only the Euler step and the wheel-speed vx differ)."""
    rows = runs["sine"]
    err = estimate_side_slip(rows, kinematic, kinematic.pack(car, TS, kinematic.Settings(leak_time_constant_s=0))) \
        - rows[:, M_BETA]
    assert _rms(err) < 0.15 * _rms(rows[:, M_BETA])


def _mirror(rows):
    m = rows.copy()
    for r in (M_VY, M_BETA, M_R, M_DELTA, M_AY):
        m[:, r] = -rows[:, r]
    m[:, M_W1], m[:, M_W1 + 1] = rows[:, M_W1 + 1], rows[:, M_W1]
    m[:, M_W1 + 2], m[:, M_W1 + 3] = rows[:, M_W1 + 3], rows[:, M_W1 + 2]
    return m


@pytest.mark.parametrize("name", names())
def test_every_estimator_is_mirror_symmetric(runs, car, name):
    """The mirrored run (left and right swapped) gives the negated estimate: to rounding
    (1e-9 rad, a millionth of the run's peak beta; the EKF's forward-difference Jacobians
    are not exactly odd, which leaves ~1e-11)."""
    rows = runs["lane"]
    mod = estimator(name)
    ep = mod.pack(car, TS)
    a = estimate_side_slip(rows, mod, ep)
    b = estimate_side_slip(_mirror(rows), mod, ep)
    assert np.allclose(b, -a, rtol=0, atol=1e-9), float(np.max(np.abs(b + a)))


def test_unknown_estimator_name_is_refused():
    """A typo gets the list of names."""
    with pytest.raises(ValueError, match="unknown estimator 'kalman'.*kinematic, linear-kf, ekf, blend"):
        estimator("kalman")
    assert names() == ("kinematic", "linear-kf", "ekf", "blend")


def test_an_estimator_overwrites_only_beta_vy_vx(car):
    """The sensed rows a controller reads are not changed by the estimator."""
    for name in names():
        mod = estimator(name)
        ep = mod.pack(car, TS)
        es = mod.initial_state(ep, 15.0)
        m = np.zeros(N_MEAS)
        m[M_VX], m[M_W1:M_W1 + 4], m[M_SOG], m[M_R], m[M_AY], m[M_DELTA] = 15.0, 15.0 / 0.218, 15.0, 0.1, 1.5, 0.02
        before = m.copy()
        mod.estimate(ep, es, m)
        changed = {i for i in range(N_MEAS) if m[i] != before[i]}
        assert changed <= {M_BETA, M_VY, M_VX} and math.isfinite(m[M_BETA]), (name, changed)
