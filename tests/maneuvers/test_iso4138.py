"""ISO 4138 steady-state circular driving (docs/maneuvers/iso4138.md): the quasi-steady
ramps against the linear model, the kinematic (Ackermann) steer, the curve's sampling and
bad options. Runs end at ay = 2.5 m/s^2 (the linear range is fitted up to 2 m/s^2)."""

import json
import math

import numpy as np
import pytest

from evdiff.errors import ManeuverError
from evdiff.maneuvers import run_maneuver
from evdiff.maneuvers.iso4138 import RAD_PER_MPS2_TO_DEG_PER_G, SKIDPAD_RADIUS_M
from evdiff.models.linear import LinearModel
from evdiff.parameters.vehicle import load_vehicle

AY_STOP = 2.5
#: K_us tolerance against the linear model, deg/g. 0.05 deg/g is 0.9 mrad of steer per g:
#: at 20 m/s 2 % of the whole steer per ay (l/v^2 + K_us), at R = 40 m 0.1 % of l/R per g.
#: The linear model leaves out the load transfer's (quadratic) effect on the cornering
#: stiffnesses, the rear drive force's combined slip and the Ackermann geometry; these move
#: the measured K_us by ~0.025 deg/g on both cars below. A unit slip (rad, per m/s^2), a sign
#: or a wrong l/R term is off by far more.
K_TOL_DEG_PER_G = 0.05
#: The front-heavy car differs from the baseline only in its mass centre: the offset of the
#: previous comment is common to both, so the change of K_us between them must match the
#: linear model's change (0.168 deg/g) much closer.
DK_TOL_DEG_PER_G = 0.01


def _cars():
    base = load_vehicle("fsae-ev")
    front = base.replace(**{"chassis.lf_m": 0.62, "chassis.lr_m": 0.93})  # same wheelbase, 60 % on the front
    return base, front


@pytest.fixture(scope="module")
def runs():
    base, front = _cars()
    out = {}
    for label, car in (("base", base), ("front", front)):
        for method in ("constant-speed", "constant-radius"):
            out[label, method] = (car, run_maneuver("iso4138", car, "equal-torque", method=method,
                                                    ay_stop_mps2=AY_STOP))
    return out


def _k_lin(car, speed_mps):
    return LinearModel.from_vehicle(car, speed_mps).understeer_gradient * RAD_PER_MPS2_TO_DEG_PER_G


@pytest.mark.parametrize("method", ["constant-speed", "constant-radius"])
def test_understeer_gradient_matches_linear_model(runs, method):
    """In the linear range the quasi-steady ramp's K_us = d(delta)/d(ay) - d(l/R)/d(ay)
    is the linear model's (rad per m/s^2, converted to deg/g), at the same speed for
    constant speed and at the run's mid-range speed for constant radius (the model's K_us
    does not depend on speed here); and it follows a change of the mass centre as the
    linear model does. Fails on a unit, sign or l/R error in the fit or the conversion."""
    ks = {}
    for label in ("base", "front"):
        car, res = runs[label, method]
        v = res.values["speed_mps"] or math.sqrt(1.0 * res.values["radius_m"])
        k, k_lin = res.values["understeer_gradient_deg_per_g"], _k_lin(car, v)
        assert k is not None
        assert abs(k - k_lin) < K_TOL_DEG_PER_G, (label, k, k_lin)
        assert res.values["linear_model"]["understeer_gradient_deg_per_g"] == pytest.approx(k_lin, abs=1e-9)
        ks[label] = (k, k_lin)
    dk, dk_lin = ks["front"][0] - ks["base"][0], ks["front"][1] - ks["base"][1]
    assert dk_lin > 0.1  # the test's premise: the front-heavy car understeers clearly more
    assert abs(dk - dk_lin) < DK_TOL_DEG_PER_G, (dk, dk_lin)


@pytest.mark.parametrize("label", ["base", "front"])
def test_constant_radius_low_ay_steer_is_ackermann(runs, label):
    """At the lowest lateral acceleration of a constant-radius run the steer is the
    kinematic (Ackermann) steer atan(l/R): the K_us ay term is < 0.001 deg there and the
    driver's offset from the circle ~0.3 % of R, so 1 % holds; a wrong radius, wheelbase,
    path or steer sign does not."""
    car, res = runs[label, "constant-radius"]
    c = res.values["curve"]
    assert c["ay_mps2"][0] < 0.5
    ackermann = math.atan(car.wheelbase_m / res.values["radius_m"])
    assert c["steer_rad"][0] == pytest.approx(ackermann, rel=0.01)


