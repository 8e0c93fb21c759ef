"""best.yaml is the vehicle file's own text with the fitted values put in: it must load,
hold every fitted value, and keep what was not fitted."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from evdiff.calibration.outputs import vehicle_file_text
from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle, validate_vehicle


@pytest.mark.parametrize("scaling", ["{}", "{LKY: 0.8, LMUY: 0.9}"])
def test_fitted_values_land_in_the_vehicle_file(tmp_path, scaling):
    """A value already in the file (roll split, a scaling factor in a flow mapping) is
    replaced and marked; a key the file lacks (LCX) is added under its section; LMUY, not
    fitted, keeps its value. The text loads as a vehicle with exactly those values."""
    text = (PRESET_DIR / "fsae-ev.yaml").read_text().replace("  scaling: {}", f"  scaling: {scaling}")
    (tmp_path / "car.yaml").write_text(text)
    cal = SimpleNamespace(spec=SimpleNamespace(base_dir=str(tmp_path), vehicle="car.yaml"))
    fitted = {"tyre.scaling.LKY": 1.1, "tyre.scaling.LCX": 1.3, "suspension.roll_stiffness_front_fraction": 0.55,
              "controllers.side_slip.kp": 0.4}
    out = vehicle_file_text(cal, fitted, {k: "fitted: test" for k in fitted})
    (tmp_path / "best.yaml").write_text(out)
    v = load_vehicle(tmp_path / "best.yaml")
    assert v.tyre.scaling["LKY"] == 1.1 and v.tyre.scaling["LCX"] == 1.3
    assert v.suspension.roll_stiffness_front_fraction == 0.55 and v.controllers.side_slip.kp == 0.4
    if "LMUY" in scaling:
        assert v.tyre.scaling["LMUY"] == 0.9
    assert sum("# fitted" in ln for ln in out.splitlines()) == len(fitted)
    # nothing else changed: the rest equals the source with the fitted values applied
    src = load_vehicle(tmp_path / "car.yaml")
    want = src.replace(**fitted).model_dump()
    assert validate_vehicle({**v.model_dump(), "name": want["name"], "base_dir": want["base_dir"]}).model_dump() == want
