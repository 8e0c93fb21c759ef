"""The fit: scipy's differential evolution over the parameters' bounds, every evaluation
run on a sweep executor and stored as it completes (so a re-run replays and continues).

Why differential evolution: the cost is a black box of whole simulations, non-smooth where
a run loses stability (the penalty steps) and often multi-modal (a tyre factor and a roll
split can trade against each other); DE needs no gradients, searches the whole box, is
seeded (the same seed asks the same points, which is what makes replaying stored
evaluations a resume), and evaluates a whole population at once, which maps onto the
executors. scipy's implementation is well kept and has the ``workers`` map hook; an
L-BFGS-B polish from the best point sharpens a smooth optimum.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from evdiff.calibration.cost import evaluate_many
from evdiff.calibration.store import EvaluationStore, point_key


class _Budget(Exception):
    """The evaluation budget is spent (stops the polish)."""


@dataclass
class CalibrationResult:
    parameters: dict
    cost: float
    evaluations: int
    simulated: int
    replayed: int
    best: dict
    identifiability: dict
    out_dir: Path
    elapsed_s: float
    message: str
    files: list = field(default_factory=list)


class _Evaluator:
    """Costs of parameter vectors: from the store, or run on the executor (and stored)."""

    def __init__(self, cal, store: EvaluationStore, executor, budget: int, progress=None):
        self.cal, self.store, self.executor, self.budget, self.progress = cal, store, executor, budget, progress
        self.payload = [t.payload() for t in cal.targets]
        self.penalty = cal.spec.optimizer.penalty
        self.simulated = self.replayed = self.asked = 0
        self.chunk = 1

    def params(self, x) -> dict:
        return {n: float(v) for n, v in zip(self.cal.names, x)}

    def records(self, xs, budgeted=True) -> list[dict]:
        xs = [np.asarray(x, float) for x in xs]
        out: dict[str, dict] = {}
        todo: dict[str, np.ndarray] = {}
        for x in xs:
            key = point_key(x)
            rec = self.store.records.get(key)
            if rec is not None:
                out[key] = rec
            elif key not in todo:
                todo[key] = x
        hits = sum(1 for x in xs if point_key(x) in out)
        self.replayed += hits
        if budgeted and self.asked + len(xs) > self.budget and todo:
            raise _Budget
        self.asked += len(xs)
        if self.progress:
            self.progress(hits)
        keys = list(todo)
        n = max(1, self.chunk)
        tasks = {i: (self.payload, [self.params(todo[k]) for k in keys[i:i + n]], self.penalty,
                     self.cal.orders, self.cal.graded)
                 for i in range(0, len(keys), n)}
        for i, res in self.executor.run_tasks(evaluate_many, tasks):
            if isinstance(res, Exception):
                raise RuntimeError(f"an evaluation task failed: {type(res).__name__}: {res}")
            for k, r in zip(keys[i:i + n], res):
                # a probe of the identifiability check is stored (a re-run replays it) but
                # marked: it is not one of the fit's evaluations, so it never becomes the best
                out[k] = self.store.add(todo[k], r if budgeted else {**r, "probe": True})
                self.simulated += 1
                if self.progress:
                    self.progress(1)
        return [out[point_key(x)] for x in xs]

    # the two hooks differential_evolution calls
    def cost(self, x) -> float:
        return self.records([x])[0]["cost"]

    def map(self, func, xs):
        return [r["cost"] for r in self.records(list(xs))]


def check_budget(cal, max_evaluations=None) -> int:
    """The evaluation budget, refused (EvdiffInputError) if it does not hold DE's first population."""
    from evdiff.errors import EvdiffInputError

    opt = cal.spec.optimizer
    budget = int(max_evaluations or opt.max_evaluations)
    pop = opt.popsize * len(cal.names)
    if budget < pop:
        raise EvdiffInputError(f"max_evaluations: {budget} is less than one population (optimizer.popsize "
                               f"{opt.popsize} x {len(cal.names)} parameters = {pop}); give at least {pop}")
    return budget


def calibrate(cal, out_dir, executor="serial", workers=None, scheduler=None, max_evaluations=None,
              progress: bool = True) -> CalibrationResult:
    """Fit ``cal`` (a :class:`~evdiff.calibration.spec.ResolvedCalibration`), writing the
    store and the outputs into ``out_dir``; see docs/calibration.md."""
    from scipy.optimize import differential_evolution

    from evdiff.calibration.identifiability import identifiability, probe_points
    from evdiff.calibration.outputs import write_outputs
    from evdiff.sweeps.executors import make_executor

    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    opt = cal.spec.optimizer
    budget = check_budget(cal, max_evaluations)
    n = len(cal.names)
    pop = opt.popsize * n
    # DE evaluates the initial population, then one population per generation
    maxiter = max(0, budget // pop - 1)
    store = EvaluationStore(out_dir, cal.id)
    ex = make_executor(executor, workers=workers, scheduler=scheduler)
    bar = None
    try:
        with ex:
            ev = _Evaluator(cal, store, ex, budget)
            ev.chunk = max(1, pop // (4 * max(1, ex.workers)))
            if progress:
                from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

                bar = Progress(TextColumn("calibrate"), BarColumn(), MofNCompleteColumn(), TextColumn("evaluations"),
                               TimeElapsedColumn(), TextColumn("best cost {task.fields[best]}"))
                bar.start()
                task = bar.add_task("fit", total=budget + 2 * n, best="-")

                def advance(k):
                    # the optimiser's best: the probes around the optimum (counted by the bar)
                    # can cost less than it, and the result is never one of them
                    best = store.best()
                    bar.update(task, advance=k, best="-" if best is None else f"{best['cost']:.4g}")

                ev.progress = advance
            message = "budget spent"
            try:
                res = differential_evolution(ev.cost, cal.bounds, seed=opt.seed, popsize=opt.popsize, maxiter=maxiter,
                                             tol=opt.tol, polish=opt.polish, workers=ev.map, updating="deferred",
                                             init="latinhypercube")
                message = str(res.message)
            except _Budget:
                pass
            # the best of this spec's evaluations (DE's own or the polish's; not the probes of
            # an earlier run's identifiability check, else a re-run would probe around another point)
            best = store.best()
            x_best = np.array(best["x"])
            pairs = probe_points(x_best, cal.bounds, cal.spec.identifiability.step)
            probe = ev.records([x for pair in pairs for x in pair], budgeted=False)
            resid = {r["key"]: np.concatenate([np.asarray(t["residuals"], float) for t in r["targets"]])
                     if r["targets"] else np.zeros(0) for r in probe}
            ident = identifiability(cal.names, cal.bounds, pairs, lambda x: resid[point_key(x)],
                                    cal.spec.identifiability.ratio)
    finally:
        if bar is not None:
            bar.stop()
        store.close()
    result = CalibrationResult(parameters=dict(zip(cal.names, map(float, x_best))), cost=float(best["cost"]),
                               evaluations=len(store.records), simulated=ev.simulated, replayed=ev.replayed,
                               best=best, identifiability=ident, out_dir=out_dir,
                               elapsed_s=time.perf_counter() - t0, message=message)
    result.files = write_outputs(cal, result, [store.records[k] for k in store.order])
    return result
