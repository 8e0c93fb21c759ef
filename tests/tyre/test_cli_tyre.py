"""``evdiff tyre``: JSON equals the Python API, --plot writes a PNG, bad files exit 2."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.parameters.tyres import shipped_tyre_path
from evdiff.tyre import MagicFormula

runner = CliRunner()


def test_json_matches_the_api():
    args = ["tyre", "FSAE_Defaults.tir", "--fz", "1000", "--kappa", "0.1", "--alpha", "0.07"]
    result = runner.invoke(app, [*args, "--gamma", "0.01", "--vx", "12", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    fx, fy, mz = MagicFormula.from_tir(shipped_tyre_path("FSAE_Defaults.tir")).steady_state(1000.0, 0.1, 0.07, 0.01, 12.0)
    assert (data["fx_N"], data["fy_N"], data["mz_Nm"]) == (fx, fy, mz)
    assert data["fz_N"] == 1000.0 and data["kappa"] == 0.1 and data["alpha_rad"] == 0.07
    assert data["gamma_rad"] == 0.01 and data["vx_mps"] == 12.0 and data["pressure_Pa"] == 85000.0


def test_json_with_scaling_and_pressure():
    args = ["tyre", "MagicFormula61_Parameters.tir", "--fz", "5000", "--kappa", "-0.05",
            "--alpha", "-0.03", "--pressure", "230000", "--lmux", "0.6", "--lmuy", "0.7", "--json"]  # fmt: skip
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    m = MagicFormula.from_tir(shipped_tyre_path("MagicFormula61_Parameters.tir"), LMUX=0.6, LMUY=0.7)
    assert (data["fx_N"], data["fy_N"], data["mz_Nm"]) == m.steady_state(5000.0, -0.05, -0.03, pressure=230000.0)
    assert data["lmux"] == 0.6 and data["lmuy"] == 0.7


def test_table_output():
    result = runner.invoke(app, ["tyre", "FSAE_Defaults.tir", "--fz", "1000", "--kappa", "0.1"])
    assert result.exit_code == 0, result.output
    assert "Fx =" in result.stdout and "Fy =" in result.stdout and "Mz =" in result.stdout
    assert "N m" in result.stdout


def test_plot_writes_png(tmp_path):
    out = tmp_path / "curves.png"
    result = runner.invoke(app, ["tyre", "FSAE_Defaults.tir", "--plot", str(out)])
    assert result.exit_code == 0, result.output
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 10_000


def test_plot_api(tmp_path):
    out = MagicFormula.from_tir(shipped_tyre_path("MagicFormula61_Parameters.tir")).plot(tmp_path / "a.png", loads=[3000.0])
    assert out.stat().st_size > 0


def test_malformed_file_exits_2_with_line_number(tmp_path):
    bad = tmp_path / "bad.tir"
    bad.write_text("[MODEL]\nFITTYP = 61\n[VERTICAL]\nFNOMIN = 1OOO\n")
    result = runner.invoke(app, ["tyre", str(bad), "--fz", "1000", "--kappa", "0.1", "--alpha", "0.07"])
    assert result.exit_code == 2
    assert "line 4" in result.stderr
    assert "FNOMIN" in result.stderr
    assert result.stderr.startswith("error: ")
    assert "Traceback" not in result.output


@pytest.mark.parametrize(
    "args",
    [
        ["tyre", "no_such_tyre.tir"],
        ["tyre", "FSAE_Defaults.tir", "--lmux", "0"],
    ],
)
def test_bad_input_exits_2(args):
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert result.stderr.startswith("error: ")
