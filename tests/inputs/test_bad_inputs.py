"""A corpus of bad inputs, one class of fault per test, several cases each: every case
must end in one clean error (an EvdiffInputError subclass, or the CLI's exit code 2 with
one ``error:`` line and no traceback) that names the file and the field or the line.
Almost every case fails at validation, so nothing is simulated and the module is fast."""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path

import pytest
from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.controllers.registry import make_controller
from evdiff.errors import InputWarning, RunSizeError, ScenarioError, SweepSpecError, TirError, VehicleFileError
from evdiff.parameters.tyres import shipped_tyre_path
from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle
from evdiff.scenarios import load_scenario, scenario_from_dict, step
from evdiff.sensing.sensors import SensorsError, load_sensors
from evdiff.scenarios.scenario import MAX_DURATION_S, MIN_SPEED_MPS
from evdiff.simulation import Simulation
from evdiff.sweeps import resolve_spec
from evdiff.tyre import MagicFormula, read_tir

PRESET = PRESET_DIR / "fsae-ev.yaml"
runner = CliRunner()


def cli(*args) -> str:
    """Run the CLI; assert exit 2 with one 'error:' line and no traceback; its stderr."""
    res = runner.invoke(app, [str(a) for a in args])
    assert res.exit_code == 2, (res.exit_code, res.output, res.exception)
    err = res.stderr.strip()
    assert err.startswith("error: ") and "\n" not in err, err
    assert "Traceback" not in res.output
    return err


def preset_text() -> str:
    return PRESET.read_text()


def write(tmp_path: Path, text: str | bytes, name: str = "car.yaml") -> Path:
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


def line_with(text: str, start: str) -> int:
    return next(i + 1 for i, ln in enumerate(text.splitlines()) if ln.lstrip().startswith(start))


# --- unreadable files: the loading layer -------------------------------------------------

@pytest.mark.parametrize("content, words", [
    (b"\x00\x01\x02ELF binary", ["binary file"]),
    (b"name: \xff\xfe car\n", ["not a text file", "line 1"]),
    ("a: [[[[" * 400 + "1" + "]]]]" * 400 + "\n", ["nested deeper"]),
    ("a:" + "".join(f"\n{'  ' * i}b{i}:" for i in range(1, 80)) + " 1\n", ["nested deeper"]),
])
def test_unreadable_files_are_one_error(tmp_path, content, words):
    """Binary, non-UTF-8 and too deeply nested files: no UnicodeDecodeError or
    RecursionError, one error naming the file, as vehicle and as scenario."""
    for loader, cls in ((load_vehicle, VehicleFileError), (load_scenario, ScenarioError)):
        p = write(tmp_path, content)
        with pytest.raises(cls) as err:
            loader(p)
        assert str(p) in str(err.value)
        for w in words:
            assert w in str(err.value)


def test_folder_and_unreadable_file(tmp_path):
    """A folder as --vehicle (IsADirectoryError before) and a file without read permission."""
    assert "is a folder" in cli("run", "--vehicle", tmp_path)
    p = write(tmp_path, preset_text())
    p.chmod(0)
    try:
        readable = p.open("rb") and True
    except PermissionError:
        readable = False
    if not readable:  # root reads everything
        assert "cannot read" in cli("run", "--vehicle", p)
    p.chmod(0o644)


@pytest.mark.skipif(not (hasattr(os, "mkfifo") and Path("/dev/zero").exists()), reason="needs /dev/zero and FIFOs")
def test_device_and_pipe_are_refused_without_reading(tmp_path):
    """/dev/zero as a vehicle, sensors or steer file was read for ever (the size check saw 0
    bytes), a FIFO blocked the open: both are refused as not a regular file."""
    fifo = tmp_path / "car.yaml"
    os.mkfifo(fifo)
    for option in ("--vehicle", "--sensors", "--steer-csv"):
        for path in ("/dev/zero", fifo):
            assert "not a regular file" in cli("run", option, path)
    with pytest.raises(ScenarioError, match="not a regular file"):
        load_scenario(fifo)


