"""``tyre.scaling`` of a vehicle file: MF 6.1 scaling factors that replace the .tir file's,
checked like every field, hashable, round-tripping through YAML, reachable by dotted
changes, and applied to the tyre model (road grip multiplying LMUX and LMUY on top)."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import yaml

from evdiff.errors import EvdiffInputError, VehicleFileError
from evdiff.parameters.tyres import ScalingFactors
from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle, validate_vehicle
from evdiff.tyre.coefficients import NAMES
from evdiff.tyre.magic_formula import DIVISOR_FACTORS, SCALING_FACTORS

LOADS = np.array([300.0, 800.0, 1500.0])


def _file_with_scaling(tmp_path, scaling_yaml: str):
    """The preset with ``scaling: {}`` replaced by the given block (indented under tyre)."""
    text = (PRESET_DIR / "fsae-ev.yaml").read_text()
    head, sep, tail = text.partition("  scaling: {}")
    assert sep, "the preset has no 'scaling: {}' line"
    path = tmp_path / "car.yaml"
    path.write_text(head + "  scaling:\n" + scaling_yaml + tail.split("\n", 1)[1])
    return path


def test_scaling_factors_are_the_evaluators_l_names():
    assert set(SCALING_FACTORS) == {n for n in NAMES if n.startswith("L")} - {"LONGVL"}
    assert set(DIVISOR_FACTORS) <= set(SCALING_FACTORS)


def test_preset_has_no_scaling(fsae):
    assert dict(fsae.tyre.scaling) == {}
    tyre = fsae.magic_formula()
    assert all(tyre.coefficient(n) == (0.0 if n == "LMUV" else 1.0) for n in SCALING_FACTORS)


def test_names_any_case_stored_upper_case(tmp_path):
    car = load_vehicle(_file_with_scaling(tmp_path, "    lky: 1.2\n    Lmuy: 0.9\n    LMUV: 0\n"))
    assert dict(car.tyre.scaling) == {"LKY": 1.2, "LMUV": 0.0, "LMUY": 0.9}
    assert car.tyre.scaling["lky"] == 1.2  # looked up in any case too
    assert car.model_dump()["tyre"]["scaling"] == {"LKY": 1.2, "LMUV": 0.0, "LMUY": 0.9}


@pytest.mark.parametrize("block, key, words", [
    ("    lkz: 1.0\n", "lkz", ["unknown MF 6.1 scaling factor 'lkz'", "LFZO, LCX, LMUX", "LKY"]),
    ("    LMX: 1.0\n", "LMX", ["unknown MF 6.1 scaling factor 'LMX'"]),  # in .tir files, not read by the evaluator
    ("    LKY: .nan\n", "LKY", ["finite number"]),
    ("    LKY: .inf\n", "LKY", ["finite number"]),
    ("    LKY: -0.5\n", "LKY", ["LKY must be >= 0", "-0.5"]),
    ("    lmux: 0\n", "lmux", ["LMUX must be > 0", "divides"]),
    ("    LFZO: 0.0\n", "LFZO", ["LFZO must be > 0"]),
    ("    LMUY: 0.0\n", "LMUY", ["LMUY must be > 0"]),
    ("    LKY: fast\n", "LKY", ["valid number"]),
    ("    LKY: 1.1\n    lky: 1.2\n", "lky", ["LKY is given twice", "'LKY' and 'lky'"]),
])
def test_bad_factor_is_named_with_file_field_and_line(tmp_path, block, key, words):
    path = _file_with_scaling(tmp_path, block)
    line = next(i + 1 for i, ln in enumerate(path.read_text().splitlines()) if ln.startswith(f"    {key}:"))
    with pytest.raises(VehicleFileError) as err:
        load_vehicle(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}, line {line}: field 'tyre.scaling.{key}': "), msg
    for w in words:
        assert w in msg, (w, msg)


def test_zero_is_allowed_where_nothing_divides_by_it(fsae):
    car = fsae.replace(**{"tyre.scaling": {"LKY": 0.0, "LMUV": 0.0}})
    assert car.magic_formula().coefficient("LKY") == 0.0
    assert car.magic_formula().cornering_stiffness(800.0) == 0.0


def test_not_a_mapping(fsae):
    with pytest.raises(VehicleFileError, match=r"field 'tyre.scaling': Input should be a valid dictionary"):
        fsae.replace(**{"tyre.scaling": [1.2]})


def test_immutable_and_hashable(fsae):
    car = fsae.replace(**{"tyre.scaling.LKY": 1.2})
    with pytest.raises(TypeError):
        car.tyre.scaling["LKY"] = 2.0  # type: ignore[index]
    assert not hasattr(car.tyre.scaling, "update")
    same = fsae.replace(**{"tyre.scaling.lky": 1.2})
    assert car == same and hash(car) == hash(same)
    assert car != fsae and hash(car.tyre.scaling) != hash(fsae.tyre.scaling)

    calls = []

    @functools.lru_cache(maxsize=None)
    def cached(vehicle):  # as the side-slip controller caches its gain schedule
        calls.append(vehicle)
        return len(calls)

    assert cached(car) == cached(same) == 1 and cached(fsae) == 2


def test_yaml_round_trip_keeps_equality_and_hash(fsae):
    car = fsae.replace(**{"tyre.scaling.LKY": 1.2, "tyre.scaling.lmuy": 0.8})
    text = yaml.safe_dump(car.model_dump(mode="json"))
    again = validate_vehicle(yaml.safe_load(text))
    assert again == car and hash(again) == hash(car)
    assert dict(again.tyre.scaling) == {"LKY": 1.2, "LMUY": 0.8}
    assert isinstance(again.tyre.scaling, ScalingFactors)


def test_replace_adds_a_new_key_and_refuses_bad_paths(fsae):
    car = fsae.replace(**{"tyre.scaling.LKY": 1.2})
    assert dict(car.tyre.scaling) == {"LKY": 1.2}
    assert dict(car.replace(**{"tyre.scaling.lky": 0.9}).tyre.scaling) == {"LKY": 0.9}  # same factor, any case
    with pytest.raises(VehicleFileError, match=r"unknown vehicle parameter 'tyre.scaling.LKZ'.*LFZO"):
        fsae.replace(**{"tyre.scaling.LKZ": 1.0})
    with pytest.raises(VehicleFileError, match=r"field 'tyre.scaling.LKY': LKY must be >= 0"):
        fsae.replace(**{"tyre.scaling.LKY": -1.0})
    # only a free mapping takes new keys; a section or a value still refuses them
    for path in ("chassis.nope", "tyre.colour", "tyre.file.x", "nope"):
        with pytest.raises(VehicleFileError, match=rf"unknown vehicle parameter '{path}'"):
            fsae.replace(**{path: 1.0})


def test_lky_scales_cornering_stiffness(fsae):
    base = fsae.magic_formula()
    stiff = fsae.replace(**{"tyre.scaling.LKY": 1.2}).magic_formula()
    np.testing.assert_allclose(stiff.cornering_stiffness(LOADS), 1.2 * base.cornering_stiffness(LOADS), rtol=1e-12)
    np.testing.assert_allclose(stiff.slip_stiffness(LOADS), base.slip_stiffness(LOADS), rtol=1e-12)  # LKX untouched


def _lateral_peak(tyre, fz: float) -> float:
    alpha = np.linspace(0.0, 0.6, 60001)
    _, fy, _ = tyre.steady_state(fz, 0.0, alpha)
    return float(np.max(np.abs(fy)))


def test_lmuy_halves_the_lateral_peak_and_road_grip_multiplies_it(fsae):
    base = fsae.magic_formula()
    half = fsae.replace(**{"tyre.scaling.LMUY": 0.5})
    on_road = half.replace(**{"tyre.road_friction_scale": 0.6})
    _, muy = base.peak_friction(LOADS)
    np.testing.assert_allclose(half.magic_formula().peak_friction(LOADS)[1], 0.5 * muy, rtol=1e-12)
    np.testing.assert_allclose(on_road.magic_formula().peak_friction(LOADS)[1], 0.3 * muy, rtol=1e-12)
    np.testing.assert_allclose(on_road.magic_formula().peak_friction(LOADS)[0], 0.6 * base.peak_friction(LOADS)[0],
                               rtol=1e-12)
    assert _lateral_peak(half.magic_formula(), 800.0) == pytest.approx(0.5 * _lateral_peak(base, 800.0), rel=1e-6)
    assert _lateral_peak(on_road.magic_formula(), 800.0) == pytest.approx(0.3 * _lateral_peak(base, 800.0), rel=1e-6)


def test_magic_formula_at_another_road_grip(fsae):
    car = fsae.replace(**{"tyre.scaling.LMUY": 0.5, "tyre.road_friction_scale": 0.6})
    assert car.magic_formula().coefficient("LMUY") == pytest.approx(0.3)
    rig = car.magic_formula(road_friction_scale=1.0)
    assert (rig.coefficient("LMUX"), rig.coefficient("LMUY")) == (1.0, 0.5)
    for bad in (0.0, -1.0, float("nan"), float("inf"), "high"):
        with pytest.raises(EvdiffInputError, match="road_friction_scale"):
            car.magic_formula(road_friction_scale=bad)


def test_scaled_vehicle_simulates(fsae):
    """Through the compiled loop and the side-slip controller's cached gain schedule."""
    from evdiff.scenarios import step
    from evdiff.simulation import simulate

    scenario = step(0.05).model_copy(update={"duration_s": 2.0, "window_s": 1.0})
    soft = simulate(fsae.replace(**{"tyre.scaling.LKY": 0.7}), "side-slip-pid", scenario)
    base = simulate(fsae, "side-slip-pid", scenario)
    assert soft.stable and base.stable
    assert soft.metrics()["e_beta"] != base.metrics()["e_beta"]
