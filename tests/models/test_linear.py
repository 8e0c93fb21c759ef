"""The linear roll model (evdiff.models.linear): docs/linear-model.md section 6 reproduced, the
3x3 steady state against the Z formulas (E17, E31), the section-4 structure result, a
cross-check against CommonRoad's single-track model, and sign checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evdiff.errors import EvdiffInputError
from evdiff.models.linear import DEFAULT_SCHEDULE_SPEEDS, LinearModel, gain_schedule, speed_sweep
from evdiff.parameters.vehicle import load_vehicle

DEG = math.pi / 180

# docs/linear-model.md section 6, case A: roll centres at ground (lever = h), R = 0.26 m,
# assumed per-tyre cornering stiffness 30 / 35 kN/rad, no camber, roll steer or gravity term.
CASE_A = dict(
    mass_kg=318.0, yaw_inertia_kgm2=250.0, roll_inertia_kgm2=18.43, lf_m=0.785, lr_m=0.765,
    track_front_m=1.2, track_rear_m=1.153, cornering_stiffness_front=30e3,
    cornering_stiffness_rear=35e3, lever_arm_front_m=0.28, lever_arm_rear_m=0.28,
    roll_stiffness_Nm_per_rad=51500.0, roll_damping_Nms_per_rad=6669.0, wheel_radius_m=0.26,
    speed_mps=15.0,
)
# case B: the sprung weight's roll moment, m_s = 258 kg at h_s = h = 0.28 m
GRAVITY_B = 258.0 * 9.81 * 0.28


def case(**changes) -> LinearModel:
    return LinearModel.from_parameters(**{**CASE_A, **changes})


def rel(a, b):
    return abs(a - b) / abs(b)


@pytest.fixture(scope="module")
def fsae():
    return load_vehicle("fsae-ev")


# ---------------------------------------------------------------- docs/linear-model.md section 6
@pytest.mark.parametrize("name, value", [
    ("C_r", 430.0), ("C_beta", -130000.0), ("C_delta", 60000.0),
    ("D_r", -5196.0), ("D_beta", 6450.0), ("D_delta", 47100.0),
    ("E_r", 120.4), ("E_beta", -36400.0), ("E_delta", 16800.0), ("E_phi", -51500.0), ("E_p", -6669.0),
])
def test_case_a_coefficients(name, value):
    assert rel(case().coefficients[name], value) < 1e-3


def test_case_a_zero_coefficients():
    k = case().coefficients
    assert k["C_p"] == 0 and k["D_p"] == 0 and k["C_phi"] == 0 and k["D_phi"] == 0
    assert set(k) == {f"{r}_{c}" for r in "CDE" for c in ("r", "p", "beta", "phi", "delta")}


def test_case_a_z_coefficients():
    expected = (-3.6229e13, -5.5282e12, 1.2885e8, -3.3527e14, -3.8597e9, -8.6948e12, -1.0010e8)
    for i, (z, e) in enumerate(zip(case().Z, expected)):
        assert rel(z, e) < 1e-3, f"Z{i} = {z:.5g}, docs/linear-model.md: {e:.5g}"


def test_case_a_gains():
    lin = case()
    ss = lin.steady_state(1.0)
    assert rel(lin.yaw_rate_per_delta, 9.2542) < 1e-3
    assert rel(ss["yaw_rate_radps"], 9.2542) < 1e-3
    assert rel(lin.neutral_yaw_rate_per_delta, 9.6774) < 1e-3
    assert rel(lin.beta_per_delta, 0.15259) < 1e-3
    assert rel(ss["side_slip_rad"], 0.15259) < 1e-3
    assert rel(lin.roll_per_delta, 0.2400) < 1e-3
    assert rel(lin.beta_per_dFx, -3.557e-6) < 1e-3
    assert rel(lin.yaw_rate_per_dFx, 1.065e-4) < 1e-3
    assert rel(lin.dT_star_per_delta, 11155.0) < 1e-3
    assert rel(lin.dT_star_per_delta * DEG, 194.7) < 1e-3
    # K_I = Z0 R / (Z2 ts) with ts = 1 ms
    assert rel(lin.side_slip_gain / 1e-3, -7.31e7) < 1e-3
    # "mildly understeering, K_us = 0.18 deg/g" (two digits given)
    assert lin.understeer_gradient * 9.81 / DEG == pytest.approx(0.18, abs=0.005)
    # roll gradient m h / k = 0.97 deg/g: phi/ay with ay = vx r
    assert lin.roll_per_delta / (lin.speed_mps * lin.yaw_rate_per_delta) * 9.81 / DEG == pytest.approx(0.97, abs=0.005)


def test_case_a_beta_zero_and_yaw_rate_feedforward():
    lin = case()
    z0, z1, z2, z3, z4 = lin.Z[:5]
    # with the feed-forward dT*, beta = 0 and r/delta = 13.82 1/s (143 % of vx/l)
    held = lin.steady_state(1.0, dFx=lin.dT_star_per_delta / lin.wheel_radius_m)
    assert abs(held["side_slip_rad"]) < 1e-12
    assert rel(held["yaw_rate_radps"], 13.82) < 1e-3
    assert held["yaw_rate_radps"] / lin.neutral_yaw_rate_per_delta == pytest.approx(1.43, abs=0.005)
    # yaw-rate version: dT = R (Z0 vx/l - Z3)/Z4 = 1033 N m/rad, beta then 0.138 delta
    dT_r = lin.wheel_radius_m * (z0 * lin.neutral_yaw_rate_per_delta - z3) / z4
    assert rel(dT_r, 1033.0) < 1e-3
    assert rel(dT_r * DEG, 18.0) < 2e-3
    ss = lin.steady_state(1.0, dFx=dT_r / lin.wheel_radius_m)
    assert rel(ss["yaw_rate_radps"], lin.neutral_yaw_rate_per_delta) < 1e-12
    assert ss["side_slip_rad"] == pytest.approx(0.138, abs=5e-4)


def test_case_b_gravity_changes_only_roll():
    a, b = case(), case(gravity_roll_stiffness_Nm_per_rad=GRAVITY_B)
    assert rel(b.yaw_rate_per_delta, a.yaw_rate_per_delta) < 1e-12
    assert rel(b.beta_per_delta, a.beta_per_delta) < 1e-12
    assert b.roll_per_delta / a.roll_per_delta - 1 == pytest.approx(0.014, abs=5e-4)


def test_case_c_camber_and_roll_steer():
    # docs/linear-model.md's numbers for C (9.062, 0.1464, 183.0) come out with case B's gravity
    # term included: the variants of its script were cumulative. Without the gravity term
    # they are 9.0646, 0.14644, 183.20 N m/deg.
    lin = case(camber_thrust_front=1500.0, camber_thrust_rear=1500.0, roll_steer_front=-0.05,
               roll_steer_rear=0.03, gravity_roll_stiffness_Nm_per_rad=GRAVITY_B)
    assert rel(lin.yaw_rate_per_delta, 9.062) < 1e-3
    assert rel(lin.beta_per_delta, 0.1464) < 1e-3
    assert rel(lin.dT_star_per_delta * DEG, 183.0) < 1e-3
    no_grav = case(camber_thrust_front=1500.0, camber_thrust_rear=1500.0, roll_steer_front=-0.05,
                   roll_steer_rear=0.03)
    assert rel(no_grav.yaw_rate_per_delta, 9.0646) < 1e-4
    assert rel(no_grav.dT_star_per_delta * DEG, 183.20) < 1e-4


@pytest.mark.parametrize("cf, cr, r_delta, b_delta, dt_deg", [
    (20e3, 40e3, 7.576, 0.1576, 291.8),   # D
    (40e3, 30e3, 10.81, 0.1161, 106.6),   # E (oversteer)
])
def test_cases_d_e_stiffness_split(cf, cr, r_delta, b_delta, dt_deg):
    lin = case(cornering_stiffness_front=cf, cornering_stiffness_rear=cr)
    assert rel(lin.yaw_rate_per_delta, r_delta) < 1e-3
    assert rel(lin.beta_per_delta, b_delta) < 1e-3
    assert rel(lin.dT_star_per_delta * DEG, dt_deg) < 1e-3


@pytest.mark.parametrize("vx, r_delta, vx_l, b_delta, dt, gain", [
    (5, 3.210, 3.226, 0.454, 1384774, -3.05e6),
    (10, 6.323, 6.452, 0.338, 61954, -1.83e5),
    (15, 9.254, 9.677, 0.153, 11155, -7.31e4),
    (20, 11.93, 12.90, -0.093, -3776, -4.08e4),
    (25, 14.31, 16.13, -0.385, -10275, -2.67e4),
    (30, 16.36, 19.35, -0.712, -13703, -1.92e4),
])
def test_case_a_speed_table(vx, r_delta, vx_l, b_delta, dt, gain):
    lin = case(speed_mps=vx)
    # the table gives 3-4 digits: compare to half a unit of its last digit
    assert lin.yaw_rate_per_delta == pytest.approx(r_delta, abs=0.0051 if r_delta < 10 else 0.051)
    assert lin.neutral_yaw_rate_per_delta == pytest.approx(vx_l, abs=0.0051 if vx_l < 10 else 0.051)
    assert lin.beta_per_delta == pytest.approx(b_delta, abs=0.00051)
    assert rel(lin.dT_star_per_delta, dt) < 1e-3
    assert rel(lin.side_slip_gain, gain) < 1e-2  # given to 3 digits


# ---------------------------------------------------------------- steady state vs Z
@pytest.mark.parametrize("vx", [5.0, 10.0, 15.0, 22.5, 30.0, 40.0])
def test_solve_equals_z_formulas_fsae(fsae, vx):
    lin = LinearModel.from_vehicle(fsae, vx)
    assert lin.coefficients["C_phi"] != 0  # camber thrust on: the general case
    for delta, dfx in [(1.0, 0.0), (0.0, 1.0), (0.05, 300.0)]:
        ss = lin.steady_state(delta, dfx)
        z = lin.Z
        assert rel(ss["side_slip_rad"], (z[1] * delta + z[2] * dfx) / z[0]) < 1e-9  # E17
        assert rel(ss["yaw_rate_radps"], (z[3] * delta + z[4] * dfx) / z[0]) < 1e-9  # E31
        assert rel(ss["roll_rad"], (z[5] * delta + z[6] * dfx) / z[0]) < 1e-9


@pytest.mark.parametrize("lin", [
    case(),
    case(camber_thrust_front=1500.0, camber_thrust_rear=900.0, roll_steer_front=-0.05,
         roll_steer_rear=0.03, gravity_roll_stiffness_Nm_per_rad=GRAVITY_B, lever_arm_rear_m=0.2),
], ids=["case-A", "camber-roll-steer-unequal-levers"])
def test_solve_equals_z_formulas_generic(lin):
    ss = lin.steady_state(1.0)
    assert rel(ss["side_slip_rad"], lin.beta_per_delta) < 1e-9
    assert rel(ss["yaw_rate_radps"], lin.yaw_rate_per_delta) < 1e-9
    assert rel(ss["roll_rad"], lin.roll_per_delta) < 1e-9
    ss = lin.steady_state(0.0, 1.0)
    assert rel(ss["side_slip_rad"], lin.beta_per_dFx) < 1e-9
    assert rel(ss["yaw_rate_radps"], lin.yaw_rate_per_dFx) < 1e-9
    assert rel(ss["roll_rad"], lin.roll_per_dFx) < 1e-9


@pytest.mark.parametrize("vx", [5.0, 15.0, 30.0])
def test_state_space_dc_gain_equals_steady_state(fsae, vx):
    lin = LinearModel.from_vehicle(fsae, vx)
    a, b, c, d = lin.state_space()
    assert a.shape == (4, 4) and b.shape == (4, 2) and c.shape == (4, 4) and d.shape == (4, 2)
    dc = d - c @ np.linalg.solve(a, b)
    for col, (delta, dfx) in enumerate([(1.0, 0.0), (0.0, 1.0)]):
        ss = lin.steady_state(delta, dfx)
        np.testing.assert_allclose(dc[:3, col], [ss["side_slip_rad"], ss["yaw_rate_radps"], ss["roll_rad"]], rtol=1e-9)
        # in steady state ay = vx r
        assert rel(dc[3, col], vx * ss["yaw_rate_radps"]) < 1e-9
    np.testing.assert_allclose(lin.eigenvalues, np.linalg.eigvals(a))


# ---------------------------------------------------------------- docs/linear-model.md section 4 structure
def _bicycle(lin: LinearModel, cf_axle: float, cr_axle: float) -> tuple[float, float, float]:
    """Classic single-track gains: (beta/delta, r/delta, K_us)."""
    m, a, b, v = lin.mass_kg, lin.lf_m, lin.lr_m, lin.speed_mps
    l = a + b
    k_us = m / l * (b / cf_axle - a / cr_axle)
    den = l + k_us * v**2
    return (b - a * m * v**2 / (l * cr_axle)) / den, v / den, k_us


@pytest.mark.parametrize("vx", [8.0, 15.0, 25.0])
def test_no_camber_no_roll_steer_roll_model_drops_out(fsae, vx):
    opts = dict(camber_thrust=False, roll_steer=False, rolling_resistance_yaw=False, longitudinal_force_lateral=False)
    ref = LinearModel.from_vehicle(fsae, vx, **opts)
    assert ref.coefficients["C_phi"] == 0 and ref.coefficients["D_phi"] == 0
    variants = [
        fsae.replace(**{"suspension.roll_stiffness_Nm_per_rad": 30000.0}),
        fsae.replace(**{"suspension.roll_damping_Nms_per_rad": 2000.0}),
        fsae.replace(**{"chassis.cg_height_m": 0.35}),
        fsae.replace(**{"suspension.roll_centre_height_front_m": 0.0, "suspension.roll_centre_height_rear_m": 0.12}),
    ]
    for car in variants:
        other = LinearModel.from_vehicle(car, vx, **opts)
        assert (other.roll_stiffness_Nm_per_rad, other.roll_damping_Nms_per_rad, other.lever_arm_front_m,
                other.lever_arm_rear_m) != (ref.roll_stiffness_Nm_per_rad, ref.roll_damping_Nms_per_rad,
                                            ref.lever_arm_front_m, ref.lever_arm_rear_m)
        assert rel(other.beta_per_delta, ref.beta_per_delta) < 1e-12
        assert rel(other.yaw_rate_per_delta, ref.yaw_rate_per_delta) < 1e-12
        assert rel(other.dT_star_per_delta, ref.dT_star_per_delta) < 1e-12
    for lin in (ref, LinearModel.from_vehicle(fsae, vx, **opts, gravity_roll=False)):
        b_d, r_d, k_us = _bicycle(lin, 2 * lin.cornering_stiffness_front, 2 * lin.cornering_stiffness_rear)
        assert rel(lin.beta_per_delta, b_d) < 1e-12
        assert rel(lin.yaw_rate_per_delta, r_d) < 1e-12
        assert rel(lin.understeer_gradient, k_us) < 1e-9
    # with camber thrust on, the roll model does change beta and r
    on = LinearModel.from_vehicle(fsae, vx, rolling_resistance_yaw=False)
    soft = LinearModel.from_vehicle(variants[0], vx, rolling_resistance_yaw=False)
    assert rel(on.beta_per_delta, ref.beta_per_delta) > 1e-3
    assert rel(soft.beta_per_delta, on.beta_per_delta) > 1e-3
    assert rel(soft.yaw_rate_per_delta, on.yaw_rate_per_delta) > 1e-6


def test_case_a_is_the_bicycle():
    lin = case()
    b_d, r_d, k_us = _bicycle(lin, 60e3, 70e3)
    assert rel(lin.beta_per_delta, b_d) < 1e-12
    assert rel(lin.yaw_rate_per_delta, r_d) < 1e-12
    assert rel(lin.understeer_gradient, k_us) < 1e-9


def test_roll_coupling_off_is_single_track(fsae):
    lin = LinearModel.from_vehicle(fsae, 15.0, roll_coupling=False, camber_thrust=True, roll_steer=True)
    k = lin.coefficients
    assert k["C_phi"] == 0 and k["D_phi"] == 0
    assert lin.camber_thrust_front == lin.camber_thrust_rear == 0
    assert lin.roll_steer_front == lin.roll_steer_rear == 0
    # E_phi from the roll spring (and the gravity term the vehicle enables) only
    assert k["E_phi"] == pytest.approx(-(lin.roll_stiffness_Nm_per_rad - lin.gravity_roll_stiffness_Nm_per_rad))
    same = LinearModel.from_vehicle(fsae, 15.0, camber_thrust=False, roll_steer=False, rolling_resistance_yaw=False,
                                 longitudinal_force_lateral=False)
    assert lin == same


# ---------------------------------------------------------------- from_vehicle
def test_from_vehicle_values(fsae):
    from evdiff.models.vehicle import roll_lever_arms, sprung_height_above_roll_axis, static_loads

    lin = LinearModel.from_vehicle(fsae, 15.0)
    mf = fsae.magic_formula()
    fz = static_loads(fsae)
    assert lin.cornering_stiffness_front == pytest.approx(-mf.cornering_stiffness(fz[0]), rel=1e-12)
    assert lin.cornering_stiffness_rear == pytest.approx(-mf.cornering_stiffness(fz[2]), rel=1e-12)
    assert lin.cornering_stiffness_front > 0 and lin.cornering_stiffness_rear > 0
    s = fsae.suspension
    assert lin.camber_thrust_front == pytest.approx(-mf.camber_stiffness(fz[0]) * s.camber_per_roll_front_rad_per_rad)
    assert lin.camber_thrust_rear == pytest.approx(-mf.camber_stiffness(fz[2]) * s.camber_per_roll_rear_rad_per_rad)
    # FSAE_Defaults: Kyg0 = PKY6 Fz = -2 Fz, so body-following camber reduces the cornering force
    assert lin.camber_thrust_front == pytest.approx(2 * fz[0] * 0.6, rel=1e-9)
    assert (lin.lever_arm_front_m, lin.lever_arm_rear_m) == roll_lever_arms(fsae)
    grav = fsae.chassis.sprung_mass_kg * 9.81 * sprung_height_above_roll_axis(fsae)
    assert lin.gravity_roll_stiffness_Nm_per_rad == pytest.approx(grav)
    assert LinearModel.from_vehicle(fsae, 15.0, gravity_roll=False).gravity_roll_stiffness_Nm_per_rad == 0
    assert lin.wheel_radius_m == fsae.wheels.radius_m
    assert lin.roll_steer_front == s.roll_steer_front_rad_per_rad
    # E15b: straight running at constant speed, sum Fx = 0; the undriven fronts carry only
    # their rolling-resistance drag a N / R, which the steer turns into a lateral force
    arm, rw = fsae.wheels.rolling_resistance_arm_m, fsae.wheels.radius_m
    assert lin.longitudinal_force_front_N == pytest.approx(-arm * fz[0] / rw, rel=1e-12)
    assert 2 * lin.longitudinal_force_front_N + 2 * lin.longitudinal_force_rear_N == pytest.approx(0.0, abs=1e-9)
    assert lin.coefficients["C_delta"] == pytest.approx(2 * (lin.cornering_stiffness_front + lin.longitudinal_force_front_N))
    off = LinearModel.from_vehicle(fsae, 15.0, longitudinal_force_lateral=False)
    assert off.longitudinal_force_front_N == off.longitudinal_force_rear_N == 0
    assert off.coefficients["C_delta"] == pytest.approx(2 * lin.cornering_stiffness_front, rel=1e-12)


def test_from_vehicle_roll_steer_and_overrides(fsae):
    car = fsae.replace(**{"suspension.roll_steer_front_rad_per_rad": -0.05,
                          "suspension.roll_steer_rear_rad_per_rad": 0.03})
    lin = LinearModel.from_vehicle(car, 15.0, cornering_stiffness_front=25e3, cornering_stiffness_rear=27e3)
    assert (lin.cornering_stiffness_front, lin.cornering_stiffness_rear) == (25e3, 27e3)
    assert (lin.roll_steer_front, lin.roll_steer_rear) == (-0.05, 0.03)
    k = lin.coefficients
    # E12-E13 with E15b: the straight-running Fx of each tyre turns with its roll steer too
    fx_f, fx_r = lin.longitudinal_force_front_N, lin.longitudinal_force_rear_N
    expected = 2 * ((25e3 + fx_f) * -0.05 - lin.camber_thrust_front) + 2 * ((27e3 + fx_r) * 0.03 - lin.camber_thrust_rear)
    assert k["C_phi"] == pytest.approx(expected)
    assert LinearModel.from_vehicle(car, 15.0, roll_steer=False).roll_steer_front == 0
    with pytest.raises(EvdiffInputError, match="cornering_stiffness_front"):
        LinearModel.from_vehicle(fsae, 15.0, cornering_stiffness_front=-3e4)


def test_tyre_stand_in(fsae):
    class Tyre:  # the MagicFormula API, linear in load
        def cornering_stiffness(self, fz, gamma=0.0):
            return -40.0 * fz

        def camber_stiffness(self, fz):
            return -2.0 * fz

    lin = LinearModel.from_vehicle(fsae, 15.0, tyre=Tyre())
    assert lin.cornering_stiffness_front == pytest.approx(40.0 * 318 * 9.81 * 0.765 / 3.1)
    assert lin.camber_thrust_rear == pytest.approx(2.0 * 318 * 9.81 * 0.785 / 3.1 * 0.6)


@pytest.mark.parametrize("vx", [0.0, -5.0, float("nan")])
def test_bad_speed(fsae, vx):
    with pytest.raises(EvdiffInputError, match="speed"):
        LinearModel.from_vehicle(fsae, vx)
    with pytest.raises(EvdiffInputError, match="speed"):
        case(speed_mps=vx)


# ---------------------------------------------------------------- sweeps and schedules
def test_speed_sweep_and_gain_schedule(fsae):
    speeds = [5.0, 10.0, 15.0, 20.0]
    df = speed_sweep(fsae, speeds)
    assert list(df["speed_mps"]) == speeds
    for col in ("beta_per_delta", "yaw_rate_per_delta", "roll_per_delta", "beta_per_dFx",
                "yaw_rate_per_dFx", "dT_star_per_delta", "side_slip_gain", "neutral_yaw_rate_per_delta",
                "understeer_gradient", *(f"Z{i}" for i in range(7))):
        assert col in df.columns
    row = df.iloc[2]
    lin = LinearModel.from_vehicle(fsae, 15.0)
    assert row["dT_star_per_delta"] == pytest.approx(lin.dT_star_per_delta, rel=1e-12)
    assert row["Z0"] == pytest.approx(lin.Z[0], rel=1e-12)

    v, gain, ff = gain_schedule(fsae)
    assert v.dtype == gain.dtype == ff.dtype == np.float64
    assert v[0] == 3.0 and v[-1] == 45.0 and np.allclose(np.diff(v), 0.5)
    np.testing.assert_array_equal(v, DEFAULT_SCHEDULE_SPEEDS)
    i = int(np.flatnonzero(v == 15.0)[0])
    assert gain[i] == pytest.approx(lin.side_slip_gain, rel=1e-12)
    assert ff[i] == pytest.approx(lin.dT_star_per_delta, rel=1e-12)
    assert np.all(gain < 0)
    v2, gain2, _ = gain_schedule(fsae, speeds)
    np.testing.assert_allclose(gain2, df["side_slip_gain"].to_numpy(), rtol=1e-12)


# ---------------------------------------------------------------- signs
def test_signs_fsae_15(fsae):
    lin = LinearModel.from_vehicle(fsae, 15.0)
    z0, z2 = lin.Z[0], lin.Z[2]
    assert z0 < 0 < z2
    assert lin.side_slip_gain < 0  # more right-rear torque lowers beta (docs/linear-model.md section 4)
    assert lin.beta_per_dFx < 0
    assert lin.yaw_rate_per_dFx > 0  # more right-rear force yaws left
    assert lin.yaw_rate_per_delta > 0 and lin.roll_per_delta > 0  # left steer: yaw left, roll right side down
    assert lin.coefficients["C_phi"] < 0  # body-following camber takes away cornering force


@pytest.mark.parametrize("vx", [5.0, 10.0, 15.0, 20.0, 25.0, 30.0])
def test_stable_fsae(fsae, vx):
    eig = LinearModel.from_vehicle(fsae, vx).eigenvalues
    assert eig.dtype.kind == "c" and eig.shape == (4,)
    assert np.all(eig.real < 0), eig


# ---------------------------------------------------------------- CommonRoad single-track model
def _st_steady_state(dynamics, p, vx, delta, ax):
    """Yaw-rate and side-slip gains (r/delta, beta/delta) of CommonRoad's ST model at speed
    ``vx`` and constant steer ``delta``: its yaw-rate and slip-angle equations (states 6, 7)
    set to zero with scipy's root finder, speed held (state order [x, y, delta, v, psi,
    psi_dot, beta], inputs [steering rate, longitudinal acceleration])."""
    from scipy.optimize import root

    def lateral(z):
        f = dynamics([0.0, 0.0, delta, vx, 0.0, z[0] * delta, z[1] * delta], [0.0, ax], p)
        return [f[5] / delta, f[6] / delta]

    sol = root(lateral, [vx / (p.a + p.b), 0.0], tol=1e-12)
    assert sol.success, sol.message
    assert max(abs(v) for v in lateral(sol.x)) < 1e-9
    return float(sol.x[0]), float(sol.x[1])


def test_commonroad_single_track_cross_check(fsae):
    """Roll coupling off, per-tyre cornering stiffness C * (static axle load)/2 with one C
    for both axles, against CommonRoad's ST model (vehiclemodels.vehicle_dynamics_st), whose
    axle cornering stiffness is mu * C_S * F_z,axle = -p_ky1 * F_z,axle.

    Matched: m = 318 kg, I_z = 250 kg m^2, a = lf = 0.785 m, b = lr = 0.765 m (fsae-ev),
    p_dy1 = 1 (mu), p_ky1 = -C with C = (C_alpha,f + C_alpha,r)/(F_z,f + F_z,r) of the
    fsae-ev tyre at static load (about 39.2 1/rad); h_s = 0.28 m (unused: u[1] = 0).
    Steady state at 15 m/s, delta = 0.01 rad, steering rate 0.
    """
    vm = pytest.importorskip("vehiclemodels")
    from scipy.integrate import solve_ivp
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    from vehiclemodels.vehicle_dynamics_st import vehicle_dynamics_st

    from evdiff.models.vehicle import static_loads

    assert vm is not None
    vx, delta = 15.0, 0.01
    fz = static_loads(fsae)
    tyre_model = LinearModel.from_vehicle(fsae, vx)
    c_per_load = (tyre_model.cornering_stiffness_front + tyre_model.cornering_stiffness_rear) / (fz[0] + fz[2])
    ours = LinearModel.from_vehicle(
        fsae, vx, roll_coupling=False,
        cornering_stiffness_front=c_per_load * fz[0],  # per tyre: C * (front axle load)/2
        cornering_stiffness_rear=c_per_load * fz[2])

    c = fsae.chassis
    p = parameters_vehicle2()
    p.m, p.I_z, p.a, p.b, p.h_s = c.mass_kg, c.yaw_inertia_kgm2, c.lf_m, c.lr_m, c.cg_height_m
    p.tire.p_dy1 = 1.0
    p.tire.p_ky1 = -c_per_load

    r_st, beta_st = _st_steady_state(vehicle_dynamics_st, p, vx, delta, 0.0)
    # and the same by integrating the ST model to steady state
    run = solve_ivp(lambda t, x: vehicle_dynamics_st(x, [0.0, 0.0], p), (0.0, 5.0),
                    [0.0, 0.0, delta, vx, 0.0, 0.0, 0.0], rtol=1e-10, atol=1e-12)
    assert run.success
    assert run.y[5, -1] / delta == pytest.approx(r_st, rel=1e-6)
    assert run.y[6, -1] / delta == pytest.approx(beta_st, rel=1e-6)

    d_r = 100 * (ours.yaw_rate_per_delta / r_st - 1)
    d_b = 100 * (ours.beta_per_delta / beta_st - 1)
    msg = (f"C = {c_per_load:.3f} 1/rad; yaw-rate gain ours {ours.yaw_rate_per_delta:.6f} vs ST {r_st:.6f} "
           f"({d_r:+.2e} %); side-slip gain ours {ours.beta_per_delta:.6f} vs ST {beta_st:.6f} ({d_b:+.2e} %)")
    print(msg)
    assert abs(d_r) < 1.0, msg
    assert abs(d_b) < 1.0, msg


@pytest.mark.parametrize("ax", [3.0, -3.0])
def test_commonroad_single_track_with_load_transfer(fsae, ax):
    """A non-neutral variant of the cross-check: with C proportional to load on both axles
    the static car is exactly neutral (lf F_z,f = lr F_z,r), so the yaw-rate gain above is
    vx/l in both models. With a longitudinal acceleration u[1] = ax the ST model moves
    load m ax h_s / l between the axles; giving our model the same axle loads (per-tyre
    C F_z,axle / 2) must reproduce its lateral steady state at the same speed."""
    pytest.importorskip("vehiclemodels")
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    from vehiclemodels.vehicle_dynamics_st import vehicle_dynamics_st

    vx, delta, g = 15.0, 0.01, 9.81
    c = fsae.chassis
    l, h = c.wheelbase_m, c.cg_height_m
    c_per_load = 39.0
    p = parameters_vehicle2()
    p.m, p.I_z, p.a, p.b, p.h_s = c.mass_kg, c.yaw_inertia_kgm2, c.lf_m, c.lr_m, h
    p.tire.p_dy1, p.tire.p_ky1 = 1.0, -c_per_load
    fz_front_axle = c.mass_kg * (g * c.lr_m - ax * h) / l
    fz_rear_axle = c.mass_kg * (g * c.lf_m + ax * h) / l
    ours = LinearModel.from_vehicle(fsae, vx, roll_coupling=False,
                                    cornering_stiffness_front=c_per_load * fz_front_axle / 2,
                                    cornering_stiffness_rear=c_per_load * fz_rear_axle / 2)

    r_st, beta_st = _st_steady_state(vehicle_dynamics_st, p, vx, delta, ax)
    assert abs(r_st / ours.neutral_yaw_rate_per_delta - 1) > 1e-3  # not neutral any more
    assert ours.yaw_rate_per_delta == pytest.approx(r_st, rel=1e-2)
    assert ours.beta_per_delta == pytest.approx(beta_st, rel=1e-2)
    assert ours.yaw_rate_per_delta == pytest.approx(r_st, rel=1e-9)
    assert ours.beta_per_delta == pytest.approx(beta_st, rel=1e-9)
