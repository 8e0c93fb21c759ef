"""``evdiff reproduce`` end to end (once per module with the default car, once with two cars
and no sensitivity): the files exist and are complete, no NaN reaches evdiff's columns, and
every verdict REPORT.md prints follows from the run's numbers (recomputed here from runs.csv /
sensitivity_runs.csv, not read from the report)."""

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
from evdiff.experiments import published as P
from evdiff.experiments.paper import CONTROLLERS, PAPER_CARS, SCENARIOS, TABLE2_COLUMNS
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


CAR = PAPER_CARS[0]


def test_table2_csv(results):
    df = pd.read_csv(results[0] / "table2.csv")
    assert set(df.columns) == {"vehicle", *TABLE2_COLUMNS, "e_beta_paper", "e_beta_ratio", "e_r_paper", "e_r_ratio"}
    assert list(df.vehicle.unique()) == list(PAPER_CARS)
    assert len(df) == len(SCENARIOS) * len(CONTROLLERS) * len(PAPER_CARS) == 12 * len(PAPER_CARS)
    for car in PAPER_CARS:
        mine = df[df.vehicle == car]
        assert set(zip(mine.scenario, mine.controller)) == {(s, c) for s in SCENARIOS for c in CONTROLLERS}
    assert not df[[c for c in TABLE2_COLUMNS if c != "t_loss_s"]].isna().any().any()
    assert df["stable"].dtype == bool
    assert all(math.isfinite(x) and x >= 0 for x in pd.concat([df["e_beta"], df["e_r"]]))
    # t_loss_s is empty exactly for the stable runs, a time inside the run for the others
    assert all(math.isnan(t) == s for t, s in zip(df["t_loss_s"], df["stable"]))
    assert all(s or 0.0 < t <= 20.0 for t, s in zip(df["t_loss_s"], df["stable"]))


def test_table2_paper_column_and_ratio(results):
    """The paper's column holds the published Table 2 (read here from the shipped file with
    the csv module, not pandas' reader) exactly where the paper gives a number, and the
    ratio is evdiff's value over it."""
    import csv

    rows = [r for r in csv.reader(line for line in P.TABLE2_FILE.read_text().splitlines()
                                  if not line.startswith("#"))]
    head, published = rows[0], {(r[0], r[1]): r for r in rows[1:]}
    df = pd.read_csv(results[0] / "table2.csv")
    for row in df.itertuples():
        pub = published.get((row.scenario, row.controller))
        for m, col in (("e_beta", "e_beta_rad"), ("e_r", "e_r_radps")):
            paper, ratio = getattr(row, f"{m}_paper"), getattr(row, f"{m}_ratio")
            if pub is None:
                assert math.isnan(paper) and math.isnan(ratio)
            else:
                assert paper == float(pub[head.index(col)])
                assert ratio == pytest.approx(getattr(row, m) / paper, rel=1e-12)
    assert df["e_r_paper"].notna().sum() == len(published) * len(PAPER_CARS) == 6 * len(PAPER_CARS)


@pytest.mark.parametrize("car", PAPER_CARS)
def test_runs_csv_agrees_with_table2(results, car):
    runs = pd.read_csv(results[0] / car / "runs.csv")
    table = pd.read_csv(results[0] / "table2.csv")
    table = table[table.vehicle == car]
    assert len(runs) == 12
    assert not runs.drop(columns="t_loss_s").isna().any().any()
    merged = table.merge(runs, on=["scenario", "controller"], suffixes=("", "_runs"))
    assert len(merged) == 12
    for col in ("e_beta", "e_r", "t_loss_s"):
        assert merged[col].tolist() == pytest.approx(merged[f"{col}_runs"].tolist(), rel=1e-9, nan_ok=True)
    assert merged["stable"].tolist() == merged["stable_runs"].tolist()


def test_table2_md_in_report(results, report):
    md = (results[0] / "table2.md").read_text()
    assert md.count("\n") == 14  # header, rule, 12 rows
    assert md.strip() in report
    df = pd.read_csv(results[0] / "table2.csv")
    df = df[df.vehicle == CAR].set_index(["scenario", "controller"])
    row = df.loc[("step-0.1", "side-slip-pid")]
    assert f"| {row.e_r_paper:.5f} | {row.e_r:.5f} ({row.e_r_ratio:.2f}x) |" in md


