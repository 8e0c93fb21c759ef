"""A sweep gives the metrics of the same runs made one by one, records failing runs and
goes on, stores one row per run atomically and resumes without repeating a run."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from evdiff.controllers import make_controller
from evdiff.metrics import compute_metrics
from evdiff.parameters.vehicle import load_vehicle
from evdiff.scenarios import Scenario
from evdiff.simulation import simulate
from evdiff.sweeps import ProcessExecutor, ResultStore, Sweep, load_results
from evdiff.sweeps.runner import METRIC_COLUMNS


def one_by_one(spec: dict, run: dict):
    """The run made directly through the public API, from the spec's own words."""
    veh = {k.split(".", 1)[1]: v for k, v in run["params"].items() if k.startswith("vehicle.")}
    ctrl = {k.split(".", 1)[1]: v for k, v in run["params"].items() if k.startswith("controller.")}
    scen = {k.split(".", 1)[1]: v for k, v in run["params"].items() if k.startswith("scenario.")}
    vehicle = load_vehicle(spec["vehicle"], **veh)
    scenario = Scenario(**{**spec["scenario"], **scen})
    return compute_metrics(simulate(vehicle, make_controller(run["controller"], **ctrl), scenario))


@pytest.fixture(scope="module")
def executor():
    with ProcessExecutor(workers=2) as ex:
        yield ex


def test_same_metrics_as_runs_made_one_by_one(tiny_spec, tmp_path, executor):
    spec = tiny_spec(grid={"scenario.amplitude_rad": [0.05, 0.1],
                           "vehicle.tyre.road_friction_scale": [0.7],
                           "controller.side_slip.kp": [0.2, 0.5]},
                     fixed={"vehicle.chassis.mass_kg": 310.0}, chunk_size=3)
    sw = Sweep(spec)
    df = sw.run(tmp_path / "out", executor=executor)
    assert len(df) == len(sw.runs) == 8
    assert sw.summary.computed == 8 and sw.summary.chunks == 3 and sw.summary.failed == 0
    assert df["error"].isna().all()
    assert list(df["run_id"]) == [r["run_id"] for r in sw.runs]
    for run, (_, row) in zip(sw.runs, df.iterrows()):
        expect = one_by_one(spec, run)
        assert set(METRIC_COLUMNS) == set(expect), "runner.METRIC_COLUMNS out of date with compute_metrics"
        for key, value in expect.items():
            # a number that does not exist (t_loss_s of a stable run) is None, null in Parquet
            assert row[key] == value or (value is None and pd.isna(row[key])), (run["params"], key, row[key], value)
        for key, value in run["params"].items():
            assert row[key] == value
        assert row["controller"] == run["controller"]
    # the controllers differ, and a setting for the other one is harmless
    assert df["e_beta"].nunique() > 4


def test_a_sweep_over_the_controller_rate_matches_the_runs_made_one_by_one(tiny_spec, tmp_path, executor):
    """Each run builds its Simulation at its own sample time, in the same worker."""
    spec = tiny_spec(controllers=["side-slip-pid"],
                     grid={"vehicle.controllers.sample_time_s": [0.001, 0.002, 0.005]}, chunk_size=3)
    sw = Sweep(spec)
    df = sw.run(tmp_path / "out", executor=executor)
    assert sw.summary.chunks == 1 and df["error"].isna().all()
    for run, (_, row) in zip(sw.runs, df.iterrows()):
        for key, value in one_by_one(spec, run).items():
            assert row[key] == value or (value is None and pd.isna(row[key])), (run["params"], key)
    # a slower controller holds its torques longer: the side slip differs
    assert df["e_beta"].nunique() == 3


def test_failing_runs_are_recorded_and_the_rest_complete(tiny_spec, tmp_path, executor):
    # lf 5.9 m is a value its field takes, but with lr the wheelbase (6.665 m) is beyond any car's:
    # an error only the whole vehicle shows, so it is left to the run (single values are checked at load)
    spec = tiny_spec(controllers=["equal-torque"],
                     grid={"vehicle.chassis.lf_m": [0.785, 5.9], "scenario.amplitude_rad": [0.05, 0.7]},
                     chunk_size=4)
    sw = Sweep(spec)
    df = sw.run(tmp_path / "out", executor=executor)
    assert len(df) == 4 and sw.summary.failed == 3 and sw.summary.chunks == 1
    ok = df[df["error"].isna()]
    assert len(ok) == 1 and ok["stable"].all() and math.isfinite(ok["e_beta"].iloc[0])
    bad = df[df["error"].notna()].set_index(["vehicle.chassis.lf_m", "scenario.amplitude_rad"])
    assert bad.loc[(5.9, 0.05), "error"].startswith("VehicleFileError")
    assert "wheelbase" in bad.loc[(5.9, 0.05), "error"]
    assert bad.loc[(0.785, 0.7), "error"].startswith("ScenarioError")
    assert "0.6 rad" in bad.loc[(0.785, 0.7), "error"]
    assert (~bad["stable"]).all() and (bad["cause"] == "error").all() and bad["e_beta"].isna().all()
    # recorded runs are done: a re-run skips them
    sw.run(tmp_path / "out", executor="serial")
    assert sw.summary.computed == 0 and sw.summary.skipped == 4


