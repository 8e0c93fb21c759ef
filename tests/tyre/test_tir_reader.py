"""The .tir reader: syntax, defaults, aliases, units and its error messages."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from evdiff.errors import EvdiffInputError, TirError
from evdiff.parameters.tyres import shipped_tyre_path
from evdiff.tyre import MagicFormula, read_tir
from evdiff.tyre.coefficients import DEFAULTS, NAMES, NEEDED

MINIMAL = """\
[MODEL]
FITTYP = 61
[DIMENSION]
UNLOADED_RADIUS = 0.3
[OPERATING_CONDITIONS]
NOMPRES = 200000
[VERTICAL]
FNOMIN = 4000
"""

# the coefficients without which the evaluator gives no force (coefficients.NEEDED)
FORCES = """\
[LONGITUDINAL_COEFFICIENTS]
PCX1 = 1.6
PDX1 = 2.5
PKX1 = 50
[LATERAL_COEFFICIENTS]
PCY1 = 1.5
PDY1 = 2.5
PKY1 = -50
PKY2 = 2
"""


def write(tmp_path: Path, text: str, name: str = "t.tir") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def fsae_text() -> str:
    return shipped_tyre_path("FSAE_Defaults.tir").read_text()


def line_of(text: str, needle: str) -> int:
    for i, line in enumerate(text.splitlines(), start=1):
        if needle in line:
            return i
    raise AssertionError(needle)


# --- syntax ---------------------------------------------------------------------------------


def test_shipped_files_read():
    for name in ("FSAE_Defaults.tir", "MagicFormula61_Parameters.tir", "FSAE_Defaults_PKX2_0.tir"):
        tir = read_tir(shipped_tyre_path(name))
        assert tir.fittyp == 61
        assert tir["FNOMIN"] > 0
    fsae = read_tir(shipped_tyre_path("FSAE_Defaults.tir"))
    assert fsae["PKY1"] == -45.0
    assert fsae["TYRESIDE"] == "Left"
    assert fsae.tyre_side == "left"
    assert fsae.units["ANGLE"] == "radians"
    # MASS appears in [UNITS] (a unit) and [INERTIA] (a number): they do not clash.
    assert fsae.units["MASS"] == "kg"
    assert fsae["MASS"] == 9.3
    assert fsae.sections["PKY1"] == "LATERAL_COEFFICIENTS"


def test_comments_quotes_and_case(tmp_path):
    text = MINIMAL + (
        "$ a whole-line dollar comment\n"
        "! a whole-line bang comment\n"
        "[LONGITUDINAL_COEFFICIENTS]\n"
        "pdx1 = 1.25   $ trailing dollar comment\n"
        "Pcx1 = 1.6 ! trailing bang comment\n"
        "PKX1=20$no spaces\n"
        "PEX1 = 1.0D-1\n"
        "[MODEL]\n"
        "PROPERTY_FILE_FORMAT = 'US$ER!'   $ comment chars inside quotes are kept\n"
        "TYRESIDE = RIGHT\n"
    )
    tir = read_tir(write(tmp_path, text))
    assert tir["PDX1"] == 1.25
    assert tir["pdx1"] == 1.25  # lookups are case-insensitive too
    assert tir["PCX1"] == 1.6
    assert tir["PKX1"] == 20.0
    assert tir["PEX1"] == pytest.approx(0.1)
    assert tir["PROPERTY_FILE_FORMAT"] == "US$ER!"
    assert tir.tyre_side == "right"


def test_blank_value_is_missing_and_takes_the_default(tmp_path):
    text = MINIMAL + FORCES.replace("PKY1 = -50", "PKY4 =    $ blank\nPKY1 = -20") + "[MODEL]\nROAD_INCREMENT =\n"
    tir = read_tir(write(tmp_path, text))
    assert "ROAD_INCREMENT" not in tir
    assert "PKY4" not in tir
    coeffs = tir.coefficients()
    assert coeffs["PKY4"] == 2.0
    assert coeffs["PKY1"] == -20.0


def test_defaults_for_a_minimal_file(tmp_path):
    """A file with the required data and the force coefficients of NEEDED gets MF-Tyre's
    defaults for everything else (one without NEEDED is refused: tests/inputs)."""
    tir = read_tir(write(tmp_path, MINIMAL + FORCES))
    coeffs = tir.coefficients()
    assert set(coeffs) == set(NAMES)
    assert coeffs["INFLPRES"] == 200000.0  # taken from NOMPRES
    for name in NAMES:
        if name in ("FNOMIN", "UNLOADED_RADIUS", "NOMPRES", "INFLPRES") or name in NEEDED:
            continue
        assert coeffs[name] == DEFAULTS[name], name
    scaling = [n for n in NAMES if n.startswith("L") and n not in ("LONGVL", "LMUV")]
    assert all(coeffs[n] == 1.0 for n in scaling)
    assert coeffs["LMUV"] == 0.0
    assert coeffs["PKY4"] == 2.0
    assert coeffs["PKY3"] == 0.0 and coeffs["QBZ1"] == 0.0
    assert coeffs["LONGVL"] == 16.7
    assert tir.tyre_side == "left"
    # a tyre of defaults but for the needed force coefficients is finite
    m = MagicFormula.from_tir(tir.path)
    assert all(math.isfinite(v) for v in m.steady_state(4000.0, 0.1, 0.1, 0.02))


def test_inflpres_only_gives_nompres(tmp_path):
    text = MINIMAL.replace("NOMPRES = 200000", "INFLPRES = 180000")
    tir = read_tir(write(tmp_path, text))
    assert tir["NOMPRES"] == 180000.0


def test_lfz0_alias(tmp_path):
    text = MINIMAL + FORCES + "[SCALING_COEFFICIENTS]\nLFZ0 = 1.2\n"
    tir = read_tir(write(tmp_path, text))
    assert tir["LFZO"] == 1.2
    assert tir.coefficients()["LFZO"] == 1.2


def test_tables_are_kept(tmp_path):
    text = MINIMAL + (
        "[SHAPE]\n"
        "{radial width}\n"
        " 1.0 0.0\n"
        " 1.0 0.4   $ comment after a row\n"
        " 0.9 0.9\n"
        "[SCALING_COEFFICIENTS]\n"
        "LMUX = 0.9\n"
    )
    tir = read_tir(write(tmp_path, text))
    assert tir.tables["SHAPE"] == [(1.0, 0.0), (1.0, 0.4), (0.9, 0.9)]
    assert tir["LMUX"] == 0.9


# --- errors ---------------------------------------------------------------------------------


def test_malformed_number_names_file_line_and_key(tmp_path):
    text = fsae_text().replace("PDX1                     =    2.5", "PDX1                     =    abc")
    path = write(tmp_path, text, "my.tir")
    lineno = line_of(text, "PDX1 ")
    with pytest.raises(TirError) as err:
        read_tir(path)
    msg = str(err.value)
    assert f"my.tir, line {lineno}: PDX1: 'abc' is not a number" in msg
    assert str(path) in msg


@pytest.mark.parametrize(
    ("bad_line", "expected"),
    [
        ("this line has no equals sign", "no '='"),
        ("PDX2 = 'unterminated", "unterminated quoted string"),
        ("PDX3 = '1.5'", "expected a number"),
        ("PDX3 = 1.5 2.5", "'1.5 2.5' is not a number"),
        ("FILE_TYPE = 'tir' extra", "unexpected text"),
        ("BAD KEY = 1", "not a valid key name"),
        ("[BROKEN", "malformed section header"),
        ("PDX3 = nan", "not a finite number"),
    ],
)
def test_malformed_lines(tmp_path, bad_line, expected):
    text = MINIMAL + "[LONGITUDINAL_COEFFICIENTS]\n" + bad_line + "\n"
    lineno = len(text.splitlines())
    with pytest.raises(TirError, match=expected) as err:
        read_tir(write(tmp_path, text))
    assert f"line {lineno}" in str(err.value)


def test_non_numeric_table_row(tmp_path):
    text = MINIMAL + "[SHAPE]\n{radial width}\n 1.0 0.0\n one two\n"
    with pytest.raises(TirError, match=r"line 12: expected a numeric table row"):
        read_tir(write(tmp_path, text))


@pytest.mark.parametrize("fittyp", ["6", "21", "52", "61.5"])
def test_unsupported_fittyp(tmp_path, fittyp):
    text = MINIMAL.replace("FITTYP = 61", f"FITTYP = {fittyp}")
    with pytest.raises(TirError, match=r"line 2: FITTYP = .*only MF 6.1/6.2"):
        read_tir(write(tmp_path, text))


def test_fittyp_62_is_accepted(tmp_path):
    text = MINIMAL.replace("FITTYP = 61", "FITTYP = 62")
    assert read_tir(write(tmp_path, text)).fittyp == 62


def test_missing_fittyp(tmp_path):
    text = MINIMAL.replace("FITTYP = 61", "")
    with pytest.raises(TirError, match="FITTYP is missing"):
        read_tir(write(tmp_path, text))


@pytest.mark.parametrize("name", ["FNOMIN", "UNLOADED_RADIUS"])
def test_missing_required_value(tmp_path, name):
    text = "\n".join(line for line in MINIMAL.splitlines() if not line.startswith(name))
    with pytest.raises(TirError, match=f"{name} is missing"):
        read_tir(write(tmp_path, text))


def test_missing_pressure(tmp_path):
    text = MINIMAL.replace("NOMPRES = 200000", "")
    with pytest.raises(TirError, match="NOMPRES is missing"):
        read_tir(write(tmp_path, text))


@pytest.mark.parametrize(
    ("old", "new", "name"),
    [
        ("FNOMIN = 4000", "FNOMIN = 0", "FNOMIN"),
        ("FNOMIN = 4000", "FNOMIN = -10", "FNOMIN"),
        ("UNLOADED_RADIUS = 0.3", "UNLOADED_RADIUS = 0", "UNLOADED_RADIUS"),
        ("NOMPRES = 200000", "NOMPRES = -1", "NOMPRES"),
    ],
)
def test_non_physical_values(tmp_path, old, new, name):
    text = MINIMAL.replace(old, new)
    with pytest.raises(TirError, match=rf"line \d+: {name} = .* must be > 0"):
        read_tir(write(tmp_path, text))


def test_bad_tyreside(tmp_path):
    with pytest.raises(TirError, match="TYRESIDE"):
        read_tir(write(tmp_path, MINIMAL + "[MODEL]\nTYRESIDE = 'MIDDLE'\n"))


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.tir"
    with pytest.raises(TirError, match="nowhere.tir") as err:
        read_tir(path)
    assert "not found" in str(err.value)
    with pytest.raises(TirError, match="nowhere.tir"):
        MagicFormula.from_tir(path)
    assert isinstance(err.value, EvdiffInputError)


# --- units ----------------------------------------------------------------------------------


def test_unit_conversion_to_si(tmp_path):
    """A copy of FSAE_Defaults in mm, kN, deg must evaluate exactly like the SI file."""
    si_text = fsae_text()
    edits = {
        "'meter'": "'mm'",
        "'newton'": "'kN'",
        "'radians'": "'deg'",
        "UNLOADED_RADIUS          =    0.26": "UNLOADED_RADIUS          =    260",
        "FNOMIN                   =    1000": "FNOMIN                   =    1.0",
        # 85000 Pa = 8.5e-5 kN/mm^2
        "INFLPRES                 =    85000": "INFLPRES                 =    8.5e-5",
        "NOMPRES                  =    85000": "NOMPRES                  =    8.5e-5",
        "LONGVL                   =    11.1": "LONGVL                   =    11100",
        "VXLOW                    =    1 ": "VXLOW                    =    1000 ",
        # 200000 N/m = 0.2 kN/mm
        "VERTICAL_STIFFNESS       =    200000": "VERTICAL_STIFFNESS       =    0.2",
        "ALPMIN                   =    -1.5": "ALPMIN                   =    -85.94366926962348",
        "FZMAX                    =    2000": "FZMAX                    =    2",
    }
    text = si_text
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new)
    converted = read_tir(write(tmp_path, text, "mm.tir"))
    reference = read_tir(write(tmp_path, si_text, "si.tir"))
    for key in ("UNLOADED_RADIUS", "FNOMIN", "INFLPRES", "NOMPRES", "LONGVL", "VXLOW",
                "VERTICAL_STIFFNESS", "ALPMIN", "FZMAX"):
        assert converted[key] == pytest.approx(reference[key], rel=1e-12), key
    # MF coefficients are non-dimensional: untouched.
    assert converted["PKY1"] == reference["PKY1"]
    assert converted["PHY1"] == reference["PHY1"]
    a = MagicFormula.from_tir(converted.path)
    b = MagicFormula.from_tir(reference.path)
    np.testing.assert_allclose(a.params, b.params, rtol=1e-12)
    np.testing.assert_allclose(
        a.steady_state(900.0, 0.08, 0.05, 0.01), b.steady_state(900.0, 0.08, 0.05, 0.01), rtol=1e-10
    )


def test_inch_and_lbf(tmp_path):
    # a plausible tyre in inch and lbf (a radius of 0.3 inch is refused as implausible)
    text = (MINIMAL.replace("[MODEL]", "[UNITS]\nLENGTH = 'inch'\nFORCE = 'lbf'\n[MODEL]")
            .replace("UNLOADED_RADIUS = 0.3", "UNLOADED_RADIUS = 12").replace("FNOMIN = 4000", "FNOMIN = 900")
            .replace("NOMPRES = 200000", "NOMPRES = 30"))
    tir = read_tir(write(tmp_path, text))
    assert tir["UNLOADED_RADIUS"] == pytest.approx(12 * 0.0254)
    assert tir["FNOMIN"] == pytest.approx(900 * 4.4482216152605)
    assert tir["NOMPRES"] == pytest.approx(30 * 4.4482216152605 / 0.0254**2)


def test_explicit_pressure_unit(tmp_path):
    text = MINIMAL.replace("[MODEL]", "[UNITS]\nLENGTH = 'mm'\nPRESSURE = 'bar'\n[MODEL]")
    text = text.replace("NOMPRES = 200000", "NOMPRES = 2.0").replace("UNLOADED_RADIUS = 0.3", "UNLOADED_RADIUS = 300")
    tir = read_tir(write(tmp_path, text))
    assert tir["NOMPRES"] == pytest.approx(200000.0)
    assert tir["UNLOADED_RADIUS"] == pytest.approx(0.3)


@pytest.mark.parametrize("kind", ["LENGTH", "FORCE", "ANGLE", "MASS", "TIME", "PRESSURE"])
def test_unknown_unit(tmp_path, kind):
    text = MINIMAL.replace("[MODEL]", f"[UNITS]\n{kind} = 'furlong'\n[MODEL]")
    with pytest.raises(TirError, match=rf"line 2: unknown {kind} unit 'furlong'"):
        read_tir(write(tmp_path, text))


# --- overrides -------------------------------------------------------------------------------


def test_overrides_and_unknown_names():
    m = MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults.tir"), lmux=0.6, LMUY=0.7)
    assert m.coefficient("LMUX") == 0.6
    assert m.coefficient("lmuy") == 0.7
    with pytest.raises(EvdiffInputError, match="LMUZ"):
        MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults.tir"), LMUZ=0.6)
    with pytest.raises(EvdiffInputError, match="LMUX = 0 must be > 0"):
        MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults.tir"), LMUX=0.0)
    with pytest.raises(EvdiffInputError, match="not a number"):
        m.with_scaling(LMUX="high")
