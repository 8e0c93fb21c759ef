"""``evdiff reproduce`` end to end (once per module): the files exist and are complete, no
NaN reaches a table, and every verdict REPORT.md prints follows from the run's numbers
(recomputed here from runs.csv / sensitivity_runs.csv, not read from the report)."""

from __future__ import annotations

import math
import re

import pandas as pd
import pytest
from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.experiments import claims as C
from evdiff.experiments import figures as F
from evdiff.experiments import report as R
from evdiff.experiments import sensitivity as S
from evdiff.experiments.paper import CONTROLLERS, SCENARIOS, TABLE2_COLUMNS
from evdiff.experiments.runs import records_from_frame
from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle

runner = CliRunner()


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "results"
    res = runner.invoke(app, ["reproduce", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out, res


@pytest.fixture(scope="module")
def report(results):
    return (results[0] / "REPORT.md").read_text()


def test_table2_csv(results):
    df = pd.read_csv(results[0] / "table2.csv")
    assert list(df.columns) == list(TABLE2_COLUMNS)
    assert len(df) == len(SCENARIOS) * len(CONTROLLERS) == 12
    assert set(zip(df.scenario, df.controller)) == {(s, c) for s in SCENARIOS for c in CONTROLLERS}
    assert not df.isna().any().any()
    assert df["stable"].dtype == bool
    assert all(math.isfinite(x) for x in df["t_loss"])
    assert all(math.isfinite(x) and x >= 0 for x in pd.concat([df["e_beta"], df["e_r"]]))
    assert all((t == -1.0) == s for t, s in zip(df["t_loss"], df["stable"]))


def test_runs_csv_agrees_with_table2(results):
    runs = pd.read_csv(results[0] / "runs.csv")
    table = pd.read_csv(results[0] / "table2.csv")
    assert len(runs) == 12
    assert not runs.isna().any().any()
    merged = table.merge(runs, on=["scenario", "controller"], suffixes=("", "_runs"))
    for col in ("e_beta", "e_r", "t_loss"):
        assert merged[col].tolist() == pytest.approx(merged[f"{col}_runs"].tolist(), rel=1e-9)
    assert merged["stable"].tolist() == merged["stable_runs"].tolist()


def test_table2_md_in_report(results, report):
    md = (results[0] / "table2.md").read_text()
    assert md.count("\n") == 14  # header, rule, 12 rows
    assert md.strip() in report


def test_figures(results):
    folder = results[0] / "figures"
    expected = {f"{sc}_{sig}.png" for sc in SCENARIOS for sig, _ in F.SIGNALS}
    assert len(expected) == F.figure_count() == 16
    assert {p.name for p in folder.glob("*.png")} == expected
    for name in expected:
        data = (folder / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, name


def test_report_has_every_claim_and_section(report):
    verdicts = R.parse_claims_table(report)
    assert set(verdicts) == {c.id for c in C.CLAIMS}
    assert set(verdicts.values()) <= {"reproduced", "not reproduced"}
    for heading in ("## 1. Parameters used", "## 2. Table 2", "## 3. The paper's claims", "## 4. Sensitivity",
                    "## 5. Why", "## 6. Figures"):
        assert heading in report
    assert not re.search(r"\bnan\b", report, re.IGNORECASE)  # no NaN anywhere
    assert "chassis.mass_kg" in report and "paper (Table 1)" in report and "chosen" in report
    for sc in SCENARIOS:
        for sig, _ in F.SIGNALS:
            assert f"figures/{sc}_{sig}.png" in report


def test_report_verdicts_follow_from_numbers(results, report):
    recs = records_from_frame(pd.read_csv(results[0] / "runs.csv"))
    expected = {c.id: c.verdict for c in C.evaluate(recs)}
    assert R.parse_claims_table(report) == expected
    n_ok = sum(v == "reproduced" for v in expected.values())
    assert f"**{n_ok} of {len(expected)} claims" in report


def test_some_verdicts_directly_from_table2(results, report):
    """Independent of claims.py: the verdicts that only need table2.csv."""
    df = pd.read_csv(results[0] / "table2.csv").set_index(["scenario", "controller"])
    verdicts = R.parse_claims_table(report)

    def best(sc, metric):
        rows = [(not df.loc[(sc, c), "stable"], df.loc[(sc, c), metric], c) for c in CONTROLLERS]
        return min(rows)[2]

    want = {
        "step0.12-ack-diverges": not df.loc[("step-0.12", "ackermann"), "stable"],
        "sine0.13-ack-diverges": not df.loc[("sine-0.13", "ackermann"), "stable"],
        "step0.1-beta": best("step-0.1", "e_beta") == "side-slip-pid",
        "step0.12-pid-closest": best("step-0.12", "e_r") == "side-slip-pid",
        "sine0.1-beta": best("sine-0.1", "e_beta") == "side-slip-pid",
        "sine0.1-yaw": best("sine-0.1", "e_r") == "side-slip-pid",
    }
    for cid, holds in want.items():
        assert verdicts[cid] == ("reproduced" if holds else "not reproduced"), cid


def test_sensitivity_table(results, report):
    out = results[0]
    labels, matrix = R.parse_sensitivity_matrix(report)
    points = S.grid(load_vehicle("fsae-ev"))
    assert labels == [p.label for p in points]
    assert set(matrix) == {c.id for c in C.CLAIMS}
    assert all(len(v) == len(points) for v in matrix.values())
    runs = pd.read_csv(out / "sensitivity_runs.csv")
    assert not runs.isna().any().any()
    assert len(runs) == 12 * len(points)
    for i, p in enumerate(points):
        recs = records_from_frame(runs[runs["point"] == p.label].drop(
            columns=["point", "road_friction_scale", "front_fraction", "lky", "slip_limit"]))
        got = {c.id: c.holds for c in C.evaluate(recs)}
        assert {cid: col[i] for cid, col in matrix.items()} == got, p.label
    long = pd.read_csv(out / "sensitivity.csv")
    assert len(long) == len(points) * len(C.CLAIMS)
    for row in long.itertuples():
        assert matrix[row.claim][labels.index(row.point)] == bool(row.holds)
    # the 'as run' column is the main run
    own = [p for p in points if S.is_own_point(p, load_vehicle("fsae-ev"))]
    assert len(own) == 1
    j = points.index(own[0])
    main = {c: v == "reproduced" for c, v in R.parse_claims_table(report).items()}
    assert {cid: col[j] for cid, col in matrix.items()} == main


def test_terminal_summary(results):
    stdout = results[1].stdout
    assert "claims reproduced" in stdout and "Table 2" in stdout
    for sc in SCENARIOS:
        assert sc in stdout


def test_user_vehicle_file(tmp_path):
    text = (PRESET_DIR / "fsae-ev.yaml").read_text()
    text, n = re.subn(r"mass_kg: 318\.0 *#[^\n]*", "mass_kg: 300.0  # weighed with the new battery", text)
    assert n == 1
    path = tmp_path / "my-car.yaml"
    path.write_text(text)
    out = tmp_path / "res"
    res = runner.invoke(app, ["reproduce", "--vehicle", str(path), "--out", str(out), "--no-sensitivity"])
    assert res.exit_code == 0, res.output
    report = (out / "REPORT.md").read_text()
    assert str(path.resolve()) in report
    assert "weighed with the new battery" in report and "fsae-ev preset: 318.0" in report
    assert "Not run (`--no-sensitivity`)" in report
    df = pd.read_csv(out / "table2.csv")
    assert len(df) == 12 and not df.isna().any().any()
    recs = records_from_frame(pd.read_csv(out / "runs.csv"))
    assert R.parse_claims_table(report) == {c.id: c.verdict for c in C.evaluate(recs)}
    assert not (out / "sensitivity.csv").exists()


def test_bad_vehicle(tmp_path):
    res = runner.invoke(app, ["reproduce", "--vehicle", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert res.stderr.startswith("error: ") and "none.yaml" in res.stderr


def test_the_paper_controller_on_estimated_side_slip(results, report):
    """Section 7 runs the paper's four tests with the side-slip PID on automotive sensors and
    the EKF: each row agrees with an independent run, and the true-state column is the
    Table 2 run's own number."""
    from evdiff.simulation import Simulation

    est = pd.read_csv(results[0] / "estimated_side_slip.csv")
    assert list(est["scenario"]) == ["step-0.1", "step-0.12", "sine-0.1", "sine-0.13"]
    sol = Simulation("fsae-ev", "side-slip-pid", "step-0.1", sensors="automotive", estimator="ekf").solve()
    assert est["e_beta"][0] == pytest.approx(sol.metrics()["e_beta"], rel=1e-12)
    assert est["beta_estimate_rms_error_rad"][0] > 0.0
    section = report[report.index("## 7. The paper's controller on estimated side slip"):]
    table = pd.read_csv(results[0] / "table2.csv")
    pid = table[(table["scenario"] == "step-0.1") & (table["controller"] == "side-slip-pid")].iloc[0]
    assert f"| step-0.1 | {pid['e_beta']:.5f} | {est['e_beta'][0]:.5f} |" in section