def test_figures(results):
    folder = results[0] / CAR / "figures"
    expected = {f"{sc}_{sig}.png" for sc in SCENARIOS for sig, _ in F.SIGNALS}
    assert len(expected) == F.figure_count() == 16
    assert {p.name for p in folder.glob("*.png")} == expected
    for name in expected:
        data = (folder / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, name


def test_report_has_every_claim_and_section(report):
    table = R.parse_claims_table(report)
    assert set(table) == {R.PAPER_COLUMN, *PAPER_CARS}
    verdicts = table[CAR]
    assert set(verdicts) == {c.id for c in C.CLAIMS}
    assert set(verdicts.values()) <= {"reproduced", "not reproduced"}
    headings = ("## 1. Table 2", "## 2. The paper's claims", "## 3. What each car can reach", "## 4. The grip window",
                "## 5. Sensitivity", "## 6. Why", "## 7. Figures", "## 8. The paper's controller",
                "## 9. Parameters used")
    at = [report.index(h) for h in headings]
    assert at == sorted(at)  # results first, the parameters last
    assert not re.search(r"\bnan\b", report, re.IGNORECASE)  # no NaN anywhere
    assert "chassis.mass_kg" in report and "paper (Table 1)" in report and "chosen" in report
    for sc in SCENARIOS:
        for sig, _ in F.SIGNALS:
            assert f"{CAR}/figures/{sc}_{sig}.png" in report


def test_report_verdicts_follow_from_numbers(results, report):
    recs = records_from_frame(pd.read_csv(results[0] / CAR / "runs.csv"))
    expected = {c.id: c.verdict for c in C.evaluate(recs)}
    table = R.parse_claims_table(report)
    assert table[CAR] == expected
    n_ok = sum(v == "reproduced" for v in expected.values())
    assert f"**`{CAR}`: {n_ok} of {len(expected)} claims" in report
    on_paper = P.claims_on_paper()
    assert table[R.PAPER_COLUMN] == {cid: R._paper_verdict(c) for cid, c in on_paper.items()}


@pytest.mark.parametrize("car", PAPER_CARS)
def test_some_verdicts_directly_from_table2(results, report, car):
    """Independent of claims.py: the verdicts that only need table2.csv, for each car."""
    df = pd.read_csv(results[0] / "table2.csv")
    df = df[df.vehicle == car].set_index(["scenario", "controller"])
    verdicts = R.parse_claims_table(report)[car]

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
    labels, matrix = R.parse_sensitivity_matrix(report, CAR)
    points = S.grid(load_vehicle("fsae-ev"))
    assert labels == [p.label for p in points]
    assert set(matrix) == {c.id for c in C.CLAIMS}
    assert all(len(v) == len(points) for v in matrix.values())
    runs = pd.read_csv(out / CAR / "sensitivity_runs.csv")
    assert not runs.drop(columns="t_loss_s").isna().any().any()  # t_loss_s: empty for a stable run
    assert (runs["t_loss_s"].isna() == runs["stable"]).all()
    assert len(runs) == 12 * len(points)
    for i, p in enumerate(points):
        recs = records_from_frame(runs[runs["point"] == p.label].drop(
            columns=["point", "road_friction_scale", "front_fraction", "lky", "slip_limit"]))
        got = {c.id: c.holds for c in C.evaluate(recs)}
        assert {cid: col[i] for cid, col in matrix.items()} == got, p.label
    long = pd.read_csv(out / CAR / "sensitivity.csv")
    assert len(long) == len(points) * len(C.CLAIMS)
    for row in long.itertuples():
        assert matrix[row.claim][labels.index(row.point)] == bool(row.holds)
    # the 'as run' column is the main run
    own = [p for p in points if S.is_own_point(p, load_vehicle("fsae-ev"))]
    assert len(own) == 1
    j = points.index(own[0])
    main = {c: v == "reproduced" for c, v in R.parse_claims_table(report)[CAR].items()}
    assert {cid: col[j] for cid, col in matrix.items()} == main


def test_terminal_summary(results):
    stdout = results[1].stdout
    assert "claims reproduced" in stdout and "Table 2" in stdout and "paper" in stdout
    for sc in SCENARIOS:
        assert sc in stdout


def _paragraphs(report: str) -> list[str]:
    return [b.strip() for b in report.split("\n\n") if b.strip() and not b.strip().startswith("#")]


def _assert_no_machine_path(report: str, *folders) -> None:
    from pathlib import Path

    for folder in (PRESET_DIR, Path.cwd(), Path.home(), *folders):
        assert str(Path(folder).resolve()) not in report and str(folder) not in report, folder
    assert not re.search(r"(?<![\w.])/(tmp|home|work|usr|root)/", report)


def test_report_no_machine_path_no_repeated_paragraph(results, report):
    """The default report names its car without a path of the machine and says every
    paragraph once."""
    _assert_no_machine_path(report, results[0])
    paras = _paragraphs(report)
    assert len(paras) == len(set(paras))


@pytest.fixture(scope="module")
def two_cars(tmp_path_factory):
    """The preset and a user's copy of it with an edited mass, side by side (no sensitivity:
    the second car adds only its 12 + 4 runs and its figures)."""
    tmp = tmp_path_factory.mktemp("two-cars")
    text = (PRESET_DIR / "fsae-ev.yaml").read_text()
    text, n = re.subn(r"mass_kg: 318\.0 *#[^\n]*", "mass_kg: 300.0  # Table 1; weighed with the new battery", text)
    assert n == 1
    path = tmp / "my-car.yaml"
    path.write_text(text)
    out = tmp / "res"
    res = runner.invoke(app, ["reproduce", "--vehicle", f"fsae-ev,{path}", "--out", str(out), "--no-sensitivity"])
    assert res.exit_code == 0, res.output
    return tmp, out, (out / "REPORT.md").read_text()


def test_two_cars_side_by_side(two_cars):
    """Both cars' results stand beside the paper's, each verdict follows from that car's own
    runs.csv, and the second car (same name) gets a label of its own."""
    _, out, report = two_cars
    df = pd.read_csv(out / "table2.csv")
    assert list(df.vehicle.unique()) == ["fsae-ev", "fsae-ev-2"] and len(df) == 24
    table = R.parse_claims_table(report)
    assert set(table) == {R.PAPER_COLUMN, "fsae-ev", "fsae-ev-2"}
    for label in ("fsae-ev", "fsae-ev-2"):
        recs = records_from_frame(pd.read_csv(out / label / "runs.csv"))
        assert table[label] == {c.id: c.verdict for c in C.evaluate(recs)}
        assert len(list((out / label / "figures").glob("*.png"))) == F.figure_count()
    heavy = df[df.vehicle == "fsae-ev"].set_index(["scenario", "controller"])
    light = df[df.vehicle == "fsae-ev-2"].set_index(["scenario", "controller"])
    assert (heavy["e_beta"] != light["e_beta"]).any()  # the mass reached the second car's runs
    assert "Not run (`--no-sensitivity`)" in report
    assert not (out / "fsae-ev" / "sensitivity.csv").exists()
    assert not (out / "fsae-ev" / "grip_window.csv").exists()


def test_origin_column_of_an_edited_file(two_cars):
    """A user's edited mass shows as changed from the shipped preset, although the comment
    copied from the preset still says "Table 1"; the preset's own row says paper."""
    _, _, report = two_cars
    row = next(line for line in report.splitlines() if line.startswith("| `chassis.mass_kg` |"))
    cells = [c.strip() for c in row.split("|")[1:-1]]
    assert cells[1:5] == ["318.0", "paper (Table 1)", "300.0", "changed from preset `fsae-ev` (318.0)"]
    assert "weighed with the new battery" in cells[5]
    yaw = next(line for line in report.splitlines() if line.startswith("| `chassis.yaw_inertia_kgm2` |"))
    assert yaw.count("paper (Table 1)") == 2


def test_two_car_report_no_machine_path_no_repeated_paragraph(two_cars):
    tmp, _, report = two_cars
    _assert_no_machine_path(report, tmp)
    assert "the file `my-car.yaml`" in report and "the shipped preset `fsae-ev`" in report
    paras = _paragraphs(report)
    assert len(paras) == len(set(paras))


def test_repeated_paragraph_replaced_by_a_pointer():
    """A paragraph two cars share word for word is written once; the second place points to
    the first by its headings; different paragraphs are left alone."""
    lines = ["## 6. Why", "", "### `a`", "", "Same text.", "", "Own text a.", "", "### `b`", "", "Same text.", "",
             "Own text b.", ""]
    out = R.unique_paragraphs(lines)
    text = "\n".join(out)
    paras = _paragraphs(text)
    assert paras.count("Same text.") == 1 and "Own text a." in paras and "Own text b." in paras
    assert len(paras) == len(set(paras))
    assert 'under `b`, as under `a`' in text


def test_vehicle_list_forms():
    """--vehicle repeated, a comma list, one name or nothing (the paper's cars)."""
    from evdiff.experiments.reproduce import vehicle_list

    assert vehicle_list(None) == list(PAPER_CARS)
    assert vehicle_list("fsae-ev") == ["fsae-ev"]
    assert vehicle_list(["fsae-ev, fsae-ev-lsd", "x.yaml"]) == ["fsae-ev", "fsae-ev-lsd", "x.yaml"]


def test_output_folder_checked_first(tmp_path):
    """An --out that is a file fails with one line before any run."""
    target = tmp_path / "file"
    target.write_text("")
    res = runner.invoke(app, ["reproduce", "--out", str(target), "--no-sensitivity"])
    assert res.exit_code == 2 and res.stderr.startswith("error: ") and "not a folder" in res.stderr


def test_bad_vehicle(tmp_path):
    res = runner.invoke(app, ["reproduce", "--vehicle", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert res.stderr.startswith("error: ") and "none.yaml" in res.stderr


def test_the_paper_controller_on_estimated_side_slip(results, report):
    """Section 8 runs the paper's four tests with the side-slip PID on automotive sensors and
    the EKF: each row agrees with an independent run, and the true-state column is the
    Table 2 run's own number."""
    from evdiff.simulation import Simulation

    est = pd.read_csv(results[0] / CAR / "estimated_side_slip.csv")
    assert list(est["scenario"]) == ["step-0.1", "step-0.12", "sine-0.1", "sine-0.13"]
    sol = Simulation("fsae-ev", "side-slip-pid", "step-0.1", sensors="automotive", estimator="ekf").solve()
    assert est["e_beta"][0] == pytest.approx(sol.metrics()["e_beta"], rel=1e-12)
    assert est["beta_estimate_rms_error_rad"][0] > 0.0
    section = report[report.index("## 8. The paper's controller on estimated side slip"):]
    table = pd.read_csv(results[0] / "table2.csv")
    pid = table[(table["scenario"] == "step-0.1") & (table["controller"] == "side-slip-pid")].iloc[0]
    assert f"| step-0.1 | {pid['e_beta']:.5f} | {est['e_beta'][0]:.5f} |" in section


def test_grip_window_follows_from_its_runs(results, report):
    """Each car's grip scan: the as-run column is the main run, each check recomputed here
    from runs.csv (independently of window.py's code), and the window printed is the run of
    all-true columns around the car's own grip."""
    from evdiff.experiments import window as W

    out = results[0]
    paper = P.paper_table2().set_index(["scenario", "controller"])
    for car in PAPER_CARS:
        df = pd.read_csv(out / car / "grip_window.csv")
        vehicle = load_vehicle(car)
        assert list(df["road_friction_scale"]) == W.grip_values(vehicle)
        own = df[df["own"]].iloc[0]
        assert own["road_friction_scale"] == vehicle.tyre.road_friction_scale
        runs = pd.read_csv(out / car / "runs.csv").set_index(["scenario", "controller"])
        ack_lost = {sc: not runs.loc[(sc, "ackermann"), "stable"] for sc in ("step-0.12", "sine-0.13")}
        others = runs.drop([("step-0.12", "ackermann"), ("sine-0.13", "ackermann")])
        assert bool(own["stability"]) == (all(ack_lost.values()) and bool(others["stable"].all()))
        ratios = [runs.loc[k, "e_beta"] / paper.loc[k, "e_beta"] for k in paper.index]
        assert bool(own["e_beta"]) == all(0.5 <= x <= 2.0 for x in ratios)
        ordered = all(runs.loc[(sc, "side-slip-pid"), m] < runs.loc[(sc, "ackermann"), m] < runs.loc[(sc, "equal-torque"), m]
                      for sc in ("step-0.1", "sine-0.1") for m in ("e_beta", "e_r"))
        assert bool(own["orders"]) == ordered
        verdicts = R.parse_claims_table(report)[car]
        assert own["claims_held"] == sum(v == "reproduced" for v in verdicts.values())
        assert df["all"].tolist() == df[list(W.CHECKS)].all(axis=1).tolist()
        section = R.section_of(report, 4, car)
        flags = df["all"].tolist()
        i = int(df.index[df["own"]][0])
        if not flags[i]:
            assert "does not keep all four at its own grip" in section
        else:
            lo = hi = i
            while lo > 0 and flags[lo - 1]:
                lo -= 1
            while hi < len(flags) - 1 and flags[hi + 1]:
                hi += 1
            assert (f"keeps all four from road_friction_scale {df['road_friction_scale'][lo]:g} to "
                    f"{df['road_friction_scale'][hi]:g}") in section
        # each check's own extent around the car's grip, recomputed from the csv's columns
        scale = df["road_friction_scale"]
        for key in W.CHECKS:
            ok = df[key].tolist()
            if not ok[i]:
                assert f"{key}: not at the car's own grip" in section
                continue
            lo = hi = i
            while lo > 0 and ok[lo - 1]:
                lo -= 1
            while hi < len(ok) - 1 and ok[hi + 1]:
                hi += 1
            low = (f"from {scale[lo]:g} (fails at {scale[lo - 1]:g})" if lo > 0 else
                   f"from {scale[lo]:g} or below (the scan's end)")
            high = (f"to {scale[hi]:g} (fails at {scale[hi + 1]:g})" if hi < len(ok) - 1 else
                    f"to {scale[hi]:g} or above (the scan's end)")
            assert f"{key} {low} {high}" in section, key
