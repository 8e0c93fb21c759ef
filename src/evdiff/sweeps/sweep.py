"""``Sweep(spec).run(out_dir)``: run every run of a spec that ``out_dir`` does not hold yet,
in chunks, on an executor, storing each chunk as it finishes.

Columns of the results, one row per run:

- ``run_id`` (stable hash of the run's inputs), ``run_index`` (position in the spec),
  ``controller``, ``sample`` (Monte-Carlo sample index, -1 without Monte-Carlo);
- one column per parameter, named as in the spec with the controller settings
  completed (``vehicle.chassis.mass_kg``, ``controller.side_slip.kp``,
  ``scenario.amplitude_rad``);
- the metrics of :func:`evdiff.metrics.compute_metrics` (``e_beta``, ``e_r``, ``stable``,
  ``cause``, ``t_loss_s``, peaks, energies, ...);
- ``rk_steps``, ``wall_time_s`` (the run's own time in its worker) and ``error``
  (``"Type: message"`` if the run raised, else null; such a run has ``stable`` False,
  ``cause`` 'error' and null metrics).

A run that kills its worker process (a crash, ``os._exit``, the out-of-memory killer) is
found by running the chunks lost with the worker again, run by run, and last the runs
still lost one at a time on their own: the one that kills its worker alone is stored as
failed (``error`` "WorkerLost: ..."), every other run of those chunks is stored as usual.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from evdiff.errors import EvdiffInputError
from evdiff.sweeps.executors import DEFAULT_DASK_TIMEOUT_S, Executor, WorkerLost, make_executor
from evdiff.sweeps.runner import BASE_COLUMNS, METRIC_COLUMNS, TAIL_COLUMNS, failed_row, run_chunk
from evdiff.sweeps.spec import MAX_RUNS, ResolvedSpec, SweepSpec, load_spec, resolve_spec
from evdiff.sweeps.store import SPEC_NAME, ResultStore, load_results

MAX_AUTO_CHUNK = 64


def auto_chunk_size(n_runs: int, workers: int) -> int:
    """About four chunks per worker (load balance at the end), at most 64 runs (a
    chunk in flight is what an interruption loses)."""
    return max(1, min(MAX_AUTO_CHUNK, math.ceil(n_runs / (4 * max(1, workers)))))


@dataclass
class SweepSummary:
    """What one :meth:`Sweep.run` did."""

    total: int = 0            # runs in the spec
    skipped: int = 0          # already in the results directory
    computed: int = 0         # run now
    failed: int = 0           # run now, and raised (their rows carry the error)
    unstable: int = 0         # run now, and lost stability
    lost: int = 0             # in chunks the executor could not run (not stored; re-run to retry)
    worker_lost: int = 0      # run now, and killed the worker process running them (stored as failed)
    chunks: int = 0
    chunk_size: int = 0
    elapsed_s: float = 0.0    # from the first chunk sent to the last stored
    wall_s: float = 0.0       # the whole call, with reading DIR and starting the executor
    executor: str = ""
    out_dir: str = ""
    chunk_errors: list = field(default_factory=list)
    quarantined: list = field(default_factory=list)  # unreadable part files set aside (their runs re-run)

    @property
    def succeeded(self) -> int:
        """Runs of this call that produced metrics (stable or not)."""
        return self.computed - self.failed

    @property
    def runs_per_s(self) -> float:
        return self.computed / self.elapsed_s if self.elapsed_s > 0 else 0.0

    def as_dict(self) -> dict:
        return {**asdict(self), "runs_per_s": self.runs_per_s, "succeeded": self.succeeded}


class Sweep:
    """A sweep over vehicle, tyre, controller and scenario parameters.

    ``spec``: a :class:`SweepSpec`, a mapping in the spec format, or the path of a YAML
    spec file (see :mod:`evdiff.sweeps.spec`).

    ``allow_import``: let ``"module:Class"`` controllers import their module (it runs
    that module's code); ``max_runs``: the most runs the spec may make
    (:data:`~evdiff.sweeps.spec.MAX_RUNS`).
    """

    def __init__(self, spec, allow_import: bool = False, max_runs: int = MAX_RUNS):
        if isinstance(spec, ResolvedSpec):
            self.resolved = spec
        elif isinstance(spec, (str, Path)):
            self.resolved = load_spec(spec, allow_import=allow_import, max_runs=max_runs)
        else:
            self.resolved = resolve_spec(spec, allow_import=allow_import, max_runs=max_runs)
        self.spec: SweepSpec = self.resolved.spec
        self._runs: list[dict] | None = None
        self.summary: SweepSummary | None = None

    @classmethod
    def from_file(cls, path, allow_import: bool = False, max_runs: int = MAX_RUNS) -> "Sweep":
        return cls(load_spec(path, allow_import=allow_import, max_runs=max_runs))

    @property
    def runs(self) -> list[dict]:
        """Every run of the spec (``run_id``, ``run_index``, ``controller``, ``sample``,
        ``params``)."""
        if self._runs is None:
            self._runs = self.resolved.runs()
        return self._runs

    def plan(self):
        """The runs as a DataFrame of their inputs (nothing is run)."""
        import pandas as pd

        return pd.DataFrame([{"run_id": r["run_id"], "run_index": r["run_index"], "controller": r["controller"],
                              "sample": r["sample"], **r["params"]} for r in self.runs])

    def columns(self) -> dict[str, str]:
        return {**BASE_COLUMNS, **self.resolved.column_types(), **METRIC_COLUMNS, **TAIL_COLUMNS}

    def run(self, out_dir, executor: str | Executor = "processes", workers: int | None = None,
            scheduler: str | None = None, progress: bool | None = None, chunk_size: int | None = None,
            on_chunk=None, console=None, durable: bool = False, timeout_s: float = DEFAULT_DASK_TIMEOUT_S,
            batch_size: int | None = None):
        """Run the runs ``out_dir`` does not hold yet and return this spec's results
        (one row per run, in spec order) as a pandas DataFrame.

        ``executor``: 'processes' (default), 'dask' (a LocalCluster on 127.0.0.1 of
        ``workers`` processes, or the scheduler at ``scheduler``, reached within
        ``timeout_s``), 'serial', or an :class:`~evdiff.sweeps.executors.Executor` (left
        open for reuse).
        ``progress``: a rich progress bar on stderr (default: when stderr is a terminal).
        ``on_chunk(info)``: called after each stored chunk (info: chunk, rows, path,
        computed, to_run). ``durable``: fsync each part file (see
        :class:`~evdiff.sweeps.store.ResultStore`). ``batch_size``: runs of a chunk that
        share a car's model, driver and controller go through the compiled loop this many at
        a time (default :data:`~evdiff.simulation.batch.DEFAULT_BATCH_SIZE`; 1: one by one);
        the rows are the same either way (:func:`~evdiff.sweeps.runner.run_chunk`).

        ``out_dir`` is locked while the call runs: a second sweep into it raises
        :class:`~evdiff.sweeps.store.StoreLockedError`. The call's :class:`SweepSummary`
        is left in :attr:`summary`. Ctrl-C (or any exception) stops it after cancelling
        the chunks not started; what was stored stays, and the same call resumes. From a
        script, call it under ``if __name__ == "__main__":`` (see
        :mod:`evdiff.sweeps.executors`).
        """
        t_start = time.perf_counter()
        if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int)
                                       or batch_size < 1):
            raise EvdiffInputError(f"batch_size must be a whole number >= 1 (1: each run alone), got {batch_size!r}")
        store = ResultStore(out_dir, self.columns(), durable=durable)
        store.lock()
        try:
            self._run_locked(store, executor, workers, scheduler, progress, chunk_size, on_chunk, console,
                             timeout_s, batch_size)
        finally:
            store.unlock()
        self.summary.wall_s = time.perf_counter() - t_start
        return self.results(out_dir)

    def _run_locked(self, store, executor, workers, scheduler, progress, chunk_size, on_chunk, console, timeout_s,
                    batch_size=None):
        store.clean_temporaries()
        store.migrate_legacy_spec()
        done = store.done_ids()
        total = self.resolved.n_runs
        n_todo = sum(1 for r in self.resolved.iter_runs() if r["run_id"] not in done)
        summary = SweepSummary(total=total, skipped=total - n_todo, out_dir=str(store.dir),
                               quarantined=[str(p) for p in store.quarantined])
        self.summary = summary
        store.write_json(SPEC_NAME, {"origin": self.resolved.origin, "spec": self.spec.model_dump(mode="json"),
                                     "context_id": self.resolved.context_id, "n_runs": total})
        if not n_todo:
            return
        ex = make_executor(executor, workers=workers, scheduler=scheduler, timeout_s=timeout_s)
        own = not isinstance(executor, Executor)
        if progress is None:
            progress = sys.stderr.isatty()
        ctx = self.resolved.context
        try:
            ex.start()
            summary.executor = ex.describe()
            size = chunk_size or self.spec.chunk_size or auto_chunk_size(n_todo, ex.workers or 1)
            summary.chunk_size = size
            todo = (r for r in self.resolved.iter_runs() if r["run_id"] not in done)
            t0 = time.perf_counter()
            bar = _ProgressBar(n_todo, summary.skipped, self.spec.name, progress, console)

            def store_rows(key, rows):
                path = store.append(rows)
                summary.chunks += 1
                summary.computed += len(rows)
                nfail = sum(1 for r in rows if r.get("error"))
                summary.failed += nfail
                summary.unstable += sum(1 for r in rows if r.get("stable") is False and not r.get("error"))
                summary.elapsed_s = time.perf_counter() - t0
                bar.advance(len(rows), failed=nfail)
                if on_chunk is not None:
                    on_chunk({"chunk": key, "rows": rows, "path": path, "computed": summary.computed,
                              "to_run": n_todo})

            def run_pass(chunks, lost_runs):
                """Run the chunks; those lost with a worker go to lost_runs; True if any came back."""
                held = {}
                any_back = False

                def tasks():
                    for key, chunk in chunks:
                        held[key] = chunk
                        yield key, (ctx, chunk, batch_size)

                for key, res in ex.run_tasks(run_chunk, tasks()):
                    chunk = held.pop(key)
                    if isinstance(res, WorkerLost):
                        lost_runs.extend((run, str(res)) for run in chunk)
                    elif isinstance(res, BaseException):
                        summary.lost += len(chunk)
                        summary.chunk_errors.append(f"{type(res).__name__}: {res}")
                        bar.advance(len(chunk), failed=len(chunk))
                    else:
                        any_back = True
                        store_rows(key, res)
                return any_back

            try:
                with bar:
                    lost: list = []
                    run_pass(enumerate(_chunks(todo, size)), lost)
                    if lost:  # again, run by run: the runs that did not kill a worker come back
                        suspects: list = []
                        back = run_pass(((f"single-{i}", [r]) for i, (r, _) in enumerate(lost)), suspects)
                        # last, each on its own (a pool that breaks loses every run in flight with it)
                        alone_fails = 0
                        for i, (run, why) in enumerate(suspects):
                            if not back and alone_fails >= 3:  # nothing comes back: the executor, not the runs
                                summary.lost += 1
                                summary.chunk_errors.append(f"WorkerLost: {why}")
                                bar.advance(1, failed=1)
                                continue
                            again: list = []
                            back = run_pass([(f"alone-{i}", [run])], again) or back
                            if again:
                                alone_fails += 1
                                summary.worker_lost += 1
                                store_rows(f"alone-{i}", [failed_row(run, f"WorkerLost: the worker process died "
                                                                          f"running this run ({again[0][1]})")])
            finally:
                summary.elapsed_s = time.perf_counter() - t0
        finally:
            if own:
                ex.close()

    def results(self, out_dir):
        """This spec's rows in ``out_dir`` (run_index renumbered to the spec's order)."""
        df = load_results(out_dir)
        if df.empty:
            return df
        index = {r["run_id"]: r["run_index"] for r in self.resolved.iter_runs()}
        df = df[df["run_id"].isin(index)].drop_duplicates("run_id", keep="last").copy()
        df["run_index"] = df["run_id"].map(index).astype("int64")
        return df.sort_values("run_index").reset_index(drop=True)


def _chunks(runs, size: int):
    """Lists of up to ``size`` runs from the iterable ``runs``, read lazily."""
    import itertools

    it = iter(runs)
    while chunk := list(itertools.islice(it, size)):
        yield chunk


class _ProgressBar:
    """rich progress bar (runs, rate, elapsed, ETA), or nothing."""

    def __init__(self, total, skipped, name, enabled, console=None):
        self.enabled, self.total, self.failed = enabled, total, 0
        self._progress = None
        if enabled:
            from rich.console import Console
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)
            from rich.text import Text

            class RateColumn(ProgressColumn):
                def render(self, task):  # the mean rate since the start: steadier than rich's
                    elapsed = task.finished_time if task.finished else task.elapsed
                    if not elapsed or not task.completed:
                        return Text("   -  runs/s", style="cyan")
                    return Text(f"{task.completed / elapsed:6.1f} runs/s", style="cyan")

            self._progress = Progress(
                TextColumn("[bold]{task.description}"), BarColumn(bar_width=24), MofNCompleteColumn(), RateColumn(),
                TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                TextColumn("{task.fields[failed]}"),
                console=console or Console(stderr=True), transient=False)
            label = f"{name}" + (f" ({skipped} done before)" if skipped else "")
            self._task = self._progress.add_task(label, total=total, failed="")

    def __enter__(self):
        if self._progress is not None:
            self._progress.start()
        return self

    def __exit__(self, *exc):
        if self._progress is not None:
            self._progress.stop()
        return False

    def advance(self, n, failed=0):
        self.failed += failed
        if self._progress is not None:
            self._progress.update(self._task, advance=n,
                                  failed=f"[red]{self.failed} failed" if self.failed else "")


def run_sweep(spec, out_dir, **kwargs):
    """Shortcut: ``Sweep(spec).run(out_dir, **kwargs)``."""
    return Sweep(spec).run(out_dir, **kwargs)
