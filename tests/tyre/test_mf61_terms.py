"""Properties of the MF 6.1 equations on MagicFormula61_Parameters.tir, a file that uses the
terms FSAE_Defaults leaves at zero (shifts, curvature with PEX4/PEY3-5, camber, pressure,
PKX3, RBX3/RBY4, RHX1/RHY1, RVY*, QHZ*, QDZ3 ...)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evdiff.parameters.tyres import shipped_tyre_path
from evdiff.tyre import MagicFormula
from evdiff.tyre.coefficients import NAMES
from evdiff.tyre.mf61 import (
    mf_camber_stiffness,
    mf_cornering_stiffness,
    mf_effective_radius,
    mf_fx_fy,
    mf_fx_fy_mz,
    mf_peak_friction,
    mf_slip_stiffness,
)

VX = 15.0  # above VXLOW: no low-speed factor


@pytest.fixture(scope="module")
def mf61():
    return MagicFormula.from_tir(shipped_tyre_path("MagicFormula61_Parameters.tir"))


@pytest.fixture(scope="module")
def fsae_tyre():
    return MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults.tir"))


def coeffs(m: MagicFormula) -> dict[str, float]:
    return {name: m.coefficient(name) for name in NAMES}


# Independent re-statements of docs/tyre.md sections 2 and 3 (numpy, no epsilons; E unclipped
# since this file keeps E < 1 at the points used).
def ref_fx0(c, fz, kappa, gamma, pressure):
    fz0p = c["LFZO"] * c["FNOMIN"]
    dfz = (fz - fz0p) / fz0p
    dpi = (pressure - c["NOMPRES"]) / c["NOMPRES"]
    cx = c["PCX1"] * c["LCX"]
    mux = (c["PDX1"] + c["PDX2"] * dfz) * (1 + c["PPX3"] * dpi + c["PPX4"] * dpi**2)
    mux = mux * (1 - c["PDX3"] * gamma**2) * c["LMUX"]
    dx = mux * fz
    kxk = fz * (c["PKX1"] + c["PKX2"] * dfz) * np.exp(c["PKX3"] * dfz)
    kxk = kxk * (1 + c["PPX1"] * dpi + c["PPX2"] * dpi**2) * c["LKX"]
    bx = kxk / (cx * dx)
    shx = (c["PHX1"] + c["PHX2"] * dfz) * c["LHX"]
    svx = fz * (c["PVX1"] + c["PVX2"] * dfz) * c["LVX"] * c["LMUX"]
    kx = kappa + shx
    ex = (c["PEX1"] + c["PEX2"] * dfz + c["PEX3"] * dfz**2) * (1 - c["PEX4"] * np.sign(kx))
    ex = ex * c["LEX"]
    assert np.all(ex <= 1)
    return dx * np.sin(cx * np.arctan(bx * kx - ex * (bx * kx - np.arctan(bx * kx)))) + svx


def ref_kya(c, fz, gamma, pressure):
    fz0p = c["LFZO"] * c["FNOMIN"]
    dpi = (pressure - c["NOMPRES"]) / c["NOMPRES"]
    return (
        c["PKY1"] * fz0p * (1 + c["PPY1"] * dpi) * (1 - c["PKY3"] * abs(gamma))
        * np.sin(c["PKY4"] * np.arctan(
            (fz / fz0p) / ((c["PKY2"] + c["PKY5"] * gamma**2) * (1 + c["PPY2"] * dpi))))
        * c["LKY"]
    )  # fmt: skip


def ref_shy(c, fz, gamma, pressure):
    fz0p = c["LFZO"] * c["FNOMIN"]
    dfz = (fz - fz0p) / fz0p
    dpi = (pressure - c["NOMPRES"]) / c["NOMPRES"]
    kya = ref_kya(c, fz, gamma, pressure)
    kyg0 = fz * (c["PKY6"] + c["PKY7"] * dfz) * (1 + c["PPY5"] * dpi) * c["LKYC"]
    svyg = fz * (c["PVY3"] + c["PVY4"] * dfz) * gamma * c["LKYC"] * c["LMUY"]
    shy = (c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + (kyg0 * gamma - svyg) / kya
    svy = fz * (c["PVY1"] + c["PVY2"] * dfz) * c["LVY"] * c["LMUY"] + svyg
    return shy, svy


def ref_fy0(c, fz, alpha, gamma, pressure):
    fz0p = c["LFZO"] * c["FNOMIN"]
    dfz = (fz - fz0p) / fz0p
    dpi = (pressure - c["NOMPRES"]) / c["NOMPRES"]
    kya = ref_kya(c, fz, gamma, pressure)
    shy, svy = ref_shy(c, fz, gamma, pressure)
    ay = alpha + shy
    cy = c["PCY1"] * c["LCY"]
    muy = (c["PDY1"] + c["PDY2"] * dfz) * (1 + c["PPY3"] * dpi + c["PPY4"] * dpi**2)
    muy = muy * (1 - c["PDY3"] * gamma**2) * c["LMUY"]
    dy = muy * fz
    sgn = np.where(ay >= 0, 1.0, -1.0)
    ey = (c["PEY1"] + c["PEY2"] * dfz) * (
        1 + c["PEY5"] * gamma**2 - (c["PEY3"] + c["PEY4"] * gamma) * sgn) * c["LEY"]
    assert np.all(ey <= 1)
    by = kya / (cy * dy)
    return dy * np.sin(cy * np.arctan(by * ay - ey * (by * ay - np.arctan(by * ay)))) + svy


LOADS = [2000.0, 6752.0, 9000.0]
PRESSURES = [220000.0, 260000.0, 310000.0]
GAMMAS = [-0.05, 0.0, 0.04]


# --- pure slip is recovered exactly ------------------------------------------------------------


@pytest.mark.parametrize("fz", LOADS)
@pytest.mark.parametrize("pressure", PRESSURES)
@pytest.mark.parametrize("gamma", GAMMAS)
def test_pure_longitudinal_equals_tyre_md(mf61, fz, pressure, gamma):
    kappa = np.linspace(-0.6, 0.6, 121)
    fx, _, _ = mf61.steady_state(fz, kappa, 0.0, gamma, VX, pressure)
    np.testing.assert_allclose(fx, ref_fx0(coeffs(mf61), fz, kappa, gamma, pressure), rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize("fz", LOADS)
@pytest.mark.parametrize("pressure", PRESSURES)
@pytest.mark.parametrize("gamma", GAMMAS)
def test_pure_lateral_equals_tyre_md(mf61, fz, pressure, gamma):
    alpha = np.linspace(-0.3, 0.3, 121)
    _, fy, _ = mf61.steady_state(fz, 0.0, alpha, gamma, VX, pressure)
    np.testing.assert_allclose(fy, ref_fy0(coeffs(mf61), fz, alpha, gamma, pressure), rtol=1e-9, atol=1e-6)


def test_cross_slip_reduces_the_force(mf61):
    fz, kappa, alpha = 6752.0, 0.1, 0.08
    fx_pure, _, _ = mf61.steady_state(fz, kappa, 0.0, vx=VX)
    _, fy_pure, _ = mf61.steady_state(fz, 0.0, alpha, vx=VX)
    fx, fy, _ = mf61.steady_state(fz, kappa, alpha, vx=VX)
    assert 0.0 < fx < fx_pure
    assert 0.0 > fy > fy_pure  # ISO: positive alpha, negative Fy


# --- slopes at the origin ----------------------------------------------------------------------


@pytest.mark.parametrize("fz", LOADS)
@pytest.mark.parametrize("pressure", PRESSURES)
def test_longitudinal_slope_is_kxk(mf61, fz, pressure):
    c = coeffs(mf61)
    dfz = (fz - c["FNOMIN"]) / c["FNOMIN"]
    shx = (c["PHX1"] + c["PHX2"] * dfz) * c["LHX"]  # slope is Kxk at kappa_x = 0
    h = 1e-6
    fp, _, _ = mf61.steady_state(fz, -shx + h, 0.0, 0.0, VX, pressure)
    fm, _, _ = mf61.steady_state(fz, -shx - h, 0.0, 0.0, VX, pressure)
    kxk = mf61.slip_stiffness(fz, pressure)
    assert (fp - fm) / (2 * h) == pytest.approx(kxk, rel=1e-6)


@pytest.mark.parametrize("fz", LOADS)
@pytest.mark.parametrize("pressure", PRESSURES)
@pytest.mark.parametrize("gamma", GAMMAS)
def test_lateral_slope_is_kya(mf61, fz, pressure, gamma):
    shy, _ = ref_shy(coeffs(mf61), fz, gamma, pressure)  # slope is Kya at alpha_y = 0
    h = 1e-6
    _, fp, _ = mf61.steady_state(fz, 0.0, -shy + h, gamma, VX, pressure)
    _, fm, _ = mf61.steady_state(fz, 0.0, -shy - h, gamma, VX, pressure)
    kya = mf61.cornering_stiffness(fz, gamma, pressure)
    assert kya < 0.0
    assert (fp - fm) / (2 * h) == pytest.approx(kya, rel=1e-6)


# --- pressure ---------------------------------------------------------------------------------


@pytest.mark.parametrize("pressure", PRESSURES)
def test_pressure_scales_stiffness_as_ppx_ppy(mf61, pressure):
    c = coeffs(mf61)
    fz = 5000.0
    dpi = (pressure - c["NOMPRES"]) / c["NOMPRES"]
    ratio_x = mf61.slip_stiffness(fz, pressure) / mf61.slip_stiffness(fz, c["NOMPRES"])
    assert ratio_x == pytest.approx(1 + c["PPX1"] * dpi + c["PPX2"] * dpi**2, rel=1e-12)
    assert mf61.cornering_stiffness(fz, 0.0, pressure) == pytest.approx(
        ref_kya(c, fz, 0.0, pressure), rel=1e-12
    )
    kyg = mf61.camber_stiffness(fz, pressure) / mf61.camber_stiffness(fz, c["NOMPRES"])
    assert kyg == pytest.approx(1 + c["PPY5"] * dpi, rel=1e-12)
    if pressure != c["NOMPRES"]:
        assert ratio_x != pytest.approx(1.0, rel=1e-3)


def test_default_pressure_is_inflpres(mf61):
    assert mf61.steady_state(5000.0, 0.05, 0.03) == mf61.steady_state(
        5000.0, 0.05, 0.03, pressure=mf61.inflation_pressure
    )


# --- camber -----------------------------------------------------------------------------------


def test_camber_thrust_sign(mf61):
    """docs/tyre.md: camber thrust Kyg0 gamma; PKY6 < 0 gives Fy < 0 for gamma > 0 (ISO: top
    leaning right, force to the right)."""
    fz = 6752.0
    assert mf61.camber_stiffness(fz) < 0.0
    _, fy0, _ = mf61.steady_state(fz, 0.0, 0.0, 0.0, VX)
    _, fyp, _ = mf61.steady_state(fz, 0.0, 0.0, 0.05, VX)
    _, fym, _ = mf61.steady_state(fz, 0.0, 0.0, -0.05, VX)
    assert fyp - fy0 < 0.0 < fym - fy0


@pytest.mark.parametrize("fz", [500.0, 1000.0, 1500.0])
def test_camber_slope_is_kyg0_without_shifts(fsae_tyre, fz):
    """FSAE_Defaults has no shifts and no camber in Kya/Ey/muy: dFy/dgamma = Kyg0 at 0."""
    h = 1e-6
    _, fp, _ = fsae_tyre.steady_state(fz, 0.0, 0.0, h, VX)
    _, fm, _ = fsae_tyre.steady_state(fz, 0.0, 0.0, -h, VX)
    kyg0 = fsae_tyre.camber_stiffness(fz)
    assert kyg0 == pytest.approx(-2.0 * fz, rel=1e-12)  # PKY6 = -2, PKY7 = 0
    assert (fp - fm) / (2 * h) == pytest.approx(kyg0, rel=1e-6)


# --- scaling ----------------------------------------------------------------------------------


def test_lmux_lmuy_scale_peaks_not_stiffness(mf61):
    low = mf61.with_scaling(LMUX=0.6, LMUY=0.6)
    assert mf61.coefficient("LMUX") == 1.0  # the original is unchanged
    fz = 6752.0
    kappa = np.linspace(-1.0, 1.0, 40001)
    alpha = np.linspace(-0.6, 0.6, 40001)
    fx1, _, _ = mf61.steady_state(fz, kappa, 0.0, vx=VX)
    fx6, _, _ = low.steady_state(fz, kappa, 0.0, vx=VX)
    _, fy1, _ = mf61.steady_state(fz, 0.0, alpha, vx=VX)
    _, fy6, _ = low.steady_state(fz, 0.0, alpha, vx=VX)
    assert fx6.max() == pytest.approx(0.6 * fx1.max(), rel=1e-6)
    assert fx6.min() == pytest.approx(0.6 * fx1.min(), rel=1e-6)
    assert fy6.max() == pytest.approx(0.6 * fy1.max(), rel=1e-6)
    assert fy6.min() == pytest.approx(0.6 * fy1.min(), rel=1e-6)
    assert low.slip_stiffness(fz) == mf61.slip_stiffness(fz)
    assert low.cornering_stiffness(fz) == mf61.cornering_stiffness(fz)
    mux1, muy1 = mf61.peak_friction(fz)
    mux6, muy6 = low.peak_friction(fz)
    assert (mux6, muy6) == pytest.approx((0.6 * mux1, 0.6 * muy1), rel=1e-14)
    # the peak moves to smaller slip (B grows, K fixed)
    assert abs(kappa[np.argmax(fx6)]) < abs(kappa[np.argmax(fx1)])


def test_lmuv_friction_decays_with_slip_speed(mf61):
    decaying = mf61.with_scaling(LMUV=0.5)
    v0 = decaying.coefficient("LONGVL")
    mux, muy = mf61.peak_friction(6000.0)
    assert decaying.peak_friction(6000.0, slip_speed=0.0) == (mux, muy)
    mux_v, muy_v = decaying.peak_friction(6000.0, slip_speed=v0)
    assert (mux_v, muy_v) == pytest.approx((mux / 1.5, muy / 1.5), rel=1e-14)
    # a sliding tyre (large slip at speed) loses force; pure rolling (kappa = alpha = 0)
    # has zero slip speed and is unchanged
    assert decaying.steady_state(6000.0, 0.0, 0.0) == mf61.steady_state(6000.0, 0.0, 0.0)
    fx_slide, _, _ = decaying.steady_state(6000.0, 0.5, 0.0, vx=20.0)
    fx_ref, _, _ = mf61.steady_state(6000.0, 0.5, 0.0, vx=20.0)
    assert 0.0 < fx_slide < fx_ref


# --- mirroring --------------------------------------------------------------------------------


def test_mirroring_asymmetric_file(mf61):
    assert mf61.tyre_side == "right"
    rng = np.random.default_rng(1)
    fz = rng.uniform(1000, 9000, 50)
    kappa = rng.uniform(-0.3, 0.3, 50)
    alpha = rng.uniform(-0.3, 0.3, 50)
    gamma = rng.uniform(-0.08, 0.08, 50)
    fx_m, fy_m, mz_m = mf61.steady_state(fz, kappa, alpha, gamma, VX, side=-1)
    fx_r, fy_r, mz_r = mf61.steady_state(fz, kappa, -alpha, -gamma, VX)
    np.testing.assert_array_equal(fx_m, fx_r)
    np.testing.assert_array_equal(fy_m, -fy_r)
    np.testing.assert_array_equal(mz_m, -mz_r)
    fx_p, fy_p, mz_p = mf61.steady_state(fz, kappa, alpha, gamma, VX)
    assert np.max(np.abs(fy_m - fy_p)) > 50.0  # this tyre is not symmetric
    assert np.max(np.abs(mz_m - mz_p)) > 1.0
    # the hot-loop kernel mirrors the same way
    fx_k, fy_k = mf_fx_fy(mf61.params, 5000.0, 0.1, 0.05, 0.02, VX, mf61.inflation_pressure, -1.0)
    fx_e, fy_e, _ = mf61.steady_state(5000.0, 0.1, -0.05, -0.02, VX)
    assert (fx_k, fy_k) == (fx_e, -fy_e)


def test_mirroring_symmetric_file(fsae_tyre):
    rng = np.random.default_rng(2)
    fz = rng.uniform(200, 1800, 50)
    kappa = rng.uniform(-0.3, 0.3, 50)
    alpha = rng.uniform(-0.3, 0.3, 50)
    gamma = rng.uniform(-0.08, 0.08, 50)
    plus = fsae_tyre.steady_state(fz, kappa, alpha, gamma, VX, side=+1)
    minus = fsae_tyre.steady_state(fz, kappa, alpha, gamma, VX, side=-1)
    for a, b in zip(plus, minus):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)


# --- vectorised = scalar ----------------------------------------------------------------------


def test_vectorised_equals_scalar(mf61):
    rng = np.random.default_rng(3)
    fz = rng.uniform(0, 9000, (4, 1))
    kappa = rng.uniform(-1, 1, (1, 5))
    alpha = rng.uniform(-0.5, 0.5, (4, 5))
    gamma = 0.03
    vx = rng.uniform(0.0, 30.0, 5)
    fx, fy, mz = mf61.steady_state(fz, kappa, alpha, gamma, vx, side=-1)
    assert fx.shape == fy.shape == mz.shape == (4, 5)
    for i in range(4):
        for j in range(5):
            s = mf61.steady_state(float(fz[i, 0]), float(kappa[0, j]), float(alpha[i, j]), gamma, float(vx[j]), side=-1)
            assert isinstance(s[0], float)
            assert s == (fx[i, j], fy[i, j], mz[i, j])
            k = mf_fx_fy_mz(mf61.params, fz[i, 0], kappa[0, j], alpha[i, j], gamma, vx[j], mf61.inflation_pressure, -1.0)
            assert k == s
    loads = np.array([[500.0, 3000.0], [6752.0, 9000.0]])
    for method in ("slip_stiffness", "cornering_stiffness", "camber_stiffness", "effective_radius"):
        arr = getattr(mf61, method)(loads)
        assert arr.shape == (2, 2)
        assert [getattr(mf61, method)(float(x)) for x in loads.ravel()] == list(arr.ravel())
    mux, muy = mf61.peak_friction(loads)
    assert mux.shape == (2, 2)
    assert mf61.peak_friction(3000.0) == (mux[0, 1], muy[0, 1])


def test_kernels_agree_with_class(mf61):
    p, pr = mf61.params, mf61.inflation_pressure
    assert mf_slip_stiffness(p, 4000.0, pr) == mf61.slip_stiffness(4000.0)
    assert mf_cornering_stiffness(p, 4000.0, 0.02, pr) == mf61.cornering_stiffness(4000.0, 0.02)
    assert mf_camber_stiffness(p, 4000.0, pr) == mf61.camber_stiffness(4000.0)
    assert mf_peak_friction(p, 4000.0, 0.0, pr, 0.0) == mf61.peak_friction(4000.0)
    assert mf_effective_radius(p, 4000.0, 50.0) == mf61.effective_radius(4000.0, 50.0)


def test_effective_radius_formula(mf61):
    c = coeffs(mf61)
    fz, omega = 5000.0, 80.0
    r0 = c["UNLOADED_RADIUS"]
    r_omega = r0 * (c["Q_RE0"] + c["Q_V1"] * (omega * r0 / c["LONGVL"]) ** 2)
    cz = c["VERTICAL_STIFFNESS"]  # INFLPRES = NOMPRES in this file
    f = fz / c["FNOMIN"]
    expected = r_omega - c["FNOMIN"] / cz * (c["DREFF"] * math.atan(c["BREFF"] * f) + c["FREFF"] * f)
    assert mf61.effective_radius(fz, omega) == pytest.approx(expected, rel=1e-14)
    assert mf61.effective_radius(fz, omega) > mf61.effective_radius(fz, 0.0)  # Q_V1 > 0


# --- robustness -------------------------------------------------------------------------------


def test_zero_and_negative_load_give_zero(mf61):
    for fz in (0.0, -100.0):
        assert mf61.steady_state(fz, 0.2, 0.1, 0.05) == (0.0, 0.0, 0.0)
        assert mf_fx_fy(mf61.params, fz, 0.2, 0.1, 0.05, VX, 260000.0, 1.0, 1.0) == (0.0, 0.0)
        assert mf61.slip_stiffness(fz) == 0.0
        assert mf61.cornering_stiffness(fz) == 0.0
        assert mf61.peak_friction(fz) == (0.0, 0.0)


@pytest.mark.parametrize("name", ["MagicFormula61_Parameters.tir", "FSAE_Defaults.tir"])
def test_no_nan_at_extremes(name):
    m = MagicFormula.from_tir(shipped_tyre_path(name))
    fz = np.array([0.0, 1e-9, 1.0, m.nominal_load, 3 * m.nominal_load])[:, None, None, None]
    kappa = np.array([-1.0, -0.999, 0.0, 1e-12, 1.0, 5.0])[None, :, None, None]
    alpha = np.array([-math.pi / 2, -1.5, 0.0, 1e-12, 1.5, math.pi / 2])[None, None, :, None]
    vx = np.array([-5.0, 0.0, 0.3, 15.0])[None, None, None, :]
    for gamma in (-0.2, 0.0, 0.2):
        for side in (1, -1):
            out = m.steady_state(fz, kappa, alpha, gamma, vx, side=side)
            for arr in out:
                assert arr.shape == (5, 6, 6, 4)
                assert np.all(np.isfinite(arr))
    for f in (m.slip_stiffness, m.cornering_stiffness, m.camber_stiffness, m.effective_radius):
        assert np.all(np.isfinite(f(fz.ravel())))


def test_low_speed_factor(mf61):
    vxlow = mf61.coefficient("VXLOW")
    # at standstill the shifts vanish: a free-rolling wheel makes no force
    assert mf61.steady_state(6000.0, 0.0, 0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)
    at_15 = mf61.steady_state(6000.0, 0.0, 0.0, 0.0, 15.0)
    assert abs(at_15[0]) > 1.0 and abs(at_15[1]) > 1.0  # shifts are there at speed
    # continuous at VXLOW, no effect above it
    just_below = mf61.steady_state(6000.0, 0.05, 0.02, 0.0, vxlow * (1 - 1e-9))
    above = mf61.steady_state(6000.0, 0.05, 0.02, 0.0, vxlow)
    np.testing.assert_allclose(just_below, above, rtol=1e-6)
    fx_a, fy_a, _ = mf61.steady_state(6000.0, 0.05, 0.02, 0.0, 2 * vxlow)
    assert (fx_a, fy_a) == pytest.approx(above[:2], rel=1e-12)


def test_fx_fy_kernel_equals_full_kernel(mf61):
    rng = np.random.default_rng(4)
    p = mf61.params
    for _ in range(200):
        args = (
            rng.uniform(0, 9000), rng.uniform(-1, 1), rng.uniform(-0.6, 0.6),
            rng.uniform(-0.1, 0.1), rng.uniform(-2, 30), rng.uniform(2e5, 3e5),
            float(rng.choice([-1.0, 1.0])), rng.uniform(0.1, 3.0),
        )  # fmt: skip
        fx, fy = mf_fx_fy(p, *args)
        fx3, fy3, _ = mf_fx_fy_mz(p, *args)
        assert (fx, fy) == (fx3, fy3)
