"""``evdiff sweep`` and ``evdiff stability-map`` through typer's CliRunner."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.sweeps import load_results

runner = CliRunner()


def test_sweep_runs_then_skips(tiny_spec, write_spec, tmp_path):
    spec = write_spec(tiny_spec(grid={"scenario.amplitude_rad": [0.05, 0.1, 0.7]}))
    out = tmp_path / "out"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "2", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "6 in the spec, 6 done now, 0 skipped" in res.stdout and "2 failed now" in res.stdout
    assert "runs/s" in res.stdout
    df = load_results(out)
    assert len(df) == 6 and df["error"].notna().sum() == 2
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--executor", "serial", "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["computed"] == 0 and summary["skipped"] == 6 and summary["total"] == 6
    assert len(load_results(out)) == 6


def test_sweep_input_errors_exit_2(write_spec, tmp_path):
    bad = write_spec("vehicle: fsae-ev\ngrid:\n  vehicle.chassis.mass: [300]\n", name="bad.yaml")
    res = runner.invoke(app, ["sweep", str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "bad.yaml, line 3" in res.output and "grid.vehicle.chassis.mass" in res.output
    assert "Traceback" not in res.output
    res = runner.invoke(app, ["sweep", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "no such sweep spec" in res.output
    ok = write_spec("vehicle: fsae-ev\n", name="ok.yaml")
    res = runner.invoke(app, ["sweep", str(ok), "--out", str(tmp_path / "o"), "--executor", "spark"])
    assert res.exit_code == 2 and "--executor" in res.output
    res = runner.invoke(app, ["sweep", str(ok), "--out", str(tmp_path / "o"), "--scheduler", "tcp://x:1"])
    assert res.exit_code == 2 and "--executor dask" in res.output


def test_stability_map_2x2(tmp_path):
    out = tmp_path / "map"
    res = runner.invoke(app, ["stability-map", "--controllers", "equal-torque,side-slip-pid", "--speeds", "10,15",
                              "--amplitudes", "0.05,0.1", "--duration", "2", "--out", str(out),
                              "--executor", "serial", "--no-progress"])
    assert res.exit_code == 0, res.output
    png, md = out / "stability_map.png", out / "stability_map.md"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    text = md.read_text()
    assert "| equal-torque |" in text and "| side-slip-pid |" in text and "10 m/s" in text
    df = load_results(out / "runs")
    assert len(df) == 8 and set(df["controller"]) == {"equal-torque", "side-slip-pid"}
    assert set(df["scenario.speed_mps"]) == {10.0, 15.0} and set(df["scenario.amplitude_rad"]) == {0.05, 0.1}
    res = runner.invoke(app, ["stability-map", "--speeds", "10,fast", "--out", str(out)])
    assert res.exit_code == 2 and "'fast' is not a number" in res.output
    # the same map again as SVG: the runs are already there (resumed), only the figure is new
    res = runner.invoke(app, ["stability-map", "--controllers", "equal-torque,side-slip-pid", "--speeds", "10,15",
                              "--amplitudes", "0.05,0.1", "--duration", "2", "--out", str(out),
                              "--executor", "serial", "--no-progress", "--figure-format", "svg"])
    assert res.exit_code == 0, res.output
    assert (out / "stability_map.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
    res = runner.invoke(app, ["stability-map", "--out", str(out), "--figure-format", "jpg"])
    assert res.exit_code == 2 and "--figure-format" in res.output and "png, pdf, svg" in res.output
