"""The shipped fsae-ev-paper preset is what examples/calibration/paper.yaml fits (the fit is
not re-run here): it loads, every fitted value lies within the spec's bounds and is marked,
every value the spec does not fit is that of the spec's car, and that car is fsae-ev with
only the wheel-slip limiter switched on."""

from __future__ import annotations

from pathlib import Path

import yaml

from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle

SPEC = Path(__file__).resolve().parents[2] / "examples" / "calibration" / "paper.yaml"


def _flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        out.update(_flatten(v, key + ".") if isinstance(v, dict) else {key: v})
    return out


def _file_path(name: str) -> str:
    prefix, rest = name.split(".", 1)
    return rest if prefix == "vehicle" else f"controllers.{rest}"


def test_preset_values_within_the_fit_bounds_and_marked():
    """Each fitted parameter is inside its bounds in the loaded car, and its line in the
    file says 'fitted'."""
    bounds = yaml.safe_load(SPEC.read_text())["parameters"]
    car = load_vehicle("fsae-ev-paper")
    assert car.name == "fsae-ev-paper"
    values = _flatten(car.model_dump(exclude={"base_dir"}))
    text = (PRESET_DIR / "fsae-ev-paper.yaml").read_text()
    for name, (lo, hi) in bounds.items():
        path = _file_path(name)
        assert lo <= values[path] <= hi, (name, values[path], lo, hi)
        key = path.rsplit(".", 1)[-1]
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(f"{key}:") and "fitted" in ln)
        assert "# fitted:" in line and "bounds" in line, line


def _differ(a: str, b: str) -> set:
    va, vb = (_flatten(load_vehicle(v).model_dump(exclude={"base_dir"})) for v in (a, b))
    return {k for k in va.keys() | vb.keys() if va.get(k) != vb.get(k)} - {"name", "source"}


def test_everything_else_is_the_spec_car():
    """The fit changes only what the spec names: every other value equals the spec's car's."""
    spec = yaml.safe_load(SPEC.read_text())
    fitted = {_file_path(n) for n in spec["parameters"]}
    differ = _differ("fsae-ev-paper", str(SPEC.parent / spec["vehicle"]))
    assert differ <= fitted, differ - fitted


def test_the_spec_car_is_fsae_ev_with_the_slip_limiter_on():
    """The spec's car departs from fsae-ev in one value, the one docs/calibration.md section 8
    argues for; a change slipped into the copy would make fsae-ev-paper differ unexplained."""
    spec = yaml.safe_load(SPEC.read_text())
    assert _differ(str(SPEC.parent / spec["vehicle"]), "fsae-ev") == {"controllers.slip_limit.enabled"}
    assert load_vehicle(str(SPEC.parent / spec["vehicle"])).controllers.slip_limit.enabled