def test_alias_bomb_is_refused_quickly(tmp_path):
    """An 8 kB 'billion laughs' file expands to 10^9 values: refused from its node count
    (counted once per shared node), before pydantic or an error message expands it."""
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 9)]
    p = write(tmp_path, "\n".join(lines) + "\nchassis: *a8\n")
    with pytest.raises(VehicleFileError, match="aliases are expanded") as err:
        load_vehicle(p)
    assert str(p) in str(err.value) and len(str(err.value)) < 300
    with pytest.raises(ScenarioError, match="aliases are expanded"):
        load_scenario(p)


@pytest.mark.parametrize("section, key", [("chassis", "mass_kg"), ("wheels", "radius_m"), ("tyre", "file")])
def test_duplicate_key_names_both_lines(tmp_path, section, key):
    """A key given twice silently kept the last (mass_kg twice -> the second mass)."""
    text = preset_text()
    first = line_with(text, f"{key}:")
    lines = text.splitlines()
    lines.insert(first, lines[first - 1])  # the same key again on the next line
    p = write(tmp_path, "\n".join(lines) + "\n")
    with pytest.raises(VehicleFileError) as err:
        load_vehicle(p)
    assert f"{p}, lines {first} and {first + 1}: key '{key}' given twice" in str(err.value)


def test_duplicate_key_in_a_scenario(tmp_path):
    p = write(tmp_path, "kind: step\namplitude_rad: 0.1\nspeed_mps: 15\nspeed_mps: 20\n", "sc.yaml")
    with pytest.raises(ScenarioError, match="lines 3 and 4: key 'speed_mps' given twice"):
        load_scenario(p)


# --- one number rule: finite everywhere, 1e6 a number everywhere -------------------------

@pytest.mark.parametrize("key, value, field", [
    ("kp:", ".nan", "controllers.side_slip.kp"),
    ("load_transfer_time_constant_s:", ".inf", "suspension.load_transfer_time_constant_s"),
    ("mass_kg:", "-.inf", "chassis.mass_kg"),
    ("road_friction_scale:", ".NaN", "tyre.road_friction_scale"),
])
def test_non_finite_vehicle_value_names_field_and_line(tmp_path, key, value, field):
    """NaN/inf simulated before and scored e_beta = e_r = 0.0."""
    text = preset_text()
    line = line_with(text, key)
    lines = text.splitlines()
    lines[line - 1] = lines[line - 1].split(":")[0] + f": {value}"
    p = write(tmp_path, "\n".join(lines) + "\n")
    with pytest.raises(VehicleFileError) as err:
        load_vehicle(p)
    assert f"{p}, line {line}: field '{field}'" in str(err.value) and "finite" in str(err.value)


@pytest.mark.parametrize("body, field", [
    ("kind: step\namplitude_rad: .nan\n", "amplitude_rad"),
    ("kind: step\namplitude_rad: 0.1\nspeed_mps: .inf\n", "speed_mps"),
    ("kind: step\namplitude_rad: 0.1\nonset_s: .inf\n", "onset_s"),
    ("kind: table\ntimes_s: [0, 1, 2]\nsteer_rad: [0, .nan, 0]\n", "steer_rad.1"),
])
def test_non_finite_scenario_value(tmp_path, body, field):
    p = write(tmp_path, body, "sc.yaml")
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    assert f"field '{field}'" in str(err.value) and str(p) in str(err.value) and "line" in str(err.value)


