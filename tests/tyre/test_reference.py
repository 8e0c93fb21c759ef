"""Match MFeval's own outputs for FSAE_Defaults.tir (tests/data/FSAE_Defaults_mfeval.csv).

The CSV was produced by MFeval (fullSteadyState, useMode 111) under GNU Octave; angles in it
are in degrees, the API takes radians. Tolerances: 1e-3 N / N m on forces and moment (what
SOURCES.md calls fair), and half a unit of the last printed digit on mu, K and Re.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from evdiff.parameters.tyres import shipped_tyre_path
from evdiff.tyre import MagicFormula
from evdiff.tyre.coefficients import I_INFLPRES
from evdiff.tyre.mf61 import mf_fx_fy, mf_fx_fy_mz

CSV = Path(__file__).resolve().parents[1] / "data" / "FSAE_Defaults_mfeval.csv"


def _rows():
    with CSV.open(newline="") as fh:
        return list(csv.DictReader(fh))


ROWS = _rows()
FULL_SPEED = [r for r in ROWS if float(r["Vx_mps"]) != 0.5]
LOW_SPEED = [r for r in ROWS if float(r["Vx_mps"]) == 0.5]

_TYRES: dict[str, MagicFormula] = {}


def tyre_for(variant: str) -> MagicFormula:
    if variant not in _TYRES:
        if variant == "as-is":
            _TYRES[variant] = MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults.tir"))
        elif variant == "LMUX=LMUY=0.6":
            _TYRES[variant] = MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults.tir"), LMUX=0.6, LMUY=0.6)
        elif variant == "PKX2=0":
            _TYRES[variant] = MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults_PKX2_0.tir"))
        else:  # pragma: no cover - a new variant in the CSV needs a line here
            raise KeyError(variant)
    return _TYRES[variant]


def _inputs(row):
    return (
        float(row["Fz_N"]),
        float(row["kappa"]),
        math.radians(float(row["alpha_deg"])),
        math.radians(float(row["gamma_deg"])),
        float(row["Vx_mps"]),
        float(row["pressure_Pa"]),
    )


def _id(row):
    return (
        f"{row['variant']}-Fz{row['Fz_N']}-k{row['kappa']}-a{row['alpha_deg']}"
        f"-g{row['gamma_deg']}-v{row['Vx_mps']}"
    )


def test_csv_has_the_expected_rows():
    assert len(ROWS) == 20
    assert len(LOW_SPEED) == 1


@pytest.mark.parametrize("row", FULL_SPEED, ids=_id)
def test_forces_and_moment_match_mfeval(row):
    m = tyre_for(row["variant"])
    fz, kappa, alpha, gamma, vx, pressure = _inputs(row)
    fx, fy, mz = m.steady_state(fz, kappa, alpha, gamma, vx, pressure)
    assert fx == pytest.approx(float(row["Fx_N"]), abs=1e-3)
    assert fy == pytest.approx(float(row["Fy_N"]), abs=1e-3)
    assert mz == pytest.approx(float(row["Mz_Nm"]), abs=1e-3)


@pytest.mark.parametrize("row", FULL_SPEED, ids=_id)
def test_hot_loop_kernel_gives_the_same_fx_fy(row):
    m = tyre_for(row["variant"])
    fz, kappa, alpha, gamma, vx, pressure = _inputs(row)
    fx, fy = mf_fx_fy(m.params, fz, kappa, alpha, gamma, vx, pressure, 1.0, 1.0)
    fx3, fy3, _ = mf_fx_fy_mz(m.params, fz, kappa, alpha, gamma, vx, pressure, 1.0, 1.0)
    assert (fx, fy) == (fx3, fy3)
    # the caller's "default pressure" is p[I_INFLPRES]
    assert m.params[I_INFLPRES] == pressure
    assert fx == pytest.approx(float(row["Fx_N"]), abs=1e-3)
    assert fy == pytest.approx(float(row["Fy_N"]), abs=1e-3)


@pytest.mark.parametrize("row", ROWS, ids=_id)
def test_friction_stiffness_and_radius_match_mfeval(row):
    m = tyre_for(row["variant"])
    fz, kappa, _, gamma, vx, pressure = _inputs(row)
    mux, muy = m.peak_friction(fz, gamma, pressure)
    # CSV precision: mu and Re to 6 decimals, K to 4.
    assert mux == pytest.approx(float(row["mux"]), abs=5e-7, rel=1e-6)
    assert muy == pytest.approx(float(row["muy"]), abs=5e-7, rel=1e-6)
    assert m.slip_stiffness(fz, pressure) == pytest.approx(float(row["Kxk_N"]), abs=5e-5, rel=1e-6)
    kya = m.cornering_stiffness(fz, gamma, pressure)
    assert kya == pytest.approx(float(row["Kya_N_per_rad"]), abs=5e-5, rel=1e-6)
    # Q_V1 = 0 for this file, so Re does not depend on the wheel speed; use MFeval's omega.
    omega = (1.0 + kappa) * vx / float(row["Re_m"])
    assert m.effective_radius(fz, omega) == pytest.approx(float(row["Re_m"]), abs=5e-7)


def test_effective_radius_value_quoted_in_tyre_md():
    m = tyre_for("as-is")
    assert m.effective_radius(1000.0) == pytest.approx(0.2582, abs=5e-5)


def test_pkx2_override_equals_the_derived_file():
    derived = tyre_for("PKX2=0")
    override = MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults.tir"), PKX2=0.0)
    np.testing.assert_array_equal(derived.params, override.params)


@pytest.mark.parametrize("row", LOW_SPEED, ids=_id)
def test_low_speed_row_with_mfevals_input_reduction(row):
    """Below VXLOW MFeval also scales kappa and alpha down; the kernels leave that to the
    caller. Applying MFeval's rule to the inputs reproduces its row."""
    m = tyre_for(row["variant"])
    fz, kappa, alpha, gamma, vx, pressure = _inputs(row)
    vxlow = m.coefficient("VXLOW")
    assert abs(vx) < vxlow
    kappa_low = kappa * abs(vx) / vxlow
    speed_sum = abs(vx) + abs(math.tan(alpha) * vx)
    alpha_low = alpha * speed_sum / vxlow if speed_sum < vxlow else alpha
    fx, fy, mz = m.steady_state(fz, kappa_low, alpha_low, gamma, vx, pressure)
    assert fx == pytest.approx(float(row["Fx_N"]), abs=1e-3)
    assert fy == pytest.approx(float(row["Fy_N"]), abs=1e-3)
    assert mz == pytest.approx(float(row["Mz_Nm"]), abs=1e-3)