@pytest.mark.parametrize("method", ["constant-speed", "constant-radius"])
def test_curve_sampled_in_steps_of_at_most_half_a_mps2(runs, method):
    """ISO 4138 takes data at lateral-acceleration increments of at most 0.5 m/s^2: the
    curve starts within 0.5 m/s^2 of straight running (constant speed) or of the run's
    lowest ay (constant radius), its steps are positive and <= 0.5 m/s^2, and it reaches
    the ramp's end (within a step) without a gap."""
    _, res = runs["base", method]
    ay = np.asarray(res.values["curve"]["ay_mps2"])
    assert ay.size >= 5
    steps = np.diff(ay)
    assert np.all(steps > 0) and np.all(steps <= 0.5), steps
    if method == "constant-speed":
        assert ay[0] <= 0.5
    assert ay[-1] >= AY_STOP - 0.5
    for key in ("steer_rad", "side_slip_rad", "roll_rad"):
        assert len(res.values["curve"][key]) == ay.size


@pytest.mark.parametrize("method", ["constant-speed", "constant-radius"])
def test_roll_and_side_slip_gradients_follow_linear_model(runs, method):
    """Below 2 m/s^2 the roll gradient d(phi)/d(ay) of the binned curve is the linear
    model's within 3 % (roll follows ay through the roll stiffness, which the model has
    exactly; the ramp's lag shifts the curve by ~0.02 m/s^2, which a gradient ignores).
    At constant speed the side-slip gradient d(beta)/d(ay) is the model's within 3 %; at
    constant radius (speed varies along the curve) the side slip itself is, point by point
    (it is dominated by the kinematic l_r/R)."""
    _, res = runs["base", method]
    c, lin = res.values["curve"], res.values["linear_model"]
    ay = np.asarray(c["ay_mps2"])
    m = (ay > 0.4) & (ay <= 2.0)
    assert np.count_nonzero(m) >= 5

    def slope(y):
        return np.polyfit(ay[m], np.asarray(y)[m], 1)[0]

    assert slope(c["roll_rad"]) == pytest.approx(slope(lin["roll_rad"]), rel=0.03)
    if method == "constant-radius":
        np.testing.assert_allclose(np.asarray(c["side_slip_rad"])[m], np.asarray(lin["side_slip_rad"])[m], rtol=0.03)
    else:
        assert slope(c["side_slip_rad"]) == pytest.approx(slope(lin["side_slip_rad"]), rel=0.03)


def test_result_is_json_and_says_how_it_ended(runs):
    """The result is plain JSON with the keys of the docs page; passed is None (ISO 4138 has
    no pass/fail) and a run cut at ay_stop_mps2 ended stable, saying so; the largest ay held
    is within a bin of ay_stop."""
    _, res = runs["base", "constant-radius"]
    data = json.loads(json.dumps(res.to_json()))
    for key in ("understeer_gradient_deg_per_g", "ay_max_mps2", "curve", "method", "stable", "end_cause"):
        assert key in data
    assert data["passed"] is None and data["method"] == "constant-radius"
    assert data["stable"] is True and "ay_stop" in data["end_cause"]
    assert AY_STOP - 0.5 <= data["ay_max_mps2"] <= AY_STOP + 0.1
    fig = res.figure()
    assert len(fig.axes) == 3 and all("(m/s²)" in ax.get_xlabel() and "(deg)" in ax.get_ylabel() for ax in fig.axes)


@pytest.mark.parametrize("options, words", [
    ({"radius_m": 0.0}, ["radius_m", "5"]),
    ({"radius_m": -40.0}, ["radius_m", "5"]),
    ({"radius_m": 5000.0}, ["radius_m", "1000"]),
    ({"radius_m": 5.5}, ["radius_m", "6.20"]),  # >= 5 m but below 4 wheelbases of this car
    ({"speed_mps": 0.0, "method": "constant-speed"}, ["speed_mps", "0"]),
    ({"speed_mps": -5.0, "method": "constant-speed"}, ["speed_mps", "0"]),
    ({"method": "constant-steer"}, ["method", "constant-radius", "constant-speed"]),
    ({"skidpad": True, "radius_m": 40.0}, ["skidpad", "radius_m"]),
])
def test_bad_input_is_one_clear_error(options, words):
    """A radius <= 0, outside 5-1000 m or below 4 wheelbases (l/R > 0.25 rad), a speed
    <= 0, an unknown method or skidpad with another radius: one ManeuverError naming the
    option and its bound, before anything is simulated."""
    with pytest.raises(ManeuverError) as err:
        run_maneuver("iso4138", "fsae-ev", "equal-torque", **options)
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg




def test_skidpad_option_sets_the_radius_it_runs():
    """skidpad=true runs (and records in the options) R = 9.125 m, whatever form the CLI's
    string gives; a conflicting radius_m or method is refused (see the bad-input test)."""
    from evdiff.maneuvers.registry import options

    for flag in (True, "true", "yes"):
        o = options("iso4138", skidpad=flag)
        assert o.radius_m == pytest.approx(SKIDPAD_RADIUS_M)
        assert options("iso4138", **o.model_dump()).radius_m == o.radius_m  # the recorded options re-validate
    with pytest.raises(ManeuverError, match="skidpad"):
        options("iso4138", skidpad=True, method="constant-speed")