def test_exponent_without_sign_is_a_number_in_files_and_options(tmp_path):
    """YAML 1.1 reads 1e6 as text: --set refused it while --vehicle-set took it. Now both,
    and the files, read it as the number (refused here by the plausible range, naming it)."""
    text = preset_text().replace("mass_kg: 318.0", "mass_kg: 3.18e2")
    assert load_vehicle(write(tmp_path, text)).chassis.mass_kg == 318.0
    err = cli("run", "--vehicle-set", "chassis.mass_kg=1e6")
    assert "chassis.mass_kg" in err and "plausible range" in err
    err = cli("run", "--set", "side_slip.kp=nan")  # bare 'nan' is text, refused as not a number
    assert "side_slip.kp" in err
    assert "finite" in cli("run", "--set", "side_slip.kp=.inf")
    assert "finite" in cli("run", "--vehicle-set", "chassis.mass_kg=.nan")


# --- plausible ranges and the override ----------------------------------------------------

@pytest.mark.parametrize("dotted, value, bound", [
    ("chassis.cg_height_m", 10.0, "[0.05, 2.5]"),
    ("chassis.yaw_inertia_kgm2", 1e-9, "[5, 1e+06]"),
    ("chassis.mass_kg", 1e6, "[50, 10000]"),
    ("wheels.radius_m", 5.0, "[0.1, 1]"),
    ("controllers.sample_time_s", 1.0, "[1e-05, 0.1]"),
])
def test_implausible_value_is_refused_with_its_bound(fsae, dotted, value, bound):
    with pytest.raises(VehicleFileError) as err:
        fsae.replace(**{dotted: value})
    assert f"field '{dotted}'" in str(err.value) and bound in str(err.value)
    assert "allow_implausible" in str(err.value)


def test_wheelbase_and_the_override(tmp_path):
    """A 10.8 m wheelbase is refused naming the chassis line; allow_implausible: true
    accepts it, while a physical bound (mass > 0) still holds."""
    text = preset_text().replace("lf_m: 0.785", "lf_m: 5.4").replace("lr_m: 0.765", "lr_m: 5.4")
    p = write(tmp_path, text)
    with pytest.raises(VehicleFileError, match=r"wheelbase .* 10.8 m .*\[0.5, 6\]") as err:
        load_vehicle(p)
    assert f"{p}, line {line_with(text, 'chassis:')}" in str(err.value)
    car = load_vehicle(write(tmp_path, "allow_implausible: true\n" + text))
    assert car.wheelbase_m == pytest.approx(10.8)
    with pytest.raises(VehicleFileError, match="greater than 0"):
        car.replace(**{"chassis.mass_kg": -1.0})
    with pytest.raises(VehicleFileError, match="allow_implausible.*true or false"):
        load_vehicle(write(tmp_path, "allow_implausible: yes please\n" + text))


# --- scenarios: speeds and durations ----------------------------------------------------

@pytest.mark.parametrize("kw, field", [
    ({"speed_mps": 0.5}, "speed_mps"),
    ({"speed_mps": 1e6}, "speed_mps"),
    ({"duration_s": 1e9}, "duration_s"),
    ({"onset_s": 1e9}, "onset_s"),
    ({"frequency_Hz": 1e4}, "frequency_Hz"),
])
def test_scenario_bounds(kw, field):
    """Speeds below the model's validity (2 m/s) or absurd, and durations past an hour."""
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict({"kind": "sine", "amplitude_rad": 0.1, **kw}, origin="my.yaml")
    assert f"my.yaml: field '{field}'" in str(err.value)


@pytest.mark.parametrize("args, words", [
    (("--speed", "0.5"), ["--speed", f"[{MIN_SPEED_MPS:g}, 100]"]),
    (("--speed", "1e6"), ["--speed", "[2, 100]"]),
    (("--duration", "1e9"), ["--duration", f"{MAX_DURATION_S:g}"]),
    (("--scenario", "sine-0.1", "--speed", "0.5"), ["--speed"]),
    (("--set", "sample_time_s=6"), ["sample_time_s=6", "[1e-05, 0.1]", "allow_implausible"]),
    (("--vehicle-set", "allow_implausible=true", "--set", "sample_time_s=6"), ["two controller samples"]),
])
def test_run_options_out_of_range(args, words):
    """--set sample_time_s is held to the vehicle file's range for it (it took 10 s before);
    with the override, the run's own size check still refuses a run of one sample."""
    err = cli("run", *args)
    for w in words:
        assert w in err, (w, err)


