"""Many runs through one compiled loop: :func:`solve_batch`.

Runs that share a plant, a driver and a controller kernel (and the sensing kernel, if they
sense) differ only in their arrays: parameters, initial state, settings, log. The compiled
loop (:func:`evdiff.simulation.loop.closed_loop`) takes a batch of them, row ``b`` of each
stacked array being run ``b``'s own, and runs them one after the other through the same
begin / control / finish as a run alone; a run alone *is* a batch of one. So a run's
numbers (every logged value, its status, its Runge-Kutta steps) are those of
``Simulation.solve()`` to the bit, whatever batch it is in, and a run that ends early (lost
stability, stopped) just ends: the next run of the batch begins.

What a batch saves is Python's work per run around the loop: one call into the compiled
code per batch, one log buffer per combination reused by its batches (a run alone allocates
its log and pays the page faults of writing it), and each run's log handed to its Solution
in column order, which the metrics read ~40 % faster than a row-ordered log (the values are
the same; only the memory order differs). What it cannot save is the loop itself, the same
work per run as alone: docs/sweeps.md gives the measured breakdown.

Grouping. Runs are batched together when their combination (plant, driver, controller
kernel, sensing kernel) is the same object and every array has the same shape (a kernel may
read an array's length, so nothing is padded); any other run makes a batch of its own. A
run with a Python controller (no compiled kernel) is solved alone, as before.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from evdiff.models.layout import ST_ROWS
from evdiff.simulation.loop import Workspace, run_batch
from evdiff.simulation.simulation import Simulation
from evdiff.solution import Solution

DEFAULT_BATCH_SIZE = 1
"""Runs per compiled call, by default: one, each run alone (chosen from measurement, not
from the design: on the quiet 2-core machine one worker made 168.7 runs/s one by one
against 161.3 in batches of 4 and 153.3 in batches of 16, best of 4 alternating rounds,
and 167.9 / 155.5 / 149.5 / 145.1 at 1 / 8 / 32 / 64 in benchmarks/RESULTS.md; the earlier
gains of 1.05-1.8x were measured at load 8-10, where the spread was as large as the effect.
A batch interleaves its runs sample by sample, so their states and logs (~45 MiB for 16
runs of 6 s) compete for the caches, and without vectorised transcendentals there is no
arithmetic to share. ``batch_size`` > 1 stays available and gives the same rows.)"""

MAX_BATCH_LOG_BYTES = 256 << 20
"""Largest log memory of one batch (chosen, 256 MiB: a sweep worker on a 2-core machine
with a few GiB keeps well clear of it); longer runs go in smaller batches, down to one."""


class _RunView(Workspace):
    """Run ``b``'s rows of a batch's stacked arrays, seen as that run's :class:`Workspace`
    (what :meth:`Simulation.solution` reads); its log rows are copied out of the batch's
    log buffer, in column order (Fortran): the metrics read the log column by column,
    ~40 % faster than across a row-ordered log (benchmarks/SWEEP_PROFILE.md), and the buffer
    is free for the next batch."""

    def __init__(self, arrays: dict, b: int):  # noqa: D107 - views of the batch
        for name, a in arrays.items():
            setattr(self, name, a[b])
        self._rows = np.asfortranarray(self.log[:int(self.status[ST_ROWS])])

    @property
    def rows(self) -> np.ndarray:
        return self._rows


_WS_FIELDS = ("x", "u", "aux", "dx", "work", "drv", "meas", "cmd")
_RUN_FIELDS = ("vp", "tp", "rp", "dp", "cp", "cs", "lim", "cfg")
_SENSE_FIELDS = ("sp", "ss", "ep", "es")


def _prepared(sim: Simulation) -> dict:
    """What one compiled run of ``sim`` needs, as ``Simulation.solve`` prepares it: the
    controller reset, the workspace from the initial state, the settings and the sensing."""
    c = sim.controller
    sim.reset_controller()
    sensing = sim._sensing()
    ws = Workspace(sim.initial_state(), 0, len(sim.logged))  # no log: the batch allocates it
    arrays = {n: getattr(ws, n) for n in _WS_FIELDS}
    # the controller's arrays copied: simulations sharing one controller object each keep their own reset
    arrays.update(vp=sim.vp, tp=sim.tp, rp=sim.rp, dp=sim.dp, cp=c.cp.copy(), cs=c.cs.copy(), lim=sim.lim,
                  cfg=sim.settings(),
                  status=ws.status, **{n: getattr(sensing, n) for n in _SENSE_FIELDS})
    key = (sim.plant, sim.scenario.drive, c.kernel, sensing.kernel, len(sim.logged), sim.log_rows,
           tuple((n, a.shape) for n, a in arrays.items()))
    return {"key": key, "arrays": arrays, "sensing": sensing.kernel, "log_rows": key[5]}


def solve_batch(sims: Sequence[Simulation], batch_size: int = DEFAULT_BATCH_SIZE) -> list[Solution]:
    """The :class:`~evdiff.solution.Solution` of every simulation of ``sims``, in order, each
    identical to its ``sim.solve()`` (``wall_time_s``: its share of its batch's time).
    Runs of one combination go through the compiled loop ``batch_size`` at a time (fewer if
    their logs would pass :data:`MAX_BATCH_LOG_BYTES`); a Python controller's run is solved
    alone. An error in one simulation (its controller refuses the car, ...) is raised."""
    if int(batch_size) < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size!r}")
    out: list[Solution | None] = [None] * len(sims)
    groups: dict = {}
    for i, sim in enumerate(sims):
        if sim.controller is None or not sim.compiled:
            out[i] = sim.solve()
            continue
        t0 = time.perf_counter()
        prep = _prepared(sim)
        prep["prep_s"] = time.perf_counter() - t0
        groups.setdefault(prep["key"], []).append((i, prep))
    for key, members in groups.items():
        row_bytes = key[4] * key[5] * 8
        size = max(1, min(int(batch_size), len(members), MAX_BATCH_LOG_BYTES // max(row_bytes, 1)))
        log = np.empty((size, key[5], key[4]))  # one log buffer for the group's batches, reused
        for start in range(0, len(members), size):
            part = members[start:start + size]
            for (i, _), sol in zip(part, _run_part(sims, part, log[:len(part)])):
                out[i] = sol
    return out


def _run_part(sims, part, log: np.ndarray) -> list[Solution]:
    """One compiled call over the runs of ``part`` (same key) into ``log``; their Solutions."""
    t0 = time.perf_counter()
    first = part[0][1]
    arrays = {n: np.stack([p["arrays"][n] for _, p in part]) for n in first["arrays"]}
    arrays["log"] = log
    sim0 = sims[part[0][0]]
    run_batch(sim0.plant, sim0.scenario.drive, sim0.controller.kernel, first["sensing"],
              *(arrays[n] for n in (*_WS_FIELDS, *_RUN_FIELDS, "log", "status", *_SENSE_FIELDS)))
    views = [_RunView(arrays, b) for b in range(len(part))]
    share = (time.perf_counter() - t0) / len(part)
    sols = []
    for (i, p), view in zip(part, views):
        sim = sims[i]
        sim.controller.cs[:] = view.cs  # the controller's state at the end, as after solve()
        sols.append(sim.solution(view, p["prep_s"] + share))
    return sols
