"""Vehicle files: the preset loads; bad files fail with one clear message naming the
file, the field, its line and what is wrong."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from evdiff.errors import VehicleFileError
from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle, preset_names

PRESET = PRESET_DIR / "fsae-ev.yaml"


def _write(tmp_path: Path, data: dict, name="car.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def _data():
    return yaml.safe_load(PRESET.read_text())


def test_preset_matches_table_1(fsae):
    c = fsae.chassis
    assert (c.mass_kg, c.lf_m, c.lr_m, c.track_rear_m, c.cg_height_m) == (318, 0.785, 0.765, 1.153, 0.28)
    assert (c.roll_inertia_kgm2, c.yaw_inertia_kgm2) == (18.43, 250)
    assert fsae.suspension.roll_stiffness_Nm_per_rad == 51500
    assert fsae.suspension.roll_damping_Nms_per_rad == 6669
    assert fsae.wheels.radius_m == 0.218
    assert fsae.powertrain.motor_names == ("rr", "rl")  # one motor per rear wheel, 30 kW each
    assert fsae.powertrain.motors.rr.peak_power_W == fsae.powertrain.motors.rl.peak_power_W == 30000
    assert "fsae-ev" in preset_names()
    assert fsae.tyre_path().exists()


def test_every_chosen_value_has_a_reason():
    """Each value the paper does not give carries a comment with its reason."""
    for line in PRESET.read_text().splitlines():
        m = re.match(r"\s*([a-z_A-Z0-9]+):\s*([^#\s][^#]*?)\s*(#.*)?$", line)
        if not m or m.group(1) in ("name", "source"):
            continue
        comment = m.group(3) or ""
        assert len(comment) > 8, f"no reason beside '{line.strip()}'"


def test_user_file_loads_and_resolves_shipped_tyre(tmp_path):
    p = _write(tmp_path, _data())
    v = load_vehicle(p)
    assert v.tyre_path().name == "FSAE_Defaults_PKX2_0.tir"


def test_user_file_with_own_tyre_relative_to_file(tmp_path):
    data = _data()
    src = PRESET_DIR.parent / "tyres" / "FSAE_Defaults.tir"
    (tmp_path / "mine.tir").write_text(src.read_text())
    data["tyre"]["file"] = "mine.tir"
    v = load_vehicle(_write(tmp_path, data))
    assert v.tyre_path() == (tmp_path / "mine.tir").resolve()
    assert v.magic_formula().params is not None


@pytest.mark.parametrize("mutate, field, what", [
    (lambda d: d["chassis"].__setitem__("mass_kg", -3.0), "chassis.mass_kg", "greater than 0"),
    (lambda d: d["chassis"].__setitem__("colour", "red"), "chassis.colour", "unknown key"),
    (lambda d: d["chassis"].pop("yaw_inertia_kgm2"), "chassis.yaw_inertia_kgm2", "missing value"),
    (lambda d: d["wheels"].__setitem__("radius_m", "big"), "wheels.radius_m", "valid number"),
    (lambda d: d["tyre"].__setitem__("road_friction_scale", 0.0), "tyre.road_friction_scale", "greater than 0"),
    (lambda d: d["suspension"].__setitem__("roll_stiffness_front_fraction", 1.5),
     "suspension.roll_stiffness_front_fraction", "less than or equal to 1"),
])
def test_bad_field_is_named_with_file_and_line(tmp_path, mutate, field, what):
    data = _data()
    mutate(data)
    p = _write(tmp_path, data)
    with pytest.raises(VehicleFileError) as err:
        load_vehicle(p)
    msg = str(err.value)
    assert str(p) in msg and f"'{field}'" in msg and what in msg
    if what != "missing value":
        assert re.search(r"line \d+", msg)


def test_non_positive_wheelbase(tmp_path):
    data = _data()
    data["chassis"]["lf_m"] = -0.8
    with pytest.raises(VehicleFileError, match=r"lf_m \+ lr_m must be > 0"):
        load_vehicle(_write(tmp_path, data))


def test_line_number_points_at_the_field(tmp_path):
    text = PRESET.read_text().replace("mass_kg: 318.0", "mass_kg: -318.0")
    p = tmp_path / "neg.yaml"
    p.write_text(text)
    line = next(i + 1 for i, ln in enumerate(text.splitlines()) if "mass_kg: -318.0" in ln)
    with pytest.raises(VehicleFileError, match=rf"line {line}: field 'chassis.mass_kg'"):
        load_vehicle(p)


def test_missing_file_and_bad_yaml(tmp_path):
    with pytest.raises(VehicleFileError, match="no such vehicle file"):
        load_vehicle(tmp_path / "nope.yaml")
    p = tmp_path / "broken.yaml"
    p.write_text("chassis: [1, 2\n")
    with pytest.raises(VehicleFileError, match=r"broken.yaml, line \d+: not valid YAML"):
        load_vehicle(p)


def test_missing_tyre_file_is_named(tmp_path):
    data = _data()
    data["tyre"]["file"] = "nowhere.tir"
    v = load_vehicle(_write(tmp_path, data))
    with pytest.raises(Exception, match="nowhere.tir"):
        v.magic_formula()


def test_replace_validates(fsae):
    assert fsae.replace(**{"chassis.mass_kg": 300.0}).chassis.mass_kg == 300.0
    with pytest.raises(VehicleFileError):
        fsae.replace(**{"chassis.mass_kg": -1.0})
    with pytest.raises(VehicleFileError, match="unknown vehicle parameter"):
        fsae.replace(**{"chassis.nope": 1.0})