def test_log_size_is_checked_before_allocating(fsae):
    """duration_s 1e9 tried to allocate 429 TiB; an hour at 1 kHz is ~1.6 GiB: refused
    from its computed size, and accepted when the user raises the limit (nothing is
    allocated until solve)."""
    long = step(0.1, duration_s=3600.0)
    with pytest.raises(RunSizeError, match="MiB, above the limit"):
        Simulation(fsae, "equal-torque", long)
    sim = Simulation(fsae, "equal-torque", long, max_log_bytes=1 << 34)
    assert sim.samples == 3_600_000


# --- metrics of an empty window ------------------------------------------------------------

def test_run_shorter_than_its_onset_has_no_metrics(fsae):
    """A run that ends before its window starts scored e_beta = 0.0 (a perfect score);
    its window metrics are None and the table says 'none'."""
    sol = Simulation(fsae, "equal-torque", step(0.1, onset_s=1.0, duration_s=0.5)).solve()
    m = sol.metrics()
    assert sol.stable
    for key in ("e_beta", "e_r", "peak_abs_side_slip_rad", "peak_abs_yaw_rate_error_radps", "peak_inner_slip_ratio"):
        assert m[key] is None, key
    assert m["min_vx_mps"] == pytest.approx(15.0, rel=1e-3)  # the run itself is there
    # a log that ends (a run lost) before its window starts: the same, and a window of one
    # sample has no mean either; a window of the whole log has finite means
    from evdiff.metrics.metrics import compute_metrics

    t_end = float(sol.t[-1])
    after = compute_metrics(sol, window=(t_end + 1.0, t_end + 2.0))
    assert after["e_beta"] is None and after["e_r"] is None and after["window_complete"] is False
    assert compute_metrics(sol, window=(t_end, t_end + 1.0))["e_beta"] is None
    whole = compute_metrics(sol, window=(0.0, t_end))
    assert whole["e_beta"] is not None and math.isfinite(whole["e_beta"])


# --- .tir files ----------------------------------------------------------------------------

def tir_text() -> str:
    return shipped_tyre_path("FSAE_Defaults.tir").read_text()


def test_tir_unknown_key_warns_and_missing_coefficient_is_refused(tmp_path):
    """A typo PCX1_typo left PCX1 at 0 (Fx = 0 at every slip): a warning names the
    unknown key and its line, and the evaluator refuses the file naming PCX1."""
    text = tir_text()
    line = line_with(text, "PCX1 ")
    text = text.replace("PCX1 ", "PCX1_typo ", 1)
    p = write(tmp_path, text, "typo.tir")
    with pytest.warns(InputWarning, match=rf"PCX1_TYPO \(line {line}\)"):
        with pytest.raises(TirError, match=rf"{p}: PCX1 missing"):
            MagicFormula.from_tir(p)


@pytest.mark.parametrize("name, value", [("PDY1", "1e300"), ("PKY1", "-1e6"), ("QBZ1", "5e4")])
def test_tir_implausible_coefficient(tmp_path, name, value):
    text = tir_text()
    line = line_with(text, f"{name} ")
    lines = text.splitlines()
    lines[line - 1] = f"{name} = {value}"
    p = write(tmp_path, "\n".join(lines) + "\n", "big.tir")
    with pytest.raises(TirError, match=rf"{p}, line {line}: {name} = .* plausible range"):
        read_tir(p)


def test_tir_duplicate_key_warns_naming_both_lines(tmp_path):
    """The documented rule (the last value wins) is kept, with a warning."""
    text = tir_text()
    line = line_with(text, "PDX1 ")
    p = write(tmp_path, text + "[LONGITUDINAL_COEFFICIENTS]\nPDX1 = 2.0\n", "dup.tir")
    last = len((text + "x").splitlines()) + 1
    with pytest.warns(InputWarning, match=rf"lines {line} and {last}: PDX1 given twice"):
        assert read_tir(p)["PDX1"] == 2.0


