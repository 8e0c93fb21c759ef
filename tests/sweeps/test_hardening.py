"""Sweeps under misuse: the results folder read by pandas and locked, a run that kills
its worker, a sweep killed with SIGKILL, an unreachable scheduler, a sweep where nothing
succeeds, an output folder that cannot be used."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from evdiff.cli import app
from evdiff.sweeps import ResultStore, Sweep, load_results

runner = CliRunner()
HERE = Path(__file__).parent
SRC = HERE.parents[1] / "src"
KILLER = "sweep_test_controllers:KillsItsWorker"


def test_pandas_reads_a_sweep_folder_and_a_second_sweep_into_it_is_refused(tiny_spec, write_spec, tmp_path):
    """The folder holds only Parquet parts besides '_'-named files, so pandas reads it
    as a dataset (the same rows as load_results); while one sweep holds the folder's lock
    a second one into it exits 2 naming the lock, and after it is released runs again."""
    out = tmp_path / "out"
    spec = tiny_spec()
    Sweep(spec).run(out, executor="serial")
    df = pd.read_parquet(out).sort_values("run_index").reset_index(drop=True)
    assert len(df) == 4 and df["run_id"].is_unique
    pd.testing.assert_frame_equal(df, load_results(out), check_dtype=False)

    holder = ResultStore(out)
    holder.lock()
    try:
        res = runner.invoke(app, ["sweep", str(write_spec(spec)), "--out", str(out), "--executor", "serial"])
        assert res.exit_code == 2 and "another sweep" in res.output and "_lock" in res.output, res.output
    finally:
        holder.unlock()
    res = runner.invoke(app, ["sweep", str(write_spec(spec)), "--out", str(out), "--executor", "serial"])
    assert res.exit_code == 0 and "0 done now, 4 skipped" in res.output, res.output


def test_a_run_that_kills_its_worker_is_stored_as_failed_and_the_others_are_saved(tiny_spec, write_spec, tmp_path):
    """Two of four runs SIGKILL their worker process (one chunk of four, two workers):
    those two are stored as failed (WorkerLost), the two healthy runs with their metrics,
    the exit code is 1; a re-run has nothing left to do and finishes."""
    spec = write_spec(tiny_spec(controllers=[KILLER], chunk_size=4,
                                grid={"controller.kill": [False, True], "scenario.amplitude_rad": [0.05, 0.1]}))
    out = tmp_path / "out"
    args = ["sweep", str(spec), "--out", str(out), "--workers", "2", "--no-progress", "--allow-import"]
    res = runner.invoke(app, args)
    assert res.exit_code == 1, res.output
    assert "2 runs killed the worker process" in res.output
    df = load_results(out).set_index(["controller.kill", "scenario.amplitude_rad"])
    assert len(df) == 4
    killed = df.loc[True]
    assert killed["error"].str.startswith("WorkerLost").all() and (killed["cause"] == "error").all()
    healthy = df.loc[False]
    assert healthy["error"].isna().all() and healthy["stable"].all() and (healthy["e_beta"] > 0).all()
    res = runner.invoke(app, args)
    assert res.exit_code == 0 and "0 done now, 4 skipped" in res.output, res.output


def _tagged_processes(tag: bytes) -> list[int]:
    """Pids of live processes whose environment holds ``tag`` (the sweep, its forkserver,
    resource tracker and workers all inherit it)."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if tag in (d / "environ").read_bytes():
                state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
                if state != "Z":
                    pids.append(int(d.name))
        except OSError:
            continue
    return pids


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_sweep_killed_with_sigkill_leaves_no_process(tiny_spec, write_spec, tmp_path):
    """`evdiff sweep` on two workers is SIGKILLed once its workers have stored a chunk;
    its forkserver, resource tracker and workers must be gone within ~5 s (they were
    alive minutes later before workers watched their parent)."""
    amps = [round(0.002 * (i + 1), 4) for i in range(300)]
    spec = write_spec(tiny_spec(controllers=["equal-torque"], chunk_size=2, grid={"scenario.amplitude_rad": amps}))
    out = tmp_path / "out"
    tag = f"EVDIFF_SWEEP_TEST_TAG={uuid.uuid4().hex}"
    env = {**os.environ, tag.split("=")[0]: tag.split("=")[1],
           "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    cli = "import sys; from evdiff.cli import main; sys.exit(main())"  # what the `evdiff` script runs
    proc = subprocess.Popen([sys.executable, "-c", cli, "sweep", str(spec), "--out", str(out),
                             "--workers", "2", "--no-progress"], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("part-*.parquet")) or len(_tagged_processes(tag.encode())) < 3:
            if proc.poll() is not None:
                pytest.fail(f"the sweep ended before it was killed: {proc.stderr.read().decode()[-2000:]}")
            if time.monotonic() > deadline:
                pytest.fail("no chunk stored within 120 s")
            time.sleep(0.02)
        children = [p for p in _tagged_processes(tag.encode()) if p != proc.pid]
        assert children  # forkserver, resource tracker, workers
        proc.kill()  # the sweep's process only: what it started must end by itself
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()
    deadline = time.monotonic() + 5.0
    while (left := _tagged_processes(tag.encode())) and time.monotonic() < deadline:
        time.sleep(0.1)
    for pid in left:  # do not leave them to the next test
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes of the killed sweep still alive after 5 s: {left}"


def test_unreachable_scheduler_is_one_line(tiny_spec, write_spec, tmp_path):
    """A --scheduler nobody listens at: one error line naming the address and the
    --timeout, exit 1, after about the timeout (not 30 s of connection logs)."""
    pytest.importorskip("distributed")
    spec = write_spec(tiny_spec())
    t0 = time.monotonic()
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(tmp_path / "o"), "--executor", "dask",
                              "--scheduler", "tcp://127.0.0.1:9", "--timeout", "1", "--no-progress"])
    assert res.exit_code == 1, res.output
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9 within 1 s" in res.output
    assert "Traceback" not in res.output and len(res.output.strip().splitlines()) <= 2
    assert time.monotonic() - t0 < 20


def test_nothing_succeeded_exits_nonzero_and_bad_out_costs_nothing(tmp_path):
    """A stability map whose every run is refused (side-slip-pid on a car with one axle motor:
    refused by each run; a negative speed is now refused at load, exit 2) says no run
    succeeded and exits 1; an --out below a file exits 2 before any run."""
    args = ["stability-map", "--amplitudes", "0.05", "--duration", "1", "--executor", "serial", "--no-progress"]
    res = runner.invoke(app, [*args, "--vehicle", "fsae-ev-lsd", "--controllers", "side-slip-pid", "--speeds", "10",
                              "--out", str(tmp_path / "m")])
    assert res.exit_code == 1, res.output
    assert "no run succeeded" in res.output
    assert load_results(tmp_path / "m" / "runs")["error"].notna().all()
    afile = tmp_path / "afile"
    afile.write_text("x")
    res = runner.invoke(app, [*args, "--controllers", "equal-torque", "--speeds", "10", "--out", str(afile / "m")])
    assert res.exit_code == 2 and "is a file" in res.output, res.output
