"""A sweep killed with SIGKILL half-way (the parent and its workers) and started again
completes without repeating a finished run and without losing one."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from evdiff.sweeps import ResultStore, Sweep, load_results

SCRIPT = r"""
import json, sys, time
from pathlib import Path
from evdiff.sweeps import Sweep

def main():
    spec, out, marker = json.loads(Path(sys.argv[1]).read_text()), sys.argv[2], Path(sys.argv[3])
    def hook(info):
        # the first chunk is on disk: say so, then stall like a long sweep until killed
        marker.write_text(str(info["path"]))
        time.sleep(120)
    Sweep(spec).run(out, executor="processes", workers=2, on_chunk=hook)

if __name__ == "__main__":
    main()
"""


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGKILL are POSIX")
def test_sigkill_then_resume(tiny_spec, tmp_path):
    spec = tiny_spec(grid={"scenario.amplitude_rad": [0.03, 0.05, 0.07, 0.09, 0.11, 0.13]}, chunk_size=2)
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    (tmp_path / "run.py").write_text(SCRIPT)
    out, marker = tmp_path / "out", tmp_path / "first-chunk-stored"
    proc = subprocess.Popen([sys.executable, str(tmp_path / "run.py"), str(tmp_path / "spec.json"), str(out),
                             str(marker)], start_new_session=True, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 90
        while not marker.exists():
            if proc.poll() is not None:
                pytest.fail(f"the sweep exited before storing a chunk: {proc.stderr.read().decode()}")
            if time.monotonic() > deadline:
                pytest.fail("no chunk stored within 90 s")
            time.sleep(0.02)
        # the sweep, its forkserver and workers share the new session's process group
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL

    store = ResultStore(out)
    before = {p.name: p.read_bytes() for p in store.part_files()}
    done = store.done_ids()
    assert len(before) == 1 and len(done) == 2  # the chunk in flight in the parent was lost, no more

    sw = Sweep(spec)
    total = len(sw.runs)
    assert total == 12
    df = sw.run(out, executor="serial")
    assert sw.summary.skipped == 2 and sw.summary.computed == total - 2
    after = {p.name: p.read_bytes() for p in store.part_files()}
    assert {k: after[k] for k in before} == before  # finished chunks untouched
    raw = load_results(out)
    assert len(raw) == total and raw["run_id"].is_unique
    assert set(raw["run_id"]) == {r["run_id"] for r in sw.runs}
    assert not list(out.glob(".tmp-*"))
    assert df["error"].isna().all() and len(df) == total