def test_shipped_tyres_read_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error", InputWarning)
        for name in ("FSAE_Defaults.tir", "FSAE_Defaults_PKX2_0.tir", "MagicFormula61_Parameters.tir"):
            read_tir(shipped_tyre_path(name)).coefficients()


# --- evdiff tyre and --out ------------------------------------------------------------------

@pytest.mark.parametrize("args, words", [
    (("--fz", "nan"), ["--fz", "finite"]),
    (("--fz", "-1000"), ["--fz", "[0,"]),
    (("--vx", "-15"), ["--vx", "(0, 100]"]),
    (("--kappa", "inf"), ["--kappa"]),
    (("--alpha", "3"), ["--alpha", "1.5"]),
    (("--fz", "1e9"), ["--fz"]),
])
def test_tyre_options(args, words):
    err = cli("tyre", "FSAE_Defaults.tir", *args)
    for w in words:
        assert w in err, (w, err)


def test_error_quotes_at_most_a_token(tmp_path):
    """`evdiff tyre /etc/passwd` printed the file's first line: a message quotes no line
    of a file, and at most 40 characters of any token."""
    secret = "root:x:0:0:a-secret-looking-line-of-the-file:/root:/bin/bash"
    p = write(tmp_path, secret + "\n", "passwd")
    err = cli("tyre", p)
    assert str(p) in err and "line 1" in err and "secret" not in err
    p = write(tmp_path, "[MODEL]\nFITTYP = " + "9" * 30 + "x" * 200 + "\n", "long.tir")
    err = cli("tyre", p)
    assert "line 2" in err and "x" * 50 not in err
    v = write(tmp_path, preset_text().replace("name: fsae-ev", "name: fsae-ev\nextra: " + "y" * 500))
    err = cli("run", "--vehicle", v)
    assert "extra" in err and "y" * 50 not in err


def test_out_is_checked_before_anything_runs(tmp_path):
    """An --out that cannot be used failed after the simulation (a traceback)."""
    f = write(tmp_path, "x", "afile")
    assert "not a folder" in cli("run", "--out", f)
    assert "is a file" in cli("run", "--out", f / "sub")
    assert "--plot" in cli("tyre", "FSAE_Defaults.tir", "--plot", f / "x.png")



def test_documented_ranges_are_the_enforced_ones():
    """docs/vehicle-files.md section 7 lists each plausible range; a value just above each
    listed upper bound is refused naming the field, the bound itself passes its range."""
    import re

    from evdiff.parameters.vehicle import validate_vehicle

    doc = (Path(__file__).parents[2] / "docs" / "vehicle-files.md").read_text()
    rows = re.findall(r"^\| `(chassis|suspension|wheels|tyre)\.([a-z_*]+)`[^|]* \| ([-0-9.e]+) \| ([-0-9.e]+) \|",
                      doc, re.M)
    base = load_vehicle("fsae-ev").model_dump()
    fields = [(sec, name.replace("*", side), hi) for sec, name, _, hi in rows for side in ("front", "rear")
              if "*" in name or side == "front"]
    assert len(fields) >= 15 and all(f in base[sec] for sec, f, _ in fields), fields
    for section, field, hi in fields:
        for value, ok in ((float(hi), True), (float(hi) * 1.01 + 1e-6, False)):
            data = {**base, section: {**base[section], field: value}}
            if ok:  # the bound itself passes its range (another rule may still bind: unsprung < total mass)
                try:
                    validate_vehicle(data)
                except VehicleFileError as exc:
                    assert "plausible range" not in str(exc), exc
            else:
                with pytest.raises(VehicleFileError, match=re.escape(f"{section}.{field}")):
                    validate_vehicle(data)