def test_interrupted_then_resumed(tiny_spec, tmp_path):
    """KeyboardInterrupt after two stored chunks (the hook runs in the parent, between
    chunks); the re-run computes exactly the missing runs."""
    spec = tiny_spec(grid={"scenario.amplitude_rad": [0.04, 0.06, 0.08, 0.1, 0.12]}, chunk_size=2)
    out = tmp_path / "out"
    sw = Sweep(spec)

    def stop_after_two(info):
        if info["computed"] >= 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sw.run(out, executor="serial", on_chunk=stop_after_two)
    store = ResultStore(out)
    before = {p.name: p.read_bytes() for p in store.part_files()}
    assert len(before) == 2 and len(store.done_ids()) == 4

    df = sw.run(out, executor="serial")
    assert sw.summary.skipped == 4 and sw.summary.computed == len(sw.runs) - 4 == 6
    assert {p.name: p.read_bytes() for p in store.part_files() if p.name in before} == before
    raw = load_results(out)
    assert len(raw) == 10 and raw["run_id"].is_unique
    assert set(raw["run_id"]) == {r["run_id"] for r in sw.runs}
    assert list(df["run_index"]) == list(range(10))


def test_store_is_atomic_and_typed(tmp_path):
    store = ResultStore(tmp_path, {"run_id": "string", "x": "float", "ok": "bool", "n": "int"})
    (tmp_path / ".tmp-000009-dead.parquet").write_bytes(b"half a file")  # a killed writer
    assert store.clean_temporaries() == 1
    p = store.append([{"run_id": "a", "x": 1, "ok": True, "n": 2, "extra": "hi"},
                      {"run_id": "b", "x": None, "ok": None, "n": None}])
    assert p.name.startswith("part-000000-") and not list(tmp_path.glob(".tmp-*"))
    store.append([{"run_id": "c", "x": 2.5, "ok": False, "n": 3}])
    df = load_results(tmp_path)
    assert list(df["run_id"]) == ["a", "b", "c"] and df["x"].dtype == float
    assert pd.isna(df.loc[1, "x"]) and df.loc[0, "extra"] == "hi" and pd.isna(df.loc[2, "extra"])
    assert store.done_ids() == {"a", "b", "c"}
    assert len(pd.read_parquet(tmp_path)) == 3  # a plain Parquet dataset too


def test_unreadable_part_file_is_set_aside_and_its_runs_rerun(tiny_spec, tmp_path):
    out = tmp_path / "out"
    sw = Sweep(tiny_spec(chunk_size=2))
    sw.run(out, executor="serial")
    first = ResultStore(out).part_files()[0]
    first.write_bytes(b"PAR1 torn by a power cut")
    df = sw.run(out, executor="serial")
    assert sw.summary.computed == 2 and sw.summary.skipped == 2
    assert sw.summary.quarantined == [str(out / f"_corrupt-{first.name}")]
    assert len(df) == 4 and df["run_id"].is_unique and len(load_results(out)) == 4


def test_a_sweep_runs_its_controllers_on_the_spec_sensors_and_estimator(tiny_spec, tmp_path):
    """simulation: {sensors, estimator} in a spec: every run sees the car through them, as
    the same run made one by one does, and reports the estimation error."""
    spec = tiny_spec(simulation={"sensors": "automotive", "estimator": "ekf"}, grid={"scenario.amplitude_rad": [0.05]})
    df = Sweep(spec).run(tmp_path / "s", executor="serial", progress=False)
    assert len(df) == 2 and (df["side_slip_estimate_rms_error_rad"] > 0).all()
    row = df[df["controller"] == "side-slip-pid"].iloc[0]
    sc = Scenario(**{**spec["scenario"], "amplitude_rad": 0.05})
    direct = compute_metrics(simulate(load_vehicle("fsae-ev"), "side-slip-pid", sc, sensors="automotive",
                                      estimator="ekf"))
    assert row["e_beta"] == direct["e_beta"]
    # a run on other sensing is another run: its id differs, so a resumed sweep does not skip it
    assert Sweep(tiny_spec()).runs[0]["run_id"] != Sweep(spec).runs[0]["run_id"]


def test_pool_workers_run_blas_on_one_thread(executor):
    """Each process-pool worker limits its BLAS to one thread: the metrics' dot products of
    a long run's log would otherwise spread over every core in every worker and the
    workers fight for the cores (2 workers made a third of one worker's runs/s)."""
    from threadpoolctl import threadpool_info

    results = dict(executor.run_tasks(threadpool_info, {k: () for k in range(4)}))
    assert len(results) == 4
    for info in results.values():
        assert not isinstance(info, BaseException), info
        blas = [lib for lib in info if lib["user_api"] == "blas"]
        assert blas, info  # numpy's BLAS is loaded in a worker that has run evdiff
        assert all(lib["num_threads"] == 1 for lib in blas), blas
