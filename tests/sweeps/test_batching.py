"""A sweep's rows are the same whether its chunks run batched or one by one."""

from __future__ import annotations

import pandas as pd
import pytest

from evdiff.errors import EvdiffInputError
from evdiff.sweeps import Sweep


def test_batched_and_one_by_one_sweeps_store_the_same_rows(tiny_spec, tmp_path):
    """One chunk mixing two controllers (two batches), a run that fails to build (a 6.7 m
    wheelbase: its error row) and runs that lose stability early (high gain at low speed): every
    column but the wall time must be equal, value for value, with batching on and off; and
    a resumed sweep skips the runs of both."""
    spec = tiny_spec(grid={"vehicle.chassis.lf_m": [0.785, 5.9], "controller.side_slip.kp": [0.3, 3.0],
                           "scenario.speed_mps": [11.0]},
                     fixed={"scenario.amplitude_rad": 0.1}, chunk_size=8)
    frames = {}
    for size in (1, 16):
        sw = Sweep(spec)
        frames[size] = sw.run(tmp_path / f"out-{size}", executor="serial", batch_size=size)
        assert sw.summary.computed == 8 and sw.summary.chunks == 1
    one, batched = (frames[s].drop(columns="wall_time_s") for s in (1, 16))
    pd.testing.assert_frame_equal(one, batched, check_exact=True)
    # the chunk holds all three kinds of row
    assert one["error"].str.startswith("VehicleFileError").sum() == 4
    ok = one[one["error"].isna()]
    assert ok["stable"].any() and (~ok["stable"]).any(), ok[["controller", "controller.side_slip.kp", "cause"]]
    sw = Sweep(spec)
    sw.run(tmp_path / "out-16", executor="serial")
    assert sw.summary.computed == 0 and sw.summary.skipped == 8


def test_a_batch_size_below_one_is_refused_before_anything_runs(tiny_spec, tmp_path):
    """A sweep asked for batches of no runs stops with one error naming the bound, and
    writes nothing."""
    with pytest.raises(EvdiffInputError, match="batch_size must be a whole number >= 1"):
        Sweep(tiny_spec()).run(tmp_path / "out", executor="serial", batch_size=0)
    assert not (tmp_path / "out").exists()