@pytest.mark.parametrize("name, value", [("FNOMIN", "1e9"), ("UNLOADED_RADIUS", "300"), ("NOMPRES", "2")])
def test_tir_implausible_dimension(tmp_path, name, value):
    """A unit slip in the dimensional data (a radius of 300 m: mm written as m)."""
    text = tir_text()
    line = line_with(text, f"{name} ")
    lines = text.splitlines()
    lines[line - 1] = f"{name} = {value}"
    p = write(tmp_path, "\n".join(lines) + "\n", "dim.tir")
    with pytest.raises(TirError, match=rf"{p}, line {line}: {name} = .* plausible range"):
        read_tir(p)


# --- controller settings: physical bounds, plausible ranges, the one override ----------------

def tiny_spec(**changes) -> dict:
    """A sweep spec of 2 controllers x 2 amplitudes of 2-s steps (only resolved here, never run)."""
    return {"name": "tiny", "vehicle": "fsae-ev", "controllers": ["equal-torque", "side-slip-pid"],
            "scenario": {"kind": "step", "amplitude_rad": 0.08, "duration_s": 2.0, "onset_s": 0.5, "window_s": 1.5},
            "grid": {"scenario.amplitude_rad": [0.05, 0.1]}, **changes}


@pytest.mark.parametrize("controller, key, value, bound", [
    ("side-slip-pid", "side_slip.kp", 1e9, "[0, 100]"),
    ("mpc", "mpc.horizon_steps", 1_000_000, "[1, 500]"),
    ("lqr", "lqr.side_slip_scale_rad", 57.0, "[0.0001, 1]"),  # degrees written as rad
    ("yaw-rate-smc", "yaw_reference.max_torque_difference_Nm", 1e6, "[1, 100000]"),  # N mm as N m
    ("ackermann", "speed.kp_Nm_per_mps", 1e8, "[0, 1e+06]"),
])
def test_implausible_controller_setting_and_its_override(fsae, controller, key, value, bound):
    """Any finite number was taken (kp = 1e9 simulated); now the setting, the value and the
    bound are named with the override, and the vehicle's allow_implausible lifts it."""
    with pytest.raises(ValueError) as err:
        make_controller(controller, **{key: value}).settings(fsae)
    msg = str(err.value)
    assert f"'{key}'" in msg and bound in msg and "allow_implausible" in msg and f"got {value!r}" in msg
    allowed = fsae.replace(allow_implausible=True)
    assert make_controller(controller, **{key: value}).settings(allowed)[key] == value


@pytest.mark.parametrize("key, value", [
    ("side_slip.ki_per_s", -1.0),                        # positive feedback on beta
    ("yaw_reference.reference_time_constant_s", -0.05),  # a negative time constant
    ("mpc.period_s", 0.0),
    ("speed.ki_Nm_per_m", -400.0),
])
def test_physical_bound_holds_even_with_the_override(fsae, key, value):
    """allow_implausible lifts the plausible ranges only: a sign is physics."""
    controller = {"side_slip": "side-slip-pid", "yaw_reference": "yaw-rate-pi", "mpc": "mpc",
                  "speed": "equal-torque"}[key.split(".")[0]]
    with pytest.raises(ValueError, match=rf"'{key}': Input should be greater than"):
        make_controller(controller, **{key: value}).settings(fsae.replace(allow_implausible=True))


def test_implausible_setting_in_the_vehicle_file_names_its_line(tmp_path):
    """A D filter of 10 s in the file: refused naming the file, the line, the field and the
    bound; with allow_implausible: true at the top the same file loads."""
    text = preset_text().replace("derivative_filter_s: 0.01", "derivative_filter_s: 10")
    p = write(tmp_path, text)
    with pytest.raises(VehicleFileError) as err:
        load_vehicle(p)
    line = line_with(text, "derivative_filter_s:")
    assert f"{p}, line {line}: field 'controllers.side_slip.derivative_filter_s'" in str(err.value)
    assert "[0, 1]" in str(err.value)
    car = load_vehicle(write(tmp_path, "allow_implausible: true\n" + text))
    assert car.controllers.side_slip.derivative_filter_s == 10.0


