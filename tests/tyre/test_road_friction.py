"""The road-friction factor ``mu`` of the tyre kernels: it scales the grip exactly where
LMUX*, LMUY* act, halves the peak forces at mu = 0.5, and leaves every number of the tyre
alone at mu = 1."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from evdiff.errors import EvdiffInputError
from evdiff.parameters.tyres import shipped_tyre_path
from evdiff.tyre import MagicFormula
from evdiff.tyre.mf61 import mf_fx_fy, mf_fx_fy_mz

VX = 15.0  # above VXLOW: no low-speed factor
FILES = ["FSAE_Defaults_PKX2_0.tir", "MagicFormula61_Parameters.tir"]


@pytest.fixture(scope="module", params=FILES)
def tyre(request):
    return MagicFormula.from_tir(shipped_tyre_path(request.param))


def _grid(m: MagicFormula, n: int = 3000, seed: int = 7):
    """Loads (some off the ground), slips, camber, speeds (some below VXLOW) and sides,
    with exact zeros where the kernels take a shortcut (pure slip, no camber)."""
    rng = np.random.default_rng(seed)
    fz = rng.uniform(-0.1, 2.0, n) * m.nominal_load
    kappa = rng.uniform(-0.6, 0.6, n)
    alpha = rng.uniform(-0.4, 0.4, n)
    gamma = rng.uniform(-0.1, 0.1, n)
    vx = rng.uniform(-3.0, 30.0, n)
    side = rng.choice([-1.0, 1.0], n)
    kappa[::7] = 0.0
    alpha[::5] = 0.0
    gamma[::3] = 0.0
    return fz, kappa, alpha, gamma, vx, side


def _peaks(force, lo, hi):
    """(max, min) of ``force`` over [lo, hi]: a dense sweep finds each extremum, then a
    bounded search between its neighbours pins it down (the curve is flat there, so the
    value is found to rounding, far below the 1e-9 the tests ask)."""
    x = np.linspace(lo, hi, 4001)
    f = force(x)
    out = []
    for sign in (1.0, -1.0):
        i = int(np.argmax(sign * f))
        assert 0 < i < x.size - 1, "the extremum must lie inside the sweep"
        res = minimize_scalar(lambda s: -sign * float(force(s)), bounds=(x[i - 1], x[i + 1]),
                              method="bounded", options={"xatol": 1e-13})
        out.append(max(sign * f[i], -res.fun) * sign)
    return tuple(out)


@pytest.mark.parametrize("load_per_nominal", [0.5, 1.0, 1.6])
@pytest.mark.parametrize("gamma", [0.0, 0.04])
def test_half_friction_halves_the_peak_forces(tyre, load_per_nominal, gamma):
    """mu = 0.5 halves the peak |Fy| of a slip-angle sweep and the peak |Fx| of a slip-ratio
    sweep at the same load (both signs): D = mu_x,y Fz and the vertical shifts scale with
    the friction, the slip stiffnesses do not."""
    fz = load_per_nominal * tyre.nominal_load

    def fx(mu):
        return lambda kappa: tyre.steady_state(fz, kappa, 0.0, gamma, VX, mu=mu)[0]

    def fy(mu):
        return lambda alpha: tyre.steady_state(fz, 0.0, alpha, gamma, VX, mu=mu)[1]

    fx_max, fx_min = _peaks(fx(1.0), -1.0, 1.0)
    fx_max_h, fx_min_h = _peaks(fx(0.5), -1.0, 1.0)
    fy_max, fy_min = _peaks(fy(1.0), -0.6, 0.6)
    fy_max_h, fy_min_h = _peaks(fy(0.5), -0.6, 0.6)
    assert fx_max_h == pytest.approx(0.5 * fx_max, rel=1e-9)
    assert fx_min_h == pytest.approx(0.5 * fx_min, rel=1e-9)
    assert fy_max_h == pytest.approx(0.5 * fy_max, rel=1e-9)
    assert fy_min_h == pytest.approx(0.5 * fy_min, rel=1e-9)
    # ... while the stiffness at zero slip stays: the slope of Fx at kappa = 0 differs from
    # the full-friction slope only by the curvature the lower peak brings, not by half
    h = 1e-7
    slope = (fx(1.0)(h) - fx(1.0)(-h)) / (2 * h)
    slope_h = (fx(0.5)(h) - fx(0.5)(-h)) / (2 * h)
    assert slope_h == pytest.approx(slope, rel=0.05)


def test_friction_factor_is_the_tyre_with_lmux_lmuy_scaled(tyre):
    """On a grid of combined slip, camber, both sides, low speed and no contact, mu = 0.6
    gives bit for bit the numbers of the tyre with LMUX and LMUY times 0.6, Mz included:
    the factor acts where those two act and nowhere else (LMUV = 0 in these files, so
    LMUX* = LMUX and the two products are the same floating-point operation)."""
    assert tyre.coefficient("LMUV") == 0.0
    scaled = tyre.with_scaling(LMUX=0.6 * tyre.coefficient("LMUX"), LMUY=0.6 * tyre.coefficient("LMUY"))
    fz, kappa, alpha, gamma, vx, side = _grid(tyre)
    on_road = tyre.steady_state(fz, kappa, alpha, gamma, vx, side=side, mu=0.6)
    for a, b in zip(on_road, scaled.steady_state(fz, kappa, alpha, gamma, vx, side=side)):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(on_road[1], tyre.steady_state(fz, kappa, alpha, gamma, vx, side=side)[1])


def test_friction_factor_scales_after_the_slip_speed_decay(tyre):
    """With LMUV != 0 the factor multiplies LMUX*, LMUY* (the decayed values of 4.E7): the
    same as a tyre with LMUX, LMUY scaled, up to the rounding of (a/d) m against (a m)/d."""
    decaying = tyre.with_scaling(LMUV=0.8)
    scaled = decaying.with_scaling(LMUX=0.7 * tyre.coefficient("LMUX"), LMUY=0.7 * tyre.coefficient("LMUY"))
    fz, kappa, alpha, gamma, vx, side = _grid(tyre)
    on_road = decaying.steady_state(fz, kappa, alpha, gamma, vx, side=side, mu=0.7)
    for a, b in zip(on_road, scaled.steady_state(fz, kappa, alpha, gamma, vx, side=side)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)


def test_unit_friction_gives_the_numbers_of_the_tyre_alone(tyre):
    """mu = 1, passed or left out, in the hot-loop kernel and the full kernel, is bit for
    bit what the MagicFormula API (called as before, without mu) returns."""
    fz, kappa, alpha, gamma, vx, side = _grid(tyre)
    fx, fy, mz = tyre.steady_state(fz, kappa, alpha, gamma, vx, side=side)
    p, pres = tyre.params, tyre.inflation_pressure
    for i in range(fz.size):
        args = (p, fz[i], kappa[i], alpha[i], gamma[i], vx[i], pres, side[i])
        expected = (fx[i], fy[i], mz[i])
        assert mf_fx_fy_mz(*args, 1.0) == expected
        assert mf_fx_fy_mz(*args) == expected
        assert mf_fx_fy(*args, 1.0) == expected[:2]
        assert mf_fx_fy(*args) == expected[:2]


def test_friction_factor_per_contact(tyre):
    """An array of factors, one per evaluation (a wheel each), is the same as evaluating
    each with its own scalar factor."""
    fz, kappa, alpha, gamma, vx, side = _grid(tyre, n=400)
    mu = np.random.default_rng(3).uniform(0.2, 2.5, fz.size)
    fx, fy, mz = tyre.steady_state(fz, kappa, alpha, gamma, vx, side=side, mu=mu)
    for i in range(0, fz.size, 13):
        assert tyre.steady_state(fz[i], kappa[i], alpha[i], gamma[i], vx[i], side=side[i], mu=mu[i]) == (
            fx[i], fy[i], mz[i])
    # and a lower factor means less grip where the tyre slides: at large slip |F| drops
    assert abs(tyre.steady_state(1000.0, 0.3, 0.0, mu=0.4)[0]) < abs(tyre.steady_state(1000.0, 0.3, 0.0)[0])


@pytest.mark.parametrize("bad", [0.0, -0.5, math.nan, math.inf])
def test_steady_state_refuses_a_factor_that_is_not_positive_and_finite(tyre, bad):
    with pytest.raises(EvdiffInputError, match=r"mu \(road-friction factor\) must be finite and > 0"):
        tyre.steady_state(1000.0, 0.05, 0.02, mu=np.array([1.0, bad]))
