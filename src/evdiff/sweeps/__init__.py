"""Sweeps: many runs over vehicle, tyre, controller and scenario parameters, as a grid or
Monte-Carlo samples, on local processes or a Dask cluster, stored as a Parquet dataset
that a re-run resumes.

    from evdiff.sweeps import Sweep, load_results
    df = Sweep("examples/sweeps/gain-tuning.yaml").run("out/gains", workers=2)

The stability-map study is :func:`evdiff.sweeps.stability_map.stability_map`.
See :mod:`evdiff.sweeps.spec` for the spec format, :mod:`evdiff.sweeps.store` for the
results layout and :mod:`evdiff.sweeps.executors` for where runs execute.
"""

from evdiff.sweeps.executors import DaskExecutor, Executor, ProcessExecutor, SerialExecutor, make_executor
from evdiff.sweeps.runner import run_chunk, run_one
from evdiff.sweeps.spec import Distribution, MonteCarlo, ResolvedSpec, SweepSpec, load_spec, resolve_spec
from evdiff.sweeps.store import ResultStore, load_results
from evdiff.sweeps.stability_map import plot_stability_map, stability_map_spec
from evdiff.sweeps.sweep import Sweep, SweepSummary, auto_chunk_size, run_sweep

__all__ = [
    "DaskExecutor", "Distribution", "Executor", "MonteCarlo", "ProcessExecutor", "ResolvedSpec", "ResultStore",
    "SerialExecutor", "Sweep", "SweepSpec", "SweepSummary", "auto_chunk_size", "load_results", "load_spec",
    "make_executor", "plot_stability_map", "resolve_spec", "run_chunk", "run_one", "run_sweep",
    "stability_map_spec",
]