def test_cli_set_names_the_setting_and_the_bound():
    """`--set mpc.horizon_steps=1e6` built a QP of 4e6 states; `--set sample_time_s` of
    `evdiff maneuver` was ignored before, now it is checked as in `evdiff run`."""
    err = cli("run", "--controller", "mpc", "--set", "mpc.horizon_steps=1e6")
    assert "mpc.horizon_steps" in err and "[1, 500]" in err
    err = cli("maneuver", "iso4138", "--set", "sample_time_s=10")
    assert "sample_time_s" in err and "[1e-05, 0.1]" in err


# --- sensor files ------------------------------------------------------------------------------

@pytest.mark.parametrize("body, words", [
    ("yaw_rate:\n  noise_std: 1.0e6\n", ["'yaw_rate.noise_std'", "[0, 0.5]", "allow_implausible", "got 1000000.0"]),
    ("steer:\n  bias: 5.7\n", ["'steer.bias'", "[-0.1, 0.1]"]),  # degrees written as rad
    ("ay:\n  rate_Hz: 1.0e7\n", ["'ay.rate_Hz'", "[0, 100000]"]),
    ("yaw_rate:\n  noise_std: .nan\n", ["'yaw_rate.noise_std'", "finite"]),
    ("yaw_rate:\n  delay_s: -0.01\n", ["'yaw_rate.delay_s'", "greater than or equal to 0"]),
    ("allow_implausible: maybe\n", ["allow_implausible", "true or false"]),
    ("yaw_rate:\n  rate_Hz: 100\n  rate_Hz: 200\n", ["lines 2 and 3", "'rate_Hz' given twice"]),
])
def test_bad_sensor_file(tmp_path, body, words):
    """A gyro noise of 1e6 rad/s ran before; every bad sensor file is one error naming it."""
    p = write(tmp_path, body, "sensors.yaml")
    with pytest.raises(SensorsError) as err:
        load_sensors(p)
    assert "sensors.yaml" in str(err.value)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_sensor_override_and_cli(tmp_path):
    """allow_implausible: true at the top of the sensors file lets a deliberately bad gyro
    through; the CLI reports a bad file, a folder and a binary file in one line each."""
    p = write(tmp_path, "allow_implausible: true\nyaw_rate:\n  noise_std: 2.0\n", "noisy.yaml")
    assert load_sensors(p).yaw_rate.noise_std == 2.0
    assert "plausible range" in cli("run", "--sensors", write(tmp_path, "ax:\n  bias: 50\n", "s.yaml"))
    assert "is a folder" in cli("run", "--sensors", tmp_path)
    assert "binary file" in cli("run", "--sensors", write(tmp_path, b"\x00\x01gyro", "s.bin"))


# --- sweep specs and the stability map: each value before any run ----------------------------------

@pytest.mark.parametrize("grid, field, words", [
    ({"scenario.speed_mps": [15.0, 1e6]}, "grid.scenario.speed_mps.1", ["less than or equal to 100"]),
    ({"controller.side_slip.kp": [0.3, -1.0]}, "grid.controller.side_slip.kp.1", ["greater than or equal to 0"]),
    ({"controller.kp": [0.3, 1e9]}, "grid.controller.kp.1", ["[0, 100]", "allow_implausible"]),
    ({"vehicle.chassis.mass_kg": [318.0, 1e6]}, "grid.vehicle.chassis.mass_kg.1", ["[50, 10000]"]),
])
def test_sweep_grid_value_out_of_range_is_refused_at_load(grid, field, words):
    """Such a value failed each of its runs after the compile (the stability map at 1e6 m/s:
    18 failed runs, 4.7 min on the shared machine, exit 1); now the spec is refused at once."""
    with pytest.raises(SweepSpecError) as err:
        resolve_spec(tiny_spec(grid=grid))
    assert f"field '{field}'" in str(err.value)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


@pytest.mark.parametrize("simulation, field, words", [
    ({"sensors": "/dev/zero"}, "simulation.sensors", ["not a regular file"]),
    ({"estimator": "kalman"}, "simulation.estimator", ["unknown estimator 'kalman'"]),
    ({"sample_time_s": 10.0}, "simulation.sample_time_s", ["[1e-05, 0.1]"]),
])
def test_sweep_simulation_options_are_checked_at_load(simulation, field, words):
    """These were taken by the spec and failed every run (all runs failed: exit 1)."""
    with pytest.raises(SweepSpecError) as err:
        resolve_spec(tiny_spec(simulation=simulation))
    assert f"field '{field}'" in str(err.value)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_sweep_values_valid_in_combination_are_kept():
    """A value that fails only with the base's other values (an onset of 8 s past the base's
    duration, which the grid's other axis lengthens) is the runs' to report, not the spec's;
    a fixed value counts as the base (allow_implausible fixed on lets a mass of 2e4 kg)."""
    spec = resolve_spec(tiny_spec(grid={"scenario.onset_s": [1.0, 8.0], "scenario.duration_s": [3.0, 12.0]}))
    assert spec.n_runs == 2 * 2 * 2
    spec = resolve_spec(tiny_spec(fixed={"vehicle.allow_implausible": True},
                                  grid={"vehicle.chassis.mass_kg": [318.0, 2e4]}))
    assert spec.n_runs == 2 * 2


@pytest.mark.parametrize("args, words", [
    (("--speeds", "10,1e6"), ["grid.scenario.speed_mps.1", "100"]),
    (("--amplitudes", "0.1,nan"), ["amplitude_rad", "finite"]),
    (("--duration", "inf"), ["duration_s", "finite"]),
])
def test_stability_map_values(tmp_path, args, words):
    err = cli("stability-map", "--out", tmp_path / "map", "--executor", "serial", *args)
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "map" / "runs").exists() or not any((tmp_path / "map" / "runs").glob("*.parquet"))


# --- steer CSV, calibration spec, evdiff linear --------------------------------------------------

@pytest.mark.parametrize("content, words", [
    ("time_s,steer_rad\n0,0\n1,.inf\n", ["line 3", "steer_rad", "finite"]),
    (b"\x00\x01\x02", ["binary file"]),
    ("time_s,steer_rad\n" + "".join(f"{i * 1e-3:.3f},0.01\n" for i in range(100_001)), ["100001 rows"]),
    ("time_s,steer_rad,time_s\n0,0,5\n1,0.01,6\n", ["line 1", "'time_s' appears more than once"]),
])
def test_bad_steer_csv(tmp_path, content, words):
    err = cli("run", "--steer-csv", write(tmp_path, content, "steer.csv"))
    for w in words:
        assert w in err, (w, err)


@pytest.mark.parametrize("content, words", [
    (b"\x00binary", ["binary file"]),
    ("vehicle: fsae-ev\nvehicle: fsae-ev\n", ["lines 1 and 2", "'vehicle' given twice"]),
    ("a: [[[[" * 40 + "1" + "]]]]" * 40 + "\n", ["nested deeper"]),
])
def test_bad_calibration_spec_file(tmp_path, content, words):
    err = cli("calibrate", write(tmp_path, content, "cal.yaml"), "--out", tmp_path / "out")
    for w in words:
        assert w in err, (w, err)
    assert "no such calibration spec" in cli("calibrate", tmp_path, "--out", tmp_path / "out2")


def test_linear_runaway_speed_list():
    """2e5 speeds ran for minutes; more than 1000 are refused before a model is built."""
    err = cli("linear", "--speeds", ",".join(str(5 + i * 1e-3) for i in range(20_000)))
    assert "20000 speeds" in err and "1000" in err
